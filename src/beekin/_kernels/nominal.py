"""The closed form of a near-decomposable 6R arm, compiled: every branch of its nominal chain (the
chain made exactly decomposable, beekin.kinematics.decompose.near_decompose) solved in closed form,
each polished on the true chain by damped Newton steps (Levenberg-Marquardt on the 6x6 geometric
Jacobian), repeats dropped, every answer FK-checked on the true chain; then picked or ordered,
settled and checked at the tool point as the exact closed form's entry call does
(analytic_batch.solve_pose), into the same rows.

Two flat geometry vectors (analytic_batch.pack_geometry) travel with each call: `nominal`, the
nominal chain (its family, H, P, signs, rt0, its packed chain, limits of NOMINAL_LIMIT: none in
effect, no tool point), and `true`, the robot's own chain, limits, tool point and weights (its family slot unused).
For a nominal chain read from the tool back (`reverse`), the nominal pose is the inverse flange
pose and its joints are the true ones in reverse order. The nominal vector's objective-weight
slots (unused by a chain without a tool point or goals) carry the thresholds of _near_singular:
the posture weight's the sine [-], the limit margin's the length [m].
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .analytic import (FAMILY_SPHERICAL_TWO_INTERSECTING, FAMILY_SPHERICAL_TWO_PARALLEL,
                       FAMILY_THREE_PARALLEL_TWO_INTERSECTING, MAX_BRANCHES, POSE_COLUMNS, _into_limits)
from .analytic_geo import FAMILY_SPHERICAL
from .analytic_batch import (_CHECK_TOL, refuses_target, _FAMILY, _TOOL, _W_MARGIN, _W_POSTURE, _W_SOLS, _W_T, BAD_TARGET, CHUNKS,
                             N, WORK_SIZE, _flange_into, _rows_into, _unpack, family_branches)
from .fk import fk_pose_scalars
from .jacobian import fk_jacobian_into
from .lm import damped_solve
from .newton import pose_error_into
from .subproblems import cross, norm, rotate, sp4

NOMINAL_LIMIT = 2.0 * np.pi  # [rad] the nominal chain's limits, every joint: none in effect (its branches come in
# [-pi, pi]; a branch outside the true limits may polish into them, and is wanted for _near_singular)
NOMINAL_CHECK_TOL = 1e-3  # [m and -] the nominal closed form's own FK check (on the nominal chain): loose, a
# branch is only a start of the polish (near a singularity of the nominal chain its subproblems lose accuracy)
POLISH_EVALUATIONS = 200  # FK + Jacobian evaluations at most per branch's polish
POLISH_TOL = 1e-12  # [m and -] a polish stops once the entry-wise pose residual is below this,
ROUNDING = 1e-11  # [m and -] ... or at its first rejected step once below this (rounding: no step lowers it)
DISTINCT = 1e-7  # [rad] polished branches closer than this (max-norm) are one

# stats (STATS,) int64 written by nominal_pose
STAT_NOMINAL, STAT_KEPT, STAT_UNCONVERGED, STAT_MERGED, STAT_OUTSIDE, STAT_SINGULAR = 0, 1, 2, 3, 4, 5
STATS = 6

_REVOLUTE = np.zeros(N, dtype=np.int8)


@nb.njit(cache=True, nogil=True)
def polish_on_chain(pre, tip, joint_types, q, target, max_evaluations, tol, work):
    """Levenberg-Marquardt (damped Newton) steps moving q (6,) [rad] in place towards the flange
    pose target (4, 4) [m] of the chain pre (6, 4, 4), tip (4, 4): dq = J^T (J J^T + mu I)^-1 e on
    the geometric Jacobian at the flange, e the pose error twist; a step is accepted when it lowers
    |e|^2 (then mu / 10, down to 1e-15: Gauss-Newton, quadratic convergence near the root), else
    mu x 10; steps capped at 0.5 rad; no limits (the caller maps the root into them). Stops once the
    entry-wise pose residual is below tol [m and -], after max_evaluations FK + Jacobian
    evaluations, when mu exceeds 1e3 (no descent left: the nominal branch has no true root near
    it), or at a rejected step once below ROUNDING. work (POLISH_SCRATCH,): scratch. Returns the final entry-wise residual."""
    axes = work[0:36].reshape((6, 6))
    pose = work[36:52].reshape((4, 4))
    jac = work[52:88].reshape((6, 6))
    point = work[88:91]
    rhs = work[91:97]
    a = work[97:133].reshape((6, 6))
    y = work[133:139]
    q_try = work[139:145]
    for r in range(3):
        point[r] = tip[r, 3]
    fk_jacobian_into(pre, tip, joint_types, point, q, axes, pose, jac)
    err = _residual(pose, target)
    pose_error_into(pose, target, rhs)
    sq = _squared(rhs)
    mu = 1e-12
    evaluations = 1
    while err > tol and evaluations < max_evaluations and mu < 1e3:
        damped_solve(jac, 6, mu, rhs, a, y)
        big = 0.0
        for j in range(6):
            s = 0.0
            for r in range(6):
                s += jac[r, j] * y[r]
            q_try[j] = s
            big = max(big, abs(s))
        cap = 0.5 / big if big > 0.5 else 1.0
        for j in range(6):
            q_try[j] = q[j] + cap * q_try[j]
        fk_jacobian_into(pre, tip, joint_types, point, q_try, axes, pose, jac)
        evaluations += 1
        pose_error_into(pose, target, rhs)
        trial = _squared(rhs)
        if trial < sq:
            sq = trial
            err = _residual(pose, target)
            for j in range(6):
                q[j] = q_try[j]
            mu = max(0.1 * mu, 1e-15)
        else:  # rejected: back to q (its Jacobian and error), more damping; done if q is as good as rounding allows
            if err <= ROUNDING:
                break
            mu *= 10.0
            fk_jacobian_into(pre, tip, joint_types, point, q, axes, pose, jac)
            pose_error_into(pose, target, rhs)
    return err


@nb.njit(cache=True, nogil=True, inline="always")
def _squared(v):
    s = 0.0
    for r in range(6):
        s += v[r] * v[r]
    return s


POLISH_SCRATCH = 145
NEWTON_STEPS = 6  # undamped Newton steps at most before the damped polish takes over
NEWTON_SCRATCH = 36 + 16 + 6 + 6 + 36 + 3 + 6  # lu, pose, rhs, dq, axes, point, pivots (as floats)


@nb.njit(cache=True, nogil=True, inline="always")
def _lu_solve_into(lu, piv, rhs, dq):
    """dq (6,) = J^-1 rhs for the LU factors lu (6, 6) and row swaps piv (6,) of _lu_factor
    (rhs is permuted in place)."""
    for c in range(6):
        p = int(piv[c])
        if p != c:
            t = rhs[c]
            rhs[c] = rhs[p]
            rhs[p] = t
    for r in range(6):
        v = rhs[r]
        for j in range(r):
            v -= lu[r, j] * dq[j]
        dq[r] = v
    for r in range(5, -1, -1):
        v = dq[r]
        for j in range(r + 1, 6):
            v -= lu[r, j] * dq[j]
        dq[r] = v / lu[r, r]


@nb.njit(cache=True, nogil=True, inline="always")
def _lu_factor(lu, piv):
    """LU factorisation of lu (6, 6) in place with partial pivoting (piv[c]: the row swapped into
    row c at step c). False when a pivot is below 1e-12 (a singular Jacobian)."""
    for c in range(6):
        best = c
        for r in range(c + 1, 6):
            if abs(lu[r, c]) > abs(lu[best, c]):
                best = r
        piv[c] = best
        if best != c:
            for j in range(6):
                t = lu[c, j]
                lu[c, j] = lu[best, j]
                lu[best, j] = t
        if abs(lu[c, c]) < 1e-12:
            return False
        for r in range(c + 1, 6):
            f = lu[r, c] / lu[c, c]
            lu[r, c] = f
            for j in range(c + 1, 6):
                lu[r, j] -= f * lu[c, j]
    return True


@nb.njit(cache=True, nogil=True)
def newton_polish(pre, tip, joint_types, q, target, tol, work):
    """Undamped Newton steps moving q (6,) [rad] in place towards the flange pose target (4, 4) [m]
    of the chain pre, tip: dq = J^-1 e on the geometric Jacobian at the flange (LU with partial
    pivoting), e the pose error twist. From a nominal branch (a residual of the order of the
    calibration offsets) the error squares at every step: three steps reach rounding. Stops below
    tol, after NEWTON_STEPS, at a singular Jacobian, or once a step fails to divide the residual by
    4 (the caller then polishes with damping, polish_on_chain). work (NEWTON_SCRATCH,): scratch.
    Returns the final entry-wise residual [m and -]."""
    lu = work[0:36].reshape((6, 6))
    pose = work[36:52].reshape((4, 4))
    rhs = work[52:58]
    dq = work[58:64]
    axes = work[64:100].reshape((6, 6))
    point = work[100:103]
    piv = work[103:109]
    for r in range(3):
        point[r] = tip[r, 3]
    fk_jacobian_into(pre, tip, joint_types, point, q, axes, pose, lu)
    err = _residual(pose, target)
    for _ in range(NEWTON_STEPS):
        if err <= tol:
            return err
        pose_error_into(pose, target, rhs)
        if not _lu_factor(lu, piv):
            return err
        _lu_solve_into(lu, piv, rhs, dq)
        for j in range(6):
            q[j] += dq[j]
        fk_jacobian_into(pre, tip, joint_types, point, q, axes, pose, lu)
        new = _residual(pose, target)
        if not new < 0.25 * err:
            return new
        err = new
    return err


@nb.njit(cache=True, nogil=True, inline="always")
def _residual(pose, target):
    """Largest absolute entry-wise difference of the (4, 4) poses' top three rows [m and -]."""
    e = 0.0
    for r in range(3):
        for c in range(4):
            e = max(e, abs(pose[r, c] - target[r, c]))
    return e


