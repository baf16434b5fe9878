"""Closed-form IK of the 6R families that need IK-Geo's subproblems 5 and 6 (Elias & Wen), compiled:

- FAMILY_SPHERICAL: axes 4, 5, 6 meet (a spherical wrist) and the first three axes have no other
  structure: the wrist centre gives SP5 in (q1, q2, q3), the wrist SP2 / SP1 (up to 8 branches);
- FAMILY_THREE_PARALLEL: axes 2, 3, 4 parallel, axes 5 and 6 not meeting: the components along the
  parallel direction of the tool axis and of the flange position give SP6 in (q1, q5), then SP1
  (q6, the sum q2 + q3 + q4), SP3 (q3), SP1 (q2) (up to 8 branches).

Same geometry convention and output contract as beekin._kernels.analytic.decomposed_ik_kernel:
H (6, 3) unit joint axes and P (7, 3) [m] at q = 0, every branch within the limits, FK-checked.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .analytic import POLISH_WORK, _check_branch, _elbow_branches, _matvec, _perp_unit, _row, _set6, _spherical_wrist
from .families import (FAMILY_SPHERICAL, FAMILY_THREE_PARALLEL, FAMILY_TWO_INTERSECTING_SEARCH,  # noqa: F401
                       FAMILY_TWO_PARALLEL_SEARCH)
from .newton import newton_pose
from .subproblems import add, dot, norm, rotate, scale, sp1, sp3, sp4, sp5, sp6, sub



@nb.njit(cache=True, nogil=True, inline="always")
def _wrist_target(rt0, target, h6, p01, p6t):
    """What the families below read of the world tool pose target (4, 4) [m], with R_06 = R_0T rt0^T
    (rt0 (3, 3): the tool rotation at zero): x6, a unit vector perpendicular to the last axis h6;
    R_06 h6; R_06 x6; and p06 = p_0T - p01 - R_06 p6t [m], the flange origin seen from joint 1
    (p01, p6t (3,) [m]: the first and last offsets)."""
    r06 = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            r06[r, c] = target[r, 0] * rt0[c, 0] + target[r, 1] * rt0[c, 1] + target[r, 2] * rt0[c, 2]
    x6 = _perp_unit(h6)
    p06 = sub(sub((target[0, 3], target[1, 3], target[2, 3]), p01), _matvec(r06, p6t))
    return x6, _matvec(r06, h6), _matvec(r06, x6), p06


@nb.njit(cache=True, nogil=True)
def geo_ik_kernel(family, H, P, signs, rt0, target, lower, upper, pre, tip, joint_types, check_tol, out):
    """Every closed-form solution of the world tool pose target (4, 4) [m] for a 6R arm of family
    FAMILY_SPHERICAL or FAMILY_THREE_PARALLEL; arguments and result as decomposed_ik_kernel
    (out (8, 6) [rad]; returns the number of branches written)."""
    h1, h2, h3, h4, h5, h6 = _row(H, 0), _row(H, 1), _row(H, 2), _row(H, 3), _row(H, 4), _row(H, 5)  # joint axes
    p01, p12, p23, p34, p45, p56 = _row(P, 0), _row(P, 1), _row(P, 2), _row(P, 3), _row(P, 4), _row(P, 5)  # offsets
    x6, v6, vx, p06 = _wrist_target(rt0, target, h6, p01, _row(P, 6))
    cand = np.empty(6)
    q = np.empty(6)
    polish = np.empty(POLISH_WORK)
    count = 0
    mh1 = scale(-1.0, h1)
    if family == FAMILY_THREE_PARALLEL:
        hs = h2
        mhs = scale(-1.0, hs)
        # hs . R_01^T R_06 h6 = hs . rot(h5, q5) h6;  hs . R_01^T p06 = hs . (p12 + ... + p45) + hs . rot(h5, q5) p56
        d2 = dot(hs, add(add(p12, p23), add(p34, p45)))
        n, t1s, t5s, _ = sp6(hs, mhs, hs, mhs, mh1, h5, mh1, h5, v6, h6, p06, p56, 0.0, d2)
        for i in range(max(n, 0)):
            q1 = t1s[i]
            q5 = t5s[i]
            u6 = rotate(h1, -q1, v6)  # R_01^T R_06 h6
            th = sp1(rotate(h5, q5, h6), u6, hs)  # the angle of R_2 R_3 R_4 about hs
            w = rotate(h5, -q5, rotate(hs, -th, rotate(h1, -q1, vx)))
            q6 = sp1(x6, w, h6)
            inner = sub(sub(rotate(h1, -q1, p06), p12), rotate(hs, th, add(p45, rotate(h5, q5, p56))))
            count = _elbow_branches(inner, p23, p34, h2, h3, th, signs, q1, q5, q6, cand, lower, upper, pre, tip,
                                    joint_types, target, check_tol, out, count, q, polish)
        return count
    # spherical wrist: p06 = R_01 (p12 + R_12 (p23 + R_23 p34))  <=>  -p12 + rot(-h1, q1) p06 = R_12 (p23 + R_23 p34)
    n, t1s, t2s, t3s, _ = sp5(scale(-1.0, p12), p06, p23, p34, mh1, h2, h3)
    for i in range(max(n, 0)):
        count = _spherical_wrist(t1s[i], t2s[i], t3s[i], h1, h2, h3, h4, h5, h6, v6, vx, x6, cand, lower, upper, pre,
                                 tip, joint_types, target, check_tol, out, count, q, polish)
    return count


# ---------------------------------------------------------------------------------------------
# The 1-D searches over q4 (IK-Geo's approach for the families below), one scan for both:
#
# - FAMILY_TWO_INTERSECTING_SEARCH (axes 5 and 6 meet, axes 1-4 general): at each q4 the point where
#   axes 5 and 6 meet fixes (q1, q2, q3) by SP5 (up to 4); the tool axis must then keep its angle to
#   axis 5: e(q4) = h5 . (R_04^T R_06 h6) - h5 . h6 = 0; (q5, q6) follow by SP1.
# - FAMILY_TWO_PARALLEL_SEARCH (axes 2 and 3 parallel along hs, the others general): R_2 R_3 turns
#   about hs alone, so at each q4 the components along hs of the tool axis and of the flange origin
#   seen from axis 1 give SP6 in (q1, q5) (up to 4): hs . R_01^T v6 = (R_4^T hs) . R_5 h6 and
#   hs . R_01^T p06 - (R_4^T hs) . R_5 p56 = hs . (p12 + p23 + p34) + (R_4^T hs) . p45; SP1 then gives
#   th, the angle of R_2 R_3, and the rest of the flange origin, inner = R_2 p23, must have the
#   length of p23: e(q4) = (|inner|^2 - |p23|^2) / (2 |p23| L) = 0 (L the arm's length scale, so that
#   e is near the distance error over L); q2 by SP1, q3 = th - q2, q6 by SP1.
#
# Each solution of the subproblem (three angles: (q1, q2, q3), or (q1, q5, th)) is followed along a
# grid of q4 (linked to its nearest neighbour at the previous grid point), every sign change of e is
# refined by the Illinois method. A tangential zero of e (a pose on a boundary) without a sign
# change can be missed.

SEARCH_GRID = 128  # q4 grid points over one turn
MAX_SEARCH_BRANCHES = 16


@nb.njit(cache=True, nogil=True)
def _search_eval(family, q4, g, t1_out, t2_out, t3_out, e_out):
    """The subproblem's solutions at q4 (three angles each) and the residual e of each into the (4,)
    outputs; returns the count. g: the pose's geometry tuple (see search_ik_kernel)."""
    if family == FAMILY_TWO_PARALLEL_SEARCH:
        return _parallel_eval(q4, g, t1_out, t2_out, t3_out, e_out)
    mp12, x, p23, p34, p45, mh1, h2, h3, h4, h5, h6, v6 = g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8], g[9], g[10], g[11]
    y = add(p34, rotate(h4, q4, p45))
    n, t1s, t2s, t3s, _ = sp5(mp12, x, p23, y, mh1, h2, h3)
    c = dot(h5, h6)
    m = 0
    for i in range(max(n, 0)):
        u = rotate(h4, -q4, rotate(h3, -t3s[i], rotate(h2, -t2s[i], rotate(mh1, t1s[i], v6))))
        t1_out[m] = t1s[i]
        t2_out[m] = t2s[i]
        t3_out[m] = t3s[i]
        e_out[m] = dot(h5, u) - c
        m += 1
    return m


