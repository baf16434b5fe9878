"""The solver interface and registry. A solver writes only its compiled search; `Solver.solve`
owns seeding, warm-up, timing, the FK re-check of the answer and the IKResult."""

from __future__ import annotations

import importlib
import math
import time
from typing import Any, ClassVar, Mapping

import numpy as np

from .._kernels.objective import settle_and_check
from .._kernels.record import ENDED_TIME, ENDED_TOLERANCE
from .._seeding import kernel_seed
from ..exceptions import UnknownNameError
from ..kinematics.fk import as_joint_vector
from ..problem import IKProblem
from ..result import IKResult, Status
from ..robot.limits import wrap_continuous
from .branches import BranchSearch, Found, repeated_solves
from .parameters import SolverParams

REGISTRY: dict[str, type["Solver"]] = {}

# Each built-in solver's name and the module of this package that defines (and registers) it, imported
# on first use: a solve loads its own solver's kernels, not the other solvers' (tests/test_startup.py
# checks that every module registers the names listed here).
BUILT_IN = {"abc": "bee_colony", "analytic": "analytic", "ga": "genetic_algorithm", "hs": "harmony_search",
            "hybrid": "hybrid", "mabc": "modified_abc", "pso": "particle_swarm"}


def register(cls: type["Solver"]) -> type["Solver"]:
    """Class decorator: add a Solver subclass to the registry under cls.name."""
    REGISTRY[cls.name] = cls
    return cls


def solver_names() -> list[str]:
    """The names of the solvers (the built-in ones and any registered), sorted."""
    return sorted(set(BUILT_IN) | set(REGISTRY))


def get_solver(name: str) -> type["Solver"]:
    """The Solver class registered under `name` (a built-in solver's module imported on first use)."""
    cls = REGISTRY.get(name)
    if cls is None and name in BUILT_IN:
        importlib.import_module(f"{__package__}.{BUILT_IN[name]}")
        cls = REGISTRY.get(name)
    if cls is None:
        raise UnknownNameError(f"unknown solver {name!r}; valid solvers: {', '.join(solver_names())}")
    return cls


def as_kernel_int(seed: int) -> int:
    """A 64-bit kernel seed in [0, 2**64) as the int64 with the same bits (what the kernels take)."""
    return seed - (1 << 64) if seed >= (1 << 63) else seed


# (solver class, full pose, secondary goals): kernels already compiled or loaded in this process.
# Private to this module: nothing else reads or edits it.
_WARM: set = set()
_FLOAT64 = np.dtype(np.float64)
_CONVERGED = Status.CONVERGED
_REACHED = "target reached within the tolerance"


