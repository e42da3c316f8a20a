"""Pre-flight checks: resource estimates against stated limits, free space, available memory."""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

from .errors import RunError

__all__ = ["check_limit", "check_free_space", "available_memory_bytes", "format_bytes", "format_seconds"]


def format_bytes(n: float) -> str:
    """``1.5e6 -> '1.5 MB'`` (decimal units, as the ``--max-memory-gb`` flags count)."""
    n = float(n)
    for unit in ("B", "kB", "MB", "GB"):
        if abs(n) < 1000:
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n:.1f} TB"


def format_seconds(s: float) -> str:
    """``4000 -> '4e+03 s (1.1 h)'``: seconds, with minutes, hours or days where that reads better."""
    s = float(s)
    if s >= 2 * 86400:
        return f"{s:.3g} s ({s / 86400:.1f} days)"
    if s >= 3600:
        return f"{s:.3g} s ({s / 3600:.1f} h)"
    if s >= 120:
        return f"{s:.3g} s ({s / 60:.0f} min)"
    return f"{s:.3g} s"


def _fmt(value: float, unit: str) -> str:
    if unit == "bytes":
        return format_bytes(value)
    if unit == "s":
        return format_seconds(value)
    return f"{value:.3g} {unit}".rstrip()


def check_limit(what: str, estimate: float, limit: float, *, unit: str, flag: str) -> None:
    """Refuse a request whose ``estimate`` of ``what`` exceeds ``limit`` before any work is done.

    The error names the estimate, the limit and the command-line ``flag`` that raises it, e.g.
    ``this run would need 5e+05 s (5.8 days) of simulated time; the limit is 3.6e+03 s
    (raise it with --max-sim-s)``. ``unit`` is ``"bytes"``, ``"s"`` or any label.
    """
    if not (isinstance(estimate, (int, float)) and math.isfinite(estimate)):
        raise RunError(f"this run's {what} cannot be estimated (got {estimate!r}); check the arguments")
    if not (isinstance(limit, (int, float)) and limit > 0):
        raise RunError(f"{flag} must be a positive number; got {limit!r}")
    if estimate > limit:
        raise RunError(
            f"this run would need {_fmt(estimate, unit)} of {what}; the limit is {_fmt(limit, unit)} "
            f"(raise it with {flag} if you mean it)"
        )


def available_memory_bytes() -> int | None:
    """Memory the kernel says a new allocation can use (``MemAvailable``), or None where unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not on every OS
        return None


def check_free_space(folder: str | os.PathLike[str], need_bytes: float, *, what: str = "the outputs") -> int:
    """Refuse when ``folder``'s file system has fewer than ``need_bytes`` free; returns the free bytes."""
    folder = Path(folder)
    try:
        free = shutil.disk_usage(folder).free
    except OSError as exc:
        raise RunError(f"cannot read the free space of {folder}: {exc.strerror or exc}") from None
    if need_bytes > free:
        raise RunError(
            f"{folder} has {format_bytes(free)} free; {what} need about {format_bytes(need_bytes)}"
            " (free some space or choose another --out)"
        )
    return free
