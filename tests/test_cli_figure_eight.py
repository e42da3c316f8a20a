"""The main job's command line under the output policy: concurrent runs, kills, Ctrl-C, bad folders, full disks.

Where the process is the point (a kill, a signal, a file-size limit, the interpreter's start-up, a
second process on the same folder) a test runs ``python -m experiments.figure_eight`` as a
subprocess, as a user would; a refusal the command line makes before any work, or a rerun, is
``main(argv)`` in this process (the same code, without paying the interpreter's start each time).
"""

from __future__ import annotations

import json
import os
import random
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from runio import FILE_MODE, visible_entries
from test_cli_runio import assert_complete_set

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
CMD = [sys.executable, "-m", "experiments.figure_eight", "--quiet", "--no-recording"]
WITH_RECORDING = [sys.executable, "-m", "experiments.figure_eight", "--quiet"]
#: How long a whole run may take before the test calls it a hang: ~10 s on an idle 2-core machine, minutes at load 13.
RUN_TIMEOUT_S = 1200


def start(*args, **kw) -> subprocess.Popen:
    return subprocess.Popen([*CMD, *map(str, args)], cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def run(*args, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([*CMD, *map(str, args)], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=RUN_TIMEOUT_S, **kw)


def no_traceback(p) -> None:
    assert "Traceback" not in p.stderr, p.stderr


def in_process(capsys, *args) -> tuple[int, str]:
    """``experiments.figure_eight.main(args)`` in this process: its exit code and what it wrote on stderr."""
    from experiments import figure_eight

    capsys.readouterr()
    code = figure_eight.main([*CMD[3:], *map(str, args)])
    return code, capsys.readouterr().err


@pytest.fixture(scope="module")
def previous(tmp_path_factory):
    """A complete set from one run (with its Rerun recording), how long that run took (s), and a second run's refusal.

    While the run holds its folder's lock, a second run on the same folder (``--seed 1
    --overwrite``, in this process) is tried: its exit code and stderr, and the first run's pid,
    are kept for :func:`test_a_second_run_on_the_same_folder_is_refused_while_the_first_runs`.
    """
    import contextlib
    import io

    from experiments import figure_eight

    out = tmp_path_factory.mktemp("prev") / "set"
    t0 = time.perf_counter()
    first = subprocess.Popen([*WITH_RECORDING, "--out", str(out)], cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        while not (out / ".runio.lock").exists():
            assert time.time() < deadline and first.poll() is None, first.communicate()
            time.sleep(0.05)
        err = io.StringIO()
        with contextlib.redirect_stderr(err):  # while the first holds the lock
            code = figure_eight.main([*CMD[3:], "--out", str(out), "--seed", "1", "--overwrite"])
    finally:
        _, stderr = first.communicate(timeout=RUN_TIMEOUT_S)
    duration_s = time.perf_counter() - t0
    assert first.returncode == 0, stderr
    return out, duration_s, (code, err.getvalue(), first.pid)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {n: (folder / n).read_bytes() for n in visible_entries(folder)}


def test_a_run_writes_one_complete_traceable_set_with_one_mode(previous):
    out, *_ = previous
    manifest = assert_complete_set(out)
    assert json.loads((out / "metrics.json").read_text())["run_id"] == manifest["run_id"]
    assert manifest["command"][1:3] == ["-m", "experiments.figure_eight"]
    assert {p.stat().st_mode & 0o777 for p in out.iterdir()} == {FILE_MODE}


def test_a_second_run_on_the_same_folder_is_refused_while_the_first_runs(previous):
    out, _, (code, err, pid) = previous  # the second run was tried while the first held the lock
    assert code == 2 and f"is in use by another run (pid {pid}" in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    m = assert_complete_set(out)  # the first run ended well (exit 0: the fixture checks it)
    assert json.loads((out / "metrics.json").read_text())["config"]["seed"] == 0  # only the first run's set
    assert json.loads((out / "metrics.json").read_text())["run_id"] == m["run_id"]


@pytest.mark.slow
def test_sigkill_at_random_moments_leaves_nothing_or_the_previous_set_and_a_rerun_works(previous, tmp_path,
                                                                                        figure_eight_replay):
    """Seeded kill times spread over a whole run (start-up, work, writing, commit), then a plain rerun.

    Seed 0 kills a run replacing the previous set (--overwrite), seed 1 a run into an empty folder.
    The reruns run in this process and reuse the shared run's study results (``figure_eight_replay``):
    the recovery from a kill's debris is the run folder's, not the interpreter's or the study's.
    The one over the kept set also shows that --overwrite replaces a set as a whole: the older
    set's recording goes.
    """
    prev, duration_s, _ = previous  # a run with its recording: at least as long as the runs killed here
    work = tmp_path / "kept"
    shutil.copytree(prev, work)
    assert (work / "figure_eight.rrd").is_file()
    before = snapshot(work)
    empty = tmp_path / "empty"
    outcomes = []
    for seed in range(2):  # seed 0: over the previous set (--overwrite); seed 1: into an empty folder
        delay = random.Random(seed).uniform(0.3, duration_s)  # start-up, work, writing, commit
        folder, extra = (work, ["--overwrite"]) if seed % 2 == 0 else (empty, [])
        proc = start("--out", folder, "--seed", 1, *extra)
        time.sleep(delay)
        proc.kill()
        proc.wait(timeout=30)
        if not folder.exists():
            outcomes.append((round(delay, 2), "nothing"))
            continue
        commits = [n for n in os.listdir(folder) if n.startswith(".runio-commit-")]
        if snapshot(folder) == (before if folder is work else {}):
            outcomes.append((round(delay, 2), "previous" if folder is work else "nothing"))
        elif commits:
            outcomes.append((round(delay, 2), "killed inside the commit"))  # the next run rolls it forward
        else:
            assert_complete_set(folder)  # killed after the commit: the new set, whole
            outcomes.append((round(delay, 2), "new set"))
            if folder is empty:
                shutil.rmtree(empty)
    print(f"run {duration_s:.1f} s; kills (s, outcome):", outcomes)
    from experiments import figure_eight

    for folder in (work, empty):
        assert figure_eight.main(["--out", str(folder), "--overwrite", "--seed", "2", "--quiet", "--no-recording"]) == 0
        m = assert_complete_set(folder)  # a plain rerun: no debris blocks it
        metrics = json.loads((folder / "metrics.json").read_text())
        assert metrics["config"]["seed"] == 2 and metrics["run_id"] == m["run_id"]
    assert not (work / "figure_eight.rrd").exists()  # the older set went as a whole
    assert {o for _, o in outcomes} & {"previous", "nothing"}


def _wait_until_the_project_imports(proc: subprocess.Popen, timeout_s: float = 120.0) -> None:
    """Wait until ``proc`` has installed the project's start-up Ctrl-C handler, and no longer.

    ``python -m experiments.figure_eight`` runs ``experiments/__init__`` first, which imports only
    ``runio`` (no numpy: the layer rule) and then installs the handler; numpy is first imported by
    the experiment's own modules after that. So numpy's extension module in /proc/PID/maps means
    the handler is in place, whatever the machine's load. A fixed delay after an earlier sign
    would not do: under load the signal can land before the handler, and a Ctrl-C then is
    Python's own (a KeyboardInterrupt traceback, exit -2). The experiment's modules import for
    seconds after numpy (3.5-4.5 s at load 6): the window tested.
    """
    maps = Path(f"/proc/{proc.pid}/maps")
    if not maps.parent.exists():  # no procfs: the interpreter's start-up takes well under 2 s
        time.sleep(2.0)
        return
    deadline = time.time() + timeout_s
    while "_multiarray_umath" not in maps.read_text():
        assert time.time() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.01)


@pytest.mark.parametrize("when", ["start-up", "work"])
def test_ctrl_c_says_interrupted_exits_130_and_keeps_the_previous_set(previous, tmp_path, when):
    prev, duration_s, _ = previous
    work = tmp_path / "kept"
    shutil.copytree(prev, work)
    before = snapshot(work)
    proc = start("--out", work, "--overwrite", "--seed", 1)
    if when == "start-up":  # while the modules import (seconds on a loaded machine)
        _wait_until_the_project_imports(proc)
    else:  # inside the run: its staging folder exists
        deadline = time.time() + 120
        while not any(n.startswith(".runio-stage") for n in os.listdir(work)):
            assert time.time() < deadline and proc.poll() is None, proc.communicate()
            time.sleep(0.02)
        time.sleep(1.0)
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    latency = time.perf_counter() - t0
    print(f"Ctrl-C during the {when} acted in {latency:.2f} s")  # 0.1-0.5 s idle; seconds at load 13
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    last = stderr.strip().splitlines()[-1]
    assert last == ("interrupted; nothing written" if when == "start-up"
                    else f"interrupted; nothing written; the previous results in {work} are untouched"), stderr
    assert snapshot(work) == before and not [n for n in os.listdir(work) if n.startswith(".runio-stage")]
    assert latency < 10.0


@pytest.mark.parametrize(
    "make, args, message",
    [
        (None, ["--out", ""], "--out is empty"),
        ("file", ["--out", "{tmp}/afile/sub"], "cannot create the folder: Not a directory"),
        ("folder", ["--out", "{tmp}", "--save-baseline", "{tmp}"], "is a folder; expected a file path"),
        (None, ["--out", "{tmp}/o", "--seed", "-1"], "--seed must be >= 0"),
        (None, ["--out", "{tmp}/o", "--save-baseline", "{tmp}/nope/b.json"], "does not exist"),
        ("loop", ["--out", "{tmp}/o", "--save-baseline", "{tmp}/loop"], "it is a symbolic link"),
    ],
)
def test_bad_folders_and_arguments_are_one_line_before_any_work(tmp_path, capsys, monkeypatch, make, args, message):
    from experiments.figure_eight import cli

    monkeypatch.setattr(cli, "run", lambda *a, **k: pytest.fail(f"the study ran with {args}"))  # refused before it
    if make == "file":
        (tmp_path / "afile").write_text("x")
    if make == "loop":
        (tmp_path / "loop").symlink_to(tmp_path / "loop2")
        (tmp_path / "loop2").symlink_to(tmp_path / "loop")
    code, err = in_process(capsys, *[a.format(tmp=tmp_path) for a in args])
    assert code == 2 and message in err, err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists() and not (tmp_path / "metrics.json").exists()


def test_a_refusal_through_python_m_is_one_line_exit_2_and_no_traceback(tmp_path):
    p = run("--out", tmp_path / "o", "--seed", -1)
    assert p.returncode == 2 and p.stderr == "error: --seed must be >= 0; got -1\n", p.stderr
    assert not (tmp_path / "o").exists()


def test_an_immutable_folder_is_refused_in_one_line(tmp_path, capsys, monkeypatch):
    from experiments.figure_eight import cli

    out = tmp_path / "imm"
    out.mkdir()
    if subprocess.run(["chattr", "+i", str(out)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available here")
    monkeypatch.setattr(cli, "run", lambda *a, **k: pytest.fail("the study ran"))  # refused before the work
    try:
        code, err = in_process(capsys, "--out", out)
    finally:
        subprocess.run(["chattr", "-i", str(out)], check=True)
    assert code == 2 and f"--out {out} is not writable: Operation not permitted" in err, err
    assert len(err.strip().splitlines()) == 1


def test_a_full_disk_is_one_line_and_keeps_the_previous_set(previous, tmp_path):
    """RLIMIT_FSIZE makes every write past 100 kB fail (EFBIG), as a full disk fails with ENOSPC."""
    prev, *_ = previous
    work = tmp_path / "kept"
    shutil.copytree(prev, work)
    before = snapshot(work)

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))

    p = run("--out", work, "--overwrite", preexec_fn=limit)
    assert p.returncode == 1, p.stderr
    no_traceback(p)
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith("error: cannot write ") and "File too large (errno EFBIG)" in last, last
    assert last.endswith(f"the previous results in {work} are untouched")
    assert snapshot(work) == before and not [n for n in os.listdir(work) if n.startswith(".runio-stage")]


@pytest.mark.parametrize("target, kind", [
    ("loop", "it is a symbolic link"),
    ("loop/baseline.json", "Too many levels of symbolic links"),
    ("fifo", "it is a FIFO"),
    ("/dev/null", "it is a character device"),
    ("/dev/zero", "it is a character device"),
])
def test_save_baseline_on_anything_but_a_regular_file_is_one_refusal(tmp_path, target, kind):
    from experiments.common import ExperimentError, check_file_target

    (tmp_path / "loop").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop")
    os.mkfifo(tmp_path / "fifo")
    path = target if target.startswith("/") else str(tmp_path / target)
    with pytest.raises(ExperimentError) as info:
        check_file_target(path, "--save-baseline")
    message = str(info.value)
    assert message.startswith("--save-baseline") and kind in message and "\n" not in message, message
    assert check_file_target(tmp_path / "new.json", "--save-baseline") == tmp_path / "new.json"
