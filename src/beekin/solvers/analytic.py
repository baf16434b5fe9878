"""Closed-form IK of 6R arms by subproblem decomposition (Paden-Kahan subproblems as generalised by
Elias & Wen, "IK-Geo"): every solution of a full pose, within the joint limits, FK-checked, in
microseconds, for arms whose geometry has a known decomposition (beekin.kinematics.decompose:
a spherical wrist with axes 2 and 3 parallel, as the PUMA 560, KUKA KR and ABB IRB, or with axes 1
and 2 intersecting; three parallel axes 2, 3, 4 with axes 5 and 6 intersecting, as the UR family).
The family is detected from the robot's chain, whatever file it came from.

Up to 8 geometric branches. A branch's angles are mapped into the limits by adding multiples of
2 pi (the representative nearest the middle of the range); ``all_turns=True`` lists every in-limit
representative as well (e.g. joint 6 of the paper's PUMA spans 532 degrees, the UR's joints 720).
"""

from __future__ import annotations

import weakref
from time import perf_counter
from dataclasses import dataclass

import numpy as np

from .._kernels.analytic import MAX_BRANCHES, nearest_branch, settle_branches
from .._kernels.analytic_geo import MAX_SEARCH_BRANCHES, search_ik_kernel
from .._kernels.families import SEARCH_FAMILIES
from .._kernels.analytic_batch import (COL_FUN, COL_POS, COL_ROT, N, ROW_WIDTH, family_branches,
                                       gather_branches, pack_geometry, solve_many, solve_pose)
from .._kernels.record import ENDED_BUDGET
from .._validate import MAX_POSITION
from .._seeding import check_seed, kernel_seed
from ..exceptions import InvalidInputError
from ..kinematics.decompose import (NEAR_ANGLE_TOL, NEAR_LENGTH_TOL, decompose, invert_pose, nearest_copies,
                                    turn_copies, turn_joints)
from ..problem import robot_data
from ..result import REACHED, IKResult, Status, results_of_shared_rows
from ..robot.library import load_robot
from .base import Solver, get_solver, register
from .branches import Found, cap_warning, checked, first_answer, order
from .nominal import ROUTE as NOMINAL_ROUTE
from .nominal import fills_in, nominal_chain, nominal_geometry, polished_solutions, solve_many_rows, solve_rows
from .parameters import SolverParams, param

_REACHED = REACHED
_MISSES = "closed-form branch misses the tolerance"  # (the start of a missed branch's message)
_CONVERGED, _MISSED = Status.CONVERGED, Status.MAX_ITERATIONS
CHECK_TOL = 1e-10  # [m and -] largest entry-wise FK residual of a returned solution


def branch_solutions(robot, T) -> np.ndarray:
    """Every closed-form branch (k, 6) [rad] of the world tool pose T (4, 4) [m]: one kernel call.

    Each row is within the joint limits (the 2 pi representative nearest the middle) and reproduces
    T by forward kinematics to CHECK_TOL; k <= 8 (<= 16 for the 1-D search family), 0 when T is out of
    reach or every branch leaves the limits. Raises RobotModelError naming what the geometry lacks
    when it has no decomposition.
    """
    args = _KERNEL_ARGS.get(robot)
    if args is None:
        data = robot_data(robot)
        chain = data.chain
        args = _KERNEL_ARGS[robot] = kernel_args(decompose(robot), data.lower, data.upper, chain.pre, chain.tip,
                                                 chain.joint_types)
    return solve_with(args, T)


def kernel_args(d, lower, upper, pre, tip, joint_types) -> tuple:
    """The closed-form kernel's robot arguments for the Decomposition d of a 6R chain with limits
    lower, upper (6,) and packed chain pre (6, 4, 4), tip (4, 4), joint_types (6,) (its own, read
    from the base: a decomposition found backwards brings its reversed chain)."""
    if d.reversed:  # solved backwards: the inverse pose, joints in reverse order
        return (d.family, d.H, d.P, d.signs, d.rt0, np.ascontiguousarray(lower[::-1]),
                np.ascontiguousarray(upper[::-1]), d.pre, d.tip, np.ascontiguousarray(joint_types[::-1]), True)
    return d.family, d.H, d.P, d.signs, d.rt0, lower, upper, pre, tip, joint_types, False


