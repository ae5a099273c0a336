"""The house rules (docs/ARCHITECTURE.md): each package's public API (``__all__``) resolves; imports
run one way only, brm_kernel ← fem, modal_data, brm_dyn ← brm, with fem and brm_dyn apart and no
exemption for any file; libraries never plot; no import cycle inside brm_dyn; and importing a
library loads none of pandas, matplotlib, numba."""

import ast
import doctest
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("brm_kernel", "fem", "modal_data", "brm_dyn", "brm")
# package -> the project packages (and plotting libraries) it must never import
FORBIDDEN = {
    "brm_kernel": {"fem", "modal_data", "brm_dyn", "brm", "matplotlib"},
    "modal_data": {"fem", "brm_dyn", "brm", "matplotlib"},
    "fem": {"brm_dyn", "brm", "matplotlib"},
    "brm_dyn": {"fem", "brm", "matplotlib"},
    "brm": set(),
}
HEAVY = ("pandas", "matplotlib", "numba")


def _imports(path: Path) -> set:
    """Every absolute module name ``path`` imports, at any depth (function-level imports too)."""
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
    return names


@pytest.mark.parametrize("package", PACKAGES)
def test_public_api_resolves(package):
    mod = importlib.import_module(package)
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert not missing and len(set(mod.__all__)) == len(mod.__all__)


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_import_directions(package):
    bad = {str(p.relative_to(REPO)): sorted({n.split(".")[0] for n in _imports(p)} & FORBIDDEN[package])
           for p in sorted((REPO / package).rglob("*.py"))}
    assert not {k: v for k, v in bad.items() if v}


def test_the_direction_test_sees_a_violation(tmp_path):
    planted = tmp_path / "m.py"
    planted.write_text("def f():\n    from brm.report import plots\n")
    assert {n.split(".")[0] for n in _imports(planted)} & FORBIDDEN["brm_dyn"] == {"brm"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_brm_dyn_module_imports_have_no_cycle():
    """Module-level imports inside brm_dyn form a DAG (the compiled kernel, imported inside a function
    on first use, is the one deliberate deferral)."""
    graph = {}
    for p in (REPO / "brm_dyn").rglob("*.py"):
        tree = ast.parse(p.read_text())
        deps = set()
        for node in tree.body:
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and node.module.startswith("brm_dyn"):
                deps |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
            elif isinstance(node, ast.Import):
                deps |= {a.name for a in node.names if a.name.startswith("brm_dyn")}
        graph[_module_name(p)] = deps
    graph = {m: {d for d in ds if d in graph and d != m} for m, ds in graph.items()}
    state = {}

    def visit(m, stack):
        if state.get(m) == "done":
            return
        assert state.get(m) != "open", " -> ".join([*stack, m])
        state[m] = "open"
        for d in graph[m]:
            visit(d, [*stack, m])
        state[m] = "done"

    for m in sorted(graph):
        visit(m, [])


@pytest.mark.parametrize("statement", ["import fem.body", "import modal_data", "import brm_kernel.cli",
                                       "import brm_dyn", "import fem"])
def test_library_import_loads_no_heavy_dependency(statement):
    code = f"{statement}; import sys; print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "", f"{statement} loads {r.stdout.strip()}"


@pytest.mark.parametrize("module", ["fem.solver", "fem.model", "brm_dyn.freefree.thesis_case",
                                    "brm_kernel.rigid_body", "brm_kernel.errors"])
def test_doctests(module):
    result = doctest.testmod(importlib.import_module(module))
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("statement", ["import brm.cli.simulate", "import brm.cli.freefree"])
def test_small_command_import_loads_no_heavy_dependency(statement):
    """A small command's module loads matplotlib only when it writes a plot and numba only when it
    integrates (docs/MEASUREMENTS.md, CLI latency): importing it loads none of the heavy ones."""
    test_library_import_loads_no_heavy_dependency(statement)
