"""Every distinct solution: beekin.solve_all lists the branches of one target. A closed-form solver
lists them in one call; any other solver is run again and again, keeping the answers that are a
new branch: configurations that differ only by multiples of 2 pi in revolute joints whose range
exceeds a turn are one branch, with its in-limit copies kept beside it."""

from __future__ import annotations

import dataclasses
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from . import _seeding, _validate
from .exceptions import InvalidParameterError
from .kinematics.decompose import branch_distance, turn_copies
from .kinematics.fk import as_joint_vector
from .solvers.base import get_solver
from .solvers.branches import FILL_FIRST, SPREAD_STARTS, BranchSearch, Found, cap_warning, order, spread, with_q
from .solvers.hybrid import Hybrid


def joint_distance(robot, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Max-norm distance [rad or m] between joint vectors a (..., n) and b (n,), with the differences
    of continuous joints wrapped into [-pi, pi)."""
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    cont = np.asarray(robot.continuous, dtype=bool)
    if cont.any():
        d = np.where(cont, (d + np.pi) % (2 * np.pi) - np.pi, d)
    return np.abs(d).max(axis=-1)


class Solutions(list):
    """The list of IKResult solve_all returns (a list: index, iterate, len as usual), read as a
    table too: q (k, n), position_error (k,), orientation_error (k,) or None and success (k,) stack
    every entry's; and:

    copies: one (m_i, n) array [rad or m] per entry: the entry's in-limit 2 pi copies (itself first);
    branch: one int per entry, the branch it belongs to (entries of one branch share it when the
        copies are expanded);
    complete: True when the list is every solution (a closed form), False when sampled by searches;
    warning: None, or a sentence: a stated max_solutions or attempts was reached, or the solutions
        form a continuous family (a redundant arm) of which these are samples.
    sweep: None, or for solve_all(..., free_joint=k) the beekin.solvers.redundant.Sweep the entries
        come from (free_joint, interval, values, method); then `sample` gives each entry's sample
        index, `branch` its continuous branch, and the entries of one branch are consecutive, in
        sweep order.
    starts: None, or for the spread search (the hybrid solver on an arm without a closed form) the
        number of LM descents it ran (from SPREAD_FIRST up to solve_all's `starts`).
    route: None, or for a near-decomposable arm (beekin.solvers.nominal) "nominal closed form,
        polished", with "; spread search filled in" when the spread search ran as well.
    unconverged: None, or on that route the number of the nominal chain's branches whose polish
        on the true chain did not converge (also said in `warning`; the spread search then fills in).
    """

    __slots__ = ("starts", "sweep", "sample", "_copies", "_robot", "branch", "complete", "warning", "route",
                 "unconverged")

    def __init__(self, results=(), copies=None, branch=(), complete=False, warning=None, robot=None, sweep=None,
                 sample=(), starts=None, route=None, unconverged=None):
        list.__init__(self, results)
        self.route = route
        self.unconverged = unconverged
        self.starts = starts
        self.sweep = sweep
        self.sample = list(sample)
        self._copies = None if copies is None else list(copies)
        self._robot = robot
        self.branch = list(branch)
        self.complete = bool(complete)
        self.warning = warning

    @property
    def q(self) -> np.ndarray:
        """(k, n) every entry's joint vector [rad or m], stacked (a new array)."""
        return np.array([r.q for r in self], dtype=float).reshape(len(self), -1 if len(self) else 0)

    @property
    def position_error(self) -> np.ndarray:
        """(k,) every entry's position error [m]."""
        return np.array([r.position_error for r in self], dtype=float)

    @property
    def orientation_error(self) -> np.ndarray | None:
        """(k,) every entry's orientation error [rad], or None for a position-only target."""
        if any(r.orientation_error is None for r in self):
            return None
        return np.array([r.orientation_error for r in self], dtype=float)

    @property
    def success(self) -> np.ndarray:
        """(k,) bool, every entry's success."""
        return np.array([r.success for r in self], dtype=bool)

    @property
    def copies(self) -> list:
        if self._copies is None:  # derived on first use: most callers never look
            self._copies = [turn_copies(self._robot, r.q) for r in self] if self._robot is not None else []
        return self._copies


def solutions(ik, position: np.ndarray, rotation: np.ndarray | None, x0=None, seed=None,
              max_solutions: int | None = None, distinct_tol: float = 1e-3, attempts: int | None = None,
              patience: int | None = None, starts: int | None = None, joint_weights=None, copies: bool = False,
              collision_free_only: bool = False, free_joint: int | None = None, samples: int = 64) -> Solutions:
    """beekin.IK.solve_all: every distinct branch of the validated target position (3,) [m], rotation
    (3, 3) or None, with the IK's robot, solver and options (see beekin.solve_all): the solver's
    strategy (Solver.find_branches), then the shared finish (_finished)."""
    _seeding.check_seed(seed)
    max_solutions = _validate.as_count(max_solutions, "max_solutions", optional=True)
    for name, value in (("attempts", attempts), ("patience", patience), ("starts", starts)):
        if value is not None:
            _validate.as_count(value, name)
    distinct_tol = _validate.as_positive(distinct_tol, "distinct_tol [rad or m]", error=InvalidParameterError)
    if not isinstance(collision_free_only, (bool, np.bool_)):
        raise InvalidParameterError(f"collision_free_only must be True or False; got {collision_free_only!r}")
    if (free_joint is None and rotation is not None and ik.options["q_ref"] is None and joint_weights is None
            and not copies):  # the solver's own listing of every branch in one call, where it has one
        prepared = ik.prepared(True)
        found = ik.solver.branch_rows(prepared, position, rotation, ik.start(x0))
        if found is not None:
            return _listed(ik, found, max_solutions)
        if attempts is None and patience is None:  # a near-decomposable arm: its nominal closed form, polished
            found = ik.solver.nominal_rows(prepared, position, rotation, ik.start(x0))
            if found is not None:
                search = BranchSearch(None, np.ones(ik.robot.dof), _seeding.root_entropy(seed), None, distinct_tol,
                                      True, 100, 30, SPREAD_STARTS if starts is None else int(starts))
                return _polished(ik, found, position, rotation, x0, search, max_solutions)
    problem = ik.problem_at(position, rotation)
    robot = problem.robot
    ref = problem.q_ref
    if ref is None and x0 is not None:
        ref = as_joint_vector(robot, x0, name="x0")
    if joint_weights is None:
        weights = np.ones(robot.dof)
    else:
        weights = as_joint_vector(robot, joint_weights, name="joint_weights")
        if np.any(weights < 0):
            raise InvalidParameterError("joint_weights must be >= 0")
    if free_joint is not None:
        return _swept(problem, free_joint, samples, seed, max_solutions)
    search = BranchSearch(ref, weights, _seeding.root_entropy(seed), max_solutions, distinct_tol,
                          attempts is None and patience is None, 100 if attempts is None else int(attempts),
                          30 if patience is None else int(patience), SPREAD_STARTS if starts is None else int(starts))
    return _finished(problem, ik.solver.find_branches(problem, search), copies, collision_free_only)


def _listed(ik, found, max_solutions) -> Solutions:
    """The Solutions of Solver.branch_rows' (rows, k, elapsed [s]): every branch from one call."""
    from .solvers.analytic import results_of_rows  # (imported here: a single solve needs no closed form)

    rows, k, elapsed = found
    robot = ik.robot
    warning = cap_warning(max_solutions, k)
    if warning is not None:
        k = max_solutions
    kept = results_of_rows(rows, k, elapsed, robot.name, ik.options["tol"], ik.options["rot_tol"], robot.joint_names)
    return Solutions(kept, None, range(k), warning is None, warning, robot)


def _polished(ik, found, position, rotation, x0, search: BranchSearch, max_solutions) -> Solutions:
    """The Solutions of Solver.nominal_rows' (rows, k, elapsed [s], stats): every polished branch
    of the nominal closed form; where a nominal branch did not converge on the true chain, two
    converged onto one root, the pose is near a singularity of the nominal chain (where one nominal
    branch can stand for several true roots), or none was found, the spread search (the IK's
    solver's, else the hybrid's; beekin.solvers.branches.spread, at least FILL_FIRST starts at a
    degenerate pose) runs too and adds the branches it finds more than distinct_tol from those
    listed (route and warning say so)."""
    from .solvers.analytic import NOMINAL_PARAMS, results_of_rows  # (a single solve needs no closed form)
    from .solvers.nominal import FILLED_ROUTE, PolishStats
    from .solvers.nominal import ROUTE as NOMINAL_ROUTE

    rows, k, elapsed, stats = found
    robot = ik.robot
    tol, rot_tol = ik.options["tol"], ik.options["rot_tol"]
    polish = PolishStats.of(stats)
    kept = results_of_rows(rows, k, elapsed, robot.name, tol, rot_tol, robot.joint_names, NOMINAL_PARAMS) if k > 0 else []
    route, warning = NOMINAL_ROUTE, None
    if polish.unconverged:
        warning = (f"{polish.unconverged} of the nominal chain's {polish.nominal} branches did not converge on the "
                   "true chain when polished; the spread search filled in")
    if polish.unconverged or polish.merged or polish.singular or k == 0:
        route = FILLED_ROUTE
        problem = ik.problem_at(position, rotation)
        instance = ik.solver if isinstance(ik.solver, Hybrid) else get_solver("hybrid")()
        instance.warm_up(problem)
        if polish.singular:
            search = dataclasses.replace(search, first=FILL_FIRST)
        extra = spread(instance, problem, search)
        new = [r for r in extra.results if all(branch_distance(robot, r.q, p.q) > search.distinct_tol for p in kept)]
        for r in new:
            r.params["route"] = FILLED_ROUTE
        kept = kept + new
        if extra.warning:
            warning = extra.warning if warning is None else f"{warning}; {extra.warning}"
        if new and x0 is not None:
            kept = [kept[i] for i in order(robot, np.array([r.q for r in kept]), ik.start(x0), np.ones(robot.dof))]
        if not kept:  # nothing reached: the solver's own (failed) answer
            failed = ik.solver.solve_seeded(problem, int(_seeding.kernel_seeds(search.root, 1)[0]))
            failed.params["route"] = route
            return Solutions([failed], None, [0], warning=warning, robot=robot, route=route,
                             unconverged=polish.unconverged)
    more = cap_warning(max_solutions, len(kept))
    if more is not None:
        warning = more if warning is None else f"{warning}; {more}"
        kept = kept[:max_solutions]
    return Solutions(kept, None, range(len(kept)), False, warning, robot, route=route,
                     unconverged=polish.unconverged)


def _finished(problem, found: Found, copies: bool, collision_free_only: bool) -> Solutions:
    """solve_all's shared finish of a strategy's branches: the failed answer alone when nothing was
    reached; collision-free branches first (or only); a redundant arm's branches called samples of
    a family; with `copies`, every in-limit 2 pi copy of each branch as its own entry."""
    robot = problem.robot
    warning, complete, starts = found.warning, found.complete, found.starts
    kept = found.results
    if not kept:
        failed = [] if found.failed is None else [found.failed]
        return Solutions(failed, None, range(len(failed)), complete=complete, warning=warning, robot=robot,
                         starts=starts)
    if problem.checks_collisions:
        free = [r for r in kept if r.collision_free]
        kept = free if collision_free_only else free + [r for r in kept if not r.collision_free]
        if not kept:
            return Solutions([], None, [], complete=complete, warning=warning, robot=robot)
    extra = robot.dof - (3 if problem.orientation is None else 6)
    if extra > 0:
        family = (f"{robot.name} has {robot.dof} joints for a {robot.dof - extra}-D target: its solutions form a "
                  f"continuous {extra}-parameter self-motion family; these {len(kept)} are samples of it, not a finite list")
        warning = family if warning is None else f"{family}; {warning}"
    if not copies:
        return Solutions(kept, None, range(len(kept)), complete=complete, warning=warning, robot=robot, starts=starts)
    out, branch, out_copies = [], [], []
    for b, r in enumerate(kept):
        cs = turn_copies(robot, r.q)
        out.append(r)
        branch.append(b)
        out_copies.append(cs)
        for c in cs[1:]:
            out.append(with_q(r, c))
            branch.append(b)
            out_copies.append(cs)
    return Solutions(out, out_copies, branch, complete=complete, warning=warning, starts=starts)


MAX_SWEEP_SAMPLES = 20_000  # samples of a free-joint sweep at most (each solves a 6-joint chain; 10^5 took 73 s)


def _swept(problem, free_joint, samples, seed, max_solutions) -> Solutions:
    """solve_all(..., free_joint=k): the sampled self-motion (beekin.solvers.redundant.sweep)."""
    robot = problem.robot
    if isinstance(free_joint, bool) or not isinstance(free_joint, (int, np.integer)):
        raise InvalidParameterError(f"free_joint must be a joint index (int); got {free_joint!r}")
    samples = _validate.as_count(samples, "samples")
    if not 2 <= samples <= MAX_SWEEP_SAMPLES:
        raise InvalidParameterError(f"samples must be between 2 and {MAX_SWEEP_SAMPLES:,} to sweep a joint; got {samples:,}")
    if problem.orientation is None:
        raise InvalidParameterError("free_joint needs a full pose: give an orientation with the position")
    if problem.scene is not None or problem.self_collision:
        raise InvalidParameterError("free_joint does not check collisions: drop scene / self_collision")
    from .solvers.redundant import sweep

    analytic = get_solver("analytic")()
    T = analytic.flange_pose(problem)
    start = time.perf_counter()
    found = sweep(robot, T, int(free_joint), samples, seed=int(_seeding.kernel_seeds(_seeding.root_entropy(seed), 1)[0]))
    elapsed = time.perf_counter() - start
    qs = np.vstack(found.branches) if found.branches else np.empty((0, robot.dof))
    branch = [b for b, part in enumerate(found.branches) for _ in part]
    sample = [int(i) for part in found.samples for i in part]
    lo, hi = found.interval
    family = (f"{robot.name} has {robot.dof} joints for a 6-D target: its solutions form a continuous 1-parameter "
              f"self-motion family; these {len(qs)} are samples of it: joint {free_joint} swept over [{lo:.6g}, {hi:.6g}] "
              f"in {samples} samples ({found.method}), {len(found.branches)} continuous branches, each listed in sweep order")
    if max_solutions is not None and len(qs) > max_solutions:
        family += f"; max_solutions={max_solutions} reached: {len(qs) - max_solutions} more samples not listed"
        qs, branch, sample = qs[:max_solutions], branch[:max_solutions], sample[:max_solutions]
    if len(qs) == 0:
        return Solutions([], None, [], complete=False, warning=family + "; none within reach and the limits",
                         robot=robot, sweep=found)
    kept = analytic.branch_results(problem, qs, elapsed)
    if not found.method.startswith("closed form"):
        kept = [dataclasses.replace(r, solver="newton sweep") for r in kept]
    return Solutions(kept, None, branch, complete=False, warning=family, robot=robot, sweep=found, sample=sample)


@dataclass(frozen=True, eq=False)
class SolutionTable:
    """Every solution of every target of solve_all_batch, in long format (one entry per solution).

    Attributes:
        row: (K,) int, the 0-based target each entry solves; branch: (K,) int, its index in that
            target's solve_all list; q: (K, n) joint vectors [rad or m]; position_error: (K,) [m];
            orientation_error: (K,) [rad] or None for position-only targets; success: (K,) bool;
            copies: (K,) int, the entry's in-limit 2 pi copies (itself included); fun: (K,) objective;
            total_time_s: wall time of the whole batch [s]; solver, robot: names; complete: True when
            every list is complete (a closed form); warnings: {target: solve_all's warning} for the
            targets whose list came with one. A target without a solution has one entry, its best
            attempt, with success False (as solve_all).
    """

    row: np.ndarray
    branch: np.ndarray
    q: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray | None
    success: np.ndarray
    copies: np.ndarray
    fun: np.ndarray
    total_time_s: float
    solver: str
    robot: str
    complete: bool
    warnings: dict = dataclasses.field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.row)


def solution_table(ik, positions: np.ndarray, rotations: np.ndarray | None, *, seed, workers: int, one_call: bool,
                   options: dict) -> SolutionTable:
    """beekin.solve_all_batch with its IK: every solution of the validated targets positions (m, 3)
    [m], rotations (m, 3, 3) or None. Where one_call (no option beyond the IK's own) and the solver
    lists every branch of many full poses in one compiled call (Solver.batches_branches), that call
    on `workers` threads; else solve_all target by target with `seed` and `options`."""
    template = None if rotations is None else ik.problem_at(positions[0], rotations[0])
    if one_call and template is not None and ik.solver.batches_branches(template):
        return _table_in_one_call(ik, template, positions, rotations, seed, workers)
    return _table_by_target(ik, positions, rotations, seed, options)


def _table_in_one_call(ik, template, positions, rotations, seed, workers: int) -> SolutionTable:
    """The solver's all_batch on `workers` threads; the targets it leaves to solve_all (a
    calibrated arm's poses where the spread search fills in) solved by solve_all on as many
    threads, each with its own seed (drawn in target order from a Generator seed, as the per-target
    loop draws it), their warnings and completeness in the table."""
    from ._kernels.threads import set_threads

    instance = ik.solver
    warnings = {}
    complete = [instance.lists_every_branch(template)]

    def refill(indices) -> list:
        seeds = [seed] * len(positions)
        if isinstance(seed, np.random.Generator):
            seeds = [_seeding.root_entropy(seed) for _ in range(len(positions))]

        def one(i):
            return ik.solve_all(positions[i], rotations[i], seed=seeds[i])

        if workers == 1 or len(indices) < 2:
            found = [one(i) for i in indices]
        else:
            with ThreadPoolExecutor(max_workers=min(workers, len(indices))) as pool:
                found = list(pool.map(one, indices))
        for i, sols in zip(indices, found):
            complete[0] = complete[0] and sols.complete
            if sols.warning:
                warnings[i] = sols.warning
        return found

    previous = set_threads(workers)  # (the one-row call too: a parallel call waits for every thread)
    try:
        instance.all_batch(template, positions[:1], rotations[:1],  # compiled or loaded before the clock starts
                           refill=lambda indices: [ik.solve_all(positions[i], rotations[i], seed=0) for i in indices])
        start = time.perf_counter()
        row, branch, q, pe, re, fun, copies, _found = instance.all_batch(template, positions, rotations, refill=refill)
        total = time.perf_counter() - start
    finally:
        set_threads(previous)
    success = (pe <= template.tol) & (re <= template.rot_tol)
    return SolutionTable(row, branch, q, pe, re, success, copies, fun, total, instance.name, template.robot.name,
                         complete[0], warnings)


def _table_by_target(ik, positions, rotations, seed, options: dict) -> SolutionTable:
    """solve_all target by target, with `seed` and the further solve_all `options`, in long format."""
    rows, branches, qs, pes, res, oks, copies, funs = [], [], [], [], [], [], [], []
    complete = True
    warnings = {}
    start = time.perf_counter()
    for i in range(len(positions)):
        found = ik.solve_all(positions[i], None if rotations is None else rotations[i], seed=seed, **options)
        complete = complete and found.complete
        if found.warning:
            warnings[i] = found.warning
        for b, r in zip(found.branch, found):
            rows.append(i)
            branches.append(b)
            qs.append(r.q)
            pes.append(r.position_error)
            res.append(r.orientation_error)
            oks.append(r.success)
            funs.append(r.fun)
        copies += [len(c) for c in found.copies]
    total = time.perf_counter() - start
    return SolutionTable(np.asarray(rows, dtype=np.int64), np.asarray(branches, dtype=np.int64),
                         np.asarray(qs, dtype=float).reshape(-1, ik.robot.dof), np.asarray(pes, dtype=float),
                         None if rotations is None else np.asarray(res, dtype=float), np.asarray(oks, dtype=bool),
                         np.asarray(copies, dtype=np.int64), np.asarray(funs, dtype=float), total, ik.solver.name,
                         ik.robot.name, complete, warnings)