@nb.njit(cache=True, nogil=True, inline="always")
def _parallel_inner(q1, q5, th, q4, g):
    """R_2 p23 [m] of FAMILY_TWO_PARALLEL_SEARCH at (q1, q5, th, q4): R_01^T p06 - p12 - rot(hs, th) (p34 +
    R_4 (p45 + R_5 p56))."""
    p06, p12, p34, p45, p56, h1, hs, h4, h5 = g[0], g[1], g[3], g[4], g[5], g[6], g[7], g[8], g[9]
    rest = rotate(hs, th, add(p34, rotate(h4, q4, add(p45, rotate(h5, q5, p56)))))
    return sub(sub(rotate(h1, -q1, p06), p12), rest)


@nb.njit(cache=True, nogil=True)
def _parallel_eval(q4, g, t1_out, t2_out, t3_out, e_out):
    """_search_eval of FAMILY_TWO_PARALLEL_SEARCH: (q1, q5, th) by SP6 and SP1, and e."""
    p06, p56, h1, hs, h4, h5, h6, v6, mh1, consts = g[0], g[5], g[6], g[7], g[8], g[9], g[10], g[11], g[14], g[15]
    d0, p23sq, e_scale = consts
    ws = rotate(h4, -q4, hs)  # R_4^T hs
    mws = scale(-1.0, ws)
    n, t1s, t5s, _ = sp6(hs, mws, hs, mws, mh1, h5, mh1, h5, v6, h6, p06, p56, 0.0, d0 + dot(ws, g[4]))
    m = 0
    for i in range(max(n, 0)):
        q1 = t1s[i]
        q5 = t5s[i]
        th = sp1(rotate(h4, q4, rotate(h5, q5, h6)), rotate(h1, -q1, v6), hs)
        inner = _parallel_inner(q1, q5, th, q4, g)
        t1_out[m] = q1
        t2_out[m] = q5
        t3_out[m] = th
        e_out[m] = (dot(inner, inner) - p23sq) * e_scale
        m += 1
    return m


