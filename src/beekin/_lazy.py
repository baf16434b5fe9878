"""Public names of a beekin package imported from their modules on first use (PEP 562), so that
`import beekin` (and `beekin robots`) start without numpy, numba or the solvers."""

from __future__ import annotations

import importlib
import sys


def lazy_names(package: str, exports: dict, public: list) -> tuple:
    """(__getattr__, __dir__) for the package named `package`: exports maps each public name to
    the module (relative to the package, dotted) that defines it; a name is imported on first use
    and kept in the package afterwards; public: the package's __all__."""

    def __getattr__(name: str):
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(public))

    return __getattr__, __dir__
