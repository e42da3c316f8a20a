"""The newer command lines (coupling, blackbox, scaling, rhythmic) as a user meets them, through the command line.

Refusals are checked before any work (one line, exit 2, no folder left); a run writes the set the
README names, with the run id in its metrics; a second run on a busy folder is refused; Ctrl-C
leaves nothing. A signal or a file-size limit runs a subprocess; a refusal or a run whose point is what it
writes is ``main(argv)`` in this process (every subprocess pays the interpreter's start: seconds under load).
"""

from __future__ import annotations

import json
import resource
import signal
import subprocess
import sys
import time

import pytest

from test_cli_experiments import ENV, ROOT, cli, in_process, one_line_error
from test_cli_runio import assert_complete_set


def _in_process(capsys, monkeypatch, module: str, *argv) -> str:
    """``module.main(argv)`` in this process (no interpreter start): the one stderr line of a refusal.

    The module's ``run`` (its work) fails the test if it is reached: a refusal comes before any work,
    and a regression fails at once instead of running the days the arguments ask for.
    """
    import importlib

    mod = importlib.import_module(module)

    def no_work(*a, **k):
        raise AssertionError(f"{module} started its work with {argv}")

    monkeypatch.setattr(mod, "run", no_work)
    try:
        code = mod.main([str(a) for a in argv])
    except SystemExit as exc:  # refused by the argument parser
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("module, argv, message", [
    # 1e11 evaluations ran for hours (and np.full of the unused budget could not be allocated)
    ("experiments.blackbox", ["--budget", "99999999999"], "days) of wall time; the limit is 3.6e+03 s (1.0 h) "
     "(raise it with --max-time-s if you mean it)"),
    ("experiments.blackbox", ["--budget", "1500", "--max-time-s", "10"], "error: this run would need 545 s (9 min) of "
     "wall time; the limit is 10 s"),
    ("experiments.blackbox", ["--max-time-s", "nan"], "error: argument --max-time-s: must be a positive number; got 'nan' (see --help)"),
    ("experiments.blackbox", ["--budget", "0"], "error: --budget must be >= 50 cost evaluations; got 0"),
    # 2e5 periods of 10 s were accepted and taught/drawn for days
    ("experiments.rhythmic", ["--periods", "100000", "100000"], "error: this run would need 2e+06 s (23.1 days) of "
     "simulated time; the limit is 3.6e+03 s (1.0 h) (raise it with --max-sim-s if you mean it)"),
    ("experiments.rhythmic", ["--periods", "300", "100"], "4.04e+03 s (1.1 h) of simulated time"),
    # 1e8 kernels: a 744 GiB allocation after the teaching
    ("experiments.rhythmic", ["--kernels", "100000000"],
     "error: --kernels must be in [3, 500] (at most the 500 samples of one taught period); got 100000000"),
    ("experiments.rhythmic", ["--kernels", "2"], "error: --kernels must be in [3, 500]"),
    ("experiments.rhythmic", ["--max-memory-gb", "-1"], "error: argument --max-memory-gb: must be a positive number; got '-1' (see --help)"),
    ("experiments.rhythmic", ["--max-sim-s", "nan"], "error: argument --max-sim-s: must be a positive number; got 'nan' (see --help)"),
    ("experiments.rhythmic", ["--periods", "1", "1"], "error: --periods needs BEFORE >= 2 and AFTER >= 1"),
    ("experiments.rhythmic", ["--seed", "-1"], "error: --seed must be >= 0; got -1"),
    ("experiments.coupling", ["--margin-mm", "nan"], "error: --margin-mm must be in [0, 20]; got nan"),
    ("experiments.coupling", ["--margin-mm", "-1"], "error: --margin-mm must be in [0, 20]; got -1.0"),
    ("experiments.uji", ["--n-kernels", "99999999999999999999"],
     "error: --n-kernels must be an integer in [1, 1000]; got 99999999999999999999"),
    ("experiments.uji", ["--perturbations", "-1"], "error: --perturbations must be an integer in [0, 1000]; got -1"),
    ("experiments.bench", ["--repeats", "100000000000000000000"],
     "error: --repeats must be an integer in [1, 10000]; got 100000000000000000000"),
    ("experiments.bench", ["--repeats", "1e20"], "error: argument --repeats: invalid int value: '1e20' (see --help)"),
    ("experiments.scaling", [], None),  # --out "" below
])
def test_bad_values_are_refused_before_any_work(tmp_path, capsys, monkeypatch, module, argv, message):
    out = tmp_path / "o"
    t0 = time.perf_counter()
    if message is None:
        assert _in_process(capsys, monkeypatch, module, "--out", "") == "error: --out is empty; expected a folder path such as out/run1"
        return
    err = _in_process(capsys, monkeypatch, module, "--out", out, *argv)
    assert err.startswith(message) or message in err, err
    assert not out.exists() and time.perf_counter() - t0 < 10