@nb.njit(cache=True, nogil=True, inline="always")
def _ang(a):
    return abs(a - 2.0 * math.pi * round(a / (2.0 * math.pi)))


@nb.njit(cache=True, nogil=True)
def _nearest(r1, r2, r3, n, a1, a2, a3, limit):
    """Index of the solution among (a1, a2, a3)[:n] nearest (r1, r2, r3) (wrapped max-norm) within
    limit [rad], or -1."""
    best = limit
    k = -1
    for m in range(n):
        d = max(_ang(r1 - a1[m]), _ang(r2 - a2[m]), _ang(r3 - a3[m]))
        if d < best:
            best = d
            k = m
    return k


@nb.njit(cache=True, nogil=True)
def _finish(family, r1, r2, r3, q4, g, newton, lower, upper, pre, tip, joint_types, target, check_tol, out, count, ws):
    """The whole branch from a zero of e at q4 (r1, r2, r3: the subproblem's three angles there):
    (q5, q6) by SP1 from (q1, q2, q3), or for FAMILY_TWO_PARALLEL_SEARCH (q2, q3, q6) from (q1, q5,
    th); optionally Newton steps on the whole chain (a start beside a fold of the subproblem), then
    the FK check and append of _check_branch. Returns the count."""
    cand, q, axes, pose, jac, point_last, polish = ws
    if count >= out.shape[0]:
        return count
    if family == FAMILY_TWO_PARALLEL_SEARCH:
        q1, q5, th = r1, r2, r3
        p23, h1, hs, h4, h5, h6, vx, x6, sign3 = g[2], g[6], g[7], g[8], g[9], g[10], g[12], g[13], g[16][0]
        q2 = sp1(p23, _parallel_inner(q1, q5, th, q4, g), hs)
        q3 = sign3 * (th - q2)
        q6 = sp1(x6, rotate(h5, -q5, rotate(h4, -q4, rotate(hs, -th, rotate(h1, -q1, vx)))), h6)
    else:
        q1, q2, q3 = r1, r2, r3
        h1, h4, h2, h3, h5, h6, v6, vx, x6 = g[12], g[8], g[6], g[7], g[9], g[10], g[11], g[13], g[14]
        u = rotate(h4, -q4, rotate(h3, -q3, rotate(h2, -q2, rotate(h1, -q1, v6))))
        ux = rotate(h4, -q4, rotate(h3, -q3, rotate(h2, -q2, rotate(h1, -q1, vx))))
        q5 = sp1(h6, u, h5)
        q6 = sp1(x6, rotate(h5, -q5, ux), h6)
    _set6(cand, q1, q2, q3, q4, q5, q6)
    if newton:
        return _newton_checked(cand, lower, upper, pre, tip, joint_types, target, check_tol, out, count, ws)
    return _check_branch(cand, lower, upper, pre, tip, joint_types, target, check_tol, out, count, q, polish)


