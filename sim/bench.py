"""Benchmark (measures, does not assert): drawing and teaching speed, IK accuracy and cost.

    python -m sim.bench [--out DIR [--overwrite]] [--repeat 3] [--speed]

``--speed``: only the CPU cost of drawing the eight on the realistic plant (servo and computed
torque, its law compiled and in Python) side by side with the bare ``mj_step`` cost of the same
scene, in one process.

Prints the results as JSON; with ``--out`` also writes ``DIR/bench.json`` and ``DIR/run.json`` as
one set (:mod:`runio`: the folder is checked and locked before the benchmark starts).
"""

from __future__ import annotations

import os


import json
import platform
import sys
import time

import numpy as np
import pinocchio as pin

import runio

from ._io import write_json_atomic
from .errors import SimError
from .paths import circle, figure_eight

__all__ = ["run_benchmark", "main"]


def run_benchmark(repeat: int = 3) -> dict:
    """Best-of-``repeat`` timings of the Done-when workloads, with their quality numbers."""
    from .robot import DrawingRobot
    from .teaching import teach

    out: dict = {"machine": platform.platform(), "cpus": os.cpu_count()}
    t0 = time.perf_counter()
    robots = {
        "servo_realistic": DrawingRobot(control="servo"),  # the default robot
        "servo_ideal": DrawingRobot(control="servo", plant="ideal"),
        "computed_torque_realistic": DrawingRobot(control="computed_torque"),
        "computed_torque_ideal": DrawingRobot(control="computed_torque", plant="ideal"),
    }
    out["build_s"] = (time.perf_counter() - t0) / len(robots)
    paths = {"circle_10cm_8s": circle(0.10, 8.0, 50.0), "eight_20x10cm_10s": figure_eight(0.20, 0.10, 10.0, 50.0)}
    for mode, robot in robots.items():
        for name, path in paths.items():
            runs = [robot.draw(path, 50.0) for _ in range(repeat)]
            best = max(runs, key=lambda r: r.realtime_factor)
            out[f"draw_{mode}_{name}"] = {
                k: best.metrics()[k]
                for k in ("contact_fraction", "drawn_rms_mm", "shape_rms_mm", "max_torque_ratio",
                          "realtime_factor", "wall_time_s", "mean_force_n")
            }
            out[f"draw_{mode}_{name}"]["sim_duration_s"] = float(len(best.sim_t) * robot.dt)
    robot = robots["servo_realistic"]
    xy = paths["eight_20x10cm_10s"]
    xyz = np.column_stack([xy, np.full(len(xy), -robot.pen_plan.press_depth_m)])
    from .ik import solve_path

    t0 = time.perf_counter()
    for _ in range(repeat):  # the solver itself, not Rig.solve_ik's reuse of solved paths
        q = solve_path(robot.kin, robot.base_T_tip_target(xyz), robot.q_centre, robot.q_centre, robot.ik_options)
    ik_us = (time.perf_counter() - t0) / (repeat * len(xyz)) * 1e6
    targets = robot.base_T_tip_target(xyz)
    pos_err = [np.linalg.norm(robot.kin.base_T_tip(qi)[:3, 3] - T[:3, 3]) for qi, T in zip(q, targets)]
    rot_err = [np.linalg.norm(pin.log3(robot.kin.base_T_tip(qi)[:3, :3].T @ T[:3, :3])) for qi, T in zip(q, targets)]
    out["ik_eight"] = {"max_position_error_m": float(max(pos_err)), "max_rotation_error_rad": float(max(rot_err)),
                       "us_per_sample": ik_us}
    recs = [teach(robot, xy, 50.0, seed=0) for _ in range(repeat)]
    best = min(recs, key=lambda r: r.wall_time_s)
    out["teach_eight_10s"] = best.metrics()
    out["speed"] = run_speed(repeat)
    return out


#: the machine's speed in the same run: one free sphere on a plane, stepped by the same Python loop
#: as the bare physics (a step of almost no physics: mostly the call and MuJoCo's fixed costs)
CALIBRATION_XML = """<mujoco model="calibration sphere">
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body pos="0 0 0.05"><freejoint name="free"/><geom type="sphere" size="0.05"/></body>
  </worldbody>
  <actuator><motor joint="free" gear="0 0 1 0 0 0"/></actuator>
</mujoco>"""