@pytest.mark.parametrize("argv, message", [
    (["--rate", "nan"], "error: argument --rate: must be a number of Hz in (0, 10000]; got 'nan' (see --help)"),
    (["--rate", "inf"], "error: argument --rate: must be a number of Hz in (0, 10000]; got 'inf'"),
    (["--rate", "1e400"], "error: argument --rate: must be a number of Hz in (0, 10000]; got '1e400'"),
    (["--rate", "-1"], "error: argument --rate: must be a number of Hz in (0, 10000]; got '-1'"),
    (["--rate", "0"], "error: argument --rate: must be a number of Hz in (0, 10000]; got '0'"),
    (["--duration", "5e-324"], "error: --duration must be a finite number of seconds >= 1.78 (the default "
     "eight then peaks at the hand's top speed); got 4.94066e-324"),
    (["--duration", "nan"], "error: --duration must be a finite number of seconds >= 1.78"),
])
def test_teach_refuses_rates_and_durations_it_cannot_teach_before_any_work(tmp_path, capsys, monkeypatch, argv, message):
    import sim.teaching

    monkeypatch.setattr(sim.teaching, "teach", lambda *a, **k: pytest.fail(f"sim.teach started teaching with {argv}"))
    monkeypatch.setattr("sim.teach.run", None, raising=False)  # sim.teach has no run(): _in_process replaces one
    err = _in_process(capsys, monkeypatch, "sim.teach", "--out", tmp_path / "o", *argv)
    assert err.startswith(message), err
    assert not (tmp_path / "o").exists()


def test_scaling_writes_the_readme_set_and_overwrite_replaces_it(scaling_run, tmp_path, capsys):
    import shutil

    out = tmp_path / "o"
    shutil.copytree(scaling_run.out, out)  # the set of the shared `--out DIR` run (exit 0: the fixture checks it)
    first = assert_complete_set(out)
    assert set(first["files"]) == {"scaling.png", "metrics.json"}  # README: "writes scaling.png and metrics.json"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["run_id"] == first["run_id"]
    rms = metrics["one_d_rms_over_amplitude"]
    assert rms["amplitude"]["other side"] < 2e-4 and rms["none"]["other side"] > 1.0  # the README's 1.8e-4 and 1.6
    p = in_process(capsys, "experiments.scaling", "--out", out, "--overwrite")
    assert p.returncode == 0, p.stderr
    second = assert_complete_set(out)
    assert second["run_id"] != first["run_id"]
    assert json.loads((out / "metrics.json").read_text())["run_id"] == second["run_id"]


def test_blackbox_busy_folder_is_refused_and_ctrl_c_leaves_nothing(tmp_path, capsys):
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "experiments.blackbox", "--out", str(out), "--quiet"],
                            cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        while not list(out.glob(".runio-stage-*")):  # the folder is locked and the searches run
            assert time.time() < deadline and proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        err = one_line_error(in_process(capsys, "experiments.blackbox", "--out", out, "--budget", "50", "--quiet"))
        assert err.startswith(f"error: --out {out} is in use by another run (pid {proc.pid}") and "run_id" in err, err
        time.sleep(0.5)
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert stderr.strip().splitlines()[-1] == "interrupted; nothing written"
    assert time.perf_counter() - t0 < 10
    assert not out.exists()  # the run made the folder and leaves nothing behind


def test_coupling_full_disk_while_writing_the_recording_is_one_line(tmp_path):
    """The 2.8 MB recording hits a 1 MB file-size limit after the figure and paths.npz (~0.25 MB each) are written.

    Rerun's own file sink turned this into "RuntimeError: File-writer thread shut down prematurely" with a
    traceback; the recording is now kept in memory and written by runio.
    """
    out = tmp_path / "o"

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (1_000_000, 1_000_000))

    p = cli("experiments.coupling", "--out", out, "--quiet", preexec_fn=limit, timeout=300)
    assert one_line_error(p, code=1) == f"error: cannot write {out}/coupling.rrd: File too large (errno EFBIG); nothing written"
    assert not out.exists()


# ---------------------------------------------------------------- argument errors: one line, usage on --help only
COMMANDS = ["experiments.figure_eight", "experiments.robustness", "experiments.uji", "experiments.update_study",
            "experiments.rhythmic", "experiments.min_jerk", "experiments.bench", "experiments.blackbox",
            "experiments.scaling", "experiments.realism", "experiments.coupling", "sim.draw", "sim.teach", "sim.bench"]


def _parse_error(capsys, module: str, argv: list[str]) -> str:
    import importlib

    with pytest.raises(SystemExit) as exc:
        importlib.import_module(module).main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "usage" not in err and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("module", COMMANDS)
def test_argument_errors_are_one_line_and_usage_is_for_help_only(capsys, module):
    err = _parse_error(capsys, module, ["--no-such-flag"])
    assert err.startswith("error: ") and err.endswith(" (see --help)"), err
    with pytest.raises(SystemExit) as exc:
        __import__(module, fromlist=["main"]).main(["--help"])
    assert exc.value.code == 0 and capsys.readouterr().out.startswith("usage: ")


@pytest.mark.parametrize("module, argv, message", [
    ("experiments.robustness", ["--out", "o", "--episodes", "x"], "error: argument --episodes: invalid int value: 'x' (see --help)"),
    ("experiments.robustness", ["--out", "o", "--plant", "moon"], "error: argument --plant: invalid choice: 'moon'"),
    ("experiments.robustness", ["--episodes", "1"], "error: the following arguments are required: --out (see --help)"),
    ("sim.draw", ["--max-memory-gb", "-1"], "error: argument --max-memory-gb: must be a positive number; got '-1' (see --help)"),
    ("sim.draw", ["--max-sim-s", "inf"], "error: argument --max-sim-s: must be a positive number; got 'inf' (see --help)"),
    ("experiments.rhythmic", ["--max-memory-gb", "0"], "error: argument --max-memory-gb: must be a positive number; got '0'"),
    ("experiments.robustness", ["--out", "o", "--max-cpu-hours", "lots"],
     "error: argument --max-cpu-hours: must be a positive number; got 'lots' (see --help)"),
])
def test_argument_errors_say_what_was_typed(capsys, module, argv, message):
    assert _parse_error(capsys, module, argv).startswith(message)
