"""The robustness study's report: ``summary.json`` (quantiles, claim fractions, conditions), ``summary.md``, the figure.

``summary.md`` names each claim in words with its bound (:func:`experiments.claims.claim_words`) and
gives the 5 % and 95 % quantiles only from ``MIN_EPISODES_FOR_TAILS`` finished episodes on, with
their ``n``: below that, fewer than one episode lies beyond each, so they describe single episodes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .claims import CLAIMS, claim_words, claims_of
from .colors import method_colors
from .common import ExperimentError, save_figure
from .figure_eight import LABELS, LOBES, METHODS
from .tables import markdown_table

QUANTILES = (0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0)
#: summary.md gives 5 % and 95 % quantiles from this many finished episodes on: with n episodes,
#: 0.05 n of them lie beyond each; below one episode (n < 20) a "tail" quantile is an interpolation
#: between the extreme two episodes, not an estimate of the distribution's tail
MIN_EPISODES_FOR_TAILS = 20
#: line style of each bound in robustness.png (two claims share 0.5)
BOUND_STYLES = {0.5: "--", 1.15: "-."}


# ---------------------------------------------------------------- summary
def _quantiles(x) -> dict:
    x = np.asarray(x, dtype=float)
    return {f"q{int(round(100 * q)):02d}": float(np.quantile(x, q)) for q in QUANTILES} if x.size else {}


def _fractions(recs: list[dict], measure: str = "drawn_mse_m2") -> dict:
    out = {}
    for name, *_ in CLAIMS:
        holds = ([r["claims"][name]["holds"] for r in recs] if measure == "drawn_mse_m2"
                 else [claims_of(r["methods"], measure)[name]["holds"] for r in recs])
        out[name] = {"holds": int(sum(holds)), "of": len(holds), "fraction": float(np.mean(holds)) if holds else None}
    return out


def summarise(episodes: list[dict]) -> dict:
    """Per-method quantiles, claim fractions (over finished episodes; failures counted apart) and conditions."""
    ok = [r for r in episodes if r["status"] == "ok"]
    failed = [r for r in episodes if r["status"] != "ok"]
    methods = {}
    for m in METHODS:
        methods[m] = {
            key: _quantiles([r["methods"][m][key] for r in ok])
            for key in ("drawn_mse_m2", "drawn_rms_mm", "shape_rms_mm", "contact_fraction")
        }
        methods[m]["contact_below_99pct"] = int(sum(r["methods"][m]["contact_fraction"] < 0.99 for r in ok))
    ratios = {name: _quantiles([r["claims"][name]["ratio"] for r in ok]) for name, *_ in CLAIMS}
    commanded = [claims_of(r["methods"], "cartesian_mse_m2") for r in ok]
    conditions = {
        "lobe": {lobe: _fractions([r for r in ok if r["drawn"]["lobe"] == lobe]) for lobe in LOBES},
        "scale": {
            "smaller": _fractions([r for r in ok if r["drawn"]["lobe_scale"] < 1.0]),
            "larger": _fractions([r for r in ok if r["drawn"]["lobe_scale"] > 1.0]),
        },
    }
    not_holding = {
        name: [
            {"index": r["index"], "ratio": r["claims"][name]["ratio"], **{k: r["drawn"][k] for k in ("lobe", "lobe_scale", "duration_s", "hand_lag_s", "hand_tremor_rms_m")}}
            for r in ok if not r["claims"][name]["holds"]
        ]
        for name, *_ in CLAIMS
    }
    errors: dict[str, int] = {}
    for r in failed:
        kind = r["error"].split(":", 1)[0] if r["error"] else "unknown"
        errors[kind] = errors.get(kind, 0) + 1
    rtf = [v for r in ok for v in r["timing"]["drawing_realtime_factor"]]
    return {
        "episodes": len(episodes),
        "finished": len(ok),
        "failed": len(failed),
        "failed_episodes": [{"index": r["index"], "error": r["error"], **r["drawn"]} for r in failed],
        "failure_kinds": errors,
        "claims": _fractions(ok),
        "claim_ratio_quantiles": ratios,
        "claims_commanded": _fractions(ok, "cartesian_mse_m2"),
        "claim_ratio_quantiles_commanded": {name: _quantiles([c[name]["ratio"] for c in commanded]) for name, *_ in CLAIMS},
        "claims_by_condition": conditions,
        "claim_does_not_hold": not_holding,
        "methods": methods,
        "drawing_realtime_factor": _quantiles(rtf),
        "episode_wall_s": _quantiles([r["timing"]["wall_s"] for r in episodes]),
        "episode_cpu_s": _quantiles([r["timing"]["cpu_s"] for r in episodes if "cpu_s" in r["timing"]]),
        "claims_about": "fraction of finished episodes where the drawn-MSE ratio is within the bound: "
        + "; ".join(f"{name}: {claim_words(name)}" for name, *_ in CLAIMS),
        "claims_commanded_about": "the same ratios of the commanded path's MSE (each model's reproduction against "
        "the adapted demonstration): the learning alone, without the robot's own error",
    }


def summary_markdown(summary: dict) -> str:
    """``summary.md``: the claims in words with their bounds, and the ink error per method.

    The 5 % and 95 % quantiles appear from ``MIN_EPISODES_FOR_TAILS`` finished episodes on, headed
    with their ``n``; with fewer, a line says why they are left out.
    """
    n = summary["finished"]
    tails = n >= MIN_EPISODES_FOR_TAILS
    text = (f"{n} of {summary['episodes']} episodes finished, {summary['failed']} failed "
            f"{summary['failure_kinds'] or ''}\n\n")
    if not tails:
        text += (f"The 5 % and 95 % quantiles are not given: {n} finished episode{'s' if n != 1 else ''}, fewer "
                 f"than the {MIN_EPISODES_FOR_TAILS} from which at least one episode lies beyond each, so they would "
                 "describe single episodes rather than the tails (summary.json holds them).\n\n")
    header = ["claim", "holds", "fraction", "median ratio" if tails else f"median ratio (n = {n})"]
    if tails:
        header.append(f"95 % ratio (n = {n})")
    for measure, claims, quantiles in (("drawn_mse_m2", "claims", "claim_ratio_quantiles"),
                                       ("cartesian_mse_m2", "claims_commanded", "claim_ratio_quantiles_commanded")):
        rows = []
        for name, c in summary[claims].items():
            q = summary[quantiles][name]
            row = [claim_words(name, measure), f"{c['holds']} / {c['of']}",
                   f"{c['fraction']:.1%}" if c["fraction"] is not None else "-", f"{q['q50']:.3g}" if q else "-"]
            rows.append(row + ([f"{q['q95']:.3g}" if q else "-"] if tails else []))
        if measure == "cartesian_mse_m2":
            text += ("\nThe same claims on the commanded path (each model's reproduction against the adapted "
                     "demonstration): the learning alone, without the robot's own error.\n\n")
        text += markdown_table(header, rows)
    header = (["method", f"ink RMS 5 % (n = {n}) [mm]", "median", "95 %"] if tails
              else ["method", f"ink RMS median (n = {n}) [mm]"]) + ["max", "min contact"]
    rows = []
    for m in METHODS:
        q = summary["methods"][m]["drawn_rms_mm"]
        c = summary["methods"][m]["contact_fraction"]
        if q:
            rows.append([LABELS[m]] + ([f"{q['q05']:.3f}"] if tails else []) + [f"{q['q50']:.3f}"]
                        + ([f"{q['q95']:.3f}"] if tails else []) + [f"{q['q100']:.3f}", f"{100 * c['q00']:.2f} %"])
    text += "\n" + markdown_table(header, rows)
    return text


# ---------------------------------------------------------------- figure
def figure(episodes: list[dict], path: Path, save=save_figure) -> None:
    """``robustness.png``: ECDFs of the drawn error per method and of the claim ratios, and the
    update / batch ratio by adaptation, each bound a line of its own style (``BOUND_STYLES``) in the
    legend; ``save(fig, path)`` writes it (:func:`experiments.common.save_figure`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import ticker

    ok = [r for r in episodes if r["status"] == "ok"]
    if not ok:
        raise ExperimentError("no episode finished; nothing to plot")

    def ecdf(values) -> tuple[np.ndarray, np.ndarray]:
        """Empirical CDF as step vertices: 0 up to the smallest value, then k/n from the k-th smallest on (n values).

        The leading (x_1, 0) makes the first riser start at 0, as an ECDF does.
        """
        x = np.sort(np.asarray(values, dtype=float))
        return np.concatenate([x[:1], x]), np.arange(len(x) + 1) / len(x)

    col = method_colors()
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    for m in METHODS:
        ax[0].step(*ecdf([r["methods"][m]["drawn_rms_mm"] for r in ok]), where="post", color=col[m], lw=1.6,
                   label=LABELS[m])
    ax[0].set(xscale="log", xlabel="ink RMS error to the adapted demonstration [mm]", ylabel="fraction of episodes",
              title=f"ECDF of the drawn error ({len(ok)} episodes)")

    def plain_log(axis) -> None:
        """1-2-5 ticks in plain numbers on a log axis (its default read "6 x 10^-1")."""
        axis.set_major_locator(ticker.FixedLocator([k * 10.0 ** e for e in range(-4, 3) for k in (1, 2, 5)]))
        axis.set_major_formatter(ticker.FormatStrFormatter("%g"))
        axis.set_minor_formatter(ticker.NullFormatter())

    plain_log(ax[0].xaxis)
    ax[0].margins(x=0.08)  # the last riser clear of the right spine
    # the steps rise from 0 at the bottom across the whole width: the legends go in a band above 1
    headroom = (0.0, 1.36)
    fractions = np.linspace(0.0, 1.0, 6)
    ax[0].set(ylim=headroom, yticks=fractions)
    ax[0].legend(fontsize=8, loc="upper left")
    for (name, num, den, bound), c in zip(CLAIMS, ("C1", "C0", "C3")):
        ax[1].step(*ecdf([r["claims"][name]["ratio"] for r in ok]), where="post", color=c, lw=1.6,
                   label=f"{LABELS[num]} / {LABELS[den]}")
    for bound in sorted({b for *_, b in CLAIMS}):
        ax[1].axvline(bound, color="0.3", ls=BOUND_STYLES.get(bound, ":"), lw=1.1, label=f"bound {bound:g}")
    ax[1].set(xscale="log", xlabel="ratio of drawn MSE", ylabel="fraction of episodes",
              title="ECDF of the claim ratios, with their bounds", ylim=headroom, yticks=fractions)
    plain_log(ax[1].xaxis)
    ax[1].legend(fontsize=7, loc="upper left", ncol=2)
    update_claim, _, _, update_bound = CLAIMS[0]
    for lobe, marker in zip(LOBES, ("o", "s")):
        sel = [r for r in ok if r["drawn"]["lobe"] == lobe]
        ax[2].scatter([r["drawn"]["lobe_scale"] for r in sel], [r["claims"][update_claim]["ratio"] for r in sel],
                      marker=marker, s=22, facecolors="none", edgecolors="C1" if lobe == "right" else "C4", label=f"{lobe} lobe")
    ax[2].axhline(update_bound, color="0.3", ls=BOUND_STYLES.get(update_bound, ":"), lw=1.1,
                  label=f"bound {update_bound:g}")
    ax[2].set(yscale="log", xlabel="lobe scale (redrawn size / original)", ylabel="update / batch DMP+ (drawn MSE)",
              title="Algorithm 1 against batch DMP+, by adaptation")
    plain_log(ax[2].yaxis)
    ax[2].margins(x=0.08, y=0.08)  # the markers clear of the frame (at the default 5 % the end ones sat on it)
    ax[2].legend(fontsize=8)
    failed = len(episodes) - len(ok)
    fig.suptitle(f"Robustness of the figure-eight pipeline: {len(episodes)} episodes, {failed} failed")
    fig.tight_layout()
    save(fig, path)

