"""The dynamic programme of beekin.planning in one compiled call: layered nodes (a base solution and
the 2 pi copy offsets of its turn joints), lexicographic cost (switches, then weighted travel).

The nodes of one base are a full grid of copy offsets (each turn joint's in-limit offsets form an
interval), numbered from the base's first node with the last turn joint fastest; a node is never
stored, its offsets are decoded from its number. A step between bases a and b, below a half turn in
every turn joint, joins copy k of a to copy k - round((b - a) / 2 pi) of b with the travel of the
wrapped difference; nodes without such a continuation at the best switch count compare every node
of the layer before that has it (the switch candidates). tests/test_planning.py checks the result
against the explicit all-pairs programme in numpy.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

TWO_PI = 2.0 * math.pi


@nb.njit(cache=True, nogil=True)
def node_values(bases, kmin, kcount, block, turn, g, c, out):
    """out (n,) = the values [rad or m] of copy c of base g (its offsets decoded from c)."""
    for j in range(bases.shape[1]):
        out[j] = bases[g, j]
    for u in range(turn.shape[0] - 1, -1, -1):
        k = kmin[g, u] + c % kcount[g, u]
        c //= kcount[g, u]
        out[turn[u]] += TWO_PI * k


@nb.njit(cache=True, nogil=True)
def layer_values(bases, kmin, kcount, block, turn, b0, b1, out):
    """out (block[b1] - block[b0], n) = the values of every node of bases b0..b1-1."""
    row = np.empty(bases.shape[1])
    for g in range(b0, b1):
        for c in range(block[g + 1] - block[g]):
            node_values(bases, kmin, kcount, block, turn, g, c, row)
            out[block[g] - block[b0] + c, :] = row


@nb.njit(cache=True, nogil=True)
def programme(bases, base_start, layers, kmin, kcount, block, turn, wrap, cont, bounds, weights, S0, C0,
              rej_step, rej_a, rej_b):
    """The chosen node (global number) (L,) of each reachable layer.

    bases (B, n) [rad or m]; base_start (m + 1,): layer i's bases; layers (L,): the reachable pose
    indices; kmin, kcount (B, t): each base's copy offsets (first, how many) per turn joint;
    block (B + 1,): each base's first node; turn (t,): the turn joints; wrap (n,) bool: turn or
    continuous; cont (n,) bool; bounds (L - 1, n): each step's bound (inf for none); weights (n,);
    S0, C0: switches and travel of layer 0's nodes; rej_step, rej_a, rej_b: base pairs (global)
    counted as switches at a step (1-based in `layers`)."""
    n = bases.shape[1]
    t = turn.shape[0]
    back = np.full(block[block.shape[0] - 1], -1, np.int64)
    S = S0.copy()
    C = C0.copy()
    offsets = np.empty(t, np.int64)
    prev_q = np.empty((0, n))
    prev_layer = -1
    for step in range(1, layers.shape[0]):
        p_layer = layers[step - 1]
        c_layer = layers[step]
        bp0 = base_start[p_layer]
        A = base_start[p_layer + 1] - bp0
        bc0 = base_start[c_layer]
        Bn = base_start[c_layer + 1] - bc0
        plo = block[bp0]
        clo = block[bc0]
        bound = bounds[step - 1]
        cost = np.empty((A, Bn))
        over = np.zeros((A, Bn), np.bool_)
        shift = np.zeros((A, Bn, max(t, 1)), np.int64)
        same = np.zeros((A, Bn), np.bool_)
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
                # copy c of b continues copy c of a (the same node number in its base) where both
                # bases have the same copy grid and the step shifts no turn joint's offset
                aligned = True
                for u in range(t):
                    if (kcount[bp0 + a, u] != kcount[bc0 + b, u]
                            or kmin[bc0 + b, u] + shift[a, b, u] != kmin[bp0 + a, u]):
                        aligned = False
                same[a, b] = aligned
        rejected = np.zeros((A, Bn), np.bool_)
        for r in range(rej_step.shape[0]):
            if rej_step[r] == step:
                rejected[rej_a[r] - bp0, rej_b[r] - bc0] = True
                over[rej_a[r] - bp0, rej_b[r] - bc0] = True
        Ns = block[bc0 + Bn] - clo
        S_new = np.full(Ns, np.inf)
        C_new = np.full(Ns, np.inf)
        for b in range(Bn):  # every node's best continuation, the bases before taken in order (ties: the first)
            g = bc0 + b
            s0 = block[g] - clo
            copies = block[g + 1] - block[g]
            for a in range(A):
                ga = bp0 + a
                p0 = block[ga] - plo
                step_s = 1.0 if over[a, b] else 0.0
                step_c = cost[a, b]
                if same[a, b]:  # copy c continues copy c
                    for c in range(copies):
                        cand_s = S[p0 + c] + step_s
                        cand_c = C[p0 + c] + step_c
                        s = s0 + c
                        if cand_s < S_new[s] or (cand_s == S_new[s] and cand_c < C_new[s]):
                            S_new[s] = cand_s
                            C_new[s] = cand_c
                            back[clo + s] = block[ga] + c
                    continue
                for u in range(t):
                    offsets[u] = kmin[g, u]
                for c in range(copies):
                    if c > 0:  # the next copy: offsets counted up, the last turn joint fastest
                        for u in range(t - 1, -1, -1):
                            offsets[u] += 1
                            if offsets[u] < kmin[g, u] + kcount[g, u]:
                                break
                            offsets[u] = kmin[g, u]
                    index = block[ga]
                    stride = 1
                    ok = True
                    for u in range(t - 1, -1, -1):
                        k = offsets[u] + shift[a, b, u] - kmin[ga, u]
                        if k < 0 or k >= kcount[ga, u]:
                            ok = False
                            break
                        index += k * stride
                        stride *= kcount[ga, u]
                    if not ok:
                        continue
                    cand_s = S[index - plo] + step_s
                    cand_c = C[index - plo] + step_c
                    s = s0 + c
                    if cand_s < S_new[s] or (cand_s == S_new[s] and cand_c < C_new[s]):
                        S_new[s] = cand_s
                        C_new[s] = cand_c
                        back[clo + s] = index
        least = np.inf
        for p in range(S.shape[0]):
            if S[p] < least:
                least = S[p]
        needy = 0
        for s in range(Ns):
            if S_new[s] >= least + 1.0:
                needy += 1
        if needy > 0:  # the switch candidates, from the nodes at the least switch count
            if prev_layer != p_layer:
                prev_q = np.empty((S.shape[0], n))
                layer_values(bases, kmin, kcount, block, turn, bp0, bp0 + A, prev_q)
            cur_q = np.empty((Ns, n))
            layer_values(bases, kmin, kcount, block, turn, bc0, bc0 + Bn, cur_q)
            # below a half turn in every turn joint a pair within the bound is a translation
            # candidate already, so a switch candidate costs a switch and at least the travel of
            # its bases' wrapped difference: a base (or a node) whose travel so far plus that is
            # no better than what a node has is skipped (exact)
            small = True
            for u in range(t):
                if not bound[turn[u]] < math.pi:
                    small = False
            least_c = np.full(A, np.inf)  # the least travel so far at the least switch count, per base
            for a in range(A):
                ga = bp0 + a
                for p in range(block[ga] - plo, block[ga + 1] - plo):
                    if S[p] == least and C[p] < least_c[a]:
                        least_c[a] = C[p]
            for b in range(Bn):
                g = bc0 + b
                for c in range(block[g + 1] - block[g]):
                    s = block[g] + c - clo
                    if not S_new[s] >= least + 1.0:
                        continue
                    for a in range(A):
                        if least_c[a] == np.inf:
                            continue
                        prunes = small and S_new[s] == least + 1.0
                        if prunes and least_c[a] + cost[a, b] >= C_new[s]:
                            continue
                        ga = bp0 + a
                        for p in range(block[ga] - plo, block[ga + 1] - plo):
                            if S[p] != least:
                                continue
                            if prunes and C[p] + cost[a, b] >= C_new[s]:
                                continue
                            total = 0.0
                            flag = rejected[a, b]
                            for j in range(n):
                                d = cur_q[s, j] - prev_q[p, j]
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
                                back[clo + s] = plo + p
                                prunes = small and S_new[s] == least + 1.0
            prev_q = cur_q  # the next step's layer before, already decoded
            prev_layer = c_layer
        S = S_new
        C = C_new
    last = layers[layers.shape[0] - 1]
    lo = block[base_start[last]]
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