@nb.njit(cache=True, nogil=True)
def _invert_into(T, out):
    """out (4, 4) = the inverse of the homogeneous transform T (4, 4)."""
    for r in range(3):
        for c in range(3):
            out[r, c] = T[c, r]
    for r in range(3):
        out[r, 3] = -(T[0, r] * T[0, 3] + T[1, r] * T[1, 3] + T[2, r] * T[2, 3])
        out[3, r] = 0.0
    out[3, 3] = 1.0


@nb.njit(cache=True, nogil=True, inline="always")
def _spherical(family):
    return (family == FAMILY_SPHERICAL_TWO_PARALLEL or family == FAMILY_SPHERICAL_TWO_INTERSECTING
            or family == FAMILY_SPHERICAL)


@nb.njit(cache=True, nogil=True)
def _near_singular(family, H, P, rt0, target, sols, k, sine, length, w, v6):
    """Whether the nominal chain's pose target (4, 4) [m] is within `sine` [-] of a wrist
    singularity on one of its k branches sols (k, 6) [rad] (axis 6 parallel to axis 4 of a
    spherical wrist, or to the parallel axes 2-4; this depends on q5 alone), or for a spherical
    wrist within `length` [m] of the shoulder singularity (the wrist centre on axis 1). There the
    nominal chain's solutions form a continuum (or two roots meet), which the true chain's
    isolated roots lie near but anywhere along: one polished root per nominal branch may miss some.
    w, v6 (3,): scratch."""
    a = 3 if _spherical(family) else 1  # the axis that axis 6 aligns with at the wrist singularity
    ha = (H[a, 0], H[a, 1], H[a, 2])
    h1 = (H[0, 0], H[0, 1], H[0, 2])
    h5 = (H[4, 0], H[4, 1], H[4, 2])
    h6 = (H[5, 0], H[5, 1], H[5, 2])
    for b in range(k):
        if norm(cross(ha, rotate(h5, sols[b, 4], h6))) < sine:
            return True
    # R_06 = R_0T rt0^T: the wrist centre (the flange position less R_06 p6t, relative to axis 1's point), R_06 h6
    for r in range(3):
        v = 0.0
        u = 0.0
        for c in range(3):
            m = 0.0
            for j in range(3):
                m += target[r, j] * rt0[c, j]
            v += m * P[6, c]
            u += m * H[5, c]
        w[r] = target[r, 3] - v - P[0, r]
        v6[r] = u
    if _spherical(family):
        return norm(cross(h1, (w[0], w[1], w[2]))) < length
    v6t = (v6[0], v6[1], v6[2])
    if family == FAMILY_THREE_PARALLEL_TWO_INTERSECTING:  # the q1 of the kernel's first step (SP4), where the
        d = 0.0                                              # nominal may have no q5 at all (a tangent SP4)
        for i in range(1, 5):
            d += ha[0] * P[i, 0] + ha[1] * P[i, 1] + ha[2] * P[i, 2]
        n1, a1, b1 = sp4(ha, (w[0], w[1], w[2]), (-h1[0], -h1[1], -h1[2]), d)
        for i1 in range(n1):
            if norm(cross(ha, rotate(h1, -(a1 if i1 == 0 else b1), v6t))) < sine:
                return True
        return False
    # (subproblem 6 gives q1 with q5): some turn of axis 1 aligns axis 6 with the parallel axes
    c1 = abs(ha[0] * h1[0] + ha[1] * h1[1] + ha[2] * h1[2])
    c6 = abs(v6t[0] * h1[0] + v6t[1] * h1[1] + v6t[2] * h1[2])
    return abs(c1 - c6) < sine


