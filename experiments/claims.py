"""The paper's claims on the figure eight, as ratios of drawn MSE, each named in words with its bound.

``CLAIMS`` holds (key, numerator, denominator, bound): the claim holds on a run when
``drawn_mse_m2[numerator] / drawn_mse_m2[denominator] <= bound``. The same ratios on the
commanded path (``cartesian_mse_m2``: each model's reproduction against the adapted
demonstration, the learning without the robot) are :data:`MEASURES`' other entry.
"""

from __future__ import annotations

#: the paper's claims, as ratios of drawn MSE: (key, numerator, denominator, bound)
CLAIMS = (
    ("update_within_15pct_of_batch_dmpplus", "dmpplus_update", "dmpplus_batch", 1.15),
    ("dmpplus_batch_at_most_half_of_dmp", "dmpplus_batch", "dmp_batch", 0.5),
    ("dmpplus_update_at_most_half_of_dmp", "dmpplus_update", "dmp_batch", 0.5),
)
#: what a claim's ratio compares: the ink (the claims as scored) or the commanded path (the learning alone)
MEASURES = {"drawn_mse_m2": "drawn MSE", "cartesian_mse_m2": "commanded MSE"}
#: short names of the methods in the claims' words
METHOD_WORDS = {"dmpplus_update": "DMP+ update", "dmpplus_batch": "DMP+ batch", "dmp_batch": "DMP batch"}


def _measure(measure: str) -> str:
    if measure not in MEASURES:
        raise KeyError(f"unknown measure {measure!r}; expected one of {list(MEASURES)}")
    return MEASURES[measure]


def claim_words(key: str, measure: str = "drawn_mse_m2") -> str:
    """Claim ``key`` in words with its bound, e.g. ``DMP+ update <= 1.15 x DMP+ batch (drawn MSE)``."""
    words = _measure(measure)
    for k, num, den, bound in CLAIMS:
        if k == key:
            return f"{METHOD_WORDS[num]} <= {bound:g} x {METHOD_WORDS[den]} ({words})"
    raise KeyError(f"unknown claim {key!r}; expected one of {[c[0] for c in CLAIMS]}")


def claims_of(methods: dict, measure: str = "drawn_mse_m2") -> dict:
    """For each claim of ``CLAIMS``: the ratio of ``measure`` and whether it is within the bound.

    ``methods[name][measure]`` is each method's MSE (m^2): by default the drawn one (the claims as
    scored), ``"cartesian_mse_m2"`` the commanded path's.
    """
    _measure(measure)
    out = {}
    for name, num, den, bound in CLAIMS:
        ratio = methods[num][measure] / methods[den][measure]
        out[name] = {"ratio": float(ratio), "bound": bound, "holds": bool(ratio <= bound)}
    return out
