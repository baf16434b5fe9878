"""Every solution of a goal set (IK.solve_all with goals).

An Axis goal on a 6-joint arm with a closed form leaves one angle free, the rotation about the tool
axis: its solutions are families, curves over that angle. They are sampled by sweeping the angle
over a full turn (`samples` values) and solving every sampled pose in closed form in one compiled
call (beekin.multi.solution_table), the solutions of consecutive samples joined into families by
continuity. Any other goal set is sampled by repeated searches from starts spread over the joint
limits, distinct answers kept.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .exceptions import InvalidInputError, InvalidParameterError
from .goals import Axis, GoalReport
from .kinematics.decompose import turn_joints
from .kinematics.fk import fk_batch
from .multi import Solutions, solution_table
from .result import results_of_shared_rows
from .robot.model import Robot
from .solvers.redundant import Sweep


def axis_sweep_applies(search) -> bool:
    """True when the goal set is one Axis goal on a 6-joint Robot's tool frame, no joint frozen."""
    return (len(search.goals) == 1 and isinstance(search.goals[0], Axis) and isinstance(search.model, Robot)
            and search.model.dof == 6 and bool(search.free.all()) and search.links == (None,))


def _frame_with_z(z: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) whose third column is the unit vector z (3,) (any such: the sweep turns
    about z anyway), from cross products with the world axis least aligned with z."""
    zx, zy, zz = z.tolist()
    if abs(zx) <= abs(zy) and abs(zx) <= abs(zz):  # x = helper x z, helper the least aligned world axis
        x = (0.0, -zz, zy)
    elif abs(zy) <= abs(zz):
        x = (zz, 0.0, -zx)
    else:
        x = (-zy, zx, 0.0)
    norm = math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
    xx, xy, xz = x[0] / norm, x[1] / norm, x[2] / norm
    y = (zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx)  # z x x
    return np.array(((xx, y[0], zx), (xy, y[1], zy), (xz, y[2], zz)))


def swept_poses(data: np.ndarray, samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(angles (s,) [rad], positions (s, 3) [m], rotations (s, 3, 3)): the tool poses an Axis goal's
    data row (24,) allows, the rotation about its axis at s angles over a full turn; rotation k maps
    the goal's tool axis onto its direction: R_k = C RotZ(angle_k) B^T, B e_z = axis, C e_z = direction."""
    axis, direction = data[12:15], data[15:18]
    b = _frame_with_z(axis)
    c = _frame_with_z(direction)
    angles = np.arange(samples) * (2.0 * math.pi / samples)
    cos, sin = np.cos(angles), np.sin(angles)
    turn = np.zeros((samples, 3, 3))
    turn[:, 0, 0], turn[:, 0, 1], turn[:, 1, 0], turn[:, 1, 1], turn[:, 2, 2] = cos, -sin, sin, cos, 1.0
    rotations = np.ascontiguousarray(c @ turn @ b.T)
    positions = np.ascontiguousarray(np.broadcast_to(data[0:3], (samples, 3)))
    return angles, positions, rotations


def _wrapped(model) -> np.ndarray:
    """(n,) bool: the joints whose differences count modulo a turn (a Robot's continuous and turn
    joints, as beekin's branch_distance; a RobotTree's continuous joints)."""
    if isinstance(model, Robot):
        return np.asarray(model.continuous, dtype=bool) | turn_joints(model)
    return np.asarray(model.continuous, dtype=bool)


def _distance(model, a: np.ndarray, b: np.ndarray) -> float:
    """The max-norm joint distance [rad or m] of a (n,) and b (n,), modulo a turn where a joint wraps."""
    d = a - b
    d = np.where(_wrapped(model), (d + np.pi) % (2 * np.pi) - np.pi, d)
    return float(np.abs(d).max())


def families(rows: np.ndarray, qs: np.ndarray, samples: int, model, jump: float) -> np.ndarray:
    """(K,) the family of each solution: rows (K,) their sample index (ascending), qs (K, n). The
    solutions of each sample are matched one to one with those of the sample before (the first
    sample's with the last's, closing the turn) at the least total joint distance (modulo a turn
    where a joint wraps): each solution's nearest where those are one to one, else scipy's
    linear_sum_assignment; each pair joins one family, except, where the two samples have different
    counts (a family leaving the joint limits), a pair farther apart than `jump` [rad or m]."""
    bounds = np.searchsorted(rows, np.arange(samples + 1))
    counts = np.diff(bounds)
    width = int(counts.max()) if len(rows) else 0
    slot = np.arange(len(rows)) - bounds[rows]  # each solution's place within its sample
    padded = np.full((samples, width, qs.shape[1]), np.nan)
    padded[rows, slot] = qs
    d = padded[:, :, None, :] - np.roll(padded, 1, axis=0)[:, None, :, :]  # sample s against s - 1
    wrap = _wrapped(model)
    d = np.where(wrap, (d + np.pi) % (2 * np.pi) - np.pi, d)
    with np.errstate(invalid="ignore"):
        distance = np.abs(d).max(axis=-1)  # (samples, width, width), NaN where a slot is empty
    label = np.empty(len(rows), dtype=np.int64)
    label[bounds[0]:bounds[1]] = np.arange(counts[0])
    fresh = int(counts[0])
    merges = []  # label pairs the last sample's matches with the first close
    for s in range(samples):
        previous = (s - 1) % samples
        here, before = counts[s], counts[previous]
        pairs = _matched(distance[s, :here, :before], np.inf if here == before else jump) \
            if here and before and (s > 0 or samples >= 3) else ([], [])
        if s == 0:
            merges = [(label[bounds[0] + i], bounds[previous] + k) for i, k in zip(*pairs)]
            continue
        block = label[bounds[s]:bounds[s + 1]]
        block[:] = -1
        i, k = pairs
        block[np.asarray(i, dtype=np.int64)] = label[bounds[previous] + np.asarray(k, dtype=np.int64)]
        new = np.flatnonzero(block < 0)
        block[new] = fresh + np.arange(len(new))
        fresh += len(new)
    parent = list(range(fresh))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for first, last_entry in merges:  # the turn closed: the last sample's families meet the first's
        parent[root(int(first))] = root(int(label[last_entry]))
    roots = np.array([root(i) for i in range(fresh)], dtype=np.int64)
    return np.unique(roots[label], return_inverse=True)[1]


