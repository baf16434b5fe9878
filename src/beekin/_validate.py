"""The one place where the entry points (beekin.solve, solve_all, solve_batch, solve_path and the
CLI) validate targets and options. Every function returns a clean copy or raises a BeekinError
subclass whose message names the argument (and, for stacked inputs, the 0-based row) and says what
is allowed.

Orientation rule, the same everywhere: a quaternion (w, x, y, z) whose norm is within
``QUATERNION_TOL`` of 1 is divided by its norm; a matrix with max |R R^T - I| <= ``ROTATION_TOL``
and det R > 0 is projected onto the nearest rotation (polar decomposition by SVD). Anything further
from valid is refused: it is most likely a typo, a wrong (x, y, z, w) order or a transposed table.

Conventions (as beekin.orientation): quaternions are scalar first (w, x, y, z); roll-pitch-yaw
(r, p, y) [rad] means ``R = RotZ(y) @ RotY(p) @ RotX(r)``.
"""

from __future__ import annotations

import functools
import math
import numbers

import numpy as np

from .exceptions import InvalidInputError, InvalidParameterError


def _rotation():
    """scipy's Rotation, imported on first use: scipy.spatial adds ~0.4 s to every start-up
    (beekin solve-batch on position targets never needs it)."""
    from scipy.spatial.transform import Rotation

    return Rotation


QUATERNION_TOL = 1e-3  # |norm - 1| up to this is normalised, beyond it refused
ROTATION_TOL = 1e-3  # max |R R^T - I| up to this (with det R > 0) is re-orthonormalised, beyond refused
MAX_POSITION = 1e6  # [m] a coordinate (target or tool point) beyond this is refused
ORIENTATION_FORMS = ("matrix", "quaternion", "rpy", "rotvec")
QUATERNION_ORDERS = ("wxyz", "xyzw")  # scalar first (Eigen, Pinocchio, rtb) or last (ROS, scipy)

__all__ = [
    "QUATERNION_TOL", "ROTATION_TOL", "MAX_POSITION", "ORIENTATION_FORMS", "as_number", "as_tolerance",
    "as_weight", "as_positive", "as_count", "as_position", "as_positions", "as_joint_vector",
    "as_rotation_matrix", "as_rotation_matrices", "quaternion_to_matrix", "quaternions_to_matrices",
    "rpy_to_matrix", "as_orientation", "as_orientations", "quaternion_norm_defects",
    "QUATERNION_ORDERS", "as_quat_order", "rotvec_to_matrix", "as_pose", "as_target", "as_targets",
    "float_array", "one_orientation",
]


# ------------------------------------------------------------------------------------- scalars
_REALS = (float, int, np.floating, np.integer)  # (checked first: an ABC check costs ~1 us)
_INTEGERS = (int, np.integer)


def _is_real(value) -> bool:
    """A real number that is not a bool: int, float, a numpy scalar or any numbers.Real."""
    return not isinstance(value, (bool, np.bool_)) and (isinstance(value, _REALS) or isinstance(value, numbers.Real))


def _finite_float(value) -> float | None:
    """float(value) for a finite real number that is not a bool, else None."""
    if not _is_real(value):
        return None
    try:
        number = float(value)
    except OverflowError:  # an int beyond the float range
        return None
    return number if math.isfinite(number) else None


def as_number(value, name: str, *, error: type[Exception] = InvalidInputError) -> float:
    """A finite real number (int, float or numpy scalar; not a bool or a string) -> float."""
    if not _is_real(value):
        raise error(f"{name} must be a number; got {value!r}")
    out = float(value)
    if not np.isfinite(out):
        raise error(f"{name} must be a finite number; got {value!r}")
    return out


def as_tolerance(value, name: str, *, error: type[Exception] = InvalidInputError) -> float:
    """A tolerance or weight: a finite number >= 0 -> float."""
    number = _finite_float(value)
    if number is None or number < 0:
        raise error(f"{name} must be a finite number >= 0; got {value!r}")
    return number


