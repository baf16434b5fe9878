"""What a task asks of the robot: goals, each on one link, each with a weight.

    from beekin.goals import Pose, Axis, LookAt, Bounds, Joint
    ik = beekin.IK(tree, goals=[Pose("arm_left_7_link", T_left), Pose("arm_right_7_link", T_right),
                                LookAt("head_2_link", point, axis="x")], frozen={"torso_1_joint": 0.0})
    result = ik.solve(targets=[T_left2, None, point2])     # new targets, no rebuild

| goal | asks | its target (``targets=``) | its errors |
|---|---|---|---|
| ``Pose(link, T)`` | the link's frame at T (4, 4) | a pose (4, 4) or (position, rotation) | [m], [rad] |
| ``Position(link, p)`` | the link's origin at p (3,) [m] | p | [m] |
| ``Orientation(link, R)`` | its rotation R (3, 3) | R (or a scipy Rotation) | [rad] |
| ``Axis(link, p, direction, axis="z")`` | origin at p, its axis along direction, the rotation about it free | (p, direction) | [m], [rad] |
| ``Direction(link, direction, axis="z")`` | the axis along direction | direction | [rad] |
| ``LookAt(link, point, axis="z")`` | the axis pointing from the origin at the point | point | [rad] |
| ``Bounds(link, T, lower, upper)`` | the frame within per-axis bounds of T, in T's frame: position (x, y, z) [m], then rotation vector [rad] | a pose | how far outside: [m], [rad] |
| ``Joint(name, value)`` | a joint at a value [rad or m] | value | [rad] (revolute) or [m] (prismatic) |

``link=None`` is the tool frame of a single-chain robot. ``axis`` is "x", "y", "z", "-x", "-y", "-z"
or a (3,) vector in the link frame. A goal's ``weight`` (> 0) scales its share of the objective
where goals conflict; a solve succeeds when every goal is within the IK's tolerances (tol [m],
rot_tol [rad]; a Bounds goal: inside its bounds within them). ``name`` labels a goal in results and
in ``targets=`` (default ``"<kind> <link>"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from . import _validate, targets as _targets
from ._kernels import goals as codes
from .exceptions import InvalidInputError

_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0),
         "-x": (-1.0, 0.0, 0.0), "-y": (0.0, -1.0, 0.0), "-z": (0.0, 0.0, -1.0)}


def unit_vector(value, what: str) -> np.ndarray:
    """A direction: three finite numbers, not zero -> (3,) unit float64."""
    if isinstance(value, str):
        if value.lower() not in _AXES:
            raise InvalidInputError(f"{what} must be one of {', '.join(_AXES)} or 3 numbers; got {value!r}")
        return np.array(_AXES[value.lower()])
    arr = _validate.float_array(value, f"{what} (3 numbers)")
    if arr.shape != (3,):
        raise InvalidInputError(f"{what} must be 3 finite numbers; got {_validate._shown(value)}")
    x, y, z = arr.tolist()
    norm = math.sqrt(x * x + y * y + z * z)
    if not math.isfinite(norm):  # a NaN or an infinite component (or an overflow)
        raise InvalidInputError(f"{what} must be 3 finite numbers; got {_validate._shown(value)}")
    if not norm > 1e-12:
        raise InvalidInputError(f"{what} is {arr.tolist()}: a zero vector has no direction")
    return np.array((x / norm, y / norm, z / norm))


def _tool_axis(goal) -> np.ndarray:
    """The goal's tool axis (3,), unit, in the link frame: checked once, then kept on the goal."""
    axis = goal.__dict__.get("_axis_vector")
    if axis is None:
        axis = unit_vector(goal.axis, f"{goal.name} axis")
        object.__setattr__(goal, "_axis_vector", axis)
    return axis


def _weight(value) -> float:
    return _validate.as_weight(value, "goal weight", positive=True)


def _pose(value, what: str) -> tuple[np.ndarray, np.ndarray]:
    position, rotation = _targets.one_target(value)
    if rotation is None:
        raise InvalidInputError(f"{what} must be a (4, 4) pose or a (position, rotation) pair; got a position only")
    return position, rotation


@dataclass(frozen=True)
class Goal:
    """What every goal has: the link it reads (None: a single-chain robot's tool frame), a weight and
    a name. Subclasses give kind (the kernel's code) and data (24,) of a target."""

    link: str | None
    weight: float = field(default=1.0, kw_only=True)
    name: str | None = field(default=None, kw_only=True)
    kind = -1

    def __post_init__(self) -> None:
        if self.link is not None and not isinstance(self.link, str):
            raise InvalidInputError(f"{type(self).__name__}: link must be a link name or None; got {self.link!r}")
        object.__setattr__(self, "weight", _weight(self.weight))
        if self.name is None:
            object.__setattr__(self, "name", f"{type(self).__name__} {self.link or 'tool'}")
        elif not isinstance(self.name, str):
            raise InvalidInputError(f"goal name must be a string; got {self.name!r}")
        self.data(self.target)  # the target checked now

    @property
    def target(self):
        """The goal's target, in the form ``targets=`` takes for it."""
        raise NotImplementedError

    def data(self, target) -> np.ndarray:
        """The kernel's (24,) row of this goal aimed at `target`."""
        raise NotImplementedError


@dataclass(frozen=True)
class Pose(Goal):
    """The link's frame at T: a (4, 4) pose, or a (position, rotation) pair."""

    T: object = None
    kind = codes.POSE

    @property
    def target(self):
        return self.T

    def data(self, target) -> np.ndarray:
        out = np.zeros(codes.DATA)
        out[0:3], rotation = _pose(target, f"{self.name} target")
        out[3:12] = rotation.ravel()
        return out


