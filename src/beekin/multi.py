"""Every distinct solution: beekin.solve_all lists the branches of one target. A closed-form solver
lists them in one call; any other solver is run again and again, keeping the answers that are a
new branch: configurations that differ only by multiples of 2 pi in revolute joints whose range
exceeds a turn are one branch, with its in-limit copies kept beside it."""

from __future__ import annotations

import dataclasses
import functools
import time
import weakref
from dataclasses import dataclass

import numpy as np

from . import _seeding, _validate
from .exceptions import InvalidParameterError
from .kinematics.decompose import branch_distance, nearest_copies, turn_copies, turn_joints
from ._kernels.record import ENDED_BUDGET
from .kinematics.fk import as_joint_vector
from .result import IKResult, Status
from .robot.model import REVOLUTE
from .solvers.analytic import NOMINAL_PARAMS, results_of_rows
from .solvers.nominal import FILLED_ROUTE, PolishStats
from .solvers.nominal import ROUTE as NOMINAL_ROUTE
from .solvers.base import get_solver
from .solvers.redundant import sweep


def joint_distance(robot, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Max-norm distance [rad or m] between joint vectors a (..., n) and b (n,), with the differences
    of continuous joints wrapped into [-pi, pi)."""
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    cont = np.asarray(robot.continuous, dtype=bool)
    if cont.any():
        d = np.where(cont, (d + np.pi) % (2 * np.pi) - np.pi, d)
    return np.abs(d).max(axis=-1)


class Solutions(list):
    """The list of IKResult solve_all returns (a list: index, iterate, len as usual), with:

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
    def copies(self) -> list:
        if self._copies is None:  # derived on first use: most callers never look
            self._copies = [turn_copies(self._robot, r.q) for r in self] if self._robot is not None else []
        return self._copies


def _redundancy(robot, orientation) -> int:
    """Joints beyond the target's dimension (6 for a full pose, 3 for a position)."""
    return robot.dof - (3 if orientation is None else 6)


def _order(robot, qs: np.ndarray, ref, weights) -> np.ndarray:
    """Indices of qs (k, n) by weighted Euclidean joint distance to ref (n,) (continuous joints wrapped)."""
    d = np.asarray(qs, dtype=float) - ref
    cont = np.asarray(robot.continuous, dtype=bool)
    d = np.where(cont, (d + np.pi) % (2 * np.pi) - np.pi, d)
    return np.argsort(np.sqrt(((weights * d) ** 2).sum(axis=1)), kind="stable")


def solutions(ik, position: np.ndarray, rotation: np.ndarray | None, x0=None, seed=None,
              max_solutions: int | None = None, distinct_tol: float = 1e-3, attempts: int | None = None,
              patience: int | None = None, starts: int | None = None, joint_weights=None, copies: bool = False,
              collision_free_only: bool = False, free_joint: int | None = None, samples: int = 64) -> Solutions:
    """beekin.IK.solve_all: every distinct branch of the validated target position (3,) [m], rotation
    (3, 3) or None, with the IK's robot, solver and options (see beekin.solve_all)."""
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
                return _polished(ik, found, position, rotation, x0, seed, max_solutions, distinct_tol, starts)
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
    spread = attempts is None and patience is None  # the solver may spread its own starts
    attempts = 100 if attempts is None else int(attempts)
    patience = 30 if patience is None else int(patience)
    starts = SPREAD_STARTS if starts is None else int(starts)
    return _searched(ik.solver, problem, ref, weights, seed, max_solutions, distinct_tol, spread, attempts, patience,
                     starts, copies, collision_free_only)


def _listed(ik, found, max_solutions) -> Solutions:
    """The Solutions of Solver.branch_rows' (rows, k, elapsed [s]): every branch from one call."""
    rows, k, elapsed = found
    robot = ik.robot
    warning = None
    if max_solutions is not None and k > max_solutions:
        warning = f"max_solutions={max_solutions} reached: {k - max_solutions} more branches not listed"
        k = max_solutions
    kept = results_of_rows(rows, k, elapsed, robot.name, ik.options["tol"], ik.options["rot_tol"], robot.joint_names)
    return Solutions(kept, None, range(k), warning is None, warning, robot)


def _polished(ik, found, position, rotation, x0, seed, max_solutions, distinct_tol, starts) -> Solutions:
    """The Solutions of Solver.nominal_rows' (rows, k, elapsed [s], stats): every polished branch
    of the nominal closed form; where a nominal branch did not converge on the true chain, two
    converged onto one root, the pose is near a singularity of the nominal chain (where one nominal
    branch can stand for several true roots), or none was found, the spread search (the IK's
    solver's, else the hybrid's) runs too and adds the branches it finds more than distinct_tol
    from those listed (route and warning say so)."""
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
        instance = ik.solver if ik.solver.spreads_starts else get_solver("hybrid")()
        instance.warm_up(problem)
        distinct_tol = _validate.as_positive(distinct_tol, "distinct_tol [rad or m]", error=InvalidParameterError)
        (_, extra), spread_warning, _ = _spread_search(instance, problem, SPREAD_STARTS if starts is None else int(starts),
                                                       _seeding.root_entropy(seed), distinct_tol, None,
                                                       FILL_FIRST if polish.singular else SPREAD_FIRST)
        new = [r for r in extra if all(branch_distance(robot, r.q, p.q) > distinct_tol for p in kept)]
        for r in new:
            r.params["route"] = FILLED_ROUTE
        kept = kept + new
        if spread_warning:
            warning = spread_warning if warning is None else f"{warning}; {spread_warning}"
        if new and x0 is not None:
            ref = ik.start(x0)
            kept = [kept[i] for i in _order(robot, np.array([r.q for r in kept]), ref, np.ones(robot.dof))]
        if not kept:  # nothing reached: the solver's own (failed) answer
            failed = ik.solver.solve_seeded(problem, int(_seeding.kernel_seeds(_seeding.root_entropy(seed), 1)[0]))
            failed.params["route"] = route
            return Solutions([failed], None, [0], warning=warning, robot=robot, route=route,
                             unconverged=polish.unconverged)
    if max_solutions is not None and len(kept) > max_solutions:
        more = f"max_solutions={max_solutions} reached: {len(kept) - max_solutions} more branches not listed"
        warning = more if warning is None else f"{warning}; {more}"
        kept = kept[:max_solutions]
    return Solutions(kept, None, range(len(kept)), False, warning, robot, route=route,
                     unconverged=polish.unconverged)


def _searched(instance, problem, ref, weights, seed, max_solutions, distinct_tol, spread, attempts, patience, starts,
              copies, collision_free_only) -> Solutions:
    """solve_all's searches: the solver's branch list, the spread LM search, or repeated solves from
    random starts; then the shared finish (collision filter, order, redundancy note, 2 pi copies)."""
    robot = problem.robot
    root = _seeding.root_entropy(seed)  # drawn once: attempt i's seed does not depend on how many ran
    warning = None
    starts_run = None

    if instance.lists_branches:
        instance.warm_up(problem)
        start = time.perf_counter()
        qs = instance.branch_solutions(problem)
        elapsed = time.perf_counter() - start
        if len(qs) == 0:  # nothing within reach: the solver's own (failed) answer
            return Solutions([instance.solve_seeded(problem, int(_seeding.kernel_seeds(root, 1)[0]))], None, [0], complete=True,
                             robot=robot)
        if ref is not None:
            qs = nearest_copies(robot, qs, ref)
            qs = qs[_order(robot, qs, ref, weights)]
        if max_solutions is not None and len(qs) > max_solutions:
            warning = f"max_solutions={max_solutions} reached: {len(qs) - max_solutions} more branches not listed"
            qs = qs[:max_solutions]
        kept = [_checked(problem, r) for r in instance.branch_results(problem, qs, elapsed)]
        complete = warning is None and instance.lists_every_branch(problem)
    elif (spread and instance.spreads_starts and problem.record.collision is None
          and problem.record.secondary is None and _redundancy(robot, problem.orientation) == 0):
        (ends, kept), warning, starts_run = _spread_search(instance, problem, starts, root, distinct_tol,
                                                           max_solutions)
        if not kept:  # nothing reached: the solver's own (failed) answer
            return Solutions([instance.solve_seeded(problem, int(_seeding.kernel_seeds(root, 1)[0]))], None, [0],
                             warning=warning, robot=robot, starts=starts_run)
        complete = False
        kept = _ordered(robot, problem, kept, ref, weights)
    else:
        # Each attempt starts from a uniform random configuration (x0): a single solve starts near
        # the middle of the limits first (fastest on average), which would bias the search here.
        seeds = _seeding.kernel_seeds(root, attempts)
        span = problem.upper - problem.lower
        kept: list[IKResult] = []
        best_fail: IKResult | None = None
        misses = 0
        ran = 0
        stop = None
        # With collision checks each attempt also solves the target without them from the same start
        # (the branch the obstacles steer away from), labelled with its clearance: every branch is listed.
        plain = dataclasses.replace(problem, scene=None, self_collision=False) if problem.checks_collisions else None
        for i in range(attempts):
            start_q = problem.lower + np.random.default_rng(int(seeds[i])).random(robot.dof) * span
            answers = [instance.solve_seeded(problem, int(seeds[i]), x0=start_q)]
            if plain is not None:
                answers.append(_checked(problem, instance.solve_seeded(plain, int(seeds[i]), x0=start_q)))
            ran += 1
            found = False
            for result in answers:
                if not _reached(problem, result):  # (a branch in collision still reaches the target: listed)
                    if best_fail is None or result.fun < best_fail.fun:
                        best_fail = result
                elif all(branch_distance(robot, result.q, k.q) > distinct_tol for k in kept):
                    kept.append(result)
                    found = True
            misses = 0 if found else misses + 1
            if max_solutions is not None and len(kept) >= max_solutions:
                stop = f"max_solutions={max_solutions} reached: there may be more branches"
                break
            if misses >= patience:
                break
        else:
            if ran == attempts:
                stop = f"attempts={attempts} reached while still finding new branches: there may be more"
        warning = stop
        complete = False
        if not kept:
            return Solutions([best_fail] if best_fail is not None else [], None, [0] if best_fail else [], warning=warning,
                             robot=robot)
        kept = _ordered(robot, problem, kept, ref, weights)
    if problem.checks_collisions:
        free = [r for r in kept if r.collision_free]
        kept = free if collision_free_only else free + [r for r in kept if not r.collision_free]
        if not kept:
            return Solutions([], None, [], complete=complete, warning=warning, robot=robot)
    extra = _redundancy(robot, problem.orientation)
    if extra > 0:
        family = (f"{robot.name} has {robot.dof} joints for a {robot.dof - extra}-D target: its solutions form a "
                  f"continuous {extra}-parameter self-motion family; these {len(kept)} are samples of it, not a finite list")
        warning = family if warning is None else f"{family}; {warning}"
    if not copies:
        return Solutions(kept, None, range(len(kept)), complete=complete, warning=warning, robot=robot,
                         starts=starts_run)
    all_copies = [turn_copies(robot, r.q) for r in kept]
    out, branch, out_copies = [], [], []
    for b, (r, cs) in enumerate(zip(kept, all_copies)):
        out.append(r)
        branch.append(b)
        out_copies.append(cs)
        for c in cs[1:]:
            out.append(_with_q(r, c))
            branch.append(b)
            out_copies.append(cs)
    return Solutions(out, out_copies, branch, complete=complete, warning=warning, starts=starts_run)


_NO_HISTORY = np.zeros(1)
MAX_SWEEP_SAMPLES = 20_000  # samples of a free-joint sweep at most (each solves a 6-joint chain; 10^5 took 73 s)
SPREAD_FIRST = 192  # LM starts the spread search runs at least (see _spread_search)
SPREAD_STARTS = 2048  # ... and at most (benchmarks/solve_all_coverage.py measures the coverage)
FILL_FIRST = 4 * SPREAD_FIRST  # ... and where it fills in the nominal closed form's branches at a degenerate pose
SPREAD_SUCCESSES = 16  # ... going on while fewer descents than this succeeded (unless none did after 4 x SPREAD_FIRST)


def _ordered(robot, problem, kept: list, ref, weights) -> list:
    """Searched branches: each moved to its copy nearest ref (when given) and ordered by weighted
    joint distance to ref, or to the middle of the limits."""
    if ref is not None:
        moved = nearest_copies(robot, np.array([r.q for r in kept]), ref)
        kept = [r if np.array_equal(r.q, m) else _with_q(r, m) for r, m in zip(kept, moved)]
        return [kept[i] for i in _order(robot, np.array([r.q for r in kept]), ref, weights)]
    mid = 0.5 * (problem.lower + problem.upper)
    return [kept[i] for i in _order(robot, np.array([r.q for r in kept]), mid, weights)]


@functools.lru_cache(maxsize=8)
def _sobol(n: int, count: int) -> np.ndarray:
    """The first `count` points (count, n) of the n-dimensional Sobol sequence in [0, 1) (read-only):
    drawn once (scipy's generator, a well-kept implementation), shifted per call."""
    from scipy.stats import qmc

    points = qmc.Sobol(n, scramble=False).random(count)
    points.setflags(write=False)
    return points


def _opened_joints(robot) -> np.ndarray:
    """(n,) bool: the revolute joints a spread descent may move through their limits: continuous, or
    with limits spanning at least a turn (2 pi), a mimic joint's leader only where every joint it
    drives is revolute with an integer multiplier (a turn of the leader is then the same pose).
    Wrapped back by whole turns, a value stays inside such a joint's limits."""
    return _spread_joints(robot)[0]


_SPREAD_JOINTS = weakref.WeakKeyDictionary()


def _spread_joints(robot) -> tuple[np.ndarray, np.ndarray]:
    """(opened, same), each (n,) bool and read-only, derived once per robot: the joints a spread
    descent moves through their limits (_opened_joints), and those whose differences are wrapped
    when telling branches apart (continuous, spanning more than a turn, or opened)."""
    found = _SPREAD_JOINTS.get(robot)
    if found is None:
        span = np.asarray(robot.upper, dtype=float) - np.asarray(robot.lower, dtype=float)
        cont = np.asarray(robot.continuous, dtype=bool)
        opened = (np.asarray(robot.dof_types) == REVOLUTE) & (cont | (span >= 2 * np.pi))
        if robot.coupling is not None:
            c = robot.coupling
            whole = (np.asarray(robot.joint_types) == REVOLUTE) & (np.round(c.multiplier) == c.multiplier)
            for i in np.flatnonzero(~whole):
                opened[c.source[i]] = False
        same = cont | turn_joints(robot) | opened
        opened.setflags(write=False)
        same.setflags(write=False)
        found = _SPREAD_JOINTS[robot] = (opened, same)
    return found


def _spread_search(instance, problem, starts: int, root, distinct_tol: float, max_solutions, first: int = SPREAD_FIRST):
    """Every branch a local search reaches from up to `starts` configurations spread over the limits:
    the Sobol sequence under a random shift drawn from `root` (a Cranley-Patterson rotation: the same
    seed gives the same list). instance.spread_search runs LM descents from them in order in one
    compiled call, joints spanning a turn descended through their limits (_opened_joints), keeping
    each success more than distinct_tol apart by branch (continuous joints and joints spanning more
    than a turn wrapped) from those kept; it runs at least `first` starts and stops as
    _kernels.multistart.spread_branches says (SPREAD_SUCCESSES successes at least), or at `starts`.
    Returns ((ends (k, n), results), warning, starts run): a warning when max_solutions cut the list,
    or when `starts` were run before the stopping rule was met (more may exist)."""
    robot = problem.robot
    n = robot.dof
    unit = _sobol(n, 1 << (starts - 1).bit_length())[:starts]
    shift = np.random.default_rng(root).random(n)
    opened, same = _spread_joints(robot)
    start = time.perf_counter()
    ends, ran, total, late = instance.spread_search(problem, unit, shift, min(starts, first), opened, same,
                                                    float(distinct_tol), SPREAD_SUCCESSES)
    elapsed = time.perf_counter() - start
    warning = None
    if late:
        warning = (f"starts={starts} reached while still finding new branches (or branches reached only once): "
                   "there may be more")
    if max_solutions is not None and len(ends) > max_solutions:
        warning = f"max_solutions={max_solutions} reached: there may be more branches"
        ends = ends[:max_solutions]
    per = elapsed / max(len(ends), 1)
    results = []
    for q in ends:
        f = problem.cost(q)
        results.append(instance.make_result(problem, q, f, total, 1, np.array([f]), ENDED_BUDGET, per))
    return (ends, results), warning, ran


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


def _reached(problem, result: IKResult) -> bool:
    """The answer meets the pose tolerances (collision-free or not)."""
    return bool(problem.is_success(result.position_error, result.orientation_error))


def _checked(problem, result: IKResult) -> IKResult:
    """result with its collision fields filled (a solver that lists branches without checking them)
    and success needing collision_free, when `problem` checks collisions; else result itself."""
    if not problem.checks_collisions or result.collision_free is not None:
        return result
    clearance, closest = problem.clearance(result.q)
    free = bool(clearance >= problem.record.collision.margin)
    fields = {"min_clearance": clearance, "collision_free": free, "closest_pair": closest}
    if result.success and not free:
        fields.update(success=False, status=Status.MAX_ITERATIONS, message=f"target reached but in collision: clearance {clearance:.3g} m between "
                                             f"{closest[0]} and {closest[1]} (margin "
                                             f"{problem.record.collision.margin:g} m)")
    return dataclasses.replace(result, **fields)


def _with_q(result: IKResult, q: np.ndarray) -> IKResult:
    """result with its joint vector replaced by a 2 pi copy q (n,) of it (same pose, same errors)."""
    return dataclasses.replace(result, q=np.array(q, dtype=float))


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
