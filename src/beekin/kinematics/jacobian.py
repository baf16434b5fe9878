"""The geometric Jacobian at the tool point: the wrapper of the compiled kernel (_kernels/jacobian.py).

Rows 0-2 are linear velocity [m/rad, or m/m for a prismatic joint], rows 3-5 angular velocity
[rad/rad, 0 for a prismatic joint], both in the world frame, at the tool point (the paper's xs, ys, zs
carried by the tool frame). For joint i with world axis z_i through origin o_i and tool point p:

    revolute:  J[:3, i] = z_i x (p - o_i),  J[3:, i] = z_i
    prismatic: J[:3, i] = z_i,              J[3:, i] = 0
"""

from __future__ import annotations

import numpy as np

from .._kernels.jacobian import fk_jacobian_into, fk_jacobian_into_coupled, jacobians_into
from ..exceptions import InvalidInputError
from ..robot.library import load_robot
from .fk import as_joint_vector, pack_chain, tip_point


def _point(point) -> np.ndarray:
    """A (3,) finite point [m]."""
    try:
        arr = np.asarray(point, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"point must be 3 numbers (x, y, z) in metres; got {point!r}") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"point must be 3 finite numbers (x, y, z) in metres; got {point!r}")
    return arr


def jacobian(robot, q, point=None) -> np.ndarray:
    """Geometric Jacobian (6, n) of `robot` at q (n,) [rad or m], world frame, at the tool point.

    Args:
        robot: a Robot.
        q: (n,) joint vector [rad or m].
        point: (3,) optional point in the tool frame [m] (default the tool origin).
    Returns:
        (6, n): rows 0-2 linear [m/rad], rows 3-5 angular [rad/rad] (prismatic columns: [m/m], 0).
    """
    robot = load_robot(robot)
    q = as_joint_vector(robot, q)
    chain = pack_chain(robot)
    p = None if point is None else _point(point)
    jac = np.empty((6, robot.dof))
    if chain.coupling is None:
        fk_jacobian_into(chain.pre, chain.tip, chain.joint_types, tip_point(chain, p), q,
                         np.empty((robot.dof, 6)), np.empty((4, 4)), jac)
    else:
        fk_jacobian_into_coupled(chain.pre, chain.tip, chain.joint_types, tip_point(chain, p), q, chain.coupling,
                                 np.empty((0, 6)), np.empty((4, 4)), jac)
    return jac


def jacobian_batch(robot, qs, point=None) -> np.ndarray:
    """Geometric Jacobians (m, 6, n) of `robot` at the rows of qs (m, n) [rad or m], as `jacobian`
    gives each (world frame, at the tool point, or at `point` (3,) [m] in the tool frame), in one
    compiled call."""
    robot = load_robot(robot)
    arr = np.asarray(qs, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != robot.dof:
        raise InvalidInputError(f"qs must be (m, {robot.dof}) joint vectors for {robot.name}; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError("qs must be finite")
    chain = pack_chain(robot)
    p = None if point is None else _point(point)
    out = np.empty((len(arr), 6, robot.dof))
    jacobians_into(chain.pre, chain.tip, chain.joint_types, tip_point(chain, p), np.ascontiguousarray(arr),
                   chain.coupling, out)
    return out