@dataclass(frozen=True)
class Position(Goal):
    """The link's origin at p (3,) [m]."""

    p: object = None
    kind = codes.POSITION

    @property
    def target(self):
        return self.p

    def data(self, target) -> np.ndarray:
        out = np.zeros(codes.DATA)
        out[0:3] = _validate.as_position(target, f"{self.name} target")
        return out


@dataclass(frozen=True)
class Orientation(Goal):
    """The link's rotation R: a (3, 3) matrix or a scipy Rotation; its position free."""

    R: object = None
    kind = codes.ORIENTATION

    @property
    def target(self):
        return self.R

    def data(self, target) -> np.ndarray:
        out = np.zeros(codes.DATA)
        out[3:12] = _validate.as_orientation(target, what=f"{self.name} target").ravel()
        return out


@dataclass(frozen=True)
class Axis(Goal):
    """The link's origin at p (3,) [m] and its `axis` along `direction` (3,); the rotation about
    the axis is free (a drill, a torch, a suction cup). Target: (p, direction)."""

    p: object = None
    direction: object = None
    axis: object = "z"
    kind = codes.AXIS

    @property
    def target(self):
        return (self.p, self.direction)

    def data(self, target) -> np.ndarray:
        if not isinstance(target, (tuple, list)) or len(target) != 2:
            raise InvalidInputError(f"{self.name} target must be a (position, direction) pair")
        out = np.zeros(codes.DATA)
        out[0:3] = _validate.as_position(target[0], f"{self.name} position")
        out[12:15] = _tool_axis(self)
        out[15:18] = unit_vector(target[1], f"{self.name} direction")
        return out


@dataclass(frozen=True)
class Direction(Goal):
    """The link's `axis` along `direction` (3,); its position and the rotation about the axis free."""

    direction: object = None
    axis: object = "z"
    kind = codes.DIRECTION

    @property
    def target(self):
        return self.direction

    def data(self, target) -> np.ndarray:
        out = np.zeros(codes.DATA)
        out[12:15] = _tool_axis(self)
        out[15:18] = unit_vector(target, f"{self.name} direction")
        return out


@dataclass(frozen=True)
class LookAt(Goal):
    """The link's `axis` pointing from its origin at `point` (3,) [m] (a camera, a sensor)."""

    point: object = None
    axis: object = "z"
    kind = codes.LOOK_AT

    @property
    def target(self):
        return self.point

    def data(self, target) -> np.ndarray:
        out = np.zeros(codes.DATA)
        out[12:15] = _tool_axis(self)
        out[15:18] = _validate.as_position(target, f"{self.name} point")
        return out


@dataclass(frozen=True)
class Bounds(Goal):
    """The link's frame within bounds of T, in T's own frame: lower, upper (6,) of the position
    error (x, y, z) [m] and the rotation vector (rx, ry, rz) [rad] (TRAC-IK's twist bounds;
    -inf / inf leave an axis free, 0 / 0 pin it). T: a (4, 4) pose or (position, rotation)."""

    T: object = None
    lower: object = None
    upper: object = None
    kind = codes.BOUNDS

    def __post_init__(self) -> None:
        lower = self._bound(self.lower, "lower")
        upper = self._bound(self.upper, "upper")
        bad = np.flatnonzero(lower > upper)
        if bad.size:
            i = int(bad[0])
            raise InvalidInputError(f"Bounds {self.link}: lower bound {lower[i]:g} > upper bound {upper[i]:g} "
                                    f"on axis {i} ({_BOUND_AXES[i]}); lower must be <= upper")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        super().__post_init__()

    def _bound(self, value, which: str) -> np.ndarray:
        if value is None:
            raise InvalidInputError(f"Bounds {self.link}: give {which}= (6 numbers: x, y, z [m], rx, ry, rz [rad])")
        arr = _validate.float_array(value, f"Bounds {which} (6 numbers)")
        if arr.shape != (6,) or np.isnan(arr).any():
            raise InvalidInputError(f"Bounds {self.link}: {which} must be 6 numbers (x, y, z [m], rx, ry, rz "
                                    f"[rad]); got {_validate._shown(value)}")
        arr = np.clip(arr, -1e6, 1e6)  # an infinite bound: an axis left free
        arr.setflags(write=False)
        return arr

    @property
    def target(self):
        return self.T

    def data(self, target) -> np.ndarray:
        out = np.zeros(codes.DATA)
        out[0:3], rotation = _pose(target, f"{self.name} target")
        out[3:12] = rotation.ravel()
        out[12:18] = self.lower
        out[18:24] = self.upper
        return out


_BOUND_AXES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class Joint(Goal):
    """A joint (by name, as in the robot's joint_names) at `value` [rad or m]."""

    value: object = None
    kind = codes.JOINT

    def __post_init__(self) -> None:
        if not isinstance(self.link, str):
            raise InvalidInputError(f"Joint goal: the joint's name must be a string; got {self.link!r}")
        super().__post_init__()

    @property
    def target(self):
        return self.value

    def data(self, target) -> np.ndarray:
        out = np.zeros(codes.DATA)
        out[0] = _validate.as_number(target, f"{self.name} value")
        return out


GOAL_TYPES = {cls.__name__: cls for cls in (Pose, Position, Orientation, Axis, Direction, LookAt, Bounds, Joint)}


class GoalReport(NamedTuple):
    """How one goal ended: its name, kind ("Pose", ...), link, position_error [m] and angle_error
    [rad] (None where the goal has no such part; Bounds: how far outside; Joint: |q - value| in
    angle_error for a revolute joint [rad], in position_error for a prismatic one [m]), and success
    (within the tolerances)."""

    name: str
    kind: str
    link: str | None
    position_error: float | None
    angle_error: float | None
    success: bool
