"""The searches behind beekin.solve_all: how a solver lists the branches of one target.

Each solver owns its strategy (Solver.find_branches): the closed form lists every branch in one
call (Analytic), the hybrid runs LM descents from starts spread over the limits (Hybrid, on a
6-D target without collision checks or secondary goals), any other solver is run again and again
from random starts (the default). Each returns what it found (Found); beekin.multi then applies
the shared finish (collision filter, redundancy note, 2 pi copies). This module holds the
strategies' settings (BranchSearch), their result (Found), the two general strategies and what
they share (ordering by distance to a reference, telling branches apart).
"""

from __future__ import annotations

import dataclasses
import functools
import time
import weakref
from dataclasses import dataclass

import numpy as np

from .. import _seeding
from .._kernels.record import ENDED_BUDGET
from ..kinematics.decompose import branch_distance, nearest_copies, turn_joints
from ..result import IKResult, Status
from ..robot.model import REVOLUTE

SPREAD_FIRST = 192  # LM starts the spread search runs at least (see spread)
FILL_FIRST = 4 * SPREAD_FIRST  # ... and where it fills in a nominal closed form's branches at a degenerate pose
SPREAD_STARTS = 2048  # ... and at most (benchmarks/solve_all_coverage.py measures the coverage)
SPREAD_SUCCESSES = 16  # ... going on while fewer descents than this succeeded (unless none did after 4 x SPREAD_FIRST)


@dataclass(frozen=True)
class BranchSearch:
    """solve_all's settings for one target's search, validated.

    ref: (n,) [rad or m] or None: branches are moved to their 2 pi copy nearest it and ordered by
        distance to it; weights: (n,) >= 0, the joint weights of that distance;
    root: the seed's root entropy (beekin._seeding; attempt i's seed does not depend on how many ran);
    max_solutions: at most this many branches (None: no cap); distinct_tol [rad or m]: branches
        closer than this (max-norm, by branch) are one;
    spread: True when neither attempts nor patience was given (a solver may spread its own starts);
    attempts, patience: repeated solves' budget (stop after `patience` attempts without a new branch);
    starts: the spread search's largest number of descents; first: its smallest (SPREAD_FIRST, or
        FILL_FIRST where it fills in a near-decomposable arm's polished branches at a degenerate pose).
    """

    ref: np.ndarray | None
    weights: np.ndarray
    root: int
    max_solutions: int | None
    distinct_tol: float
    spread: bool
    attempts: int
    patience: int
    starts: int
    first: int = SPREAD_FIRST


@dataclass
class Found:
    """What a strategy found: results, the reached branches (IKResults) in the order listed;
    failed: with none reached, the best failed answer (or None); warning: None or a sentence (a
    cap or budget reached); complete: the list is every solution (a closed form); starts: LM
    descents the spread search ran (None for other strategies)."""

    results: list
    failed: IKResult | None = None
    warning: str | None = None
    complete: bool = False
    starts: int | None = None


def cap_warning(max_solutions, found: int, what: str = "more branches not listed") -> str | None:
    """The sentence for a list of `found` branches cut to max_solutions, or None when not cut."""
    if max_solutions is None or found <= max_solutions:
        return None
    return f"max_solutions={max_solutions} reached: {found - max_solutions} {what}"


def order(robot, qs: np.ndarray, ref, weights) -> np.ndarray:
    """Indices of qs (k, n) by weighted Euclidean joint distance to ref (n,) (continuous joints wrapped)."""
    d = np.asarray(qs, dtype=float) - ref
    cont = np.asarray(robot.continuous, dtype=bool)
    d = np.where(cont, (d + np.pi) % (2 * np.pi) - np.pi, d)
    return np.argsort(np.sqrt(((weights * d) ** 2).sum(axis=1)), kind="stable")


def ordered(robot, problem, kept: list, ref, weights) -> list:
    """Searched branches: each moved to its copy nearest ref (when given) and ordered by weighted
    joint distance to ref, or to the middle of the limits."""
    if ref is not None:
        moved = nearest_copies(robot, np.array([r.q for r in kept]), ref)
        kept = [r if np.array_equal(r.q, m) else with_q(r, m) for r, m in zip(kept, moved)]
        return [kept[i] for i in order(robot, np.array([r.q for r in kept]), ref, weights)]
    mid = 0.5 * (problem.lower + problem.upper)
    return [kept[i] for i in order(robot, np.array([r.q for r in kept]), mid, weights)]


def with_q(result: IKResult, q: np.ndarray) -> IKResult:
    """result with its joint vector replaced by a 2 pi copy q (n,) of it (same pose, same errors)."""
    return dataclasses.replace(result, q=np.array(q, dtype=float))


def reached(problem, result: IKResult) -> bool:
    """The answer meets the pose tolerances (collision-free or not)."""
    return bool(problem.is_success(result.position_error, result.orientation_error))


def checked(problem, result: IKResult) -> IKResult:
    """result with its collision fields filled (a solver that lists branches without checking them)
    and success needing collision_free, when `problem` checks collisions; else result itself."""
    if not problem.checks_collisions or result.collision_free is not None:
        return result
    clearance, closest = problem.clearance(result.q)
    margin = problem.record.collision.margin
    free = bool(clearance >= margin)
    fields = {"min_clearance": clearance, "collision_free": free, "closest_pair": closest}
    if result.success and not free:
        fields.update(success=False, status=Status.MAX_ITERATIONS,
                      message=f"target reached but in collision: clearance {clearance:.3g} m between "
                              f"{closest[0]} and {closest[1]} (margin {margin:g} m)")
    return dataclasses.replace(result, **fields)


