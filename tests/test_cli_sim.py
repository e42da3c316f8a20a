"""sim.draw, sim.teach and sim.bench under the output policy, through the command line.

A drawing whose printed line, files, signal, file-size limit or environment (``MUJOCO_GL``) is the
point runs ``python -m ...`` as a subprocess; a refusal before any work, or a drawing compared with
another, is ``main(argv)`` in this process (the same code without the interpreter's start).
"""

from __future__ import annotations

import json
import os
import re
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from runio import FILE_MODE, visible_entries
from test_cli_experiments import in_process
from test_cli_runio import assert_complete_set

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def sim(*args, env=None, timeout=300, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *map(str, args)], cwd=ROOT, env=env or ENV, capture_output=True,
                          text=True, timeout=timeout, **kw)


def refused(capsys, monkeypatch, module: str, *args):
    """``module.main(args)`` in this process, where building the robot fails the test: a refusal comes before any work."""
    import sim.robot

    monkeypatch.setattr(sim.robot, "DrawingRobot", lambda *a, **k: pytest.fail(f"{module} started its work with {args}"))
    return in_process(capsys, module, *args)


def one_line_error(p, code: int = 2) -> str:
    assert p.returncode == code, (p.returncode, p.stderr)
    assert "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    return lines[0]


@pytest.fixture(scope="module")
def circle(tmp_path_factory) -> Path:
    """A 10 cm circle in 4 s at 50 Hz, metres in the table frame."""
    u = np.linspace(0.0, 2 * np.pi, 201)
    path = tmp_path_factory.mktemp("paths") / "circle.npy"
    np.save(path, 0.05 * np.column_stack([np.cos(u) - 1.0, np.sin(u)]))
    return path


#: A GL backend mujoco does not know: a drawing renders nothing, so with it a drawing must lose nothing.
BOGUS_GL = {**ENV, "MUJOCO_GL": "bogus"}


