"""Weighted sets of goals on a robot with one or several tips, in compiled code.

The robot travels as chains, one per link some goal names (the tips of a tree, or any link), in
kernel form: ``pre`` (M, 12) every chain joint's fixed frame before its motion (12 scalars as
``fk.affine_of``; each chain's base folded into its first joint), ``start`` (T + 1,) where each
chain's joints begin in ``pre``, ``tip`` (T, 12) each chain's frame after its last joint, and per
chain joint its type, the search variable that drives it (``index``, -1 for none: a frozen joint)
with its ``multiplier`` and ``offset`` (value = multiplier * x[index] + offset; a mimic joint, or a
frozen one with multiplier 0). Joints shared by several chains are one search variable.

A goal is a row: its kind (the codes below), the chain it reads (for JOINT: the variable), its
weight, 24 numbers of data and its rows of the stacked residual (``row`` (G + 1,)):

    POSE         data[0:3] target position [m], data[3:12] target rotation, row by row
    POSITION     data[0:3]
    ORIENTATION  data[3:12]
    AXIS         data[0:3], data[12:15] the tool axis in the link frame, data[15:18] its direction
    DIRECTION    data[12:15], data[15:18]
    LOOK_AT      data[12:15], data[15:18] the point [m] the axis points at
    BOUNDS       data[0:3], data[3:12] the goal frame, data[12:18] lower, data[18:24] upper bounds
                 of (position error [m], rotation vector [rad]) in the goal frame
    JOINT        data[0] the variable's value [rad or m]

The residual's position rows are in metres, its angular rows in radians times the orientation
weight [m/rad]; each goal's rows scaled by the square root of its weight. The search is the
hybrid's: projected Levenberg-Marquardt from the start, then a bee colony whose best sources are
polished by LM, until every goal is within its tolerance or the budget is spent.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .clock import now
from .fk import affine_product, joint_motion
from .limits import clip_into_range, wrap_angle
from .rotation import rotation_log_into
from .sampling import new_state, other_index, random_index, symmetric, uniform

POSE, POSITION, ORIENTATION, AXIS, DIRECTION, LOOK_AT, BOUNDS, JOINT = range(8)
ROWS = (6, 3, 3, 6, 3, 3, 6, 1)
DATA = 24
PRISMATIC = 1

ENDED_CONVERGED = 0
ENDED_BUDGET = 1
ENDED_TIME = 2


@nb.njit(cache=True, nogil=True, inline="always")
def _row(a, i):
    return (a[i, 0], a[i, 1], a[i, 2], a[i, 3], a[i, 4], a[i, 5],
            a[i, 6], a[i, 7], a[i, 8], a[i, 9], a[i, 10], a[i, 11])


@nb.njit(cache=True, nogil=True, inline="always")
def _value(x, index, multiplier, offset, i):
    k = index[i]
    return offset[i] if k < 0 else multiplier[i] * x[k] + offset[i]


@nb.njit(cache=True, nogil=True)
def tip_frames(pre, start, tip, joint_types, index, multiplier, offset, x, frames):
    """frames (T, 12): every chain's tip frame at the search vector x (k,), 12 scalars per row as
    fk.affine_of (rotation [-], position [m]); one pass over every chain."""
    for t in range(start.shape[0] - 1):
        f = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
        for i in range(start[t], start[t + 1]):
            f = joint_motion(affine_product(f, _row(pre, i)), joint_types[i], _value(x, index, multiplier, offset, i))
        f = affine_product(f, _row(tip, t))
        for c in range(12):
            frames[t, c] = f[c]


@nb.njit(cache=True, nogil=True)
def tip_frames_and_jacobians(pre, start, tip, joint_types, index, multiplier, offset, x, frames, jac, axes):
    """As tip_frames, and jac (T, 6, k): each tip's geometric Jacobian (linear rows at the tip's
    origin, then angular) with respect to the search vector; axes (M, 6) scratch (each joint's z
    axis and origin in the world)."""
    jac[:] = 0.0
    for t in range(start.shape[0] - 1):
        f = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
        for i in range(start[t], start[t + 1]):
            f = affine_product(f, _row(pre, i))
            axes[i, 0] = f[2]
            axes[i, 1] = f[6]
            axes[i, 2] = f[10]
            axes[i, 3] = f[3]
            axes[i, 4] = f[7]
            axes[i, 5] = f[11]
            f = joint_motion(f, joint_types[i], _value(x, index, multiplier, offset, i))
        f = affine_product(f, _row(tip, t))
        for c in range(12):
            frames[t, c] = f[c]
        px, py, pz = f[3], f[7], f[11]
        for i in range(start[t], start[t + 1]):
            k = index[i]
            if k < 0:
                continue
            m = multiplier[i]
            zx, zy, zz = axes[i, 0], axes[i, 1], axes[i, 2]
            if joint_types[i] == PRISMATIC:
                jac[t, 0, k] += m * zx
                jac[t, 1, k] += m * zy
                jac[t, 2, k] += m * zz
            else:
                dx, dy, dz = px - axes[i, 3], py - axes[i, 4], pz - axes[i, 5]
                jac[t, 0, k] += m * (zy * dz - zz * dy)
                jac[t, 1, k] += m * (zz * dx - zx * dz)
                jac[t, 2, k] += m * (zx * dy - zy * dx)
                jac[t, 3, k] += m * zx
                jac[t, 4, k] += m * zy
                jac[t, 5, k] += m * zz


@nb.njit(cache=True, nogil=True, inline="always")
def _world_axis(frames, t, data):
    """The goal's tool axis (data[12:15], link frame) in the world, unit."""
    ax, ay, az = data[12], data[13], data[14]
    wx = frames[t, 0] * ax + frames[t, 1] * ay + frames[t, 2] * az
    wy = frames[t, 4] * ax + frames[t, 5] * ay + frames[t, 6] * az
    wz = frames[t, 8] * ax + frames[t, 9] * ay + frames[t, 10] * az
    return wx, wy, wz


