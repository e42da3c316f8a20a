"""Atomic file writing: a temporary file in the target directory, then ``os.replace``.

Every file gets :data:`runio.FILE_MODE`, the one mode of the project's outputs (``runio`` is the
output policy shared with ``experiments``; it imports neither ``sim`` nor ``dmpplus``).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Callable

import numpy as np

from runio.write import atomic_write as _runio_atomic_write

__all__ = ["atomic_write", "write_json_atomic", "write_npz_atomic"]


def atomic_write(path: str | os.PathLike[str], write: Callable[[Any], None], *, binary: bool = True) -> Path:
    """Write ``path`` atomically (:func:`runio.write.atomic_write`), making its folder first."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return _runio_atomic_write(path, write, binary=binary)


def _strict(obj: Any) -> Any:
    """JSON-safe copy: numpy scalars to Python, non-finite floats to None (strict JSON has no NaN)."""
    if isinstance(obj, dict):
        return {str(k): _strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_strict(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _strict(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    return obj


def write_json_atomic(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented strict JSON (NaN/inf become null), atomically."""
    text = json.dumps(_strict(obj), indent=2, sort_keys=True, allow_nan=False)
    return atomic_write(path, lambda f: f.write(text + "\n"), binary=False)


def write_npz_atomic(path: str | os.PathLike[str], **arrays: np.ndarray) -> Path:
    """Write arrays to an uncompressed ``.npz``, atomically."""
    return atomic_write(path, lambda f: np.savez(f, **arrays))
