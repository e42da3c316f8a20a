"""What a person sees in the figures: no legend hides data, no curve leaves its axes, no empty band.

Each experiment runs with small settings; its figures are caught at ``save_figure`` and
inspected after drawing: the display box of every legend inside an axes must not contain
any plotted point of that axes (lines sampled densely, scatter points as they are), every
line of an axes lies inside it (a panel titled "zoom..." crops on purpose), and no white
band wider than ``_figcheck.MAX_GAP_IN`` separates a panel (with its title, labels and legends)
from the panel above it.
"""

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from _figcheck import curves_outside, empty_bands, legend_overlaps, problems, vertical_gaps  # noqa: E402


def _catch(monkeypatch, module):
    figs = []
    real = module.save_figure

    def keep(fig, path, *a, **k):
        fig.canvas.draw()
        figs.append((str(path), problems(fig)))
        real(fig, path, *a, **k)

    monkeypatch.setattr(module, "save_figure", keep)
    return figs


def _assert_clean(figs):
    assert figs
    for path, overlaps in figs:
        assert not overlaps, f"{path}: legend over data or curves outside their axes in {overlaps}"


def _found(run):
    """(path, what the checks found) of each figure a shared run (tests/conftest.py) saved."""
    return [(path, found) for path, _, found in run.figures]


def test_scaling_figure(scaling_run):
    _assert_clean(_found(scaling_run))


def test_coupling_figure(coupling_run):
    _assert_clean(_found(coupling_run))


def test_blackbox_figure(monkeypatch, tmp_path):
    from experiments import blackbox

    figs = _catch(monkeypatch, blackbox)
    assert blackbox.main(["--out", str(tmp_path / "b"), "--budget", "50", "--quiet"]) == 0
    _assert_clean(figs)


def test_update_study_figure(update_study_run):
    _assert_clean(_found(update_study_run))


def test_figure_eight_figures(figure_eight_run):
    """The main job's two figures, as the shared run (``figure_eight_run``) saved them, checked as they were saved."""
    from experiments.figure_eight.measures import DEMO_NOISE_CUTOFF_HZ

    figs = _found(figure_eight_run)
    kept = [fig for _, fig, _ in figure_eight_run.figures]
    assert len(figs) == 2
    _assert_clean(figs)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(kept[1]).draw()  # saved and closed: draw it again to measure its texts
    renderer = kept[1].canvas.get_renderer()
    top = kept[1]._suptitle.get_window_extent(renderer)  # the suptitle clear of the panels' titles
    assert not any(top.overlaps(ax.title.get_window_extent(renderer)) for ax in kept[1].axes if ax.get_title())
    # the demonstration's noise is defined above its cut-off: below it the spectrum is the filter's floor
    (spectra,) = [ax for ax in kept[1].axes if ax.get_xlabel().startswith("frequency")]
    (noise,) = [ln for ln in spectra.get_lines() if ln.get_label().startswith("the demonstration's own noise")]
    assert np.min(noise.get_xdata()) >= DEMO_NOISE_CUTOFF_HZ
    others = [ln for ln in spectra.get_lines() if ln is not noise and not ln.get_label().startswith("_")]
    assert len(others) == 2 and all(np.min(ln.get_xdata()) < 1.0 for ln in others)


def test_rhythmic_figure_says_what_the_bar_colours_mean(rhythmic_run):
    """The per-period bars are blue before the correction and orange after; the legend showed only blue."""
    from matplotlib.colors import to_rgba

    _assert_clean(_found(rhythmic_run))
    (fig,) = [fig for _, fig, _ in rhythmic_run.figures]
    bars = [ax for ax in fig.axes if ax.patches]
    (ax,) = bars
    bar_colours = {to_rgba(p.get_facecolor())[:3] for p in ax.patches}
    legend_colours = {to_rgba(h.get_facecolor())[:3] for h in ax.get_legend().legend_handles}
    assert {to_rgba("C0")[:3], to_rgba("C1")[:3]} <= bar_colours & legend_colours


