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

import numpy as np

from ._kernels import goals as kernels
from .exceptions import InvalidInputError, InvalidParameterError
from .goals import Axis
from .kinematics.decompose import turn_joints
from .kinematics.tips import tip_rows
from .multi import Solutions, solution_table
from .orientation import rotation_z_onto
from .robot.model import Robot
from .solvers.redundant import Sweep


def axis_sweep_applies(search) -> bool:
    """True when the goal set is one Axis goal on a 6-joint Robot's tool frame, no joint frozen."""
    return (len(search.goals) == 1 and isinstance(search.goals[0], Axis) and isinstance(search.model, Robot)
            and search.model.dof == 6 and bool(search.free.all()) and search.links == (None,))


def swept_poses(data: np.ndarray, samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(angles (s,) [rad], positions (s, 3) [m], rotations (s, 3, 3)): the tool poses an Axis goal's
    data row (24,) allows, the rotation about its axis at s angles over a full turn; rotation k maps
    the goal's tool axis onto its direction: R_k = C RotZ(angle_k) B^T, B e_z = axis, C e_z = direction."""
    axis, direction = data[12:15], data[15:18]
    b = rotation_z_onto(axis)
    c = rotation_z_onto(direction)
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


def _distances(wrap: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(len(a), len(b)) max-norm joint distances [rad or m] of the rows of a (p, n) and b (r, n), the
    `wrap` (n,) joints' differences wrapped into [-pi, pi)."""
    d = a[:, None, :] - b[None, :, :]
    d = np.where(wrap, (d + np.pi) % (2 * np.pi) - np.pi, d)
    return np.abs(d).max(axis=-1)


def families(rows: np.ndarray, qs: np.ndarray, samples: int, model, jump: float) -> np.ndarray:
    """(K,) the family of each solution: rows (K,) their sample index, qs (K, n); a solution joins the
    family of the nearest solution of the sample before (the first sample's that of the last, closing
    the turn) when within `jump` [rad or m] on every joint (modulo a turn where a joint wraps)."""
    wrap = _wrapped(model)
    parent = list(range(len(rows)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    by_sample = [np.flatnonzero(rows == s) for s in range(samples)]
    for s in range(samples):
        here, before = by_sample[s], by_sample[s - 1]
        if not here.size or not before.size:
            continue
        d = _distances(wrap, qs[here], qs[before])
        nearest = d.argmin(axis=1)
        for i, k in zip(here, nearest):
            if d[np.searchsorted(here, i), k] <= jump:
                parent[root(int(i))] = root(int(before[k]))
    roots = [root(i) for i in range(len(rows))]
    return np.unique(roots, return_inverse=True)[1]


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
    table = solution_table(ik, positions, rotations, seed=None, workers=1, one_call=True, options={})
    keep = np.flatnonzero(table.success)
    rows, qs = table.row[keep], table.q[keep]
    model = search.model
    family = families(rows, qs, samples, model, jump=max(0.5, 8.0 * 2.0 * math.pi / samples))
    order = np.lexsort((rows, family))
    if max_solutions is not None:
        order = order[:max_solutions]
    results = [_entry(search, qs[i], table.total_time_s / max(len(order), 1)) for i in order]
    branches = [qs[order][family[order] == f] for f in np.unique(family[order])]
    sample_of = [rows[order][family[order] == f] for f in np.unique(family[order])]
    sweep = Sweep(free_joint=-1, interval=(0.0, 2.0 * math.pi), values=angles,
                  method="closed form over the angle about the tool axis", branches=branches, samples=sample_of)
    count = len(branches)
    return Solutions(results, branch=family[order].tolist(), complete=False, robot=model, sweep=sweep,
                     sample=rows[order].tolist(),
                     warning=(f"an Axis goal leaves the rotation about the tool axis free: {count} "
                              f"families of solutions, sampled at {samples} angles over a full turn"))


def _entry(search, q: np.ndarray, time_s: float):
    x = q[search.free]
    errors = np.empty((len(search.goals), 2))
    kind, chain, weight, row = search.codes
    kernels.goal_errors(kind, chain, search.data, tip_rows(search.packed, x), x, errors)
    success = bool(kernels.within(errors, search.tol, search.rot_tol))
    return search._result(q, errors, success, kernels.ENDED_CONVERGED, 0, 0, time_s)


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
        if all(_distances(_wrapped(search.model), result.q[None], other.q[None])[0, 0] > distinct_tol for other in found):
            found.append(result)
        if max_solutions is not None and len(found) >= max_solutions:
            break
    return Solutions(found, branch=list(range(len(found))), complete=False, robot=search.model,
                     warning=f"sampled by {samples} searches from spread starts; distinct answers kept")
