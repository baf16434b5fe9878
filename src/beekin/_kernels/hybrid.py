"""The compiled hybrid loop: projected Levenberg-Marquardt (lm.py) started first from random
configurations near the preferred posture, then from the food sources of a short modified-ABC
search (colony.py, the same colony loop as the paper's solver; best source first, then the most
diverse), then from fresh random configurations, until the tolerances are met or a budget runs out
(order and constants measured in docs/benchmarks.md).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from .clock import now
from .collision import collision_penalty, collision_penalty_gradient
from .colony import MODIFIED_MOVE, ColonyConfig, colony_search, colony_workspace
from .limits import clip_into_range
from .lm import COLLISION_GOAL, LM_SUCCESS, lm_descend, make_workspace, null_space_move, polish_secondary
from .objective import cost, secondary_weights
from .population import Stopping
from .record import is_given
from .sampling import new_state, uniform, uniform_in_box

CENTRAL_BAND = 0.3  # central starts: uniform within this fraction of each range around the centre
CENTRAL_SAMPLES = 4  # position only: the best of this many central samples starts a descent


class HybridConfig(NamedTuple):
    """Settings of the hybrid solver (see HybridParams for their meaning and units): the colony's
    sn, n_onlookers, cycles, limit, mr, sf; LM's lm_iters, lam0 [1/m^2], max_step [rad or m];
    budgets max_nfev, max_starts, time_limit [s] (<= 0: none); polish_iters; central_starts."""

    sn: int
    n_onlookers: int
    cycles: int
    limit: int
    mr: float
    sf: float
    lm_iters: int
    lam0: float
    max_step: float
    max_nfev: int
    max_starts: int
    time_limit: float
    polish_iters: int
    central_starts: int


@nb.njit(cache=True, nogil=True)
def _distance2(a, b, lower, upper):
    """Squared range-normalised distance between joint vectors a, b (n,)."""
    s = 0.0
    for j in range(a.shape[0]):
        d = (a[j] - b[j]) / (upper[j] - lower[j])
        s += d * d
    return s


@nb.njit(cache=True, nogil=True, inline="always")
def central_source(centre, lower, upper, state, out):
    """out (n,) uniform within CENTRAL_BAND of each range around centre (n,), clipped into the limits."""
    for j in range(out.shape[0]):
        half = 0.5 * CENTRAL_BAND * (upper[j] - lower[j])
        out[j] = clip_into_range(centre[j] + half * (2.0 * uniform(state) - 1.0), lower[j], upper[j])


CLEAR_STEPS = 4  # null-space steps that try to clear a colliding solution (arms of 7 joints or more)
CLEAR_MIN_JOINTS = 7  # on a 6-joint arm the position task's null space is its wrist, which rarely
# clears a collision: measured on benchmarks/collision_ik.py (PUMA 560), the steps there only cost time
COLLIDED_UNIFORM = True  # once a descent has reached the target in collision, fresh starts are all uniform
# over the ranges (the central ones lead back to the colliding branch near the centre)
CLEAR_GRADIENT = True  # steer by the compiled penalty gradient (collision.penetration_gradient), not by
# central differences (2 n penalty evaluations per step)


@nb.njit(cache=True, nogil=True)
def clear_in_null_space(prob, q, full, tol, rot_tol, lm_iters, lam0, max_step, max_nfev, ws, q_try):
    """Try to move a colliding solution q (n,) clear, in place, keeping the tolerances: steps along
    the penalty's gradient (compiled, CLEAR_GRADIENT; else central differences) projected into the null space of the task Jacobian,
    each re-converged by LM and kept only when it still meets the tolerances and lowers the penalty.
    Returns (penalty [m] at q afterwards, evaluations used). Only arms of CLEAR_MIN_JOINTS joints or
    more with more joints than the task needs are moved; for others it returns at once."""
    g = ws.g
    n = q.shape[0]
    m = 6 if full else 3
    current = collision_penalty(q, prob)
    nfev = 1
    if n <= m or n < CLEAR_MIN_JOINTS:
        return current, nfev
    length = 0.2
    for _ in range(CLEAR_STEPS):
        # a step costs 2n (gradient) + 1 (null space) + at least 1 (descent) + 1 (penalty) evaluations
        if current <= 0.0 or length < 1e-3 or nfev + 2 * n + 3 > max_nfev:
            break
        if CLEAR_GRADIENT:  # the compiled gradient: one evaluation's work instead of 2 n
            collision_penalty_gradient(q, prob, g)
            nfev += 1
        else:
            for k in range(n):  # the penalty is piecewise smooth: a central difference is enough to steer
                h = 1e-6 * max(1.0, abs(q[k]))
                keep = q[k]
                q[k] = keep + h
                fp = collision_penalty(q, prob)
                q[k] = keep - h
                fm = collision_penalty(q, prob)
                q[k] = keep
                g[k] = (fp - fm) / (2.0 * h)
            nfev += 2 * n
        current, length, used = null_space_move(prob, q, m, COLLISION_GOAL, current, length, full, tol, rot_tol,
                                                lm_iters, lam0, max_step, max_nfev - nfev, ws, q_try)
        nfev += used
    return current, nfev


@nb.njit(cache=True, nogil=True)
def hybrid(prob, full, tol, rot_tol, config, x0, seed):
    """Minimise the pose error of record `prob` within its joint limits (config: a HybridConfig).

    LM descents (lm_descend: lm_iters, lam0, max_step) are started, until one meets tol [m] /
    rot_tol [rad] (rot_tol unused for position only, `full` False), from:
    1. x0 (n,), when it has n entries (it then replaces the central starts);
    2. central_starts central starts: uniform within CENTRAL_BAND of each range around prob.centre
       (q_ref, or the middle of the limits); for position only, the best (by cost) of
       CENTRAL_SAMPLES such samples;
    3. the food sources of a short modified-ABC search (colony_search with sn sources, n_onlookers,
       `cycles` cycles, `limit`, mr, sf; the cost includes the secondary terms), run only when the
       descents above failed: best source first, then each time the source farthest
       (range-normalised) from every start tried so far;
    4. fresh starts, alternately central and uniform over the whole ranges (Eq. 9); uniform only
       once a descent has reached the target in collision (COLLIDED_UNIFORM).
    With collision geometry (prob.collision), a descent that reaches the target in collision is first
    moved along the penalty's gradient in the task's null space (clear_in_null_space, redundant
    arms), and is no success when it still collides.
    Stops at the first success, or when max_nfev evaluations, max_starts descents or time_limit
    seconds are spent. A solution is then polished for the secondary goals (polish_iters null-space
    steps) when the record has any. seed: the 64-bit seed of the stream (same seed, same answer).

    Returns (q (n,), cost, nfev, nit, history (nit,), success, timed_out): nit = ABC cycles +
    descents; history = best cost after each ABC cycle, best error after each descent.
    """
    lower = prob.lower
    upper = prob.upper
    n = lower.shape[0]
    state = new_state(seed)
    if not full:
        rot_tol = math.inf
    timed = config.time_limit > 0.0
    t0 = now() if timed else 0.0
    max_nfev = config.max_nfev
    ws = make_workspace(n)
    q = np.empty(n)
    q_try = np.empty(n)
    best_q = np.empty(n)
    best_sq = math.inf
    sn = config.sn
    central_starts = config.central_starts
    history = np.empty(config.cycles + config.max_starts)
    nit = 0
    nfev = 0
    starts = 0
    success = False
    timed_out = False
    has_x0 = x0.shape[0] == n
    centre = prob.centre
    samples = 1 if full else CENTRAL_SAMPLES

    foods = np.empty((sn, n))
    costs = np.empty(sn)
    colony = False  # the ABC search has had its turn
    colony_ran = False  # ... and ran (it is skipped when the budget left cannot pay its sources)
    used_src = np.zeros(sn, dtype=np.bool_)
    n_used = 0
    n_central = central_starts if has_x0 else 0  # a caller-given start replaces the central ones
    tried = np.empty((2 + central_starts + sn, n))  # starts the farthest-source rule compares with
    collided = False  # a descent reached the target in collision: the central region holds a colliding branch
    n_tried = 0

    need = 2 if is_given(prob.collision) else 1  # a descent's first evaluation (and its collision check)
    while not success:
        if nfev + need > max_nfev or starts >= config.max_starts:
            break
        if timed and now() - t0 > config.time_limit:
            timed_out = True
            break
        if has_x0 and starts == 0:
            for j in range(n):
                q[j] = clip_into_range(x0[j], lower[j], upper[j])
        elif n_central < central_starts:
            n_central += 1
            central_source(centre, lower, upper, state, q)
            # the samples count against the budget, and the descent from the best needs `need` more
            k = min(samples, max_nfev - nfev - need)
            if k > 1:
                best_f = cost(q, prob)
                for _ in range(k - 1):
                    central_source(centre, lower, upper, state, q_try)
                    f = cost(q_try, prob)
                    if f < best_f:
                        best_f = f
                        q[:] = q_try
                nfev += k
        else:
            if not colony and config.cycles > 0 and max_nfev - nfev < sn + need:
                colony = True  # its sn initial sources alone would overrun the budget: fresh starts
                n_used = sn
            if not colony and config.cycles > 0:
                colony = True
                colony_ran = True
                remaining = max_nfev - nfev
                colony_config = ColonyConfig(MODIFIED_MOVE, sn, config.n_onlookers, config.cycles, config.limit,
                                             config.mr, config.sf, sn + config.n_onlookers,
                                             Stopping(remaining, -1.0, -1.0))
                _, used, ran, _ = colony_search(prob, colony_config, foods, costs, x0, state, history[nit:], q_try,
                                                *colony_workspace(sn, n, sn + config.n_onlookers))
                nfev += used
                nit += ran
                if nfev + need > max_nfev:
                    break
            if colony and n_used < sn:
                pick = -1
                if n_used == 0:
                    pick = int(np.argmin(costs))
                else:
                    far = -1.0
                    for i in range(sn):
                        if used_src[i]:
                            continue
                        dmin = math.inf
                        for k in range(n_tried):
                            d = _distance2(foods[i], tried[k], lower, upper)
                            if d < dmin:
                                dmin = d
                        if dmin > far:
                            far = dmin
                            pick = i
                used_src[pick] = True
                n_used += 1
                q[:] = foods[pick]
            elif starts % 2 == 0 and not (COLLIDED_UNIFORM and collided):
                central_source(centre, lower, upper, state, q)
            else:
                uniform_in_box(lower, upper, state, q)
        if n_tried < tried.shape[0]:
            tried[n_tried] = q
            n_tried += 1
        code, used, _, pe, ae = lm_descend(prob, q, full, tol, rot_tol, config.lm_iters, config.lam0,
                                           config.max_step, max_nfev - nfev - (need - 1), ws)
        nfev += used
        starts += 1
        sq = pe * pe + (ae * ae if full else 0.0)
        reached = code == LM_SUCCESS
        if is_given(prob.collision):
            # A descent that reaches the target in collision is a failure: the search goes on with
            # other starts (the colony's sources carry the penalty and so lie on other branches).
            pen = collision_penalty(q, prob)
            nfev += 1
            if pen > 0.0 and reached and nfev < max_nfev:
                pen, used = clear_in_null_space(prob, q, full, tol, rot_tol, config.lm_iters, config.lam0,
                                                config.max_step, max_nfev - nfev, ws, q_try)
                nfev += used
            if pen > 0.0:
                collided = collided or reached
                reached = False
                e = math.sqrt(sq) + pen  # ranked by the objective: pose error plus the penalty
                sq = e * e
        if reached or sq < best_sq:
            best_sq = sq
            best_q[:] = q
        success = reached
        history[nit] = math.sqrt(best_sq)
        nit += 1

    if best_sq == math.inf:  # the budget ran out before any descent finished
        if colony_ran:
            best_q[:] = foods[np.argmin(costs)]
        elif has_x0:
            for j in range(n):
                best_q[j] = clip_into_range(x0[j], lower[j], upper[j])
        else:
            central_source(centre, lower, upper, state, best_q)
    w_posture, w_margin = secondary_weights(prob.secondary)
    if success and config.polish_iters > 0 and (w_posture != 0.0 or w_margin != 0.0):
        nfev += polish_secondary(prob, best_q, full, tol, rot_tol, config.lm_iters, config.lam0, config.max_step,
                                 config.polish_iters, max(max_nfev - nfev, 0), ws, q_try)
    return best_q, cost(best_q, prob), nfev, nit, history[:nit].copy(), success, timed_out
