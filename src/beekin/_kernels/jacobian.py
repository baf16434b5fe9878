"""The geometric Jacobian at the tool point, with the tool pose, in one forward pass (compiled).

Rows 0-2 are linear velocity [m/rad, or m/m for a prismatic joint], rows 3-5 angular velocity
[rad/rad, 0 for a prismatic joint], both in the world frame, at the tool point (the paper's xs, ys, zs
carried by the tool frame). For joint i with world axis z_i through origin o_i and tool point p:

    revolute:  J[:3, i] = z_i x (p - o_i),  J[3:, i] = z_i
    prismatic: J[:3, i] = z_i,              J[3:, i] = 0
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numba import types
from numba.extending import overload

from .fk import PRISMATIC, coupled_value, fk_point_coupled


@nb.njit(cache=True, nogil=True, inline="always")
def _times_frame(t, pre, i):
    """t[:3] = t[:3] @ pre[i] in place: t (>=3, 4) the running frame (its last row stays 0 0 0 1, so
    it is not read), pre (m, 4, 4) the chain's fixed frames."""
    for r in range(3):
        a0 = t[r, 0]
        a1 = t[r, 1]
        a2 = t[r, 2]
        t[r, 3] = a0 * pre[i, 0, 3] + a1 * pre[i, 1, 3] + a2 * pre[i, 2, 3] + t[r, 3]
        t[r, 0] = a0 * pre[i, 0, 0] + a1 * pre[i, 1, 0] + a2 * pre[i, 2, 0]
        t[r, 1] = a0 * pre[i, 0, 1] + a1 * pre[i, 1, 1] + a2 * pre[i, 2, 1]
        t[r, 2] = a0 * pre[i, 0, 2] + a1 * pre[i, 1, 2] + a2 * pre[i, 2, 2]


@nb.njit(cache=True, nogil=True, inline="always")
def _turn(t, c, s):
    """The running frame t turned about its local z axis in place, by the angle of cosine c and
    sine s [-]."""
    for r in range(3):
        x0 = t[r, 0]
        x1 = t[r, 1]
        t[r, 0] = c * x0 + s * x1
        t[r, 1] = -s * x0 + c * x1


@nb.njit(cache=True, nogil=True, inline="always")
def _finish_pose(t, tip, px, py, pz):
    """The running frame t (4, 4) of the last joint made the tool pose in place: its rotation times
    tip[:3, :3], its position the tool point (px, py, pz) [m], its last row 0 0 0 1."""
    for r in range(3):
        a0 = t[r, 0]
        a1 = t[r, 1]
        a2 = t[r, 2]
        t[r, 0] = a0 * tip[0, 0] + a1 * tip[1, 0] + a2 * tip[2, 0]
        t[r, 1] = a0 * tip[0, 1] + a1 * tip[1, 1] + a2 * tip[2, 1]
        t[r, 2] = a0 * tip[0, 2] + a1 * tip[1, 2] + a2 * tip[2, 2]
    t[0, 3] = px
    t[1, 3] = py
    t[2, 3] = pz
    t[3, 0] = 0.0
    t[3, 1] = 0.0
    t[3, 2] = 0.0
    t[3, 3] = 1.0


@nb.njit(cache=True, nogil=True)
def fk_jacobian_into(pre, tip, joint_types, point_last, q, axes, pose, jac):
    """One forward pass: the tool pose and the Jacobian at the tool point, no allocation.

    pre (n, 4, 4), tip (4, 4), joint_types (n,): the packed chain (see kernels.py); point_last (3,):
    the tool point in the last joint frame [m] (tip @ point_tool); q (n,) [rad or m].
    axes (n, 6) scratch: each joint's world axis (0:3) and origin (3:6) [m].
    Writes pose (4, 4): the tool frame, with pose[:3, 3] replaced by the tool point's world position
    [m]; jac (6, n) [m/rad; rad/rad].
    """
    n = q.shape[0]
    # Running 3x4 affine product t (the last row stays 0 0 0 1).
    t = pose  # reuse the output as the running product
    for r in range(3):
        for c in range(4):
            t[r, c] = pre[0, r, c]
    for i in range(n):
        if i > 0:
            _times_frame(t, pre, i)
        # The joint moves about / along the local z axis of the frame before its motion.
        for r in range(3):
            axes[i, r] = t[r, 2]
            axes[i, 3 + r] = t[r, 3]
        if joint_types[i] == PRISMATIC:
            for r in range(3):
                t[r, 3] += t[r, 2] * q[i]
        else:
            c = np.cos(q[i])
            s = np.sin(q[i])
            _turn(t, c, s)
    # Tool point in the world, then the tool rotation R_n @ tip[:3, :3].
    px = t[0, 0] * point_last[0] + t[0, 1] * point_last[1] + t[0, 2] * point_last[2] + t[0, 3]
    py = t[1, 0] * point_last[0] + t[1, 1] * point_last[1] + t[1, 2] * point_last[2] + t[1, 3]
    pz = t[2, 0] * point_last[0] + t[2, 1] * point_last[1] + t[2, 2] * point_last[2] + t[2, 3]
    _finish_pose(t, tip, px, py, pz)
    for i in range(n):
        zx = axes[i, 0]
        zy = axes[i, 1]
        zz = axes[i, 2]
        if joint_types[i] == PRISMATIC:
            jac[0, i] = zx
            jac[1, i] = zy
            jac[2, i] = zz
            jac[3, i] = 0.0
            jac[4, i] = 0.0
            jac[5, i] = 0.0
        else:
            rx = px - axes[i, 3]
            ry = py - axes[i, 4]
            rz = pz - axes[i, 5]
            jac[0, i] = zy * rz - zz * ry
            jac[1, i] = zz * rx - zx * rz
            jac[2, i] = zx * ry - zy * rx
            jac[3, i] = zx
            jac[4, i] = zy
            jac[5, i] = zz


