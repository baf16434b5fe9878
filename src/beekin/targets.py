"""Targets as users pass them, turned into what the kernels take: one target of beekin.IK.solve /
solve_all, or the stacked targets of a batch or a path.

One target is a (3,) position [m]; a (4, 4) homogeneous transform [m]; a (position, orientation)
pair; or a position with ``orientation=`` (a (3, 3) matrix, a (4,) quaternion in `quat_order`, or a
scipy ``Rotation``), ``rpy=`` or ``rotvec=``. Every form takes the same route: converted to float64
arrays (views, lists and numpy scalars alike), checked under _validate's one rule (finite, within
MAX_POSITION, a rotation within its tolerance, normalised), and returned as contiguous copies the
caller may keep. A rotation matrix exact to rounding (max |R R^T - I| <= 1e-12, det R > 0: what
the rule passes unchanged) is recognised by one compiled check; any other goes through the rule,
which projects it or gives the error.
"""

from __future__ import annotations

import numpy as np

from . import _validate
from ._kernels.rotation import rotations_exact, target_exact
from .exceptions import InvalidInputError

EXACT = 1e-12  # max |R R^T - I| of a rotation the rule passes unchanged (_validate._matrices)
_LAST_ROW = [0.0, 0.0, 0.0, 1.0]


def _is_rotation_object(value) -> bool:
    """True for a scipy.spatial.transform.Rotation (recognised without importing scipy)."""
    return not isinstance(value, (np.ndarray, list, tuple)) and type(value).__module__.startswith(
        "scipy.spatial.transform")


def _orientation(orientation, rpy, rotvec, quat_order) -> np.ndarray | None:
    """The rotation (3, 3) of one target's orientation argument(s), or None: a (3, 3) float64 array
    as given (checked with the position, see one_target), any other form through the rule."""
    if orientation is None and rpy is None and rotvec is None:
        return None
    if _is_rotation_object(orientation):
        if orientation.single is False:
            raise InvalidInputError("orientation is a stack of Rotations; one target takes one")
        orientation = orientation.as_matrix()
    if orientation is not None and rpy is None and rotvec is None:
        arr = _validate.float_array(orientation, "orientation")
        if arr.shape == (3, 3):
            return arr
    return _validate.one_orientation(orientation, rpy, rotvec, quat_order, "orientation")


def _checked(position: np.ndarray, rotation: np.ndarray | None, what: str) -> tuple[np.ndarray, np.ndarray | None]:
    """(position (3,), rotation (3, 3) or None) as contiguous float64 arrays, both checked in one
    compiled call: a finite position within MAX_POSITION and a rotation exact to rounding pass as
    they are (a view is copied, a contiguous array kept); anything else goes through the rule
    (_validate: projected within its tolerance, or the error)."""
    if position.shape == (3,):
        position = np.ascontiguousarray(position)
        if rotation is None:  # (three comparisons in Python: below a compiled call's dispatch)
            x, y, z = position.tolist()
            bound = _validate.MAX_POSITION
            if -bound <= x <= bound and -bound <= y <= bound and -bound <= z <= bound:  # (NaN fails)
                return position, None
        elif rotation.shape == (3, 3):
            rotation = np.ascontiguousarray(rotation)
            if target_exact(position, rotation, _validate.MAX_POSITION, EXACT):
                return position, rotation
    position = _validate.as_position(position, f"{what} position" if what else "target position")
    if rotation is not None:
        rotation = _validate.as_rotation_matrix(rotation, f"{what} rotation" if what else "orientation")
    return position, rotation


def one_target(position, orientation=None, *, pose=None, rpy=None, rotvec=None,
               quat_order: str | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """(position (3,) [m], rotation (3, 3) or None) of one target, as contiguous float64 arrays
    (a view or a list is copied; a contiguous float64 array is used as it is, never written).

    position: (3,) [m], a (4, 4) pose, or a (position, orientation) pair; pose: a (4, 4) pose
    instead; at most one of orientation / rpy / rotvec (see the module's text)."""
    if type(position) is tuple and len(position) == 2 and orientation is None:
        position, orientation = position  # a (position, orientation) pair
    if pose is None and position is not None:
        arr = _validate.float_array(position, "target position (x, y, z) [m]")
        if arr.shape != (4, 4):
            return _checked(arr, _orientation(orientation, rpy, rotvec, quat_order), "")
        pose, position = arr, None  # a (4, 4) pose given as the position
    if pose is None:
        raise InvalidInputError("no target: give a position (3,) [m] or a (4, 4) pose")
    if position is not None:
        raise InvalidInputError("give the target as a position or as a (4, 4) pose, not both")
    if orientation is not None or rpy is not None or rotvec is not None:
        raise InvalidInputError("a (4, 4) pose carries its orientation; do not also give orientation, rpy or rotvec")
    arr = _validate.float_array(pose, "pose")
    if arr.shape != (4, 4) or arr[3].tolist() != _LAST_ROW:
        return _validate.as_pose(arr)  # the rule: a last row within 1e-9 of (0, 0, 0, 1), or the error
    return _checked(arr[:3, 3], arr[:3, :3], "pose")


def stacked_targets(positions, orientations=None, **kinds) -> tuple[np.ndarray, np.ndarray | None]:
    """Stacked targets -> (positions (m, 3) [m], rotations (m, 3, 3) or None), contiguous float64,
    under the one orientation rule (errors name the 0-based row); `kinds`: poses=, rpy=, rotvec=,
    quat_order= as _validate.as_targets; `orientations` may be a stacked scipy Rotation.

    Matrices exact to rounding are recognised in one compiled pass (numpy's einsum and det took
    ~2 us a row, more than a closed-form solve); any other goes through the rule."""
    if _is_rotation_object(orientations):
        orientations = orientations.as_matrix().reshape(-1, 3, 3)
    if (orientations is not None and all(kinds.get(k) is None for k in ("poses", "rpy", "rotvec"))
            and not (isinstance(positions, np.ndarray) and positions.ndim == 3)):
        pos = _validate.float_array(positions, "positions (m, 3) [m]")
        rot = _validate.float_array(orientations, "orientations")
        if (pos.ndim == 2 and pos.shape[1:] == (3,) and len(pos) >= 1 and rot.shape == (len(pos), 3, 3)):
            pos = np.ascontiguousarray(pos)
            rot = np.ascontiguousarray(rot)
            if np.abs(pos).max() <= _validate.MAX_POSITION and rotations_exact(rot, EXACT):  # NaN fails both
                if kinds.get("quat_order") is not None:
                    _validate.as_quat_order(kinds["quat_order"])
                return pos, rot
    return _validate.as_targets(positions, orientations, **kinds)
