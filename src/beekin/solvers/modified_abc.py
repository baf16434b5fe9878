"""The paper's solver: modified Artificial Bee Colony (Akay & Karaboga 2012, as used by Cavdar &
Alavi Milani). Defaults are the paper's Table 3; readings of ambiguous text are documented in
docs/reproduction.md and exposed as parameters. The loop is _kernels/colony.py."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels.colony import MODIFIED_MOVE
from .base import register
from .budget import mabc_budget
from .colony_params import ColonyParams, ColonySolver
from .parameters import param


@dataclass(frozen=True)
class ModifiedABCParams(ColonyParams):
    """Hyper-parameters of the modified ABC (defaults: Table 3 of the paper)."""

    np: int = param(16, low=1, high=100_000, integer=True,
                    doc="onlooker moves per cycle, Table 3 'NP' (the factor the parameter study varies)")
    mr: float = param(0.9, low=0.0, high=1.0, doc="modification rate: chance that each parameter changes")
    sf: float = param(2.0, low=0.0, low_open=True, high=100.0, doc="scaling factor at the start (phi ~ U[-SF, SF])")
    sf_window: int | None = param(None, low=1, high=10_000_000, integer=True, optional=True,
                                  doc="moves in the 1/5-rule success ratio; none = one cycle's moves (sn + np)")


@register
class ModifiedABC(ColonySolver):
    """Modified ABC: MR-controlled multi-parameter moves, SF adapted by the 1/5 rule."""

    name = "mabc"
    Params = ModifiedABCParams
    move = MODIFIED_MOVE

    def evaluation_axis(self, nit: int, nfev: int) -> np.ndarray:
        """(nit,) evaluations by the end of each cycle: the initial sources, then sn + np a cycle."""
        p = self.params
        return np.minimum(p.sn + (p.sn + p.np) * np.arange(1, nit + 1, dtype=np.int64), nfev)

    def nominal_budget(self) -> int:
        return mabc_budget(self.params)

    def move_config(self) -> tuple[int, float, float, int, int | None]:
        """mcn cycles, no evaluation budget; mr, sf and the 1/5-rule window (default one cycle's moves)."""
        p = self.params
        return p.mcn, p.mr, p.sf, p.sf_window if p.sf_window is not None else p.sn + p.np, None