class Solver:
    """Base class. Subclasses set `name`, `Params`, and implement `search` (and `warm_up`)."""

    name: ClassVar[str] = ""
    Params: ClassVar[type[SolverParams]] = SolverParams

    def __init__(self, params: SolverParams | Mapping[str, Any] | None = None, **kwargs) -> None:
        if isinstance(params, SolverParams):
            if kwargs:
                params = type(params)(**{**params.to_dict(), **kwargs})
        else:
            params = self.Params.from_mapping({**dict(params or {}), **kwargs}, solver=self.name)
        self._params = params
        self._params_dict = params.to_dict()

    @property
    def params(self) -> SolverParams:
        """The hyper-parameters (frozen, validated)."""
        return self._params

    def warm_up(self, problem: IKProblem) -> None:
        """Compile or load this solver's kernels for problems like `problem` (a tiny run), so that
        time_s measures the search, not the JIT. Cheap once done; Solver.solve calls it itself."""
        key = (type(self), problem.orientation is not None, problem.record.secondary is not None,
               problem.record.collision is not None)
        if key not in _WARM:
            self._compile(problem)
            _WARM.add(key)

    def _compile(self, problem: IKProblem) -> None:
        """A tiny run that compiles the kernels for `problem`'s record types (subclasses)."""

    def search(self, problem: IKProblem, seed: int, x0: np.ndarray | None):
        """Run the search from the int64 kernel seed `seed`. Returns (q (n,), fun, nfev, nit,
        history (nit,), ended: a _kernels.record.ENDED_* code)."""
        raise NotImplementedError

    def batches(self, problem: IKProblem, x0) -> bool:
        """Whether batch_search solves targets like `problem`'s (its kind of target, its collision
        checks), from the start x0 (None or (n,)), in one compiled call; else beekin.IK.solve_batch
        runs solve_seeded per target."""
        return False

    def follows_paths(self, problem: IKProblem) -> bool:
        """Whether path_search follows a path of targets like `problem`'s in one compiled call;
        else beekin.IK.solve_path runs solve_seeded per pose."""
        return False

    def batch_search(self, problem: IKProblem, positions: np.ndarray, rotations: np.ndarray | None,
                     seeds: np.ndarray, x0: np.ndarray | None = None):
        """Optional compiled batch (beekin.batch uses it when it returns something): solve the
        targets positions (m, 3) [m], rotations (m, 3, 3) or None, with the chain, tool point,
        goals and tolerances of `problem`, target i seeded by the 64-bit seeds[i] (uint64), every
        search started from x0 (n,) [rad or m] (validated, continuous joints wrapped) when given. Returns
        (q (m, n), position error (m,) [m], orientation error (m,) [rad] or None, success (m,),
        nfev (m,)), answers limit-enforced and FK-checked as by `solve` (solvers whose `batches` is True)."""
        raise NotImplementedError(f"solver {self.name!r} has no batch kernel")

    def path_search(self, problem: IKProblem, positions: np.ndarray, rotations: np.ndarray | None,
                    seeds: np.ndarray, q0: np.ndarray | None):
        """Optional compiled path (beekin.path uses it when it returns something): as batch_search,
        but pose i starts from the answer at pose i - 1 (pose 0 from q0 (n,) when given) (solvers whose
        `follows_paths` is True)."""
        raise NotImplementedError(f"solver {self.name!r} has no path kernel")

    # ------------------------------------------------------------------ what beekin.solve_all may ask
    def find_branches(self, problem: IKProblem, search: BranchSearch) -> Found:
        """solve_all's strategy for listing the distinct branches of `problem`'s target under the
        settings `search` (beekin.solvers.branches): by default, repeated solves from random starts;
        a solver with a faster or complete way (a closed form, a spread compiled search) overrides it."""
        return repeated_solves(self, problem, search)

    def branch_rows(self, prepared, position: np.ndarray, rotation: np.ndarray, x0):
        """Every branch of one full pose in one compiled call, from this solver's prepared template
        (see prepare): (rows, k, elapsed [s]) as the closed form's entry kernel writes them
        (ordered by distance to x0 when given), or None where there is no such call (solve_all
        then takes its general route)."""
        return None

    def nominal_rows(self, prepared, position: np.ndarray, rotation: np.ndarray, x0):
        """On a near-decomposable arm (beekin.solvers.nominal), every branch of one full pose from
        its nominal closed form, polished on the true chain, in one compiled call: (rows, k, elapsed
        [s], stats) as _kernels.nominal.nominal_pose writes them (ordered by distance to x0 when
        given), or None where this solver does not take that route (solve_all then goes on)."""
        return None

    def batches_branches(self, problem: IKProblem) -> bool:
        """Whether all_batch lists every branch of many full poses like `problem`'s in one call."""
        return False

    def all_batch(self, problem: IKProblem, positions: np.ndarray, rotations: np.ndarray, refill=None):
        """Every branch of every target in one compiled call (solvers whose batches_branches is
        True; see Analytic.all_batch); refill(indices): the solve_all of the targets that call
        leaves to it."""
        raise NotImplementedError(f"solver {self.name!r} does not list branches in batches")

    # ------------------------------------------------------------------ what the comparison reads
    def evaluation_axis(self, nit: int, nfev: int) -> np.ndarray:
        """(nit,) FK evaluations made by the end of each cycle of a finished run of nit cycles and
        nfev evaluations (evenly spaced unless the solver knows better)."""
        return np.round(np.linspace(nfev / nit, nfev, nit)).astype(np.int64)

    def nominal_budget(self) -> int | None:
        """The FK evaluations this solver is set to make (its max_nfev), or None: no evaluation
        budget (a closed form)."""
        max_nfev = self.params.to_dict().get("max_nfev")
        return None if max_nfev is None else int(max_nfev)

    def solve(self, problem: IKProblem, *, rng=None, x0=None) -> IKResult:
        """Solve `problem`; rng is an int seed >= 0, a numpy Generator or None (see beekin._seeding)."""
        return self.solve_seeded(problem, kernel_seed(rng), x0)

    def solve_seeded(self, problem: IKProblem, seed: int, x0=None) -> IKResult:
        """Solve `problem` from a ready 64-bit kernel seed (an int in [0, 2**64), from _seeding)."""
        self.warm_up(problem)
        if x0 is not None:  # validated; continuous joints wrapped into [-pi, pi) like the answer
            if not (type(x0) is np.ndarray and x0.dtype is _FLOAT64 and x0.shape == (problem.robot.dof,)
                    and math.isfinite(x0.sum())):  # (fast path: a finite (n,) float64 array needs no checks)
                x0 = as_joint_vector(problem.robot, x0, name="x0")
            x0 = wrap_continuous(problem.robot, x0)
        start = time.perf_counter()
        q, fun, nfev, nit, history, ended, checked = self.checked_search(problem, as_kernel_int(int(seed)), x0)
        elapsed = time.perf_counter() - start
        return self.make_result(problem, q, fun, nfev, nit, history, ended, elapsed, checked)

    def prepare(self, problem: IKProblem):
        """What solve_target needs of `problem`, a template whose target each call replaces (the
        robot, tool point, goals, tolerances and collision checks kept), built once per beekin.IK
        and kind of target (position only or full pose), its kernels compiled. By default the
        problem itself; a solver with a faster route keeps more (its compiled call's arguments)."""
        self.warm_up(problem)
        return problem

    def solve_target(self, prepared, position: np.ndarray, rotation: np.ndarray | None, x0, seed) -> IKResult:
        """Solve the template `prepared` (from prepare) aimed at position (3,) [m] and rotation
        (3, 3) (None for a position-only template), both validated contiguous float64 arrays the
        result may keep; x0: None or a validated (n,) float64 start, continuous joints wrapped;
        seed: the user's seed (beekin._seeding). The one route of beekin.IK.solve."""
        return self.solve_seeded(prepared.aimed_at(position, rotation), kernel_seed(seed), x0)

    def checked_search(self, problem: IKProblem, seed: int, x0: np.ndarray | None):
        """`search`, and optionally the settling and FK re-check of its answer in the same compiled
        call. Returns search's 6 values and `checked`: None (Solver._result settles and checks), or
        (settled q (n,), position error [m], orientation error [rad]) exactly as
        _kernels.objective.settle_and_check gives them for the answer, optionally followed (problems
        with collision checks) by the settled answer's clearance [m] and the index of its closest
        pair in problem.pair_names (-1: none), as _kernels.collision.min_clearance gives them."""
        return (*self.search(problem, seed, x0), None)

    def make_result(self, problem, q, fun, nfev, nit, history, ended, elapsed, checked=None, base=None) -> IKResult:
        """The IKResult of a search's answer q (n,) on `problem`. checked: None, or the settled answer
        and its FK errors (see checked_search); base: None, or _result_base(problem) built before."""
        # Continuous joints wrap, the others are clipped (compiled), then the errors are recomputed
        # by FK at the answer: what the caller gets is what was checked.
        clear = None  # (clearance [m], pair index) of the settled answer, when the search gave them
        if checked is None:
            settled = np.empty(problem.robot.dof)
            pos_err, rot_err = settle_and_check(np.ascontiguousarray(q, dtype=np.float64), problem.record, settled)
        elif len(checked) == 5:
            settled, pos_err, rot_err, clearance, pair = checked
            clear = (clearance, pair)
        else:
            settled, pos_err, rot_err = checked
        pos_err = float(pos_err)
        rot_err = None if problem.orientation is None else float(rot_err)
        success = problem.is_success(pos_err, rot_err)
        fields = (self._result_base(problem) if base is None else base).copy()
        blocked = False  # the target reached, but in collision
        if problem.record.collision is not None:
            # Re-checked at the settled answer: success needs every checked pair the margin apart
            # (computed in the search's compiled call when it gave them, collision.min_clearance).
            if clear is None:
                clearance, closest = problem.clearance(settled)
            else:
                clearance = float(clear[0])
                closest = None if clear[1] < 0 else tuple(problem.pair_names[clear[1]])
            collision_free = bool(clearance >= problem.record.collision.margin)
            fields["min_clearance"], fields["closest_pair"], fields["collision_free"] = clearance, closest, collision_free
            if success and not collision_free:
                success, blocked = False, True
                status = Status.TIME_LIMIT if ended == ENDED_TIME else Status.MAX_ITERATIONS
                message = (f"target reached but in collision: clearance {clearance:.3g} m between {closest[0]} "
                           f"and {closest[1]} (margin {problem.record.collision.margin:g} m)")
        if success and ended != ENDED_TOLERANCE:
            return self._filled(fields, settled, fun, pos_err, rot_err, True, _CONVERGED, _REACHED, nfev, nit, history,
                                elapsed)
        if success:
            status = Status.STOPPED_AT_TOLERANCE
            message = _REACHED
        elif not blocked:
            miss = (f"position error {pos_err:.3g} m exceeds tol {problem.tol:g} m" if pos_err > problem.tol
                    else f"orientation error {rot_err:.3g} rad exceeds rot_tol {problem.rot_tol:g} rad")
            if ended == ENDED_TIME:
                status = Status.TIME_LIMIT
                message = f"time limit reached after {nit} cycles: {miss}"
            else:
                status = Status.MAX_ITERATIONS
                message = f"budget exhausted after {nit} cycles: {miss}"
        return self._filled(fields, settled, fun, pos_err, rot_err, success, status, message, nfev, nit, history,
                            elapsed)

    def _converged(self, base, settled, fun, pos_err, rot_err, nfev, nit, history, elapsed) -> IKResult:
        """The IKResult of a reached target (status converged), its answer-independent fields from
        `base` (_result_base): the common, fast case, for values as a compiled kernel returns them
        (fun, pos_err [m], rot_err [rad] or None and elapsed [s] Python floats, nfev and nit Python
        ints, history a (k,) float64 array), so nothing is converted."""
        fields = base.copy()
        fields.update(q=settled, fun=fun, position_error=pos_err, orientation_error=rot_err, success=True,
                      status=_CONVERGED, message=_REACHED, nfev=nfev, nit=nit, time_s=elapsed,
                      params=dict(self._params_dict), history=history)  # (one call: ~0.2 us below 13 stores)
        return IKResult._from_fields(fields)

    def _filled(self, fields, settled, fun, pos_err, rot_err, success, status, message, nfev, nit, history,
                elapsed) -> IKResult:
        """The IKResult of `fields` (a dict of IKResult's answer-independent fields, filled in place)
        with the answer settled (n,), its objective value, errors [m, rad or None], outcome, counts,
        convergence history (k,) and elapsed time [s]."""
        fields["q"] = settled
        fields["fun"] = float(fun)
        fields["position_error"] = pos_err
        fields["orientation_error"] = rot_err
        fields["success"] = success
        fields["status"] = status
        fields["message"] = message
        fields["nfev"] = int(nfev)
        fields["nit"] = int(nit)
        fields["time_s"] = elapsed
        fields["params"] = dict(self._params_dict)
        fields["history"] = history if type(history) is np.ndarray and history.dtype is _FLOAT64 else np.asarray(
            history, dtype=float)
        return IKResult._from_fields(fields)

    def _result_base(self, problem) -> dict:
        """The fields of an IKResult on `problem` that do not depend on the answer, in IKResult's
        order (the others None, filled in by _result)."""
        return {
            "q": None, "fun": None, "position_error": None, "orientation_error": None, "success": None,
            "status": None, "message": None, "nfev": None, "nit": None, "time_s": None, "solver": self.name,
            "params": None, "history": None, "robot": problem.robot.name, "tol": problem.tol,
            "rot_tol": None if problem.orientation is None else problem.rot_tol,
            "min_clearance": None, "collision_free": None, "closest_pair": None,
            "joint_names": problem.robot.joint_names, "goals": None,
        }


