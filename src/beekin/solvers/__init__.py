"""Solvers and their registry. Each built-in solver's module is imported (and registers the solver)
on first use: by ``get_solver(name)``, or by naming its class here (PEP 562)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_names
from .base import REGISTRY, Solver, get_solver, solver_names
from .parameters import SolverParams

_EXPORTS = {"ModifiedABC": "modified_abc", "ModifiedABCParams": "modified_abc", "Hybrid": "hybrid",
            "HybridParams": "hybrid"}

__all__ = ["REGISTRY", "Solver", "SolverParams", "get_solver", "solver_names", "ModifiedABC", "ModifiedABCParams", "Hybrid", "HybridParams"]


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, __all__)


if TYPE_CHECKING:  # what static tools see: the same names, imported eagerly
    from .hybrid import Hybrid, HybridParams
    from .modified_abc import ModifiedABC, ModifiedABCParams
