"""The UJI study's report: table2.md, the printed summary, Fig. 6 and Fig. 7."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..common import atomic_write
from .config import FIG7_SPAN, PAPER_TABLE2


def fmt(value: float | None, spec: str = ".4g") -> str:
    return "n/a" if value is None else format(value, spec)


def render_markdown(report: dict[str, Any]) -> str:
    s = report["settings"]
    lines = [
        "# Table II: MSE of UJI pen-character reproduction, DMP+ vs DMP",
        "",
        f"N = {report['n_kernels']} kernels for both; data `{s['data']['path']}` "
        f"(sha256 `{s['data']['sha256'][:16]}...`), writers {', '.join(s['writers'])}.",
        f"Timing: {s['timing_convention']['description']}",
        "",
        "Ours: MSE of position (eq. (10)) in mm^2, mean (std) over the samples of each character. "
        "Paper: Table II as printed; **the paper does not state its units** (nor its timing, "
        "scaling or kernel widths), so only the ratio DMP/DMP+ is comparable.",
        "",
        "| char | n | ours DMP+ (mm^2) | ours DMP (mm^2) | ours ratio | min per-sample ratio "
        "| paper DMP+ | paper DMP | paper ratio |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for c, e in report["chars"].items():
        p = PAPER_TABLE2.get(c)
        paper = ("n/a", "n/a", "n/a") if p is None else (
            f"{p[0]:.4f}", f"{p[1]:.4f}", "inf" if p[0] == 0 else f"{p[1] / p[0]:.1f}")
        ours_plus = "n/a" if e["dmpplus_mse"] is None else f"{e['dmpplus_mse']:.4g} ({e['dmpplus_mse_std']:.2g})"
        ours_dmp = "n/a" if e["dmp_mse"] is None else f"{e['dmp_mse']:.4g} ({e['dmp_mse_std']:.2g})"
        lines.append(
            f"| {c} | {e['n_samples']} | {ours_plus} | {ours_dmp} | {fmt(e['ratio'], '.1f')} "
            f"| {fmt(e['min_sample_ratio'], '.1f')} | {paper[0]} | {paper[1]} | {paper[2]} |"
        )
    lines += [
        "",
        f"Settings (one for all characters): DMP+ S = {s['widths_S']['dmpplus']:g}, K = {s['truncation_K']:g}, "
        f"LWR (eq. 9) with the library's default end correction ('goal'); DMP S = {s['widths_S']['dmp']:.4f} (Schaal's dcp.m), LWR without bias. "
        f"Duplicates: {'dropped' if s['duplicates']['drop_duplicates'] else 'kept'}.",
        "",
        "## Per writer (ratio DMP/DMP+ of the writer's mean MSEs)",
        "",
        "| writer | " + " | ".join(report["chars"]) + " |",
        "|---|" + "---|" * len(report["chars"]),
    ]
    for w, e in report["per_writer"].items():
        lines.append(f"| {w} | " + " | ".join(fmt(e["ratio"].get(c), ".1f") for c in report["chars"]) + " |")
    pert = report.get("perturbation")
    if pert:
        cfg = s["perturbation"]
        lines += [
            "",
            f"## Perturbation study ({cfg['replicates']} seeded replicates of the whole set per kind, seed {cfg['seed']})",
            "",
            "Cell: min / median ratio over replicates, and the fraction of replicates with ratio >= 10. "
            "Affine maps alone are nearly trivial (both models are linear in the demonstration); "
            "time warps (other speed profile and point count) and tablet-grid noise are the real tests. "
            "This perturbs the same 42 strokes: it is not data from other writers.",
            "",
            "| kind | " + " | ".join(report["chars"]) + " |",
            "|---|" + "---|" * len(report["chars"]),
        ]
        for kind, e in pert.items():
            cells = []
            for c in report["chars"]:
                st = e["chars"].get(c)
                cells.append("n/a" if st is None else
                             f"{st['min_ratio']:.1f} / {st['median_ratio']:.1f} ({st['fraction_ge_10']:.0%})")
            lines.append(f"| {kind} | " + " | ".join(cells) + " |")
    sens = report.get("sensitivity")
    if sens:
        lines += [
            "",
            "## Sensitivity (other choices, measured, not used to choose)",
            "",
            "| variant | " + " | ".join(report["chars"]) + " |",
            "|---|" + "---|" * len(report["chars"]),
        ]
        variants = [("keep duplicates", sens["keep_duplicates"]),
                    ("index-resampled to 1000 points", sens["index_resampled_1000"]),
                    ("DMP at its best S per char (tuned here) vs DMP+ S=4",
                     {c: (e or {}).get("ratio") for c, e in sens["vs_dmp_best_width"].items()}),
                    ("each at its best S per char (tuned here)",
                     {c: (e or {}).get("ratio") for c, e in sens["both_best_width"].items()})]
        for name, r in variants:
            lines.append(f"| {name} | " + " | ".join(fmt(r.get(c), ".1f") for c in report["chars"]) + " |")
        sw = sens["width_sweep"]
        lines += ["", "Mean MSE (mm^2) against the width constant S (same S for every char; DMP+ / DMP):", "",
                  "| S | " + " | ".join(report["chars"]) + " |", "|---|" + "---|" * len(report["chars"])]
        for key in sw["dmp_mse"]:
            lines.append(f"| {key} | " + " | ".join(
                f"{fmt(sw['dmpplus_mse'][key][c], '.2g')} / {fmt(sw['dmp_mse'][key][c], '.2g')}"
                for c in report["chars"]) + " |")
    return "\n".join(lines) + "\n"


def print_summary(report: dict[str, Any], stream=None) -> None:
    """Table II of ``report`` as text on ``stream`` (default: the current ``sys.stdout``)."""
    stream = sys.stdout if stream is None else stream
    print(f"\nTable II (N = {report['n_kernels']}, MSE in mm^2, mean over samples)", file=stream)
    print(f"{'char':>4} {'n':>3} {'DMP+':>11} {'DMP':>11} {'ratio':>7} {'min/sample':>10} {'paper ratio':>11}",
          file=stream)
    for c, e in report["chars"].items():
        p = PAPER_TABLE2.get(c)
        pr = "n/a" if p is None else ("inf" if p[0] == 0 else f"{p[1] / p[0]:.1f}")
        print(f"{c:>4} {e['n_samples']:>3} {fmt(e['dmpplus_mse']):>11} {fmt(e['dmp_mse']):>11} "
              f"{fmt(e['ratio'], '.1f'):>7} {fmt(e['min_sample_ratio'], '.1f'):>10} {pr:>11}", file=stream)
    pert = report.get("perturbation") or {}
    for kind, e in pert.items():
        mins = {c: st["min_ratio"] for c, st in e["chars"].items() if st}
        worst = min(mins, key=mins.get) if mins else None
        if worst is not None:
            print(f"perturbation {kind:>14}: smallest ratio over replicates {mins[worst]:.1f} ('{worst}')",
                  file=stream)


# ----------------------------------------------------------------------------- figures

def plot_fig6(t: np.ndarray, y: np.ndarray, models: dict[str, Any], title: str, path: Path) -> None:
    """Forcing-term targets (eq. (7)) and the learned approximations of both methods, x and y."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x_t, f_t = models["dmpplus"].forcing_targets(t, y)
    t_targets = t[: x_t.shape[0]]
    t_dense = np.linspace(0.0, t[-1], 1000)
    x_dense = models["dmpplus"].phase(t_dense)
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for d, (ax, name) in enumerate(zip(axes, ("x", "y"))):
        ax.plot(t_targets, f_t[:, d], "k.", ms=4, label="training samples (eq. 7)")
        ax.plot(t_dense, models["dmpplus"].forcing_term(x_dense)[:, d], "C0-", label="DMP+")
        ax.plot(t_dense, models["dmp"].forcing_term(x_dense)[:, d], "C3--", label="DMP")
        ax.set_ylabel(f"f in {name} (mm)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"Fig. 6: forcing term of {title}")
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, dpi=120, format="png"))
    plt.close(fig)


