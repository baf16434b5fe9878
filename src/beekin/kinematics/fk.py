"""Public forward kinematics: validation and allocation around the compiled kernels (_kernels/fk.py)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..exceptions import InvalidInputError
from .._kernels import fk as kernels
from ..robot.library import load_robot
from ..robot.model import Robot


class PackedChain(NamedTuple):
    """A robot in kernel form: pre (m, 4, 4) with the base folded in, tip (4, 4) = post @ tool,
    joint_types (m,) int8 (m chain joints, = n without mimic joints); coupling: None, or the
    mimic joints' couplings (m, 3) in the kernels' form (_kernels.fk.coupling_array)."""

    pre: np.ndarray
    tip: np.ndarray
    joint_types: np.ndarray
    coupling: np.ndarray | None = None


def pack_chain(robot: Robot, tool: np.ndarray | None = None) -> PackedChain:
    """Pack `robot` for the kernels; `tool` (4, 4) overrides robot.tool when given."""
    pre = np.ascontiguousarray(robot.pre, dtype=np.float64).copy()
    pre[0] = robot.base @ pre[0]
    tip = robot.post @ (robot.tool if tool is None else tool)
    coupling = None
    if robot.coupling is not None:
        c = robot.coupling
        coupling = kernels.coupling_array(c.source, c.multiplier, c.offset)
    return PackedChain(pre, np.ascontiguousarray(tip), np.ascontiguousarray(robot.joint_types), coupling)


def as_joint_vector(robot: Robot, q, *, name: str = "q") -> np.ndarray:
    """Validate one joint vector: (n,) finite floats; raises InvalidInputError naming the problem."""
    try:
        arr = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be {robot.dof} numbers; got {q!r}") from None
    if arr.shape != (robot.dof,):
        raise InvalidInputError(f"{name} must have {robot.dof} values for {robot.name}; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite; got {arr.tolist()}")
    return np.ascontiguousarray(arr)


def as_joint_batch(robot: Robot, qs, *, name: str = "qs") -> np.ndarray:
    """Validate a batch of joint vectors: (m, n) finite floats."""
    arr = np.asarray(qs, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != robot.dof:
        raise InvalidInputError(f"{name} must have shape (m, {robot.dof}) for {robot.name}; got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite")
    return np.ascontiguousarray(arr)


def fk(robot: "Robot | str", q, *, link: str | None = None) -> np.ndarray:
    """Tool pose in the world frame, (4, 4) [m], for joint vector q (n,) [rad or m]; `robot` is a
    Robot, a built-in name or a robot file (as beekin.load_robot), or a RobotTree (several tips).

    link: the pose of that link instead (its frame, no tool): any link below the base of a robot
    loaded from a file; a RobotTree needs it (beekin.kinematics.tips.tips_fk gives every tip)."""
    from ..robot.library import link_chain
    from ..robot.tree import RobotTree, joints_in

    if link is not None or isinstance(robot, RobotTree):
        if link is None:
            raise InvalidInputError(f"{robot.name} has several tips ({', '.join(robot.tips)}); name one: link=")
        if not isinstance(link, str):
            raise InvalidInputError(f"link must be a link name; got {link!r}")
        model = robot if isinstance(robot, RobotTree) else _robot(robot)
        q = np.asarray(q, dtype=np.float64)
        if q.shape != (model.dof,):
            raise InvalidInputError(f"q must have {model.dof} values for {model.name}; got shape {q.shape}")
        chain = link_chain(model, link)
        return fk(chain, q[joints_in(model, chain, link)])
    robot = _robot(robot)
    q = as_joint_vector(robot, q)
    chain = pack_chain(robot)
    out = np.empty((4, 4))
    if chain.coupling is None:
        kernels.fk_pose_into(chain.pre, chain.tip, chain.joint_types, q, out)
    else:
        (out[0, 0], out[0, 1], out[0, 2], out[1, 0], out[1, 1], out[1, 2], out[2, 0], out[2, 1], out[2, 2],
         out[0, 3], out[1, 3], out[2, 3]) = kernels.fk_pose_scalars_coupled(chain.pre, chain.tip, chain.joint_types,
                                                                           q, chain.coupling)
        out[3] = (0.0, 0.0, 0.0, 1.0)
    return out


def fk_batch(robot: "Robot | str", qs) -> np.ndarray:
    """Tool poses (m, 4, 4) [m] for joint vectors qs (m, n); `robot` as for fk."""
    robot = _robot(robot)
    qs = as_joint_batch(robot, qs)
    chain = pack_chain(robot)
    out = np.empty((qs.shape[0], 4, 4))
    kernels.fk_pose_batch_into(chain.pre, chain.tip, chain.joint_types, _chain_values(robot, qs), out)
    return out


def _robot(robot) -> Robot:
    return robot if isinstance(robot, Robot) else load_robot(robot)


def tip_point(chain: PackedChain, point=None) -> np.ndarray:
    """The point (3,) [m], given in the tool frame, expressed in the last joint's frame."""
    p = np.zeros(3) if point is None else np.asarray(point, dtype=float)
    return np.ascontiguousarray(chain.tip[:3, :3] @ p + chain.tip[:3, 3])


def fk_position_batch(robot: Robot, qs, point=None) -> np.ndarray:
    """World positions (m, 3) [m] of `point` (3,) in the tool frame (default the tool origin)."""
    qs = as_joint_batch(robot, qs)
    chain = pack_chain(robot)
    out = np.empty((qs.shape[0], 3))
    kernels.fk_point_batch_into(chain.pre, tip_point(chain, point), chain.joint_types, _chain_values(robot, qs), out)
    return out


def _chain_values(robot: Robot, qs: np.ndarray) -> np.ndarray:
    """qs (k, n) as the chain's joint values (k, m) (qs itself without mimic joints)."""
    return qs if robot.coupling is None else np.ascontiguousarray(robot.chain_q(qs))
