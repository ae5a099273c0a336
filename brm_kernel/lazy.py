"""A package's re-exported names loaded on first use (PEP 562): ``import pkg`` or one of its
submodules then costs only that submodule's imports, not every name the package offers."""

import importlib


def lazy_exports(package: str, namespace: dict, homes: dict):
    """The ``__getattr__`` and ``__dir__`` of package ``package`` (its ``globals()`` is
    ``namespace``): ``__getattr__`` imports ``homes[name]`` (a module path) when ``name`` is first
    asked for and keeps the value there; ``__dir__`` lists the loaded and the not yet loaded names."""

    def __getattr__(name: str):
        if name not in homes:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(homes[name]), name)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(homes))

    return __getattr__, __dir__