def run_speed(repeat: int = 5) -> dict:
    """CPU seconds (``time.process_time``) of drawing the 10 s eight on the realistic plant, side by side.

    In one process, alternating per repeat: the bare physics (``mj_step`` from Python, the same
    scene, plant and step count, the drawing's own set points), a servo drawing (the whole
    ``draw`` call: IK, planning, feed-forwards, ``mujoco.rollout``, ink and metrics) and a
    computed-torque drawing, each of a path drawn before (its IK solution reused, ``Rig.solve_ik``)
    and of a new path (the IK solved again, as for every episode of a study). Reports each repeat's
    CPU time, the simulated-seconds-per-CPU-second range and the drawing-to-bare-physics cost ratios
    (best against best, and the range of each repeat against the bare physics measured next to it).
    The absolute factors follow the machine (and its load): the calibration, a one-sphere model
    stepped by the same loop in each repeat, shows how fast the machine was.
    """
    import mujoco

    from . import torque_loop
    from .rig import _IK_CACHE
    from .robot import DrawingRobot

    def new_path() -> None:
        _IK_CACHE.clear()  # the process's solved paths forgotten: the next drawing solves its IK

    path = figure_eight(0.20, 0.10, 10.0, 50.0)
    servo = DrawingRobot(control="servo", plant="realistic")
    ct = DrawingRobot(control="computed_torque", plant="realistic")
    wall0 = time.perf_counter()
    default_law = torque_loop.DEFAULT_LAW
    law = torque_loop.resolve_law(ct)  # the compiled law imported (compiled, or loaded from its cache) here
    law_load_s = time.perf_counter() - wall0
    new_path()
    cpu0 = time.process_time()
    first = servo.draw(path, 50.0)  # a fresh robot: its first drawing also calibrates the pen force
    first_cpu = time.process_time() - cpu0
    cpu0 = time.process_time()
    ct.draw(path, 50.0)  # its first drawing too, out of the repeats: the pen force calibrated, the law warm
    first_ct_cpu = time.process_time() - cpu0
    sim_s = len(first.sim_t) * servo.dt
    ctrl = first.sim_q_cmd  # any sequence of set points of the drawing's length
    m, d = servo.model, servo.data
    m_sphere = mujoco.MjModel.from_xml_string(CALIBRATION_XML)
    d_sphere = mujoco.MjData(m_sphere)
    times: dict[str, list[float]] = {"calibration_sphere": [], "bare_mj_step": [], "draw_servo": [],
                                     "draw_computed_torque": [], "draw_servo_new_path": [],
                                     "draw_computed_torque_new_path": []}
    for _ in range(repeat):
        mujoco.mj_resetData(m_sphere, d_sphere)
        c = time.process_time()
        for k in range(len(ctrl)):  # the same Python loop around a model with almost no physics
            d_sphere.ctrl[:1] = ctrl[k, :1]
            mujoco.mj_step(m_sphere, d_sphere)
        times["calibration_sphere"].append(time.process_time() - c)
        servo.reset(first.sim_q[0])
        c = time.process_time()
        for k in range(len(ctrl)):
            d.ctrl[:7] = ctrl[k]
            mujoco.mj_step(m, d)
        times["bare_mj_step"].append(time.process_time() - c)
        c = time.process_time()
        servo.draw(path, 50.0)
        times["draw_servo"].append(time.process_time() - c)
        c = time.process_time()
        ct.draw(path, 50.0)
        times["draw_computed_torque"].append(time.process_time() - c)
        if law == "compiled":  # the Python law, the reference and fallback, on the same drawing
            torque_loop.DEFAULT_LAW = "python"
            try:
                c = time.process_time()
                ct.draw(path, 50.0)
                times.setdefault("draw_computed_torque_python_law", []).append(time.process_time() - c)
            finally:
                torque_loop.DEFAULT_LAW = default_law
        for name, robot in (("draw_servo_new_path", servo), ("draw_computed_torque_new_path", ct)):
            new_path()
            c = time.process_time()
            robot.draw(path, 50.0)
            times[name].append(time.process_time() - c)
    out: dict = {"workload": "20 x 10 cm eight in 10 s on the realistic plant", "simulated_s": sim_s,
                 "steps": int(len(ctrl)), "repeat": repeat, "first_draw_fresh_robot_cpu_s": first_cpu,
                 "first_draw_fresh_robot_realtime_per_cpu_s": sim_s / first_cpu,
                 "first_draw_fresh_ct_robot_cpu_s": first_ct_cpu, "computed_torque_law": law,
                 "computed_torque_law_load_s": law_load_s}
    if law == "compiled":
        from .compiled_law import LOAD_SECONDS, LOADED_FROM_CACHE

        # the import's own account (numba and the law), and whether the law came from numba's cache
        out["computed_torque_law_load_s"] = LOAD_SECONDS
        out["computed_torque_law_from_cache"] = LOADED_FROM_CACHE
    for name, ts in times.items():
        out[name] = {"cpu_s": ts, "realtime_per_cpu_s": [sim_s / max(ts), sim_s / min(ts)]}
    bare = min(times["bare_mj_step"])
    out["bare_us_per_step"] = bare / len(ctrl) * 1e6
    out["calibration_sphere_us_per_step"] = min(times["calibration_sphere"]) / len(ctrl) * 1e6
    drawings = [k for k in times if k.startswith("draw_")]
    out["cost_vs_bare"] = {k: min(times[k]) / bare for k in drawings}
    # each repeat's drawing against the bare physics measured next to it
    out["cost_vs_bare_range"] = {k: [min(r), max(r)] for k in drawings
                                 for r in [[t / b for t, b in zip(times[k], times["bare_mj_step"])]]}
    return out