@pytest.fixture(scope="module")
def drawn_run(circle, tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """``python -m sim.draw circle.npy --out DIR`` under ``MUJOCO_GL=bogus``: its folder and its process.

    Nothing a drawing does renders (only ``--png`` does), so every test of this drawing also shows
    that an unknown GL backend breaks none of it.
    """
    out = tmp_path_factory.mktemp("drawn") / "set"
    p = sim("sim.draw", circle, "--out", out, env=BOGUS_GL)
    assert p.returncode == 0, p.stderr
    return out, p


@pytest.fixture(scope="module")
def drawn(drawn_run) -> Path:
    return drawn_run[0]


def test_a_drawing_prints_one_summary_line_and_keeps_the_details_in_drawing_json(drawn_run):
    out, p = drawn_run
    lines = p.stdout.strip().splitlines()
    assert len(lines) == 1, p.stdout
    m = re.fullmatch(r"contact ([0-9.]+) %, ink ([0-9.]+) mm RMS from the command, shape ([0-9.]+) mm RMS from the "
                     r"curve, (\d+)x real time \((\d+)x per CPU second\); wrote drawing.npz, drawing.json, "
                     r"drawing.png, run.json to .* \(run .*\)", lines[0])
    assert m, lines[0]
    meta = json.loads((out / "drawing.json").read_text())
    assert float(m.group(1)) == pytest.approx(100 * meta["contact_fraction"], abs=0.05)
    assert float(m.group(2)) == pytest.approx(meta["drawn_rms_mm"], abs=5e-4)
    assert float(m.group(3)) == pytest.approx(meta["shape_rms_mm"], abs=5e-4)
    assert meta["plant"]["name"] == "realistic" and meta["control"] == "servo"  # the default robot


def test_drawing_png_shows_commanded_and_drawn_paths_and_the_error(drawn):
    import matplotlib.image

    img = matplotlib.image.imread(drawn / "drawing.png")
    assert img.shape[0] > 300 and img.shape[1] > 2 * img.shape[0]  # two panels side by side
    assert img[..., :3].std() > 0.05  # not blank
    z = np.load(drawn / "drawing.npz")
    assert len(z["error_t"]) == len(z["drawn_error_m"]) == len(z["shape_error_m"]) > 100
    assert np.all(z["shape_error_m"] <= z["drawn_error_m"] + 1e-8)  # the curve is nearer than its point (chords: nm)


def test_a_csv_path_draws_like_the_same_npy(circle, drawn, tmp_path, capsys):
    xy = np.load(circle)
    csv = tmp_path / "circle.csv"
    csv.write_text("x_m,y_m\n" + "\n".join(f"{x!r},{y!r}" for x, y in xy.tolist()) + "\n")
    p = in_process(capsys, "sim.draw", csv, "--out", tmp_path / "o")
    assert p.returncode == 0, p.stderr
    a, b = np.load(tmp_path / "o" / "drawing.npz"), np.load(drawn / "drawing.npz")
    np.testing.assert_array_equal(a["commanded"], b["commanded"])
    np.testing.assert_array_equal(a["drawn"], b["drawn"])


@pytest.mark.parametrize("make, needle", [
    (lambda d: d, "is a directory"),
    (lambda d: "/dev/zero", "is not a regular file"),
    (lambda d: (d / "t.npy").write_text("0,0\n1,1\n") and d / "t.npy", "is not a .npy file"),
    (lambda d: (np.save(d / "o.npy", np.array([{"x": 1}], dtype=object), allow_pickle=True), d / "o.npy")[1],
     "pickled Python objects"),
    (lambda d: (np.save(d / "s.npy", np.zeros((4, 3))), d / "s.npy")[1], "shape (4, 3)"),
    (lambda d: (np.save(d / "n.npy", np.array([[0.0, 0.0], [np.nan, 0.0]])), d / "n.npy")[1], "sample 1 is (nan, 0.0)"),
    (lambda d: (d / "c.csv").write_text("0,0\n0.01,x\n") and d / "c.csv", "line 2 is not two numbers"),
])
def test_a_malformed_path_file_is_one_line_saying_what_was_wrong_and_expected(tmp_path, capsys, monkeypatch, make, needle):
    src = tmp_path / "src"
    src.mkdir()
    err = one_line_error(refused(capsys, monkeypatch, "sim.draw", make(src), "--out", tmp_path / "o"))
    assert needle in err and "expected" in err, err
    assert not (tmp_path / "o").exists()


def test_a_drawing_is_one_traceable_set_with_the_one_mode(drawn):
    m = assert_complete_set(drawn)
    assert set(m["files"]) == {"drawing.npz", "drawing.json", "drawing.png"}
    assert json.loads((drawn / "drawing.json").read_text())["run_id"] == m["run_id"]
    assert {p.stat().st_mode & 0o777 for p in drawn.iterdir()} == {FILE_MODE}


def test_draw_refuses_a_non_empty_out_without_overwrite(drawn, circle, capsys, monkeypatch):
    before = {n: (drawn / n).read_bytes() for n in visible_entries(drawn)}
    err = one_line_error(refused(capsys, monkeypatch, "sim.draw", circle, "--out", drawn))
    assert "is not empty" in err and "--overwrite" in err
    assert {n: (drawn / n).read_bytes() for n in visible_entries(drawn)} == before


def test_draw_refuses_an_empty_out_and_an_out_below_a_file(circle, tmp_path, capsys, monkeypatch):
    assert "--out is empty" in one_line_error(refused(capsys, monkeypatch, "sim.draw", circle, "--out", ""))
    (tmp_path / "afile").write_text("x")
    err = one_line_error(refused(capsys, monkeypatch, "sim.draw", circle, "--out", tmp_path / "afile" / "sub"))
    assert "cannot create the folder: Not a directory" in err
    assert os.listdir(tmp_path) == ["afile"]


@pytest.mark.parametrize("rate, needle", [("1e-3", "2e+05 s (2.3 days) of simulated time"),
                                          ("0.05", "4e+03 s (1.1 h) of simulated time")])
def test_draw_refuses_requests_no_machine_serves_before_any_work(circle, tmp_path, capsys, monkeypatch, rate, needle):
    err = one_line_error(refused(capsys, monkeypatch, "sim.draw", circle, "--out", tmp_path / "o", "--rate", rate))
    assert needle in err and "raise it with --max-sim-s" in err, err
    assert not (tmp_path / "o").exists()


def test_draw_refuses_a_memory_estimate_above_the_limit(circle, tmp_path, capsys, monkeypatch):
    err = one_line_error(refused(capsys, monkeypatch, "sim.draw", circle, "--out", tmp_path / "o", "--max-memory-gb", "0.001"))
    assert "of memory; the limit is 1.0 MB (raise it with --max-memory-gb" in err, err


def test_teach_refuses_a_huge_duration_and_a_negative_seed(tmp_path, capsys, monkeypatch):
    err = one_line_error(refused(capsys, monkeypatch, "sim.teach", "--out", tmp_path / "o", "--duration", "1e9"))
    assert "1e+09 s (11574.1 days) of simulated time" in err and "--max-sim-s" in err
    err = one_line_error(refused(capsys, monkeypatch, "sim.teach", "--out", tmp_path / "o", "--duration", "1e9",
                                 "--max-sim-s", "1e10"))
    assert "of memory" in err and "--max-memory-gb" in err
    err = one_line_error(refused(capsys, monkeypatch, "sim.teach", "--out", tmp_path / "o", "--seed", "-1"))
    assert err == "error: --seed must be >= 0; got -1"
    assert not (tmp_path / "o").exists()


def test_a_full_disk_leaves_no_drawing_npz_without_its_json(circle, tmp_path):
    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))  # drawing.npz is ~0.4 MB

    p = sim("sim.draw", circle, "--out", tmp_path / "o", preexec_fn=limit)
    err = one_line_error(p, code=1)
    assert err.startswith(f"error: cannot write {tmp_path / 'o' / 'drawing.npz'}: File too large"), err
    assert err.endswith("; nothing written")
    assert not (tmp_path / "o").exists()