def plot_fig7(t: np.ndarray, y: np.ndarray, models: dict[str, Any], title: str, path: Path) -> None:
    """The character reproduced by both methods: 2-D path, x(t), y(t), played ``FIG7_SPAN`` durations."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dt = t[1] - t[0]
    n_long = int(round(FIG7_SPAN * (t.shape[0] - 1))) + 1
    t_long = np.arange(n_long) * dt
    dur = t[-1] - t[0]
    rolls = {k: m.rollout(t_long, duration=dur) for k, m in models.items()}
    style = {"dmpplus": ("C0-", "DMP+"), "dmp": ("C3--", "DMP")}
    fig = plt.figure(figsize=(11, 4.2))
    ax = fig.add_subplot(1, 3, 1)
    ax.plot(y[:, 0], y[:, 1], "k.", ms=4, label="demonstration")
    for k, r in rolls.items():
        ax.plot(r[: t.shape[0], 0], r[: t.shape[0], 1], style[k][0], label=style[k][1])
        ax.plot(r[t.shape[0] - 1 :, 0], r[t.shape[0] - 1 :, 1], style[k][0], lw=0.8, alpha=0.4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title("a) path (faint: after the demonstration's duration)", fontsize=9)
    ax.legend(fontsize=8)
    for d, name in enumerate(("x", "y")):
        ax = fig.add_subplot(1, 3, 2 + d)
        ax.plot(t, y[:, d], "k.", ms=4, label="demonstration")
        for k, r in rolls.items():
            ax.plot(t_long, r[:, d], style[k][0], label=style[k][1])
        ax.axvline(dur, color="0.6", lw=0.8, ls=":")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"{name} (mm)")
        ax.set_title(f"{'bc'[d]}) {name}(t); dotted: the demonstration's end", fontsize=9)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Fig. 7: reproduction of {title}")
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, dpi=120, format="png"))
    plt.close(fig)