@nb.njit(cache=True, nogil=True)
def _newton_checked(cand, lower, upper, pre, tip, joint_types, target, check_tol, out, count, ws):
    """Newton steps on the whole chain from the start cand (6,) [rad] (moved in place, unbounded),
    then the FK check and append of _check_branch. Returns the count."""
    _, q, axes, pose, jac, point_last, polish = ws
    newton_pose(pre, tip, joint_types, point_last, cand, target, np.full(6, -1e300), np.full(6, 1e300), 30)
    return _check_branch(cand, lower, upper, pre, tip, joint_types, target, check_tol, out, count, q, polish)


@nb.njit(cache=True, nogil=True)
def _refine(family, qa, qb, ea, eb, r1, r2, r3, g, a1, a2, a3, ae):
    """Illinois iteration for the zero of e on [qa, qb] (opposite signs ea, eb) along the SP5 branch
    through (r1, r2, r3). Returns (ok, q1, q2, q3, q4)."""
    lo, hi, flo, fhi = qa, qb, ea, eb
    qm = hi
    side = 0
    for _ in range(60):
        qm = hi - fhi * (hi - lo) / (fhi - flo) if fhi != flo else 0.5 * (lo + hi)
        n = _search_eval(family, qm, g, a1, a2, a3, ae)
        k = _nearest(r1, r2, r3, n, a1, a2, a3, 1.0)
        if k < 0:
            return False, r1, r2, r3, qm
        r1, r2, r3 = a1[k], a2[k], a3[k]
        fm = ae[k]
        if fm == 0.0 or hi - lo < 1e-14:
            break
        if (fm > 0.0) == (fhi > 0.0):
            hi, fhi = qm, fm
            if side == 1:
                flo *= 0.5
            side = 1
        else:
            lo, flo = qm, fm
            if side == -1:
                fhi *= 0.5
            side = -1
        if abs(fm) < 1e-13:  # the FK check's Newton polish takes it to rounding
            break
    return True, r1, r2, r3, qm


NEAR_ZERO = 0.02  # |e| at both ends of a step below this: look for two close zeros or a touching one
TOUCH_ITERATIONS = 16  # _touch's most parabolic steps


@nb.njit(cache=True, nogil=True)
def _branch_e(family, q4, r1, r2, r3, g, scratch):
    """e at q4 on the SP5 branch through (r1, r2, r3): (ok, e, q1, q2, q3)."""
    a1, a2, a3, ae = scratch
    n = _search_eval(family, q4, g, a1, a2, a3, ae)
    k = _nearest(r1, r2, r3, n, a1, a2, a3, 0.5)
    if k < 0:
        return False, 0.0, r1, r2, r3
    return True, ae[k], a1[k], a2[k], a3[k]


