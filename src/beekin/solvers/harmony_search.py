"""Harmony Search, the paper's HS baseline."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels.population import WARM_STOPPING
from .._kernels.harmony import HarmonyConfig, harmony_search
from .base import PopulationSolver, register
from .budget import cycles_for_budget, evaluation_axis
from .parameters import SolverParams, param, stopping


@dataclass(frozen=True)
class HarmonySearchParams(SolverParams):
    """Hyper-parameters of Harmony Search (Geem, Kim & Loganathan 2001; Lee & Geem 2005).
    HMS 30, HMCR 0.9, PAR 0.3 are values typical of the HS literature (HMCR 0.7-0.95, PAR
    0.1-0.5 are the usual ranges); bandwidth 1 % of each joint's range and 5000 improvisations
    are our choices, not tuned (the paper gives no HS settings: its HS figures are quoted from
    its reference 24)."""

    hms: int = param(30, low=1, high=100_000, integer=True, doc="harmony memory size")
    improvisations: int = param(5000, low=1, high=1_000_000_000, integer=True, doc="improvisations (ignored when max_nfev is set)")
    hmcr: float = param(0.9, low=0.0, high=1.0, doc="harmony memory considering rate")
    par: float = param(0.3, low=0.0, high=1.0, doc="pitch adjusting rate")
    bw_frac: float = param(0.01, low=0.0, high=10.0, doc="bandwidth as a fraction of each joint's range")
    max_nfev: int | None = param(None, low=1, high=1e10, integer=True, optional=True,
                                 doc="FK evaluation budget; when set it replaces improvisations as the stopping rule")
    stop_tol: float | None = param(None, low=0.0, high=1e6, optional=True,
                                   doc="stop once the best cost is <= this [m]; none = run the whole budget")


@register
class HarmonySearch(PopulationSolver):
    """Harmony Search: memory consideration, pitch adjustment, random selection; worst replaced."""

    name = "hs"
    Params = HarmonySearchParams
    kernel = staticmethod(harmony_search)

    def cycles(self) -> int:
        p = self.params
        return cycles_for_budget(p.max_nfev, p.improvisations, p.hms, 1)

    def build_config(self, dof: int) -> HarmonyConfig:
        p = self.params
        return HarmonyConfig(p.hms, self.cycles(), p.hmcr, p.par, p.bw_frac, stopping(p, p.max_nfev))

    def tiny_config(self) -> HarmonyConfig:
        return HarmonyConfig(2, 1, 0.9, 0.3, 0.01, WARM_STOPPING)

    def evaluation_axis(self, nit: int, nfev: int) -> np.ndarray:
        """(nit,) evaluations made by the end of each improvisation."""
        return evaluation_axis(nit, nfev, self.params.hms, 1)
