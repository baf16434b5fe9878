"""The standard Artificial Bee Colony (Karaboga 2005), as the paper describes it in Sec. 3.1-3.5:
one parameter changed per neighbour move, phi ~ U[-1, 1], roulette (Eq. 6) onlookers, one scout
per cycle. The baseline the modified ABC improves on; the same loop (_kernels/colony.py)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels.colony import STANDARD_MOVE
from .base import register
from .budget import cycles_for_budget, evaluation_axis
from .colony_params import ColonyParams, ColonySolver
from .parameters import param


@dataclass(frozen=True)
class BeeColonyParams(ColonyParams):
    """Hyper-parameters of the standard ABC. Defaults: the paper's Table 3 where it applies (SN 13,
    MCN 150, limit 60); onlookers = employed bees, as Sec. 3 says is usual (Karaboga 2005)."""

    np: int = param(13, low=1, high=100_000, integer=True, doc="onlooker moves per cycle (usually = sn)")
    max_nfev: int | None = param(None, low=1, high=1e10, integer=True, optional=True,
                                 doc="FK evaluation budget; when set it replaces mcn as the stopping rule")


@register
class BeeColony(ColonySolver):
    """Standard ABC: single-parameter moves, phi ~ U[-1, 1]."""

    name = "abc"
    Params = BeeColonyParams
    move = STANDARD_MOVE

    def cycles(self) -> int:
        p = self.params
        return cycles_for_budget(p.max_nfev, p.mcn, p.sn, p.sn + p.np)

    def move_config(self) -> tuple[int, float, float, int, int | None]:
        """The cycles max_nfev allows (else mcn) and the evaluation budget; mr, sf and sf_window are
        unused by the standard move."""
        return self.cycles(), 0.0, 1.0, 1, self.params.max_nfev

    def evaluation_axis(self, nit: int, nfev: int) -> np.ndarray:
        """(nit,) evaluations made by the end of each cycle (nominal; scouts not counted)."""
        p = self.params
        return evaluation_axis(nit, nfev, p.sn, p.sn + p.np)