_NO_START = np.empty(0)


class PopulationSolver(Solver):
    """A solver whose whole search is one compiled kernel ``kernel(record, config, x0, seed) ->
    (q, fun, nfev, nit, history, ended)`` (the bee colonies, PSO, HS, GA). Subclasses set `kernel`
    (a staticmethod) and write `build_config` (the kernel's settings from self.params) and
    `tiny_config` (a run small enough to compile the kernel in)."""

    kernel: ClassVar[Any] = None

    def build_config(self, dof: int):
        """The kernel's config NamedTuple for a dof-joint robot."""
        raise NotImplementedError

    def tiny_config(self):
        """A config whose run is just long enough to compile every path of the kernel."""
        raise NotImplementedError

    def cycles(self) -> int:
        """The cycles a run makes (subclasses)."""
        raise NotImplementedError

    def nominal_budget(self) -> int:
        budget = super().nominal_budget()
        return int(self.evaluation_axis(self.cycles(), np.iinfo(np.int64).max)[-1]) if budget is None else budget

    def config(self, dof: int):
        """build_config(dof), built once per solver instance and dof."""
        cache = self.__dict__.setdefault("_configs", {})
        if dof not in cache:
            cache[dof] = self.build_config(dof)
        return cache[dof]

    def _compile(self, problem: IKProblem) -> None:
        self.kernel(problem.record, self.tiny_config(), _NO_START, 0)

    def search(self, problem, seed, x0):
        start = _NO_START if x0 is None else np.ascontiguousarray(x0, dtype=np.float64)
        return self.kernel(problem.record, self.config(problem.robot.dof), start, seed)
