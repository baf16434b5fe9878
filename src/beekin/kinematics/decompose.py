"""Which closed-form family a 6-joint arm belongs to, found from the robot itself.

Any chain (a D-H table, a URDF or an MJCF file) is read at the zero configuration: each joint's
world axis and a point on it (the packed chain's frames), then lines are tested for meeting and
for being parallel. The families solved in closed form by subproblem decomposition (Elias & Wen,
"IK-Geo"; beekin._kernels.analytic):

- "spherical wrist, axes 2 and 3 parallel": axes 4, 5, 6 meet in one point (PUMA 560, KUKA KR,
  ABB IRB, Fanuc);
- "spherical wrist, axes 1 and 2 intersecting" (Stanford-like arms with a revolute third joint);
- "axes 2, 3, 4 parallel, axes 5 and 6 intersecting" (the UR family);
- "spherical wrist, axes 1, 2, 3 general": any spherical-wrist arm (subproblem 5 for the first
  three joints; beekin._kernels.analytic_geo);
- "axes 2, 3, 4 parallel, axes 5 and 6 not intersecting": a UR-like arm with an offset wrist
  (subproblem 6 for joints 1 and 5);
- "axes 5 and 6 intersecting", nothing else: a 1-D search over joint 4 with subproblem 5 for joints
  1-3 at each step (slower, and a tangential root on a workspace boundary can be missed);
- "axes 2 and 3 parallel", nothing else (the UFactory xArm 6, arms whose wrist axes do not meet): a
  1-D search over joint 4 with subproblem 6 for joints 1 and 5 at each step (as slow, as above).

A chain that fits none read from the base is read from the tool back (the inverse pose, the joints
in reverse order): an arm whose first three axes meet (a spherical shoulder) is solved as a
spherical wrist. A robot that fits neither way gets a RobotModelError that says what its geometry lacks.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, replace

import numpy as np

from .._kernels.families import (FAMILY_SPHERICAL, FAMILY_SPHERICAL_TWO_INTERSECTING, FAMILY_SPHERICAL_TWO_PARALLEL,
                                 FAMILY_THREE_PARALLEL, FAMILY_THREE_PARALLEL_TWO_INTERSECTING,
                                 FAMILY_TWO_INTERSECTING_SEARCH, FAMILY_TWO_PARALLEL_SEARCH)
from ..exceptions import RobotModelError
from ..robot.model import REVOLUTE, Robot
from .._kernels import fk as fk_kernels
from .fk import pack_chain

ANGLE_TOL = 1e-6  # [rad] axes closer to parallel than this are parallel
LENGTH_TOL = 1e-6  # [m, relative to the arm's size] lines closer than this meet

FAMILY_NAMES = {
    FAMILY_SPHERICAL_TWO_PARALLEL: "spherical wrist, axes 2 and 3 parallel",
    FAMILY_SPHERICAL_TWO_INTERSECTING: "spherical wrist, axes 1 and 2 intersecting",
    FAMILY_THREE_PARALLEL_TWO_INTERSECTING: "axes 2, 3, 4 parallel, axes 5 and 6 intersecting",
    FAMILY_SPHERICAL: "spherical wrist, axes 1, 2, 3 general (subproblem 5)",
    FAMILY_THREE_PARALLEL: "axes 2, 3, 4 parallel, axes 5 and 6 not intersecting (subproblem 6)",
    FAMILY_TWO_INTERSECTING_SEARCH: "axes 5 and 6 intersecting, axes 1-4 general (1-D search over joint 4)",
    FAMILY_TWO_PARALLEL_SEARCH: "axes 2 and 3 parallel, the others general (1-D search over joint 4)",
}


@dataclass(frozen=True, eq=False)
class Decomposition:
    """A 6R arm in product-of-exponentials form at q = 0, ready for the closed-form kernel.

    family: a beekin._kernels.analytic.FAMILY_* code; name: its description.
    H: (6, 3) unit joint axes in the world frame [-]; P: (7, 3) [m] base -> point on axis 1, then
    axis i -> axis i+1, then axis 6 -> tool origin, points chosen where axes meet; signs: (6,) +-1,
    each axis relative to its parallel group's shared direction; rt0: (3, 3) tool rotation at q = 0.

    reversed: True when the family was found in the chain read backwards (tool to base: joint 6
    first, the tool pose T inverted, the same angles); then H, P, rt0 describe that reversed chain
    and pre (6, 4, 4), tip (4, 4) [m] are its packed form for the kernel's FK check (None otherwise).
    """

    family: int
    name: str
    H: np.ndarray
    P: np.ndarray
    signs: np.ndarray
    rt0: np.ndarray
    reversed: bool = False
    pre: np.ndarray | None = None
    tip: np.ndarray | None = None


def joint_frames(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """World frames (n, 4, 4) [m] of every joint at q = 0 (z along the joint axis, origin on it)
    and the tool pose (4, 4) there, from the packed chain."""
    chain = pack_chain(robot)
    n = robot.dof
    frames = np.empty((n, 4, 4))
    T = np.eye(4)
    for i in range(n):
        T = T @ chain.pre[i]
        frames[i] = T
    return frames, T @ chain.tip


def joint_lines(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Axes (n, 3) [-] and points (n, 3) [m] of every joint in the world frame at q = 0, and the
    tool pose (4, 4) there, from the packed chain."""
    frames, tool = joint_frames(robot)
    return frames[:, :3, 2].copy(), frames[:, :3, 3].copy(), tool