def _matched(block: np.ndarray, bound: float) -> tuple:
    """(rows, columns) of a one-to-one matching of block (p, r) of distances at the least total: each
    row's nearest column where those differ, else linear_sum_assignment; pairs beyond bound dropped."""
    nearest = block.argmin(axis=1)
    if len(np.unique(nearest)) == len(nearest):
        i, k = np.arange(len(nearest)), nearest
    else:
        from scipy.optimize import linear_sum_assignment

        i, k = linear_sum_assignment(block)
    keep = block[i, k] <= bound
    return i[keep], k[keep]


def solve_all_goals(search, closed_form_ik, targets, *, samples: int = 64, max_solutions=None,
                    distinct_tol: float = 1e-3, seed=None) -> Solutions:
    """IK.solve_all of an IK of goals (search: its beekin.goal_search.GoalSearch; closed_form_ik:
    an IK of the same robot and tolerances with solver="analytic", or None where the arm has no
    closed form) -> Solutions."""
    if not isinstance(samples, (int, np.integer)) or isinstance(samples, bool) or samples < 2:
        raise InvalidParameterError(f"samples must be an integer >= 2; got {samples!r}")
    data = search.data_of(targets)
    if closed_form_ik is not None and axis_sweep_applies(search):
        return _axis_families(search, closed_form_ik, data, int(samples), max_solutions)
    return _repeated(search, targets, int(samples), max_solutions, distinct_tol, seed)


def _axis_families(search, ik, data, samples: int, max_solutions) -> Solutions:
    angles, positions, rotations = swept_poses(data[0], samples)
    t0 = time.perf_counter()
    table = solution_table(ik, positions, rotations, seed=None, workers=1, one_call=True, options={})
    keep = np.flatnonzero(table.success)
    keep = keep[np.argsort(table.row[keep], kind="stable")]
    rows, qs = table.row[keep], table.q[keep]
    model = search.model
    family = families(rows, qs, samples, model, jump=max(1.0, 16.0 * 2.0 * math.pi / samples))
    order = np.lexsort((rows, family))
    if max_solutions is not None:
        order = order[:max_solutions]
    qs, rows, family = np.ascontiguousarray(qs[order]), rows[order], family[order]
    position_errors, angle_errors = _axis_errors(model, qs, data[0])
    goal = search.goals[0]
    tol, rot_tol = search.tol, search.rot_tol
    reports = [(GoalReport(goal.name, "Axis", goal.link, pe, ae, pe <= tol and ae <= rot_tol),)
               for pe, ae in zip(position_errors.tolist(), angle_errors.tolist())]
    values = [(pe, ae, pe + ae) for pe, ae in zip(position_errors.tolist(), angle_errors.tolist())]
    elapsed = time.perf_counter() - t0
    shared = (elapsed / max(len(order), 1), model.name, tol, rot_tol, search.joint_names, search.params, "goals",
              0, 0, "the goal was not reached within the tolerances")
    results = results_of_shared_rows(shared, qs, values, tol, rot_tol, reports)
    ids = np.unique(family)
    sweep = Sweep(free_joint=-1, interval=(0.0, 2.0 * math.pi), values=angles,
                  method="closed form over the angle about the tool axis",
                  branches=[qs[family == f] for f in ids], samples=[rows[family == f] for f in ids])
    return Solutions(results, branch=np.searchsorted(ids, family).tolist(), complete=False, robot=model,
                     sweep=sweep, sample=rows.tolist(),
                     warning=(f"an Axis goal leaves the rotation about the tool axis free: {len(ids)} "
                              f"families of solutions, sampled at {samples} angles over a full turn"))


def _axis_errors(robot: Robot, qs: np.ndarray, data: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(position errors (K,) [m], axis angles (K,) [rad]) of an Axis goal's data row (24,) at qs (K, n)."""
    poses = fk_batch(robot, qs)
    position = np.linalg.norm(poses[:, :3, 3] - data[0:3], axis=1)
    axis = poses[:, :3, :3] @ data[12:15]
    cosine = axis @ data[15:18]
    sine = np.sqrt(np.maximum((axis * axis).sum(axis=1) - cosine * cosine, 0.0))  # |a x d| of unit a, d
    angle = np.arctan2(sine, cosine)
    return position, angle


def _repeated(search, targets, samples: int, max_solutions, distinct_tol: float, seed) -> Solutions:
    if not distinct_tol > 0:
        raise InvalidInputError(f"distinct_tol must be > 0; got {distinct_tol!r}")
    rng = np.random.default_rng(seed)
    lower, upper, _ = search.limits
    found = []
    for _ in range(samples):  # each search from its own start, spread over the limits
        start = search.full(rng.uniform(lower, upper))
        result = search.solve(targets, start, int(rng.integers(2 ** 62)))
        if not result.success:
            continue
        if all(_distance(search.model, result.q, other.q) > distinct_tol for other in found):
            found.append(result)
        if max_solutions is not None and len(found) >= max_solutions:
            break
    return Solutions(found, branch=list(range(len(found))), complete=False, robot=search.model,
                     warning=f"sampled by {samples} searches from spread starts; distinct answers kept")
