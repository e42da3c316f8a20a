"""Reader and writer for the UJI Pen Characters v2 text format (UCI dataset 177).

Reference: D. Llorens et al., "The UJIpenchars Database: a Pen-Based Database of
Isolated Handwritten Characters", LREC 2008.

The file is a sequence of samples, one per ``WORD`` line::

    // ASCII char: a
    WORD a trn_UJI_W01-01
      NUMSTROKES 1
      POINTS 44 # 557 844 550 803 ...

``WORD <label> <writer>-<repetition>`` opens a sample, ``NUMSTROKES k`` follows it and
``k`` lines ``POINTS n # x1 y1 ... xn yn`` give the strokes in drawing order (no
timestamps). Lines starting with ``//`` are comments; blank lines are ignored.

Units. Coordinates are integer tablet units with y growing downwards. The reader returns
millimetres with y pointing up::

    x_mm = x_units / units_per_mm        y_mm = -y_units / units_per_mm

with 100 units/mm for the UJI writers (writer id contains ``UJI``) and 152 units/mm for
the UPV writers (writer id contains ``UPV``). A writer id in neither group is an error
(:class:`UJIFormatError`) unless the caller passes ``units_per_mm=`` explicitly, which then
applies to every writer of the text. The origin is left where the tablet put it.

Duplicates. The tablet repeats points (203 of the 1,755 points of the shared subset are
exact repeats of the point before them). With ``drop_duplicates=True`` (the default) the
reader removes consecutive exact duplicates within a stroke, keeping the first of each
run; with ``False`` the strokes are the raw points.

Arrays of points are ``(P, 2)``: P points, columns x and y in millimetres.

Encoding. Labels of the full file include non-ASCII letters; the reader decodes UTF-8 and
falls back to Latin-1 when the bytes are not valid UTF-8.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
import urllib.error
import urllib.request
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "UJI_URL",
    "UNITS_PER_MM",
    "UJIFormatError",
    "UJIChecksumError",
    "UJIDownloadError",
    "UJISample",
    "units_per_mm_for",
    "parse_uji",
    "read_uji",
    "format_uji_sample",
    "format_uji",
    "filter_samples",
    "default_subset_path",
    "default_cache_dir",
    "full_dataset_path",
    "load_uji",
    "resolve_uji_path",
    "sha256_of",
]

UJI_URL = (
    "https://archive.ics.uci.edu/ml/machine-learning-databases/"
    "uji-penchars/version2/ujipenchars2.txt"
)
FULL_FILENAME = "ujipenchars2.txt"
SUBSET_FILENAME = "ujipenchars2-subset.txt"
ENV_VAR = "DMPPLUS_UJI"

#: Tablet units per millimetre for each writer group (from the dataset's documentation).
UNITS_PER_MM: dict[str, float] = {"UJI": 100.0, "UPV": 152.0}

_LINE_SHOWN_CHARS = 60
_DOWNLOAD_TIMEOUT_S = 30.0
_CHUNK_BYTES = 1 << 16


class UJIFormatError(ValueError):
    """A line of a UJI pen-characters text that does not follow the format."""

    def __init__(self, problem: str, source: str, lineno: int, line: str) -> None:
        self.problem = problem
        self.source = source
        self.lineno = lineno
        self.line = line
        shown = line.strip()
        if len(shown) > _LINE_SHOWN_CHARS:
            shown = shown[:_LINE_SHOWN_CHARS] + "..."
        super().__init__(f"{source}, line {lineno}: {problem}; the line reads {shown!r}")

    def __reduce__(self):
        return (type(self), (self.problem, self.source, self.lineno, self.line))


class UJIChecksumError(ValueError):
    """A cached dataset file whose SHA-256 differs from the one recorded at download."""


class UJIDownloadError(ConnectionError):
    """The full dataset is neither on disk nor downloadable (offline or unreachable)."""


@dataclass(frozen=True, eq=False)
class UJISample:
    """One handwritten character: its label, writer, repetition and strokes in mm, y up."""

    label: str
    writer: str
    repetition: int
    strokes: tuple[np.ndarray, ...]
    #: where the sample was read from: the source's name and the line of its WORD (0: not from a file)
    source: str = ""
    lineno: int = 0

    def __post_init__(self) -> None:
        strokes = []
        for i, stroke in enumerate(self.strokes):
            array = np.array(stroke, dtype=float)  # a copy: the sample owns its data
            if array.ndim != 2 or array.shape[1] != 2:
                raise ValueError(
                    f"stroke {i} of sample {self.label!r} ({self.writer}-{self.repetition}) "
                    f"must be an (n, 2) array of x, y in mm; got shape {array.shape}"
                )
            array.flags.writeable = False
            strokes.append(array)
        object.__setattr__(self, "strokes", tuple(strokes))
        object.__setattr__(self, "repetition", int(self.repetition))

    @property
    def where(self) -> str:
        """``'ujipenchars2.txt, line 1234'`` (or ``'not read from a file'``), for messages."""
        return f"{self.source}, line {self.lineno}" if self.lineno else "not read from a file"

    @property
    def n_strokes(self) -> int:
        """Number of strokes (pen-down traces) of the character."""
        return len(self.strokes)

    @property
    def is_single_stroke(self) -> bool:
        """True when the character is written in exactly one stroke."""
        return len(self.strokes) == 1

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, UJISample):
            return NotImplemented
        return (
            self.label == other.label
            and self.writer == other.writer
            and self.repetition == other.repetition
            and len(self.strokes) == len(other.strokes)
            and all(np.array_equal(a, b) for a, b in zip(self.strokes, other.strokes))
        )

    def __hash__(self) -> int:
        return hash((self.label, self.writer, self.repetition, len(self.strokes)))

    def __repr__(self) -> str:
        points = ", ".join(str(len(s)) for s in self.strokes)
        return (
            f"UJISample(label={self.label!r}, writer={self.writer!r}, "
            f"repetition={self.repetition}, strokes=<{self.n_strokes} with {points} points>)"
        )


def units_per_mm_for(writer: str) -> float:
    """Tablet units per millimetre of a writer id: 100 for ``UJI`` ids, 152 for ``UPV`` ids.

    Raises ``ValueError`` naming the known groups when the id belongs to neither.
    """
    groups = [group for group in UNITS_PER_MM if group in writer]
    if len(groups) != 1:
        known = ", ".join(f"{g}: {u:g} units/mm" for g, u in UNITS_PER_MM.items())
        what = "no" if not groups else "more than one"
        raise ValueError(
            f"writer {writer!r} belongs to {what} known writer group ({known}); "
            f"pass units_per_mm= to say which scale its coordinates use"
        )
    return UNITS_PER_MM[groups[0]]


# ----------------------------------------------------------------------------- parsing

_WORD_RE = re.compile(r"WORD\s(?P<label>.+?)\s+(?P<writer>\S+)-(?P<rep>[0-9]+)")
#: an integer in ASCII digits (Python's int() also takes other scripts' digits; the format does not)
_INT_RE = re.compile(r"[+-]?[0-9]+")
#: |coordinate| above this is not a tablet reading (and would overflow int64 on the way)
MAX_ABS_UNITS = 10**9


class _Pending:
    """A sample being read: its WORD line and the strokes seen so far."""

    def __init__(
        self, label: str, writer: str, repetition: int, scale: float, lineno: int, line: str
    ):
        self.label = label
        self.writer = writer
        self.repetition = repetition
        self.scale = scale
        self.word_lineno = lineno
        self.word_line = line
        self.n_strokes: int | None = None
        self.numstrokes_lineno = 0
        self.numstrokes_line = ""
        self.strokes: list[np.ndarray] = []


def _drop_consecutive_duplicates(points: np.ndarray) -> np.ndarray:
    """Remove points equal to the point before them, keeping the first of each run."""
    if len(points) < 2:
        return points
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.any(points[1:] != points[:-1], axis=1)
    return points[keep]


def _parse_points(
    tokens: list[str], source: str, lineno: int, line: str
) -> np.ndarray:
    """Integer (n, 2) coordinates of a ``POINTS n # x1 y1 ...`` line, in tablet units."""

    def fail(problem: str) -> UJIFormatError:
        return UJIFormatError(problem, source, lineno, line)

    if len(tokens) < 2 or not _INT_RE.fullmatch(tokens[1]):
        raise fail("expected 'POINTS <n> # x1 y1 x2 y2 ...' with an integer point count n (ASCII digits)")
    if len(tokens[1].lstrip("+-")) > 9:
        raise fail(f"POINTS count {tokens[1][:20]!r} is too large; expected at most 10^9 points")
    n_points = int(tokens[1])
    if n_points < 1:
        raise fail(f"POINTS says {n_points} points; expected a positive point count")
    if len(tokens) < 3 or tokens[2] != "#":
        raise fail(f"expected '#' after 'POINTS {n_points}', before the coordinates")
    coords = tokens[3:]
    if len(coords) % 2:
        raise fail(
            f"odd number of coordinates ({len(coords)}); expected x y pairs, "
            f"{2 * n_points} numbers for {n_points} points"
        )
    if len(coords) // 2 != n_points:
        raise fail(
            f"POINTS says {n_points} points but {len(coords) // 2} coordinate pairs follow"
        )
    bad = next((c for c in coords if not _INT_RE.fullmatch(c)), None)
    if bad is not None:
        raise fail(f"coordinate {bad!r} is not an integer; expected integer tablet units in ASCII digits")
    big = next((c for c in coords if len(c.lstrip("+-")) > 10 or abs(int(c)) > MAX_ABS_UNITS), None)
    if big is not None:
        raise fail(f"coordinate {big[:24]!r} is out of range; expected |value| <= {MAX_ABS_UNITS} tablet units")
    values = np.array(coords, dtype=np.int64)
    return values.reshape(n_points, 2)


