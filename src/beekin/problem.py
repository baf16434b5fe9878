"""IKProblem: a robot, a target and the tolerances, and the named record the kernels read."""

from __future__ import annotations

import copy
import functools
import math
import weakref
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ._kernels.objective import cost as _cost, pose_errors as _pose_errors
from ._kernels.collision import min_clearance as _min_clearance, min_clearances_into as _min_clearances_into
from ._kernels.record import ProblemRecord, Secondary
from ._kernels.rotation import rotation_defect
from . import _validate
from .exceptions import InvalidInputError
from .kinematics.fk import PackedChain, as_joint_vector, pack_chain, tip_point
from .robot.library import load_robot
from .robot.model import Robot
from .scene import Scene, as_scene, collision_record


def as_vector3(value, name: str) -> np.ndarray:
    """Validate a 3-vector [m] under _validate's one rule (three finite numbers, each within
    _validate.MAX_POSITION) -> (3,) float64."""
    return _validate.as_position(value, name)


class RobotData(NamedTuple):
    """A robot's arrays in kernel form, derived once per Robot and kept beside it (never inside
    the frozen Robot): chain (PackedChain), lower, upper, middle (n,) of the limits [rad or m],
    tool_origin (3,) [m] (the tool frame's origin in the last joint frame), continuous (n,) bool."""

    chain: PackedChain
    lower: np.ndarray
    upper: np.ndarray
    middle: np.ndarray
    tool_origin: np.ndarray
    continuous: np.ndarray


_ROBOT_DATA: "weakref.WeakKeyDictionary[Robot, RobotData]" = weakref.WeakKeyDictionary()


def robot_data(robot: Robot) -> RobotData:
    """The RobotData of `robot` (built on first use, then shared by every problem of that robot)."""
    data = _ROBOT_DATA.get(robot)
    if data is None:
        chain = pack_chain(robot)
        lower = np.ascontiguousarray(robot.lower, dtype=np.float64)
        upper = np.ascontiguousarray(robot.upper, dtype=np.float64)
        data = RobotData(chain, lower, upper, 0.5 * (lower + upper), tip_point(chain, None),
                         np.ascontiguousarray(robot.continuous, dtype=np.bool_))
        _ROBOT_DATA[robot] = data
    return data


_GEOMETRY: "weakref.WeakKeyDictionary[Robot, object]" = weakref.WeakKeyDictionary()


def robot_geometry(robot: Robot):
    """The collision shapes of a robot loaded from a URDF or an MJCF model (read once per Robot),
    or an error."""
    geometry = _GEOMETRY.get(robot)
    if geometry is None:
        from .robot import dh_file, mjcf
        from .robot.collision import collision_from_dh_file, collision_from_mjcf, collision_from_urdf

        if robot in mjcf.CHAIN_SOURCES:
            geometry = collision_from_mjcf(robot)
        elif robot in dh_file.COLLISION_TABLES:
            geometry = collision_from_dh_file(robot)
        else:
            geometry = collision_from_urdf(robot)
        if len(geometry.link) == 0:
            raise InvalidInputError(f"robot {robot.name!r} has no collision shapes (<collision> elements)")
        _GEOMETRY[robot] = geometry
    return geometry


_IDENTITY = np.eye(3)


def _refuse_coupled_collision(robot: Robot) -> None:
    if robot.coupling is not None:
        raise InvalidInputError(f"robot {robot.name!r} has mimic joints: collision checking (a scene or "
                                f"self-collision) is not supported for robots with mimic joints")