# the float64 scratch of one pose's polished branches (_polished_into): the nominal target, the nominal
# branches, a branch being polished, the two polishes' scratch, _near_singular's two vectors
_S_TARGET = 0
_S_SOLS = _S_TARGET + 16
_S_Q = _S_SOLS + MAX_BRANCHES * N
_S_WORK = _S_Q + N
_S_NEWTON = _S_WORK + POLISH_SCRATCH
_S_W = _S_NEWTON + NEWTON_SCRATCH
_S_V6 = _S_W + 3
POSE_SCRATCH = _S_V6 + 3


@nb.njit(cache=True, nogil=True)
def polished_branches(nominal, true, reverse, T, out, stats):
    """Every branch of the flange pose T (4, 4) [m] of a near-decomposable arm: the nominal chain's
    closed-form branches (geometry vector `nominal`, read from the tool back when reverse), each
    polished on the true chain (`true`'s pre, tip) by polish_on_chain, mapped into the true limits
    (the 2 pi representative nearest the middle), repeats (DISTINCT) dropped. out (MAX_BRANCHES,
    6 + POSE_COLUMNS): each kept branch's angles [rad] then its flange pose by FK on the true chain
    (as analytic._check_branch writes them); stats (STATS,) int64: nominal branches, kept, not
    converged by the polish (residual above the true geometry's check tolerance), merged into a
    kept one, outside the limits once polished, and 1 when the pose is near a singularity of the
    nominal chain (_near_singular), else 0. Returns the number kept."""
    return _polished_into(nominal, true, reverse, T, out, stats, np.empty(POSE_SCRATCH))