def _robustness_records(n_ok: int = 7) -> list[dict]:
    """Fabricated episode lines with the fields ``robustness.figure`` reads (and one failed episode)."""
    from experiments import robustness as rb

    rng = np.random.default_rng(3)
    typical_mm = {"dmpplus_update": 0.5, "dmpplus_batch": 1.0, "dmp_batch": 5.0}  # as in a 4-episode run
    recs = []
    for i in range(n_ok):
        rms = {m: typical_mm[m] * float(np.exp(0.3 * rng.normal())) for m in rb.METHODS}
        recs.append({"status": "ok", "index": i,
                     "methods": {m: {"drawn_rms_mm": float(v)} for m, v in rms.items()},
                     "claims": {name: {"ratio": float(rms[num] ** 2 / rms[den] ** 2)} for name, num, den, _ in rb.CLAIMS},
                     "drawn": {"lobe": rb.LOBES[i % len(rb.LOBES)], "lobe_scale": float(0.8 + 0.05 * i)}})
    return recs + [{"status": "failed", "index": n_ok}]


def test_robustness_ecdfs_start_at_zero_and_each_bound_has_its_own_style_in_the_legend(monkeypatch, tmp_path):
    """The ECDF steps rise from 0; the bounds 0.5 and 1.15 are lines of two styles, each in its panel's legend."""
    from experiments import robustness as rb

    figs, kept = _catch(monkeypatch, rb), []
    real = rb.save_figure  # _catch's: draws, checks the legends, saves
    monkeypatch.setattr(rb, "save_figure", lambda fig, path, *a, **k: (kept.append(fig), real(fig, path, *a, **k)))
    recs = _robustness_records(7)
    rb.figure(recs, tmp_path / "robustness.png")
    assert (tmp_path / "robustness.png").stat().st_size > 10_000
    _assert_clean(figs)
    (fig,) = kept
    ecdf_ax, claims_ax, scatter_ax = fig.axes
    ok = [r for r in recs if r["status"] == "ok"]
    for ax, values in ((ecdf_ax, [[r["methods"][m]["drawn_rms_mm"] for r in ok] for m in rb.METHODS]),
                       (claims_ax, [[r["claims"][name]["ratio"] for r in ok] for name, *_ in rb.CLAIMS])):
        steps = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-"]
        assert len(steps) == len(values)
        for ln, v in zip(steps, values):
            x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
            np.testing.assert_allclose(y, np.arange(len(v) + 1) / len(v))  # 0, 1/n, ..., 1
            np.testing.assert_array_equal(x, np.sort(v)[np.r_[0, 0:len(v)]])  # the riser to 1/n at the smallest
    bounds = sorted({b for *_, b in rb.CLAIMS})
    claim_bounds = {ln.get_label(): ln.get_linestyle() for ln in claims_ax.get_lines() if ln.get_linestyle() != "-"}
    assert set(claim_bounds) == {f"bound {b:g}" for b in bounds}
    assert len(set(claim_bounds.values())) == len(bounds)  # one line style per bound
    assert set(claim_bounds) <= set(claims_ax.get_legend_handles_labels()[1])
    labels = scatter_ax.get_legend_handles_labels()[1]
    scatter_bound = [ln for ln in scatter_ax.get_lines() if ln.get_linestyle() != "-"]
    update_bound = f"bound {rb.CLAIMS[0][3]:g}"
    assert [ln.get_label() for ln in scatter_bound] == [update_bound] and update_bound in labels
    assert scatter_bound[0].get_linestyle() == claim_bounds[update_bound]  # the same bound, the same style
    assert all(ln.get_label() in labels for ln in scatter_ax.get_lines() + list(scatter_ax.collections))


def test_the_checks_catch_a_legend_on_bars_and_a_clipped_curve():
    """The two checks of this file fail where they should: a legend over bars, a curve above the y limit."""
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2)
    a.bar([0, 1, 2], [3.0, 3.0, 3.0], label="bars")
    a.legend(loc="center")
    b.plot([0, 1, 2], [0.0, 5.0, 1.0], label="curve")
    b.set_ylim(0, 2)
    fig.canvas.draw()
    assert [t for t, _ in legend_overlaps(fig)] == [""]
    assert [(lab, n) for _, lab, n in curves_outside(fig)] == [("curve", 1)]
    b.set_title("zoom: cropped on purpose")
    assert curves_outside(fig) == []
    plt.close(fig)


