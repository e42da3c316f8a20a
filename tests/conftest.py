import os
import signal
import warnings
from pathlib import Path

# One BLAS/OpenMP thread in the suite and in every process it starts (set before numpy loads): the
# tests run command lines, Dask workers and timed benchmarks side by side on two cores, where
# threaded BLAS only contends with them. A caller's own setting is kept.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

# CI runs the same examples every time (a property failure is then a regression, not a lottery);
# `HYPOTHESIS_PROFILE=explore pytest` searches new examples.
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


SHARED = Path(__file__).resolve().parents[2] / "shared"

# A shell that starts a job in the background (`cmd &` in a script) makes it ignore SIGINT, and
# children inherit that: the Ctrl-C tests would then test the shell, not the code. Give this
# process, and so every command line the tests start, Python's default Ctrl-C behaviour.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture
def grid():
    """The paper's minimum-jerk grid: 1000 samples over 1 s."""
    return np.linspace(0.0, 1.0, 1000)


@pytest.fixture(autouse=True)
def _no_dmp_warnings_by_default():
    # DMPWarning signals a numerical fallback; tests that expect one use pytest.warns.
    from dmpplus import DMPWarning

    with warnings.catch_warnings():
        warnings.simplefilter("error", DMPWarning)
        yield


def keep_figures(mp: pytest.MonkeyPatch, module, *, objects: bool = True) -> list:
    """Keep every figure ``module.save_figure`` saves while ``mp`` is active: the list they are appended to.

    ``module`` is the one whose ``save_figure`` an experiment calls; each figure is drawn just
    before it is saved and kept as (path, figure, what ``_figcheck.problems`` found in it); with
    ``objects=False`` the figure itself is not kept (None), only what the checks found.
    """
    from _figcheck import problems

    figures, save = [], module.save_figure

    def keep_figure(fig, path, *a, **k):
        fig.canvas.draw()
        figures.append((str(path), fig if objects else None, problems(fig)))
        save(fig, path, *a, **k)

    mp.setattr(module, "save_figure", keep_figure)
    return figures


def _shared_run(tmp_path_factory, name: str, main_module: str, figure_module: str, argv: list[str], objects: bool = True):
    import importlib
    from types import SimpleNamespace

    out = tmp_path_factory.mktemp(name) / "out"
    with pytest.MonkeyPatch.context() as mp:
        figures = keep_figures(mp, importlib.import_module(figure_module), objects=objects)
        assert importlib.import_module(main_module).main(["--out", str(out), *argv]) == 0
    return SimpleNamespace(out=out, figures=figures)


@pytest.fixture(scope="session")
def coupling_run(tmp_path_factory):
    """``python -m experiments.coupling --out DIR --quiet`` in this process, with its recording: the folder and figures."""
    return _shared_run(tmp_path_factory, "coupling", "experiments.coupling", "experiments.coupling", ["--quiet"],
                       objects=False)


@pytest.fixture(scope="session")
def scaling_run(tmp_path_factory):
    """``python -m experiments.scaling --out DIR`` in this process: the folder and what the figure checks found."""
    return _shared_run(tmp_path_factory, "scaling", "experiments.scaling", "experiments.scaling", [], objects=False)


@pytest.fixture(scope="session")
def update_study_run(tmp_path_factory):
    """``python -m experiments.update_study --out DIR --quick --no-progress`` in this process: the folder and figures."""
    return _shared_run(tmp_path_factory, "update_study", "experiments.update_study", "experiments.update_study.report",
                       ["--quick", "--no-progress"], objects=False)


@pytest.fixture(scope="session")
def rhythmic_run(tmp_path_factory):
    """``python -m experiments.rhythmic --out DIR --quiet --periods 4 2 --no-recording`` in this process: folder, figures."""
    return _shared_run(tmp_path_factory, "rhythmic", "experiments.rhythmic", "experiments.rhythmic.report",
                       ["--quiet", "--periods", "4", "2", "--no-recording"])


@pytest.fixture(scope="session")
def figure_eight_run(tmp_path_factory):
    """One main job, ``python -m experiments.figure_eight --out DIR --quiet``, run in this process and shared.

    Seed 0 on the realistic plant with its recording: the set it wrote (``out``, ``metrics``), the
    progress bars its command line made (``bars``: each bar's ``steps``), each figure it saved as
    it was saved (``figures``: path, figure, what ``_figcheck.problems`` found in it, drawn just
    before saving) and the study's results (``results``: what ``experiments.figure_eight.run``
    returned). The tests that only read a run share this one; ``figure_eight_replay`` reuses its
    results for tests about what the command line does after the study.
    """
    import json
    from types import SimpleNamespace

    from experiments import figure_eight
    from experiments.common import ProgressBar
    from experiments.figure_eight import cli, plots

    bars, results = [], []

    class CountingBar(ProgressBar):
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            self.steps = []
            bars.append(self)

        def __call__(self, step):
            self.steps.append(step)
            super().__call__(step)

    study = cli.run

    def keep_results(*a, **k):
        results.append(study(*a, **k))
        return results[-1]

    out = tmp_path_factory.mktemp("figure_eight") / "set"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cli, "ProgressBar", CountingBar)
        mp.setattr(cli, "run", keep_results)
        figures = keep_figures(mp, plots)
        assert figure_eight.main(["--out", str(out), "--quiet"]) == 0
    (res,) = results
    return SimpleNamespace(out=out, metrics=json.loads((out / "metrics.json").read_text()), bars=bars,
                           figures=figures, results=res)


@pytest.fixture
def figure_eight_replay(monkeypatch, figure_eight_run):
    """The figure eight's command line, in this process, replays ``figure_eight_run`` instead of computing.

    Its study returns the shared run's results under the config the command line built (seed,
    plant, recording), and its figures are the shared run's two PNG files, written by
    ``runio.write_bytes`` where the command line writes them. For tests whose point is what
    happens after the work (writing, a failure while writing, a rerun over a killed run's
    debris); the study's numbers and the figures themselves are checked on ``figure_eight_run``
    (tests/test_figure_eight.py, tests/test_figures.py).
    """
    import dataclasses

    import runio
    from experiments.figure_eight import cli, report

    pngs = {n: (figure_eight_run.out / n).read_bytes() for n in ("fig4_demonstrations.png", "fig5_reproductions.png")}

    def figures(res, metrics, out):
        for name, data in pngs.items():
            runio.write_bytes(out / name, data)

    monkeypatch.setattr(cli, "run", lambda cfg, **kw: dataclasses.replace(figure_eight_run.results, cfg=cfg))
    monkeypatch.setattr(report, "figures", figures)
