"""Closed-form IK of 6R arms by subproblem decomposition (Elias & Wen, IK-Geo), compiled: every
branch of a tool pose, mapped into the joint limits and checked by FK. The PUMA 560 is one case of
the spherical-wrist family. The Python side (which family a robot belongs to, its geometry) is
beekin.kinematics.decompose and beekin.solvers.analytic.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .families import (FAMILY_SPHERICAL_TWO_INTERSECTING, FAMILY_SPHERICAL_TWO_PARALLEL,  # noqa: F401
                       FAMILY_THREE_PARALLEL_TWO_INTERSECTING)
from .fk import fk_pose_scalars
from .jacobian import fk_jacobian_into
from .lm import damped_solve
from .newton import pose_error_into
from .objective import cost, settle_and_check
from .subproblems import add, cross, dot, norm, rotate, scale, sp1, sp2, sp3, sp4, sub



@nb.njit(cache=True, nogil=True, inline="always")
def _wrap_into(theta, low, high, mid):
    """theta + 2 pi k nearest `mid` within [low, high], or NaN when none is."""
    two_pi = 2.0 * math.pi
    k = round((mid - theta) / two_pi)
    v = theta + k * two_pi
    if v < low:
        v += two_pi
    elif v > high:
        v -= two_pi
    if v < low - 1e-12 or v > high + 1e-12:
        return math.nan
    return min(max(v, low), high)


# ---------------------------------------------------------------------------------------------
# General 6R closed form by subproblem decomposition (Elias & Wen, IK-Geo). The robot is given in
# product-of-exponentials form at the zero configuration: H (6, 3) unit joint axes and P (7, 3)
# the vectors base -> point on axis 1, axis i -> axis i+1, axis 6 -> tool origin [m], all in the
# world frame, with the points chosen where axes meet (beekin.kinematics.decompose builds them),
# so that   R_0T = rot(h1, q1) ... rot(h6, q6) R_T0,   p_0T = p01 + R_01 p12 + ... + R_06 p6T.

MAX_BRANCHES = 8


@nb.njit(cache=True, nogil=True, inline="always")
def _row(a, i):
    return (a[i, 0], a[i, 1], a[i, 2])


@nb.njit(cache=True, nogil=True, inline="always")
def _r06_times(target, rt0, v):
    """R_0T rt0^T v (3,): the flange rotation of a tool pose target (4, 4) applied to v."""
    w = (rt0[0, 0] * v[0] + rt0[1, 0] * v[1] + rt0[2, 0] * v[2],
         rt0[0, 1] * v[0] + rt0[1, 1] * v[1] + rt0[2, 1] * v[2],
         rt0[0, 2] * v[0] + rt0[1, 2] * v[1] + rt0[2, 2] * v[2])
    return (target[0, 0] * w[0] + target[0, 1] * w[1] + target[0, 2] * w[2],
            target[1, 0] * w[0] + target[1, 1] * w[1] + target[1, 2] * w[2],
            target[2, 0] * w[0] + target[2, 1] * w[1] + target[2, 2] * w[2])


@nb.njit(cache=True, nogil=True, inline="always")
def _matvec(r, v):
    return (r[0, 0] * v[0] + r[0, 1] * v[1] + r[0, 2] * v[2],
            r[1, 0] * v[0] + r[1, 1] * v[1] + r[1, 2] * v[2],
            r[2, 0] * v[0] + r[2, 1] * v[1] + r[2, 2] * v[2])


@nb.njit(cache=True, nogil=True)
def _pose_error(pre, tip, joint_types, q, target):
    """Largest absolute difference between FK(q) and target (4, 4), rotation and position [m]."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = fk_pose_scalars(pre, tip, joint_types, q)
    e = max(abs(r00 - target[0, 0]), abs(r01 - target[0, 1]), abs(r02 - target[0, 2]),
            abs(r10 - target[1, 0]), abs(r11 - target[1, 1]), abs(r12 - target[1, 2]),
            abs(r20 - target[2, 0]), abs(r21 - target[2, 1]), abs(r22 - target[2, 2]))
    return max(e, abs(px - target[0, 3]), abs(py - target[1, 3]), abs(pz - target[2, 3]))


