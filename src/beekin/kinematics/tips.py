"""Several chains of one robot packed for the compiled kernels (beekin._kernels.goals), and the FK of
every one of their tips in one compiled pass.

A model (a Robot or a RobotTree) has a joint vector q (n,); some of its joints may be frozen at a
value, the others are the search variables x (k,) in order. Each chain (a Robot from the model's
base to some link) names its joints; they are matched to q by name.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._kernels import goals as kernels
from ..exceptions import InvalidInputError
from ..robot.library import link_chain
from ..robot.tree import RobotTree, joints_in
from .fk import pack_chain


class PackedTips(NamedTuple):
    """Chains in the goals kernels' form (see beekin._kernels.goals): pre (M, 12), start (T + 1,),
    tip (T, 12), joint_types (M,) int64, index (M,) int64 (the search variable of each chain joint,
    -1 when frozen), multiplier (M,), offset (M,) [rad or m]."""

    pre: np.ndarray
    start: np.ndarray
    tip: np.ndarray
    joint_types: np.ndarray
    index: np.ndarray
    multiplier: np.ndarray
    offset: np.ndarray


def _rows(frames: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(frames[..., :3, :].reshape(frames.shape[:-2] + (12,)))


def pack_tips(model, chains, free: np.ndarray, values: np.ndarray) -> PackedTips:
    """Pack `chains` ((link name, Robot from the model's base to that link) pairs) of `model` (a Robot or a RobotTree):
    free (n,) bool, the model's joints that are search variables (in order); values (n,) the model's
    joint values where not free [rad or m]."""
    variable = np.cumsum(free) - 1
    pre, start, tip, types, index, multiplier, offset = [], [0], [], [], [], [], []
    for link, chain in chains:
        entries = joints_in(model, chain, link)
        packed = pack_chain(chain)
        m = len(packed.joint_types)
        if packed.coupling is None:
            source, mult, off = np.arange(m), np.ones(m), np.zeros(m)
        else:
            source, mult, off = chain.coupling.source, chain.coupling.multiplier, chain.coupling.offset
        for i in range(m):
            entry = entries[int(source[i])]
            if free[entry]:
                index.append(int(variable[entry]))
                offset.append(float(off[i]))
            else:
                index.append(-1)
                offset.append(float(mult[i] * values[entry] + off[i]))
            multiplier.append(float(mult[i]))
        pre.append(_rows(packed.pre))
        tip.append(_rows(packed.tip[None])[0])
        types.extend(int(t) for t in packed.joint_types)
        start.append(start[-1] + m)
    return PackedTips(np.ascontiguousarray(np.concatenate(pre)), np.array(start, dtype=np.int64),
                      np.ascontiguousarray(np.array(tip)), np.array(types, dtype=np.int64),
                      np.array(index, dtype=np.int64), np.array(multiplier), np.array(offset))


def tip_rows(packed: PackedTips, x: np.ndarray) -> np.ndarray:
    """(T, 12) every chain's tip frame at the search vector x (k,), 12 scalars a row (the top three
    rows of the pose, row by row), one compiled pass."""
    rows = np.empty((len(packed.start) - 1, 12))
    kernels.tip_frames(*packed, np.ascontiguousarray(x, dtype=np.float64), rows)
    return rows


def frames_of(packed: PackedTips, x: np.ndarray) -> np.ndarray:
    """(T, 4, 4) every chain's tip pose [m] at the search vector x (k,), one compiled pass."""
    rows = tip_rows(packed, x)
    out = np.zeros((rows.shape[0], 4, 4))
    out[:, :3, :] = rows.reshape(-1, 3, 4)
    out[:, 3, 3] = 1.0
    return out


def tips_fk(model, q, links=None) -> dict:
    """{link: (4, 4) pose [m]} of every tip of a RobotTree (or the named links, of a tree or a
    Robot from a file) at q (n,) [rad or m], in one compiled pass."""
    if links is None:
        if not isinstance(model, RobotTree):
            raise InvalidInputError("name the links (links=[...]); a single-chain robot has one tool frame (beekin.fk)")
        links = model.tips
    links = list(links)
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (model.dof,) or not np.all(np.isfinite(q)):
        raise InvalidInputError(f"q must be {model.dof} finite joint values for {model.name}; got shape {q.shape}")
    chains = [(link, link_chain(model, link)) for link in links]
    packed = pack_tips(model, chains, np.ones(model.dof, dtype=bool), q)
    return dict(zip(links, frames_of(packed, q)))