@nb.njit(cache=True, nogil=True)
def _polished_into(nominal, true, reverse, T, out, stats, scratch):
    """polished_branches with its scratch (POSE_SCRATCH,) float64 given (allocated once per chunk
    of a batch); the same arithmetic, the same answers."""
    Hn, Pn, sn, rt0, lo_n, hi_n, cont_n, turn_n, centre_n, tool_n, tip_n, pre_n = _unpack(nominal)
    H, P, s_, r_, lower, upper, cont, turn, centre, tool, tip, pre = _unpack(true)
    check_tol = true[_CHECK_TOL]
    target = scratch[_S_TARGET:_S_TARGET + 16].reshape((4, 4))
    if reverse:
        _invert_into(T, target)
    else:
        for r in range(4):
            for c in range(4):
                target[r, c] = T[r, c]
    sols = scratch[_S_SOLS:_S_Q].reshape((MAX_BRANCHES, N))
    k_nominal = family_branches(int(nominal[_FAMILY]), Hn, Pn, sn, rt0, target, lo_n, hi_n, pre_n, tip_n, _REVOLUTE,
                                NOMINAL_CHECK_TOL, sols)
    for i in range(STATS):
        stats[i] = 0
    stats[STAT_NOMINAL] = k_nominal
    if _near_singular(int(nominal[_FAMILY]), Hn, Pn, rt0, target, sols, k_nominal, nominal[_W_POSTURE],
                      nominal[_W_MARGIN], scratch[_S_W:_S_W + 3], scratch[_S_V6:_S_V6 + 3]):
        stats[STAT_SINGULAR] = 1
    q = scratch[_S_Q:_S_WORK]
    work = scratch[_S_WORK:_S_NEWTON]
    newton = scratch[_S_NEWTON:_S_W]
    count = 0
    for b in range(k_nominal):
        for j in range(N):
            q[j] = sols[b, N - 1 - j] if reverse else sols[b, j]
        err = newton_polish(pre, tip, _REVOLUTE, q, T, POLISH_TOL, newton)
        if not err <= ROUNDING:
            for j in range(N):  # the damped polish from the nominal branch again (Newton may have strayed)
                q[j] = sols[b, N - 1 - j] if reverse else sols[b, j]
            err = polish_on_chain(pre, tip, _REVOLUTE, q, T, POLISH_EVALUATIONS, POLISH_TOL, work)
        if not err <= check_tol:
            stats[STAT_UNCONVERGED] += 1
            continue
        if not _into_limits(q, lower, upper, q):
            stats[STAT_OUTSIDE] += 1
            continue
        repeat = False
        for k in range(count):
            d = 0.0
            for j in range(N):
                d = max(d, abs(out[k, j] - q[j]))
            if d < DISTINCT:
                repeat = True
                break
        if repeat:
            stats[STAT_MERGED] += 1
            continue
        pose = fk_pose_scalars(pre, tip, _REVOLUTE, q)
        for j in range(N):
            out[count, j] = q[j]
        for j in range(POSE_COLUMNS):
            out[count, N + j] = pose[j]
        count += 1
    stats[STAT_KEPT] = count
    return count