def speed_line(s: dict) -> str:
    """The speed measurement in one line."""
    def rt(k: str) -> str:
        lo, hi = s[k]["realtime_per_cpu_s"]
        return f"{lo:.0f}-{hi:.0f}x"

    def cost(k: str) -> str:
        lo, hi = s["cost_vs_bare_range"][k]
        return f"{lo:.2f}-{hi:.2f}x"

    return (f"per CPU second over {s['repeat']} alternating repeats: bare mj_step {rt('bare_mj_step')} "
            f"({s['bare_us_per_step']:.1f} us/step; machine calibration: a one-sphere model "
            f"{s['calibration_sphere_us_per_step']:.1f} us/step), servo drawing {rt('draw_servo')} "
            f"({cost('draw_servo')} the bare cost), computed torque "
            f"{rt('draw_computed_torque')} ({cost('draw_computed_torque')}; {s['computed_torque_law']} law"
            + (f", the Python law {rt('draw_computed_torque_python_law')} ({cost('draw_computed_torque_python_law')})"
               if "draw_computed_torque_python_law" in s else "")
            + f", loaded in {s['computed_torque_law_load_s']:.2f} s); a new path "
            f"(IK solved): servo {rt('draw_servo_new_path')} ({cost('draw_servo_new_path')}), "
            f"computed torque {rt('draw_computed_torque_new_path')} ({cost('draw_computed_torque_new_path')}); "
            f"a fresh robot's first drawing {s['first_draw_fresh_robot_realtime_per_cpu_s']:.0f}x")


def main(argv: list[str] | None = None) -> int:
    """Entry point: print the benchmark as JSON (and write it with ``--out``)."""
    ap = runio.ArgumentParser(prog="python -m sim.bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=None, help="optional output folder for bench.json (new or empty, unless --overwrite)")
    ap.add_argument("--overwrite", action="store_true", help="replace a non-empty --out's contents with this run's")
    ap.add_argument("--repeat", type=int, default=3, help="runs per workload, best kept (>= 1, default 3)")
    ap.add_argument("--speed", action="store_true",
                    help="only the speed measurement: drawing and computed torque on the realistic plant "
                         "side by side with the bare mj_step cost of the same scene")
    args = ap.parse_args(argv)
    return runio.cli_main(lambda: _main(args), errors=(SimError,))


def _main(args) -> int:
    if args.repeat < 1:
        raise SimError(f"--repeat must be >= 1; got {args.repeat}")
    bench = (lambda: {"speed": run_speed(args.repeat)}) if args.speed else (lambda: run_benchmark(args.repeat))
    if args.out is None:
        res = bench()
        print(json.dumps(res, indent=2))
        if "speed" in res:
            print(speed_line(res["speed"]))
        return 0
    with runio.RunFolder(args.out, overwrite=args.overwrite, expected_bytes=1e5) as run:
        res = {"run_id": run.id, **bench()}
        write_json_atomic(run.path("bench.json"), res)
    print(json.dumps(res, indent=2))
    if "speed" in res:
        print(speed_line(res["speed"]))
    print(f"wrote bench.json, run.json to {run.out} (run {run.id})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
