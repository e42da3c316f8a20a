"""A run's output folder: lock, pre-flight checks, staging, and the journalled swap of the whole set.

Layout inside ``--out`` while a run is active (every name of the machinery starts with ``.runio``;
nothing else in the folder is ours, see :func:`visible_entries`)::

    .runio.lock                 flock held by the running process (pid, host, run id inside)
    .runio-stage-<id>/          this run's outputs, written by the work (``RunFolder.path``)
    .runio-commit-<id>/         the staged set once complete: the commit point (journal.json inside)
    .runio-old-<id>/            the previous set while it is being replaced

Commit (``__exit__`` without an exception): chmod every staged file to :data:`FILE_MODE`, write
``run.json`` (run id, command, times, sha256 of every file) and the journal into the staging
folder, rename it to ``.runio-commit-<id>`` (atomic: from here the new set wins), move the
previous set into ``.runio-old-<id>`` (with ``overwrite``), move the new entries in (``run.json``
last), delete the old set and the empty commit folder. A process killed anywhere before the
rename leaves the previous set untouched; one killed after it is completed by the next run that
takes the lock (:meth:`RunFolder._recover`), which also removes every other debris of dead runs.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import secrets
import shutil
import signal
import socket
import sys
import threading
import time
from pathlib import Path, PurePosixPath

from .checks import check_free_space
from .errors import RunError, Terminated
from .write import FILE_MODE, write_json

__all__ = ["RunFolder", "FILE_MODE", "MANIFEST", "new_run_id", "visible_entries", "last_outcome"]

PREFIX = ".runio"
LOCK = ".runio.lock"
STAGE = ".runio-stage-"
COMMIT = ".runio-commit-"
OLD = ".runio-old-"
JOURNAL = "journal.json"
#: The set's manifest: run id, command, times, and the size and sha256 of every file.
MANIFEST = "run.json"
#: Room kept free beyond the caller's estimate (manifest, file-system slack).
MARGIN_BYTES = 1 << 20

_state = {"outcome": None}


def reset_outcome() -> None:
    _state["outcome"] = None


def last_outcome() -> str | None:
    """What the last RunFolder that ended with an exception left behind, in words (for cli_main)."""
    return _state["outcome"]


def new_run_id() -> str:
    """``20261215T123456Z-3fa9c1``: UTC start time and 24 random bits (sortable, unique in practice)."""
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()) + "-" + secrets.token_hex(3)


def visible_entries(folder: str | os.PathLike[str]) -> list[str]:
    """The folder's entries that are not the run machinery's (``.runio*``): its results, or anyone's files."""
    return sorted(n for n in os.listdir(folder) if not n.startswith(PREFIX))


def _utc(t: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t))


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


@contextlib.contextmanager
def _signals_deferred():
    """Hold SIGINT/SIGTERM until the block is done (a commit must not stop half-way); re-deliver after."""
    if threading.current_thread() is not threading.main_thread():
        yield []
        return
    pending: list[int] = []
    sigs = (signal.SIGINT, signal.SIGTERM)
    old = {s: signal.signal(s, lambda signum, frame: pending.append(signum)) for s in sigs}
    try:
        yield pending
    finally:
        for s, h in old.items():
            signal.signal(s, h)


class _Lock:
    """An exclusive ``flock`` on ``folder/.runio.lock``; the kernel drops it when the holder dies."""

    def __init__(self, folder: Path):
        self.path = folder / LOCK
        self.fd: int | None = None
        self.stale: dict | None = None

    def acquire(self, run_id: str) -> None:
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, FILE_MODE)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = self._read(fd)
                os.close(fd)
                who = ", ".join(f"{k} {holder[k]}" for k in ("pid", "host", "run_id", "started_utc") if k in holder)
                raise RunError(
                    f"--out {self.path.parent} is in use by another run ({who or 'holder unknown'}); "
                    "wait for it to finish or choose another folder"
                ) from None
            try:  # the holder may have removed the file between our open and our flock: retry
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            previous = self._read(fd)
            if previous:
                self.stale = previous  # a holder that died without releasing: its lock is stale
            os.ftruncate(fd, 0)
            info = {"pid": os.getpid(), "host": socket.gethostname(), "run_id": run_id, "started_utc": _utc(time.time())}
            os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
            self.fd = fd
            return

    @staticmethod
    def _read(fd: int) -> dict:
        try:
            data = os.pread(fd, 4096, 0)
            return json.loads(data) if data.strip() else {}
        except (OSError, ValueError):
            return {"holder": "unreadable lock file"}

    def release(self) -> None:
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)  # while still holding it: a waiter re-checks the inode
        os.close(self.fd)
        self.fd = None