@nb.njit(cache=True, nogil=True, inline="always")
def _look_direction(frames, t, data):
    """The unit direction from the tip's origin to the goal's point (data[15:18]) and the distance [m]."""
    rx = data[15] - frames[t, 3]
    ry = data[16] - frames[t, 7]
    rz = data[17] - frames[t, 11]
    d = math.sqrt(rx * rx + ry * ry + rz * rz)
    if d < 1e-12:
        return 0.0, 0.0, 0.0, 0.0
    return rx / d, ry / d, rz / d, d


@nb.njit(cache=True, nogil=True, inline="always")
def _angle_between(ax, ay, az, bx, by, bz):
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    cz = ax * by - ay * bx
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)


@nb.njit(cache=True, nogil=True, inline="always")
def _rotation_error(frames, t, data, scratch, first, second):
    """Rotation vector [rad] (world frame) of R_target R^T written to scratch[3:6] (first, second:
    (3, 3) scratch): the pose's orientation residual, negated (that is log(R R_target^T)); returns
    the angle [rad]."""
    for a in range(3):
        for b in range(3):
            first[a, b] = data[3 + 3 * a + b]
            second[a, b] = frames[t, 4 * a + b]
    return rotation_log_into(first, second, scratch)


@nb.njit(cache=True, nogil=True, inline="always")
def _goal_frame_errors(frames, t, data, scratch, first, second):
    """(position error (3,) [m], rotation vector (3,) [rad]) of the tip in the goal frame (data[0:12]),
    into scratch[0:3] and scratch[3:6]: e_p = R_g^T (p - p_g), exp(e_r) = R_g^T R."""
    ex = frames[t, 3] - data[0]
    ey = frames[t, 7] - data[1]
    ez = frames[t, 11] - data[2]
    # log(R_g^T R): rotation_log_into(A, I) is log(A)
    for a in range(3):
        for b in range(3):
            s = 0.0
            for c in range(3):
                s += data[3 + 3 * c + a] * frames[t, 4 * c + b]
            first[a, b] = s
            second[a, b] = 1.0 if a == b else 0.0
    rotation_log_into(first, second, scratch)
    scratch[0] = data[3] * ex + data[6] * ey + data[9] * ez
    scratch[1] = data[4] * ex + data[7] * ey + data[10] * ez
    scratch[2] = data[5] * ex + data[8] * ey + data[11] * ez


