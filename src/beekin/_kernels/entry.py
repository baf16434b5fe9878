"""One public solve in one compiled call: the hybrid search, the settling of its answer into the
limits and the FK re-check, returning everything an IKResult needs.

The problem and its target come apart: ``problem`` is the target-free part of a ProblemRecord
(every field but ``position`` and ``rotation``, in the record's order: see
beekin.problem.IKProblem.kernel_problem), built once per solver object, and each call passes the
target beside it. Why a plain tuple: numba's dispatcher types a plain tuple of arrays, numbers and
None in C (a type fingerprint), but a NamedTuple through its Python ``typeof``, field by field:
measured ~2 us for a ProblemRecord and ~3.8 us for the 14-field HybridConfig per call, against
~0.3 us for the same values as plain tuples. So the caller passes ``problem`` (its Secondary as a
plain (2,) tuple) and ``settings`` (the HybridConfig's fields as a plain tuple), and the records are
built here, in compiled code, where building a NamedTuple costs nothing. The rebuilt records have the types of the ones built in Python, so the search compiled
here is the very ``hybrid`` that every other route runs: same inputs, same answer, bit for bit.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numba import types
from numba.extending import overload

from .collision import min_clearance
from .hybrid import HybridConfig, hybrid
from .objective import settle_and_check
from .record import ProblemRecord, Secondary
from .seeding import child_seeds


def as_secondary(value):
    """None stays None, a Secondary stays itself, a plain (posture_weight, limit_margin_weight)
    tuple becomes a Secondary (compiled use only; chosen at compile time from the type)."""
    raise NotImplementedError("as_secondary is only callable from compiled code")


@overload(as_secondary)
def _as_secondary(value):
    if isinstance(value, types.NoneType) or isinstance(value, types.NamedTuple):
        return lambda value: value
    return lambda value: Secondary(value[0], value[1])


@nb.njit(cache=True, nogil=True, inline="always")
def as_record(f, position, rotation):
    """The ProblemRecord of the target-free problem f (a plain tuple of the record's 13 other
    fields, f[10] as for as_secondary) aimed at position (3,) [m] and rotation (3, 3)."""
    return ProblemRecord(f[0], f[1], f[2], f[3], f[4], position, rotation, f[5], f[6], f[7], f[8], f[9],
                         as_secondary(f[10]), f[11], f[12])


@nb.njit(cache=True, nogil=True, inline="always")
def as_hybrid_config(s):
    """The HybridConfig of the plain tuple s of its 14 fields, in HybridConfig's order."""
    return HybridConfig(s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9], s[10], s[11], s[12], s[13])


@nb.njit(cache=True, nogil=True)
def hybrid_checked(problem, position, rotation, full, tol, rot_tol, settings, x0, seed_words, seed, derive, q_out):
    """``hybrid`` (see _kernels/hybrid.py) on the target-free `problem` aimed at position (3,) [m]
    and rotation (3, 3) (the identity for position only), with the config of
    `settings` (plain tuples, see the module's note), from x0 (n,) (length 0: none), its answer
    settled into q_out (n,) [rad or m] (continuous joints wrapped, all clipped) and re-checked by
    FK there. The seed: with `derive` False, `seed` is the int64 kernel seed itself; with `derive`
    True, the kernel seed of target 0 of an entropy is derived here (seeding.child_seeds: what
    beekin._seeding.kernel_seed gives, in the same call), the entropy given by its little-endian
    uint32 words seed_words (k,), or, when seed_words is empty, by `seed` itself (0 <= seed < 2**32).

    Returns (cost at the unsettled answer, nfev, nit, history (nit,), success of the search,
    timed_out, position error [m] at q_out, orientation error [rad] at q_out).
    """
    if derive:
        words = seed_words
        if words.shape[0] == 0:
            words = np.empty(1, dtype=np.uint32)
            words[0] = np.uint32(seed)
        seed = child_seeds(words, 1, 0).view(np.int64)[0]  # the same 64 bits as as_kernel_int
    prob = as_record(problem, position, rotation)
    q, fun, nfev, nit, history, success, timed_out = hybrid(prob, full, tol, rot_tol,
                                                           as_hybrid_config(settings), x0, seed)
    pe, ae = settle_and_check(q, prob, q_out)
    return fun, nfev, nit, history, success, timed_out, pe, ae


@nb.njit(cache=True, nogil=True)
def hybrid_checked_clear(problem, position, rotation, full, tol, rot_tol, settings, x0, seed_words, seed, derive,
                         q_out):
    """hybrid_checked on a problem with collision geometry (problem[11] a Collision), and the
    clearance of its settled answer q_out (n,) in the same call: returns hybrid_checked's 8 values,
    then the smallest signed distance [m] over every checked pair at q_out and that pair's index in
    collision.pair_distances' order (collision.min_clearance: (inf, -1) with no pair)."""
    fun, nfev, nit, history, success, timed_out, pe, ae = hybrid_checked(
        problem, position, rotation, full, tol, rot_tol, settings, x0, seed_words, seed, derive, q_out)
    col = problem[11]
    clearance, pair = min_clearance(q_out, col, problem[0], problem[2])
    return fun, nfev, nit, history, success, timed_out, pe, ae, clearance, pair