@nb.njit(cache=True, nogil=True)
def _touch(family, qa, qb, ea, eb, r1, r2, r3, g, lower, upper, pre, tip, joint_types, target, check_tol, out, count, ws,
           scratch):
    """A step whose ends have the same small e: parabolic steps towards the smallest |e| inside; two
    zeros when e changes sign there (each refined), one touching zero when |e| reaches ~0 (Newton)."""
    xa, xb = qa, qb
    fa, fb = ea, eb
    xm = 0.5 * (qa + qb)
    ok, fm, m1, m2, m3 = _branch_e(family, xm, r1, r2, r3, g, scratch)
    if not ok:
        return count
    for _ in range(TOUCH_ITERATIONS):
        if (fm > 0.0) != (fa > 0.0) or fm == 0.0:
            # two zeros: [xa, xm] and [xm, xb]
            for lo, hi, flo, fhi in ((xa, xm, fa, fm), (xm, xb, fm, fb)):
                if (flo > 0.0) != (fhi > 0.0):
                    ok, q1, q2, q3, q4 = _refine(family, lo, hi, flo, fhi, m1, m2, m3, g, scratch[0], scratch[1], scratch[2],
                                                 scratch[3])
                    if ok:
                        count = _finish(family, q1, q2, q3, q4, g, False, lower, upper, pre, tip, joint_types, target,
                                        check_tol, out, count, ws)
            return count
        if abs(fm) < 1e-9:
            return _finish(family, m1, m2, m3, xm, g, True, lower, upper, pre, tip, joint_types, target, check_tol, out,
                           count, ws)
        # the vertex of the parabola through the three points, kept inside (xa, xb)
        d1 = (fm - fa) / (xm - xa)
        d2 = (fb - fm) / (xb - xm)
        c2 = (d2 - d1) / (xb - xa)
        if c2 * fm <= 0.0:
            return count  # |e| not curving back towards zero here
        xv = 0.5 * (xa + xm) - d1 / (2.0 * c2)
        if not (xa < xv < xb) or abs(xv - xm) < 1e-13:
            return count
        ok, fv, v1, v2, v3 = _branch_e(family, xv, m1, m2, m3, g, scratch)
        if not ok:
            return count
        if (fv > 0.0) != (fa > 0.0) or abs(fv) <= abs(fm):  # xv the new middle (a sign change shows next)
            if xv < xm:
                xb, fb = xm, fm
            else:
                xa, fa = xm, fm
            xm, fm, m1, m2, m3 = xv, fv, v1, v2, v3
        elif xv < xm:  # the middle stays the smallest |e|: the bracket shrinks from xv's side
            xa, fa = xv, fv
        else:
            xb, fb = xv, fv
    return count