@nb.njit(cache=True, nogil=True, inline="always")
def _outside(value, low, high):
    """How far value lies outside [low, high] (signed; 0 inside)."""
    if value > high:
        return value - high
    if value < low:
        return value - low
    return 0.0


@nb.njit(cache=True, nogil=True)
def goal_errors(kind, chain, data, frames, x, errors):
    """errors (G, 2) of every goal (see goal_errors_into), with its own scratch."""
    goal_errors_into(kind, chain, data, frames, x, errors, np.empty(6), np.empty((3, 3)), np.empty((3, 3)))


@nb.njit(cache=True, nogil=True)
def goal_errors_into(kind, chain, data, frames, x, errors, scratch, first, second):
    """errors (G, 2): each goal's error in its own units, (position part [m], angular part [rad]),
    NaN where a goal has no such part: POSE, AXIS (position, axis angle), POSITION, ORIENTATION,
    DIRECTION, LOOK_AT (the angle between the axis and the line to the point), BOUNDS (how far
    outside its bounds: the norm of the position excess [m], of the rotation excess [rad]); JOINT
    |x - value| in column 0 (its data[1] = 1, a prismatic joint [m]) or 1 (revolute [rad]);
    scratch (6,), first, second (3, 3): scratch."""
    for g in range(kind.shape[0]):
        k = kind[g]
        t = chain[g]
        d = data[g]
        errors[g, 0] = np.nan
        errors[g, 1] = np.nan
        if k == POSE or k == POSITION or k == AXIS:
            ex = frames[t, 3] - d[0]
            ey = frames[t, 7] - d[1]
            ez = frames[t, 11] - d[2]
            errors[g, 0] = math.sqrt(ex * ex + ey * ey + ez * ez)
        if k == POSE or k == ORIENTATION:
            errors[g, 1] = _rotation_error(frames, t, d, scratch, first, second)
        elif k == AXIS or k == DIRECTION:
            wx, wy, wz = _world_axis(frames, t, d)
            errors[g, 1] = _angle_between(wx, wy, wz, d[15], d[16], d[17])
        elif k == LOOK_AT:
            wx, wy, wz = _world_axis(frames, t, d)
            ux, uy, uz, dist = _look_direction(frames, t, d)
            errors[g, 1] = 0.0 if dist == 0.0 else _angle_between(wx, wy, wz, ux, uy, uz)
        elif k == BOUNDS:
            _goal_frame_errors(frames, t, d, scratch, first, second)
            sp = 0.0
            sr = 0.0
            for c in range(3):
                o = _outside(scratch[c], d[12 + c], d[18 + c])
                sp += o * o
                o = _outside(scratch[3 + c], d[15 + c], d[21 + c])
                sr += o * o
            errors[g, 0] = math.sqrt(sp)
            errors[g, 1] = math.sqrt(sr)
        elif k == JOINT:
            errors[g, 0 if d[1] == 1.0 else 1] = abs(x[t] - d[0])


@nb.njit(cache=True, nogil=True)
def within(errors, tol, rot_tol):
    """True when every goal's errors (G, 2) are within tol [m] and rot_tol [rad] (NaN: no such part)."""
    for g in range(errors.shape[0]):
        if errors[g, 0] > tol or errors[g, 1] > rot_tol:
            return False
    return True


