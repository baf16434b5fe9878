"""A real-coded genetic algorithm (the paper's introduction names GA among the usual heuristics)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels.population import WARM_STOPPING
from .._kernels.genetic import GeneticConfig, genetic_algorithm
from .base import PopulationSolver, register
from .budget import cycles_for_budget, evaluation_axis
from .parameters import SolverParams, param, stopping


@dataclass(frozen=True)
class GeneticAlgorithmParams(SolverParams):
    """Hyper-parameters of the real-coded GA. Operators after Deb: binary tournament selection,
    SBX (Deb & Agrawal 1995) with eta_c = 15 and crossover probability 0.9, polynomial mutation
    (Deb & Goyal 1996) with eta_m = 20 and probability 1/D per variable (the settings of Deb's
    NSGA-II code, Deb et al. 2002, bar eta_c 15 vs 20), one elite. Population 40 and 110
    generations (about the modified ABC's budget) are our choices."""

    pop_size: int = param(40, low=2, high=100_000, integer=True, doc="population size")
    generations: int = param(110, low=1, high=10_000_000, integer=True, doc="generations (ignored when max_nfev is set)")
    p_cross: float = param(0.9, low=0.0, high=1.0, doc="crossover probability per pair")
    eta_c: float = param(15.0, low=0.0, high=1000.0, doc="SBX distribution index")
    p_mut: float | None = param(None, low=0.0, high=1.0, optional=True,
                                doc="mutation probability per variable; none = 1 / number of joints")
    eta_m: float = param(20.0, low=0.0, high=1000.0, doc="polynomial mutation distribution index")
    max_nfev: int | None = param(None, low=1, high=1e10, integer=True, optional=True,
                                 doc="FK evaluation budget; when set it replaces generations as the stopping rule")
    stop_tol: float | None = param(None, low=0.0, high=1e6, optional=True,
                                   doc="stop once the best cost is <= this [m]; none = run the whole budget")


@register
class GeneticAlgorithm(PopulationSolver):
    """Generational real-coded GA with SBX, polynomial mutation and one elite."""

    name = "ga"
    Params = GeneticAlgorithmParams
    kernel = staticmethod(genetic_algorithm)

    def cycles(self) -> int:
        p = self.params
        return cycles_for_budget(p.max_nfev, p.generations, p.pop_size, p.pop_size - 1)

    def build_config(self, dof: int) -> GeneticConfig:
        p = self.params
        return GeneticConfig(p.pop_size, self.cycles(), p.p_cross, p.eta_c, 1.0 / dof if p.p_mut is None else p.p_mut,
                             p.eta_m, stopping(p, p.max_nfev))

    def tiny_config(self) -> GeneticConfig:
        return GeneticConfig(2, 1, 0.9, 15.0, 0.5, 20.0, WARM_STOPPING)

    def evaluation_axis(self, nit: int, nfev: int) -> np.ndarray:
        """(nit,) evaluations made by the end of each generation."""
        p = self.params
        return evaluation_axis(nit, nfev, p.pop_size, p.pop_size - 1)