@nb.njit(cache=True, nogil=True)
def _scan_step(family, qa, na, A1, A2, A3, AE, qb, nb_, B1, B2, B3, BE, g, lower, upper, pre, tip, joint_types, target,
               check_tol, out, count, ws, scratch, fold):
    """Every sign change of e along an SP5 branch from q4 = qa (solutions A) to qb (solutions B);
    with `fold`, solutions of the larger side that no neighbour continues are paired (two branches
    meeting in a fold of SP5) and a pair with opposite e gives a Newton start. Returns the count."""
    a1, a2, a3, ae = scratch
    for i in range(nb_):
        k = _nearest(B1[i], B2[i], B3[i], na, A1, A2, A3, 0.5)
        if k < 0:
            continue
        ea = AE[k]
        eb = BE[i]
        if (ea > 0.0) == (eb > 0.0) and ea != 0.0:
            if max(abs(ea), abs(eb)) < NEAR_ZERO:
                count = _touch(family, qa, qb, ea, eb, B1[i], B2[i], B3[i], g, lower, upper, pre, tip, joint_types, target,
                               check_tol, out, count, ws, scratch)
            continue
        ok, q1, q2, q3, q4 = _refine(family, qa, qb, ea, eb, B1[i], B2[i], B3[i], g, a1, a2, a3, ae)
        if ok:
            count = _finish(family, q1, q2, q3, q4, g, False, lower, upper, pre, tip, joint_types, target, check_tol, out,
                            count, ws)
    if fold and na != nb_:
        # the side with more solutions: pairs no neighbour continues, with opposite e
        big_is_a = na > nb_
        n_big = na if big_is_a else nb_
        n_small = nb_ if big_is_a else na
        for i in range(n_big):
            x1 = A1[i] if big_is_a else B1[i]
            x2 = A2[i] if big_is_a else B2[i]
            x3 = A3[i] if big_is_a else B3[i]
            xe = AE[i] if big_is_a else BE[i]
            if big_is_a:
                if _nearest(x1, x2, x3, n_small, B1, B2, B3, 0.05) >= 0:
                    continue
            elif _nearest(x1, x2, x3, n_small, A1, A2, A3, 0.05) >= 0:
                continue
            for m in range(i + 1, n_big):
                y1 = A1[m] if big_is_a else B1[m]
                y2 = A2[m] if big_is_a else B2[m]
                y3 = A3[m] if big_is_a else B3[m]
                ye = AE[m] if big_is_a else BE[m]
                if max(_ang(x1 - y1), _ang(x2 - y2), _ang(x3 - y3)) > 0.2 or (xe > 0.0) == (ye > 0.0):
                    continue
                q4 = qa if big_is_a else qb
                count = _finish(family, 0.5 * (x1 + y1), 0.5 * (x2 + y2), 0.5 * (x3 + y3), q4, g, True, lower, upper, pre,
                                tip, joint_types, target, check_tol, out, count, ws)
    return count


@nb.njit(cache=True, nogil=True)
def _smooth(na, A1, A2, A3, nb_, B1, B2, B3):
    """True when both grid points have as many SP5 solutions and each of B has one of A within
    0.25 rad: the step can be followed branch by branch without a finer look."""
    if na != nb_:
        return False
    for i in range(nb_):
        if _nearest(B1[i], B2[i], B3[i], na, A1, A2, A3, 0.25) < 0:
            return False
    return True


FOLD_SUBSTEPS = 24  # each grid step where the SP5 count changes is rescanned this finely, twice nested


NEAR_PARALLEL = 1e-3  # h4 . h5 and sigma h4 . hs closer than this: some q4 turns axis 5 (near) parallel to hs


@nb.njit(cache=True, nogil=True)
def _parallel_wrist(q4, sigma, g, lower, upper, pre, tip, joint_types, target, check_tol, out, count, ws):
    """FAMILY_TWO_PARALLEL_SEARCH at the q4 where R_4 h5 = sigma hs (axis 5 parallel to axes 2 and 3;
    there SP6 in (q1, q5) degenerates into a continuum, and e jumps, so the scan cannot follow its
    branches; many arms have such a q4 at their wrist's zero): the pose's solutions with that q4,
    solved as an arm of three parallel axes: q1 by SP4 from the tool axis, phi = th + sigma q5 and q6
    by SP1, the elbow (q3 by SP3, q2 by SP1) from the flange origin, q5 from phi. Each is a start of
    Newton steps on the whole chain (which reach the pose's solution where its q4 is only near that
    value, or where axis 5 comes only near parallel, as with rounded angles in a robot file), then
    checked and appended as _check_branch. Returns the count."""
    p06, p12, p23, p34, p45, p56, h1, hs, h4, h5, h6, v6, vx, x6, mh1 = (g[0], g[1], g[2], g[3], g[4], g[5], g[6],
                                                                        g[7], g[8], g[9], g[10], g[11], g[12],
                                                                        g[13], g[14])
    sign3 = g[16][0]
    cand = ws[0]
    n1, a1, b1 = sp4(hs, v6, mh1, sigma * dot(h5, h6))
    y = add(p34, rotate(h4, q4, p45))
    for i1 in range(n1):
        q1 = a1 if i1 == 0 else b1
        u6 = rotate(h1, -q1, v6)
        phi = sp1(rotate(h4, q4, h6), u6, hs)
        q6 = sp1(x6, rotate(h4, -q4, rotate(hs, -phi, rotate(h1, -q1, vx))), h6)
        inner = sub(sub(rotate(h1, -q1, p06), p12), rotate(hs, phi, rotate(h4, q4, p56)))
        perp = sub(inner, scale(dot(hs, inner), hs))  # (the part along hs: matched where the pose has this q4)
        n3, a3, b3 = sp3(y, scale(-1.0, p23), hs, norm(add(perp, scale(dot(hs, add(p23, y)), hs))))
        for i3 in range(n3):
            t3 = a3 if i3 == 0 else b3
            q2 = sp1(add(p23, rotate(hs, t3, y)), inner, hs)
            _set6(cand, q1, q2, sign3 * t3, q4, sigma * (phi - q2 - t3), q6)
            if count >= out.shape[0]:
                return count
            count = _newton_checked(cand, lower, upper, pre, tip, joint_types, target, check_tol, out, count, ws)
    return count


