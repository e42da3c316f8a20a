"""The one error type of :mod:`runio`."""

from __future__ import annotations

__all__ = ["RunError", "Terminated"]


class RunError(ValueError):
    """A run was refused or could not place its outputs; the message says what, where and why."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, delivered like Ctrl-C so every ``with RunFolder`` cleans up on the way out."""