def solve_with(args: tuple, T) -> np.ndarray:
    """Every closed-form branch (k, 6) [rad] of the pose T (4, 4) [m] for the kernel arguments args
    (kernel_args): one kernel call (analytic_batch.family_branches, or the 1-D search)."""
    family, H, P, signs, rt0, lower, upper, pre, tip, joint_types, backwards = args
    target = invert_pose(T) if backwards else T
    if family in SEARCH_FAMILIES:  # a 1-D search: up to 16 solutions
        out = np.empty((MAX_SEARCH_BRANCHES, 6))
        k = search_ik_kernel(family, H, P, signs, rt0, target, lower, upper, pre, tip, joint_types, CHECK_TOL, out)
    else:
        out = np.empty((MAX_BRANCHES, 6))
        k = family_branches(family, H, P, signs, rt0, target, lower, upper, pre, tip, joint_types, CHECK_TOL, out)
    return np.ascontiguousarray(out[:k, ::-1]) if backwards else out[:k]


def has_flat_closed_form(robot) -> bool:
    """True when the robot's closed form runs in the one-call entry kernels (analytic_batch: a
    family of family_branches, read from the base); False for a chain solved backwards or by the
    1-D search, which take branch_solutions. Raises RobotModelError without a decomposition."""
    d = decompose(robot)
    return not d.reversed and d.family not in SEARCH_FAMILIES


