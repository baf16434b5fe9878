"""The hybrid solver, beekin's default: projected Levenberg-Marquardt on the compiled Jacobian, started
first near the middle of the limits (two random central starts), then from the food sources of a
short modified-ABC search (best, then most diverse), then from fresh random configurations, until
the tolerances are met or a budget runs out. Exact (to the tolerance asked, down to ~1e-13 m) and
fast; the loop is compiled (_kernels/hybrid.py). Why this order, with measurements: docs/benchmarks.md.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._kernels.batch import hybrid_batch, hybrid_path
from .._kernels.entry import hybrid_checked, hybrid_checked_clear
from .._kernels.hybrid import HybridConfig, hybrid
from .._kernels.multistart import descend_all, spread_branches
from .._kernels.record import ENDED_BUDGET, ENDED_TIME
from .._seeding import entry_seed
from .base import Solver, register
from .branches import spread, spreads
from .parameters import SolverParams, limit_of, param


@dataclass(frozen=True)
class HybridParams(SolverParams):
    """Hyper-parameters of the hybrid solver (bee colony + Levenberg-Marquardt)."""

    sn: int = param(6, low=2, high=100_000, integer=True, doc="food sources of the ABC phase")
    np: int = param(6, low=0, high=100_000, integer=True, doc="onlooker moves per ABC cycle")
    cycles: int = param(2, low=0, high=10_000_000, integer=True,
                        doc="ABC cycles, run once the central starts fail (0 = no colony: LM from fresh starts)")
    limit: int = param(20, low=0, high=10_000_000, integer=True, doc="ABC trials before a source is abandoned")
    mr: float = param(0.9, low=0.0, high=1.0, doc="ABC modification rate")
    sf: float = param(1.0, low=0.0, low_open=True, high=100.0, doc="ABC scaling factor at the start")
    lm_iters: int = param(40, low=1, high=100_000, integer=True, doc="iterations of one LM descent")
    lam0: float = param(0.05, low=0.0, low_open=True, high=1e6,
                        doc="LM damping factor: damping = lam0 * |error|^2 (x10 after a rejected step) [1/m^2]")
    max_step: float = param(1.0, low=0.0, low_open=True, high=1e6, doc="largest joint change of one LM step [rad or m]")
    max_nfev: int = param(200_000, low=1, high=1e10, integer=True, doc="budget: FK(+Jacobian) evaluations")
    max_starts: int = param(2000, low=1, high=10_000_000, integer=True, doc="budget: LM descents")
    polish_iters: int = param(30, low=0, high=100_000, integer=True,
                              doc="null-space steps improving the secondary goal (q_ref, limit margin) once solved")
    central_starts: int = param(2, low=0, high=100_000, integer=True,
                                doc="LM descents from central starts before the bee colony (0 = the colony first, "
                                    "as the hybrid was specified; 2 measured fastest, docs/benchmarks.md)")


@functools.lru_cache(maxsize=256)
def hybrid_config(p: HybridParams) -> HybridConfig:
    """The kernel settings of a parameter set (built once per distinct set)."""
    return HybridConfig(p.sn, p.np, p.cycles, p.limit, p.mr, p.sf, p.lm_iters, p.lam0, p.max_step, p.max_nfev,
                        p.max_starts, limit_of(p.time_limit), p.polish_iters, p.central_starts)


_NO_START = np.empty(0)
_NO_WORDS = np.empty(0, dtype=np.uint32)  # hybrid_checked: the kernel seed is given, not derived
_ONE_WORD = np.zeros(1, dtype=np.uint32)
for _words in (_NO_WORDS, _ONE_WORD):  # read-only like every seed's words (_seeding.seed_words): numba
    _words.setflags(write=False)      # types a read-only array apart, and would compile the call twice
del _words


class _Prepared(NamedTuple):
    """What Hybrid.solve_target needs of a template problem (see Hybrid.prepare)."""

    problem: object
    kernel_problem: tuple
    full: bool
    tol: float
    rot_tol: float
    dof: int
    identity: np.ndarray
    base: dict
    settings: tuple


def _outputs(m: int, n: int) -> tuple:
    """q (m, n), position error (m,), orientation error (m,), nfev (m,), success (m,), timed_out (m,)."""
    return (np.empty((m, n)), np.empty(m), np.empty(m), np.empty(m, dtype=np.int64), np.empty(m, dtype=np.bool_),
            np.empty(m, dtype=np.bool_))


def _targets(positions, rotations) -> tuple[np.ndarray, np.ndarray, bool]:
    full = rotations is not None
    rot = np.ascontiguousarray(rotations if full else np.eye(3)[None], dtype=np.float64)
    return np.ascontiguousarray(positions, dtype=np.float64), rot, full


@register
class Hybrid(Solver):
    """Projected Levenberg-Marquardt from central starts, then from modified-ABC food sources and fresh
    starts (position only or full pose)."""

    name = "hybrid"
    Params = HybridParams

    def _compile(self, problem):
        tiny = HybridParams(cycles=1, max_starts=2, time_limit=1.0)
        kernel = hybrid_checked if problem.record.collision is None else hybrid_checked_clear
        rec = problem.record
        for x0 in (np.empty(0), 0.5 * (problem.lower + problem.upper)):
            for words, derive in ((_NO_WORDS, False), (_ONE_WORD, True)):
                kernel(problem.kernel_problem, rec.position, rec.rotation, problem.orientation is not None,
                       float(problem.tol), float(problem.rot_tol), tuple(hybrid_config(tiny)), x0, words, 0, derive,
                       np.empty(problem.robot.dof))

    def _settings(self) -> tuple:
        """The HybridConfig of this solver's parameters as a plain tuple (built once per instance)."""
        settings = self.__dict__.get("_plain_settings")
        if settings is None:
            settings = self.__dict__["_plain_settings"] = tuple(hybrid_config(self.params))
        return settings

    def checked_search(self, problem, seed, x0):
        rec = problem.record
        settled = np.empty(problem.robot.dof)
        start = _NO_START if x0 is None else x0
        if rec.collision is not None:  # the answer's clearance comes from the same call
            fun, nfev, nit, history, success, timed_out, pe, ae, clearance, pair = hybrid_checked_clear(
                problem.kernel_problem, rec.position, rec.rotation, problem.orientation is not None,
                float(problem.tol), float(problem.rot_tol), self._settings(), start, _NO_WORDS, seed, False, settled)
            checked = (settled, pe, ae, clearance, pair)
        else:
            fun, nfev, nit, history, success, timed_out, pe, ae = hybrid_checked(
                problem.kernel_problem, rec.position, rec.rotation, problem.orientation is not None,
                float(problem.tol), float(problem.rot_tol), self._settings(), start, _NO_WORDS, seed, False, settled)
            checked = (settled, pe, ae)
        return None, fun, nfev, nit, history, ENDED_TIME if (timed_out and not success) else ENDED_BUDGET, checked

    def prepare(self, problem):
        """The template's constants for solve_target: (problem, its target-free kernel problem, full
        pose?, tol [m], rot_tol [rad], dof, the identity (a position-only target's rotation),
        _result_base, plain settings), its kernel compiled."""
        self.warm_up(problem)
        return _Prepared(problem, problem.kernel_problem, problem.orientation is not None, float(problem.tol),
                         float(problem.rot_tol), problem.robot.dof, problem.record.rotation,
                         self._result_base(problem), self._settings())

    def solve_target(self, prepared, position, rotation, x0, seed):
        # One compiled call: the kernel seed derived from the seed's words, the search, the
        # settling and the FK re-check (and with collision checks the answer's clearance).
        problem, kernel_problem, full, tol, rot_tol, dof, identity, base, settings = prepared
        words, seed = entry_seed(seed, _NO_WORDS)
        settled = np.empty(dof)
        target = identity if rotation is None else rotation
        start = _NO_START if x0 is None else x0
        if problem.record.collision is not None:
            t0 = time.perf_counter()
            fun, nfev, nit, history, success, timed_out, pe, ae, clearance, pair = hybrid_checked_clear(
                kernel_problem, position, target, full, tol, rot_tol, settings, start, words, seed, True, settled)
            elapsed = time.perf_counter() - t0
            checked = (settled, pe, ae, clearance, pair)
        else:
            t0 = time.perf_counter()
            fun, nfev, nit, history, success, timed_out, pe, ae = hybrid_checked(
                kernel_problem, position, target, full, tol, rot_tol, settings, start, words, seed, True, settled)
            elapsed = time.perf_counter() - t0
            if pe <= tol and (not full or ae <= rot_tol):  # reached
                return self._converged(base, settled, fun, pe, ae if full else None, nfev, nit, history, elapsed)
            checked = (settled, pe, ae)
        return self.make_result(problem, None, fun, nfev, nit, history,
                            ENDED_TIME if (timed_out and not success) else ENDED_BUDGET, elapsed, checked, base)

    def nominal_rows(self, prepared, position, rotation, x0):
        """solve_all's route on a near-decomposable arm (beekin.solvers.nominal: within the default
        tolerances of a closed-form family, without an exact decomposition) where the spread search
        would run (no collision checks or secondary goals): its nominal closed form, polished."""
        from .nominal import nominal_chain, nominal_geometry, solve_rows  # (a single solve needs no closed form)

        problem = prepared.problem
        if problem.record.collision is not None or problem.record.secondary is not None:
            return None
        near = nominal_chain(problem.robot)
        if near is None:
            return None
        ref = _NO_START if x0 is None else np.concatenate([x0, np.ones(problem.robot.dof)])  # (reference, weights)
        start = time.perf_counter()
        rows, k, stats = solve_rows(nominal_geometry(problem, near), position, rotation, ref, 1)
        return rows, k, time.perf_counter() - start, stats

    def search(self, problem, seed, x0):
        start = np.empty(0) if x0 is None else np.ascontiguousarray(x0, dtype=np.float64)
        q, fun, nfev, nit, history, success, timed_out = hybrid(
            problem.record, problem.orientation is not None, problem.tol, problem.rot_tol,
            hybrid_config(self.params), start, seed)
        return q, fun, nfev, nit, history, ENDED_TIME if (timed_out and not success) else ENDED_BUDGET

    def batches(self, problem, x0):
        return True

    def follows_paths(self, problem):
        return True

    def batch_search(self, problem, positions, rotations, seeds, x0=None):
        return self._many(hybrid_batch, problem, positions, rotations, seeds, x0)

    def path_search(self, problem, positions, rotations, seeds, q0):
        return self._many(hybrid_path, problem, positions, rotations, seeds, q0)

    def _many(self, kernel, problem, positions, rotations, seeds, start):
        """(q (m, n), position errors (m,) [m], orientation errors (m,) [rad] or None, success (m,),
        nfev (m,)) of the compiled batch or path kernel over m targets; start: None or the start
        (n,) [rad or m] the kernel takes (batch: the x0; path: the q0)."""
        positions, rot, full = _targets(positions, rotations)
        out = _outputs(len(positions), problem.robot.dof)
        start = np.empty(0) if start is None else np.ascontiguousarray(start, dtype=np.float64)
        kernel(problem.record, positions, rot, full, float(problem.tol), float(problem.rot_tol),
               hybrid_config(self.params), np.ascontiguousarray(seeds, dtype=np.uint64).view(np.int64), start, *out)
        q, pos_err, rot_err, nfev, success, _ = out
        return q, pos_err, (rot_err if full else None), success, nfev

    def branch_search(self, problem, starts: np.ndarray):
        """One LM descent (this solver's lm_iters, lam0, max_step) from each row of starts (s, n) [rad
        or m], in one parallel compiled call (beekin.solve_all spreads the starts to reach every
        branch). Returns (ends (s, n), success (s,) bool, nfev (s,) int)."""
        starts = np.ascontiguousarray(starts, dtype=np.float64)
        s, n = starts.shape
        q = np.empty((s, n))
        ok = np.empty(s, dtype=np.bool_)
        nfev = np.empty(s, dtype=np.int64)
        p = self.params
        descend_all(problem.record, problem.orientation is not None, float(problem.tol), float(problem.rot_tol),
                    starts, int(p.lm_iters), float(p.lam0), float(p.max_step), q, ok, nfev)
        return q, ok, nfev

    def find_branches(self, problem, search):
        """The spread search (beekin.solvers.branches.spread) where it applies (no budget given, a
        target of the arm's own dimension, no collision checks or secondary goals); else repeated
        solves."""
        if spreads(problem, search):
            return spread(self, problem, search)
        return super().find_branches(problem, search)

    def spread_search(self, problem, unit: np.ndarray, shift: np.ndarray, first: int, opened: np.ndarray,
                      same: np.ndarray, distinct_tol: float, min_successes: int = 1):
        """beekin.solve_all's search in one compiled call (_kernels.multistart.spread_branches): LM
        descents (this solver's lm_iters, lam0, max_step) from the starts lower + ((unit[k] + shift)
        mod 1) * (upper - lower) in order (unit (s, n) in [0, 1), shift (n,) in [0, 1)), at least
        `first`, until the later half of those run found no new branch, each branch was reached
        twice and min_successes descents succeeded (see spread_branches); opened (n,) bool: joints
        descended through their limits (spanning a turn) and wrapped back; same (n,) bool: joints
        whose differences are wrapped when telling branches apart (distinct_tol [rad or m],
        max-norm). Returns (ends (k, n) of the k distinct successes, in the order found, starts run,
        FK evaluations, late: the last start reached before the stopping rule was met)."""
        s, n = unit.shape
        ends = np.empty((s, n))
        kept = np.empty(s, dtype=np.int64)
        p = self.params
        ran, count, nfev, late = spread_branches(
            problem.record, problem.orientation is not None, float(problem.tol), float(problem.rot_tol),
            np.ascontiguousarray(unit, dtype=np.float64), np.ascontiguousarray(shift, dtype=np.float64), int(first),
            int(min_successes), int(p.lm_iters), float(p.lam0), float(p.max_step), np.ascontiguousarray(opened, dtype=np.bool_),
            np.ascontiguousarray(same, dtype=np.bool_), float(distinct_tol), ends, kept)
        return ends[kept[:count]], int(ran), int(nfev), bool(late)
