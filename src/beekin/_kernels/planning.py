"""The dynamic programme of beekin.planning in one compiled call: layered nodes (a base solution and
the 2 pi copy offsets of its turn joints), lexicographic cost (switches, then weighted travel).

Nodes of one base form a full grid of copy offsets (each turn joint's in-limit offsets are an
interval), laid out joint after joint (the first turn joint slowest), so the node of a base with
given offsets is found by arithmetic. A step between bases a and b, below a half turn in every
turn joint, joins copy k of a to copy k - round((b - a) / 2 pi) of b with the travel of the
wrapped difference; nodes without such a continuation at the best switch count compare every node
of the layer before that has it (the switch candidates). The numpy reference is
benchmarks/path_planning.py's explicit programme (and beekin.planning's docstring).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

TWO_PI = 2.0 * math.pi


@nb.njit(cache=True, nogil=True)
def programme(bases, base_start, layers, node_start, node_base, node_offsets, node_q, kmin, kcount, block,
              turn, wrap, cont, bounds, weights, S0, C0, rej_step, rej_a, rej_b):
    """The chosen node (L,) of each reachable layer.

    bases (B, n) [rad or m]; base_start (m + 1,): layer i's bases; layers (L,): the reachable pose
    indices; node_start (m + 1,), node_base (N,), node_offsets (N, t), node_q (N, n): the nodes;
    kmin, kcount (B, t): each base's copy offsets (first, how many) per turn joint; block (B,): its
    first node; turn (t,): the turn joints; wrap (n,) bool: turn or continuous; cont (n,) bool;
    bounds (L - 1, n): each step's bound (inf for none); weights (n,); S0, C0: switches and travel
    of layer 0's nodes; rej_step, rej_a, rej_b: the base pairs (global indices) counted as switches
    at a step (1-based in `layers`)."""
    n = bases.shape[1]
    t = turn.shape[0]
    N = node_q.shape[0]
    back = np.full(N, -1, np.int64)
    S = S0.copy()
    C = C0.copy()
    for step in range(1, layers.shape[0]):
        p_layer = layers[step - 1]
        c_layer = layers[step]
        plo = node_start[p_layer]
        phi = node_start[p_layer + 1]
        clo = node_start[c_layer]
        chi = node_start[c_layer + 1]
        bp0 = base_start[p_layer]
        A = base_start[p_layer + 1] - bp0
        bc0 = base_start[c_layer]
        Bn = base_start[c_layer + 1] - bc0
        bound = bounds[step - 1]
        cost = np.empty((A, Bn))
        over = np.zeros((A, Bn), np.bool_)
        shift = np.zeros((A, Bn, t), np.int64)
        for a in range(A):
            for b in range(Bn):
                total = 0.0
                flag = False
                u = 0
                for j in range(n):
                    d = bases[bc0 + b, j] - bases[bp0 + a, j]
                    if wrap[j]:
                        k = math.floor(d / TWO_PI + 0.5)
                        d -= TWO_PI * k
                        if u < t and turn[u] == j:
                            shift[a, b, u] = k
                    if u < t and turn[u] == j:
                        u += 1
                    ad = abs(d)
                    total += weights[j] * ad
                    if ad > bound[j]:
                        flag = True
                cost[a, b] = total
                over[a, b] = flag
        rejected = np.zeros((A, Bn), np.bool_)
        for r in range(rej_step.shape[0]):
            if rej_step[r] == step:
                rejected[rej_a[r] - bp0, rej_b[r] - bc0] = True
                over[rej_a[r] - bp0, rej_b[r] - bc0] = True
        Ns = chi - clo
        S_new = np.full(Ns, np.inf)
        C_new = np.full(Ns, np.inf)
        for s in range(Ns):
            node = clo + s
            b = node_base[node] - bc0
            best_s = np.inf
            best_c = np.inf
            best_p = -1
            for a in range(A):
                ga = bp0 + a
                index = block[ga]
                stride = 1
                ok = True
                for u in range(t - 1, -1, -1):
                    k = node_offsets[node, u] + shift[a, b, u] - kmin[ga, u]
                    if k < 0 or k >= kcount[ga, u]:
                        ok = False
                        break
                    index += k * stride
                    stride *= kcount[ga, u]
                if not ok:
                    continue
                p = index - plo
                cand_s = S[p] + (1.0 if over[a, b] else 0.0)
                cand_c = C[p] + cost[a, b]
                if cand_s < best_s or (cand_s == best_s and cand_c < best_c):
                    best_s = cand_s
                    best_c = cand_c
                    best_p = index
            S_new[s] = best_s
            C_new[s] = best_c
            back[node] = best_p
        least = np.inf
        for p in range(phi - plo):
            if S[p] < least:
                least = S[p]
        for s in range(Ns):  # the switch candidates
            if not S_new[s] >= least + 1.0:
                continue
            node = clo + s
            b = node_base[node] - bc0
            for p in range(phi - plo):
                if S[p] != least:
                    continue
                prev = plo + p
                total = 0.0
                flag = rejected[node_base[prev] - bp0, b]
                for j in range(n):
                    d = node_q[node, j] - node_q[prev, j]
                    if cont[j]:
                        d -= TWO_PI * math.floor(d / TWO_PI + 0.5)
                    ad = abs(d)
                    total += weights[j] * ad
                    if ad > bound[j]:
                        flag = True
                cand_s = least + (1.0 if flag else 0.0)
                cand_c = C[p] + total
                if cand_s < S_new[s] or (cand_s == S_new[s] and cand_c < C_new[s]):
                    S_new[s] = cand_s
                    C_new[s] = cand_c
                    back[node] = prev
        S = S_new
        C = C_new
    last = layers[layers.shape[0] - 1]
    lo = node_start[last]
    end = -1
    for s in range(S.shape[0]):
        if end < 0 or S[s] < S[end] or (S[s] == S[end] and C[s] < C[end]):
            end = s
    chosen = np.empty(layers.shape[0], np.int64)
    node = lo + end
    for step in range(layers.shape[0] - 1, -1, -1):
        chosen[step] = node
        if step > 0:
            node = back[node]
    return chosen
