"""Shared helpers of the brm tests: a study TOML written from a dict."""

import pytest


def _toml_value(v):
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def toml_text(study: dict) -> str:
    """TOML of a study dict: top-level scalars, then [table] and [inputs.NAME] tables."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in study.items() if not isinstance(v, dict)]
    for k, v in study.items():
        if isinstance(v, dict) and k != "inputs":
            lines += [f"[{k}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
    for name, table in study.get("inputs", {}).items():
        lines += [f"[inputs.{name}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in table.items()]
    return "\n".join(lines) + "\n"


@pytest.fixture
def write_study(tmp_path):
    def write(study: dict, name: str = "uq.toml"):
        path = tmp_path / name
        path.write_text(toml_text(study))
        return path
    return write