def parse_uji(
    text: str,
    *,
    source: str = "<string>",
    drop_duplicates: bool = True,
    units_per_mm: float | None = None,
) -> list[UJISample]:
    """Samples of a UJI pen-characters text, in file order, strokes in mm with y up.

    ``source`` names the text in error messages (the file path for :func:`read_uji`).
    ``drop_duplicates`` removes consecutive exact duplicate points within each stroke
    (keeping the first). ``units_per_mm``, when given, is the scale of every writer;
    otherwise it comes from the writer group (:data:`UNITS_PER_MM`). Raises
    :class:`UJIFormatError` naming the line of the first format problem.
    """
    samples: list[UJISample] = []
    pending: _Pending | None = None

    def finish(lineno: int | None, line: str) -> None:
        # Close the pending sample at the next WORD line (lineno) or at the end (None).
        nonlocal pending
        if pending is None:
            return
        if pending.n_strokes is None:
            if lineno is None:
                raise UJIFormatError(
                    "expected NUMSTROKES after WORD, found the end of the text",
                    source, pending.word_lineno, pending.word_line,
                )
            raise UJIFormatError(
                f"expected NUMSTROKES after WORD (line {pending.word_lineno}), "
                "found another WORD",
                source, lineno, line,
            )
        if len(pending.strokes) != pending.n_strokes:
            found = len(pending.strokes)
            where = "the end of the text" if lineno is None else f"next WORD (line {lineno})"
            raise UJIFormatError(
                f"NUMSTROKES {pending.n_strokes} but {found} POINTS "
                f"line{'' if found == 1 else 's'} before {where}",
                source, pending.numstrokes_lineno, pending.numstrokes_line,
            )
        samples.append(
            UJISample(pending.label, pending.writer, pending.repetition,
                      tuple(pending.strokes), source=source, lineno=pending.word_lineno)
        )
        pending = None

    lines = text.splitlines()
    for lineno, line in enumerate(lines, start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("//"):
            continue
        tokens = stripped.split()
        keyword = tokens[0]

        if keyword == "WORD":
            finish(lineno, line)
            match = _WORD_RE.fullmatch(stripped)
            if match is None:
                raise UJIFormatError(
                    "expected 'WORD <label> <writer>-<repetition>', "
                    "e.g. 'WORD a trn_UJI_W01-01'",
                    source, lineno, line,
                )
            writer = match["writer"]
            if units_per_mm is not None:
                scale = float(units_per_mm)
            else:
                try:
                    scale = units_per_mm_for(writer)
                except ValueError as exc:
                    raise UJIFormatError(str(exc), source, lineno, line) from None
            pending = _Pending(match["label"], writer, int(match["rep"]), scale,
                               lineno, line)

        elif keyword == "NUMSTROKES":
            if pending is None:
                raise UJIFormatError(
                    "NUMSTROKES outside a sample; expected a WORD line before it",
                    source, lineno, line,
                )
            if pending.n_strokes is not None:
                raise UJIFormatError(
                    f"second NUMSTROKES for the sample of line {pending.word_lineno}; "
                    "expected POINTS lines or the next WORD",
                    source, lineno, line,
                )
            if len(tokens) != 2 or not re.fullmatch(r"[0-9]{1,9}", tokens[1]) or int(tokens[1]) < 1:
                raise UJIFormatError(
                    "expected 'NUMSTROKES <k>' with a positive integer k",
                    source, lineno, line,
                )
            pending.n_strokes = int(tokens[1])
            pending.numstrokes_lineno = lineno
            pending.numstrokes_line = line

        elif keyword == "POINTS":
            if pending is None:
                raise UJIFormatError(
                    "POINTS outside a sample; expected a WORD line before it",
                    source, lineno, line,
                )
            if pending.n_strokes is None:
                raise UJIFormatError(
                    f"expected NUMSTROKES after WORD (line {pending.word_lineno}), "
                    "found POINTS",
                    source, lineno, line,
                )
            if len(pending.strokes) == pending.n_strokes:
                raise UJIFormatError(
                    f"NUMSTROKES {pending.n_strokes} (line {pending.numstrokes_lineno}) "
                    f"but this is POINTS line {pending.n_strokes + 1} of the sample",
                    source, lineno, line,
                )
            units = _parse_points(tokens, source, lineno, line)
            if drop_duplicates:
                units = _drop_consecutive_duplicates(units)
            points_mm = units / pending.scale
            points_mm[:, 1] *= -1.0  # y grows downwards on the tablet; up in mm
            pending.strokes.append(points_mm)

        else:
            raise UJIFormatError(
                f"unrecognised line starting {keyword[:20]!r}; expected WORD, NUMSTROKES, "
                "POINTS, a // comment or a blank line",
                source, lineno, line,
            )

    finish(None, "")
    return samples


def _decode(data: bytes) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def read_uji(
    path: str | os.PathLike,
    *,
    drop_duplicates: bool = True,
    units_per_mm: float | None = None,
) -> list[UJISample]:
    """Samples of a UJI pen-characters file; see :func:`parse_uji` for the options."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(
            f"UJI pen-characters file not found: looked for {str(path)!r}"
            + (f" (absolute: {str(path.absolute())!r})" if not path.is_absolute() else "")
        )
    return parse_uji(
        _decode(path.read_bytes()),
        source=str(path),
        drop_duplicates=drop_duplicates,
        units_per_mm=units_per_mm,
    )


# ----------------------------------------------------------------------------- writing

def format_uji_sample(sample: UJISample, *, units_per_mm: float | None = None) -> str:
    """A sample in the file's own format: mm converted back to tablet units, rounded.

    The scale is the writer group's (:func:`units_per_mm_for`) unless ``units_per_mm``
    is given. Reading the text back with the same scale gives the same sample whenever
    its coordinates are on the tablet grid (as read samples are).
    """
    scale = units_per_mm_for(sample.writer) if units_per_mm is None else float(units_per_mm)
    lines = [
        f"WORD {sample.label} {sample.writer}-{sample.repetition:02d}",
        f"  NUMSTROKES {sample.n_strokes}",
    ]
    for stroke in sample.strokes:
        units = np.rint(stroke * np.array([scale, -scale])).astype(np.int64)
        coords = " ".join(str(v) for v in units.ravel())
        lines.append(f"  POINTS {len(units)} # {coords}")
    return "\n".join(lines) + "\n"


def format_uji(samples: Iterable[UJISample], *, units_per_mm: float | None = None) -> str:
    """Several samples in the file format, one after the other."""
    return "".join(format_uji_sample(s, units_per_mm=units_per_mm) for s in samples)


# ----------------------------------------------------------------------------- selecting

def filter_samples(
    samples: Iterable[UJISample],
    chars: Iterable[str] | None = None,
    single_stroke: bool = True,
    writers: Iterable[str] | str | None = None,
) -> list[UJISample]:
    """Samples whose label is in ``chars`` and writer in ``writers``, in input order.

    ``chars`` is any iterable of labels; a string is read as its characters
    (``"abceo26"``). ``writers`` is a writer id or an iterable of them. ``None`` keeps
    all. ``single_stroke=True`` keeps only single-stroke samples; ``False`` keeps samples
    with any number of strokes.
    """
    char_set = None if chars is None else set(chars)
    if isinstance(writers, str):
        writer_set: set[str] | None = {writers}
    else:
        writer_set = None if writers is None else set(writers)
    return [
        s for s in samples
        if (char_set is None or s.label in char_set)
        and (writer_set is None or s.writer in writer_set)
        and (not single_stroke or s.is_single_stroke)
    ]


# ----------------------------------------------------------------------------- locating

def default_subset_path() -> Path | None:
    """The shared 42-sample subset next to the repository, or None when it is absent.

    It lives at ``<repo>/../shared/data/uji/ujipenchars2-subset.txt``, located from this
    file (``<repo>/dmpplus/datasets/uji.py``).
    """
    repo = Path(__file__).resolve().parents[2]
    path = repo.parent / "shared" / "data" / "uji" / SUBSET_FILENAME
    return path if path.is_file() else None


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/dmpplus``, or ``~/.cache/dmpplus`` when the variable is unset."""
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "dmpplus"


def sha256_of(path: Path) -> str:
    """SHA-256 hex digest of a file, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def _sidecar(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def _verify_cached(path: Path) -> None:
    """Check a cached file against the SHA-256 recorded next to it, if one was recorded."""
    sidecar = _sidecar(path)
    if not sidecar.is_file():
        return  # placed by hand: nothing recorded to check against
    recorded = sidecar.read_text(encoding="ascii").split()
    expected = recorded[0].lower() if recorded else ""
    actual = sha256_of(path)
    if actual != expected:
        raise UJIChecksumError(
            f"{path} has SHA-256 {actual} but {sidecar} recorded {expected or '<nothing>'} "
            f"when it was downloaded; the file is corrupt or was changed. Delete both "
            f"files to download it again, or pass the path of a good copy."
        )


def _atomic_write_text(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".part")
    try:
        with os.fdopen(fd, "w", encoding="ascii") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _reason(exc: BaseException) -> object:
    if isinstance(exc, urllib.error.HTTPError):
        return exc  # "HTTP Error 404: Not Found"
    return getattr(exc, "reason", exc)


def _offline_error(url: str, target: Path, reason: object) -> UJIDownloadError:
    return UJIDownloadError(
        f"cannot download the UJI Pen Characters v2 dataset: offline or the server is "
        f"unreachable ({reason}) while fetching {url}. Download {FULL_FILENAME} by other "
        f"means and pass its path (load_uji(path=...) or the ${ENV_VAR} environment "
        f"variable), or put it at {target}."
    )


def _download(url: str, target: Path, *, progress: bool = True) -> Path:
    """Fetch ``url`` into ``target`` atomically and record its SHA-256 beside it."""
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        response = urllib.request.urlopen(url, timeout=_DOWNLOAD_TIMEOUT_S)
    except (urllib.error.URLError, TimeoutError, OSError) as exc:
        raise _offline_error(url, target, _reason(exc)) from exc

    from tqdm import tqdm  # only the download needs it

    digest = hashlib.sha256()
    fd, tmp_name = tempfile.mkstemp(dir=target.parent, prefix=target.name + ".", suffix=".part")
    tmp = Path(tmp_name)
    try:
        with response, os.fdopen(fd, "wb") as out:
            headers = getattr(response, "headers", None)
            length = headers.get("Content-Length") if headers is not None else None
            total = int(length) if length and str(length).isdigit() else None
            with tqdm(total=total, unit="B", unit_scale=True, desc=target.name,
                      disable=not progress) as bar:
                while True:
                    try:
                        chunk = response.read(_CHUNK_BYTES)
                    except (urllib.error.URLError, TimeoutError, OSError) as exc:
                        raise _offline_error(url, target, _reason(exc)) from exc
                    if not chunk:
                        break
                    out.write(chunk)
                    digest.update(chunk)
                    bar.update(len(chunk))
        if total is not None and tmp.stat().st_size != total:
            raise _offline_error(
                url, target, f"connection closed after {tmp.stat().st_size} of {total} bytes"
            )
        # Sidecar first: a crash between the two renames leaves no unverifiable file.
        _atomic_write_text(_sidecar(target), f"{digest.hexdigest()}  {target.name}\n")
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return target


def full_dataset_path(
    cache_dir: str | os.PathLike | None = None, *, download: bool = True
) -> Path:
    """Path of the full ``ujipenchars2.txt`` (11,640 samples) in the cache, downloaded if needed.

    ``cache_dir`` defaults to :func:`default_cache_dir`. A cached file is checked against
    the SHA-256 recorded when it was downloaded. Never returns the shared subset.
    Raises ``FileNotFoundError`` when the file is absent and ``download=False``, and
    :class:`UJIDownloadError` when it is absent and the download fails.
    """
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    target = cache / FULL_FILENAME
    if target.is_file():
        _verify_cached(target)
        return target
    if not download:
        raise FileNotFoundError(
            f"the full UJI Pen Characters v2 file is not in the cache: looked for "
            f"{str(target)!r}; allow download=True, or pass a path (load_uji(path=...) or "
            f"${ENV_VAR})"
        )
    return _download(UJI_URL, target)


def resolve_uji_path(
    path: str | os.PathLike | None = None,
    *,
    cache_dir: str | os.PathLike | None = None,
    download: bool = True,
) -> tuple[Path, str]:
    """The UJI file :func:`load_uji` reads, and how it was found (``"path"``, ``"$DMPPLUS_UJI"``, ...).

    1. ``path``, when given (``FileNotFoundError`` if it is missing);
    2. the file named by ``$DMPPLUS_UJI``, when set (``FileNotFoundError`` if missing);
    3. the shared subset, :func:`default_subset_path`;
    4. the full file in the cache (``cache_dir`` or :func:`default_cache_dir`);
    5. the full file downloaded into the cache, when ``download`` is true.
    """
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise FileNotFoundError(f"no UJI pen-characters file at {str(p)!r}")
        return p, "path"
    env = os.environ.get(ENV_VAR)
    if env:
        if not Path(env).is_file():
            raise FileNotFoundError(
                f"${ENV_VAR} names a UJI pen-characters file that does not exist: looked for {env!r}"
            )
        return Path(env), f"${ENV_VAR}"
    subset = default_subset_path()
    if subset is not None:
        return subset, "shared subset"
    return full_dataset_path(cache_dir, download=download), "cache or download (full dataset)"


def load_uji(
    path: str | os.PathLike | None = None,
    *,
    cache_dir: str | os.PathLike | None = None,
    download: bool = True,
    drop_duplicates: bool = True,
) -> list[UJISample]:
    """Samples of the UJI Pen Characters v2 data, from the first source that exists.

    The search order is :func:`resolve_uji_path`'s.
    """
    if path is not None:
        return read_uji(path, drop_duplicates=drop_duplicates)
    found, _ = resolve_uji_path(None, cache_dir=cache_dir, download=download)
    return read_uji(found, drop_duplicates=drop_duplicates)
