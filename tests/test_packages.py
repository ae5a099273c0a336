"""The house rules: each package's public API (``__all__``) resolves, and the import directions
fem → modal_data ← brm_dyn hold in every module (the application layer, brm_report, pipeline.py
and the packages' cli modules, may use all)."""

import ast
import doctest
import importlib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# package -> the project packages it must never import (brm_report is the application layer)
FORBIDDEN = {"modal_data": {"fem", "brm_dyn", "brm_report"}, "fem": {"brm_dyn", "brm_report"},
             "brm_dyn": {"fem", "brm_report"}, "brm_report": set()}
# A package's command-line modules are application layer: they may use the report's writers.
APPLICATION = {"__main__.py", "cli.py"}


def _is_application(path: Path) -> bool:
    return path.name in APPLICATION or path.name.startswith("cli_")


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_public_api_resolves(package):
    mod = importlib.import_module(package)
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert not missing and len(set(mod.__all__)) == len(mod.__all__)


def _imported_packages(path: Path) -> set:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_import_directions(package):
    bad = {str(p.relative_to(REPO)): sorted(_imported_packages(p) & (FORBIDDEN[package] - {"brm_report"}
                                                                      if _is_application(p) else FORBIDDEN[package]))
           for p in sorted((REPO / package).rglob("*.py"))}
    assert not {k: v for k, v in bad.items() if v}


@pytest.mark.parametrize("module", ["fem.solver", "fem.model", "brm_dyn.thesis_case", "modal_data.rigid_body",
                                    "modal_data.errors"])
def test_doctests(module):
    result = doctest.testmod(importlib.import_module(module))
    assert result.attempted > 0 and result.failed == 0
