"""Exceptions and warnings raised by :mod:`dmpplus`."""

from __future__ import annotations


class DMPError(ValueError):
    """Bad input or misuse of a movement primitive.

    The message says what was wrong and what was expected.
    """


class DMPWarning(UserWarning):
    """A numerical fallback was taken (for example a degenerate kernel)."""