POLISH_WORK = 36 + 16 + 36 + 3 + 6 + 36 + 6  # the float64 scratch of _polish


@nb.njit(cache=True, nogil=True, _nrt=False)
def _polish(pre, tip, joint_types, q, target, work):
    """Newton steps on the 6x6 Jacobian from a closed-form answer q (6,) (in place): the model of
    a robot file is only nearly ideal (a URDF's pi/2 written to 9 digits), so the closed form of
    the ideal geometry lands within ~1e-9 and two steps take it to rounding. work (POLISH_WORK,):
    scratch (no allocation: compiled without reference counting, as every caller's hot path)."""
    axes = work[0:36].reshape((6, 6))
    pose = work[36:52].reshape((4, 4))
    jac = work[52:88].reshape((6, 6))
    point_last = work[88:91]
    rhs = work[91:97]
    a = work[97:133].reshape((6, 6))
    y = work[133:139]
    for r in range(3):
        point_last[r] = tip[r, 3]
    for _ in range(3):
        fk_jacobian_into(pre, tip, joint_types, point_last, q, axes, pose, jac)
        pose_error_into(pose, target, rhs)
        m = 0.0
        for r in range(6):
            m = max(m, abs(rhs[r]))
        if m < 1e-15:
            return
        # damped least squares, a step at a singular configuration too: dq = J^T (J J^T + 1e-12 I)^-1 rhs
        # (= (J^T J + 1e-12 I)^-1 J^T rhs), by Cholesky
        damped_solve(jac, 6, 1e-12, rhs, a, y)
        for j in range(6):
            s = 0.0
            for r in range(6):
                s += jac[r, j] * y[r]
            q[j] += s


@nb.njit(cache=True, nogil=True, inline="always")
def _set6(cand, q1, q2, q3, q4, q5, q6):
    """cand (6,) [rad] = the joint angles of one closed-form branch."""
    cand[0] = q1
    cand[1] = q2
    cand[2] = q3
    cand[3] = q4
    cand[4] = q5
    cand[5] = q6


POSE_COLUMNS = 12  # a branch row of out may carry its checked FK pose after its 6 angles (see _check_branch)


@nb.njit(cache=True, nogil=True, inline="always")
def _into_limits(angles, lower, upper, q):
    """q (6,) = angles (6,) [rad] each moved by whole turns into [lower, upper] (the representative
    nearest the middle; angles may be q itself). False where one has none in range (q then partly
    written)."""
    for j in range(6):
        v = _wrap_into(angles[j], lower[j], upper[j], 0.5 * (lower[j] + upper[j]))
        if math.isnan(v):
            return False
        q[j] = v
    return True


@nb.njit(cache=True, nogil=True)
def _check_branch(cand, lower, upper, pre, tip, joint_types, target, check_tol, out, count, q, work):
    """Check one closed-form branch cand (6,) [rad]: map into the limits (the 2 pi representative
    nearest the middle), FK-check against target, polish when needed (its scratch allocated only
    then: most branches are exact to rounding), drop repeats; append to out (MAX_BRANCHES, 6) or,
    when out has 6 + POSE_COLUMNS columns, append the angles followed by the flange pose FK gave
    for them (r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz). q (6,), work (POLISH_WORK,):
    scratch. Returns the new count."""
    if not _into_limits(cand, lower, upper, q):
        return count
    pose = fk_pose_scalars(pre, tip, joint_types, q)
    err = _pose_residual(pose, target)
    if err > 1e-13:
        if err > 1e-3:
            return count
        _polish(pre, tip, joint_types, q, target, work)
        if not _into_limits(q, lower, upper, q):
            return count
        pose = fk_pose_scalars(pre, tip, joint_types, q)
        if _pose_residual(pose, target) > check_tol:
            return count
    for k in range(count):
        d = 0.0
        for j in range(6):
            d = max(d, abs(out[k, j] - q[j]))
        if d < 1e-7:
            return count
    for j in range(6):
        out[count, j] = q[j]
    if out.shape[1] >= 6 + POSE_COLUMNS:
        for j in range(POSE_COLUMNS):
            out[count, 6 + j] = pose[j]
    return count + 1


