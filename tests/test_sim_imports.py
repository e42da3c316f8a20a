"""Imports inside ``sim`` run one way (no circle, no TYPE_CHECKING back-imports)."""

from __future__ import annotations

import ast
from pathlib import Path

SIM = Path(__file__).resolve().parent.parent / "sim"


def _graph() -> dict[str, set[str]]:
    g: dict[str, set[str]] = {}
    for p in SIM.glob("*.py"):
        deps = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                deps.add((node.module or "__init__").split(".")[0])
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("sim."):
                deps.add(node.module.split(".")[1])
        g[p.stem] = deps - {p.stem}
    return g


def test_sim_has_no_import_circle():
    g = _graph()
    state: dict[str, int] = {}
    cycles = []

    def visit(u: str, path: list[str]) -> None:
        state[u] = 1
        for v in sorted(g.get(u, ())):
            if state.get(v) == 1:
                cycles.append(path[path.index(v):] + [v] if v in path else path + [v])
            elif v in g and not state.get(v):
                visit(v, path + [v])
        state[u] = 2

    for u in sorted(g):
        if not state.get(u):
            visit(u, [u])
    assert not cycles, f"import circles in sim/: {cycles}"


def test_layers_run_model_files_plant_controllers_drawing():
    g = _graph()
    upper = ["steplog", "compiled_law", "torque_loop", "tracking", "drawing", "teaching", "robot"]
    below = {"viewer": {"plant", "plant_writer", "rig", "control", *upper},
             "plant": {"plant_writer", "rig", "control", "controller_model", *upper},
             "plant_writer": {"rig", "control", "controller_model", *upper},
             "controller_model": {"rig", "control", *upper},
             "rig": {"control", *upper},
             "control": set(upper),
             "steplog": set(upper[1:]),
             "compiled_law": set(upper[2:]),
             "torque_loop": set(upper[3:]),
             "tracking": set(upper[4:]),
             "drawing": {"teaching", "robot"},
             "teaching": {"robot"}}
    for mod, forbidden in below.items():
        assert not (g[mod] & forbidden), f"sim/{mod}.py imports {sorted(g[mod] & forbidden)}, which sit above it"
    for p in SIM.glob("*.py"):
        if p.stem in below or p.stem in ("scene", "kinematics", "ik", "trajectory", "metrics", "errors", "viewer"):
            assert "TYPE_CHECKING" not in p.read_text(), f"sim/{p.name} needs a TYPE_CHECKING import"
