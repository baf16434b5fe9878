"""Every branch a local search can reach: projected Levenberg-Marquardt (lm.lm_descend) from many
spread starts in one compiled call, the successes then kept when distinct by branch. For arms
without a closed form (beekin.solve_all with the hybrid solver). Serial on purpose: one descent
costs a few microseconds, less than waking a thread pool (measured: 64 starts took 0.4 ms serial,
40 ms with numba's two threads on a busy machine); batches of poses are where threads pay."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .lm import LM_SUCCESS, lm_descend, make_workspace
from .record import ProblemRecord


@nb.njit(cache=True, nogil=True)
def descend_all(prob, full, tol, rot_tol, starts, lm_iters, lam0, max_step, q_out, ok, nfev):
    """One LM descent from each row of starts (s, n) [rad or m]: q_out (s, n) the descents' ends,
    ok (s,) bool whether each met tol [m] / rot_tol [rad], nfev (s,) int64 its FK evaluations.
    prob: the ProblemRecord; full: whether the orientation counts."""
    s = starts.shape[0]
    n = starts.shape[1]
    ws = make_workspace(n)
    for k in range(s):
        q = starts[k].copy()
        code, used, _, _, _ = lm_descend(prob, q, full, tol, rot_tol, lm_iters, lam0, max_step, 1 << 40, ws)
        for j in range(n):
            q_out[k, j] = q[j]
        ok[k] = code == LM_SUCCESS
        nfev[k] = used


@nb.njit(cache=True, nogil=True)
def distinct_rows(qs, ok, wrap, distinct_tol, keep):
    """Indices (written into keep (s,) int64) of the rows of qs (s, n) with ok (s,) True that lie more
    than distinct_tol [rad or m] (max-norm, the differences of `wrap` (n,) bool joints wrapped into
    [-pi, pi)) from every row kept before them, in row order. Returns how many were kept."""
    count = 0
    n = qs.shape[1]
    two_pi = 2.0 * math.pi
    for i in range(qs.shape[0]):
        if not ok[i]:
            continue
        new = True
        for c in range(count):
            r = keep[c]
            d = 0.0
            for j in range(n):
                x = qs[i, j] - qs[r, j]
                if wrap[j]:
                    x = (x + math.pi) % two_pi - math.pi
                d = max(d, abs(x))
                if d > distinct_tol:
                    break
            if d <= distinct_tol:
                new = False
                break
        if new:
            keep[count] = i
            count += 1
    return count


@nb.njit(cache=True, nogil=True)
def _branch_gap(a, b, n, same, distinct_tol):
    """Max-norm distance [rad or m] between rows a and b (n,), the differences of `same` (n,) bool
    joints wrapped into [-pi, pi); stops early once above distinct_tol."""
    two_pi = 2.0 * math.pi
    d = 0.0
    for j in range(n):
        x = a[j] - b[j]
        if same[j]:
            x = (x + math.pi) % two_pi - math.pi
        d = max(d, abs(x))
        if d > distinct_tol:
            break
    return d


@nb.njit(cache=True, nogil=True)
def spread_branches(prob, full, tol, rot_tol, unit, shift, first, min_successes, lm_iters, lam0, max_step, opened, same,
                    distinct_tol, ends, kept):
    """The numeric solve_all's search: one LM descent (lm.lm_descend) from each start in order, each
    success kept when more than distinct_tol [rad or m] (max-norm, the differences of `same` (n,)
    bool joints wrapped into [-pi, pi)) from every branch kept before it. Start k is
    lower + ((unit[k] + shift) mod 1) * (upper - lower): unit (s, n) points in [0, 1) (a Sobol
    sequence), shift (n,) in [0, 1) (a random shift: a Cranley-Patterson rotation).

    Joints marked `opened` (n,) bool (revolute, their limits spanning at least a turn) are not
    clipped at their limits during a descent, which may pass through them as the joint's motion is
    2 pi periodic; each end is then wrapped to the turn nearest the middle of the limits, inside
    them. (Clipped, most descents that need to cross such a limit stall against it: on random 6R
    arms with limits +-pi, opening them took the share of successful descents from about 10 % to
    47 % and the smallest basin of a branch from 0.2 % to 1.3 % of uniform starts.)

    Stopping: after at least `first` starts, the search stops once (a) the starts run are at least
    twice the number it took to find the last new branch (no new branch in the later half), (b)
    every branch kept was reached by two successes or more (a branch seen once says that branches
    with basins that small may be unseen: the Good-Turing estimate of the chance that the next
    start finds a new branch is the share of branches seen once), and (c) at least min_successes
    descents succeeded, or none did after 4 x first starts (an unreachable target); else at the
    last point. ends (s, n) receive the descents' ends (only the first `ran` rows are written),
    kept (s,) int64 the indices of the rows kept, in the order found.
    Returns (ran: starts descended, count: branches kept, nfev: FK evaluations in all, late: True
    when the last point was reached before the rule was met)."""
    s = unit.shape[0]
    n = unit.shape[1]
    lower = prob.lower.copy()
    upper = prob.upper.copy()
    for j in range(n):
        if opened[j]:
            lower[j] = -math.inf
            upper[j] = math.inf
    free = ProblemRecord(prob.pre, prob.tip, prob.joint_types, prob.point_tool, prob.point_last, prob.position,
                         prob.rotation, prob.orientation_weight, prob.centre, lower, upper, prob.continuous,
                         prob.secondary, prob.collision, prob.coupling)
    base = prob.lower
    middle = 0.5 * (prob.lower + prob.upper)
    two_pi = 2.0 * math.pi
    ws = make_workspace(n)
    q = np.empty(n)
    hits = np.zeros(s, dtype=np.int64)  # successes in each kept branch
    count = 0
    singles = 0  # branches reached by one success only
    nfev = 0
    last = 0  # starts run when the last new branch was found
    ran = 0
    successes = 0
    for k in range(s):
        if (k >= first and k >= 2 * last and singles == 0
                and (successes >= min_successes or (successes == 0 and k >= 4 * first))):
            break
        for j in range(n):
            u = unit[k, j] + shift[j]
            if u >= 1.0:
                u -= 1.0
            q[j] = base[j] + u * (prob.upper[j] - base[j])
        code, used, _, _, _ = lm_descend(free, q, full, tol, rot_tol, lm_iters, lam0, max_step, 1 << 40, ws)
        nfev += used
        ran = k + 1
        for j in range(n):
            v = q[j]
            if opened[j]:  # the turn nearest the middle of the limits: inside them
                v = middle[j] + (v - middle[j] + math.pi) % two_pi - math.pi
            ends[k, j] = v
        if code != LM_SUCCESS:
            continue
        successes += 1
        new = True
        for c in range(count):
            if _branch_gap(ends[k], ends[kept[c]], n, same, distinct_tol) <= distinct_tol:
                new = False
                hits[c] += 1
                if hits[c] == 2:
                    singles -= 1
                break
        if new:
            kept[count] = k
            hits[count] = 1
            count += 1
            singles += 1
            last = k + 1
    late = ran == s and (2 * last > s or singles > 0 or 0 < successes < min_successes)
    return ran, count, nfev, late
