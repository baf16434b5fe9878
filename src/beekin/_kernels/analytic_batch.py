"""The closed form's compiled entry points: one call per pose (or per batch) that solves every branch
(analytic.decomposed_ik_kernel), picks or orders them, settles each into the limits and FK-checks it
at the tool point, so that the Python side makes one kernel call and builds results from its table.

Everything a closed form needs about one robot and problem template (the decomposition, the packed
chain, limits, tool point, weights) travels in one flat float64 vector `geom` built once by
``pack_geometry``: a numba call costs ~0.25 us per array argument and ~7 us for a record, more than
the whole closed form, so the per-call arguments are a handful of arrays.

Output rows (ROW_WIDTH = 10 columns): q (6,) [rad], position error [m], orientation error [rad],
objective [m], the number of in-limit 2 pi copies of the row (its turn joints moved by whole turns).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .analytic import (FAMILY_SPHERICAL_TWO_INTERSECTING, FAMILY_SPHERICAL_TWO_PARALLEL,
                       FAMILY_THREE_PARALLEL_TWO_INTERSECTING, KERNEL_WORK, MAX_BRANCHES, POSE_COLUMNS,
                       decomposed_branches, decomposed_ik_kernel, nearest_branch)
from .analytic_geo import FAMILY_SPHERICAL, FAMILY_THREE_PARALLEL, geo_ik_kernel
from .fk import fk_pose_scalars
from .limits import settle_into
from .objective import margin_penalty, rms_distance
from .rotation import rotation_angle_scalars, rotation_defect

N = 6
ROW_WIDTH = N + 4
COL_POS, COL_ROT, COL_FUN, COL_COPIES = N, N + 1, N + 2, N + 3
BAD_TARGET = -1  # returned for a target that is not finite, not a rotation (to 1e-13) or beyond max_position

# geom layout: scalars, then the arrays, each flat
_FAMILY, _W_ROT, _W_POSTURE, _W_MARGIN, _CHECK_TOL, _MAX_POSITION = 0, 1, 2, 3, 4, 5
_H = 6
_P = _H + 18
_SIGNS = _P + 21
_RT0 = _SIGNS + 6
_LOWER = _RT0 + 9
_UPPER = _LOWER + 6
_CONT = _UPPER + 6
_TURN = _CONT + 6
_CENTRE = _TURN + 6
_TOOL = _CENTRE + 6
_TIP = _TOOL + 3
_PRE = _TIP + 16
GEOM_SIZE = _PRE + 16 * N


@nb.njit(cache=True, nogil=True)
def family_branches(family, H, P, signs, rt0, target, lower, upper, pre, tip, joint_types, check_tol, out):
    """The family kernels' one dispatch: every branch of the flange pose target (4, 4) [m] for a 6R
    arm of family `family`, with the arguments and result of analytic.decomposed_ik_kernel (out
    (MAX_BRANCHES, 6) [rad]; returns the number of branches written). A new family kernel with that
    signature is registered by one line here, ``if family == ITS_CODE: return its_kernel(...)``,
    and is then reached by solve, solve_all, their batches and the CLI alike."""
    if family == FAMILY_SPHERICAL or family == FAMILY_THREE_PARALLEL:  # subproblems 5 and 6
        return geo_ik_kernel(family, H, P, signs, rt0, target, lower, upper, pre, tip, joint_types, check_tol, out)
    return decomposed_ik_kernel(family, H, P, signs, rt0, target, lower, upper, pre, tip, joint_types, check_tol, out)


@nb.njit(cache=True, nogil=True)
def pack_geometry(family, H, P, signs, rt0, lower, upper, continuous, turn, centre, point_tool, tip, pre,
                  w_rot, w_posture, w_margin, check_tol, max_position):
    """The flat (GEOM_SIZE,) float64 vector the entry kernels read: family (a FAMILY_* code), H (6, 3),
    P (7, 3) [m], signs (6,), rt0 (3, 3) (analytic.decomposed_ik_kernel); lower, upper (6,) [rad];
    continuous, turn (6,) bool; centre (6,) [rad] (q_ref or the middle of the limits); point_tool (3,)
    [m] in the tool frame; tip (4, 4), pre (6, 4, 4): the packed chain; w_rot [m/rad], w_posture
    [m/rad], w_margin [m]: the objective's weights; check_tol: the largest entry-wise FK residual of a
    branch [m and -]; max_position [m]: the largest target coordinate accepted."""
    g = np.zeros(GEOM_SIZE)
    g[_FAMILY] = family
    g[_W_ROT] = w_rot
    g[_W_POSTURE] = w_posture
    g[_W_MARGIN] = w_margin
    g[_CHECK_TOL] = check_tol
    g[_MAX_POSITION] = max_position
    g[_H:_H + 18] = H.ravel()
    g[_P:_P + 21] = P.ravel()
    g[_SIGNS:_SIGNS + 6] = signs
    g[_RT0:_RT0 + 9] = rt0.ravel()
    for j in range(N):
        g[_LOWER + j] = lower[j]
        g[_UPPER + j] = upper[j]
        g[_CONT + j] = 1.0 if continuous[j] else 0.0
        g[_TURN + j] = 1.0 if turn[j] else 0.0
        g[_CENTRE + j] = centre[j]
    g[_TOOL:_TOOL + 3] = point_tool
    g[_TIP:_TIP + 16] = tip.ravel()
    g[_PRE:_PRE + 16 * N] = pre.ravel()
    return g


@nb.njit(cache=True, nogil=True, inline="always")
def _copies_count(q, lower, upper, turn):
    """The number of in-limit 2 pi copies of q (n,) (q itself included): the product over turn joints."""
    two_pi = 2.0 * math.pi
    c = 1
    for j in range(q.shape[0]):
        if turn[j]:
            lo = math.ceil((lower[j] - q[j]) / two_pi - 1e-12)
            hi = math.floor((upper[j] - q[j]) / two_pi + 1e-12)
            c *= max(1, int(hi - lo) + 1)
    return c


@nb.njit(cache=True, nogil=True, inline="always")
def _finish_row(cand, row, lower, upper, cont, turn, centre, tool, tip, pre, jt, w_rot, w_posture, w_margin,
                position, rotation, checked):
    """row (ROW_WIDTH,) = cand (6,) settled (continuous joints wrapped, all clipped), its FK errors at
    the tool point, its objective and its copy count. checked: a branch row (6 + POSE_COLUMNS,) of
    the family kernel (angles, then the flange pose FK gave for them) or length 0: when the settled
    angles are those angles exactly, that pose is the FK of the answer and is not computed again."""
    q = row[:N]
    settle_into(cand, lower, upper, cont, q)
    same = checked.shape[0] == N + POSE_COLUMNS
    if same:
        for j in range(N):
            if q[j] != checked[j]:
                same = False
                break
    if same:
        r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = (
            checked[6], checked[7], checked[8], checked[9], checked[10], checked[11], checked[12], checked[13],
            checked[14], checked[15], checked[16], checked[17])
    else:
        r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = fk_pose_scalars(pre, tip, jt, q)
    dx = r00 * tool[0] + r01 * tool[1] + r02 * tool[2] + px - position[0]
    dy = r10 * tool[0] + r11 * tool[1] + r12 * tool[2] + py - position[1]
    dz = r20 * tool[0] + r21 * tool[1] + r22 * tool[2] + pz - position[2]
    pe = math.sqrt(dx * dx + dy * dy + dz * dz)
    re = rotation_angle_scalars(rotation, r00, r01, r02, r10, r11, r12, r20, r21, r22)
    f = pe + w_rot * re
    if w_posture != 0.0:  # objective.secondary_cost, from the fields
        f += w_posture * rms_distance(q, centre)
    if w_margin != 0.0:
        f += w_margin * margin_penalty(q, lower, upper)
    row[COL_POS] = pe
    row[COL_ROT] = re
    row[COL_FUN] = f
    row[COL_COPIES] = _copies_count(q, lower, upper, turn)


@nb.njit(cache=True, nogil=True, inline="always")
def _unpack(geom):
    """The arrays packed in geom, as views: (H, P, signs, rt0, lower, upper, continuous, turn, centre,
    point_tool, tip, pre); continuous and turn as 1.0 / 0.0 (a test of a float is its truth: no
    boolean array allocated). Views cost no reference count in the callers compiled without one."""
    return (geom[_H:_H + 18].reshape((6, 3)), geom[_P:_P + 21].reshape((7, 3)), geom[_SIGNS:_SIGNS + 6],
            geom[_RT0:_RT0 + 9].reshape((3, 3)), geom[_LOWER:_LOWER + N], geom[_UPPER:_UPPER + N],
            geom[_CONT:_CONT + N], geom[_TURN:_TURN + N], geom[_CENTRE:_CENTRE + N],
            geom[_TOOL:_TOOL + 3], geom[_TIP:_TIP + 16].reshape((4, 4)), geom[_PRE:_PRE + 16 * N].reshape((N, 4, 4)))


# the float64 scratch of one pose (_branches_into, _rows_into): the family kernel's rows, the flange
# pose, a candidate, the distances of the ordering, the family kernel's own scratch
_W_SOLS = 0
_W_T = _W_SOLS + MAX_BRANCHES * (N + POSE_COLUMNS)
_W_CAND = _W_T + 16
_W_DIST = _W_CAND + N
_W_KERNEL = _W_DIST + MAX_BRANCHES
WORK_SIZE = _W_KERNEL + KERNEL_WORK
_REVOLUTE = np.zeros(N, dtype=np.int8)  # the joint types (the closed form covers revolute joints only)


@nb.njit(cache=True, nogil=True)
def refuses_target(geom, position, rotation) -> bool:
    """Whether the one-call kernels refuse the target position (3,) [m], rotation (3, 3): a
    rotation that is not proper orthonormal to 1e-13, or a coordinate beyond geom's largest
    position (the caller's general route then says why in one line)."""
    defect, det = rotation_defect(rotation)
    if not (defect <= 1e-13 and det > 0.0):
        return True
    lim = geom[_MAX_POSITION]
    for r in range(3):
        if not abs(position[r]) <= lim:
            return True
    return False


@nb.njit(cache=True, nogil=True)
def solve_pose(geom, position, rotation, ref, mode, out):
    """Every closed-form branch of one tool-point target: position (3,) [m], rotation (3, 3).

    mode 0 (beekin.solve): out[0] = the branch nearest ref (6,) [rad] (Euclidean; turn joints moved
    to their in-limit copy nearest it), or nearest the middle of the limits when ref has length 0.
    mode 1 (beekin.solve_all): out[:k] = every branch; with ref (12,) = (reference (6,), weights
    (6,)) each moved to its copy nearest the reference and ordered by weighted distance to it (stable,
    continuous joints wrapped), with ref of length 0 in branch order (each nearest the middle).
    out (MAX_BRANCHES, ROW_WIDTH), see the module. Returns the rows written (0: no branch within
    reach and the limits), or BAD_TARGET (nothing written) for a target the fast path refuses.
    """
    if refuses_target(geom, position, rotation):
        return BAD_TARGET
    work = np.empty(WORK_SIZE)
    order = np.empty(MAX_BRANCHES, dtype=np.int64)
    k = _branches(geom, position, rotation, work)
    if k == 0:
        return 0
    return _rows_into(geom, position, rotation, ref, mode, out, k, work, order)


@nb.njit(cache=True, nogil=True, inline="always")
def _is_flat(family):
    """True for the families of analytic.decomposed_branches (compiled without reference counting)."""
    return (family == FAMILY_SPHERICAL_TWO_PARALLEL or family == FAMILY_SPHERICAL_TWO_INTERSECTING
            or family == FAMILY_THREE_PARALLEL_TWO_INTERSECTING)


@nb.njit(cache=True, nogil=True, inline="always")
def _branches(geom, position, rotation, work):
    """The family kernel's branches of the target into work's rows (see _branches_into); returns k."""
    if _is_flat(int(geom[_FAMILY])):
        return _branches_into(geom, position, rotation, work)
    return _geo_branches_into(geom, position, rotation, work)


@nb.njit(cache=True, nogil=True, inline="always")
def _flange_into(position, rotation, tool, T):
    """T (4, 4) = the flange pose of a tool-point target: the target carries the tool point, the chain
    ends at the flange."""
    for r in range(3):
        for c in range(3):
            T[r, c] = rotation[r, c]
        T[r, 3] = position[r] - (rotation[r, 0] * tool[0] + rotation[r, 1] * tool[1] + rotation[r, 2] * tool[2])
        T[3, r] = 0.0
    T[3, 3] = 1.0


@nb.njit(cache=True, nogil=True, _nrt=False)
def _branches_into(geom, position, rotation, work):
    """Every branch (analytic.decomposed_branches) of the target position (3,) [m], rotation (3, 3)
    of a family it solves, into work[_W_SOLS:] as rows (MAX_BRANCHES, 6 + POSE_COLUMNS) (angles,
    checked flange pose); work (WORK_SIZE,). Returns the count. No reference counting (no allocation)."""
    H, P, signs, rt0, lower, upper, cont, turn, centre, tool, tip, pre = _unpack(geom)
    T = work[_W_T:_W_T + 16].reshape((4, 4))
    _flange_into(position, rotation, tool, T)
    sols = work[_W_SOLS:_W_T].reshape((MAX_BRANCHES, N + POSE_COLUMNS))
    return decomposed_branches(int(geom[_FAMILY]), H, P, signs, rt0, T, lower, upper, pre, tip, _REVOLUTE,
                               geom[_CHECK_TOL], sols, work[_W_KERNEL:_W_KERNEL + KERNEL_WORK])


@nb.njit(cache=True, nogil=True)
def _geo_branches_into(geom, position, rotation, work):
    """_branches_into for the families of analytic_geo (which allocate their own scratch)."""
    H, P, signs, rt0, lower, upper, cont, turn, centre, tool, tip, pre = _unpack(geom)
    T = work[_W_T:_W_T + 16].reshape((4, 4))
    _flange_into(position, rotation, tool, T)
    sols = work[_W_SOLS:_W_T].reshape((MAX_BRANCHES, N + POSE_COLUMNS))
    return family_branches(int(geom[_FAMILY]), H, P, signs, rt0, T, lower, upper, pre, tip, _REVOLUTE,
                           geom[_CHECK_TOL], sols)


@nb.njit(cache=True, nogil=True, _nrt=False)
def _rows_into(geom, position, rotation, ref, mode, out, k, work, order):
    """solve_pose's rows (mode, ref, out as there) from the k >= 1 branches in work (_branches_into):
    picked or ordered, settled, FK-checked at the tool point. order (MAX_BRANCHES,) int64: scratch.
    Returns the rows written. No reference counting (no allocation)."""
    H, P, signs, rt0, lower, upper, cont, turn, centre, tool, tip, pre = _unpack(geom)
    jt = _REVOLUTE
    sols = work[_W_SOLS:_W_T].reshape((MAX_BRANCHES, N + POSE_COLUMNS))
    cand = work[_W_CAND:_W_CAND + N]
    w_rot = geom[_W_ROT]
    w_posture = geom[_W_POSTURE]
    w_margin = geom[_W_MARGIN]
    if mode == 0:
        if ref.shape[0] == N:
            nearest_branch(sols, k, ref, lower, upper, turn, cand)
        else:
            for j in range(N):  # the middle of the limits, in `out`'s first row until the answer is there
                out[0, j] = 0.5 * (lower[j] + upper[j])
            nearest_branch(sols, k, out[0, :N], lower, upper, turn, cand)
        best = -1
        for i in range(k):  # the branch picked, when no turn joint was moved (its checked pose applies)
            same = True
            for j in range(N):
                if sols[i, j] != cand[j]:
                    same = False
                    break
            if same:
                best = i
                break
        _finish_row(cand, out[0], lower, upper, cont, turn, centre, tool, tip, pre, jt, w_rot, w_posture,
                    w_margin, position, rotation, sols[best] if best >= 0 else sols[0, :0])
        return 1
    if ref.shape[0] != 2 * N:
        for i in range(k):
            _finish_row(sols[i, :N], out[i], lower, upper, cont, turn, centre, tool, tip, pre, jt, w_rot, w_posture,
                        w_margin, position, rotation, sols[i])
        return k
    # copies nearest the reference, then a stable insertion sort by weighted distance
    dist = work[_W_DIST:_W_DIST + MAX_BRANCHES]
    two_pi = 2.0 * math.pi
    for i in range(k):
        d2 = 0.0
        for j in range(N):
            v = sols[i, j]
            if turn[j]:
                w = v + two_pi * round((ref[j] - v) / two_pi)
                if w < lower[j]:
                    w += two_pi
                elif w > upper[j]:
                    w -= two_pi
                if lower[j] - 1e-12 <= w <= upper[j] + 1e-12:
                    v = min(max(w, lower[j]), upper[j])
                sols[i, j] = v
            d = v - ref[j]
            if cont[j]:
                d = (d + math.pi) % two_pi - math.pi
            d *= ref[N + j]
            d2 += d * d
        dist[i] = math.sqrt(d2)
        p = i
        while p > 0 and dist[order[p - 1]] > dist[i]:
            order[p] = order[p - 1]
            p -= 1
        order[p] = i
    for i in range(k):  # (a turn joint moved by 2 pi: fresh FK, as sols[i, :N] no longer matches)
        _finish_row(sols[order[i], :N], out[i], lower, upper, cont, turn, centre, tool, tip, pre, jt, w_rot,
                    w_posture, w_margin, position, rotation, sols[order[i], :0])
    return k


@nb.njit(cache=True, nogil=True, _nrt=False)
def _unreached_into(geom, position, rotation, row, work):
    """row (ROW_WIDTH,) = the middle of the limits, settled and checked against the target (the
    row solve_many reports for a target without a branch); work (WORK_SIZE,): scratch."""
    H, P, signs, rt0, lower, upper, cont, turn, centre, tool, tip, pre = _unpack(geom)
    mid = work[_W_CAND:_W_CAND + N]
    for j in range(N):
        mid[j] = 0.5 * (lower[j] + upper[j])
    _finish_row(mid, row, lower, upper, cont, turn, centre, tool, tip, pre, _REVOLUTE, geom[_W_ROT],
                geom[_W_POSTURE], geom[_W_MARGIN], position, rotation, mid[:0])


CHUNKS = 64  # a batch is cut into this many chunks (fixed, so answers never depend on the thread count)


@nb.njit(cache=True, parallel=True)
def solve_many(geom, positions, rotations, out, counts, mode):
    """solve_pose for m validated targets in parallel: positions (m, 3) [m], rotations (m, 3, 3).
    mode 0: out (m, 1, ROW_WIDTH), the branch nearest the middle of the limits; mode 1: out (m,
    MAX_BRANCHES, ROW_WIDTH), every branch in branch order. counts (m,) int64: the branches each
    target has; a target without one gets one row, the middle of the limits checked, and count 0.
    The scratch is allocated once per chunk."""
    m = positions.shape[0]
    chunks = min(m, CHUNKS)
    empty = np.empty(0)
    for c in nb.prange(chunks):
        lo = (np.int64(c) * m) // chunks
        hi = ((np.int64(c) + 1) * m) // chunks
        work = np.empty(WORK_SIZE)
        order = np.empty(MAX_BRANCHES, dtype=np.int64)
        for k in range(lo, hi):
            got = _branches(geom, positions[k], rotations[k], work)
            if got == 0:
                _unreached_into(geom, positions[k], rotations[k], out[k, 0], work)
            else:
                got = _rows_into(geom, positions[k], rotations[k], empty, mode, out[k], got, work, order)
            counts[k] = got


@nb.njit(cache=True, parallel=True)
def gather_branches(buf, counts, starts, q, pos_err, rot_err, fun, copies, row, branch):
    """solve_many's mode-1 table buf (m, MAX_BRANCHES, ROW_WIDTH) in long format: target i's
    max(counts[i], 1) rows go to entries starts[i], starts[i] + 1, ... (starts (m,) int64, the
    prefix sum): q (K, 6) [rad], pos_err (K,) [m], rot_err (K,) [rad], fun (K,), copies (K,) int64,
    row (K,) int64 (the target), branch (K,) int64 (the branch's index in the target's list)."""
    m = counts.shape[0]
    chunks = min(m, CHUNKS)
    for c in nb.prange(chunks):
        lo = (np.int64(c) * m) // chunks
        hi = ((np.int64(c) + 1) * m) // chunks
        for i in range(lo, hi):
            s = starts[i]
            for b in range(max(counts[i], 1)):
                o = s + b
                for j in range(N):
                    q[o, j] = buf[i, b, j]
                pos_err[o] = buf[i, b, COL_POS]
                rot_err[o] = buf[i, b, COL_ROT]
                fun[o] = buf[i, b, COL_FUN]
                copies[o] = np.int64(buf[i, b, COL_COPIES])
                row[o] = i
                branch[o] = b
