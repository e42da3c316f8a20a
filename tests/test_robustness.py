"""The robustness study on Dask: a tiny study on LocalClusters, the same numbers for any worker count, resume, failures."""

import json

import numpy as np
import pytest

from experiments import robustness as rb
from runio.folder import WORK_JOURNAL

#: the CI study runs on this plant (the study's default)
PLANT = "realistic"


def _lines(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def _journal(out):
    """Where a study in ``out`` keeps its journal: the run folder's hidden journal folder."""
    return out / WORK_JOURNAL / rb.JOURNAL


def _without_timing(recs):
    return [{k: v for k, v in r.items() if k != "timing"} for r in recs]


@pytest.fixture(scope="module")
def two_workers(tmp_path_factory):
    out = tmp_path_factory.mktemp("rob2")
    assert rb.main(["--out", str(out), "--episodes", "2", "--workers", "2", "--plant", PLANT, "--quiet"]) == 0
    return out


def test_study_writes_its_outputs(two_workers):
    out = two_workers
    recs = _lines(out / "episodes.jsonl")
    assert [r["index"] for r in recs] == [0, 1]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == 2 and summary["finished"] + summary["failed"] == 2
    assert summary["study"]["workers"] == 2
    ok = [r for r in recs if r["status"] == "ok"]
    for name, *_ in rb.CLAIMS:  # the fractions are those of the lines
        assert summary["claims"][name]["holds"] == sum(r["claims"][name]["holds"] for r in ok)
    for r in ok:
        assert set(r["methods"]) == set(rb.METHODS)
        assert all(np.isfinite(m["drawn_mse_m2"]) and m["drawn_mse_m2"] > 0 for m in r["methods"].values())
        assert r["plant"] and r["drawn"]["lobe"] in rb.LOBES
    assert (out / "robustness.png").stat().st_size > 10_000
    assert summary["worst_episode"]["reproduced_bit_for_bit"] is True
    assert (out / "worst_episode.rrd").stat().st_size > 10_000


def test_one_worker_on_an_existing_scheduler_gives_the_same_numbers_and_resumes(two_workers, tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address="127.0.0.1:0",
                      scheduler_kwargs={"dashboard": False}) as cluster:  # no fixed port another cluster may hold
        addr = cluster.scheduler_address
        common = ["--out", str(tmp_path), "--scheduler", addr, "--plant", PLANT, "--quiet", "--no-recording"]
        assert rb.main(common + ["--episodes", "1"]) == 0
        first = _lines(tmp_path / "episodes.jsonl")
        assert rb.main(common + ["--episodes", "2"]) == 2  # a non-empty --out needs --resume or --overwrite
        assert rb.main(common + ["--episodes", "2", "--resume"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["study"]["ran_now"] == 1 and summary["study"]["workers"] == 1
    one = _lines(tmp_path / "episodes.jsonl")
    assert one[:1] == first  # resumed episodes are kept as they were, timing included
    assert _without_timing(one) == _without_timing(_lines(two_workers / "episodes.jsonl"))


def test_resume_after_an_interruption_keeps_the_journal_and_completes_the_set(two_workers, tmp_path):
    lines = (two_workers / "episodes.jsonl").read_text().splitlines(keepends=True)
    _journal(tmp_path).parent.mkdir()
    _journal(tmp_path).write_text(lines[1] + lines[0] + lines[1][:40])  # killed while writing a line
    assert rb.main(["--out", str(tmp_path), "--episodes", "2", "--resume", "--plant", PLANT, "--quiet", "--no-recording"]) == 0
    assert not _journal(tmp_path).parent.exists()
    assert (tmp_path / "episodes.jsonl").read_text() == "".join(lines[:2])  # kept as they were, sorted
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["study"]["ran_now"] == 0 and summary["episodes"] == 2 and summary["run_id"]
    assert (tmp_path / "run.json").exists()


def test_failed_episode_is_recorded_and_counted(monkeypatch):
    from experiments import figure_eight

    def broken(robot, cfg, **kw):
        raise figure_eight.ExperimentError("phase 'production (dmp_batch)' failed: IKError: unreachable")

    monkeypatch.setattr(figure_eight, "pipeline", broken)
    rec = rb.run_episode(0, 5, plant="ideal")
    assert rec["status"] == "failed" and "IKError: unreachable" in rec["error"]
    assert rec["drawn"]["lobe"] in rb.LOBES and rec["index"] == 5
    ok = {**rec, "status": "ok", "error": None, "methods": {m: {"drawn_mse_m2": v, "cartesian_mse_m2": c, "drawn_rms_mm": 1.0,
          "shape_rms_mm": 1.0, "contact_fraction": 1.0} for m, v, c in zip(rb.METHODS, (1.0, 1.0, 1.5), (1.0, 2.0, 10.0))},
          "timing": {"wall_s": 1.0, "drawing_realtime_factor": [60.0]}}
    ok["claims"] = rb.claims_of(ok["methods"])
    s = rb.summarise([rec, ok])
    assert s["failed"] == 1 and s["finished"] == 1 and s["failure_kinds"] == {"ExperimentError": 1}
    assert s["claims"]["update_within_15pct_of_batch_dmpplus"] == {"holds": 1, "of": 1, "fraction": 1.0}
    assert s["claims"]["dmpplus_batch_at_most_half_of_dmp"]["holds"] == 0  # 1 / 1.5 > 0.5
    assert s["claim_does_not_hold"]["dmpplus_batch_at_most_half_of_dmp"][0]["index"] == 5
    # the same claims on the commanded path, apart: the batch fit's command is 0.2 x DMP's (holds)
    assert s["claims_commanded"]["dmpplus_batch_at_most_half_of_dmp"]["holds"] == 1
    assert s["claims_commanded"]["update_within_15pct_of_batch_dmpplus"]["holds"] == 1
    assert s["claim_ratio_quantiles_commanded"]["update_within_15pct_of_batch_dmpplus"]["q50"] == 0.5
    text = rb.summary_markdown(s)
    assert "| DMP+ batch <= 0.5 x DMP batch (drawn MSE) | 0 / 1 |" in text
    assert "| DMP+ batch <= 0.5 x DMP batch (commanded MSE) | 1 / 1 |" in text


def test_episode_parameters_depend_only_on_seed_and_index():
    a, _ = rb.draw_episode(3, 7, plant="ideal")
    b, _ = rb.draw_episode(3, 7, plant="ideal")
    c, _ = rb.draw_episode(3, 8, plant="ideal")
    assert a == b and a != c
    lo, hi = rb.PERSON_RANGES["hand_lag_s"]
    assert lo <= a.hand_lag_s <= hi
    assert rb.SCALE_SMALLER[0] <= a.lobe_scale <= rb.SCALE_LARGER[1] and abs(a.lobe_scale - 1) >= 0.15


def test_resume_ignores_a_torn_last_line_and_refuses_another_study(two_workers, tmp_path):
    path = tmp_path / "episodes.jsonl"
    lines = (two_workers / "episodes.jsonl").read_text().splitlines(keepends=True)
    path.write_text(lines[0] + '{"version": 1, "se')
    control = rb.DEFAULT_CONTROL[PLANT]
    assert list(rb.read_episodes(path, 0, PLANT, control, 2)) == [0]
    with pytest.raises(rb.ExperimentError, match="line 1: the line belongs to another study"):
        rb.read_episodes(path, 1, PLANT, control, 2)


def test_bad_arguments_are_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(rb, "CONNECT_TIMEOUT_S", 1)
    assert rb.main(["--out", str(tmp_path / "a"), "--episodes", "0"]) == 2
    assert "--episodes must be >= 1" in capsys.readouterr().err
    assert rb.main(["--out", str(tmp_path / "b"), "--resume"]) == 2
    assert "holds no episodes.jsonl" in capsys.readouterr().err
    assert rb.main(["--out", str(tmp_path / "c"), "--scheduler", "tcp://127.0.0.1:9", "--episodes", "1"]) == 2
    assert "cannot connect" in capsys.readouterr().err


# ---------------------------------------------------------------- the command line's refusals (QA pass)
import os  # noqa: E402
import signal  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import textwrap  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
CMD = [sys.executable, "-m", "experiments.robustness"]
CORES = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def _cli(*args, timeout=120):
    return subprocess.run(CMD + [str(a) for a in args], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=timeout)


def _refusal(p) -> str:
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    return lines[0]


def _refused_in_process(capsys, monkeypatch, *args) -> str:
    """``main(args)`` in this process (no interpreter start); no cluster may start: the one line of its refusal."""
    monkeypatch.setattr(rb, "_local_cluster", _no_cluster)
    capsys.readouterr()
    try:
        code = rb.main([str(a) for a in args])
    except SystemExit as exc:  # refused by the argument parser
        code = exc.code
    err = capsys.readouterr().err
    from types import SimpleNamespace

    return _refusal(SimpleNamespace(returncode=code, stderr=err))


@pytest.mark.parametrize("argv, message", [
    # 1. a traceback (ValueError: missing port number), exit 1
    (["--scheduler", "nonsense"], "error: --scheduler 'nonsense' is not a scheduler address (missing port number"),
    (["--scheduler", "inproc://x"], "error: --scheduler 'inproc://x' is not a scheduler address (scheme 'inproc'"),
    (["--scheduler", "tcp://127.0.0.1:0"], "error: --scheduler 'tcp://127.0.0.1:0' is not a scheduler address"),
    # 4. a LocalCluster of 100000 processes was started
    (["--workers", "100000"], f"error: --workers 100000 is more than 4 per core ({4 * CORES} on this machine's {CORES} cores)"),
    # 5. about 4 CPU-days were accepted
    (["--episodes", "100000"], "error: this run would need 3.5e+05 s (4.1 days) of CPU time (an estimate: 3.5 CPU-s per "
     "episode x 100001); the limit is 7.2e+03 s (2.0 h) (raise it with --max-cpu-hours if you mean it)"),
    (["--episodes", "20", "--max-cpu-hours", "0.01"], "error: this run would need 73.5 s of CPU time"),
    (["--max-cpu-hours", "nan"], "error: argument --max-cpu-hours: must be a positive number; got 'nan' (see --help)"),
])
def test_refusals_are_one_line_before_any_work(tmp_path, capsys, monkeypatch, argv, message):
    out = tmp_path / "o"
    if "--episodes" not in argv:
        argv = argv + ["--episodes", "1"]
    err = _refused_in_process(capsys, monkeypatch, "--out", out, *argv, "--quiet")
    assert err.startswith(message), err
    assert not out.exists()


def test_empty_out_is_named_as_such_through_python_m():
    # 6. was "--out . is /work/..., the current folder"; the one refusal run as a user would (exit code, no traceback)
    assert _refusal(_cli("--out", "", "--episodes", "1", timeout=600)) == ("error: --out is empty; expected a folder "
                                                                          "path such as out/run1")


def test_unreachable_scheduler_is_refused_within_seconds_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    # 2. a 10 s timeout, then an empty episodes.partial.jsonl that made the next plain run refuse the folder
    out = tmp_path / "o"
    t0 = time.perf_counter()
    err = _refused_in_process(capsys, monkeypatch, "--out", out, "--scheduler", "tcp://127.0.0.1:1", "--episodes", "1",
                              "--quiet")
    elapsed = time.perf_counter() - t0
    assert err.startswith(f"error: --scheduler tcp://127.0.0.1:1: cannot connect within {rb.CONNECT_TIMEOUT_S:g} s"), err
    assert rb.CONNECT_TIMEOUT_S <= 5 and elapsed < rb.CONNECT_TIMEOUT_S + 15  # the connect's own timeout, not more
    assert not out.exists()


def test_a_local_cluster_never_has_more_workers_than_episodes_and_a_failed_start_leaves_nothing(tmp_path, monkeypatch, capsys):
    asked = []

    def no_cluster(n):
        asked.append(n)
        raise rb.ExperimentError("no cluster in this test")

    monkeypatch.setattr(rb, "_local_cluster", no_cluster)
    out = tmp_path / "o"
    assert rb.main(["--out", str(out), "--episodes", "1", "--workers", "2", "--quiet"]) == 2
    assert asked == [1]
    assert capsys.readouterr().err.strip() == "error: no cluster in this test"
    assert not out.exists()  # the empty journal is removed, so the folder the run made goes too


def test_ctrl_c_keeps_the_journal_says_so_and_closes_the_cluster_quietly(tmp_path):
    # 3. "the previous results in ... are untouched" when there were none, and leaked-semaphore warnings
    out = tmp_path / "o"
    proc = subprocess.Popen(CMD + ["--out", str(out), "--episodes", "4", "--workers", "2", "--quiet", "--no-recording"],
                            cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.time() + 240
        journal = _journal(out)
        while not (journal.exists() and journal.read_text().count("\n") >= 1):  # an episode finished
            assert time.time() < deadline and proc.poll() is None, proc.communicate()
            time.sleep(0.1)
        t0 = time.perf_counter()
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C does: the whole process group
        _, stderr = proc.communicate(timeout=90)
        waited = time.perf_counter() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 130, stderr
    kept = len(journal.read_text().splitlines())
    assert kept >= 1
    s = "s are" if kept != 1 else " is"
    assert stderr.strip().splitlines() == [
        f"interrupted; nothing written; the {kept} finished episode{s} kept in {journal}: "
        "run the same command with --resume to continue"], stderr
    assert sorted(os.listdir(out)) == [WORK_JOURNAL]  # the journal is out of sight, nothing else is left
    assert waited < rb.WAIT_IDLE_S + 30  # the running episodes end (~5 s measured at load 4.5), then the cluster closes


# ---------------------------------------------------------------- interrupted studies and what --resume trusts
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import runio  # noqa: E402


def _no_cluster(n):
    raise AssertionError("the study started a cluster although its input should have been refused")


def _resume_refusal(capsys, monkeypatch, out, *extra) -> str:
    """``--resume`` on ``out`` in this process: the one stderr line of its refusal (no cluster is started)."""
    monkeypatch.setattr(rb, "_local_cluster", _no_cluster)
    code = rb.main(["--out", str(out), "--resume", "--plant", PLANT, "--quiet", "--no-recording", *extra])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def _copy_set(src, dst):
    dst.mkdir(exist_ok=True)
    for n in runio.visible_entries(src):
        (dst / n).write_bytes((src / n).read_bytes())
    return {n: (dst / n).read_bytes() for n in runio.visible_entries(dst)}


def test_a_plain_rerun_of_an_interrupted_study_says_use_resume(two_workers, tmp_path, capsys, monkeypatch):
    line = (two_workers / "episodes.jsonl").read_text().splitlines(keepends=True)[0]
    _journal(tmp_path).parent.mkdir()
    _journal(tmp_path).write_text(line)
    monkeypatch.setattr(rb, "_local_cluster", _no_cluster)
    assert rb.main(["--out", str(tmp_path), "--episodes", "2", "--plant", PLANT, "--quiet"]) == 2
    assert capsys.readouterr().err.strip() == (f"error: --out {tmp_path} holds the journal of an interrupted study "
                                               "(1 finished episode); use --resume to continue it (or --overwrite to "
                                               "start afresh)")
    assert _journal(tmp_path).read_text() == line and runio.visible_entries(tmp_path) == []


def test_resume_with_fewer_episodes_than_the_set_is_refused_and_the_set_stays_consistent(two_workers, tmp_path, capsys,
                                                                                          monkeypatch):
    before = _copy_set(two_workers, tmp_path)
    err = _resume_refusal(capsys, monkeypatch, tmp_path, "--episodes", "1")
    assert err == (f"error: --resume cannot trust {tmp_path / 'episodes.jsonl'} line 2: index 1 is beyond this "
                   "study's --episodes 1 (indices 0 to 0); pass --episodes 2 or more to continue it")
    assert {n: (tmp_path / n).read_bytes() for n in runio.visible_entries(tmp_path)} == before
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["episodes"] == len(_lines(tmp_path / "episodes.jsonl")) == 2


def _valid_line(two_workers) -> dict:
    return json.loads((two_workers / "episodes.jsonl").read_text().splitlines()[0])


def _corrupt(rec: dict, case: str) -> bytes:
    r = json.loads(json.dumps(rec))
    if case == "a list":
        return b"[1, 2, 3]"
    if case == "a number":
        return b"42"
    if case == "no index":
        del r["index"]
    if case == "text index":
        r["index"] = "0"
    if case == "float index":
        r["index"] = 0.0
    if case == "negative index":
        r["index"] = -5
    if case == "huge index":
        r["index"] = 1_000_000
    if case == "no status":
        del r["status"]
    if case == "NaN metric":
        return json.dumps(r).replace('"drawn_mse_m2": ', '"drawn_mse_m2": NaN, "x": ', 1).encode()
    if case == "1e999 metric":
        return json.dumps(r).replace('"drawn_mse_m2": ', '"drawn_mse_m2": 1e999, "x": ', 1).encode()
    if case == "deep nesting":
        return b'{"drawn": ' + b"[" * 100_000 + b"]" * 100_000 + b"}"
    if case == "not UTF-8":
        return json.dumps(r).encode()[:-1] + b' "\xff\xfe"}'
    if case == "edited claims":
        name = rb.CLAIMS[0][0]
        r["claims"][name]["holds"] = not r["claims"][name]["holds"]
    if case == "edited drawn":
        r["drawn"]["lobe_scale"] = 1.0
    if case == "zero commanded MSE":  # a claim's ratio on the commanded path divides by it
        r["methods"][rb.METHODS[0]]["cartesian_mse_m2"] = 0.0
    return json.dumps(r).encode()


CASES = {
    "a list": "holds a JSON list, not an object", "a number": "holds a JSON int, not an object",
    "no index": "index is None", "text index": "index is '0'", "float index": "index is 0.0",
    "negative index": "index -5 is negative", "huge index": "index 1000000 is beyond this study's --episodes 2",
    "no status": "status is None", "NaN metric": "holds NaN, which is not a JSON number",
    "1e999 metric": "number 1e999 is not finite", "deep nesting": "is nested too deeply",
    "not UTF-8": "is not UTF-8 text", "edited claims": "claims do not follow", "edited drawn": "drawn parameters are not",
    "zero commanded MSE": "cartesian_mse_m2 is 0.0; expected a positive number",
}


@pytest.mark.parametrize("which", ["episodes.jsonl", "journal"])
@pytest.mark.parametrize("case", list(CASES))
def test_resume_refuses_a_line_it_cannot_trust_naming_the_line(two_workers, tmp_path, capsys, monkeypatch, case, which):
    rec = _valid_line(two_workers)
    good = json.dumps(rec).encode() + b"\n"
    if which == "episodes.jsonl":  # the previous set, edited
        _copy_set(two_workers, tmp_path)
        path = tmp_path / "episodes.jsonl"
    else:  # the journal of an interrupted study
        path = _journal(tmp_path)
        path.parent.mkdir()
    path.write_bytes(good + _corrupt(rec, case) + b"\n")
    before = {p.relative_to(tmp_path): p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    err = _resume_refusal(capsys, monkeypatch, tmp_path, "--episodes", "2")
    assert err.startswith(f"error: --resume cannot trust {path} line 2: ") and CASES[case] in err, err
    assert {p.relative_to(tmp_path): p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before


def test_resume_refuses_an_episode_that_differs_between_the_set_and_the_journal(two_workers, tmp_path):
    rec = _valid_line(two_workers)
    (tmp_path / "episodes.jsonl").write_text(json.dumps(rec) + "\n")
    other = {**rec, "timing": {**rec["timing"], "wall_s": rec["timing"]["wall_s"] + 1}}
    _journal(tmp_path).parent.mkdir()
    _journal(tmp_path).write_text(json.dumps(other) + "\n")
    with pytest.raises(rb.ExperimentError, match="line 1: episode 0 differs from .*episodes.jsonl line 1"):
        rb.resume_episodes([tmp_path / "episodes.jsonl", _journal(tmp_path)], 0, PLANT, rb.DEFAULT_CONTROL[PLANT], 2)


def _mutations(rec: dict):
    """Lines near a real one: fields dropped, replaced by arbitrary JSON, or the bytes themselves arbitrary."""
    leaf = st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8)
    anyjson = st.recursive(leaf, lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=5), c, max_size=3),
                           max_leaves=8)
    paths = [(k,) for k in rec] + [("methods", m, k) for m in rb.METHODS for k in rec["methods"][m]] + \
            [("drawn", k) for k in rec["drawn"]] + [("timing", k) for k in rec["timing"]]

    def mutate(args):
        path, value, drop = args
        r = json.loads(json.dumps(rec))
        d = r
        for k in path[:-1]:
            d = d[k]
        if drop:
            d.pop(path[-1], None)
        else:
            d[path[-1]] = value
        return json.dumps(r).encode()

    near = st.tuples(st.sampled_from(paths), anyjson, st.booleans()).map(mutate)
    return near | st.binary(max_size=60) | anyjson.map(lambda v: json.dumps(v).encode()) | st.just(json.dumps(rec).encode())


@pytest.fixture(scope="module")
def valid_rec(two_workers):
    return _valid_line(two_workers)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_resume_reads_arbitrary_lines_into_a_result_or_a_one_line_refusal(valid_rec, tmp_path_factory, data):
    lines = data.draw(st.lists(_mutations(valid_rec), min_size=1, max_size=4))
    torn = data.draw(st.booleans())
    folder = tmp_path_factory.mktemp("fuzz")
    path = folder / "episodes.jsonl"
    path.write_bytes(b"\n".join(lines) + (b"" if torn else b"\n"))
    control = rb.DEFAULT_CONTROL[PLANT]
    try:
        done = rb.resume_episodes([path], 0, PLANT, control, 2)
    except rb.ExperimentError as exc:
        msg = str(exc)
        assert "\n" not in msg and msg.startswith(f"--resume cannot trust {path} line ") or msg.startswith("--resume cannot read")
        return
    assert set(done) <= {0, 1}
    for i, rec in done.items():  # whatever is kept is a line the study itself could have written
        assert rec["index"] == i and rec["status"] in ("ok", "failed")
        if rec["status"] == "ok":
            assert rec["claims"] == rb.claims_of(rec["methods"])
        rb.summarise(list(done.values()))


def test_a_killed_study_keeps_its_journal_out_of_sight_and_resumes_into_a_consistent_set(two_workers, tmp_path, capsys,
                                                                                          monkeypatch):
    line = (two_workers / "episodes.jsonl").read_text().splitlines(keepends=True)[0]
    out = tmp_path / "o"
    code = (f"import os, runio\nrun = runio.RunFolder({str(out)!r}).__enter__()\n"
            f"runio.write_text(run.path('episodes.jsonl'), 'half')\n"
            f"open(run.journal_path({rb.JOURNAL!r}), 'w').write({line!r})\n"
            "os._exit(9)  # killed: no cleanup, the lock and the staging folder left behind\n")
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=ENV, check=False)
    assert runio.visible_entries(out) == [] and _journal(out).read_text() == line
    monkeypatch.setattr(rb, "_local_cluster", _no_cluster)
    assert rb.main(["--out", str(out), "--episodes", "2", "--plant", PLANT, "--quiet"]) == 2
    assert "use --resume to continue it" in capsys.readouterr().err
    assert rb.main(["--out", str(out), "--episodes", "1", "--resume", "--plant", PLANT, "--quiet", "--no-recording"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert (out / "episodes.jsonl").read_text() == line and summary["episodes"] == 1 and summary["study"]["ran_now"] == 0
    assert not (out / WORK_JOURNAL).exists() and not [n for n in os.listdir(out) if n.startswith(".runio")]


def _finished_episodes(n: int) -> list[dict]:
    """``n`` fabricated finished episode lines with the fields ``summarise`` reads."""
    rng = np.random.default_rng(n)
    recs = []
    for i in range(n):
        methods = {m: {"drawn_mse_m2": float(v * 1e-6), "cartesian_mse_m2": float(0.5 * v * 1e-6),
                       "drawn_rms_mm": float(np.sqrt(v)), "shape_rms_mm": 1.0, "contact_fraction": 1.0}
                   for m, v in zip(rb.METHODS, rng.uniform([0.2, 0.2, 2.0], [0.3, 0.3, 3.0]))}
        recs.append({"status": "ok", "index": i, "methods": methods, "claims": rb.claims_of(methods),
                     "drawn": {"lobe": rb.LOBES[i % 2], "lobe_scale": 0.7, "duration_s": 10.0, "hand_lag_s": 0.1,
                               "hand_tremor_rms_m": 3e-4},
                     "timing": {"wall_s": 1.0, "cpu_s": 1.0, "drawing_realtime_factor": [40.0]}})
    return recs


@pytest.mark.parametrize("n", [4, 19, 20, 25])
def test_summary_names_claims_in_words_and_gives_tail_quantiles_from_20_episodes_on(n):
    text = rb.summary_markdown(rb.summarise(_finished_episodes(n)))
    for name, *_ in rb.CLAIMS:
        assert rb.claim_words(name) in text and name not in text
    assert "DMP+ update <= 1.15 x DMP+ batch (drawn MSE)" in text
    if n >= 20:
        assert f"95 % ratio (n = {n})" in text and f"ink RMS 5 % (n = {n}) [mm]" in text
        assert "not given" not in text
    else:
        assert "5 %" not in text.split("|", 1)[1] and "95 %" not in text.split("|", 1)[1]  # no quantile column
        assert f"The 5 % and 95 % quantiles are not given: {n} finished episodes, fewer than the 20" in text
        assert f"median ratio (n = {n})" in text


def test_the_local_cluster_takes_no_fixed_port_and_joins_its_workers_on_close(tmp_path):
    """Another cluster holding Dask's default port 8787 changes nothing; every worker exits by itself (code 0)."""
    script = tmp_path / "cluster.py"
    script.write_text(textwrap.dedent("""
        import socket, sys
        from experiments.robustness_cluster import close_cluster, local_cluster

        if __name__ == "__main__":
            holder = socket.socket()
            try:
                holder.bind(("0.0.0.0", 8787)); holder.listen()  # as another engineer's cluster would
            except OSError:
                pass  # held already: the same situation
            client, cluster = local_cluster(2)
            port = cluster.scheduler.http_server.port
            procs = [w.process.process for w in cluster.workers.values()]
            close_cluster(client, cluster)
            print(port, [p.exitcode for p in procs])
    """))
    p = subprocess.run([sys.executable, str(script)], cwd=ROOT, env=ENV,
                       capture_output=True, text=True, timeout=180)
    assert p.returncode == 0 and p.stderr == "", p.stderr
    port, codes = p.stdout.split(" ", 1)
    assert int(port) != 8787 and codes.strip() == "[0, 0]", p.stdout