class RunFolder:
    """Own ``out`` for one run: lock it, check it, stage the outputs, swap them in as a whole on success.

    ``overwrite`` lets the run replace a non-empty folder's contents (at the commit, as a whole);
    ``expected_bytes`` is the caller's estimate of its outputs' size, checked against the free space
    before any work. ``run.id`` goes into the run's metrics; ``run.path(name)`` is where a file of
    the set is written; ``run.dir`` is the staging folder for code that writes a folder.
    """

    def __init__(self, out: str | os.PathLike[str], *, overwrite: bool = False, expected_bytes: float = 0,
                 flag: str = "--out", command: list[str] | None = None):
        if isinstance(out, (str, os.PathLike)):
            text = os.fspath(out)
        else:
            raise RunError(f"{flag} must be a folder path; got {type(out).__name__}")
        if not isinstance(text, str) or not text.strip():
            raise RunError(f"{flag} is empty; expected a folder path such as out/run1")
        if not (isinstance(expected_bytes, (int, float)) and expected_bytes >= 0):
            raise RunError(f"expected_bytes must be a number >= 0; got {expected_bytes!r}")
        self.flag = flag
        self.out = Path(text)
        self.overwrite = bool(overwrite)
        self.expected_bytes = float(expected_bytes)
        self.command = list(getattr(sys, "orig_argv", sys.argv) if command is None else command)
        self.id = new_run_id()
        self.dir = self.out / f"{STAGE}{self.id}"
        self.manifest: dict | None = None
        self._lock: _Lock | None = None
        self._created = False
        self._created_dirs: list[Path] = []
        self._t0 = time.time()

    # ------------------------------------------------------------------ enter
    def __enter__(self) -> "RunFolder":
        _state["outcome"] = None
        self._check_name()
        self._make_folder()
        try:
            self._lock = _Lock(self.out)
            try:
                self._lock.acquire(self.id)
            except OSError as exc:
                raise RunError(f"{self.flag} {self.out} is not writable: {exc.strerror or exc}") from None
            if self._lock.stale:
                s = self._lock.stale
                print(f"note: took over the stale lock of a run that is no longer running "
                      f"(pid {s.get('pid', '?')}, run {s.get('run_id', '?')})", file=sys.stderr)
            self._recover()
            left = visible_entries(self.out)
            if left and not self.overwrite:
                shown = ", ".join(left[:4]) + (", ..." if len(left) > 4 else "")
                raise RunError(f"{self.flag} {self.out} is not empty ({shown}); choose another folder or pass "
                               "--overwrite to replace its contents with this run's")
            check_free_space(self.out, self.expected_bytes + MARGIN_BYTES, what="this run's outputs")
            try:
                self.dir.mkdir()
                probe = self.dir / ".probe"
                probe.write_bytes(b"0")
                probe.unlink()
            except OSError as exc:
                raise RunError(f"{self.flag} {self.out} is not writable: {exc.strerror or exc}") from None
        except BaseException:
            self._release()
            raise
        return self

    def _check_name(self) -> None:
        out = self.out
        try:
            resolved = out.resolve()
            cwd = Path.cwd().resolve()
        except (OSError, RuntimeError) as exc:
            raise RunError(f"{self.flag} {out}: cannot resolve the path ({exc})") from None
        if resolved == Path(resolved.anchor) or resolved == Path.home().resolve() or resolved in (cwd, *cwd.parents):
            raise RunError(f"{self.flag} {out} is {resolved}, the current folder, one of its parents, your home "
                           "or the root; a run replaces its folder's contents, so give it a folder of its own "
                           "such as out/run1")
        if out.exists() and not out.is_dir():
            raise RunError(f"{self.flag} {out} exists and is not a folder")

    def _make_folder(self) -> None:
        missing = [p for p in (self.out, *self.out.parents) if not p.exists()]
        try:
            self.out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise RunError(f"{self.flag} {self.out}: cannot create the folder: {exc.strerror or exc}"
                           + (f" ({exc.filename})" if exc.filename and str(exc.filename) != str(self.out) else "")) from None
        self._created_dirs = [p for p in missing if p.is_dir()]  # innermost first
        self._created = bool(self._created_dirs)

    # ------------------------------------------------------------------ use
    def path(self, name: str | os.PathLike[str]) -> Path:
        """Where the output ``name`` (relative, e.g. ``"metrics.json"`` or ``"figs/a.png"``) is written."""
        rel = PurePosixPath(os.fspath(name))
        if rel.is_absolute() or not rel.parts or ".." in rel.parts or rel.parts[0].startswith(PREFIX) \
                or str(rel) == MANIFEST:
            raise RunError(f"output name {os.fspath(name)!r} must be a relative path inside the run folder, "
                           f"not starting with {PREFIX!r} and not {MANIFEST!r}")
        p = self.dir / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def final_path(self, name: str) -> Path:
        """Where ``name`` will be once the run has committed (for messages)."""
        return self.out / name

    # ------------------------------------------------------------------ exit
    def __exit__(self, typ, exc, tb) -> bool:
        try:
            if typ is None:
                try:
                    with _signals_deferred() as pending:
                        self._commit()
                except BaseException:
                    _remove(self.dir)  # gone already after the commit point (renamed)
                    _state["outcome"] = f"nothing replaced in {self.out}"
                    raise
                if pending:
                    _state["outcome"] = f"the outputs in {self.out} were complete and kept"
                    raise KeyboardInterrupt if pending[0] == signal.SIGINT else Terminated
            else:
                with _signals_deferred():
                    _remove(self.dir)
                    prev = visible_entries(self.out) if self.out.is_dir() else []
                _state["outcome"] = (f"nothing written; the previous results in {self.out} are untouched" if prev
                                     else "nothing written")
        finally:
            self._release()
        return False

    def _release(self) -> None:
        if self._lock is not None:
            self._lock.release()
            self._lock = None
        if self._created:  # a run that made the folder and left nothing in it removes it again
            for d in self._created_dirs:
                with contextlib.suppress(OSError):
                    d.rmdir()

    def _commit(self) -> None:
        files = {}
        entries = sorted(os.listdir(self.dir))
        for root, dirs, names in os.walk(self.dir):
            dirs.sort()
            names.sort()
            for d in dirs:
                os.chmod(os.path.join(root, d), 0o755)
            for n in names:
                p = Path(root, n)
                if p.is_symlink():
                    continue
                os.chmod(p, FILE_MODE)
                rel = p.relative_to(self.dir).as_posix()
                files[rel] = {"bytes": p.stat().st_size, "sha256": _sha256(p)}
        now = time.time()
        self.manifest = {
            "run_id": self.id,
            "command": self.command,
            "cwd": os.getcwd(),
            "started_utc": _utc(self._t0),
            "finished_utc": _utc(now),
            "wall_time_s": round(now - self._t0, 3),
            "files": files,
        }
        write_json(self.dir / MANIFEST, self.manifest)
        entries.append(MANIFEST)  # moved last: a run.json in place means the set is complete
        write_json(self.dir / JOURNAL, {"run_id": self.id, "overwrite": self.overwrite, "entries": entries})
        if not self.overwrite:
            clash = [n for n in entries if os.path.lexists(self.out / n)]
            if clash:
                raise RunError(f"{self.flag} {self.out} gained {', '.join(clash)} during the run (another program "
                               "wrote there); nothing replaced, pass --overwrite to replace")
        cdir = self.out / f"{COMMIT}{self.id}"
        os.rename(self.dir, cdir)  # the commit point
        try:
            _roll_forward(self.out, cdir)
        except OSError as exc:
            raise RunError(f"{self.flag} {self.out}: the outputs are complete but could not all be moved into "
                           f"place ({exc.strerror or exc}: {exc.filename}); the next run on this folder finishes "
                           f"the move (they are in {cdir.name})") from None

    def _recover(self) -> None:
        """Under the lock: finish an interrupted commit, remove every other run's debris."""
        names = os.listdir(self.out)
        for n in sorted(n for n in names if n.startswith(COMMIT)):
            try:
                _roll_forward(self.out, self.out / n)
            except (OSError, ValueError) as exc:
                raise RunError(f"{self.flag} {self.out}: cannot finish the interrupted commit in {n} "
                               f"({exc}); move or remove it by hand") from None
        for n in os.listdir(self.out):
            if n.startswith((STAGE, OLD)):
                _remove(self.out / n)


def _roll_forward(out: Path, cdir: Path) -> None:
    """Complete a commit from ``cdir`` (idempotent: a kill anywhere inside is resumed by calling it again)."""
    journal_path = cdir / JOURNAL
    if not journal_path.exists():  # every entry was moved; only the journal's removal was left
        with contextlib.suppress(OSError):
            cdir.rmdir()
        return
    journal = json.loads(journal_path.read_text(encoding="utf-8"))
    entries = journal["entries"]
    remaining = [n for n in entries if os.path.lexists(cdir / n)]
    moved = set(entries) - set(remaining)
    old = out / f"{OLD}{journal['run_id']}"
    if journal["overwrite"] and remaining:
        old.mkdir(exist_ok=True)
        for n in visible_entries(out):
            if n not in moved:  # everything but the new set's entries already in place is the old set
                os.rename(out / n, old / n)
    for n in remaining:
        os.replace(cdir / n, out / n)
    _remove(old)
    journal_path.unlink()
    with contextlib.suppress(OSError):
        cdir.rmdir()
    if cdir.exists():  # something unexpected is left inside: keep it visible to the user, not silently lost
        raise OSError(errno.ENOTEMPTY, "the commit folder still holds files", str(cdir))