@nb.njit(cache=True, nogil=True)
def search_ik_kernel(family, H, P, signs, rt0, target, lower, upper, pre, tip, joint_types, check_tol, out):
    """Every solution found by the 1-D search of the pose target (4, 4) [m] for a 6R arm of
    FAMILY_TWO_INTERSECTING_SEARCH (axes 5 and 6 meet; P[4] ends at the meeting point, P[5] = 0) or
    FAMILY_TWO_PARALLEL_SEARCH (axes 2 and 3 parallel, H[2] aligned with H[1], signs[2] = +-1 its
    joint's direction); other arguments as decomposed_ik_kernel; out (MAX_SEARCH_BRANCHES, 6) [rad].
    Returns the count.

    Where the number of the subproblem's solutions changes between grid points (a fold: two branches
    meet), or a solution moves more than 0.25 rad, the step is rescanned on a finer grid, and that
    again, so a zero beside the fold is bracketed on its branch; a zero within the finest step of the
    fold is started by Newton from the two branches' midpoint."""
    h1, h2, h3, h4, h5, h6 = _row(H, 0), _row(H, 1), _row(H, 2), _row(H, 3), _row(H, 4), _row(H, 5)  # joint axes
    p01, p12, p23, p34, p45, p56 = _row(P, 0), _row(P, 1), _row(P, 2), _row(P, 3), _row(P, 4), _row(P, 5)  # offsets
    x6, v6, vx, x = _wrist_target(rt0, target, h6, p01, _row(P, 6))
    # g: the pose's geometry, one layout per family (the same tuple type for both)
    if family == FAMILY_TWO_PARALLEL_SEARCH:
        n23sq = dot(p23, p23) - dot(h2, p23) ** 2  # |p23|^2 off the axis (its part along hs is matched by SP6)
        length = norm(p12) + norm(p23) + norm(p34) + norm(p45) + norm(p56) + norm(_row(P, 6))
        g = (x, p12, p23, p34, p45, p56, h1, h2, h4, h5, h6, v6, vx, x6, scale(-1.0, h1),
             (dot(h2, add(add(p12, p23), p34)), dot(p23, p23), 0.5 / (math.sqrt(n23sq) * length)),
             (signs[2], 0.0, 0.0))
    else:
        g = (scale(-1.0, p12), x, p23, p34, p45, scale(-1.0, h1), h2, h3, h4, h5, h6, v6, h1, vx, x6, (0.0, 0.0, 0.0),
             (0.0, 0.0, 0.0))
    N = SEARCH_GRID
    T1 = np.empty((N, 4))
    T2 = np.empty((N, 4))
    T3 = np.empty((N, 4))
    E = np.empty((N, 4))
    cnt = np.empty(N, dtype=np.int64)
    step = 2.0 * math.pi / N
    for j in range(N):
        cnt[j] = _search_eval(family, -math.pi + j * step, g, T1[j], T2[j], T3[j], E[j])
    point_last = np.empty(3)
    for r in range(3):
        point_last[r] = tip[r, 3]
    ws = (np.empty(6), np.empty(6), np.empty((6, 6)), np.empty((4, 4)), np.empty((6, 6)), point_last,
          np.empty(POLISH_WORK))
    scratch = (np.empty(4), np.empty(4), np.empty(4), np.empty(4))
    F1 = np.empty((FOLD_SUBSTEPS + 1, 4))
    F2 = np.empty((FOLD_SUBSTEPS + 1, 4))
    F3 = np.empty((FOLD_SUBSTEPS + 1, 4))
    FE = np.empty((FOLD_SUBSTEPS + 1, 4))
    fc = np.empty(FOLD_SUBSTEPS + 1, dtype=np.int64)
    G1 = np.empty((FOLD_SUBSTEPS + 1, 4))
    G2 = np.empty((FOLD_SUBSTEPS + 1, 4))
    G3 = np.empty((FOLD_SUBSTEPS + 1, 4))
    GE = np.empty((FOLD_SUBSTEPS + 1, 4))
    gc = np.empty(FOLD_SUBSTEPS + 1, dtype=np.int64)
    count = 0
    for j in range(N):
        jp = j - 1 if j > 0 else N - 1
        qa = -math.pi + jp * step
        qb = qa + step
        if _smooth(cnt[jp], T1[jp], T2[jp], T3[jp], cnt[j], T1[j], T2[j], T3[j]):
            count = _scan_step(family, qa, cnt[jp], T1[jp], T2[jp], T3[jp], E[jp], qb, cnt[j], T1[j], T2[j], T3[j], E[j], g,
                               lower, upper, pre, tip, joint_types, target, check_tol, out, count, ws, scratch, False)
            continue
        # a fold inside: rescan finely, and the fine steps with a fold once more
        fs = step / FOLD_SUBSTEPS
        for f in range(FOLD_SUBSTEPS + 1):
            fc[f] = _search_eval(family, qa + f * fs, g, F1[f], F2[f], F3[f], FE[f])
        for f in range(FOLD_SUBSTEPS):
            fa = qa + f * fs
            if _smooth(fc[f], F1[f], F2[f], F3[f], fc[f + 1], F1[f + 1], F2[f + 1], F3[f + 1]):
                count = _scan_step(family, fa, fc[f], F1[f], F2[f], F3[f], FE[f], fa + fs, fc[f + 1], F1[f + 1], F2[f + 1],
                                   F3[f + 1], FE[f + 1], g, lower, upper, pre, tip, joint_types, target, check_tol,
                                   out, count, ws, scratch, False)
                continue
            gs = fs / FOLD_SUBSTEPS
            for e in range(FOLD_SUBSTEPS + 1):
                gc[e] = _search_eval(family, fa + e * gs, g, G1[e], G2[e], G3[e], GE[e])
            for e in range(FOLD_SUBSTEPS):
                ga = fa + e * gs
                count = _scan_step(family, ga, gc[e], G1[e], G2[e], G3[e], GE[e], ga + gs, gc[e + 1], G1[e + 1], G2[e + 1],
                                   G3[e + 1], GE[e + 1], g, lower, upper, pre, tip, joint_types, target, check_tol,
                                   out, count, ws, scratch, True)
    if family == FAMILY_TWO_PARALLEL_SEARCH:
        c5 = dot(h4, h5)
        cs = dot(h4, h2)
        for sigma in (1.0, -1.0):  # the q4 turning axis 5 (near) parallel to axes 2 and 3, where the arm has one
            if abs(c5 - sigma * cs) < NEAR_PARALLEL and abs(c5) < 1.0 - NEAR_PARALLEL:
                count = _parallel_wrist(sp1(h5, scale(sigma, h2), h4), sigma, g, lower, upper, pre, tip, joint_types,
                                        target, check_tol, out, count, ws)
    return count
