"""Solvers and their registry. Each built-in solver's module is imported (and registers the solver)
on first use: by ``get_solver(name)``, or by naming its class here (PEP 562)."""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from .base import REGISTRY, Solver, get_solver, solver_names
from .parameters import SolverParams

_EXPORTS = {"ModifiedABC": "modified_abc", "ModifiedABCParams": "modified_abc", "Hybrid": "hybrid",
            "HybridParams": "hybrid"}

__all__ = ["REGISTRY", "Solver", "SolverParams", "get_solver", "solver_names", "ModifiedABC", "ModifiedABCParams", "Hybrid", "HybridParams"]


def __getattr__(name: str):
    """A solver class, imported from its module on first use and kept in this package afterwards."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # what static tools see: the same names, imported eagerly
    from .hybrid import Hybrid, HybridParams
    from .modified_abc import ModifiedABC, ModifiedABCParams
