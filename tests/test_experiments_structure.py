"""The shape of ``experiments/``: small modules, and no experiment reaching into another's private names."""

import ast
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1] / "experiments"
MAX_LINES = 400


def _modules():
    return sorted(ROOT.rglob("*.py"))


def _dotted(path: Path) -> str:
    parts = ("experiments",) + path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _experiment(module: str) -> str:
    """``experiments.figure_eight.study`` -> ``experiments.figure_eight``: the experiment (or shared module) it belongs to."""
    return ".".join(module.split(".")[:2])


def private_imports(path: Path) -> list[str]:
    """Imports in ``path`` of an underscore name, or from an underscore module, of another part of ``experiments``."""
    here = _dotted(path)
    package = here if path.name == "__init__.py" else here.rsplit(".", 1)[0]
    bad = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("experiments"):
                continue
            names = [a.name for a in node.names]
            if node.module is None:  # "from . import x": x is a module of the package
                targets = [(f"{target}.{n}", None) for n in names]
            else:
                targets = [(target, n) for n in names]
            for mod, name in targets:
                if _experiment(mod) == _experiment(here):
                    continue
                private_module = any(part.startswith("_") and part != "__init__" for part in mod.split("."))
                if private_module or (name or "").startswith("_") and not name.startswith("__"):
                    bad.append(f"{path.relative_to(ROOT.parent)}:{node.lineno}: from {mod} import {name}")
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("experiments") and any(p.startswith("_") for p in a.name.split(".")[1:]):
                    if _experiment(a.name) != _experiment(here):
                        bad.append(f"{path.relative_to(ROOT.parent)}:{node.lineno}: import {a.name}")
    return bad


def test_no_module_of_the_experiments_is_longer_than_400_lines():
    long = {str(p.relative_to(ROOT)): n for p in _modules() if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def test_no_experiment_imports_another_experiments_private_names():
    bad = [line for p in _modules() for line in private_imports(p)]
    assert not bad, "\n".join(bad)


def test_the_import_check_sees_a_private_import(tmp_path, monkeypatch):
    """The checker itself: a private name and a private module of another experiment are caught; one's own are not."""
    root = tmp_path / "experiments"
    (root / "realism").mkdir(parents=True)
    (root / "realism" / "__init__.py").write_text("")
    (root / "realism" / "study.py").write_text(
        "from ..figure_eight import _colors\nfrom .._common import Phase\nfrom ._own import helper\n"
        "from ..figure_eight import pipeline\nfrom . import _own\n")
    monkeypatch.setattr(__import__(__name__), "ROOT", root)
    bad = private_imports(root / "realism" / "study.py")
    assert [b.split(": ", 1)[1] for b in bad] == ["from experiments.figure_eight import _colors",
                                                 "from experiments._common import Phase"]


def test_the_pipelines_run_without_a_terminal_and_report_each_step():
    """A pipeline called from Python: no bar, no printing; the progress callback hears each step once."""
    from experiments import blackbox

    steps = []
    cfg = blackbox.Config(budget=50)
    res = blackbox.run(cfg, progress=steps.append)
    assert len(steps) == blackbox.searches(cfg)
    assert np.isfinite(res["runtime_s"]) and "bar" not in res


def _stream_defaults(path: Path) -> list[str]:
    """Parameters of ``path``'s functions that default to ``sys.stdout`` or ``sys.stderr`` (bound at import)."""
    bad = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for default in node.args.defaults + [d for d in node.args.kw_defaults if d is not None]:
                if (isinstance(default, ast.Attribute) and default.attr in ("stdout", "stderr")
                        and isinstance(default.value, ast.Name) and default.value.id == "sys"):
                    bad.append(f"{path}:{node.lineno} {node.name}")
    return bad


def test_no_function_keeps_the_stream_of_the_moment_it_was_imported():
    """A ``file=sys.stdout`` default is the stream at import: printing after a caller swapped it (a test's
    capture, a redirected run) writes to a closed file. Defaults are None, read at the call."""
    packages = [ROOT.parent / name for name in ("experiments", "sim", "runio", "dmpplus")]
    assert _stream_defaults(Path(__file__)) == []
    found = [b for pkg in packages for p in sorted(pkg.rglob("*.py")) for b in _stream_defaults(p)]
    assert found == [], found


def test_the_stream_default_check_finds_one(tmp_path: Path) -> None:
    p = tmp_path / "probe.py"
    p.write_text("import sys\ndef show(x, *, err=sys.stderr, file=sys.stdout):\n    print(x, file=file)\n")
    assert len(_stream_defaults(p)) == 2  # one per parameter: the keyword-only one too