def test_the_band_check_catches_a_row_of_drawings_shorter_than_its_cell():
    """Equal-aspect drawings (twice as wide as tall) in a row as tall as the row under them leave a band."""
    import matplotlib.pyplot as plt

    def two_rows(top_ratio):
        fig = plt.figure(figsize=(12, 10))
        gs = fig.add_gridspec(2, 3, height_ratios=[top_ratio, 1.0])
        for j in range(3):
            a = fig.add_subplot(gs[0, j])
            a.plot([0.0, 2.0], [0.0, 1.0])
            a.set(aspect="equal", title=f"drawing {j}")
        fig.add_subplot(gs[1, :]).set_title("a time series")
        fig.tight_layout()
        fig.canvas.draw()
        return fig

    tall, fitted = two_rows(1.0), two_rows(0.45)
    (band,) = empty_bands(tall)  # the time series' nearest panel above it is one of the drawings
    assert band[0].startswith("drawing") and band[1] == "a time series"
    assert empty_bands(fitted) == [] and vertical_gaps(fitted)
    plt.close(tall)
    plt.close(fitted)


def test_robustness_log_axes_read_in_plain_numbers(monkeypatch, tmp_path):
    """The update / batch axis read "6 x 10^-1": every log axis of the figure labels its ticks as plain numbers."""
    from experiments import robustness as rb

    kept = []
    monkeypatch.setattr(rb, "save_figure", lambda fig, path, *a, **k: (fig.canvas.draw(), kept.append(fig)))
    rb.figure(_robustness_records(7), tmp_path / "robustness.png")
    (fig,) = kept
    logs = [(ax, a) for ax in fig.axes for a, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale()))
            if scale == "log"]
    assert len(logs) == 3
    for ax, axis in logs:
        lo, hi = sorted(ax.get_xlim() if axis is ax.xaxis else ax.get_ylim())
        labels = [t.get_text() for t, v in zip(axis.get_ticklabels(), axis.get_ticklocs()) if lo <= v <= hi]
        assert len(labels) >= 2 and all(t and "10^" not in t and "times" not in t and "\\" not in t for t in labels), labels


def test_realism_log_axis_shows_every_pipeline_bar(monkeypatch, tmp_path):
    """Autoscaled, the pipeline panel's log axis began above the 0.1-mm bars and ended on the 3-mm ones."""
    from experiments import realism

    kept = []
    monkeypatch.setattr(realism, "save_figure", lambda fig, path, *a, **k: (fig.canvas.draw(), kept.append(fig)))
    mm = {"dmpplus_update": 0.06, "dmpplus_batch": 0.7, "dmp_batch": 2.9}  # as the ideal plant's row measures
    effects = {e: {"tracking": {c: {"drawn_rms_mm": 0.05 * (i + 1)} for c in realism.CONTROLLERS},
                   "pipeline": {"status": "ok", "methods": {m: {"drawn_rms_mm": v * (1 + 0.1 * i)} for m, v in mm.items()}}}
               for i, e in enumerate(["ideal", "encoders", "realistic"])}
    result = {"effects": effects, "controllers": list(realism.CONTROLLERS), "pipeline_controller": "impedance", "seed": 0}
    realism.figure(result, tmp_path / "realism.png")
    (fig,) = kept
    assert legend_overlaps(fig) == [] and curves_outside(fig) == []
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:  # the legends under the axes clear the x labels (they sat on them at three effects)
        assert not ax.get_legend().get_window_extent(renderer).overlaps(ax.xaxis.label.get_window_extent(renderer))
    pipe = fig.axes[1]
    lo, hi = pipe.get_xlim()
    widths = [p.get_width() for p in pipe.patches]
    assert len(widths) == 9 and lo < min(widths) and max(widths) < hi / 1.2  # every bar shows its end
    offsets = sorted({round(p.get_y() + p.get_height() / 2 - round(p.get_y() + p.get_height() / 2), 6) for p in pipe.patches})
    np.testing.assert_allclose(offsets, [-0.8 / 3, 0.0, 0.8 / 3], atol=1e-6)  # each group centred on its row