@nb.njit(cache=True, nogil=True)
def nominal_pose(nominal, true, reverse, position, rotation, ref, mode, out, stats):
    """analytic_batch.solve_pose for a near-decomposable arm: every branch of the tool-point target
    position (3,) [m], rotation (3, 3) (polished_branches), then picked (mode 0) or ordered (mode 1)
    with ref, settled and FK-checked at the tool point into out (MAX_BRANCHES, ROW_WIDTH), exactly
    as there. stats (STATS,) int64: as polished_branches (left as given for a BAD_TARGET). Returns
    the rows written (0: none within reach, convergence and the limits), or BAD_TARGET for a target
    the fast path refuses."""
    return _nominal_pose_into(nominal, true, reverse, position, rotation, ref, mode, out, stats, np.empty(WORK_SIZE),
                              np.empty(MAX_BRANCHES, dtype=np.int64), np.empty(POSE_SCRATCH))


@nb.njit(cache=True, nogil=True)
def _nominal_pose_into(nominal, true, reverse, position, rotation, ref, mode, out, stats, work, order, scratch):
    """nominal_pose with its scratch given: work (WORK_SIZE,) float64, order (MAX_BRANCHES,) int64,
    scratch (POSE_SCRATCH,) float64 (allocated once per chunk of a batch)."""
    if refuses_target(true, position, rotation):
        return BAD_TARGET
    T = work[_W_T:_W_T + 16].reshape((4, 4))
    _flange_into(position, rotation, true[_TOOL:_TOOL + 3], T)
    sols = work[_W_SOLS:_W_T].reshape((MAX_BRANCHES, N + POSE_COLUMNS))
    k = _polished_into(nominal, true, reverse, T, sols, stats, scratch)
    if k == 0:
        return 0
    return _rows_into(true, position, rotation, ref, mode, out, k, work, order)


@nb.njit(cache=True, parallel=True)
def nominal_many(nominal, true, reverse, positions, rotations, out, counts, stats, mode):
    """nominal_pose for m targets in parallel, ref of length 0: positions (m, 3) [m], rotations
    (m, 3, 3). mode 0: out (m, 1, ROW_WIDTH), the polished branch nearest the middle of the limits;
    mode 1: out (m, MAX_BRANCHES, ROW_WIDTH), every polished branch in branch order. counts (m,)
    int64: nominal_pose's return per target (the rows written, 0 for none, BAD_TARGET); stats (m,
    STATS) int64 (zeros on entry): nominal_pose's per target. A target without a row has nothing
    written in out. The batch is cut into analytic_batch.CHUNKS chunks whatever the thread count
    (each target's answer is nominal_pose's, bit for bit), the scratch allocated once per chunk."""
    m = positions.shape[0]
    chunks = min(m, CHUNKS)
    empty = np.empty(0)
    for c in nb.prange(chunks):
        lo = (np.int64(c) * m) // chunks
        hi = ((np.int64(c) + 1) * m) // chunks
        work = np.empty(WORK_SIZE)
        order = np.empty(MAX_BRANCHES, dtype=np.int64)
        scratch = np.empty(POSE_SCRATCH)
        for k in range(lo, hi):
            counts[k] = _nominal_pose_into(nominal, true, reverse, positions[k], rotations[k], empty, mode, out[k],
                                           stats[k], work, order, scratch)
