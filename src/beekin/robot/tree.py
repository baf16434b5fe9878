"""A robot with several tips (two arms on one torso, a hand and a head): one joint vector, one chain
per tip, and the chain from the same base to any other link of its file.

    tree = beekin.load_robot("talos.urdf", base_link="base_link",
                             tips=["arm_left_7_link", "arm_right_7_link", "head_2_link"])
    tree.joint_names          # every joint moving some tip, each once, shared joints (the torso) once
    beekin.fk(tree, q, link="arm_left_7_link")

Each tip's chain is loaded by the file's own loader (URDF, xacro, MJCF, SDF: the same base, that tip),
and the chains' joints are matched by name: a joint two chains share (a torso joint) is one entry of
q and moves both tips. A joint's limits must agree in every chain that holds it.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ..exceptions import RobotModelError
from .model import Robot

# Where each robot loaded from a file came from: (path, xacro_args, the loader's options without
# the chain, base link, tip link); beekin.robot.library fills it. It gives the chain to any other
# link of the same file (link_chain).
ORIGINS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


@dataclass(frozen=True, eq=False)
class RobotTree:
    """A robot with several tips from one file (immutable).

    Attributes:
        name: the robot's name.
        base: the base link's name; every pose is in its frame [m].
        tips: (T,) the tips' link names.
        chains: (T,) Robots, base -> each tip (their joints named as in the file).
        joint_names: (n,) every joint that moves some tip, each once, in the order first met going
            through the chains.
        lower, upper: (n,) limits [rad or m]; continuous: (n,) bool; joint_types: (n,) int8, 0
            revolute, 1 prismatic.
        chain_joints: (T,) int arrays: the entries of q each chain's joint vector takes, in its order.
        source: where the model comes from.
    """

    name: str
    base: str
    tips: tuple
    chains: tuple
    joint_names: tuple
    lower: np.ndarray
    upper: np.ndarray
    continuous: np.ndarray
    joint_types: np.ndarray
    chain_joints: tuple
    source: str = ""

    @property
    def dof(self) -> int:
        """The number of joints n of q."""
        return len(self.joint_names)

    def chain(self, tip: str) -> Robot:
        """The chain base -> tip (one of `tips`)."""
        return self.chains[self.tips.index(tip)]

    def __repr__(self) -> str:
        return f"RobotTree({self.name!r}, {self.dof} joints, tips {', '.join(self.tips)})"


def tree_of_chains(chains, tips, base: str, name: str, source: str = "") -> RobotTree:
    """One RobotTree of chains (Robots, one per tip, all from `base`), joints matched by name."""
    names: list[str] = []
    lower: list[float] = []
    upper: list[float] = []
    continuous: list[bool] = []
    types: list[int] = []
    where: dict[str, int] = {}
    chain_joints = []
    for tip, chain in zip(tips, chains):
        dof_types = chain.dof_types
        indices = []
        for i, joint in enumerate(chain.joint_names):
            if joint in where:
                k = where[joint]
                if (lower[k], upper[k], continuous[k]) != (chain.lower[i], chain.upper[i], bool(chain.continuous[i])):
                    raise RobotModelError(f"{name}: joint {joint!r} has other limits in the chain to {tip!r} "
                                          f"({chain.lower[i]:g}..{chain.upper[i]:g}) than before "
                                          f"({lower[k]:g}..{upper[k]:g})")
            else:
                k = where[joint] = len(names)
                names.append(joint)
                lower.append(float(chain.lower[i]))
                upper.append(float(chain.upper[i]))
                continuous.append(bool(chain.continuous[i]))
                types.append(int(dof_types[i]))
            indices.append(k)
        chain_joints.append(np.array(indices, dtype=np.int64))
    return RobotTree(name=name, base=base, tips=tuple(tips), chains=tuple(chains), joint_names=tuple(names),
                     lower=_frozen(lower), upper=_frozen(upper), continuous=_frozen(continuous, bool),
                     joint_types=_frozen(types, np.int8), chain_joints=tuple(chain_joints), source=source)


def _frozen(values, dtype=float) -> np.ndarray:
    out = np.array(values, dtype=dtype)
    out.setflags(write=False)
    return out


def load_tree(path: str, tips, base: str | None, load) -> RobotTree:
    """The RobotTree of the file at `path` with these tips (link names), from `base` (default: the
    file's root); load(tip) loads the chain base -> tip with the file's loader."""
    if not isinstance(tips, (list, tuple)):
        raise RobotModelError(f"{path}: tips must be a list of link names; got {tips!r}")
    tips = list(tips)
    if not tips or not all(isinstance(t, str) and t for t in tips):
        raise RobotModelError(f"{path}: tips must be a non-empty list of link names; got {tips!r}")
    if len(set(tips)) != len(tips):
        raise RobotModelError(f"{path}: tips {tips!r} name a link twice")
    chains = [load(tip) for tip in tips]
    bases = {ORIGINS[c][3] if c in ORIGINS else None for c in chains}
    base_name = base if base is not None else next(iter(bases)) or ""
    return tree_of_chains(chains, tips, base_name, chains[0].name, source=f"{path}, base {base_name}, tips "
                          + ", ".join(tips))


def joints_in(model, chain: Robot, link: str) -> np.ndarray:
    """The entries of the model's q (n,) that `chain`'s joints take, matched by name; an error when
    the chain moves with a joint the model does not hold."""
    names = model.joint_names
    where = {name: i for i, name in enumerate(names)}
    missing = [j for j in chain.joint_names if j not in where]
    if missing:
        raise RobotModelError(f"link {link!r} moves with joint(s) {', '.join(missing)}, which robot "
                              f"{model.name!r} does not hold; name it as a tip of the robot")
    return np.array([where[j] for j in chain.joint_names], dtype=np.int64)
