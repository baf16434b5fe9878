"""The robot model: a frozen description of a serial chain, packed as arrays for the kernels.

Every robot, whatever it was built from (a D-H table, a URDF chain), is stored in one form:

    T(q) = base @ prod_i( pre[i] @ M_i(q_i) ) @ post @ tool

where ``M_i`` is a rotation about the local z axis by ``q_i`` (revolute) or a translation along it
(prismatic). Both D-H conventions reduce to this exactly (see ``from_dh``), so one compiled kernel
serves every arm.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np

from ..exceptions import RobotModelError
from .transforms import is_homogeneous, rot_x, rot_z, trans

REVOLUTE = 0
PRISMATIC = 1

MAX_LENGTH = 1e6
"""The largest length any robot model may hold [m]: the offset of every fixed transform (D-H a and d,
URDF and MJCF origins, base and tool), prismatic limits and mimic offsets. One rule for every
format (D-H, URDF, xacro, MJCF, SDF); beyond it forward kinematics loses all precision or overflows."""

MAX_ANGLE = 1e6
"""The largest revolute limit or angular offset any robot model may hold [rad] (the same figure)."""

MAX_MULTIPLIER = 1e6
"""The largest mimic multiplier |k| of a joint coupling."""
_JOINT_TYPE_CODES = {"revolute": REVOLUTE, "r": REVOLUTE, "prismatic": PRISMATIC, "p": PRISMATIC}
CONVENTIONS = ("standard", "modified")


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array)  # own copy
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Robot:
    """A serial robot arm (immutable).

    Attributes:
        name: short identifier, e.g. ``"puma560"``.
        joint_types: (m,) int8, 0 revolute, 1 prismatic: the chain's moving joints (m = n without
            mimic joints).
        pre: (m, 4, 4) fixed transform before each chain joint's motion [m].
        post: (4, 4) fixed transform after the last joint (the flange) [m].
        base: (4, 4) world -> robot base [m].
        tool: (4, 4) flange -> tool [m].
        lower, upper: (n,) joint limits [rad or m] of the n independent joints (the robot's DOF).
        continuous: (n,) bool, joints without limits (they wrap to [-pi, pi)).
        dh: (n, 4) the D-H rows (alpha, a, d, theta) [rad, m] when built from a table, else None.
        convention: "standard", "modified", or "chain" (built from a joint chain such as URDF).
        joint_names: (n,) names.
        named_poses: name -> (n,) joint vector.
        source: where the parameters come from.
        coupling: None, or a JointCoupling when some chain joints mimic others (URDF ``<mimic>``,
            MJCF ``<equality><joint>``): chain joint i then moves by
            ``multiplier[i] * q[source[i]] + offset[i]`` and is no DOF of its own.
    """

    name: str
    joint_types: np.ndarray
    pre: np.ndarray
    post: np.ndarray
    base: np.ndarray
    tool: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    continuous: np.ndarray
    dh: np.ndarray | None = None
    convention: str = "chain"
    joint_names: tuple[str, ...] = ()
    named_poses: Mapping[str, np.ndarray] = field(default_factory=dict)
    source: str = ""
    coupling: "JointCoupling | None" = None

    def __post_init__(self) -> None:
        m = len(self.joint_types)
        n = m if self.coupling is None else self.coupling.dof
        if self.coupling is not None and len(self.coupling.source) != m:
            raise RobotModelError(f"robot {self.name!r}: the joint coupling has {len(self.coupling.source)} rows for {m} chain joints")
        checks = {
            "pre": (self.pre, (m, 4, 4)),
            "post": (self.post, (4, 4)),
            "base": (self.base, (4, 4)),
            "tool": (self.tool, (4, 4)),
            "lower": (self.lower, (n,)),
            "upper": (self.upper, (n,)),
            "continuous": (self.continuous, (n,)),
        }
        for attr, (value, shape) in checks.items():
            value = np.asarray(value, dtype=bool if attr == "continuous" else float)
            if value.shape != shape:
                raise RobotModelError(f"robot {self.name!r}: {attr} has shape {value.shape}, expected {shape}")
            if attr != "continuous" and not np.all(np.isfinite(value)):
                raise RobotModelError(f"robot {self.name!r}: {attr} contains NaN or infinite values")
            object.__setattr__(self, attr, _frozen(value))
        if n == 0:
            raise RobotModelError(f"robot {self.name!r}: a robot needs at least one joint")
        types = np.asarray(self.joint_types, dtype=np.int8)
        if not np.all(np.isin(types, (REVOLUTE, PRISMATIC))):
            raise RobotModelError(f"robot {self.name!r}: joint types must be 0 (revolute) or 1 (prismatic)")
        object.__setattr__(self, "joint_types", _frozen(types))
        self._check_magnitudes(m)
        for i in range(n):
            if not self.lower[i] < self.upper[i]:
                raise RobotModelError(
                    f"robot {self.name!r}: joint {i + 1} limits are inverted or empty "
                    f"(lower {self.lower[i]:g} >= upper {self.upper[i]:g}); lower must be < upper"
                )
        for i in range(m):
            if not is_homogeneous(self.pre[i]):
                raise RobotModelError(f"robot {self.name!r}: pre[{i}] is not a rigid transform")
        for attr in ("post", "base", "tool"):
            if not is_homogeneous(getattr(self, attr)):
                raise RobotModelError(f"robot {self.name!r}: {attr} is not a rigid transform (4x4, rotation + translation)")
        if self.dh is not None:
            object.__setattr__(self, "dh", _frozen(np.asarray(self.dh, dtype=float)))
        names = tuple(self.joint_names) or tuple(f"q{i + 1}" for i in range(n))
        if len(names) != n:
            raise RobotModelError(f"robot {self.name!r}: {len(names)} joint names for {n} joints")
        object.__setattr__(self, "joint_names", names)
        poses = {}
        for pose_name, pose in dict(self.named_poses).items():
            pose = np.asarray(pose, dtype=float)
            if pose.shape != (n,):
                raise RobotModelError(f"robot {self.name!r}: named pose {pose_name!r} has {pose.size} values, expected {n}")
            poses[pose_name] = _frozen(pose)
        object.__setattr__(self, "named_poses", MappingProxyType(poses))

    def _check_magnitudes(self, m: int) -> None:
        """Every length within MAX_LENGTH [m] and every revolute limit within MAX_ANGLE [rad]."""
        frames = [(f"pre[{i}]", self.pre[i]) for i in range(m)] + [(a, getattr(self, a)) for a in ("post", "base", "tool")]
        for label, frame in frames:
            far = np.abs(frame[:3, 3])
            if np.any(far > MAX_LENGTH):
                raise RobotModelError(f"robot {self.name!r}: {label} has an offset of {frame[:3, 3][np.argmax(far)]:g} m; "
                                      f"lengths beyond {MAX_LENGTH:g} m are refused")
        types = self.joint_types if self.coupling is None else self.joint_types[self.coupling.independent]
        for i in range(len(self.lower)):
            prismatic = types[i] == PRISMATIC
            bound, unit = (MAX_LENGTH, "m") if prismatic else (MAX_ANGLE, "rad")
            for side, value in (("lower", self.lower[i]), ("upper", self.upper[i])):
                if abs(value) > bound:
                    name = self.joint_names[i] if len(self.joint_names) == len(self.lower) else f"{i + 1}"
                    raise RobotModelError(f"robot {self.name!r}: joint {name!r} {side} limit {value:g} {unit} is beyond "
                                          f"{bound:g} {unit} ({'prismatic' if prismatic else 'revolute'} limits are "
                                          f"bounded by {bound:g} {unit}); refusing it")
        if self.coupling is not None:
            c = self.coupling
            for i in range(m):
                bound = MAX_LENGTH if self.joint_types[i] == PRISMATIC else MAX_ANGLE
                if abs(c.multiplier[i]) > MAX_MULTIPLIER or abs(c.offset[i]) > bound:
                    raise RobotModelError(f"robot {self.name!r}: mimic joint {c.names[i] if c.names else i!r} has multiplier "
                                          f"{c.multiplier[i]:g} and offset {c.offset[i]:g}; beyond {MAX_MULTIPLIER:g} "
                                          f"and {bound:g} they are refused")

    def __reduce__(self):
        # pickled and deep-copied field by field: the named poses travel as a plain dict (a
        # mapping proxy does not pickle), and the copy is built (and checked) by the constructor
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        fields["named_poses"] = dict(fields["named_poses"])
        return _robot_from_fields, (fields,)

    @property
    def dof(self) -> int:
        """Number of independent joints (the length of a joint vector q)."""
        return len(self.lower)

    @property
    def dof_types(self) -> np.ndarray:
        """(n,) int8 type of each independent joint, 0 revolute, 1 prismatic (joint_types without
        mimic joints)."""
        if self.coupling is None:
            return self.joint_types
        return self.joint_types[self.coupling.independent]

    def chain_q(self, q) -> np.ndarray:
        """The chain's joint values (m,) [rad or m] for a joint vector q (n,) (or a batch (k, n) ->
        (k, m)): q itself without mimic joints."""
        q = np.asarray(q, dtype=float)
        if self.coupling is None:
            return q
        c = self.coupling
        return c.multiplier * q[..., c.source] + c.offset

    @property
    def limits(self) -> np.ndarray:
        """(n, 2) lower and upper joint limits [rad or m]."""
        return np.stack([self.lower, self.upper], axis=1)

    def with_tool(self, tool: np.ndarray) -> "Robot":
        """A copy of this robot with another flange -> tool transform (4, 4)."""
        return _replace(self, tool=np.asarray(tool, dtype=float))

    def with_base(self, base: np.ndarray) -> "Robot":
        """A copy of this robot with another world -> base transform (4, 4)."""
        return _replace(self, base=np.asarray(base, dtype=float))

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, dof={self.dof}, convention={self.convention!r})"


@dataclass(frozen=True, eq=False)
class JointCoupling:
    """Mimic couplings of a chain of m moving joints onto n independent ones (immutable).

    Attributes:
        source: (m,) int64, the independent joint (0 <= source < n) that drives chain joint i.
        multiplier: (m,) [-, or m/rad between joint kinds]: 1 for an independent joint.
        offset: (m,) [rad or m]: 0 for an independent joint.
        independent: (n,) int64, the chain index of each independent joint.
        names: (m,) the chain joints' names.
    """

    source: np.ndarray
    multiplier: np.ndarray
    offset: np.ndarray
    independent: np.ndarray
    names: tuple = ()

    def __post_init__(self) -> None:
        for attr, dtype in (("source", np.int64), ("multiplier", float), ("offset", float), ("independent", np.int64)):
            object.__setattr__(self, attr, _frozen(np.asarray(getattr(self, attr), dtype=dtype)))
        m, n = len(self.source), len(self.independent)
        if self.multiplier.shape != (m,) or self.offset.shape != (m,):
            raise RobotModelError("joint coupling: source, multiplier and offset need one value per chain joint")
        if not (np.all(np.isfinite(self.multiplier)) and np.all(np.isfinite(self.offset))):
            raise RobotModelError("joint coupling: multiplier and offset must be finite")
        if m and (self.source.min() < 0 or self.source.max() >= n):
            raise RobotModelError(f"joint coupling: a source index is outside 0..{n - 1}")

    @property
    def dof(self) -> int:
        return len(self.independent)


def _replace(robot: Robot, **changes) -> Robot:
    from dataclasses import replace

    return replace(robot, **changes)


MAX_DH_LENGTH = MAX_LENGTH
"""The largest D-H length a or d [m] beekin accepts (MAX_LENGTH, as everywhere)."""


def _float_array(value, name: str, what: str) -> np.ndarray:
    """np.asarray(value, float), or RobotModelError naming `what` (strings, ragged rows, ...)."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise RobotModelError(f"robot {name!r}: {what} must be numbers; got {str(value)[:80]}") from None