def invert_pose(T: np.ndarray) -> np.ndarray:
    """The inverse (4, 4) of a homogeneous transform T (4, 4) [m]."""
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


_FLIP_Z = np.diag([1.0, -1.0, -1.0, 1.0])  # a half turn about x: the reversed joint turns about -z


def reversed_chain(frames: np.ndarray, tool: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The chain read backwards: since T(q)^-1 = T0^-1 rot(-h_n, q_n) ... rot(-h_1, q_1), its joint j
    is joint n-1-j of the original with the axis reversed (same angle), in the frame of the original
    tool at q = 0. Returns its joint frames (n, 4, 4), packed pre (n, 4, 4) and tip (4, 4) [m]."""
    inv = invert_pose(tool)
    g = np.array([inv @ f @ _FLIP_Z for f in frames[::-1]])
    pre, tip = packed_from_frames(g, inv)
    return g, pre, tip


def _cross_norm(a, b):
    """(a x b, |a x b|) for 3-vectors, in plain floats (numpy's cross costs ~10 us a call, and a
    redundant arm's sweep classifies a chain per sample)."""
    c = np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
    return c, math.sqrt(float(c @ c))


def _parallel(a: np.ndarray, b: np.ndarray, sine_tol: float = ANGLE_TOL) -> bool:
    return _cross_norm(a, b)[1] < sine_tol


def _line_distance(pa, ha, pb) -> float:
    """The distance [m] of the point pb from the line through pa along the unit vector ha."""
    d = pb - pa
    return float(np.linalg.norm(d - (d @ ha) * ha))


def _meet(pa, ha, pb, hb, length_limit: float, sine_tol: float = ANGLE_TOL):
    """The point where lines (pa, ha) and (pb, hb) meet (closer than length_limit [m]), or None
    (lines closer to parallel than sine_tol never do here)."""
    c, s = _cross_norm(ha, hb)
    if s < sine_tol:
        return None
    d = pb - pa
    if abs(float(d @ c)) / s > length_limit:
        return None
    # closest points: pa + ta ha, pb + tb hb:  [[aa, -ab], [ab, -bb]] (ta, tb) = (d.ha, d.hb)
    aa, ab, bb = float(ha @ ha), float(ha @ hb), float(hb @ hb)
    da, db = float(d @ ha), float(d @ hb)
    det = ab * ab - aa * bb
    ta = (-bb * da + ab * db) / det
    tb = (-ab * da + aa * db) / det
    return 0.5 * (pa + ta * ha + pb + tb * hb)


def _aligned(h: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, float]:
    sign = 1.0 if float(h @ ref) >= 0 else -1.0
    return sign * ref, sign


_CACHE: "weakref.WeakKeyDictionary[Robot, Decomposition | str]" = weakref.WeakKeyDictionary()


def decompose(robot: Robot) -> Decomposition:
    """The closed-form family of `robot` and its geometry; RobotModelError naming what is missing
    when it has none (solvable arms: six revolute joints with one of the FAMILY_NAMES structures)."""
    found = _CACHE.get(robot)
    if found is None:
        try:
            found = _decompose(robot)
        except RobotModelError as exc:
            found = str(exc)
        _CACHE[robot] = found
    if isinstance(found, str):
        raise RobotModelError(found)
    return found


def _decompose(robot: Robot) -> Decomposition:
    if robot.coupling is not None:
        raise RobotModelError(f"robot {robot.name!r} has mimic joints: the closed form covers 6 independent revolute "
                              "joints without couplings; use solver 'hybrid'")
    if robot.dof != 6:
        raise RobotModelError(
            f"robot {robot.name!r} has {robot.dof} joints: the closed form needs exactly 6 (a redundant arm has a "
            "continuous family of solutions; use solve_all with free_joint= to sweep one joint, or solver 'hybrid')")
    if np.any(np.asarray(robot.joint_types) != REVOLUTE):
        raise RobotModelError(f"robot {robot.name!r} has a prismatic joint: the closed form covers 6 revolute joints")
    frames, tool = joint_frames(robot)
    return decompose_frames(robot.name, frames, tool)


def decompose_frames(name: str, frames: np.ndarray, tool: np.ndarray) -> Decomposition:
    """The closed-form family of the 6R chain whose joint frames at q = 0 are frames (6, 4, 4) and
    whose tool pose there is tool (4, 4) [m] (the joint axes are the frames' z axes), read from the
    base, else from the tool back; RobotModelError naming what is missing when neither fits."""
    g = None
    for classify in (_classify, _classify_search):
        try:
            return classify(name, frames[:, :3, 2], frames[:, :3, 3], tool)
        except RobotModelError as exc:
            if classify is _classify:
                forward = exc
        if g is None:
            g, pre, tip = reversed_chain(frames, tool)
        try:
            d = classify(name, g[:, :3, 2], g[:, :3, 3], invert_pose(tool))
        except RobotModelError:
            continue
        return replace(d, name=f"{d.name}, read from the tool back", reversed=True, pre=np.ascontiguousarray(pre),
                       tip=np.ascontiguousarray(tip))
    raise forward


def packed_from_frames(frames: np.ndarray, tool: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The packed chain pre (n, 4, 4), tip (4, 4) [m] whose joint frames at q = 0 are frames (n, 4, 4)
    and whose tool pose there is tool (4, 4): the same forward kinematics (product of exponentials)."""
    R = frames[:, :3, :3]
    inv = np.zeros_like(frames)
    inv[:, :3, :3] = R.transpose(0, 2, 1)
    inv[:, :3, 3] = -np.einsum("nji,nj->ni", R, frames[:, :3, 3])
    inv[:, 3, 3] = 1.0
    pre = np.concatenate([frames[:1], inv[:-1] @ frames[1:]])
    return np.ascontiguousarray(pre), np.ascontiguousarray(inv[-1] @ tool)


def _classify_search(name: str, H: np.ndarray, O: np.ndarray, tool: np.ndarray) -> Decomposition:
    """FAMILY_TWO_INTERSECTING_SEARCH when axes 5 and 6 meet (and axes 4, 5 are not parallel), else
    FAMILY_TWO_PARALLEL_SEARCH when axes 2 and 3 are parallel, distinct lines, and axes 1 and 4 are
    not parallel to them (the subproblems' own degenerate cases)."""
    H = H / np.linalg.norm(H, axis=1, keepdims=True)
    scale = max(1.0, float(np.abs(np.vstack([O, tool[:3, 3][None]])).max()))
    limit = LENGTH_TOL * scale
    c56 = _meet(O[4], H[4], O[5], H[5], limit)
    signs = np.ones(6)
    P = np.zeros((7, 3))
    if c56 is not None and not _parallel(H[3], H[4]):
        P[0], P[1], P[2], P[3], P[4], P[6] = O[0], O[1] - O[0], O[2] - O[1], O[3] - O[2], c56 - O[3], tool[:3, 3] - c56
        family = FAMILY_TWO_INTERSECTING_SEARCH
    elif (_parallel(H[1], H[2]) and not _parallel(H[0], H[1]) and not _parallel(H[3], H[1])
          and _line_distance(O[1], H[1], O[2]) > limit):
        H = H.copy()
        H[2], signs[2] = _aligned(H[2], H[1])
        P[:6] = np.diff(np.vstack([np.zeros(3), O]), axis=0)
        P[6] = tool[:3, 3] - O[5]
        family = FAMILY_TWO_PARALLEL_SEARCH
    else:
        raise RobotModelError(f"robot {name!r}: axes 5 and 6 do not meet, nor are axes 2 and 3 parallel")
    return Decomposition(family, FAMILY_NAMES[family], np.ascontiguousarray(H), np.ascontiguousarray(P), signs,
                         np.ascontiguousarray(tool[:3, :3]))


def _classify(name: str, H: np.ndarray, O: np.ndarray, tool: np.ndarray, near: tuple | None = None) -> Decomposition:
    """The family of the 6R chain with axes H (6, 3), points O (6, 3) [m] and tool pose at q = 0
    tool (4, 4), or RobotModelError naming what it lacks. near: None (exact, to ANGLE_TOL and
    LENGTH_TOL), or (sine_tol [-], length_limit [m]): axes whose directions' cross product is
    shorter than sine_tol count as parallel, lines closer than length_limit as meeting, and the
    geometry returned is that of the nominal chain made exactly so (see near_decompose)."""
    H = H / np.linalg.norm(H, axis=1, keepdims=True)
    if near is None:
        scale = max(1.0, float(np.abs(np.vstack([O, tool[:3, 3][None]])).max()))
        sine_tol, limit = ANGLE_TOL, LENGTH_TOL * scale
    else:
        sine_tol, limit = near

    def parallel(a, b):
        return _parallel(a, b, sine_tol)

    def meet(pa, ha, pb, hb):
        return _meet(pa, ha, pb, hb, limit, sine_tol)

    signs = np.ones(6)
    P = np.zeros((7, 3))
    w = meet(O[3], H[3], O[4], H[4])
    w56 = meet(O[4], H[4], O[5], H[5])
    spherical = w is not None and w56 is not None and float(np.linalg.norm(w - w56)) < limit
    if spherical:
        w = 0.5 * (w + w56)
        if parallel(H[1], H[2]) and not parallel(H[0], H[1]):
            H = H.copy()
            H[2], signs[2] = _aligned(H[2], H[1])
            P[0], P[1], P[2], P[3], P[6] = O[0], O[1] - O[0], O[2] - O[1], w - O[2], tool[:3, 3] - w
            family = FAMILY_SPHERICAL_TWO_PARALLEL
        else:
            c12 = meet(O[0], H[0], O[1], H[1])
            if c12 is None:
                P[0], P[1], P[2], P[3], P[6] = O[0], O[1] - O[0], O[2] - O[1], w - O[2], tool[:3, 3] - w
                family = FAMILY_SPHERICAL
            else:
                P[0], P[2], P[3], P[6] = c12, O[2] - c12, w - O[2], tool[:3, 3] - w
                family = FAMILY_SPHERICAL_TWO_INTERSECTING
    else:
        three = parallel(H[1], H[2]) and parallel(H[1], H[3])
        c56 = meet(O[4], H[4], O[5], H[5])
        if not three:
            raise RobotModelError(
                f"robot {name!r} has no known closed-form decomposition: no three consecutive axes meet in one point "
                "(no spherical wrist, at either end), no three consecutive middle axes are parallel, and neither "
                "end has two intersecting axes; use solver 'hybrid'")
        if parallel(H[0], H[1]) or parallel(H[4], H[1]):
            raise RobotModelError(
                f"robot {name!r} has axes 2, 3, 4 parallel, but axis 1 or 5 is parallel to them too: no closed "
                "form (the arm is degenerate); use solver 'hybrid'")
        H = H.copy()
        H[2], signs[2] = _aligned(H[2], H[1])
        H[3], signs[3] = _aligned(H[3], H[1])
        P[0], P[1], P[2], P[3] = O[0], O[1] - O[0], O[2] - O[1], O[3] - O[2]
        if c56 is not None:
            P[4], P[6] = c56 - O[3], tool[:3, 3] - c56
            family = FAMILY_THREE_PARALLEL_TWO_INTERSECTING
        else:
            P[4], P[5], P[6] = O[4] - O[3], O[5] - O[4], tool[:3, 3] - O[5]
            family = FAMILY_THREE_PARALLEL
    return Decomposition(family, FAMILY_NAMES[family], np.ascontiguousarray(H), np.ascontiguousarray(P), signs,
                         np.ascontiguousarray(tool[:3, :3]))


NEAR_LENGTH_TOL = 5e-3  # [m] default: lines closer than this are made to meet in the nominal chain
NEAR_ANGLE_TOL = math.radians(1.0)  # [rad] default: axes closer to parallel than this are made parallel


@dataclass(frozen=True, eq=False)
class NearDecomposition:
    """The nominal chain of a near-decomposable 6R arm (near_decompose): `nominal` is the
    Decomposition of the chain made exactly decomposable, its pre (6, 4, 4) and tip (4, 4) [m] the
    nominal chain packed (read from the tool back when nominal.reversed, as the closed form solves
    it); length_tol [m] and angle_tol [rad] are the tolerances it was found within; deviation [m
    and -]: the largest entry-wise difference between the true and the nominal flange pose over
    DEVIATION_SAMPLES configurations spread over [-pi, pi)^6 (how far the nominal chain is)."""

    nominal: Decomposition
    length_tol: float
    angle_tol: float
    deviation: float


DEVIATION_SAMPLES = 64


def nominal_packed(H: np.ndarray, P: np.ndarray, rt0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The packed chain pre (6, 4, 4), tip (4, 4) [m] of the product-of-exponentials chain with
    axes H (6, 3), offsets P (7, 3) [m] and tool rotation at zero rt0 (3, 3) (a Decomposition's):
    joint i turns about H[i] through P[0] + ... + P[i]; the tool sits at the sum of P."""
    points = np.cumsum(P, axis=0)
    frames = np.zeros((6, 4, 4))
    for i in range(6):
        z = H[i] / np.linalg.norm(H[i])
        a = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = a - (a @ z) * z
        x /= np.linalg.norm(x)
        frames[i, :3, 0], frames[i, :3, 1], frames[i, :3, 2] = x, np.cross(z, x), z
        frames[i, :3, 3] = points[i]
        frames[i, 3, 3] = 1.0
    tool = np.eye(4)
    tool[:3, :3] = rt0
    tool[:3, 3] = points[6]
    return packed_from_frames(frames, tool)


_NEAR: "weakref.WeakKeyDictionary[Robot, dict]" = weakref.WeakKeyDictionary()


def near_decompose(robot: Robot, length_tol: float = NEAR_LENGTH_TOL, angle_tol: float = NEAR_ANGLE_TOL
                   ) -> NearDecomposition:
    """The nominal chain of `robot`: the chain a closed-form family decomposes that lies within
    length_tol [m] and angle_tol [rad] of it, as a factory calibration leaves a textbook arm.

    Read like decompose (each joint's axis line at q = 0, from the base, else from the tool back),
    with the tests loosened: axes within angle_tol of parallel count as parallel, lines closer than
    length_tol as meeting. The nominal chain then makes them so and keeps everything else: a
    parallel axis takes the direction of the first axis of its group (through its own point), two
    meeting lines are moved to meet at the midpoint of their closest points, three wrist axes at
    the mean of their two meeting points; the tool pose at q = 0 is unchanged. (The 1-D search
    family is not a nominal family: its solutions are not exact.) RobotModelError when no family
    fits within the tolerances, as decompose words it.
    """
    if not (length_tol >= 0.0 and angle_tol >= 0.0 and math.isfinite(length_tol) and math.isfinite(angle_tol)):
        raise ValueError(f"length_tol and angle_tol must be finite and >= 0; got {length_tol!r}, {angle_tol!r}")
    per_robot = _NEAR.get(robot)
    if per_robot is None:
        per_robot = _NEAR[robot] = {}
    key = (float(length_tol), float(angle_tol))
    found = per_robot.get(key)
    if found is None:
        try:
            found = _near_decompose(robot, *key)
        except RobotModelError as exc:
            found = str(exc)
        per_robot[key] = found
    if isinstance(found, str):
        raise RobotModelError(found)
    return found


def _near_decompose(robot: Robot, length_tol: float, angle_tol: float) -> NearDecomposition:
    if robot.coupling is not None or robot.dof != 6 or np.any(np.asarray(robot.joint_types) != REVOLUTE):
        _decompose(robot)  # (raises the message that says why)
    frames, tool = joint_frames(robot)
    near = (math.sin(min(angle_tol, 0.5 * math.pi)), length_tol)
    try:
        d = _classify(robot.name, frames[:, :3, 2], frames[:, :3, 3], tool, near)
        name, backwards = f"{d.name}, nominal", False
    except RobotModelError as exc:
        g, _, _ = reversed_chain(frames, tool)
        try:
            d = _classify(robot.name, g[:, :3, 2], g[:, :3, 3], invert_pose(tool), near)
        except RobotModelError:
            raise RobotModelError(f"{exc} (none within {length_tol * 1e3:g} mm and {math.degrees(angle_tol):g} "
                                  "degrees either)") from None
        name, backwards = f"{d.name}, read from the tool back, nominal", True
    pre, tip = nominal_packed(d.H, d.P, d.rt0)
    return NearDecomposition(replace(d, name=name, reversed=backwards, pre=pre, tip=tip), length_tol, angle_tol,
                             _deviation(robot, pre, tip, backwards))


def _deviation(robot: Robot, pre: np.ndarray, tip: np.ndarray, backwards: bool) -> float:
    """NearDecomposition.deviation of the nominal chain pre, tip (read backwards when backwards)."""
    chain = pack_chain(robot)
    qs = np.random.default_rng(0).uniform(-math.pi, math.pi, (DEVIATION_SAMPLES, 6))
    true = np.empty((DEVIATION_SAMPLES, 4, 4))
    nominal = np.empty((DEVIATION_SAMPLES, 4, 4))
    types = np.zeros(6, dtype=np.int8)
    fk_kernels.fk_pose_batch_into(chain.pre, chain.tip, chain.joint_types, qs, true)
    fk_kernels.fk_pose_batch_into(pre, tip, types, np.ascontiguousarray(qs[:, ::-1]) if backwards else qs, nominal)
    if backwards:
        nominal = np.array([invert_pose(T) for T in nominal])
    return float(np.abs(true[:, :3] - nominal[:, :3]).max())


_TURNS: "weakref.WeakKeyDictionary[Robot, np.ndarray]" = weakref.WeakKeyDictionary()


def turn_joints(robot: Robot) -> np.ndarray:
    """(n,) bool: revolute joints with limits spanning more than a turn (2 pi): their angles q and
    q + 2 pi k are one branch (continuous joints wrap to [-pi, pi) instead). Read-only, shared."""
    turn = _TURNS.get(robot)
    if turn is None:
        span = np.asarray(robot.upper, dtype=float) - np.asarray(robot.lower, dtype=float)
        turn = (np.asarray(robot.dof_types) == REVOLUTE) & ~np.asarray(robot.continuous, dtype=bool) & (span > 2 * np.pi)
        if robot.coupling is not None:  # a turn of a leader turns its mimic joints by multiplier x 2 pi:
            c = robot.coupling          # the same pose only when each is revolute with an integer multiplier
            whole = (np.asarray(robot.joint_types) == REVOLUTE) & (np.round(c.multiplier) == c.multiplier)
            for i in np.flatnonzero(~whole):
                turn[c.source[i]] = False
        turn.setflags(write=False)
        _TURNS[robot] = turn
    return turn


def turn_copies(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Every in-limit copy (m, n) [rad or m] of the configuration q (n,) that differs by multiples of
    2 pi in the turn joints; q itself first."""
    q = np.asarray(q, dtype=float)
    choices = []
    turn = turn_joints(robot)
    for j in range(q.shape[0]):
        if turn[j]:
            lo, hi = float(robot.lower[j]), float(robot.upper[j])
            ks = np.arange(np.ceil((lo - q[j]) / (2 * np.pi) - 1e-12), np.floor((hi - q[j]) / (2 * np.pi) + 1e-12) + 1)
            vals = q[j] + 2 * np.pi * ks
            vals = vals[(vals >= lo - 1e-12) & (vals <= hi + 1e-12)]
            vals = np.clip(vals, lo, hi)
            vals = vals[np.argsort(np.abs(vals - q[j]))]
            choices.append(vals if len(vals) else q[j:j + 1])
        else:
            choices.append(q[j:j + 1])
    grids = np.meshgrid(*choices, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


def nearest_copies(robot: Robot, qs: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Each row of qs (k, n) moved by multiples of 2 pi in its turn joints to the in-limit copy
    nearest ref (n,) (joint by joint; the distance is separable)."""
    qs = np.array(qs, dtype=float, copy=True)
    turn = turn_joints(robot)
    if not turn.any():
        return qs
    lo = np.asarray(robot.lower, dtype=float)
    hi = np.asarray(robot.upper, dtype=float)
    two_pi = 2 * np.pi
    moved = qs + two_pi * np.round((ref - qs) / two_pi)
    moved = np.where(moved < lo, moved + two_pi, moved)
    moved = np.where(moved > hi, moved - two_pi, moved)
    ok = (moved >= lo - 1e-12) & (moved <= hi + 1e-12)
    return np.where(turn & ok, np.clip(moved, lo, hi), qs)


def branch_distance(robot: Robot, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Max-norm distance [rad or m] between joint vectors a (..., n) and b (n,) up to branch: the
    differences of continuous and turn joints are wrapped into [-pi, pi)."""
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    wrap = np.asarray(robot.continuous, dtype=bool) | turn_joints(robot)
    if wrap.any():
        d = np.where(wrap, (d + np.pi) % (2 * np.pi) - np.pi, d)
    return np.abs(d).max(axis=-1)