def first_answer(instance, problem, search: BranchSearch) -> IKResult:
    """The solver's own answer (seeded from the search's root), reported when nothing was reached."""
    return instance.solve_seeded(problem, int(_seeding.kernel_seeds(search.root, 1)[0]))


def repeated_solves(instance, problem, search: BranchSearch) -> Found:
    """Any solver's strategy: solve from uniform random starts (a single solve starts near the
    middle of the limits first, fastest on average, which would bias the search here), keeping each
    answer that reaches the target and is more than distinct_tol from every branch kept, until
    `patience` attempts found nothing new, `attempts` ran or max_solutions were found. With
    collision checks each attempt also solves the target without them from the same start (the
    branch the obstacles steer away from), labelled with its clearance: every branch is listed."""
    robot = problem.robot
    seeds = _seeding.kernel_seeds(search.root, search.attempts)
    span = problem.upper - problem.lower
    kept: list[IKResult] = []
    best_fail: IKResult | None = None
    misses = ran = 0
    warning = None
    plain = dataclasses.replace(problem, scene=None, self_collision=False) if problem.checks_collisions else None
    for i in range(search.attempts):
        start_q = problem.lower + np.random.default_rng(int(seeds[i])).random(robot.dof) * span
        answers = [instance.solve_seeded(problem, int(seeds[i]), x0=start_q)]
        if plain is not None:
            answers.append(checked(problem, instance.solve_seeded(plain, int(seeds[i]), x0=start_q)))
        ran += 1
        new = False
        for result in answers:
            if not reached(problem, result):  # (a branch in collision still reaches the target: listed)
                if best_fail is None or result.fun < best_fail.fun:
                    best_fail = result
            elif all(branch_distance(robot, result.q, k.q) > search.distinct_tol for k in kept):
                kept.append(result)
                new = True
        misses = 0 if new else misses + 1
        if search.max_solutions is not None and len(kept) >= search.max_solutions:
            warning = f"max_solutions={search.max_solutions} reached: there may be more branches"
            break
        if misses >= search.patience:
            break
    else:
        if ran == search.attempts:
            warning = f"attempts={search.attempts} reached while still finding new branches: there may be more"
    if not kept:
        return Found([], best_fail, warning)
    return Found(ordered(robot, problem, kept, search.ref, search.weights), None, warning)


def spreads(problem, search: BranchSearch) -> bool:
    """Whether the spread search applies: no budget given, a target of the arm's own dimension
    (6-D for a 6-joint arm, 3-D for a 3-joint one), no collision checks or secondary goals."""
    extra = problem.robot.dof - (3 if problem.orientation is None else 6)
    return search.spread and problem.record.collision is None and problem.record.secondary is None and extra == 0


@functools.lru_cache(maxsize=8)
def _sobol(n: int, count: int) -> np.ndarray:
    """The first `count` points (count, n) of the n-dimensional Sobol sequence in [0, 1) (read-only):
    drawn once (scipy's generator, a well-kept implementation), shifted per call."""
    from scipy.stats import qmc

    points = qmc.Sobol(n, scramble=False).random(count)
    points.setflags(write=False)
    return points


_SPREAD_JOINTS = weakref.WeakKeyDictionary()


def spread_joints(robot) -> tuple[np.ndarray, np.ndarray]:
    """(opened, same), each (n,) bool and read-only, derived once per robot. opened: the revolute
    joints a spread descent may move through their limits: continuous, or with limits spanning at
    least a turn (2 pi), a mimic joint's leader only where every joint it drives is revolute with
    an integer multiplier (a turn of the leader is then the same pose); wrapped back by whole turns,
    a value stays inside such a joint's limits. same: the joints whose differences are wrapped when
    telling branches apart (continuous, spanning more than a turn, or opened)."""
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


def spread(instance, problem, search: BranchSearch) -> Found:
    """The hybrid's strategy: every branch a local search reaches from up to `starts` configurations
    spread over the limits: the Sobol sequence under a random shift drawn from the root (a
    Cranley-Patterson rotation: the same seed gives the same list). instance.spread_search runs LM
    descents from them in order in one compiled call, joints spanning a turn descended through their
    limits (spread_joints), keeping each success more than distinct_tol apart by branch from those
    kept; it runs at least search.first starts and stops as _kernels.multistart.spread_branches says
    (SPREAD_SUCCESSES successes at least), or at `starts`. Warns when max_solutions cut the list, or
    when `starts` were run before the stopping rule was met (more may exist)."""
    robot = problem.robot
    n = robot.dof
    starts = search.starts
    unit = _sobol(n, 1 << (starts - 1).bit_length())[:starts]
    shift = np.random.default_rng(search.root).random(n)
    opened, same = spread_joints(robot)
    start = time.perf_counter()
    ends, ran, total, late = instance.spread_search(problem, unit, shift, min(starts, search.first), opened, same,
                                                    float(search.distinct_tol), SPREAD_SUCCESSES)
    elapsed = time.perf_counter() - start
    warning = None
    if late:
        warning = (f"starts={starts} reached while still finding new branches (or branches reached only once): "
                   "there may be more")
    if search.max_solutions is not None and len(ends) > search.max_solutions:
        warning = f"max_solutions={search.max_solutions} reached: there may be more branches"
        ends = ends[:search.max_solutions]
    if len(ends) == 0:
        return Found([], first_answer(instance, problem, search), warning, starts=ran)
    per = elapsed / len(ends)
    results = []
    for q in ends:
        f = problem.cost(q)
        results.append(instance.make_result(problem, q, f, total, 1, np.array([f]), ENDED_BUDGET, per))
    return Found(ordered(robot, problem, results, search.ref, search.weights), None, warning, starts=ran)