def from_dh(
    rows: Sequence[Sequence[float]] | np.ndarray,
    *,
    convention: str = "modified",
    joint_types: Sequence[str | int] | None = None,
    limits: Sequence[Sequence[float]] | np.ndarray | None = None,
    base: np.ndarray | None = None,
    tool: np.ndarray | None = None,
    name: str = "robot",
    joint_names: Sequence[str] = (),
    named_poses: Mapping[str, Sequence[float]] | None = None,
    source: str = "",
) -> Robot:
    """Build a Robot from a Denavit-Hartenberg table.

    Args:
        rows: (n, 4) D-H rows ``(alpha, a, d, theta)`` [rad, m, m, rad]. For ``"modified"`` (Craig)
            row i holds alpha_{i-1}, a_{i-1}, d_i, theta_i; for ``"standard"`` it holds alpha_i, a_i,
            d_i, theta_i. ``theta`` is the joint offset of a revolute joint (the angle is
            theta + q) and the fixed angle of a prismatic one; ``d`` is the fixed offset of a revolute
            joint and the offset added to q of a prismatic one. (n, 3) rows mean theta = 0.
        convention: "modified" (Craig, the paper's) or "standard".
        joint_types: n of "revolute"/"prismatic" (or "r"/"p", 0/1); default all revolute.
        limits: (n, 2) lower, upper [rad or m]; default [-pi, pi] for revolute joints. A prismatic
            joint needs limits.
        base, tool: (4, 4) transforms; default identity.
    """
    table = _float_array(rows, name, "D-H rows (an (n, 4) table of alpha, a, d, theta)")
    if table.ndim != 2 or table.shape[1] not in (3, 4) or table.shape[0] == 0:
        raise RobotModelError(f"robot {name!r}: D-H rows must be an (n, 4) table of alpha, a, d, theta; got shape {table.shape}")
    if not np.all(np.isfinite(table)):
        raise RobotModelError(f"robot {name!r}: D-H table contains NaN or infinite values")
    if np.any(np.abs(table[:, 1:3]) > MAX_DH_LENGTH):
        raise RobotModelError(f"robot {name!r}: a D-H length (a or d) beyond {MAX_DH_LENGTH:g} m is refused")
    if table.shape[1] == 3:
        table = np.hstack([table, np.zeros((len(table), 1))])
    if convention not in CONVENTIONS:
        raise RobotModelError(f"robot {name!r}: unknown D-H convention {convention!r}; use one of {', '.join(CONVENTIONS)}")
    n = len(table)
    types = np.zeros(n, dtype=np.int8)
    if joint_types is not None:
        if len(joint_types) != n:
            raise RobotModelError(f"robot {name!r}: {len(joint_types)} joint types for {n} D-H rows")
        for i, jt in enumerate(joint_types):
            code = jt if isinstance(jt, (int, np.integer)) else _JOINT_TYPE_CODES.get(str(jt).lower())
            if code not in (REVOLUTE, PRISMATIC):
                raise RobotModelError(f"robot {name!r}: joint {i + 1} type {jt!r} is not revolute or prismatic")
            types[i] = code
    if limits is None:
        if np.any(types == PRISMATIC):
            raise RobotModelError(f"robot {name!r}: prismatic joints need explicit limits [m]")
        lim = np.tile([-np.pi, np.pi], (n, 1))
    else:
        lim = _float_array(limits, name, "limits ((n, 2) lower, upper)")
        if lim.shape != (n, 2):
            raise RobotModelError(f"robot {name!r}: limits must be (n, 2) = ({n}, 2); got shape {lim.shape}")

    pre = np.empty((n, 4, 4))
    if convention == "modified":
        # A_i = RotX(alpha) TransX(a) RotZ(theta) TransZ(d), with q added to theta or d; RotZ and TransZ
        # commute, so the motion can always be the last factor.
        for i, (alpha, a, d, theta) in enumerate(table):
            if types[i] == REVOLUTE:
                pre[i] = rot_x(alpha) @ trans(x=a) @ trans(z=d) @ rot_z(theta)
            else:
                pre[i] = rot_x(alpha) @ trans(x=a) @ rot_z(theta) @ trans(z=d)
        post = np.eye(4)
    else:
        # A_i = RotZ(theta) TransZ(d) TransX(a) RotX(alpha): the motion is the first factor, and the
        # fixed rest F_i becomes the next joint's `pre` (the last one the flange `post`).
        pre[0] = np.eye(4)
        fixed = np.empty((n, 4, 4))
        for i, (alpha, a, d, theta) in enumerate(table):
            fixed[i] = rot_z(theta) @ trans(z=d) @ trans(x=a) @ rot_x(alpha)
        pre[1:] = fixed[:-1]
        post = fixed[-1]
    return Robot(
        name=name,
        joint_types=types,
        pre=pre,
        post=post,
        base=np.eye(4) if base is None else _float_array(base, name, "base (a 4x4 transform)"),
        tool=np.eye(4) if tool is None else _float_array(tool, name, "tool (a 4x4 transform)"),
        lower=lim[:, 0],
        upper=lim[:, 1],
        continuous=np.zeros(n, dtype=bool),
        dh=table,
        convention=convention,
        joint_names=tuple(joint_names),
        named_poses=dict(named_poses or {}),
        source=source,
    )


def _robot_from_fields(fields: dict) -> Robot:
    """The Robot of Robot.__reduce__'s fields."""
    return Robot(**fields)