@nb.njit(cache=True, nogil=True)
def fk_jacobian_into_coupled(pre, tip, joint_types, point_last, q, coupling, axes, pose, jac):
    """fk_jacobian_into for a chain with mimic joints (coupling (m, 3), fk.coupling_array): pre (m, 4, 4), joint_types (m,),
    q (n,) independent, jac (6, n). The column of an independent joint is the sum over the chain joints
    it drives of multiplier x that joint's column. `axes` is not used (any array): the tool point is
    found first (fk_point_coupled), then each column is added as the forward pass reaches its joint."""
    n = q.shape[0]
    px, py, pz = fk_point_coupled(pre, point_last, joint_types, q, coupling)
    for r in range(6):
        for j in range(n):
            jac[r, j] = 0.0
    t = pose
    for r in range(3):
        for c in range(4):
            t[r, c] = pre[0, r, c]
    for i in range(pre.shape[0]):
        if i > 0:
            _times_frame(t, pre, i)
        k = coupling[i, 1]
        j = int(coupling[i, 0])
        zx = t[0, 2]
        zy = t[1, 2]
        zz = t[2, 2]
        qi = coupled_value(q, coupling, i)
        if joint_types[i] == PRISMATIC:
            jac[0, j] += k * zx
            jac[1, j] += k * zy
            jac[2, j] += k * zz
            for r in range(3):
                t[r, 3] += t[r, 2] * qi
        else:
            rx = px - t[0, 3]
            ry = py - t[1, 3]
            rz = pz - t[2, 3]
            jac[0, j] += k * (zy * rz - zz * ry)
            jac[1, j] += k * (zz * rx - zx * rz)
            jac[2, j] += k * (zx * ry - zy * rx)
            jac[3, j] += k * zx
            jac[4, j] += k * zy
            jac[5, j] += k * zz
            c = np.cos(qi)
            s = np.sin(qi)
            _turn(t, c, s)
    _finish_pose(t, tip, px, py, pz)


def chain_jacobian_into(pre, tip, joint_types, point_last, q, coupling, axes, pose, jac):
    """fk_jacobian_into (coupling None) or fk_jacobian_into_coupled, chosen at compile time
    (compiled use only)."""
    raise NotImplementedError("chain_jacobian_into is only callable from compiled code")


@overload(chain_jacobian_into)
def _chain_jacobian_into(pre, tip, joint_types, point_last, q, coupling, axes, pose, jac):
    if isinstance(coupling, types.NoneType):
        def plain(pre, tip, joint_types, point_last, q, coupling, axes, pose, jac):
            fk_jacobian_into(pre, tip, joint_types, point_last, q, axes, pose, jac)
        return plain

    def coupled(pre, tip, joint_types, point_last, q, coupling, axes, pose, jac):
        fk_jacobian_into_coupled(pre, tip, joint_types, point_last, q, coupling, axes, pose, jac)
    return coupled


@nb.njit(cache=True, nogil=True)
def jacobians_into(pre, tip, joint_types, point_last, qs, coupling, out):
    """out (m, 6, n): the Jacobian (fk_jacobian_into, or its coupled form when coupling is an array)
    at each row of qs (m, n) [rad or m], in one call."""
    axes = np.empty((pre.shape[0], 6))
    pose = np.empty((4, 4))
    jac = np.empty((6, qs.shape[1]))
    for i in range(qs.shape[0]):
        chain_jacobian_into(pre, tip, joint_types, point_last, qs[i], coupling, axes, pose, jac)
        out[i] = jac