@nb.njit(cache=True, nogil=True)
def residual(kind, chain, weight, data, row, angular_weight, frames, jac, x, r, J, want_jacobian, scratch, first,
             second, centred):
    """The stacked, weighted residual r (R,) of every goal at the frames (and x for JOINT goals) and,
    when want_jacobian, its Jacobian J (R, k) from the tips' Jacobians jac (T, 6, k); returns
    r . r (the cost). scratch (6,), first, second (3, 3): scratch. centred: a Bounds goal's rows are
    its errors from the goal frame itself (a pose's), not how far they lie outside its bounds."""
    nvar = x.shape[0]
    if want_jacobian:
        J[:] = 0.0
    for g in range(kind.shape[0]):
        k = kind[g]
        t = chain[g]
        d = data[g]
        w = math.sqrt(weight[g])
        wa = w * angular_weight
        i0 = row[g]
        if k == POSE or k == POSITION or k == AXIS:
            r[i0] = w * (frames[t, 3] - d[0])
            r[i0 + 1] = w * (frames[t, 7] - d[1])
            r[i0 + 2] = w * (frames[t, 11] - d[2])
            if want_jacobian:
                for a in range(3):
                    for j in range(nvar):
                        J[i0 + a, j] = w * jac[t, a, j]
            i0 += 3
        if k == POSE or k == ORIENTATION:
            _rotation_error(frames, t, d, scratch, first, second)
            for a in range(3):
                r[i0 + a] = -wa * scratch[3 + a]  # log(R R_target^T) = -log(R_target R^T)
                if want_jacobian:
                    for j in range(nvar):
                        J[i0 + a, j] = wa * jac[t, 3 + a, j]
        elif k == AXIS or k == DIRECTION or k == LOOK_AT:
            wx, wy, wz = _world_axis(frames, t, d)
            if k == LOOK_AT:
                ux, uy, uz, dist = _look_direction(frames, t, d)
                if dist == 0.0:
                    ux, uy, uz = wx, wy, wz
            else:
                ux, uy, uz = d[15], d[16], d[17]
            r[i0] = wa * (wx - ux)
            r[i0 + 1] = wa * (wy - uy)
            r[i0 + 2] = wa * (wz - uz)
            if want_jacobian:
                for j in range(nvar):
                    ox, oy, oz = jac[t, 3, j], jac[t, 4, j], jac[t, 5, j]
                    cx = oy * wz - oz * wy  # d(axis)/dq = omega x axis
                    cy = oz * wx - ox * wz
                    cz = ox * wy - oy * wx
                    if k == LOOK_AT and dist > 0.0:  # minus d(u)/dq = (I - u u^T) v / dist
                        vx, vy, vz = jac[t, 0, j], jac[t, 1, j], jac[t, 2, j]
                        s = ux * vx + uy * vy + uz * vz
                        cx += (vx - s * ux) / dist
                        cy += (vy - s * uy) / dist
                        cz += (vz - s * uz) / dist
                    J[i0, j] = wa * cx
                    J[i0 + 1, j] = wa * cy
                    J[i0 + 2, j] = wa * cz
        elif k == BOUNDS:
            _goal_frame_errors(frames, t, d, scratch, first, second)
            for c in range(6):
                # aimed a thousandth of the width inside, so that an answer ends inside, not on the edge
                inset = 5e-4 * (d[18 + c] - d[12 + c])
                o = scratch[c] if centred else _outside(scratch[c], d[12 + c] + inset, d[18 + c] - inset)
                scale = w if c < 3 else wa
                r[i0 + c] = scale * o
                if want_jacobian and o != 0.0:
                    # e_p' = R_g^T v, e_r' ~ R_g^T omega
                    off = 0 if c < 3 else 3
                    a = c - off
                    for j in range(nvar):
                        s = 0.0
                        for b in range(3):
                            s += d[3 + 3 * b + a] * jac[t, off + b, j]
                        J[i0 + c, j] = scale * s
        elif k == JOINT:
            r[i0] = w * (x[t] - d[0])
            if want_jacobian:
                J[i0, t] = w
    cost = 0.0
    for i in range(r.shape[0]):
        cost += r[i] * r[i]
    return cost


