"""Input checks shared by the public entry points.

Arrays of samples are ``(P, D)``: P samples, D dimensions; a 1-D ``(P,)`` array is one dimension.
"""

from __future__ import annotations

import functools
import inspect
import numbers

import numpy as np

from .errors import DMPError

#: Relative spread of time steps above which a grid counts as non-uniform.
UNIFORM_RTOL = 1e-6


def positive_float(value, name: str) -> float:
    """Return ``value`` as a finite float > 0, or raise :class:`DMPError`."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise DMPError(f"{name} must be a positive number; got {value!r} of type {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise DMPError(f"{name} must be a finite number > 0; got {value!r}")
    return value


def nonnegative_float(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise DMPError(f"{name} must be a number >= 0; got {value!r} of type {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value) or value < 0.0:
        raise DMPError(f"{name} must be a finite number >= 0; got {value!r}")
    return value


def kernel_count(value, name: str = "n_kernels", minimum: int = 2) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise DMPError(f"{name} must be an integer >= {minimum}; got {value!r} of type {type(value).__name__}")
    if int(value) < minimum:
        raise DMPError(f"{name} must be an integer >= {minimum}; got {int(value)}")
    return int(value)


def finite_array(a, name: str) -> np.ndarray:
    """``a`` as a float array of real numbers, all finite; booleans, complex numbers, strings refused."""
    try:
        raw = np.asarray(a)
    except (TypeError, ValueError) as exc:
        raise DMPError(f"{name} must be an array of real numbers; could not convert: {exc}") from None
    if raw.dtype.kind not in "iuf":
        what = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes", "O": "Python objects",
                "M": "datetimes", "m": "timedeltas", "V": "structured records"}.get(raw.dtype.kind, str(raw.dtype))
        raise DMPError(
            f"{name} must be an array of real numbers (int or float); got {what} (dtype {raw.dtype}"
            + (", e.g. a ragged nested list" if raw.dtype.kind == "O" else "") + ")"
        )
    arr = raw.astype(float, copy=False)
    if arr.size and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        idx = ", ".join(str(int(i)) for i in bad)
        raise DMPError(f"{name} must be finite; {name}[{idx}] = {arr[tuple(bad)]!r}")
    return arr


def time_vector(t, name: str = "t", min_samples: int = 3) -> np.ndarray:
    """A 1-D, finite, strictly increasing time vector with at least ``min_samples`` entries."""
    t = finite_array(t, name)
    if t.ndim != 1:
        raise DMPError(f"{name} must be a 1-D array of times in seconds, shape (P,); got shape {t.shape}")
    if t.shape[0] < min_samples:
        raise DMPError(f"{name} needs at least {min_samples} samples; got {t.shape[0]}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0)) + 1
        raise DMPError(
            f"{name} must be strictly increasing; {name}[{k}] = {t[k]!r} <= {name}[{k - 1}] = {t[k - 1]!r}"
        )
    return t


def is_uniform(t: np.ndarray) -> bool:
    dt = np.diff(t)
    mean = (t[-1] - t[0]) / (t.shape[0] - 1)
    return bool(np.max(np.abs(dt - mean)) <= UNIFORM_RTOL * mean)


def require_uniform(t: np.ndarray, name: str = "t") -> float:
    """Return the time step of a uniform grid, or raise :class:`DMPError`."""
    if not is_uniform(t):
        dt = np.diff(t)
        raise DMPError(
            f"{name} must be uniformly spaced (the targets of eq. (7) use finite differences); "
            f"time steps range from {dt.min():.6g} s to {dt.max():.6g} s. "
            "Resample first, e.g. t, y = dmpplus.resample_uniform(t, y)"
        )
    return (t[-1] - t[0]) / (t.shape[0] - 1)


def samples(y, n_samples: int, name: str = "y") -> tuple[np.ndarray, bool]:
    """Return ``y`` as ``(P, D)`` and whether it was given 1-D."""
    y = finite_array(y, name)
    if y.ndim == 1:
        y2, was_1d = y[:, None], True
    elif y.ndim == 2:
        y2, was_1d = y, False
    else:
        raise DMPError(f"{name} must have shape (P,) or (P, D); got a {y.ndim}-D array of shape {y.shape}")
    if y2.shape[0] != n_samples:
        raise DMPError(f"{name} must have one sample per time: len(t) = {n_samples} but {name} has {y2.shape[0]}")
    if y2.shape[1] < 1:
        raise DMPError(f"{name} must have at least one dimension; got shape {y.shape}")
    return y2, was_1d


def point(value, n_dims: int, name: str) -> np.ndarray:
    """A position of ``n_dims`` dimensions (a scalar is broadcast when ``n_dims == 1``)."""
    arr = finite_array(value, name)
    if arr.ndim == 0 and n_dims == 1:
        return arr.reshape(1)
    if arr.ndim != 1 or arr.shape[0] != n_dims:
        raise DMPError(f"{name} must have {n_dims} dimension(s), like the demonstration; got shape {arr.shape}")
    return arr.copy()


# ---------------------------------------------------------------------------- size limits
#: Working memory one call may allocate (bytes). Estimates above it are refused with DMPError
#: rather than left to fail (MemoryError, swapping, or a crash inside BLAS).
MEMORY_BUDGET = 1 << 30
#: Time one fit may take (seconds), estimated from the rates measured on the project's 2-core
#: machine (see README, "Sizes"). Estimates above it are refused.
TIME_BUDGET = 120.0


#: Cost rates for the estimates, measured on the project's 2-core machine while other jobs ran
#: (so on the slow side): evaluating and accumulating one (sample, kernel) entry of a basis
#: (LWR fit, forcing term), one (sample, column^2) entry of a Gram matrix, and the symmetric
#: eigendecomposition of a 1000 x 1000 Gram matrix (scales with M^3).
SECONDS_PER_BASIS_ENTRY = 5e-8
#: The same for the truncated DMP+ basis, which evaluates only the kernels whose window meets a
#: chunk (measured: P = 200,000, N = 2000, D = 2 fits in 3.5 s, 8.7e-9 s per entry, load 7).
SECONDS_PER_TRUNCATED_ENTRY = 1e-8
SECONDS_PER_GRAM_ENTRY = 2e-10
SECONDS_PER_EIGH_1000 = 1.0
#: No fit of more kernels can meet the time budget: it needs at least N + 2 samples, and each
#: (sample, kernel) pair costs SECONDS_PER_BASIS_ENTRY.
MAX_KERNELS = int(np.sqrt(TIME_BUDGET / SECONDS_PER_BASIS_ENTRY))


def fit_cost(
    n_samples: int, n_kernels: int, n_dims: int, n_params: int | None, truncated: bool = False
) -> tuple[float, float]:
    """Estimated ``(bytes, seconds)`` of a fit; ``n_params`` is the global fit's column count (else LWR)."""
    chunk = 3 * 8.0 * (1 << 22)
    data = 8.0 * n_samples * (4 + 4 * n_dims)  # phase, targets, moment columns
    rate = SECONDS_PER_TRUNCATED_ENTRY if truncated else SECONDS_PER_BASIS_ENTRY
    seconds = rate * n_samples * n_kernels
    n_bytes = data + chunk
    if n_params is not None:
        m = float(n_params)
        n_bytes += 6 * 8.0 * m * m  # Gram, its equilibrated copy, eigenvectors, LAPACK workspace
        seconds = 2 * seconds + SECONDS_PER_GRAM_ENTRY * n_samples * m * m + SECONDS_PER_EIGH_1000 * (m / 1000.0) ** 3
    return n_bytes, seconds


