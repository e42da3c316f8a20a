"""What every model class shares, whatever its phase: meta-parameters, repr, copy, training times.

A subclass defines ``_hyper()`` (its constructor options), ``is_fitted`` and ``_require_fitted(what)``
(the learned state, with ``t0``, ``dt`` and ``n_samples``).
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np


class ModelCommon:
    @property
    def training_times(self) -> np.ndarray:
        """The demonstration's (uniform) sample times, seconds."""
        s = self._require_fitted("training_times")
        return s["t0"] + np.arange(s["n_samples"]) * s["dt"]

    def get_params(self) -> dict[str, Any]:
        """Meta-parameters (what you choose), as keyword arguments of the constructor."""
        return self._hyper()

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={val!r}" for k, val in self._hyper().items())
        return f"{type(self).__name__}({args})" + ("" if self.is_fitted else " [not fitted]")

    def copy(self):
        """A deep copy (learned parameters included)."""
        return copy.deepcopy(self)
