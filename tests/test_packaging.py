"""The library installs and runs with numpy and scipy alone; the extras name everything else."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("mujoco", "pinocchio", "rerun", "dask", "matplotlib", "dm_control", "tqdm", "distributed")
# Distribution names of the packages above, as pyproject.toml spells them.
HEAVY_DISTRIBUTIONS = ("mujoco", "dm-control", "pin", "rerun-sdk", "dask", "matplotlib", "tqdm")

FIT_AND_ROLL_OUT = """
import json, sys
import numpy as np
import dmpplus
from dmpplus import DMPPlus, RhythmicDMPPlus, CartesianDMPPlus, minimum_jerk, mse

t = np.linspace(0.0, 1.0, 200)
y = np.column_stack([minimum_jerk(t), 0.5 * minimum_jerk(t)])
model = DMPPlus(n_kernels=10).fit(t, y)
err = mse(y, model.rollout())
assert err < 1e-4, err
moved = model.rollout(goal=[2.0, 1.0])
assert np.allclose(moved[-1], [2.0, 1.0], atol=1e-2), moved[-1]
heavy = sorted({name.split(".")[0] for name in sys.modules} & set(HEAVY))
print(json.dumps({"mse": err, "heavy": heavy, "file": dmpplus.__file__}))
"""


def _project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def _names(requirements: list[str]) -> set[str]:
    """Distribution names of requirement strings (extras and version specifiers dropped)."""
    out = set()
    for req in requirements:
        name = req.split(";")[0]
        for sep in "[<>=!~ ":
            name = name.split(sep)[0]
        out.add(name.strip().lower())
    return out


def test_importing_dmpplus_and_fitting_loads_no_simulation_plotting_or_logging_module():
    code = f"HEAVY = {HEAVY!r}\n" + FIT_AND_ROLL_OUT
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["heavy"] == [], f"importing dmpplus and fitting loaded {report['heavy']}"
    assert Path(report["file"]).resolve().parent == ROOT / "dmpplus"


def test_the_library_depends_on_numpy_and_scipy_only():
    assert _names(_project()["dependencies"]) == {"numpy", "scipy"}


def test_extras_name_every_other_dependency():
    extras = _project()["optional-dependencies"]
    assert {"sim", "experiments", "bench", "docs", "test", "all"} <= set(extras)
    assert {"mujoco", "dm-control", "pin"} <= _names(extras["sim"])
    experiments = _names(extras["experiments"])
    assert "dmpplus" in experiments and {"matplotlib", "rerun-sdk", "dask", "tqdm"} <= experiments
    assert {"mkdocs", "mkdocs-material", "mkdocstrings"} <= _names(extras["docs"])
    assert {"pytest", "hypothesis", "dmpplus"} <= _names(extras["test"])


def _expand(extra: str, extras: dict[str, list[str]], seen: set[str] | None = None) -> set[str]:
    """Every distribution an extra pulls, following ``dmpplus[...]`` self-references."""
    seen = set() if seen is None else seen
    out: set[str] = set()
    for req in extras[extra]:
        if req.startswith("dmpplus["):
            for inner in req[len("dmpplus["):req.index("]")].split(","):
                if inner not in seen:
                    seen.add(inner)
                    out |= _expand(inner.strip(), extras, seen)
        else:
            out |= _names([req])
    return out


def test_test_extra_pulls_every_third_party_module_the_suite_imports_unconditionally():
    extras = _project()["optional-dependencies"]
    pulled = _expand("test", extras)
    needed = set(HEAVY_DISTRIBUTIONS) | {"pytest", "hypothesis", "cma", "mkdocs", "mkdocs-material", "mkdocstrings"}
    assert needed <= pulled, f"the test extra misses {sorted(needed - pulled)}"
    assert _expand("all", extras) >= pulled | _expand("docs", extras) | _expand("bench", extras)


def test_py_typed_ships_with_the_package():
    assert (ROOT / "dmpplus" / "py.typed").is_file()
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert "py.typed" in data["dmpplus"]


def test_ci_installs_the_test_extra_the_readme_quick_start_names():
    ci = (ROOT / ".ci" / "run").read_text()
    readme = (ROOT / "README.md").read_text()
    assert 'pip install --quiet -e ".[test]"' in ci
    assert 'python3 -m pip install -e ".[test]" && python3 -m pytest -q' in readme
    assert 'python3 -m pip install -e ".[experiments]" && python3 -m experiments.figure_eight' in readme


def test_importing_dmpplus_leaves_scipy_signal_for_the_first_filter():
    """``scipy.signal`` takes about 1.3 s to import: ``import dmpplus`` leaves it until a reproduction filters."""
    code = ("import sys, numpy as np, dmpplus\n"
            "before = 'scipy.signal' in sys.modules\n"
            "t = np.linspace(0.0, 1.0, 50)\n"
            "dmpplus.DMPPlus(5).fit(t, dmpplus.minimum_jerk(t)[:, None]).rollout()\n"
            "print(before, 'scipy.signal' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["False", "True"]
