"""Shared plumbing for the experiment scripts: atomic writes, figures, tables.

The output policy (lock, staging, the swap of the whole set, exit codes) is :mod:`runio`'s: a
``main()`` wraps its work in ``runio.cli_main`` and writes into ``runio.RunFolder(...).path(name)``.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from runio import FILE_MODE
from runio.write import with_filename


class ExperimentError(RuntimeError):
    """An experiment could not run; the message says which phase failed and why."""


def check_file_target(path, flag: str) -> Path:
    """Check, before any work, that a single output file (``--save-baseline FILE``) can be written."""
    p = Path(path)
    if not str(path).strip():
        raise ExperimentError(f"{flag} is empty; expected a file path")
    if p.is_dir():
        raise ExperimentError(f"{flag} {p} is a folder; expected a file path such as {p / 'baseline.json'}")
    parent = p.resolve().parent
    if not parent.is_dir():
        raise ExperimentError(f"{flag} {p}: folder {p.parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise ExperimentError(f"{flag} {p}: folder {p.parent} is not writable")
    return p


def atomic_write(path, write) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it into place."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, FILE_MODE)  # mkstemp makes files owner-only; every output gets runio's one mode
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise with_filename(exc, path, tmp) from None
        raise


def _jsonable(obj: Any):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path, data: Any) -> None:
    """Write ``data`` as indented JSON, atomically (temp file + rename)."""
    text = json.dumps(_jsonable(data), indent=2, allow_nan=False)
    atomic_write(path, lambda tmp: Path(tmp).write_text(text + "\n", encoding="utf-8"))


def write_text(path, text: str) -> None:
    atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def write_npz(path, **arrays) -> None:
    def w(tmp):
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)

    atomic_write(path, w)


def save_figure(fig, path, dpi: int = 120) -> None:
    """Save a matplotlib figure atomically and close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png", bbox_inches="tight"))
    plt.close(fig)


def markdown_table(header: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def loadavg() -> list[float] | None:
    """The machine's 1/5/15-minute load averages (timings on a shared machine need them beside)."""
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except (AttributeError, OSError):  # pragma: no cover - not on every OS
        return None