# robot -> the kernel's robot arguments (decomposition and packed chain), derived once
_KERNEL_ARGS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def closed_form_solutions(robot, T, *, all_turns: bool = False) -> np.ndarray:
    """Every IK solution (k, 6) [rad] of the world tool pose T (4, 4) [m] (see branch_solutions);
    with ``all_turns`` every in-limit 2 pi copy of each branch follows it."""
    robot = load_robot(robot)
    T = np.ascontiguousarray(T, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InvalidInputError(f"T must be a finite 4x4 homogeneous transform; got shape {T.shape}")
    sols = branch_solutions(robot, T)
    if all_turns and len(sols):
        return np.vstack([turn_copies(robot, q) for q in sols])
    return sols.copy()


puma_solutions = closed_form_solutions  # the PUMA 560 is one family of the decomposition


# robot -> {(tool point, weights, centre): geom}: the entry kernels' flat geometry, built once per template
_GEOMETRY: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def closed_form_geometry(problem) -> np.ndarray:
    """The flat geometry vector (_kernels.analytic_batch.GEOM_SIZE,) of `problem`'s robot, tool
    point, objective weights and posture centre (its target is not part of it), built once per
    distinct set. Raises RobotModelError when the robot has no decomposition, InvalidInputError when
    its closed form is not one the entry kernels take (has_flat_closed_form)."""
    robot = problem.robot
    rec = problem.record
    sec = rec.secondary
    w_posture, w_margin = (0.0, 0.0) if sec is None else (float(sec.posture_weight), float(sec.limit_margin_weight))
    key = (rec.point_tool.tobytes(), float(rec.orientation_weight), w_posture, w_margin, rec.centre.tobytes())
    per_robot = _GEOMETRY.get(robot)
    if per_robot is None:
        per_robot = _GEOMETRY[robot] = {}
    geom = per_robot.get(key)
    if geom is None:
        if not has_flat_closed_form(robot):
            raise InvalidInputError(f"{robot.name}: its closed form is not one of the one-call kernels' families")
        d = decompose(robot)
        geom = pack_geometry(d.family, d.H, d.P, d.signs, d.rt0, rec.lower, rec.upper, rec.continuous,
                             turn_joints(robot), rec.centre, rec.point_tool, rec.tip, rec.pre, float(rec.orientation_weight),
                             w_posture, w_margin, CHECK_TOL, MAX_POSITION)
        geom.setflags(write=False)
        if len(per_robot) >= 64:
            per_robot.clear()
        per_robot[key] = geom
    return geom


_EMPTY = np.empty(0)
EMPTY_REF = _EMPTY  # no reference posture (the entry kernels' ref of length 0)
ROWS_SHAPE = (MAX_BRANCHES, ROW_WIDTH)  # the entry kernel's output table for one pose


def results_of_rows(rows: np.ndarray, k: int, elapsed: float, robot_name: str, tol: float,
                    rot_tol: float, joint_names: tuple = (), params: dict | None = None) -> list[IKResult]:
    """IKResults of solve_all from the first k >= 1 of the entry kernel's rows (ROWS_SHAPE) (mode 1):
    one per branch, the elapsed time [s] shared out (results_of_shared_rows: the fields every branch
    shares derived on first read); nothing re-solved or re-checked (rows is kept: each q is a view
    of its row, and the caller hands over rows no one else writes). params: what each result's
    params lists (default the analytic solver's defaults)."""
    shared = (elapsed / k, robot_name, tol, rot_tol, joint_names, _DEFAULT_PARAMS if params is None else params,
              "analytic", 1, 1, _MISSES)
    return results_of_shared_rows(shared, rows[:k, :N], rows[:k, COL_POS:COL_FUN + 1].tolist(), tol, rot_tol)


@dataclass(frozen=True)
class AnalyticParams(SolverParams):
    """The analytic solver's tolerances for a near-decomposable arm (beekin.solvers.nominal): an arm
    without an exact decomposition that is within near_length_tol and near_angle_tol of one is
    solved through its nominal chain, each branch polished on the true chain (both 0: refused)."""

    near_length_tol: float = param(NEAR_LENGTH_TOL, low=0.0, high=0.1,
                                   doc="lines closer than this [m] are made to meet in the nominal chain")
    near_angle_tol: float = param(NEAR_ANGLE_TOL, low=0.0, high=0.2,
                                  doc="axes closer to parallel than this [rad] are made parallel in the nominal chain")


_DEFAULT_PARAMS = AnalyticParams().to_dict()  # what every analytic result lists (the fast paths' too)
NOMINAL_PARAMS = {**_DEFAULT_PARAMS, "route": NOMINAL_ROUTE}  # ... and one of a near-decomposable arm
FALLBACK_ROUTE = "nominal closed form found no branch; hybrid search"


@dataclass(frozen=True, eq=False)
class _NominalPrepared:
    """What Analytic.prepare keeps of a full-pose template on a near-decomposable arm: the problem,
    its nominal geometry (beekin.solvers.nominal.NominalGeometry) and _result_base."""

    problem: object
    geometry: object
    base: dict


@register
class Analytic(Solver):
    """Closed-form IK by subproblem decomposition: the solution nearest x0 (default the middle of the
    limits; with a scene or self-collision checks, the collision-free one nearest it);
    `branch_solutions` gives every branch in one kernel call (beekin.solve_all uses it)."""

    name = "analytic"
    Params = AnalyticParams

    def near_chain(self, robot):
        """The nominal chain of a near-decomposable robot within this solver's tolerances
        (beekin.solvers.nominal.nominal_chain), or None (an exact decomposition, or none near)."""
        p = self.params
        return nominal_chain(robot, p.near_length_tol, p.near_angle_tol)

    def _compile(self, problem):
        near = self.near_chain(problem.robot)
        if near is not None:
            if problem.orientation is not None:
                polished_solutions(problem.robot, np.eye(4), near)
                solve_rows(nominal_geometry(problem, near), problem.position, np.eye(3), _EMPTY, 0)
            return
        try:
            decompose(problem.robot)
        except Exception:
            return
        if problem.orientation is not None:
            branch_solutions(problem.robot, np.eye(4))
            if not has_flat_closed_form(problem.robot):
                return
            solve_pose(closed_form_geometry(problem), problem.position, np.eye(3), _EMPTY, 0,
                       np.empty((MAX_BRANCHES, ROW_WIDTH)))

    def prepare(self, problem):
        """For a full pose without collision checks on an arm the one-call kernels take: (problem,
        its flat geometry vector, _result_base); otherwise the problem itself (the general route)."""
        self.warm_up(problem)
        if problem.orientation is None or problem.record.collision is not None:
            return problem
        near = self.near_chain(problem.robot)
        if near is not None:  # a near-decomposable arm: its nominal closed form, polished
            return _NominalPrepared(problem, nominal_geometry(problem, near), self._result_base(problem))
        if not has_flat_closed_form(problem.robot):
            return problem
        return (problem, closed_form_geometry(problem), self._result_base(problem))

    def solve_target(self, prepared, position, rotation, x0, seed):
        check_seed(seed)  # (the closed form's answer does not depend on it)
        if type(prepared) is _NominalPrepared:
            return self._solve_nominal(prepared, position, rotation, x0, seed)
        if type(prepared) is not tuple:
            return super().solve_target(prepared, position, rotation, x0, seed)
        problem, geom, base = prepared
        rows = np.empty(ROWS_SHAPE)
        start = perf_counter()
        k = solve_pose(geom, position, rotation, _EMPTY if x0 is None else x0, 0, rows)
        elapsed = perf_counter() - start
        if k <= 0:  # out of reach or outside the limits: the general route reports the reference, unsolved
            return super().solve_target(problem, position, rotation, x0, seed)
        row = rows[0]
        pe, re, f = row[COL_POS:COL_FUN + 1].tolist()
        q, history = row[:N], row[COL_FUN:COL_FUN + 1]  # views of the call's own row (no one else writes it)
        if pe <= problem.tol and re <= problem.rot_tol:
            return self._converged(base, q, f, pe, re, k, 1, history, elapsed)
        return self.make_result(problem, q, f, k, 1, history, ENDED_BUDGET, elapsed, (q, pe, re), base)

    def _solve_nominal(self, prepared, position, rotation, x0, seed):
        """solve_target on a near-decomposable arm: the polished branch nearest x0 (or the middle);
        where there is none, the hybrid solver's answer (params["route"] says which)."""
        problem, base = prepared.problem, prepared.base
        start = perf_counter()
        rows, k, _ = solve_rows(prepared.geometry, position, rotation, _EMPTY if x0 is None else x0, 0)
        elapsed = perf_counter() - start
        if k <= 0:  # none within reach, convergence and the limits (a pose where the nominal chain has no
            # branch may still be reached by the true one): the hybrid search, from the same seed
            result = get_solver("hybrid")().solve_seeded(problem.aimed_at(position, rotation), kernel_seed(seed), x0)
            result.params["route"] = FALLBACK_ROUTE
            return result
        else:
            row = rows[0]
            pe, re, f = row[COL_POS:COL_FUN + 1].tolist()
            q, history = row[:N], row[COL_FUN:COL_FUN + 1]
            if pe <= problem.tol and re <= problem.rot_tol:
                result = self._converged(base, q, f, pe, re, k, 1, history, elapsed)
            else:
                result = self.make_result(problem, q, f, k, 1, history, ENDED_BUDGET, elapsed, (q, pe, re), base)
        result.params["route"] = NOMINAL_ROUTE  # (a dict of its own)
        return result

    def nominal_rows(self, prepared, position, rotation, x0):
        if type(prepared) is not _NominalPrepared:
            return None
        ref = _EMPTY if x0 is None else np.concatenate([x0, np.ones(6)])  # (reference, weights)
        start = perf_counter()
        rows, k, stats = solve_rows(prepared.geometry, position, rotation, ref, 1)
        elapsed = perf_counter() - start
        return rows, k, elapsed, stats

    def branch_rows(self, prepared, position, rotation, x0):
        if type(prepared) is not tuple:
            return None
        ref = _EMPTY if x0 is None else np.concatenate([x0, np.ones(6)])  # (reference, weights)
        rows = np.empty(ROWS_SHAPE)
        start = perf_counter()
        k = solve_pose(prepared[1], position, rotation, ref, 1, rows)
        elapsed = perf_counter() - start
        return None if k <= 0 else (rows, k, elapsed)

    def flange_pose(self, problem) -> np.ndarray:
        if problem.orientation is None:
            raise InvalidInputError("solver 'analytic' needs a full pose: give an orientation (3x3) with the position")
        T = np.eye(4)
        T[:3, :3] = problem.orientation
        T[:3, 3] = problem.position - problem.orientation @ problem.tool_point
        return T

    def find_branches(self, problem, search):
        """Every closed-form branch in one kernel call (branch_solutions), moved to the copies
        nearest search.ref and ordered by distance to it when given, cut to max_solutions, FK
        re-checked (branch_results) and labelled with their clearance when the problem checks
        collisions; complete unless cut, or solved by the 1-D search family (lists_every_branch)."""
        self.warm_up(problem)
        start = perf_counter()
        qs = self.branch_solutions(problem)
        elapsed = perf_counter() - start
        if len(qs) == 0:  # nothing within reach: the solver's own (failed) answer
            return Found([], first_answer(self, problem, search), complete=True)
        robot = problem.robot
        if search.ref is not None:
            qs = nearest_copies(robot, qs, search.ref)
            qs = qs[order(robot, qs, search.ref, search.weights)]
        warning = cap_warning(search.max_solutions, len(qs))
        if warning is not None:
            qs = qs[:search.max_solutions]
        kept = [checked(problem, r) for r in self.branch_results(problem, qs, elapsed)]
        return Found(kept, None, warning, warning is None and self.lists_every_branch(problem))

    def branch_solutions(self, problem) -> np.ndarray:
        """Every closed-form branch (k, 6) [rad] of `problem`'s pose within the limits, FK-checked
        (on a near-decomposable arm: its nominal closed form's branches, polished on the true chain)."""
        near = self.near_chain(problem.robot)
        if near is not None:
            return polished_solutions(problem.robot, self.flange_pose(problem), near)[0]
        return branch_solutions(problem.robot, self.flange_pose(problem))

    def branch_results(self, problem, qs: np.ndarray, elapsed: float) -> list[IKResult]:
        """IKResults of the branches qs (k, 6) [rad] of `problem` (from branch_solutions, taking
        `elapsed` [s] together): settled and FK re-checked in one compiled call, nothing re-solved."""
        k = len(qs)
        qs = np.ascontiguousarray(qs, dtype=np.float64)
        settled = np.empty_like(qs)
        pos = np.empty(k)
        rot = np.empty(k)
        fun = np.empty(k)
        settle_branches(qs, problem.record, settled, pos, rot, fun)
        params = self._params_dict
        full = problem.orientation is not None
        tol = problem.tol
        rot_tol = problem.rot_tol if full else None
        name = problem.robot.name
        per = elapsed / max(k, 1)
        out = []
        pos_l, rot_l, fun_l = pos.tolist(), rot.tolist(), fun.tolist()
        for i in range(k):
            pe = pos_l[i]
            re = rot_l[i] if full else None
            ok = pe <= tol and (re is None or re <= rot_tol)
            out.append(IKResult._from_fields({
                "q": settled[i], "fun": fun_l[i], "position_error": pe, "orientation_error": re, "success": ok,
                "status": Status.CONVERGED if ok else Status.MAX_ITERATIONS,
                "message": _REACHED if ok else
                ("closed-form branch misses the tolerance: position error "
                 f"{pe:.3g} m, orientation error {re if re is not None else 0.0:.3g} rad"),
                "nfev": 1, "nit": 1, "time_s": per, "solver": "analytic", "params": dict(params),
                "history": fun[i:i + 1], "robot": name, "tol": tol, "rot_tol": rot_tol,
                "joint_names": problem.robot.joint_names, "goals": None}))
        return out

    def lists_every_branch(self, problem) -> bool:
        """False for the 1-D search family (a tangential root on a boundary can be missed): its
        solve_all result is then not marked complete; nor is a near-decomposable arm's (its
        nominal closed form polished)."""
        if self.near_chain(problem.robot) is not None:
            return False
        return decompose(problem.robot).family not in SEARCH_FAMILIES

    def all_solutions(self, problem) -> list[np.ndarray]:
        """Every closed-form solution of `problem`'s pose, every in-limit 2 pi copy included."""
        return [c for q in self.branch_solutions(problem) for c in turn_copies(problem.robot, q)]

    def search(self, problem, seed, x0):
        self.flange_pose(problem)  # refuses a position-only problem
        if (problem.record.collision is not None or self.near_chain(problem.robot) is not None
                or not has_flat_closed_form(problem.robot)):
            return self._search_branches(problem, x0)
        geom = closed_form_geometry(problem)
        ref = _EMPTY if x0 is None else np.ascontiguousarray(x0, dtype=np.float64)
        rows = np.empty((MAX_BRANCHES, ROW_WIDTH))
        k = solve_pose(geom, problem.position, np.ascontiguousarray(problem.orientation), ref, 0, rows)
        if k <= 0:  # out of reach or outside the limits: report the reference, unsolved
            ref = 0.5 * (problem.lower + problem.upper) if x0 is None else ref
            q = np.clip(ref, problem.lower, problem.upper)
            return q, problem.cost(q), 0, 1, np.array([problem.cost(q)]), ENDED_BUDGET
        f = float(rows[0, COL_FUN])
        return rows[0, :6].copy(), f, k, 1, np.array([f]), ENDED_BUDGET

    def _search_branches(self, problem, x0):
        """search() through branch_solutions (a chain solved backwards or by the 1-D search, or a
        problem with collision checks: every branch's clearance then comes from one compiled call,
        and the answer is the collision-free branch nearest the reference, else the nearest branch,
        which Solver._result reports as reached in collision; a 2 pi copy of a joint moves no link
        off its branch's placement, so a branch's clearance holds for its every copy)."""
        sols = self.branch_solutions(problem)
        ref = 0.5 * (problem.lower + problem.upper) if x0 is None else np.asarray(x0, dtype=float)
        if len(sols) == 0:  # out of reach or outside the limits: report the reference, unsolved
            q = np.clip(ref, problem.lower, problem.upper)
            return q, problem.cost(q), 0, 1, np.array([problem.cost(q)]), ENDED_BUDGET
        found = len(sols)
        if problem.record.collision is not None:
            free = problem.min_clearances(sols) >= problem.record.collision.margin
            if free.any():
                sols = np.ascontiguousarray(sols[free])
        q = np.empty(problem.robot.dof)
        nearest_branch(sols, len(sols), np.ascontiguousarray(ref, dtype=np.float64), problem.lower, problem.upper,
                       turn_joints(problem.robot), q)
        f = problem.cost(q)
        return q, f, found, 1, np.array([f]), ENDED_BUDGET

    def batches(self, problem, x0):
        """Full poses without a start x0 or collision checks, for a closed form the entry kernels
        take (exact, or a near-decomposable arm's nominal one); the per-target route refuses a
        position-only target with the message, picks the branch nearest x0, and with collision
        checks the collision-free branch of each target."""
        if problem.orientation is None or x0 is not None or problem.record.collision is not None:
            return False
        return self.near_chain(problem.robot) is not None or has_flat_closed_form(problem.robot)

    def batch_search(self, problem, positions, rotations, seeds, x0=None):
        """Every target in one compiled prange call: the branch nearest the middle of the limits (as
        `solve` without x0), settled and FK-checked in the kernel (where `batches` says so). On a
        near-decomposable arm, the polished branch nearest it (_solve_nominal); a target without
        one gets the hybrid solver's answer from its seed seeds[i], as `solve` gives it."""
        near = self.near_chain(problem.robot)
        if near is not None:
            return self._nominal_batch_search(problem, near, positions, rotations, seeds)
        geom = closed_form_geometry(problem)
        m = len(positions)
        out = np.empty((m, 1, ROW_WIDTH))
        counts = np.empty(m, dtype=np.int64)
        solve_many(geom, np.ascontiguousarray(positions, dtype=np.float64),
                   np.ascontiguousarray(rotations, dtype=np.float64), out, counts, 0)
        rows = out[:, 0]
        pe = rows[:, COL_POS].copy()
        re = rows[:, COL_ROT].copy()
        success = (pe <= problem.tol) & (re <= problem.rot_tol)
        return rows[:, :6].copy(), pe, re, success, counts

    def _nominal_batch_search(self, problem, near, positions, rotations, seeds):
        """batch_search on a near-decomposable arm: (q (m, 6) [rad], position error (m,) [m],
        orientation error (m,) [rad], success (m,), nfev (m,) int: the polished branches found)."""
        buf, counts, _ = solve_many_rows(nominal_geometry(problem, near), positions, rotations, 0)
        rows = buf[:, 0]
        q = rows[:, :6].copy()
        pe = rows[:, COL_POS].copy()
        re = rows[:, COL_ROT].copy()
        counts = counts.copy()
        hybrid = None
        for i in np.flatnonzero(counts <= 0):  # none polished: the hybrid search, from the target's seed
            hybrid = get_solver("hybrid")() if hybrid is None else hybrid
            result = hybrid.solve_seeded(problem.aimed_at(positions[i], rotations[i]), int(seeds[i]), None)
            q[i], pe[i], re[i], counts[i] = result.q, result.position_error, result.orientation_error, result.nfev
        success = (pe <= problem.tol) & (re <= problem.rot_tol)
        return q, pe, re, success, counts

    def batches_branches(self, problem):
        """True for a full-pose template on an arm the one-call kernels take, exactly (a flat closed
        form) or through its nominal chain (a near-decomposable arm, without collision checks)."""
        if self.near_chain(problem.robot) is not None:
            return problem.orientation is not None and problem.record.collision is None
        return has_flat_closed_form(problem.robot)

    def all_batch(self, problem, positions, rotations, refill=None):
        """Every branch of every target in one compiled prange call (branch order, each nearest the
        middle of the limits). Returns (row (K,) int, branch (K,) int, q (K, 6) [rad], position error
        (K,) [m], orientation error (K,) [rad], objective (K,), copies (K,) int, found (K,) bool: False
        for the entries of a target without a reached branch; an exact closed form lists one row for
        it, the middle of the limits). On a near-decomposable arm the call is its nominal closed form,
        polished (_kernels.nominal.nominal_many), and a target whose rows are not solve_all's whole
        answer (nominal.fills_in: there the spread search fills in) is answered by refill, a callable
        taking those targets' indices (a list, ascending) and giving their beekin.Solutions in that
        order (solve_all's own; their entries are spliced in at each target's place); refill is
        required there."""
        near = self.near_chain(problem.robot)
        if near is not None:
            return self._nominal_all_batch(problem, near, positions, rotations, refill)
        geom = closed_form_geometry(problem)
        m = len(positions)
        buf = np.empty((m, MAX_BRANCHES, ROW_WIDTH))
        counts = np.empty(m, dtype=np.int64)
        solve_many(geom, np.ascontiguousarray(positions, dtype=np.float64),
                   np.ascontiguousarray(rotations, dtype=np.float64), buf, counts, 1)
        per = np.maximum(counts, 1)
        ends = np.cumsum(per)
        total = int(ends[-1]) if m else 0
        q = np.empty((total, 6))
        pe, re, fun = np.empty(total), np.empty(total), np.empty(total)
        copies, row, branch = (np.empty(total, dtype=np.int64) for _ in range(3))
        if m:
            gather_branches(buf, counts, ends - per, q, pe, re, fun, copies, row, branch)
        found = np.repeat(counts > 0, per)
        return row, branch, q, pe, re, fun, copies, found

    def _nominal_all_batch(self, problem, near, positions, rotations, refill):
        """all_batch on a near-decomposable arm: the compiled call's rows for the targets it
        answers whole, refill(i)'s entries for the others (in target order), in one long table."""
        if refill is None:
            raise InvalidInputError("all_batch on a near-decomposable arm needs refill (solve_all per target)")
        m = len(positions)
        buf, counts, stats = solve_many_rows(nominal_geometry(problem, near), positions, rotations, 1)
        redo = np.flatnonzero(fills_in(counts, stats))
        listed = dict(zip(redo.tolist(), refill(redo.tolist()) if len(redo) else []))  # target order
        lengths = counts.copy()
        gathered = counts.copy()
        for i, sols in listed.items():
            lengths[i] = len(sols)
            gathered[i] = 0  # (gather_branches writes one placeholder row for it, overwritten below)
        ends = np.cumsum(lengths)
        total = int(ends[-1]) if m else 0
        starts = ends - lengths
        spare = 0
        for i, sols in listed.items():
            buf[i, 0] = 0.0
            if len(sols) == 0:  # its placeholder row past the table's end
                starts[i] = total + spare
                spare += 1
        size = total + spare
        q = np.empty((size, 6))
        pe, re, fun = np.empty(size), np.empty(size), np.empty(size)
        copies, row, branch = (np.empty(size, dtype=np.int64) for _ in range(3))
        found = np.ones(size, dtype=bool)
        if m:
            gather_branches(buf, gathered, starts, q, pe, re, fun, copies, row, branch)
        for i, sols in listed.items():
            reached = any(r.success for r in sols)
            for b, (r, c) in enumerate(zip(sols, sols.copies)):
                o = starts[i] + b
                q[o] = r.q
                pe[o], re[o], fun[o] = r.position_error, r.orientation_error, r.fun
                copies[o], row[o], branch[o] = len(c), i, sols.branch[b]
                found[o] = reached
        if spare:
            q, pe, re, fun, copies, row, branch, found = (a[:total] for a in (q, pe, re, fun, copies, row, branch, found))
        return row, branch, q, pe, re, fun, copies, found
