"""Rhythmic DMP and DMP+ (dmpplus.rhythmic): accuracy, periodicity, fitting and its checks, persistence."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dmpplus import DMPError, DMPPlus, RhythmicDMP, RhythmicDMPPlus, estimate_period, load, mse
from dmpplus.dynamics import forcing_targets
from _shapes import DT_EIGHT as DT, N_EIGHT as N, T_EIGHT as T, eight_periods as one_period, lobed_eight as eight


def sharp(s):
    """A periodic signal with a sharp feature: a narrow von Mises bump (0.22 rad, 0.7 kernel spacings at N = 20) on a slow sine."""
    return np.exp(20.0 * (np.cos(2 * np.pi * s) - 1.0)) + 0.3 * np.sin(2 * np.pi * s)


def steady_mse(model, y, periods: int = 3):
    """MSE of the last of ``periods`` periods against one period ``y``."""
    p = y.shape[0]
    out = model.rollout(n_periods=periods)
    return mse(y, out[(periods - 1) * p : periods * p])


# ------------------------------------------------------------------ accuracy
@pytest.mark.parametrize("signal", ["eight", "sharp"])
def test_rhythmic_dmpplus_has_a_tenth_of_the_rhythmic_dmp_error_at_n20(signal):
    t, s = one_period()
    y = eight(s) if signal == "eight" else sharp(s)
    plus = RhythmicDMPPlus(N).fit(t, y, period=T)
    dmp = RhythmicDMP(N).fit(t, y, period=T)
    e_plus, e_dmp = mse(y, plus.rollout()), mse(y, dmp.rollout())
    assert e_plus <= 0.1 * e_dmp, (e_plus, e_dmp)
    assert steady_mse(plus, y) <= 0.1 * steady_mse(dmp, y)


def test_rhythmic_dmpplus_beats_pydmps_rhythmic_at_n20():
    pytest.importorskip("pydmps")
    from experiments.peers import fit_pydmps_rhythmic, rollout_pydmps_rhythmic

    t, s = one_period()
    for y in (eight(s), sharp(s)):
        peer = rollout_pydmps_rhythmic(fit_pydmps_rhythmic(t, y, N), n_periods=2)
        ours = RhythmicDMPPlus(N).fit(t, y, period=T)
        assert steady_mse(ours, y, 2) <= 0.1 * mse(y, peer[-y.shape[0]:])


def test_targets_reproduce_the_demonstration_exactly():
    # a forcing term equal to its targets reproduces the samples: check through a kernel-rich global fit
    t, s = one_period()
    y = eight(s)
    m = RhythmicDMP(200, fit="global").fit(t, y, period=T)
    assert mse(y, m.rollout()) < 1e-14


def test_repeated_periods_do_not_drift():
    t, s = one_period()
    y = eight(s)
    m = RhythmicDMPPlus(N).fit(t, y, period=T)
    out = m.rollout(n_periods=8)
    p = y.shape[0]
    errs = [mse(y, out[k * p : (k + 1) * p]) for k in range(8)]
    assert max(errs[1:]) <= 1.01 * min(errs[1:])
    np.testing.assert_allclose(out[p : 2 * p], out[6 * p : 7 * p], atol=1e-9)


def test_several_periods_fit_with_estimated_period():
    t, s = one_period(3)
    rng = np.random.default_rng(0)
    y = eight(s) + 1e-5 * rng.standard_normal((t.shape[0], 2))
    assert estimate_period(t, y) == pytest.approx(T, rel=1e-3)
    m = RhythmicDMPPlus(N).fit(t, y)
    assert m.period == pytest.approx(T, rel=1e-3)
    t1, s1 = one_period()
    assert steady_mse(m, eight(s1)) < 1e-7


# ------------------------------------------------------------------ fitting and its checks


def test_fit_refuses_a_step_the_gains_cannot_integrate():
    t = np.arange(30) * (T / 30)
    with pytest.raises(DMPError, match="Euler phase step"):
        RhythmicDMPPlus(N).fit(t, eight(t / T), period=T)


def test_inputs_are_validated():
    t, s = one_period()
    y = eight(s)
    with pytest.raises(DMPError, match="whole period"):
        RhythmicDMPPlus(N).fit(t, y, period=2 * T)
    with pytest.raises(DMPError, match="uniformly"):
        RhythmicDMPPlus(N).fit(np.sort(np.r_[t[:-1], t[-2] + 0.001]), y, period=T)
    m = RhythmicDMPPlus(N).fit(t, y, period=T)
    with pytest.raises(DMPError, match="amplitude"):
        m.rollout(amplitude=-1.0)
    with pytest.raises(DMPError, match="period"):
        m.rollout(period=np.ones(3))
    with pytest.raises(DMPError, match="either t or n_periods"):
        m.rollout(t, n_periods=2)
    with pytest.raises(DMPError, match="fit"):
        RhythmicDMP(N).rollout()
    with pytest.raises(DMPError, match="fit must be"):
        RhythmicDMPPlus(N, fit="magic")


# ------------------------------------------------------------------ persistence
@pytest.mark.parametrize("cls", [RhythmicDMP, RhythmicDMPPlus])
def test_save_load_round_trip_is_bit_identical(tmp_path, cls):
    t, s = one_period()
    m = cls(N).fit(t, eight(s), period=T)
    if cls is RhythmicDMPPlus:
        seg = (s >= 0.2) & (s <= 0.8)
        m = m.update(t[seg], eight(s, 0.6)[seg])
    path = tmp_path / "r.json"
    m.save(path)
    back = cls.load(path)
    assert np.array_equal(back.rollout(n_periods=2), m.rollout(n_periods=2))
    assert np.array_equal(load(path).weights, m.weights)
    if cls is RhythmicDMPPlus:
        assert np.array_equal(back.updated_kernels, m.updated_kernels)
    data = json.loads(path.read_text())
    assert data["format"] == "dmpplus-model" and data["version"] == 1 and data["kind"] == cls.__name__


def test_loading_refuses_the_wrong_kind_and_corruption(tmp_path):
    t, s = one_period()
    path = tmp_path / "r.json"
    RhythmicDMPPlus(N).fit(t, eight(s), period=T).save(path)
    with pytest.raises(DMPError, match="RhythmicDMPPlus.load"):
        RhythmicDMP.load(path)
    with pytest.raises(DMPError, match="RhythmicDMPPlus"):
        DMPPlus.load(path)
    data = json.loads(path.read_text())
    data["state"]["weights"] = data["state"]["weights"][:-1]
    path.write_text(json.dumps(data))
    with pytest.raises(DMPError, match="corrupted"):
        load(path)


def test_discrete_models_still_load(tmp_path):
    t = np.linspace(0, 1, 200)
    m = DMPPlus(10).fit(t, t**2)
    m.save(tmp_path / "d.json")
    assert np.array_equal(load(tmp_path / "d.json").rollout(), m.rollout())


def test_forcing_targets_match_dynamics_module():
    t, s = one_period()
    y = eight(s)
    m = RhythmicDMPPlus(N).fit(t, y, period=T)
    phi, f = m.forcing_targets(t, y)
    f2, _ = forcing_targets(y, DT, T / (2 * np.pi), m.anchor, m.alpha_z, m.beta_z)
    np.testing.assert_array_equal(f, f2)
    assert phi.min() >= 0 and phi.max() < 2 * np.pi


def test_bench_rhythmic_section_measures_the_tenfold_claim():
    from _heap import frozen_heap
    from experiments import bench

    with frozen_heap():
        sec = bench.run_rhythmic(bench.RHYTHMIC_QUICK, repeats=1)
    rows = {(r["signal"], r["method"]): r for r in sec["rows"] if r["n_kernels"] == N}
    for sig in ("eight_xy", "bump_h20"):
        plus = rows[(sig, "rhythmic_dmpplus_lwr")]["mse_steady_period"]
        assert plus <= 0.1 * rows[(sig, "rhythmic_dmp_lwr")]["mse_steady_period"]
        if sec["skipped"] is None:
            assert plus <= 0.1 * rows[(sig, "pydmps_rhythmic")]["mse_steady_period"]
    assert "## Rhythmic" in "\n".join(bench.render_rhythmic(sec))


@pytest.fixture(scope="module")
def rhythm():
    """Two periods of 10 s of a figure eight, learned with an estimated period."""
    t = np.arange(1000) * 0.02
    ph = 2 * np.pi * t / 10.0
    y = np.column_stack([0.1 * np.sin(ph), 0.05 * np.sin(2 * ph)])
    return t, y, RhythmicDMPPlus(20).fit(t, y)


@pytest.mark.parametrize("call", [
    lambda m, t, y: RhythmicDMPPlus(10, alpha_x=3.0),
    lambda m, t, y: RhythmicDMPPlus(10, scaling="amplitude"),
    lambda m, t, y: RhythmicDMPPlus(10**7),
    lambda m, t, y: RhythmicDMPPlus(20, alpha_z=1e308),
    lambda m, t, y: m.copy().fit(t, y, foo=1),
    lambda m, t, y: m.copy().fit(t, y, 10.0),
    lambda m, t, y: m.forcing_targets(t, y, foo=1),
])
def test_rhythmic_model_misuse_is_a_dmp_error(rhythm, call):
    t, y, m = rhythm
    with pytest.raises(DMPError):
        call(m, t, y)
