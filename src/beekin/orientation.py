"""Orientation targets: rotation matrices, unit quaternions (w, x, y, z) and roll-pitch-yaw.

Conventions:

- quaternion ``(w, x, y, z)``, scalar first, Hamilton product (as in Eigen, Pinocchio, the Robotics
  Toolbox's ``UnitQuaternion`` and ROS after reordering);
- roll-pitch-yaw ``(r, p, y)`` [rad] means ``R = RotZ(y) @ RotY(p) @ RotX(r)`` (fixed axes x, then y,
  then z), the URDF ``rpy`` convention and the Robotics Toolbox's ``rpy2r(..., order="zyx")``.

Every public function validates its input and raises ``InvalidInputError`` naming the bad value.
One rule for every entry point: a quaternion whose norm is within 1e-3 of 1 is normalised, a matrix
within 1e-3 of orthonormal (det > 0) is re-orthonormalised; anything further is refused.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from . import _validate
from ._validate import QUATERNION_TOL as QUATERNION_NORM_TOL, ROTATION_TOL  # noqa: F401 (public names)


def _rotation():
    """scipy's Rotation, imported on first use: scipy.spatial adds ~0.4 s to every start-up
    (beekin solve-batch on position targets never needs it)."""
    from scipy.spatial.transform import Rotation

    return Rotation


FORMS = _validate.ORIENTATION_FORMS


def as_rotation_matrix(value, what: str = "orientation") -> np.ndarray:
    """Validate a rotation matrix (3, 3) -> a (3, 3) rotation. Within 1e-3 of orthonormal (with det > 0)
    it is re-orthonormalised; further away it is an error (see beekin._validate)."""
    return _validate.as_rotation_matrix(value, what)


def quat_to_matrix(quaternion, what: str = "quaternion") -> np.ndarray:
    """Unit quaternion (4,) ``(w, x, y, z)`` -> rotation matrix (3, 3).

    A quaternion whose norm is within 1e-3 of 1 is normalised; one further from unit length is an
    error (it is most likely a typo, or x, y, z, w order).
    """
    return _validate.quaternion_to_matrix(quaternion, what)


def matrix_to_quat(rotation) -> np.ndarray:
    """Rotation matrix (3, 3) -> unit quaternion (4,) ``(w, x, y, z)`` with w >= 0."""
    x, y, z, w = _rotation().from_matrix(as_rotation_matrix(rotation, "rotation")).as_quat()
    q = np.array([w, x, y, z])
    return -q if q[0] < 0 else q


def rpy_to_matrix(rpy, what: str = "roll-pitch-yaw") -> np.ndarray:
    """Roll, pitch, yaw (3,) [rad] -> ``RotZ(yaw) @ RotY(pitch) @ RotX(roll)`` (3, 3)."""
    return _validate.rpy_to_matrix(rpy, what)


def matrix_to_rpy(rotation) -> np.ndarray:
    """Rotation matrix (3, 3) -> roll, pitch, yaw (3,) [rad], pitch in [-pi/2, pi/2]; at the
    singularity (|pitch| = pi/2) roll is set to 0."""
    r = as_rotation_matrix(rotation, "rotation")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy's gimbal-lock warning: the third angle (roll) is set to 0
        yaw, pitch, roll = _rotation().from_matrix(r).as_euler("ZYX")  # intrinsic z-y'-x'' = extrinsic x, y, z
    return np.array([roll, pitch, yaw])


def axis_angle_to_matrix(axis, angle: float) -> np.ndarray:
    """Rotation (3, 3) by `angle` [rad] about the unit vector `axis` (3,) (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    return _rotation().from_rotvec(k / np.linalg.norm(k) * float(angle)).as_matrix()


def rotation_z_onto(axis) -> np.ndarray:
    """A rotation (3, 3) R with R @ (0, 0, 1) = axis (unit (3,)), the smallest such rotation."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    z = np.array([0.0, 0.0, 1.0])
    cos_t = float(np.clip(z @ a, -1.0, 1.0))
    cross = np.cross(z, a)
    sin_t = float(np.linalg.norm(cross))
    if sin_t < 1e-15:
        return np.eye(3) if cos_t > 0 else np.diag([1.0, -1.0, -1.0])  # RotX(pi) for -z
    return axis_angle_to_matrix(cross / sin_t, math.atan2(sin_t, cos_t))


def geodesic_angle(r1, r2) -> float:
    """Angle [rad] of the rotation r1^T r2, both (3, 3): the geodesic distance on SO(3), in [0, pi]."""
    e = np.asarray(r1, dtype=float).T @ np.asarray(r2, dtype=float)
    s = 0.5 * np.linalg.norm([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]])
    c = 0.5 * (np.trace(e) - 1.0)
    return float(math.atan2(s, c))


def as_orientation(value, form: str | None = None) -> np.ndarray | None:
    """Any accepted orientation form -> rotation matrix (3, 3), or None for None.

    Args:
        value: a (3, 3) rotation matrix, a (4,) unit quaternion (w, x, y, z), or (3,) roll, pitch,
            yaw [rad] or rotation vector [rad]; a (9,) sequence is read as a matrix row by row when
            ``form="matrix"``.
        form: "matrix", "quaternion" (read as (w, x, y, z)), "rpy" or "rotvec" to say which; None
            takes a (3, 3) matrix and refuses four numbers (a quaternion's order must be stated) and
            three (they could be rpy or a rotation vector).

    A quaternion within 1e-3 of unit norm is normalised, a matrix within 1e-3 of orthonormal is
    re-orthonormalised; anything further is refused with InvalidInputError (beekin._validate).
    """
    return _validate.as_orientation(value, form)
