"""What the two bee colonies (abc, mabc) share: their hyper-parameters, and the solver around the
one colony kernel (_kernels/colony.py), which each runs with its own neighbour move."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .._kernels.colony import ColonyConfig, bee_colony
from .._kernels.population import WARM_STOPPING
from .base import PopulationSolver
from .parameters import SolverParams, param, stopping


@dataclass(frozen=True)
class ColonyParams(SolverParams):
    """Food sources, onlookers, cycles, scout limit and stopping tolerance of a bee colony
    (defaults: the paper's Table 3; subclasses change the onlooker default)."""

    sn: int = param(13, low=2, high=100_000, integer=True, doc="number of food sources (= employed bees), Table 3 'SN'")
    np: int = param(16, low=1, high=100_000, integer=True, doc="onlooker moves per cycle, Table 3 'NP'")
    mcn: int = param(150, low=1, high=10_000_000, integer=True, doc="maximum cycle number")
    limit: int = param(60, low=0, high=10_000_000, integer=True, doc="trials before a source is abandoned to a scout")
    stop_tol: float | None = param(None, low=0.0, high=1e6, optional=True,
                                   doc="stop once the best cost is <= this [m]; none = run the whole budget")


class ColonySolver(PopulationSolver):
    """A bee colony: the kernel bee_colony with ColonyConfig(move, sn, np, cycles, limit, mr, sf,
    sf_window, stop) from ColonyParams. Subclasses set `move` (colony.STANDARD_MOVE or MODIFIED_MOVE)
    and write move_config, the settings that depend on it."""

    kernel = staticmethod(bee_colony)
    move: ClassVar[int]

    def move_config(self) -> tuple[int, float, float, int, int | None]:
        """(cycles, mr, sf, sf_window, max_nfev or None) of this colony's parameters."""
        raise NotImplementedError

    def build_config(self, dof: int) -> ColonyConfig:
        p = self.params
        cycles, mr, sf, sf_window, max_nfev = self.move_config()
        return ColonyConfig(self.move, p.sn, p.np, cycles, p.limit, mr, sf, sf_window, stopping(p, max_nfev))

    def tiny_config(self) -> ColonyConfig:
        return ColonyConfig(self.move, 2, 1, 1, 1, 0.5, 1.0, 1, WARM_STOPPING)