@nb.njit(cache=True, nogil=True, inline="always")
def _pose_residual(pose, target):
    """Largest absolute difference between the 12 pose scalars of fk_pose_scalars and target (4, 4)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = pose
    e = max(abs(r00 - target[0, 0]), abs(r01 - target[0, 1]), abs(r02 - target[0, 2]),
            abs(r10 - target[1, 0]), abs(r11 - target[1, 1]), abs(r12 - target[1, 2]),
            abs(r20 - target[2, 0]), abs(r21 - target[2, 1]), abs(r22 - target[2, 2]))
    return max(e, abs(px - target[0, 3]), abs(py - target[1, 3]), abs(pz - target[2, 3]))


@nb.njit(cache=True, nogil=True, inline="always")
def _elbow_branches(inner, p23, p34, h2, h3, th, signs, q1, q5, q6, cand, lower, upper, pre, tip, joint_types, target,
                    check_tol, out, count, q, work):
    """The branches of an arm whose axes 2, 3, 4 are parallel, given q1, q5, q6 [rad], the angle th
    [rad] of R_2 R_3 R_4 about the shared axis and the vector inner (3,) [m] that R_12 (p23 + R_23 p34)
    must equal: q3 by SP3, q2 by SP1, q4 = the rest of th (signs (6,): the axes' directions in the
    parallel group); each checked and appended by _check_branch. Returns the new count."""
    n3, a3, b3 = sp3(p34, scale(-1.0, p23), h3, norm(inner))
    for i3 in range(n3):
        q3 = a3 if i3 == 0 else b3
        q2 = sp1(add(p23, rotate(h3, q3, p34)), inner, h2)
        q4 = signs[3] * (th - signs[1] * q2 - signs[2] * q3)
        _set6(cand, q1, q2, q3, q4, q5, q6)
        count = _check_branch(cand, lower, upper, pre, tip, joint_types, target, check_tol, out, count, q, work)
    return count


@nb.njit(cache=True, nogil=True, inline="always")
def _perp_unit(h):
    """A unit vector perpendicular to the unit vector h."""
    a = (1.0, 0.0, 0.0) if abs(h[0]) < 0.9 else (0.0, 1.0, 0.0)
    v = sub(a, scale(dot(a, h), h))
    return scale(1.0 / norm(v), v)


KERNEL_WORK = 12 + POLISH_WORK  # the float64 scratch of decomposed_branches


@nb.njit(cache=True, nogil=True)
def decomposed_ik_kernel(family, H, P, signs, rt0, target, lower, upper, pre, tip, joint_types, check_tol, out):
    """Every closed-form solution of the world tool pose target (4, 4) [m] for a 6R arm of a family
    FAMILY_* (decomposed_branches with its scratch allocated here; arguments and result as there)."""
    return decomposed_branches(family, H, P, signs, rt0, target, lower, upper, pre, tip, joint_types, check_tol, out,
                               np.empty(KERNEL_WORK))


@nb.njit(cache=True, nogil=True, _nrt=False)
def decomposed_branches(family, H, P, signs, rt0, target, lower, upper, pre, tip, joint_types, check_tol, out, work):
    """Every closed-form solution of the world tool pose target (4, 4) [m] for a 6R arm of a family
    FAMILY_* with geometry H (6, 3), P (7, 3) [m] (see above) and tool rotation at zero rt0 (3, 3).

    signs (6,): +-1, joint i's axis relative to the shared direction of its parallel group (1 where
    none). lower, upper (6,) limits [rad]; pre, tip, joint_types: the packed chain for the FK check;
    check_tol: the largest entry-wise pose residual accepted [m and -]; out (MAX_BRANCHES, 6) [rad]
    (or (MAX_BRANCHES, 6 + POSE_COLUMNS), see _check_branch); work (KERNEL_WORK,): scratch.
    Returns the number of branches written (each within the limits, FK-checked, distinct).
    Compiled without reference counting (no allocation): numba's atomic reference-count updates
    of the array arguments its inlined helpers bind took a third of the closed form's time.
    """
    h1, h2, h3, h4, h5, h6 = _row(H, 0), _row(H, 1), _row(H, 2), _row(H, 3), _row(H, 4), _row(H, 5)  # joint axes
    p01, p12, p23, p34, p45, p6t = _row(P, 0), _row(P, 1), _row(P, 2), _row(P, 3), _row(P, 4), _row(P, 6)  # offsets
    # R_06 = R_0T rt0^T, applied to vectors only
    x6 = _perp_unit(h6)
    v6 = _r06_times(target, rt0, h6)  # R_06 h6
    vx = _r06_times(target, rt0, x6)  # R_06 x6
    p06 = sub(sub((target[0, 3], target[1, 3], target[2, 3]), p01), _r06_times(target, rt0, p6t))
    cand = work[0:6]
    q = work[6:12]
    polish = work[12:12 + POLISH_WORK]
    count = 0
    if family == FAMILY_THREE_PARALLEL_TWO_INTERSECTING:
        hs = h2
        n1, a1, b1 = sp4(hs, p06, scale(-1.0, h1), dot(hs, add(add(p12, p23), add(p34, p45))))
        for i1 in range(n1):
            q1 = a1 if i1 == 0 else b1
            u6 = rotate(h1, -q1, v6)  # R_01^T R_06 h6
            n5, a5, b5 = sp4(hs, h6, h5, dot(hs, u6))
            for i5 in range(n5):
                q5 = a5 if i5 == 0 else b5
                th = sp1(rotate(h5, q5, h6), u6, hs)  # the angle of R_2 R_3 R_4 about hs
                # q6: rot(h6, q6) x6 = (R_01 R_234 R_45)^T R_06 x6
                w = rotate(h5, -q5, rotate(hs, -th, rotate(h1, -q1, vx)))
                q6 = sp1(x6, w, h6)
                inner = sub(sub(rotate(h1, -q1, p06), p12), rotate(hs, th, p45))
                count = _elbow_branches(inner, p23, p34, h2, h3, th, signs, q1, q5, q6, cand, lower, upper, pre, tip,
                                        joint_types, target, check_tol, out, count, q, polish)
        return count
    # spherical wrist: p06 = R_01 (p12 + R_12 (p23 + R_23 p34)); each subproblem solved once
    if family == FAMILY_SPHERICAL_TWO_PARALLEL:
        n1, a1, b1 = sp4(h2, p06, scale(-1.0, h1), dot(h2, add(add(p12, p23), p34)))
        for i1 in range(n1):
            q1 = a1 if i1 == 0 else b1
            inner = sub(rotate(h1, -q1, p06), p12)
            n3, a3, b3 = sp3(p34, scale(-1.0, p23), h3, norm(inner))
            for i3 in range(n3):
                q3 = a3 if i3 == 0 else b3
                q2 = sp1(add(p23, rotate(h3, q3, p34)), inner, h2)
                count = _spherical_wrist(q1, q2, q3, h1, h2, h3, h4, h5, h6, v6, vx, x6, cand, lower, upper, pre,
                                         tip, joint_types, target, check_tol, out, count, q, polish)
        return count
    n3, a3, b3 = sp3(p34, scale(-1.0, p23), h3, norm(p06))
    for i3 in range(n3):
        q3 = a3 if i3 == 0 else b3
        n12, a1, a2, b1, b2 = sp2(p06, add(p23, rotate(h3, q3, p34)), scale(-1.0, h1), h2)
        for i12 in range(n12):
            q1 = a1 if i12 == 0 else b1
            q2 = a2 if i12 == 0 else b2
            count = _spherical_wrist(q1, q2, q3, h1, h2, h3, h4, h5, h6, v6, vx, x6, cand, lower, upper, pre, tip,
                                     joint_types, target, check_tol, out, count, q, polish)
    return count


@nb.njit(cache=True, nogil=True, inline="always")
def _rotate2(k, t, v, w):
    """rot(k, t) v and rot(k, t) w (one sine and cosine for both)."""
    c = math.cos(t)
    s = math.sin(t)
    kv = dot(k, v)
    kx = cross(k, v)
    kw = dot(k, w)
    ky = cross(k, w)
    return ((c * v[0] + s * kx[0] + (1.0 - c) * kv * k[0],
             c * v[1] + s * kx[1] + (1.0 - c) * kv * k[1],
             c * v[2] + s * kx[2] + (1.0 - c) * kv * k[2]),
            (c * w[0] + s * ky[0] + (1.0 - c) * kw * k[0],
             c * w[1] + s * ky[1] + (1.0 - c) * kw * k[1],
             c * w[2] + s * ky[2] + (1.0 - c) * kw * k[2]))


@nb.njit(cache=True, nogil=True, inline="always")
def _spherical_wrist(q1, q2, q3, h1, h2, h3, h4, h5, h6, v6, vx, x6, cand, lower, upper, pre, tip, joint_types, target,
                     check_tol, out, count, q, work):
    """The wrist joints (q4, q5, q6) of a spherical wrist behind arm joints (q1, q2, q3) [rad]: SP2
    then SP1; each branch checked by _check_branch. Returns the new count."""
    u6, ux = _rotate2(h1, -q1, v6, vx)
    u6, ux = _rotate2(h2, -q2, u6, ux)
    u6, ux = _rotate2(h3, -q3, u6, ux)  # R_03^T R_06 h6, R_03^T R_06 x6
    n45, a4, a5, b4, b5 = sp2(u6, h6, scale(-1.0, h4), h5)
    for i45 in range(n45):
        q4 = a4 if i45 == 0 else b4
        q5 = a5 if i45 == 0 else b5
        q6 = sp1(x6, rotate(h5, -q5, rotate(h4, -q4, ux)), h6)
        _set6(cand, q1, q2, q3, q4, q5, q6)
        count = _check_branch(cand, lower, upper, pre, tip, joint_types, target, check_tol, out, count, q, work)
    return count


@nb.njit(cache=True, nogil=True, inline="always")
def _copy_nearest(v, ref, low, high):
    """The copy v + 2 pi k [rad] nearest ref within [low, high], or v itself when none is in range."""
    two_pi = 2.0 * math.pi
    w = v + two_pi * round((ref - v) / two_pi)
    if w < low:
        w += two_pi
    elif w > high:
        w -= two_pi
    if low - 1e-12 <= w <= high + 1e-12:
        return min(max(w, low), high)
    return v


@nb.njit(cache=True, nogil=True)
def nearest_branch(sols, count, ref, lower, upper, turn, q_out):
    """The branch of sols (count, n) nearest ref (n,) (Euclidean), each of its turn joints (turn (n,)
    bool: range over 2 pi) moved by multiples of 2 pi to the in-limit copy nearest ref; into q_out (n,)."""
    n = ref.shape[0]
    best = math.inf
    for k in range(count):
        d = 0.0
        for j in range(n):
            v = _copy_nearest(sols[k, j], ref[j], lower[j], upper[j]) if turn[j] else sols[k, j]
            d += (v - ref[j]) ** 2
        if d < best:
            best = d
            for j in range(n):
                q_out[j] = _copy_nearest(sols[k, j], ref[j], lower[j], upper[j]) if turn[j] else sols[k, j]


@nb.njit(cache=True, nogil=True)
def settle_branches(sols, prob, settled, pos_err, rot_err, fun):
    """For every row of sols (k, n): settled[k] = the row settled into the limits (continuous joints
    wrapped, all clipped), then its FK re-check pos_err[k] [m], rot_err[k] [rad] and the objective
    fun[k] of the ProblemRecord prob, in one call."""
    for k in range(sols.shape[0]):
        row = settled[k]
        p, r = settle_and_check(sols[k], prob, row)
        pos_err[k] = p
        rot_err[k] = r
        fun[k] = cost(row, prob)
