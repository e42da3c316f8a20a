"""Saving and loading fitted models as versioned plain-data JSON.

Floats are written with Python's shortest round-trip representation, so a save/load round trip
is bit-identical. Writes go to a temporary file in the target directory and are renamed into
place, so a failed write never leaves a half-written model behind.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from .errors import DMPError

FORMAT = "dmpplus-model"
VERSION = 1
_ARRAYS = ("centers", "widths", "weights", "biases", "start", "goal", "z0")
_SCALARS = {"t0": float, "dt": float, "duration": float, "n_samples": int, "one_dim": bool}
#: Written only when present: what an update adds.
_OPTIONAL = {"updated_kernels": np.int64, "spring_offset": float, "goal_velocity": float}
#: Loaders of further model kinds in the same format, registered by the modules defining them
#: (``dmpplus.rhythmic``), so this module never imports them: ``kind -> loader(data, source, expected)``.
_KIND_LOADERS: dict[str, Any] = {}


def register_kind(kind: str, loader) -> None:
    """Let :func:`load_model` read files of ``kind`` with ``loader(data, source, expected)``."""
    _KIND_LOADERS[kind] = loader


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and :func:`os.replace`."""
    path = Path(path)
    if path.is_dir():
        raise DMPError(f"cannot write to {path}: it is a directory; expected a file path")
    if not path.parent.exists():
        raise DMPError(f"cannot write to {path}: directory {path.parent} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes files owner-only
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def model_to_dict(model) -> dict[str, Any]:
    s = model._require_fitted("save")
    state: dict[str, Any] = {}
    for k in _ARRAYS:
        state[k] = None if s.get(k) is None else s[k].tolist()
    for k, typ in _SCALARS.items():
        state[k] = typ(s[k])
    for k in _OPTIONAL:
        if s.get(k) is not None:
            state[k] = np.asarray(s[k]).tolist()
    return {"format": FORMAT, "version": VERSION, "kind": model.kind, "params": model._hyper(), "state": state}


def save_model(model, path) -> None:
    text = json.dumps(model_to_dict(model), allow_nan=False)
    atomic_write_text(path, text)


def model_from_dict(data: Any, source: str, expected=None):
    from .model import DMP, DMPPlus

    kinds = {"DMP": DMP, "DMPPlus": DMPPlus}
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise DMPError(f"{source} is not a dmpplus model file (expected a JSON object with format {FORMAT!r})")
    if data.get("version") != VERSION:
        raise DMPError(f"{source} has model format version {data.get('version')!r}; this dmpplus reads version {VERSION}")
    kind = data.get("kind")
    if isinstance(kind, str) and kind in _KIND_LOADERS:
        return _KIND_LOADERS[kind](data, source, expected)
    if kind not in kinds:
        raise DMPError(f"{source} holds a model of unknown kind {kind!r}; expected one of {sorted([*kinds, *_KIND_LOADERS])}")
    cls = kinds[kind]
    if expected is not None and cls is not expected:
        raise DMPError(f"{source} holds a {kind} model; use {kind}.load() or dmpplus.load() instead of {expected.__name__}.load()")
    try:
        model = cls(**data["params"])
        raw = data["state"]
        state: dict[str, Any] = {}
        for k in _ARRAYS:
            state[k] = None if raw[k] is None else np.asarray(raw[k], dtype=float)
        for k, typ in _SCALARS.items():
            state[k] = typ(raw[k])
        for k, typ in _OPTIONAL.items():
            if raw.get(k) is not None:
                state[k] = np.asarray(raw[k], dtype=typ)
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise DMPError(f"{source} is a corrupted {kind} model file: {type(exc).__name__}: {exc}") from None
    _check_state(state, cls, kind, source)
    model._state = state
    return model


def _check_state(state: dict, cls, kind: str, source: str) -> None:
    """Refuse a state that could not have been written by :func:`save_model`."""

    def bad(why: str):
        raise DMPError(f"{source} is a corrupted {kind} model file: {why}")

    for k in ("centers", "widths", "weights", "start", "goal", "z0"):
        if state[k] is None:
            bad(f"{k!r} is missing")
    if cls._has_bias and state["biases"] is None:
        bad("'biases' is missing")
    arrays = [k for k in (*_ARRAYS, *_OPTIONAL) if state.get(k) is not None]
    for k in arrays:
        if not np.all(np.isfinite(state[k])):
            bad(f"{k!r} holds non-finite values")
    n = state["centers"].shape
    w = state["weights"]
    if len(n) != 1 or state["widths"].shape != n or w.ndim != 2 or w.shape[0] != n[0]:
        bad("parameter shapes disagree")
    if state.get("biases") is not None and state["biases"].shape != w.shape:
        bad("parameter shapes disagree")
    d = w.shape[1]
    for k in ("start", "goal", "z0", "spring_offset", "goal_velocity"):
        if state.get(k) is not None and state[k].shape != (d,):
            bad(f"{k!r} must have {d} entries, like the weights")
    if state["one_dim"] and d != 1:
        bad("marked one-dimensional but holds several dimensions")
    if not (state["dt"] > 0 and state["duration"] > 0 and state["n_samples"] >= 2):
        bad("dt, duration and n_samples must be positive")
    if np.any(state["widths"] <= 0) or np.any(np.diff(state["centers"]) >= 0):
        bad("widths must be positive and centres decreasing")


def _no_constants(name: str):
    raise ValueError(f"{name} is not allowed in a model file")


def load_model(path, expected=None):
    """Read a model file; ``expected`` (a class) refuses files of another kind."""
    path = Path(path)
    if not path.is_file():
        raise DMPError(f"no model file at {path}")
    try:
        data = json.loads(path.read_text(encoding="utf-8"), parse_constant=_no_constants)
    except (UnicodeDecodeError, ValueError) as exc:
        raise DMPError(f"{path} is not a readable dmpplus model file (invalid JSON: {exc})") from None
    return model_from_dict(data, str(path), expected)
