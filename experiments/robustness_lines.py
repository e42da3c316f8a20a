"""The episode lines of the robustness study (``episodes.jsonl`` and the journal) and what ``--resume`` trusts.

An episode's line is one JSON object, written by :func:`episode_line` (strict JSON, sorted keys,
one ``\\n``). ``--resume`` reads the previous set's ``episodes.jsonl`` and the journal of an
interrupted study through :func:`read_episodes`, which checks every line and refuses
(:class:`ExperimentError`, one line naming the file and the line number) anything it cannot
trust: bytes that are not UTF-8, a line longer than ``MAX_LINE_BYTES``, text that is not JSON,
NaN or infinite numbers, nesting too deep to parse, a value that is not an object, a line of
another study (version, seed, plant, control), an ``index`` that is missing, not an integer,
negative or beyond ``--episodes``, the same index twice, a missing or unknown ``status``, drawn
parameters that are not those of ``(seed, index)``, metrics that are not finite numbers, claims
that do not follow from the metrics. The one line it forgives is a torn last line (no final
newline, not JSON: the write an interrupt cut short); that episode runs again.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from .claims import claims_of
from .common import ExperimentError
from .figure_eight import METHODS
from .robustness_episode import STUDY_VERSION, draw_episode, drawn_parameters

#: an episode's line is ~3 kB; anything much longer is not one
MAX_LINE_BYTES = 1 << 20
#: a file of episode lines larger than this is refused before it is read (~3 kB x 64k episodes)
MAX_FILE_BYTES = 256 << 20
#: the per-method metrics a finished episode must carry (what the summary reads)
METRICS = ("drawn_mse_m2", "cartesian_mse_m2", "drawn_rms_mm", "shape_rms_mm", "contact_fraction")
#: integers this large are not the counts and seeds of an episode (and floats above 2**53 are inexact)
MAX_INT = 2**53


class _Untrusted(ValueError):
    """What is wrong with one line (without its file and line number)."""


def episode_line(rec: dict) -> str:
    """The line of ``episodes.jsonl`` for the episode ``rec``: strict JSON, sorted keys, one newline."""
    return json.dumps(rec, allow_nan=False, sort_keys=True) + "\n"


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise _Untrusted(f"number {text[:40]} is not finite")
    return value


def _no_constant(name: str):
    raise _Untrusted(f"the line holds {name}, which is not a JSON number")


def _parse(raw: bytes):
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _Untrusted(f"the line is not UTF-8 text (byte {exc.start + 1})") from None
    try:
        return json.loads(text, parse_float=_finite_float, parse_constant=_no_constant)
    except RecursionError:
        raise _Untrusted("the line is nested too deeply to be an episode") from None
    except json.JSONDecodeError as exc:
        raise _Untrusted(f"the line is not JSON ({exc.msg} at column {exc.colno})") from None
    except ValueError as exc:  # an integer of more digits than Python converts
        raise _Untrusted(f"the line is not an episode's JSON ({exc})") from None


def _short(x) -> str:
    """``repr(x)``, cut to a readable length (a hostile line may hold megabytes in one field)."""
    text = repr(x)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and abs(x) < MAX_INT


def _is_number(x) -> bool:
    return _is_int(x) or (isinstance(x, float) and math.isfinite(x))


def _number(d: dict, key: str, where: str, lo: float | None = None, hi: float | None = None) -> float:
    x = d.get(key) if isinstance(d, dict) else None
    if not _is_number(x):
        raise _Untrusted(f"{where}{key} is {_short(x)}; expected a finite number")
    if (lo is not None and x < lo) or (hi is not None and x > hi):
        raise _Untrusted(f"{where}{key} is {_short(x)}; expected a number in [{lo}, {hi}]")
    return x


def _object(d, key: str, where: str = "") -> dict:
    x = d.get(key)
    if not isinstance(x, dict):
        raise _Untrusted(f"{where}{key} is {type(x).__name__ if x is not None else 'missing'}; expected an object")
    return x


def check_episode(rec, seed: int, plant: str, control: str, episodes: int) -> dict:
    """``rec`` if it is a line of this study that ``--resume`` can keep, else :class:`_Untrusted` saying why."""
    if not isinstance(rec, dict):
        raise _Untrusted(f"the line holds a JSON {type(rec).__name__}, not an object (one episode per line)")
    drawn = rec.get("drawn")
    want = {"version": STUDY_VERSION, "seed": seed, "plant_preset": plant}
    got = {key: rec.get(key) for key in want}
    got_control = drawn.get("control") if isinstance(drawn, dict) else None
    if any(type(got[k]) is not type(want[k]) or got[k] != want[k] for k in want) or got_control != control:
        raise _Untrusted(f"the line belongs to another study ({_short(got)}, control {_short(got_control)}); expected {want}, control "
                         f"{control!r}: --resume continues a study with the same --seed, --plant and --control")
    index = rec.get("index")
    if not _is_int(index):
        raise _Untrusted(f"index is {_short(index)}; expected an episode index, an integer >= 0")
    if index < 0:
        raise _Untrusted(f"index {index} is negative; expected an episode index >= 0")
    if index >= episodes:
        raise _Untrusted(f"index {index} is beyond this study's --episodes {episodes} (indices 0 to {episodes - 1}); "
                         f"pass --episodes {index + 1} or more to continue it")
    status = rec.get("status")
    if status not in ("ok", "failed"):
        raise _Untrusted(f"status is {_short(status)}; expected 'ok' or 'failed'")
    if drawn != drawn_parameters(draw_episode(seed, index, plant, control)[0]):
        raise _Untrusted(f"the drawn parameters are not those of episode {index} of seed {seed} (an edited line?)")
    timing = _object(rec, "timing")
    _number(timing, "wall_s", "timing.", lo=0)
    if "cpu_s" in timing:
        _number(timing, "cpu_s", "timing.", lo=0)
    rtf = timing.get("drawing_realtime_factor")
    if not (isinstance(rtf, list) and all(_is_number(v) for v in rtf)):
        raise _Untrusted("timing.drawing_realtime_factor is not a list of finite numbers")
    error = rec.get("error")
    if status == "failed":
        if not isinstance(error, str):
            raise _Untrusted(f"a failed episode's error is {_short(error)}; expected its message")
        return rec
    if error is not None:
        raise _Untrusted(f"a finished episode's error is {_short(error)}; expected null")
    methods = _object(rec, "methods")
    for m in METHODS:
        metrics = _object(methods, m, "methods.")
        for key in METRICS:
            _number(metrics, key, f"methods.{m}.", lo=0, hi=1 if key == "contact_fraction" else None)
        for key in ("drawn_mse_m2", "cartesian_mse_m2"):  # the claims' ratios divide by them
            if metrics[key] <= 0:
                raise _Untrusted(f"methods.{m}.{key} is {metrics[key]!r}; expected a positive number")
    if rec.get("claims") != claims_of(methods):
        raise _Untrusted("claims do not follow from the methods' drawn MSE (an edited line?)")
    return rec


def _lines(path: Path) -> list[tuple[int, bytes, bool]]:
    """``(line number, bytes, ends with a newline)`` of every non-blank line of ``path``."""
    try:
        size = path.stat().st_size
        if not path.is_file():
            raise ExperimentError(f"{path} is not a file; expected episode lines (--resume)")
        if size > MAX_FILE_BYTES:
            raise ExperimentError(f"{path} is {size} bytes, more than {MAX_FILE_BYTES} (--resume refuses it)")
        data = path.read_bytes()
    except OSError as exc:
        raise ExperimentError(f"--resume cannot read {path}: {exc.strerror or exc}") from None
    pieces = data.split(b"\n")
    out = []
    for k, raw in enumerate(pieces):
        if raw.strip(b" \t\r"):
            out.append((k + 1, raw, k < len(pieces) - 1))
    return out


def read_episodes(path: Path, seed: int, plant: str, control: str, episodes: int) -> dict[int, tuple[int, dict]]:
    """The episodes in ``path`` by index, as ``{index: (line number, line)}``, every line checked.

    A missing file holds none. Any line that cannot be trusted is an :class:`ExperimentError` naming
    ``path`` and its line number; a torn last line (no newline, not JSON) is left out (it runs again).
    """
    done: dict[int, tuple[int, dict]] = {}
    if not path.exists() and not path.is_symlink():
        return done
    for lineno, raw, complete in _lines(path):
        try:
            if len(raw) > MAX_LINE_BYTES:
                raise _Untrusted(f"the line is {len(raw)} bytes long, more than an episode's line can be ({MAX_LINE_BYTES})")
            try:
                rec = _parse(raw)
            except _Untrusted:
                if not complete:
                    continue  # the write of the last episode was cut short: it runs again
                raise
            check_episode(rec, seed, plant, control, episodes)
            if rec["index"] in done:
                raise _Untrusted(f"index {rec['index']} appears again (first on line {done[rec['index']][0]})")
        except _Untrusted as exc:
            raise ExperimentError(f"--resume cannot trust {path} line {lineno}: {exc}") from None
        done[rec["index"]] = (lineno, rec)
    return done


def resume_episodes(files: list[Path], seed: int, plant: str, control: str, episodes: int) -> dict[int, dict]:
    """The episodes of every file in ``files`` (the previous set, then the journal), checked, by index.

    The same index in two files must be the same line (the journal starts as a copy of the set).
    """
    out: dict[int, dict] = {}
    where: dict[int, tuple[Path, int]] = {}
    for path in files:
        for index, (lineno, rec) in read_episodes(path, seed, plant, control, episodes).items():
            if index in out and out[index] != rec:
                first, n = where[index]
                raise ExperimentError(f"--resume cannot trust {path} line {lineno}: episode {index} differs from "
                                      f"{first} line {n}")
            out[index] = rec
            where.setdefault(index, (path, lineno))
    return dict(sorted(out.items()))


def count_lines(path: Path | None) -> int:
    """How many newline-terminated, non-blank lines ``path`` holds (0 if none): for messages, not for trust."""
    try:
        return sum(1 for _, _, complete in _lines(path) if complete) if path is not None else 0
    except ExperimentError:
        return 0