def check_budget(n_bytes: float, what: str, remedy: str, seconds: float | None = None) -> None:
    """Raise :class:`DMPError` if ``what`` would need more than the memory or time budget."""
    if n_bytes > MEMORY_BUDGET:
        raise DMPError(
            f"{what} would need about {n_bytes / 2**20:.0f} MiB of working memory, above the "
            f"{MEMORY_BUDGET / 2**20:.0f} MiB budget; use {remedy}"
        )
    if seconds is not None and seconds > TIME_BUDGET:
        raise DMPError(
            f"{what} would take about {seconds:.0f} s, above the {TIME_BUDGET:.0f} s budget; use {remedy}"
        )


def keyword_checked(fn):
    """Turn a call that does not match ``fn``'s signature (an unknown keyword, too many arguments)
    into a :class:`DMPError` naming what ``fn`` accepts. Costs nothing on a valid call."""
    sig = inspect.signature(fn)
    first = next(iter(sig.parameters), None)

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except TypeError:
            try:
                sig.bind(*args, **kwargs)
            except TypeError as exc:
                params = [p for p in sig.parameters.values() if p.name not in ("self", "cls") and p.kind is not p.VAR_KEYWORD]
                accepted = ", ".join(p.name for p in params) or "no arguments"
                name = fn.__name__
                if first in ("self", "cls") and args:
                    owner = args[0] if isinstance(args[0], type) else type(args[0])
                    name = f"{owner.__name__}.{name}"
                raise DMPError(f"{name}(): {exc}; it accepts: {accepted}") from None
            raise

    return wrapper
