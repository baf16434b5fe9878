"""Rotation kernels: the geodesic angle between two rotations, the rotation vector (log map) of
their difference, and the defect of a near-rotation matrix. Arrays and scalars only."""

from __future__ import annotations

import math

import numba as nb


@nb.njit(cache=True, nogil=True, inline="always")
def rotation_angle_scalars(target, r00, r01, r02, r10, r11, r12, r20, r21, r22):
    """Geodesic angle [rad] between rotation `target` (3, 3) and the rotation given by its nine
    entries (robust near 0 and pi): with E = target^T R, atan2(|vee(E - E^T)| / 2, (tr E - 1) / 2)."""
    e00 = target[0, 0] * r00 + target[1, 0] * r10 + target[2, 0] * r20
    e11 = target[0, 1] * r01 + target[1, 1] * r11 + target[2, 1] * r21
    e22 = target[0, 2] * r02 + target[1, 2] * r12 + target[2, 2] * r22
    e01 = target[0, 0] * r01 + target[1, 0] * r11 + target[2, 0] * r21
    e10 = target[0, 1] * r00 + target[1, 1] * r10 + target[2, 1] * r20
    e02 = target[0, 0] * r02 + target[1, 0] * r12 + target[2, 0] * r22
    e20 = target[0, 2] * r00 + target[1, 2] * r10 + target[2, 2] * r20
    e12 = target[0, 1] * r02 + target[1, 1] * r12 + target[2, 1] * r22
    e21 = target[0, 2] * r01 + target[1, 2] * r11 + target[2, 2] * r21
    sx = e21 - e12
    sy = e02 - e20
    sz = e10 - e01
    sin_a = 0.5 * math.sqrt(sx * sx + sy * sy + sz * sz)
    cos_a = 0.5 * (e00 + e11 + e22 - 1.0)
    return math.atan2(sin_a, cos_a)


@nb.njit(cache=True, nogil=True)
def rotation_log_into(target, pose, out):
    """World-frame rotation vector [rad] of R_target @ R^T (R = pose[:3, :3]) written to out[3:6];
    returns its angle [rad] (the geodesic angle, robust near 0 and pi)."""
    # E = target @ R^T
    e00 = target[0, 0] * pose[0, 0] + target[0, 1] * pose[0, 1] + target[0, 2] * pose[0, 2]
    e01 = target[0, 0] * pose[1, 0] + target[0, 1] * pose[1, 1] + target[0, 2] * pose[1, 2]
    e02 = target[0, 0] * pose[2, 0] + target[0, 1] * pose[2, 1] + target[0, 2] * pose[2, 2]
    e10 = target[1, 0] * pose[0, 0] + target[1, 1] * pose[0, 1] + target[1, 2] * pose[0, 2]
    e11 = target[1, 0] * pose[1, 0] + target[1, 1] * pose[1, 1] + target[1, 2] * pose[1, 2]
    e12 = target[1, 0] * pose[2, 0] + target[1, 1] * pose[2, 1] + target[1, 2] * pose[2, 2]
    e20 = target[2, 0] * pose[0, 0] + target[2, 1] * pose[0, 1] + target[2, 2] * pose[0, 2]
    e21 = target[2, 0] * pose[1, 0] + target[2, 1] * pose[1, 1] + target[2, 2] * pose[1, 2]
    e22 = target[2, 0] * pose[2, 0] + target[2, 1] * pose[2, 1] + target[2, 2] * pose[2, 2]
    vx = e21 - e12
    vy = e02 - e20
    vz = e10 - e01
    sin_a = 0.5 * math.sqrt(vx * vx + vy * vy + vz * vz)
    cos_a = 0.5 * (e00 + e11 + e22 - 1.0)
    angle = math.atan2(sin_a, cos_a)
    if cos_a > -0.99:
        k = 0.5 if sin_a < 1e-300 else 0.5 * angle / sin_a
        out[3] = k * vx
        out[4] = k * vy
        out[5] = k * vz
        return angle
    # Near pi: the axis from the symmetric part, its sign from the skew part.
    d0 = e00
    d1 = e11
    d2 = e22
    if d0 >= d1 and d0 >= d2:
        ax = math.sqrt(max(0.0, (d0 - cos_a) / (1.0 - cos_a)))
        ay = (e01 + e10) / (2.0 * (1.0 - cos_a) * ax) if ax > 0.0 else 0.0
        az = (e02 + e20) / (2.0 * (1.0 - cos_a) * ax) if ax > 0.0 else 0.0
    elif d1 >= d2:
        ay = math.sqrt(max(0.0, (d1 - cos_a) / (1.0 - cos_a)))
        ax = (e01 + e10) / (2.0 * (1.0 - cos_a) * ay) if ay > 0.0 else 0.0
        az = (e12 + e21) / (2.0 * (1.0 - cos_a) * ay) if ay > 0.0 else 0.0
    else:
        az = math.sqrt(max(0.0, (d2 - cos_a) / (1.0 - cos_a)))
        ax = (e02 + e20) / (2.0 * (1.0 - cos_a) * az) if az > 0.0 else 0.0
        ay = (e12 + e21) / (2.0 * (1.0 - cos_a) * az) if az > 0.0 else 0.0
    if ax * vx + ay * vy + az * vz < 0.0:
        ax = -ax
        ay = -ay
        az = -az
    out[3] = angle * ax
    out[4] = angle * ay
    out[5] = angle * az
    return angle


@nb.njit(cache=True, nogil=True)
def rotation_defect(r):
    """(max_ij |R R^T - I|_ij, det R) of a (3, 3) float64 matrix R; NaN entries give NaN."""
    worst = 0.0
    for i in range(3):
        for j in range(3):
            s = r[i, 0] * r[j, 0] + r[i, 1] * r[j, 1] + r[i, 2] * r[j, 2]
            d = abs(s - (1.0 if i == j else 0.0))
            if not d <= worst:  # NaN propagates
                worst = d
    det = (r[0, 0] * (r[1, 1] * r[2, 2] - r[1, 2] * r[2, 1])
           - r[0, 1] * (r[1, 0] * r[2, 2] - r[1, 2] * r[2, 0])
           + r[0, 2] * (r[1, 0] * r[2, 1] - r[1, 1] * r[2, 0]))
    return worst, det


@nb.njit(cache=True, nogil=True)
def rotations_exact(rs, tol):
    """True when every (3, 3) matrix of rs (m, 3, 3) is a rotation to `tol` (max |R R^T - I| <= tol,
    det R > 0; NaN fails): the stacked form of rotation_defect's test."""
    for k in range(rs.shape[0]):
        defect, det = rotation_defect(rs[k])
        if not (defect <= tol and det > 0.0):
            return False
    return True


@nb.njit(cache=True, nogil=True)
def target_exact(position, rotation, limit, tol):
    """True when position (3,) [m] is finite and within +-limit in every coordinate and rotation
    (3, 3) (length 0: none) is a rotation to `tol` (max |R R^T - I| <= tol, det R > 0); NaN fails.
    One compiled check of a target's arrays, of any memory layout."""
    for i in range(3):
        if not (-limit <= position[i] <= limit):
            return False
    if rotation.shape[0] == 0:
        return True
    defect, det = rotation_defect(rotation)
    return defect <= tol and det > 0.0