def as_weight(value, name: str, *, positive: bool = False) -> float:
    """An objective weight: a finite number >= 0 (> 0 with positive=True) -> float."""
    weight = as_tolerance(value, name)
    if positive and weight == 0.0:
        raise InvalidInputError(f"{name} must be > 0; got {value!r}")
    return weight


def as_positive(value, name: str, *, optional: bool = False, error: type[Exception] = InvalidInputError):
    """A finite number > 0 -> float (None passes when optional)."""
    if value is None and optional:
        return None
    number = _finite_float(value)
    if number is None or number <= 0:
        raise error(f"{name} must be a positive number{' or None' if optional else ''}; got {value!r}")
    return number


def as_count(value, name: str, *, optional: bool = False, error: type[Exception] = InvalidParameterError):
    """An integer >= 1 (counts, workers, attempts) -> int (None passes when optional)."""
    if value is None and optional:
        return None
    if (isinstance(value, (bool, np.bool_)) or not (isinstance(value, _INTEGERS) or isinstance(value, numbers.Integral))
            or value < 1):
        raise error(f"{name} must be an integer >= 1{' or None' if optional else ''}; got {value!r}")
    return int(value)


# ------------------------------------------------------------------------------------- arrays
def float_array(value, what: str) -> np.ndarray:
    """value as a float64 array (no copy when it is one), refusing what is not real numbers with
    one InvalidInputError: strings, ragged lists, objects, complex numbers (their imaginary part
    would be dropped) and masked arrays with a masked entry (the mask would be ignored)."""
    if type(value) is np.ndarray and value.dtype is _FLOAT64:  # (already one: nothing to convert or refuse)
        return value
    if isinstance(value, _NOT_NUMBERS):
        if isinstance(value, _MASKED):
            if np.ma.is_masked(value):
                raise InvalidInputError(f"{what} has masked entries; give plain numbers")
        else:
            raise InvalidInputError(f"{what} must be numbers; got {value!r}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        arr = None
    if arr is None or arr.dtype.kind not in "biuf" or (arr.dtype.kind == "b" and arr.ndim == 0):
        if arr is not None and arr.dtype.kind == "c":
            raise InvalidInputError(f"{what} must be real numbers; got complex values {_shown(value)}")
        raise InvalidInputError(f"{what} must be numbers; got {_shown(value)}")
    return arr if arr.dtype is _FLOAT64 or arr.dtype == _FLOAT64 else arr.astype(np.float64)


_MASKED = np.ma.MaskedArray
_NOT_NUMBERS = (str, bytes, _MASKED)
_FLOAT64 = np.dtype(np.float64)


def _shown(value) -> str:
    shown = repr(value)
    return shown[:80] + "..." if len(shown) > 80 else shown


def _check_coordinates(arr: np.ndarray, what: str, rows: bool) -> None:
    """Finite and within MAX_POSITION; for rows=True arr is (m, 3) and the message names the row."""
    finite = np.isfinite(arr)
    big = np.abs(np.where(finite, arr, 0.0)) > MAX_POSITION
    if rows:
        bad = np.flatnonzero(~finite.all(axis=1))
        if bad.size:
            raise InvalidInputError(f"{what} row {bad[0]} is not finite: {arr[bad[0]].tolist()}")
        bad = np.flatnonzero(big.any(axis=1))
        if bad.size:
            raise InvalidInputError(f"{what} row {bad[0]} is {arr[bad[0]].tolist()}: a coordinate beyond "
                                    f"{MAX_POSITION:g} m is refused")
    else:
        if not finite.all():
            raise InvalidInputError(f"{what} must be finite; got {arr.tolist()}")
        if big.any():
            raise InvalidInputError(f"{what} is {arr.tolist()}: a coordinate beyond {MAX_POSITION:g} m is refused")


def as_position(value, name: str = "target position") -> np.ndarray:
    """A point [m]: three finite numbers (x, y, z), each within MAX_POSITION -> (3,) float64."""
    arr = float_array(value, f"{name} (x, y, z) [m]")
    if arr.shape != (3,):
        raise InvalidInputError(f"{name} must be 3 numbers (x, y, z) in metres; got shape {arr.shape}")
    x, y, z = arr.tolist()
    if not (abs(x) <= MAX_POSITION and abs(y) <= MAX_POSITION and abs(z) <= MAX_POSITION):  # (NaN fails too)
        _check_coordinates(arr, name, rows=False)  # the message
    return np.ascontiguousarray(arr)


def as_positions(value, name: str = "positions") -> np.ndarray:
    """Stacked points [m]: shape (m, 3), m >= 1, finite, within MAX_POSITION -> (m, 3) float64."""
    arr = float_array(value, f"{name} (m, 3) [m]")
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
        raise InvalidInputError(f"{name} must have shape (m, 3) with m >= 1; got {arr.shape}")
    _check_coordinates(arr, name, rows=True)
    return np.ascontiguousarray(arr)


def as_joint_vector(robot, value, name: str = "q", *, optional: bool = False):
    """A joint vector (n,) [rad or m] of `robot` (x0, q0, q_ref): n finite numbers -> (n,) float64
    (None passes when optional)."""
    if value is None and optional:
        return None
    arr = float_array(value, f"{name} ({robot.dof} joint values)")
    if arr.shape != (robot.dof,):
        raise InvalidInputError(f"{name} must have {robot.dof} values for {robot.name}; got shape {arr.shape}")
    if not math.isfinite(arr.sum()) and not np.all(np.isfinite(arr)):  # (a finite sum: every value finite)
        raise InvalidInputError(f"{name} must be finite; got {arr.tolist()}")
    return np.ascontiguousarray(arr)


# -------------------------------------------------------------------------------- orientations
def _where(what: str, rows: np.ndarray | None, i: int) -> str:
    return what if rows is None else f"{what} row {i}"


def quaternion_norm_defects(quaternions) -> np.ndarray:
    """|norm - 1| of quaternions (m, 4) -> (m,); a row is accepted when this is <= QUATERNION_TOL."""
    return np.abs(np.linalg.norm(np.asarray(quaternions, dtype=np.float64), axis=-1) - 1.0)


def _quaternions(arr: np.ndarray, what: str, stacked: bool) -> np.ndarray:
    """(m, 4) finite quaternions -> (m, 3, 3), refusing any row further than QUATERNION_TOL from unit."""
    norms = np.linalg.norm(arr, axis=1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > QUATERNION_TOL)
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(
            f"{_where(what, arr if stacked else None, i)} {arr[i].tolist()} has norm {norms[i]:.6g}; "
            f"a unit quaternion (w, x, y, z) needs norm 1 (within {QUATERNION_TOL:g})")
    unit = arr / norms[:, None]
    return _rotation().from_quat(unit[:, [1, 2, 3, 0]]).as_matrix().reshape(-1, 3, 3)


def _matrices(arr: np.ndarray, what: str, stacked: bool) -> np.ndarray:
    """(m, 3, 3) finite matrices -> rotations, refusing any row further than ROTATION_TOL from SO(3)."""
    defects = np.abs(np.einsum("mij,mkj->mik", arr, arr) - np.eye(3)).max(axis=(1, 2))
    dets = np.linalg.det(arr)
    bad = np.flatnonzero((defects > ROTATION_TOL) | ~(dets > 0))
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(
            f"{_where(what, arr if stacked else None, i)} is not a rotation matrix: max |R R^T - I| = "
            f"{defects[i]:.3g}, det R = {dets[i]:.6g} (need R R^T = I within {ROTATION_TOL:g} and det R = +1)")
    out = arr.copy()
    fix = np.flatnonzero(defects > 1e-12)  # exact rotations pass unchanged, the others are projected
    if fix.size:
        u, _, vt = np.linalg.svd(arr[fix])
        out[fix] = u @ vt  # nearest rotation in the Frobenius norm (det > 0 keeps it proper)
    return np.ascontiguousarray(out)


def _finite(arr: np.ndarray, what: str, stacked: bool) -> None:
    flat = arr.reshape(len(arr), -1) if stacked else arr.reshape(1, -1)
    bad = np.flatnonzero(~np.isfinite(flat).all(axis=1))
    if bad.size:
        raise InvalidInputError(f"{_where(what, arr if stacked else None, int(bad[0]))} must be finite; "
                                f"got {(arr[bad[0]] if stacked else arr).tolist()}")


@functools.lru_cache(maxsize=None)
def _shape_text(shape: tuple) -> str:
    """A shape as the messages write it: (3, 3), (4,), (m, 4) for (None, 4)."""
    return "(" + ", ".join("m" if d is None else str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"


def _finite_array(value, what: str, shape: tuple, form: str | None = None) -> np.ndarray:
    """value as a finite float64 array of `shape` (a leading None: a stack of any length m); errors
    name `what` (a stack's first bad row) and, where value is not numbers, `form` (default the shape)."""
    stacked = shape[0] is None
    text = _shape_text(shape)
    arr = float_array(value, f"{what} {form or text}")
    if (arr.shape[1:] != shape[1:] or arr.ndim != len(shape)) if stacked else arr.shape != shape:
        raise InvalidInputError(f"{what} must have shape {text}; got shape {arr.shape}")
    _finite(arr, what, stacked=stacked)
    return arr


def as_rotation_matrix(value, what: str = "orientation") -> np.ndarray:
    """A rotation matrix (3, 3) under the orientation rule -> (3, 3) float64, exactly orthonormal."""
    arr = _finite_array(value, what, (3, 3))
    return _matrices(arr[None], what, stacked=False)[0]


def as_rotation_matrices(value, what: str = "orientations") -> np.ndarray:
    """Rotation matrices (m, 3, 3) under the orientation rule -> (m, 3, 3); errors name the row."""
    arr = _finite_array(value, what, (None, 3, 3))
    return _matrices(arr, what, stacked=True)


def quaternion_to_matrix(value, what: str = "quaternion") -> np.ndarray:
    """A quaternion (4,) (w, x, y, z) under the orientation rule -> rotation matrix (3, 3)."""
    arr = _finite_array(value, what, (4,), "(w, x, y, z)")
    return _quaternions(arr[None], what, stacked=False)[0]


def quaternions_to_matrices(value, what: str = "orientations") -> np.ndarray:
    """Quaternions (m, 4) (w, x, y, z) under the orientation rule -> (m, 3, 3); errors name the row."""
    arr = _finite_array(value, what, (None, 4))
    return _quaternions(arr, what, stacked=True)


def rpy_to_matrix(value, what: str = "roll-pitch-yaw") -> np.ndarray:
    """Roll, pitch, yaw (3,) [rad] -> ``RotZ(yaw) @ RotY(pitch) @ RotX(roll)`` (3, 3)."""
    arr = _finite_array(value, what, (3,), "(3,) [rad]")
    return _finite_rotations(_rotation().from_euler("xyz", arr).as_matrix(), arr, what)  # extrinsic x, y, z


def as_orientation(value, form: str | None = None, what: str = "orientation") -> np.ndarray | None:
    """One orientation in any accepted form -> rotation matrix (3, 3), or None for None.

    Args:
        value: a (3, 3) rotation matrix, a (4,) quaternion (w, x, y, z) or (3,) roll, pitch, yaw
            [rad] or a (3,) rotation vector [rad]; a (9,) sequence is a matrix row by row when
            ``form="matrix"``.
        form: "matrix", "quaternion", "rpy" or "rotvec"; None tells a matrix from a quaternion by
            the shape and refuses 3 numbers (roll-pitch-yaw or rotation vector: say which).
    """
    if value is None:
        return None
    if form is not None and form not in ORIENTATION_FORMS:
        raise InvalidInputError(f"unknown orientation form {form!r}; use one of {', '.join(ORIENTATION_FORMS)}")
    if isinstance(value, (str, bytes)):
        arr = None
    else:
        try:
            arr = float_array(value, what)
        except InvalidInputError:
            arr = None
    if arr is None:
        raise InvalidInputError(
            f"{what} must be a 3x3 rotation matrix, a quaternion (w, x, y, z) or roll-pitch-yaw; got {value!r}")
    if form is None:
        if arr.shape == (3,):
            raise InvalidInputError(f"{what} {arr.tolist()} {_AMBIGUOUS}")
        if arr.shape == (4,):
            raise InvalidInputError(f"{what} {arr.tolist()}: {QUAT_ORDER_NEEDED}")
        form = {(3, 3): "matrix"}.get(arr.shape)
        if form is None:
            raise InvalidInputError(
                f"{what} has shape {arr.shape}; give a (3, 3) rotation matrix, 4 quaternion values "
                "(w, x, y, z) or 3 roll-pitch-yaw angles [rad]")
    if form == "matrix":
        return as_rotation_matrix(arr.reshape(3, 3) if arr.size == 9 else arr, f"{what} matrix")
    if form == "quaternion":
        return quaternion_to_matrix(arr, f"{what} quaternion")
    if form == "rotvec":
        return rotvec_to_matrix(arr, f"{what} rotation vector")
    return rpy_to_matrix(arr, f"{what} roll-pitch-yaw")


def as_orientations(value, count: int, what: str = "orientations") -> np.ndarray | None:
    """None, rotation matrices (count, 3, 3) or quaternions (count, 4) (w, x, y, z) -> (count, 3, 3)
    or None, under the orientation rule; an error names the first bad row (0-based)."""
    if value is None:
        return None
    arr = float_array(value, f"{what} ((m, 3, 3) matrices or (m, 4) quaternions)")
    if not ((arr.ndim == 3 and arr.shape[1:] == (3, 3)) or (arr.ndim == 2 and arr.shape[1] == 4)):
        raise InvalidInputError(f"{what} must be (m, 3, 3) rotation matrices or (m, 4) quaternions (w, x, y, z); "
                                f"got shape {arr.shape}")
    if arr.shape[0] != count:
        raise InvalidInputError(f"{arr.shape[0]} orientations for {count} positions; the counts must match")
    if arr.ndim == 2:
        return quaternions_to_matrices(arr, what)
    return as_rotation_matrices(arr, what)


# ------------------------------------------------------------------ named orientation kinds, poses
QUAT_ORDER_NEEDED = ("a quaternion's order must be stated: quat_order='wxyz' (scalar first, as MuJoCo, "
                     "transforms3d, the Robotics Toolbox and `beekin fk` write it) or quat_order='xyzw' (scalar "
                     "last, as ROS messages, scipy's Rotation.as_quat() and PyBullet write it); or pass a 3x3 "
                     "matrix or a scipy Rotation, which need no order")


def as_quat_order(order) -> str:
    """"wxyz" (scalar first) or "xyzw" (scalar last: ROS, scipy) -> the same string; None (not
    stated) is refused naming both conventions: a quaternion is never read in a guessed order."""
    if order is None:
        raise InvalidInputError(QUAT_ORDER_NEEDED)
    if not isinstance(order, str) or order.lower() not in QUATERNION_ORDERS:
        raise InvalidInputError(f"quat_order must be 'wxyz' (scalar first) or 'xyzw' (scalar last, as ROS "
                                f"and scipy); got {order!r}")
    return order.lower()


def _wxyz(arr: np.ndarray, order: str) -> np.ndarray:
    """Quaternions (..., 4) in `order` -> (..., 4) scalar first."""
    return arr[..., [3, 0, 1, 2]] if as_quat_order(order) == "xyzw" else arr


def rotvec_to_matrix(value, what: str = "rotation vector") -> np.ndarray:
    """A rotation vector (3,) [rad] (axis times angle) -> rotation matrix (3, 3)."""
    arr = _finite_array(value, what, (3,), "(3,) [rad]")
    return _finite_rotations(_rotation().from_rotvec(arr).as_matrix(), arr, what)


def _finite_rotations(matrices: np.ndarray, angles: np.ndarray, what: str) -> np.ndarray:
    """matrices (3, 3) or (m, 3, 3) made from angles (3,) or (m, 3) [rad], refused (naming the first
    bad row) where an angle too large for double precision gave no finite rotation."""
    flat = np.isfinite(matrices.reshape(-1, 9)).all(axis=1)
    if not flat.all():
        i = int(np.flatnonzero(~flat)[0])
        row = angles.reshape(-1, 3)[i]
        where = what if angles.ndim == 1 else f"{what} row {i}"
        raise InvalidInputError(f"{where} {row.tolist()} [rad] gives no finite rotation: angles must be finite numbers "
                                "small enough for double precision")
    return matrices


def as_pose(value, what: str = "pose") -> tuple[np.ndarray, np.ndarray]:
    """A homogeneous transform (4, 4) [m] -> (position (3,), rotation (3, 3)); the last row must be
    (0, 0, 0, 1) and the rotation block obeys the orientation rule."""
    arr = _finite_array(value, what, (4, 4))
    if np.abs(arr[3] - [0.0, 0.0, 0.0, 1.0]).max() > 1e-9:
        raise InvalidInputError(f"{what} is not a homogeneous transform: its last row is {arr[3].tolist()}, "
                                "not [0, 0, 0, 1]")
    return as_position(arr[:3, 3], f"{what} position"), as_rotation_matrix(arr[:3, :3], f"{what} rotation")


def _shape(value) -> tuple | None:
    """np.shape of value, or None where it has none (ragged lists, strings)."""
    if value is None or isinstance(value, (str, bytes)):
        return None
    try:
        return tuple(np.shape(value))
    except (ValueError, TypeError):
        return None


_AMBIGUOUS = ("is 3 numbers, which could be roll-pitch-yaw or a rotation vector: pass rpy=(roll, pitch, "
              "yaw) or rotvec=(rx, ry, rz) [rad] instead")


def one_orientation(orientation, rpy, rotvec, quat_order: str | None, what: str) -> np.ndarray | None:
    if orientation is None and rpy is None and rotvec is None:
        return None
    given = [k for k, v in (("orientation", orientation), ("rpy", rpy), ("rotvec", rotvec)) if v is not None]
    if len(given) > 1:
        raise InvalidInputError(f"give one orientation, not {' and '.join(given)}")
    if rpy is not None:
        return rpy_to_matrix(rpy, f"{what} rpy")
    if rotvec is not None:
        return rotvec_to_matrix(rotvec, f"{what} rotvec")
    if orientation is None:
        return None
    arr = None if isinstance(orientation, (str, bytes)) else orientation
    try:
        arr = None if arr is None else float_array(arr, what)
    except InvalidInputError:
        arr = None
    if arr is not None and arr.shape == (3,):
        raise InvalidInputError(f"{what} {arr.tolist()} {_AMBIGUOUS}")
    if arr is not None and arr.shape == (4,):
        if quat_order is None:
            raise InvalidInputError(f"{what} {arr.tolist()}: {QUAT_ORDER_NEEDED}")
        order = as_quat_order(quat_order)
        _finite(arr, f"{what} quaternion", stacked=False)
        norm = float(np.linalg.norm(arr))
        if abs(norm - 1.0) > QUATERNION_TOL:
            raise InvalidInputError(f"{what} quaternion ({', '.join(order)}) {arr.tolist()} has norm {norm:.6g}; "
                                    f"a unit quaternion needs norm 1 (within {QUATERNION_TOL:g})")
        return quaternion_to_matrix(_wxyz(arr, order), f"{what} quaternion ({', '.join(order)})")
    return as_orientation(orientation, None, what)


def as_target(position, orientation=None, *, pose=None, rpy=None, rotvec=None, quat_order: str | None = None,
              what: str = "orientation") -> tuple[np.ndarray, np.ndarray | None]:
    """One target of beekin.solve / solve_all -> (position (3,) [m], rotation (3, 3) or None).

    The position may be a (4, 4) homogeneous transform (or one may come as ``pose=``), which then
    carries the orientation too. Otherwise at most one of: `orientation` ((3, 3) matrix, or (4,)
    quaternion in `quat_order`, "wxyz" or "xyzw"), `rpy` ((3,) roll, pitch, yaw [rad]) or `rotvec`
    ((3,) rotation vector [rad]); a bare (3,) `orientation` is refused (it could be either).
    """
    if pose is None and _shape(position) == (4, 4):
        pose, position = position, None
    if pose is not None:
        if position is not None:
            raise InvalidInputError("give the target as a position or as a (4, 4) pose, not both")
        if any(v is not None for v in (orientation, rpy, rotvec)):
            raise InvalidInputError("a (4, 4) pose carries its orientation; do not also give orientation, rpy or rotvec")
        return as_pose(pose)
    if position is None:
        raise InvalidInputError("no target: give a position (3,) [m] or a (4, 4) pose")
    return as_position(position), one_orientation(orientation, rpy, rotvec, quat_order, what)


def as_targets(positions, orientations=None, *, poses=None, rpy=None, rotvec=None,
               quat_order: str | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Stacked targets of solve_batch / solve_path -> (positions (m, 3) [m], rotations (m, 3, 3) or None).

    `positions` may be (m, 4, 4) homogeneous transforms (or given as ``poses=``). Otherwise at most one
    of: `orientations` ((m, 3, 3) matrices or (m, 4) quaternions in `quat_order`), `rpy` ((m, 3) roll,
    pitch, yaw [rad]) or `rotvec` ((m, 3) rotation vectors [rad]); (m, 3) `orientations` is refused as
    ambiguous. Errors name the first bad row (0-based).
    """
    shape = _shape(positions)
    if poses is None and shape is not None and len(shape) == 3 and shape[1:] == (4, 4):
        poses, positions = positions, None
    if poses is not None:
        if positions is not None or any(v is not None for v in (orientations, rpy, rotvec)):
            raise InvalidInputError("(m, 4, 4) poses carry position and orientation; give nothing else")
        arr = float_array(poses, "poses (m, 4, 4)")
        if arr.ndim != 3 or arr.shape[1:] != (4, 4) or len(arr) == 0:
            raise InvalidInputError(f"poses must have shape (m, 4, 4) with m >= 1; got {arr.shape}")
        _finite(arr, "poses", stacked=True)
        bad = np.flatnonzero(np.abs(arr[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1) > 1e-9)
        if bad.size:
            raise InvalidInputError(f"poses row {bad[0]} is not a homogeneous transform: its last row is "
                                    f"{arr[bad[0], 3].tolist()}, not [0, 0, 0, 1]")
        return as_positions(arr[:, :3, 3], "pose positions"), as_rotation_matrices(arr[:, :3, :3], "pose rotations")
    positions = as_positions(positions)
    m = len(positions)
    given = [k for k, v in (("orientations", orientations), ("rpy", rpy), ("rotvec", rotvec)) if v is not None]
    if len(given) > 1:
        raise InvalidInputError(f"give one kind of orientations, not {' and '.join(given)}")
    for name, value, convert in (("rpy", rpy, "xyz"), ("rotvec", rotvec, None)):
        if value is None:
            continue
        arr = float_array(value, f"{name} (m, 3) [rad]")
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise InvalidInputError(f"{name} must have shape (m, 3) [rad]; got shape {arr.shape}")
        if len(arr) != m:
            raise InvalidInputError(f"{len(arr)} {name} rows for {m} positions; the counts must match")
        _finite(arr, name, stacked=True)
        rot = _rotation().from_euler(convert, arr) if convert else _rotation().from_rotvec(arr)
        return positions, np.ascontiguousarray(_finite_rotations(rot.as_matrix().reshape(-1, 3, 3), arr, name))
    shape = _shape(orientations)
    if shape is not None:
        if len(shape) == 2 and shape[1] == 3:
            raise InvalidInputError(f"orientations of shape {tuple(shape)} {_AMBIGUOUS.replace('3 numbers', '3 per row')}")
        if len(shape) == 2 and shape[1] == 4:
            if quat_order is None:
                raise InvalidInputError(f"orientations of shape {tuple(shape)} are quaternions: {QUAT_ORDER_NEEDED}")
            orientations = _wxyz(float_array(orientations, "orientations (m, 4)"), quat_order)
        elif quat_order is not None:
            as_quat_order(quat_order)
    return positions, as_orientations(orientations, m)