def test_an_immutable_out_is_one_line(circle, tmp_path, capsys, monkeypatch):
    out = tmp_path / "imm"
    out.mkdir()
    if subprocess.run(["chattr", "+i", str(out)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available here")
    try:
        p = refused(capsys, monkeypatch, "sim.draw", circle, "--out", out)
    finally:
        subprocess.run(["chattr", "-i", str(out)], check=True)
    assert one_line_error(p) == f"error: --out {out} is not writable: Operation not permitted"


def test_a_bogus_gl_backend_breaks_nothing_that_does_not_render(circle, drawn_run, tmp_path):
    out, p = drawn_run  # drawn under MUJOCO_GL=bogus
    assert p.returncode == 0, p.stderr
    assert_complete_set(out)
    p = sim("sim.draw", circle, "--out", tmp_path / "b", "--png", env=BOGUS_GL)
    assert p.returncode == 0, p.stderr
    assert "skipped the PNG snapshot: MUJOCO_GL='bogus' is not a backend mujoco knows" in p.stderr
    assert not (tmp_path / "b" / "scene.png").exists() and (tmp_path / "b" / "drawing.json").exists()


def test_files_of_sim_and_experiments_have_the_one_mode(drawn, tmp_path, capsys):
    p = in_process(capsys, "experiments.min_jerk", "--out", tmp_path / "mj")
    assert p.returncode == 0, p.stderr
    modes = {p.stat().st_mode & 0o777 for d in (drawn, tmp_path / "mj") for p in d.iterdir()}
    assert modes == {FILE_MODE}


def test_ctrl_c_in_a_long_drawing_acts_within_seconds_without_a_traceback(tmp_path):
    u = np.linspace(0.0, 2 * np.pi, 10001)  # 200 s at 50 Hz: seconds of IK and simulation, even on an idle machine
    path = tmp_path / "long.npy"
    np.save(path, 0.05 * np.column_stack([np.cos(u) - 1.0, np.sin(u)]))
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "sim.draw", str(path), "--out", str(out)], cwd=ROOT, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not any(n.startswith(".runio-stage") for n in (os.listdir(out) if out.is_dir() else [])):
        assert time.time() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    time.sleep(1.0)  # inside the build, the IK or the simulation
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    latency = time.perf_counter() - t0
    print(f"sim.draw Ctrl-C acted in {latency:.2f} s")
    assert proc.returncode == 130, (proc.returncode, stderr)  # -2 would mean it had finished and was exiting
    assert "Traceback" not in stderr and stderr.strip().splitlines()[-1] == "interrupted; nothing written"
    assert not out.exists()
    assert latency < 5.0


def test_sim_bench_checks_its_folder_before_the_benchmark(tmp_path, capsys, monkeypatch):
    (tmp_path / "keep.txt").write_text("x")
    t0 = time.perf_counter()
    err = one_line_error(refused(capsys, monkeypatch, "sim.bench", "--out", tmp_path, "--repeat", "1"))  # no robot built
    assert "is not empty" in err and time.perf_counter() - t0 < 10
    assert one_line_error(refused(capsys, monkeypatch, "sim.bench", "--repeat", "0")) == "error: --repeat must be >= 1; got 0"


def test_a_read_only_out_is_one_line_before_any_work(circle, tmp_path):
    """A read-only bind mount of --out in a private mount namespace (root ignores permission bits)."""
    out = tmp_path / "ro"
    out.mkdir()
    probe = subprocess.run(["unshare", "-m", "sh", "-c", f"mount --bind {out} {out} && mount -o remount,bind,ro {out}"],
                           capture_output=True)
    if probe.returncode != 0:
        pytest.skip(f"no private read-only mount here: {probe.stderr.decode().strip()}")
    script = (f"mount --bind {out} {out} && mount -o remount,bind,ro {out} && "
              f"exec {sys.executable} -m sim.draw {circle} --out {out}")
    p = subprocess.run(["unshare", "-m", "sh", "-c", script], cwd=ROOT, env=ENV, capture_output=True, text=True,
                       timeout=120)
    assert one_line_error(p) == f"error: --out {out} is not writable: Read-only file system"
    assert os.listdir(out) == []