@nb.njit(cache=True, nogil=True)
def _settle(x, lower, upper, continuous):
    for j in range(x.shape[0]):
        v = x[j]
        if continuous[j]:
            v = wrap_angle(v)
        x[j] = clip_into_range(v, lower[j], upper[j])


@nb.njit(cache=True, nogil=True)
def _cholesky_solve(a, b, out):
    """out = a^-1 b for a symmetric positive definite a (k, k) (overwritten by its factor); False
    when a is not positive definite."""
    n = b.shape[0]
    for j in range(n):
        s = a[j, j]
        for p in range(j):
            s -= a[j, p] * a[j, p]
        if s <= 0.0:
            return False
        a[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            s = a[i, j]
            for p in range(j):
                s -= a[i, p] * a[j, p]
            a[i, j] = s / a[j, j]
    for i in range(n):
        s = b[i]
        for p in range(i):
            s -= a[i, p] * out[p]
        out[i] = s / a[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for p in range(i + 1, n):
            s -= a[p, i] * out[p]
        out[i] = s / a[i, i]
    return True


@nb.njit(cache=True, nogil=True)
def _evaluate(tree, goals, angular_weight, x, work, want_jacobian, centred=False):
    """The cost at x (k,), its frames, residual (and Jacobians) left in the workspace."""
    pre, start, tip, joint_types, index, multiplier, offset = tree
    kind, chain, weight, data, row = goals
    frames, jac, axes, r, J, A, grad, step, trial, errors, M, scratch, first, second = work
    if want_jacobian:
        tip_frames_and_jacobians(pre, start, tip, joint_types, index, multiplier, offset, x, frames, jac, axes)
    else:
        tip_frames(pre, start, tip, joint_types, index, multiplier, offset, x, frames)
    return residual(kind, chain, weight, data, row, angular_weight, frames, jac, x, r, J, want_jacobian, scratch,
                    first, second, centred)


@nb.njit(cache=True, nogil=True)
def _converged(goals, x, work, tol, rot_tol):
    """Whether every goal is met at x, from the workspace's frames (those of x)."""
    kind, chain, weight, data, row = goals
    frames, jac, axes, r, J, A, grad, step, trial, errors, M, scratch, first, second = work
    goal_errors_into(kind, chain, data, frames, x, errors, scratch, first, second)
    return within(errors, tol, rot_tol)


@nb.njit(cache=True, nogil=True)
def descend(tree, goals, limits, settings, x, work, centred=False):
    """Projected, damped Levenberg-Marquardt on the goals' residual from x (k,) (improved in place):
    each step solves (A + damping diag(A)) step = -J^T r, A = J^T J, with the variables at a limit
    that the step would push further out held (an active set), and is accepted when the cost falls;
    it stops once every goal is met. centred: Bounds goals aimed at their goal frames (see residual).
    Returns (converged, cost, evaluations)."""
    lower, upper, continuous = limits
    tol, rot_tol, angular_weight, iterations = settings[0], settings[1], settings[2], int(settings[3])
    frames, jac, axes, r, J, A, grad, step, trial, errors, M, scratch, first, second = work
    nvar = x.shape[0]
    cost = _evaluate(tree, goals, angular_weight, x, work, True, centred)
    evaluations = 1
    if _converged(goals, x, work, tol, rot_tol):
        return True, cost, evaluations
    damping = 1e-3
    for _ in range(iterations):
        for a in range(nvar):
            s = 0.0
            for i in range(r.shape[0]):
                s += J[i, a] * r[i]
            grad[a] = -s
            for b in range(a + 1):
                s = 0.0
                for i in range(r.shape[0]):
                    s += J[i, a] * J[i, b]
                A[a, b] = s
                A[b, a] = s
        for a in range(nvar):  # held: at a limit, the descent direction pointing out
            span = 1e-12 * (1.0 + abs(upper[a] - lower[a]))
            if not continuous[a] and ((x[a] <= lower[a] + span and grad[a] < 0.0)
                                      or (x[a] >= upper[a] - span and grad[a] > 0.0)):
                grad[a] = 0.0
                for b in range(nvar):
                    A[a, b] = 0.0
                    A[b, a] = 0.0
        floor = 0.0  # the damping's floor in every direction: a rank-deficient A (the rows of a Bounds goal
        for a in range(nvar):  # inside its bounds vanish) would otherwise take huge steps in its null space
            floor += A[a, a]
        floor *= 1e-3 / nvar
        improved = False
        while damping < 1e10:
            for a in range(nvar):
                for b in range(nvar):
                    M[a, b] = A[a, b]
                M[a, a] = A[a, a] + damping * (A[a, a] + floor) + 1e-12
            if not _cholesky_solve(M, grad, step):
                damping *= 10.0
                continue
            for a in range(nvar):
                trial[a] = x[a] + step[a]
            _settle(trial, lower, upper, continuous)
            new_cost = _evaluate(tree, goals, angular_weight, trial, work, True, centred)
            evaluations += 1
            if new_cost < cost:
                x[:] = trial
                cost = new_cost
                damping = max(damping * 0.2, 1e-9)
                improved = True
                break
            damping *= 8.0
        if not improved:
            break
        if _converged(goals, x, work, tol, rot_tol):  # frames, r, J: those of the accepted x
            return True, cost, evaluations
    return False, cost, evaluations


@nb.njit(cache=True, nogil=True)
def workspace(tree, goals, nvar):
    """The scratch one search needs (its own arrays: a search may run beside others)."""
    pre, start, tip, joint_types, index, multiplier, offset = tree
    kind, chain, weight, data, row = goals
    tips = start.shape[0] - 1
    rows = row[row.shape[0] - 1]
    return (np.empty((tips, 12)), np.empty((tips, 6, nvar)), np.empty((pre.shape[0], 6)), np.empty(rows),
            np.empty((rows, nvar)), np.empty((nvar, nvar)), np.empty(nvar), np.empty(nvar), np.empty(nvar),
            np.empty((kind.shape[0], 2)), np.empty((nvar, nvar)), np.empty(6), np.empty((3, 3)), np.empty((3, 3)))


@nb.njit(cache=True, nogil=True)
def _cost_at(tree, goals, angular_weight, x, work):
    return _evaluate(tree, goals, angular_weight, x, work, False)


@nb.njit(cache=True, nogil=True)
def _redraw_unmet(tree, goals, limits, settings, x, work, state):
    """Draw anew, uniformly in their limits, the variables of x (k,) that move some goal not met at x:
    half the time only those that move no met goal as well (where there are such), so that the met
    goals stay met, else all of them (a shared joint, a torso, may be what holds the unmet goals)."""
    pre, start, tip, joint_types, index, multiplier, offset = tree
    kind, chain, weight, data, row = goals
    lower, upper, continuous = limits
    frames, jac, axes, r, J, A, grad, step, trial, errors, M, scratch, first, second = work
    tip_frames(pre, start, tip, joint_types, index, multiplier, offset, x, frames)
    goal_errors_into(kind, chain, data, frames, x, errors, scratch, first, second)
    unmet = np.zeros(x.shape[0], dtype=np.bool_)
    met = np.zeros(x.shape[0], dtype=np.bool_)
    for g in range(kind.shape[0]):
        ok = not (errors[g, 0] > settings[0] or errors[g, 1] > settings[1])
        mark = met if ok else unmet
        if kind[g] == JOINT:
            mark[chain[g]] = True
            continue
        t = chain[g]
        for i in range(start[t], start[t + 1]):
            if index[i] >= 0:
                mark[index[i]] = True
    only = uniform(state) < 0.5  # half the time the variables the met goals share are kept
    if only:
        only = False
        for j in range(x.shape[0]):
            if unmet[j] and not met[j]:
                only = True
    for j in range(x.shape[0]):
        if unmet[j] and (not met[j] or not only):
            x[j] = lower[j] + uniform(state) * (upper[j] - lower[j])


@nb.njit(cache=True, nogil=True)
def search(tree, goals, limits, settings, x0, seed, x_out):
    """The hybrid search on one goal set: LM from x0 (length 0: near the middle of the limits, drawn
    from the seed's stream), then a bee colony (settings[4] sources, at most settings[5] cycles, a
    source left after settings[6] trials without improvement), every other cycle its best
    unpolished source descended by LM, between them the best answer with its unmet goals' joints
    drawn anew (_redraw_unmet); settings[7]
    a time limit [s] (0: none). x_out (k,) the best answer. Returns (ended code, cost, evaluations,
    cycles)."""
    lower, upper, continuous = limits
    angular_weight = settings[2]
    sources = int(settings[4])
    cycles = int(settings[5])
    patience = int(settings[6])
    time_limit = settings[7]
    t0 = now() if time_limit > 0.0 else 0.0
    nvar = lower.shape[0]
    work = workspace(tree, goals, nvar)
    x = np.empty(nvar)
    state = new_state(seed)
    if x0.shape[0] == nvar:
        x[:] = x0
    else:  # the middle of the limits, moved off it by up to a tenth of each range (the middle is
        for j in range(nvar):  # often singular: a stretched arm, aligned wrist axes)
            x[j] = 0.5 * (lower[j] + upper[j]) + 0.1 * symmetric(state) * (upper[j] - lower[j])
    _settle(x, lower, upper, continuous)
    # Bounds goals aimed at their goal frames (a pose's smooth residual; a descent stops as soon as
    # every goal is within its bounds), except in the descents from redrawn answers (every other
    # cycle), which aim at the bounds themselves (where the goal frame cannot be reached)
    done, cost, evaluations = descend(tree, goals, limits, settings, x, work, True)
    x_out[:] = x
    best = cost
    if done:
        return ENDED_CONVERGED, best, evaluations, 0
    food = np.empty((sources, nvar))
    costs = np.empty(sources)
    trials = np.zeros(sources, dtype=np.int64)
    polished = np.zeros(sources, dtype=np.bool_)
    candidate = np.empty(nvar)
    for s in range(sources):
        for j in range(nvar):
            food[s, j] = lower[j] + uniform(state) * (upper[j] - lower[j])
        costs[s] = _cost_at(tree, goals, angular_weight, food[s], work)
    evaluations += sources
    for cycle in range(cycles):
        # each cycle descends one start: the colony's best unpolished source, or (every other cycle)
        # the best answer so far with the joints of its unmet goals alone drawn anew
        chosen = -1
        if cycle % 2 == 0:
            for s in range(sources):
                if not polished[s] and (chosen < 0 or costs[s] < costs[chosen]):
                    chosen = s
        if chosen >= 0:
            candidate[:] = food[chosen]
            polished[chosen] = True
        else:
            candidate[:] = x_out
            _redraw_unmet(tree, goals, limits, settings, candidate, work, state)
        done, c, used = descend(tree, goals, limits, settings, candidate, work, chosen >= 0)
        evaluations += used
        if chosen >= 0 and c < costs[chosen]:
            food[chosen] = candidate
            costs[chosen] = c
        if c < best:
            best = c
            x_out[:] = candidate
        if done:
            x_out[:] = candidate
            return ENDED_CONVERGED, c, evaluations, cycle + 1
        for phase in range(2):  # employed bees, then onlookers choosing by fitness
            total = 0.0
            if phase == 1:
                for s in range(sources):
                    total += 1.0 / (1.0 + costs[s])
            for b in range(sources):
                s = b
                if phase == 1:
                    pick = uniform(state) * total
                    s = 0
                    while s < sources - 1:
                        pick -= 1.0 / (1.0 + costs[s])
                        if pick <= 0.0:
                            break
                        s += 1
                other = other_index(s, sources, state) if sources > 1 else s
                j = random_index(nvar, state)
                candidate[:] = food[s]
                candidate[j] += symmetric(state) * (food[s, j] - food[other, j])
                _settle(candidate, lower, upper, continuous)
                c = _cost_at(tree, goals, angular_weight, candidate, work)
                evaluations += 1
                if c < costs[s]:
                    food[s] = candidate
                    costs[s] = c
                    trials[s] = 0
                    polished[s] = False
                else:
                    trials[s] += 1
        for s in range(sources):  # scouts: a source without progress is replaced
            if trials[s] > patience:
                for j in range(nvar):
                    food[s, j] = lower[j] + uniform(state) * (upper[j] - lower[j])
                costs[s] = _cost_at(tree, goals, angular_weight, food[s], work)
                evaluations += 1
                trials[s] = 0
                polished[s] = False
        if time_limit > 0.0 and now() - t0 > time_limit:
            return ENDED_TIME, best, evaluations, cycle + 1
    return ENDED_BUDGET, best, evaluations, cycles


@nb.njit(cache=True, nogil=True)
def solve_one(tree, goals, limits, settings, x0, seed, x_out, errors):
    """search, then the answer's goal errors (G, 2) recomputed from its FK; returns (ended, success,
    evaluations, cycles)."""
    ended, cost, evaluations, cycles = search(tree, goals, limits, settings, x0, seed, x_out)
    pre, start, tip, joint_types, index, multiplier, offset = tree
    kind, chain, weight, data, row = goals
    frames = np.empty((start.shape[0] - 1, 12))
    tip_frames(pre, start, tip, joint_types, index, multiplier, offset, x_out, frames)
    goal_errors(kind, chain, data, frames, x_out, errors)
    return ended, within(errors, settings[0], settings[1]), evaluations, cycles


@nb.njit(cache=True, parallel=True)
def solve_many(tree, goal_codes, datas, limits, settings, x0s, seeds, x_out, errors, success, evaluations):
    """m goal sets in parallel: datas (m, G, 24) each target's goal data (goal_codes: kind, chain,
    weight, row as for one); x0s (m, k) starts, or (0, k) for none; seeds (m,) int64. Outputs:
    x_out (m, k), errors (m, G, 2), success (m,), evaluations (m,)."""
    kind, chain, weight, row = goal_codes
    m = datas.shape[0]
    empty = np.empty(0)
    for i in nb.prange(m):
        goals = (kind, chain, weight, datas[i], row)
        x0 = x0s[i] if x0s.shape[0] == m else empty
        ended, ok, used, cycles = solve_one(tree, goals, limits, settings, x0, seeds[i], x_out[i], errors[i])
        success[i] = ok
        evaluations[i] = used


@nb.njit(cache=True, nogil=True)
def solve_path(tree, goal_codes, datas, limits, settings, q0, seeds, x_out, errors, success, evaluations):
    """m goal sets in order, each started from the answer before (the first from q0 (k,), or length
    0 for none); outputs as solve_many."""
    kind, chain, weight, row = goal_codes
    m = datas.shape[0]
    start = q0
    for i in range(m):
        goals = (kind, chain, weight, datas[i], row)
        ended, ok, used, cycles = solve_one(tree, goals, limits, settings, start, seeds[i], x_out[i], errors[i])
        success[i] = ok
        evaluations[i] = used
        start = x_out[i]
