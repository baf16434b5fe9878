"""Global-best particle swarm optimisation with inertia weight, the paper's PSO baseline."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels.population import WARM_STOPPING
from .._kernels.swarm import SwarmConfig, particle_swarm
from .base import PopulationSolver, register
from .budget import cycles_for_budget, evaluation_axis
from .parameters import SolverParams, param, stopping


@dataclass(frozen=True)
class ParticleSwarmParams(SolverParams):
    """Hyper-parameters of gbest PSO. w = 0.729, c1 = c2 = 1.49445: Eberhart & Shi (2000), the
    inertia-weight form of Clerc & Kennedy's (2002) constriction (chi = 0.729, phi = 4.1);
    Vmax = the dynamic range, as Eberhart & Shi recommend with these coefficients. 30 particles,
    150 iterations: our choice (the paper gives none), about the modified ABC's budget."""

    n_particles: int = param(30, low=2, high=100_000, integer=True, doc="swarm size")
    iterations: int = param(150, low=1, high=10_000_000, integer=True, doc="iterations (ignored when max_nfev is set)")
    w: float = param(0.729, low=0.0, high=10.0, doc="inertia weight")
    c1: float = param(1.49445, low=0.0, high=10.0, doc="cognitive coefficient")
    c2: float = param(1.49445, low=0.0, high=10.0, doc="social coefficient")
    vmax_frac: float = param(1.0, low=0.0, low_open=True, high=10.0, doc="velocity clamp as a fraction of each joint's range")
    max_nfev: int | None = param(None, low=1, high=1e10, integer=True, optional=True,
                                 doc="FK evaluation budget; when set it replaces iterations as the stopping rule")
    stop_tol: float | None = param(None, low=0.0, high=1e6, optional=True,
                                   doc="stop once the best cost is <= this [m]; none = run the whole budget")


@register
class ParticleSwarm(PopulationSolver):
    """gbest PSO, synchronous updates, absorbing bounds."""

    name = "pso"
    Params = ParticleSwarmParams
    kernel = staticmethod(particle_swarm)

    def cycles(self) -> int:
        p = self.params
        return cycles_for_budget(p.max_nfev, p.iterations, p.n_particles, p.n_particles)

    def build_config(self, dof: int) -> SwarmConfig:
        p = self.params
        return SwarmConfig(p.n_particles, self.cycles(), p.w, p.c1, p.c2, p.vmax_frac, stopping(p, p.max_nfev))

    def tiny_config(self) -> SwarmConfig:
        return SwarmConfig(2, 1, 0.7, 1.5, 1.5, 1.0, WARM_STOPPING)

    def evaluation_axis(self, nit: int, nfev: int) -> np.ndarray:
        """(nit,) evaluations made by the end of each iteration."""
        p = self.params
        return evaluation_axis(nit, nfev, p.n_particles, p.n_particles)