@dataclass(frozen=True, eq=False)
class IKProblem:
    """One IK target for one robot.

    Attributes:
        robot: the Robot.
        position: (3,) target position of the tool point in the world frame [m].
        tool_point: (3,) the point on the tool to bring there, in the tool frame [m]
            (the paper's (xs, ys, zs); default the tool origin).
        orientation: (3, 3) target rotation of the tool frame, or None for position only.
        orientation_weight: metres of position error one radian of orientation error is worth in the
            objective (full-pose problems only).
        tol: position tolerance [m] for success; rot_tol: orientation tolerance [rad].
        q_ref: (n,) preferred posture [rad or m] (default the middle of the limits);
        posture_weight: [m/rad] weight of the RMS distance to q_ref in the objective (0 = off);
        limit_margin_weight: [m] weight of the joint-limit margin penalty (0 = off). Success is
            decided by the errors alone; the secondary terms only choose among solutions.
        geometry: the robot's collision shapes (a beekin.robot.collision.RobotGeometry) or None;
        scene: a beekin.Scene of obstacles or None; self_collision: check the robot against itself.
            With a scene or self_collision, success also needs every checked pair min_clearance >=
            the scene's margin [m] apart (see collision_free).
        record: the ProblemRecord the kernels read (derived from the fields above on creation).
    """

    robot: Robot
    position: np.ndarray
    tool_point: np.ndarray = field(default_factory=lambda: np.zeros(3))
    orientation: np.ndarray | None = None
    orientation_weight: float = 0.1
    tol: float = 1e-6
    rot_tol: float = 1e-6
    q_ref: np.ndarray | None = None
    posture_weight: float = 0.0
    limit_margin_weight: float = 0.0
    geometry: object = None
    scene: Scene | None = None
    self_collision: bool = False
    record: ProblemRecord = field(init=False, repr=False, compare=False)
    pair_names: list = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self) -> None:
        # Derived once, on creation (dataclasses.replace builds a new problem and a new record).
        object.__setattr__(self, "record", self._build_record())

    def aimed_at(self, position: np.ndarray, rotation: np.ndarray | None) -> "IKProblem":
        """This problem with another target: position (3,) [m] and rotation (3, 3) (None when this
        problem is position only), both validated float64 arrays. Robot, tool point, goals,
        tolerances and collision checks carry over, the record's other fields shared (its
        collision geometry is not rebuilt)."""
        position = np.array(position, dtype=np.float64)  # its own copy: the problem may outlive the caller's array
        if (rotation is None) != (self.orientation is None):
            raise InvalidInputError("aimed_at keeps the kind of target: a rotation exactly when the problem has one")
        if rotation is not None:
            rotation = np.array(rotation, dtype=np.float64)
        aimed = copy.copy(self)  # (its target-free kernel_problem, when derived, is shared)
        object.__setattr__(aimed, "position", position)
        object.__setattr__(aimed, "orientation", rotation)
        object.__setattr__(aimed, "record", self.record._replace(
            position=position, rotation=_IDENTITY if rotation is None else rotation))
        return aimed

    @classmethod
    def create(cls, robot, position, *, tool=None, orientation=None, tol=1e-6, rot_tol=1e-6,
               orientation_weight: float = 0.1, q_ref=None, posture_weight: float = 0.0,
               limit_margin_weight: float = 0.0, geometry=None, scene=None,
               self_collision: bool = False) -> "IKProblem":
        """Validate the inputs and build the problem; `robot` is a Robot, a built-in name or a file.
        geometry: a RobotGeometry (default: the URDF's <collision> shapes when a scene or
        self_collision asks for geometry); scene: a Scene or a scene file path."""
        robot = load_robot(robot)
        scene = as_scene(scene)
        if not isinstance(self_collision, (bool, np.bool_)):
            raise InvalidInputError(f"self_collision must be True or False; got {self_collision!r}")
        if scene is not None or self_collision:
            _refuse_coupled_collision(robot)
        if (scene is not None or self_collision) and geometry is None:
            geometry = robot_geometry(robot)
        position = as_vector3(position, "target position")
        tool_point = np.zeros(3) if tool is None else as_vector3(tool, "tool point")
        if orientation is not None:
            orientation = np.ascontiguousarray(orientation, dtype=np.float64)
            if orientation.shape != (3, 3):
                raise InvalidInputError("orientation must be a finite 3x3 rotation matrix")
            defect, det = rotation_defect(orientation)
            if not math.isfinite(defect):
                raise InvalidInputError("orientation must be a finite 3x3 rotation matrix")
            if defect > 1e-6 or det < 0:
                raise InvalidInputError("orientation is not a rotation matrix (R R^T != I or det R != +1)")
        if q_ref is not None:
            q_ref = as_joint_vector(robot, q_ref, name="q_ref")
        number = _validate.as_tolerance
        return cls(robot, position, tool_point, orientation, number(orientation_weight, "orientation_weight"),
                   number(tol, "tol"), number(rot_tol, "rot_tol"), q_ref, number(posture_weight, "posture_weight"),
                   number(limit_margin_weight, "limit_margin_weight"), geometry, scene, bool(self_collision))

    def _build_record(self) -> ProblemRecord:
        data = robot_data(self.robot)
        tool_point = np.ascontiguousarray(self.tool_point, dtype=np.float64)
        zero_tool = not (tool_point[0] or tool_point[1] or tool_point[2])
        secondary = None
        if self.posture_weight != 0.0 or self.limit_margin_weight != 0.0:
            secondary = Secondary(float(self.posture_weight), float(self.limit_margin_weight))
        return ProblemRecord(
            data.chain.pre, data.chain.tip, data.chain.joint_types, tool_point,
            data.tool_origin if zero_tool else tip_point(data.chain, tool_point),
            np.ascontiguousarray(self.position, dtype=np.float64),
            _IDENTITY if self.orientation is None else np.ascontiguousarray(self.orientation, dtype=np.float64),
            0.0 if self.orientation is None else float(self.orientation_weight),
            data.middle if self.q_ref is None else np.ascontiguousarray(self.q_ref, dtype=np.float64),
            data.lower, data.upper, data.continuous, secondary, self._collision(data), data.chain.coupling,
        )

    def _collision(self, data):
        if self.scene is None and not self.self_collision:
            return None
        _refuse_coupled_collision(self.robot)
        col, names = collision_record(self.robot, self.geometry, self.scene, self.self_collision,
                                      data.chain.pre, data.chain.joint_types)
        object.__setattr__(self, "pair_names", names)
        return col

    @functools.cached_property
    def kernel_problem(self) -> tuple:
        """The target-free part of `record` as the compiled entry calls take it
        (_kernels/entry.py): every field but position and rotation, in the record's order, as a
        plain tuple, its Secondary (when given) as a plain (2,) tuple. Built once per problem."""
        record = self.record
        secondary = None if record.secondary is None else tuple(record.secondary)
        return (record.pre, record.tip, record.joint_types, record.point_tool, record.point_last,
                record.orientation_weight, record.centre, record.lower, record.upper, record.continuous, secondary,
                record.collision, record.coupling)

    @property
    def checks_collisions(self) -> bool:
        """True when a scene or self-collision checking is on."""
        return self.record.collision is not None

    def clearance(self, q) -> tuple[float, tuple | None]:
        """(min_clearance [m], (name, name) of the closest pair) at q (n,): the smallest signed
        distance over every checked pair (negative: penetration depth); (inf, None) with no pair."""
        col = self.record.collision
        if col is None:
            return math.inf, None
        if not (type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (self.robot.dof,)
                and q.flags.c_contiguous):  # (a settled answer needs no checks)
            q = as_joint_vector(self.robot, q)
        d, i = _min_clearance(q, col, self.record.pre, self.record.joint_types)  # (the minimum and its pair, one call)
        if i < 0:
            return math.inf, None
        return float(d), tuple(self.pair_names[i])

    def min_clearances(self, qs) -> np.ndarray:
        """The smallest signed distance [m] over every checked pair at each row of qs (m, n) (one
        compiled loop): (m,), inf where nothing is checked (no collision checks, or no pair)."""
        qs = np.ascontiguousarray(qs, dtype=np.float64).reshape(-1, self.robot.dof)
        out = np.full(len(qs), math.inf)
        col = self.record.collision
        if col is not None and len(qs):
            _min_clearances_into(qs, col, self.record.pre, self.record.joint_types, out)
        return out

    @property
    def lower(self) -> np.ndarray:
        return self.record.lower

    @property
    def upper(self) -> np.ndarray:
        return self.record.upper

    @property
    def full_pose(self) -> bool:
        """True when an orientation is asked."""
        return self.orientation is not None

    def cost(self, q) -> float:
        """The objective at joint vector q (n,)."""
        return float(_cost(as_joint_vector(self.robot, q), self.record))

    def errors(self, q) -> tuple[float, float | None]:
        """(position error [m], orientation error [rad] or None) recomputed by FK at q (n,)."""
        pos_err, rot_err = _pose_errors(as_joint_vector(self.robot, q), self.record)
        return float(pos_err), (None if self.orientation is None else float(rot_err))

    def is_success(self, position_error: float, orientation_error: float | None) -> bool:
        ok = position_error <= self.tol
        if orientation_error is not None:
            ok = ok and orientation_error <= self.rot_tol
        return bool(ok)

