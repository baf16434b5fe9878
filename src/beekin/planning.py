"""Paths planned across every solution: beekin.IK.plan_path.

Every pose of the path gets every solution (the closed form's branches where the arm has one, in
one compiled call for the whole path; solve_all's searches otherwise; for a 7-joint arm, samples of
its self-motion on one free-joint grid shared by every pose, beside a few solve_path tracks
warm-started from q0 and from solutions of the first pose), each expanded into its in-limit 2 pi
copies of the joints whose limits span more than a turn. These are the layers of a graph; a
dynamic programme (_kernels.planning.programme, one compiled call) finds the path through it that
has, first, the fewest branch switches (steps above the per-step bound) and, among those, the least
weighted joint travel sum_j w_j |dq_j|. With collision checks (a scene, self-collision) a
solution that collides is no node, and the continuity check's interpolated poses are solved clear.

The graph is never built pair by pair. Two nodes differ by a branch pair (base solution a at one
pose, b at the next) and by their 2 pi copies; a step of less than a turn in every turn joint joins
copy k of a only to the copy of b shifted by the pair's whole-turn offset, with the same travel as
the two bases' wrapped difference. So each layer step costs a (bases x bases) matrix and one lookup
per node and base; only nodes with no such continuation at the least switch count look at the nodes
before them that have it (the switch candidates, pruned by a lower bound on their travel). The
search is exact for bounds below a half turn in the turn joints (tests/test_planning.py checks it
against the explicit all-pairs programme); with a larger bound or none, a step between copies takes
the nearest copy unless it is outside the limits.

Continuity is checked, not assumed: each step of the chosen path that is within its bound is
bisected `check_depth` levels (the interpolated poses, position linear and rotation geodesic: for a
closed-form arm all of them solved in one compiled call and walked branch to nearest branch, a
failed walk retried warm-started; otherwise each solved warm-started from the configuration before
it, ik.solve(x0=...)); a sub-step above the step's bound, or an interpolated pose not solved,
rejects the pair, which then counts as a switch, and the path is planned again, until every step of
the chosen path is checked (at most MAX_REPLANS plans). A window (plan(window=N)) plans N poses at a
time with N // 4 of look-ahead, the first pose of each window held at the configuration the window
before chose for it: memory bounded by the window.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from . import _validate
from ._kernels.families import SEARCH_FAMILIES
from .exceptions import InvalidInputError, RobotModelError
from .kinematics.decompose import turn_joints
from .kinematics.jacobian import jacobian_batch
from .solvers.base import get_solver
from .targets import stacked_targets

TWO_PI = 2.0 * math.pi
SINGULAR_TOL = 1e-3  # smallest singular value of the task Jacobian [m/rad, rad/rad] below which a pose is flagged
MAX_REPLANS = 20  # plans at most, each after rejecting the chosen path's newly failed pairs
_COPY_RANGE = 3  # a turn joint's copy offsets k in [-3, 3] (limits up to six turns wide)


@dataclass(frozen=True)
class Switch:
    """One discontinuity of a plan: the step into pose `index` (from pose index - 1, or from q0 for
    index 0); joints: the joints whose change exceeds the bound (empty when the step is within the
    bound but its bisection failed); size: the largest joint change [rad or m]; reason: "bound" or
    "not continuous" (an interpolated pose between the two could not be joined)."""

    index: int
    joints: tuple
    size: float
    reason: str


@dataclass(frozen=True, eq=False)
class PathPlan:
    """A planned joint path for m poses.

    Attributes:
        q: (m, n) joint vectors [rad or m] (continuous joints unwrapped along the path; NaN rows for
            unreachable poses); steps: (m - 1,) largest joint change between consecutive poses
            [rad or m]; bound: (m - 1, n) the per-step, per-joint bound [rad or m], or None without
            one; switches: list of Switch, every discontinuity; singular: (m,) bool, poses whose
            smallest singular value of the task Jacobian, sigma_min (m,), is below singular_tol;
            travel: total weighted joint travel sum_i sum_j w_j |dq_ij| [rad or m]; success: True
            when every pose is reached and no step switches; unreachable: pose indices without a
            solution; solutions: (m,) nodes (solutions with their 2 pi copies) per pose; checked /
            rejected: pairs bisected / found discontinuous; plans: dynamic programmes run;
            time_s: wall time [s]; joint_names, robot, solver: names; message: one sentence;
            min_clearance: (m,) the smallest signed distance [m] of each pose's configuration to
            the scene and between the robot's links (inf for unreachable poses), or None without
            collision checks.
    """

    q: np.ndarray
    steps: np.ndarray
    bound: np.ndarray | None
    switches: list
    singular: np.ndarray
    sigma_min: np.ndarray
    travel: float
    success: bool
    unreachable: tuple
    solutions: np.ndarray
    checked: int
    rejected: int
    plans: int
    time_s: float
    joint_names: tuple
    robot: str
    solver: str
    message: str
    min_clearance: np.ndarray | None = None

    @property
    def switch_indices(self) -> list:
        """The pose index of every switch."""
        return [s.index for s in self.switches]

    def columns(self) -> dict:
        """The plan as named columns, each (m,): pose (0-based), one per joint named as the robot's
        joints [rad or m] (q_1 .. q_n where two names are equal or a name is one of the other
        columns'), step (the largest joint change into this pose [rad or m], 0 for pose 0), switch
        (bool: a switch into this pose), singular (bool: near a singularity), sigma_min (the task
        Jacobian's smallest singular value) and, when the plan kept clear of a scene,
        min_clearance [m]."""
        m = len(self.q)
        step = np.zeros(m)
        step[1:] = self.steps
        switch = np.zeros(m, dtype=bool)
        switch[[s.index for s in self.switches]] = True
        fixed = ["pose", "step", "switch", "singular", "sigma_min", "min_clearance"]
        names = list(self.joint_names)
        if len(set(names)) != len(names) or set(names) & set(fixed):
            names = [f"q_{j + 1}" for j in range(len(names))]
        cols = {"pose": np.arange(m)}
        cols.update({name: self.q[:, j] for j, name in enumerate(names)})
        cols.update({"step": step, "switch": switch, "singular": self.singular, "sigma_min": self.sigma_min})
        if self.min_clearance is not None:
            cols["min_clearance"] = self.min_clearance
        return cols

    def to_frame(self):
        """A pandas DataFrame of `columns`, one row per pose (pandas: the `tables` extra)."""
        from ._optional import require

        return require("pandas", "PathPlan.to_frame").DataFrame(self.columns())

    def write(self, path) -> None:
        """Write `to_frame()` to `path` as CSV (.csv) or Parquet (.parquet, .pq), by its suffix, with
        beekin's table writer (the one the command line's result tables go through; pandas and
        pyarrow: the `parquet` extra). The file appears whole or not at all: a failed write leaves
        an existing file at `path` as it was and raises a one-line InvalidInputError."""
        from .targets_io import write_table

        write_table(path, self.to_frame())

    def to_csv(self, path) -> None:
        """write(path) for a .csv path."""
        from pathlib import Path

        if Path(path).suffix.lower() != ".csv":
            raise InvalidInputError(f"{path}: to_csv writes .csv files; use write() for .parquet")
        self.write(path)


# -------------------------------------------------------------------------------- validation
def step_bounds(robot, m: int, times, max_joint_speed, max_step) -> np.ndarray | None:
    """(m - 1, n) per-step, per-joint bound [rad or m] from max_step (a number or (n,)) and/or
    max_joint_speed (a number or (n,)) [rad/s or m/s] with times (m,) [s]; None without either."""
    n = robot.dof
    bounds = []
    if max_step is not None:
        bounds.append(np.broadcast_to(_positive_vector(max_step, n, "max_step [rad or m]"), (max(m - 1, 0), n)))
    if times is not None:
        t = _validate.float_array(times, "times (m,) [s]")
        if t.ndim != 1 or len(t) != m:
            raise InvalidInputError(f"times must have one entry per pose ({m}); got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            raise InvalidInputError("times must be finite numbers [s]; got NaN or inf")
        if m > 1 and not np.all(np.diff(t) > 0):
            i = int(np.flatnonzero(np.diff(t) <= 0)[0])
            raise InvalidInputError(f"times must be strictly increasing; times[{i + 1}] = {t[i + 1]!r} "
                                    f"<= times[{i}] = {t[i]!r}")
        if max_joint_speed is None:
            raise InvalidInputError("times bound the steps only with max_joint_speed (n,) [rad/s]; give it, or drop times")
    if max_joint_speed is not None:
        if times is None:
            raise InvalidInputError("max_joint_speed needs times (m,) [s], the time of every pose")
        speed = _positive_vector(max_joint_speed, n, "max_joint_speed [rad/s or m/s]")
        bounds.append(np.diff(t)[:, None] * speed[None, :])
    if not bounds:
        return None
    return np.ascontiguousarray(np.minimum.reduce(bounds) if len(bounds) > 1 else bounds[0], dtype=float)


def _positive_vector(value, n: int, name: str) -> np.ndarray:
    """A number or (n,) of finite numbers > 0 -> (n,) float64."""
    arr = _validate.float_array(value, name)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise InvalidInputError(f"{name} must be a number or {n} numbers (one per joint); got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite; got {value!r}")
    if np.any(arr == 0):
        raise InvalidInputError(f"{name} must be > 0: a bound of 0 allows no motion at all; got {value!r}")
    if np.any(arr < 0):
        raise InvalidInputError(f"{name} must be > 0 (a bound, not a signed value); got {value!r}")
    return np.array(arr, dtype=float)


def _weights(robot, weights) -> np.ndarray:
    if weights is None:
        return np.ones(robot.dof)
    w = _validate.as_joint_vector(robot, weights, "weights")
    if np.any(w < 0):
        raise InvalidInputError(f"weights must be >= 0; got {w.tolist()}")
    return w


# -------------------------------------------------------------------------------- the layers
@dataclass(frozen=True, eq=False)
class Layers:
    """Every solution of m poses, stacked: q (K, n) [rad or m], pose i's rows q[start[i]:start[i + 1]]
    (start (m + 1,) int64); layers[i] is that (k_i, n) view, len(layers) is m."""

    q: np.ndarray
    start: np.ndarray

    @classmethod
    def of(cls, per_pose: list, n: int) -> "Layers":
        """From one (k_i, n) array per pose."""
        counts = np.array([len(x) for x in per_pose], dtype=np.int64)
        q = np.concatenate([np.asarray(x, dtype=float).reshape(-1, n) for x in per_pose]) if per_pose else np.empty((0, n))
        return cls(q, np.concatenate([[0], np.cumsum(counts)]).astype(np.int64))

    @property
    def counts(self) -> np.ndarray:
        """(m,) int64, the solutions of each pose."""
        return np.diff(self.start)

    def __len__(self) -> int:
        return len(self.start) - 1

    def __getitem__(self, i: int) -> np.ndarray:
        return self.q[self.start[i]:self.start[i + 1]]


def solution_layers(ik, positions: np.ndarray, rotations: np.ndarray | None, *, free_joint=None, samples: int = 32,
                    seed=0, q0=None) -> tuple[Layers, str]:
    """Every solution of every pose -> (Layers, where from): the
    closed form's branches in one compiled call where the arm has one (a full pose, no collision
    checks), a 7-joint arm's self-motion sampled on joint `free_joint`'s grid of `samples` values,
    or solve_all's searches; only solutions meeting the IK's tolerances are kept. A redundant arm's
    layers also get the answers of warm-started tracks (_with_tracks), from q0 (n,) when given."""
    template = ik.problem_at(positions[0], None if rotations is None else rotations[0])
    robot = template.robot
    if rotations is not None and template.record.secondary is None:
        closed = get_solver("analytic")()
        try:
            listed = closed.batches_branches(template) and closed.near_chain(robot) is None  # (a near-decomposable
            # arm's batch needs solve_all for some poses: it takes solve_all's route below)
        except RobotModelError:  # no closed form for this arm
            listed = False
        if listed:
            row, _branch, q, pe, re, _fun, _copies, _found = closed.all_batch(template, positions, rotations)
            ok = (pe <= template.tol) & (re <= template.rot_tol)
            if template.checks_collisions:  # a solution that collides is no node
                ok &= template.min_clearances(q) >= template.record.collision.margin
            row, q = row[ok], q[ok]
            return Layers(q, np.searchsorted(row, np.arange(len(positions) + 1)).astype(np.int64)), "closed form" + (", colliding solutions left out" if template.checks_collisions
                                                       else "")
    options = {"seed": seed}
    if template.checks_collisions:
        options["collision_free_only"] = True
    where = "solve_all"
    if robot.dof == 7 and rotations is not None:
        if free_joint is None:
            free_joint = redundant_joint(ik, positions[0], rotations[0], samples, seed)
        options.update(free_joint=free_joint, samples=samples)
        where = f"self-motion samples (joint {options['free_joint']}, {samples} values)"
    layers = []
    for i in range(len(positions)):
        rotation = None if rotations is None else rotations[i]
        if "free_joint" in options:
            qs = swept_solutions(ik, positions[i], rotation, options["free_joint"], samples, seed)
        else:
            qs = [r.q for r in ik.solve_all(positions[i], rotation, **options) if r.success]
        layers.append(np.array(qs, dtype=float).reshape(-1, robot.dof))
    if robot.dof > (6 if rotations is not None else 3) and len(positions) > 1:
        layers = _with_tracks(ik, positions, rotations, layers, q0, seed)
        where += f" and {TRACKS} warm-started tracks"
    return Layers.of(layers, robot.dof), where


def swept_solutions(ik, position: np.ndarray, rotation: np.ndarray, free_joint: int, samples: int, seed=0) -> list:
    """The (n,) solutions [rad or m] of solve_all(free_joint=..., samples=...) at the pose (position
    (3,) [m], rotation (3, 3)) that meet the IK's tolerances; with collision checks, sampled on the
    unchecked chain (the sweep checks none) and those that collide left out."""
    if not ik.problem_at(position, rotation).checks_collisions:
        return [r.q for r in ik.solve_all(position, rotation, free_joint=free_joint, samples=samples, seed=seed)
                if r.success]
    import dataclasses

    from .multi import _swept

    problem = ik.problem_at(position, rotation)
    plain = dataclasses.replace(problem, scene=None, self_collision=False)
    qs = np.array([r.q for r in _swept(plain, free_joint, samples, seed, None) if r.success],
                  dtype=float).reshape(-1, ik.robot.dof)
    return list(qs[problem.min_clearances(qs) >= problem.record.collision.margin])


TRACKS = 8  # a redundant arm's warm-started tracks added to its sampled solutions (solution_layers)


def _with_tracks(ik, positions, rotations, layers, q0, seed) -> list:
    """The layers of a redundant arm with the answers of solve_path warm-started from q0 and from
    solutions of the first pose spread over its list (TRACKS tracks in all) added to every pose: the
    self-motion's samples lie on a grid of the free joint, a track follows the path between them."""
    first = layers[0]
    starts = [] if q0 is None else [q0]
    if len(first):
        starts += list(first[np.unique(np.linspace(0, len(first) - 1, TRACKS - len(starts)).round().astype(int))])
    extra = [[] for _ in layers]
    for start in starts[:TRACKS]:
        followed = ik.solve_path(positions, rotations, q0=start, seed=seed)
        for i in np.flatnonzero(followed.success):
            extra[i].append(followed.q[i])
    return [np.vstack([layer, *([np.array(e)] if e else [])]) for layer, e in zip(layers, extra)]


def redundant_joint(ik, position: np.ndarray, rotation: np.ndarray, samples: int, seed=0) -> int:
    """The free joint of a 7-joint arm for a path starting at the pose (position (3,) [m], rotation
    (3, 3)): among the joints whose locked 6-joint chain has a closed form or a 1-D search at its
    range's middle, a closed form first, then a joint whose limits span less than a turn, then the
    sweep that finds the most solutions of that pose (the Panda: joint 6, 0-based); the last joint
    when none has."""
    from .kinematics.decompose import decompose_frames, joint_frames
    from .solvers.redundant import locked_frames

    robot = ik.robot
    frames, tool = joint_frames(robot)
    best, most = robot.dof - 1, (0, 0)
    turn = turn_joints(robot)
    for k in range(robot.dof - 1, -1, -1):
        value = 0.5 * (float(robot.lower[k]) + float(robot.upper[k]))
        F, T = locked_frames(frames, tool, int(robot.joint_types[k]), k, value)
        try:
            family = decompose_frames(robot.name, F, T).family
        except RobotModelError:
            continue
        found = len(swept_solutions(ik, position, rotation, k, samples, seed))
        # a closed form before a 1-D search (its every sample a search), then a joint spanning less than a
        # turn (a swept turn joint repeats its samples a turn apart), then the most solutions
        score = (int(found > 0 and family not in SEARCH_FAMILIES), int(found > 0 and not turn[k]), found)
        if score > most:
            best, most = k, score
    return best


@dataclass
class _Nodes:
    """Every node of every layer, never stored: per base (B,) solution, its copy offsets per turn
    joint (B, t), the first `kmin` and how many `kcount` (each an interval, the grid's product its
    copies), and its first node number block (B + 1,) (layer i's nodes: block[base_start[i]] ..
    block[base_start[i + 1]] - 1)."""

    robot: object
    bases: np.ndarray
    base_start: np.ndarray
    kmin: np.ndarray
    kcount: np.ndarray
    block: np.ndarray
    turn: np.ndarray

    def base_of(self, nodes) -> np.ndarray:
        """The base (global index) of each node number."""
        return np.searchsorted(self.block, nodes, side="right") - 1

    def q_of(self, nodes) -> np.ndarray:
        """The values (k, n) [rad or m] of node numbers (k,) (clipped into the limits)."""
        nodes = np.asarray(nodes, dtype=np.int64).reshape(-1)
        g = self.base_of(nodes)
        rest = nodes - self.block[g]
        q = self.bases[g].copy()
        for u in range(len(self.turn) - 1, -1, -1):
            k = self.kmin[g, u] + rest % self.kcount[g, u]
            rest = rest // self.kcount[g, u]
            q[:, self.turn[u]] += TWO_PI * k
        return np.clip(q, self.robot.lower, self.robot.upper)

    def layer_count(self, layer: int) -> int:
        return int(self.block[self.base_start[layer + 1]] - self.block[self.base_start[layer]])


def _expand(robot, bases: np.ndarray, base_start: np.ndarray) -> _Nodes:
    """The nodes of the base solutions bases (B, n) (layer i's are bases[base_start[i]:base_start[i + 1]]):
    every in-limit 2 pi copy of each, as a grid of copy offsets per base."""
    turn = np.flatnonzero(turn_joints(robot)).astype(np.int64)
    lo = np.asarray(robot.lower, dtype=float)
    hi = np.asarray(robot.upper, dtype=float)
    count = len(bases)
    kmin = np.zeros((count, len(turn)), dtype=np.int64)
    kcount = np.ones((count, len(turn)), dtype=np.int64)
    ks = np.arange(-_COPY_RANGE, _COPY_RANGE + 1)
    for u, j in enumerate(turn):
        values = bases[:, j][:, None] + TWO_PI * ks[None, :]
        valid = (values >= lo[j] - 1e-12) & (values <= hi[j] + 1e-12)
        kmin[:, u] = ks[valid.argmax(axis=1)]
        kcount[:, u] = valid.sum(axis=1)
    block = np.concatenate([[0], np.cumsum(kcount.prod(axis=1))]).astype(np.int64)
    return _Nodes(robot, np.ascontiguousarray(bases, dtype=float), base_start.astype(np.int64), kmin, kcount, block,
                  turn)


def _wrapped(robot, d: np.ndarray, turn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(d with turn and continuous joints wrapped into [-pi, pi), whole turns taken off the turn joints)."""
    cont = np.asarray(robot.continuous, dtype=bool)
    wrap = turn | cont
    turns = np.where(wrap, np.round(d / TWO_PI), 0.0)
    return d - TWO_PI * turns, turns[..., turn].astype(np.int64)


def _actual(robot, d: np.ndarray) -> np.ndarray:
    """A joint difference d (..., n) as the arm moves it: continuous joints wrapped, others as they are."""
    cont = np.asarray(robot.continuous, dtype=bool)
    if cont.any():
        d = np.where(cont, (d + math.pi) % TWO_PI - math.pi, d)
    return d


# -------------------------------------------------------------------------------- the programme
def _programme(robot, nodes: _Nodes, layers: list, bounds, weights, q0, rejected: dict) -> np.ndarray:
    """The dynamic programme over the reachable layers `layers` (pose indices): the chosen node
    number per layer (len(layers),), lexicographic (switches, travel), in one compiled call
    (_kernels.planning.programme). bounds: per reachable step (len(layers) - 1 (+ 1 with q0), n)
    or None; rejected: {step: set of (base a, base b)} pairs counted as switches."""
    from ._kernels.planning import programme

    n = robot.dof
    first = layers[0]
    lo = nodes.block[nodes.base_start[first]]
    count = nodes.layer_count(first)
    if q0 is None:
        S0 = np.zeros(count)
        C0 = np.zeros(count)
    else:
        d = np.abs(_actual(robot, nodes.q_of(np.arange(lo, lo + count)) - q0))
        C0 = (d * weights).sum(axis=1)
        S0 = (d > bounds[0]).any(axis=1).astype(float) if bounds is not None else np.zeros(count)
    steps = len(layers) - 1
    if bounds is None:
        per_step = np.full((steps, n), np.inf)
    else:
        per_step = np.ascontiguousarray(bounds[1:] if q0 is not None else bounds).reshape(steps, n)
    pairs = [(step, a, b) for step, found in rejected.items() for a, b in found]
    rej = np.array(pairs, dtype=np.int64).reshape(-1, 3)
    cont = np.ascontiguousarray(robot.continuous, dtype=np.bool_)
    turn_mask = turn_joints(robot)
    return programme(nodes.bases, nodes.base_start, np.asarray(layers, dtype=np.int64), nodes.kmin, nodes.kcount,
                     nodes.block, nodes.turn, np.ascontiguousarray(turn_mask | cont), cont, per_step,
                     np.ascontiguousarray(weights, dtype=float), S0, C0, np.ascontiguousarray(rej[:, 0]),
                     np.ascontiguousarray(rej[:, 1]), np.ascontiguousarray(rej[:, 2]))


# -------------------------------------------------------------------------------- continuity
def _rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector (3,) [rad] of a rotation matrix R (3, 3) (scipy's near a half turn)."""
    cos = min(1.0, max(-1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    angle = math.acos(cos)
    axis = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-8:
        return axis
    if angle > math.pi - 1e-4:
        from scipy.spatial.transform import Rotation

        return Rotation.from_matrix(R).as_rotvec()
    return axis * (angle / math.sin(angle))


def _rotation_matrix(v: np.ndarray) -> np.ndarray:
    """The rotation matrix (3, 3) of a rotation vector v (3,) [rad] (Rodrigues)."""
    angle = math.sqrt(float(v @ v))
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    if angle < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + (math.sin(angle) / angle) * K + ((1.0 - math.cos(angle)) / angle ** 2) * (K @ K)


def _interpolated(pa, Ra, pb, rv, t: float):
    """The pose a fraction t of the way from (pa (3,) [m], Ra (3, 3) or None) to pb (3,), the
    rotation turned by t times rv (3,) [rad], the rotation vector of Ra^T Rb (the geodesic)."""
    p = (1.0 - t) * pa + t * pb
    if Ra is None:
        return p, None
    return p, Ra @ _rotation_matrix(t * rv)


def joined(ik, positions, rotations, i: int, j: int, qa, qb, bound, depth: int, closed_form: bool = False) -> bool:
    """Whether qa (n,) at pose i and qb (n,) at pose j (consecutive reachable poses) join
    continuously: the pose halfway between solved warm-started from the configuration before it
    (ik.solve(x0=...); with closed_form, where that answer is not within reach, the closed form's
    branches), each half within the step's bound (n,) [rad or m] (with no bound: within twice the
    whole step), recursively `depth` levels (2 ** depth - 1 solves)."""
    robot = ik.robot
    turn_mask = turn_joints(robot)
    pa, pb = positions[i], positions[j]
    Ra = None if rotations is None else rotations[i]
    rv = None if rotations is None else _rotation_vector(Ra.T @ rotations[j])

    def apart(x, y):
        return np.abs(_wrapped(robot, y - x, turn_mask)[0])

    def check(ta, tb, xa, xb, level):
        t = 0.5 * (ta + tb)
        p, R = _interpolated(pa, Ra, pb, rv, t)
        cap = bound if bound is not None else 2.0 * apart(xa, xb).max() + 1e-6
        result = ik.solve(p, R, x0=xa)
        xm = result.q
        if not result.success or np.any(apart(xa, xm) > cap) or np.any(apart(xm, xb) > cap):
            if not closed_form:  # the warm start went elsewhere: the closed form's branch nearest xa, if any
                return False
            every = solution_layers(ik, p[None], None if R is None else R[None])[0][0]
            fits = [x for x in every if not np.any(apart(xa, x) > cap) and not np.any(apart(x, xb) > cap)]
            if not fits:
                return False
            xm = min(fits, key=lambda x: float(apart(xa, x).max()))
        if level <= 1:
            return True
        return check(ta, t, xa, xm, level - 1) and check(t, tb, xm, xb, level - 1)

    return check(0.0, 1.0, np.asarray(qa, dtype=float), np.asarray(qb, dtype=float), depth)


def joined_closed_form(ik, positions, rotations, edges: list, depth: int) -> np.ndarray:
    """joined for many steps of an arm with a closed form, at once: the 2 ** depth - 1 poses
    evenly spaced between each step's two poses (the points bisection `depth` levels deep visits)
    solved in one compiled call, and walked from qa to qb through the branch nearest the one
    before, each sub-step within the bound. edges: (i, j, qa (n,), qb (n,), bound (n,) or None).
    Returns (E,) bool; a step that fails this walk is tried again with `joined` (warm-started)."""
    robot = ik.robot
    turn_mask = turn_joints(robot)
    count = 2 ** depth - 1
    fractions = np.arange(1, count + 1) / (count + 1)
    i = np.array([e[0] for e in edges])
    j = np.array([e[1] for e in edges])
    pts = ((1 - fractions)[None, :, None] * positions[i][:, None, :]
           + fractions[None, :, None] * positions[j][:, None, :]).reshape(-1, 3)
    rots = None
    if rotations is not None:
        from scipy.spatial.transform import Rotation

        rel = Rotation.from_matrix(np.einsum("eji,ejk->eik", rotations[i], rotations[j])).as_rotvec()
        turned = Rotation.from_rotvec((fractions[None, :, None] * rel[:, None, :]).reshape(-1, 3)).as_matrix()
        rots = np.einsum("eij,ekjl->ekil", rotations[i], turned.reshape(len(edges), count, 3, 3)).reshape(-1, 3, 3)
    every, _ = solution_layers(ik, np.ascontiguousarray(pts), None if rots is None else np.ascontiguousarray(rots))
    E, n = len(edges), robot.dof
    sizes = every.counts.reshape(E, count)
    width = max(int(sizes.max()), 1)
    padded = np.full((E * count, width, n), np.nan)
    owner = np.repeat(np.arange(E * count), every.counts)  # each solution's sub-pose, and its place in it
    padded[owner, np.arange(len(every.q)) - every.start[owner]] = every.q
    padded = padded.reshape(E, count, width, n)
    qa = np.array([e[2] for e in edges], dtype=float)
    qb = np.array([e[3] for e in edges], dtype=float)
    whole = np.abs(_wrapped(robot, qb - qa, turn_mask)[0]).max(axis=1)
    cap = np.array([e[4] if e[4] is not None else np.full(n, 2.0 * w + 1e-6) for e, w in zip(edges, whole)])
    x = qa.copy()
    ok = np.ones(E, dtype=bool)
    rows = np.arange(E)
    for k in range(count):
        valid = np.arange(width)[None, :] < sizes[:, k][:, None]  # (E, width)
        step = _wrapped(robot, np.where(valid[..., None], padded[:, k], x[:, None, :]) - x[:, None, :], turn_mask)[0]
        far = np.where(valid, np.abs(step).max(axis=2), np.inf)
        near = np.argmin(far, axis=1)
        chosen = step[rows, near]
        ok &= valid[rows, near] & np.all(np.abs(chosen) <= cap, axis=1)
        x = x + chosen
    ok &= np.all(np.abs(_wrapped(robot, qb - x, turn_mask)[0]) <= cap, axis=1)
    for e in np.flatnonzero(~ok):  # tried again warm-started (a greedy walk can take the wrong one of two near branches)
        ok[e] = joined(ik, positions, rotations, *edges[e], depth, True)
    return ok


# -------------------------------------------------------------------------------- the planner
def plan(ik, positions=None, orientations=None, *, poses=None, rpy=None, rotvec=None, quat_order: str | None = None,
         q0=None, times=None, max_joint_speed=None, max_step=None, weights=None, check_depth: int = 2,
         singular_tol: float = SINGULAR_TOL, free_joint: int | None = None, samples: int = 32, seed=0,
         window: int | None = None) -> PathPlan:
    """beekin.IK.plan_path: the path through every solution of m poses (see the module and
    beekin.plan_path). window: plan at most this many poses at once, plus window // 4 poses of
    look-ahead (bounded memory; each window starts from the last configuration of the one before)."""
    positions, rotations = stacked_targets(positions, orientations, poses=poses, rpy=rpy, rotvec=rotvec,
                                           quat_order=quat_order)
    robot = ik.robot
    m, n = len(positions), robot.dof
    bounds = step_bounds(robot, m, times, max_joint_speed, max_step)
    w = _weights(robot, weights)
    start_q = _validate.as_joint_vector(robot, q0, "q0", optional=True)
    if isinstance(check_depth, bool) or not isinstance(check_depth, (int, np.integer)) or check_depth < 0:
        raise InvalidInputError(f"check_depth must be an integer >= 0 (0: no continuity check); got {check_depth!r}")
    singular_tol = _validate.as_positive(singular_tol, "singular_tol")
    samples = _validate.as_count(samples, "samples", error=InvalidInputError)
    given = ik.options
    posture = [name for name, on in (("q_ref", given["q_ref"] is not None), ("posture_weight", given["posture_weight"] > 0),
                                     ("limit_margin_weight", given["limit_margin_weight"] > 0)) if on]
    if posture:
        raise InvalidInputError(f"plan_path does not take {' / '.join(posture)}: it chooses among every solution "
                                "of every pose by joint travel; weigh the joints with weights=, or start it from q0=")
    window = _validate.as_count(window, "window", optional=True, error=InvalidInputError)
    if window is not None and window < 2:
        raise InvalidInputError(f"window must be at least 2 poses; got {window}")
    q0_bound = None
    if start_q is not None and (bounds is not None or max_step is not None):
        q0_bound = bounds[0] if m > 1 and bounds is not None else (
            np.full(n, np.inf) if max_step is None else _positive_vector(max_step, n, "max_step"))
    clock = time.perf_counter()
    options = dict(check_depth=int(check_depth), free_joint=free_joint, samples=samples, seed=seed)
    if window is None or m <= window:
        piece = _plan_piece(ik, positions, rotations, start_q, None, bounds, q0_bound, w, **options)
        q, switches, unreachable, node_counts, checked, rejected, plans, where = piece
    else:
        q = np.full((m, n), np.nan)
        switches, unreachable, node_counts = [], [], np.zeros(m, dtype=np.int64)
        checked = rejected = plans = 0
        ahead = window // 4
        a, held, resume = 0, None, start_q
        while a < m:
            b = min(m, a + window)
            top = min(m, b + ahead)
            if held is None:  # the first window (or one after an unreachable pose): from q0 / the last reached
                part = _plan_piece(ik, positions[a:top], None if rotations is None else rotations[a:top], resume,
                                   None, None if bounds is None else bounds[a:top - 1], q0_bound if a == 0 else None,
                                   w, **options)
                shift = a
            else:  # pose a - 1 held at the configuration chosen for it
                part = _plan_piece(ik, positions[a - 1:top], None if rotations is None else rotations[a - 1:top], None,
                                   held, None if bounds is None else bounds[a - 1:top - 1], None, w, **options)
                shift = a - 1
            pq, psw, pun, pnodes, pc, pr, pp, where = part
            keep = slice(a - shift, b - shift)
            q[a:b] = pq[keep]
            node_counts[a:b] = pnodes[keep]
            switches += [Switch(sw.index + shift, sw.joints, sw.size, sw.reason) for sw in psw
                         if a <= sw.index + shift < b]
            unreachable += [i + shift for i in pun if a <= i + shift < b]
            checked, rejected, plans = checked + pc, rejected + pr, plans + pp
            held = q[b - 1].copy() if np.all(np.isfinite(q[b - 1])) else None
            reached = np.flatnonzero(np.all(np.isfinite(q[:b]), axis=1))
            resume = q[reached[-1]].copy() if reached.size else start_q
            a = b
        where += f", planned {window} poses at a time with {ahead} of look-ahead"
        unreachable = tuple(unreachable)
    steps = np.abs(np.diff(q, axis=0)).max(axis=1) if m > 1 else np.zeros(0)
    travel = float(np.nansum(np.abs(np.diff(q, axis=0)) * w))
    reached = np.flatnonzero(np.all(np.isfinite(q), axis=1))
    if start_q is not None and reached.size:
        travel += float((np.abs(q[reached[0]] - start_q) * w).sum())
    sigma = _sigma_min(ik, q, rotations is not None)
    clearance = None
    template = ik.problem_at(positions[0], None if rotations is None else rotations[0])
    if template.checks_collisions:
        clearance = np.full(m, np.inf)
        clearance[reached] = template.min_clearances(q[reached])
    singular = sigma < singular_tol
    elapsed = time.perf_counter() - clock
    success = not unreachable and not switches
    if success:
        message = f"{m} poses planned without a switch ({where}; {checked} steps bisected)"
    else:
        parts = []
        if unreachable:
            parts.append(f"{len(unreachable)} poses without a solution (first {unreachable[0]})")
        if switches:
            parts.append(f"{len(switches)} switches (first into pose {switches[0].index})")
        message = "; ".join(parts) + f" ({where})"
    return PathPlan(q, steps, bounds, switches, singular, sigma, travel, success, unreachable, node_counts, checked,
                    rejected, plans, elapsed, tuple(robot.joint_names), robot.name, ik.options["solver"], message,
                    clearance)


def _plan_piece(ik, positions, rotations, start_q, held, bounds, q0_bound, w, *, check_depth, free_joint, samples, seed):
    """Plan poses positions (m, 3), rotations (m, 3, 3) or None: from start_q (n,) (its step to pose
    0 bounded by q0_bound (n,)) or with pose 0 held at `held` (n,) (a window after the first), under
    bounds (m - 1, n) or None. Returns (q (m, n), switches, unreachable, nodes per pose (m,),
    checked, rejected, plans, where the solutions came from)."""
    robot = ik.robot
    m, n = len(positions), robot.dof
    per_pose, where = solution_layers(ik, positions, rotations, free_joint=free_joint, samples=samples, seed=seed,
                                      q0=start_q if held is None else held)
    counts = per_pose.counts
    bases = per_pose.q
    if held is not None:  # pose 0's one node: the held configuration
        bases = np.concatenate([np.asarray(held, dtype=float)[None, :], bases[counts[0]:]])
        counts[0] = 1
    layers = [int(i) for i in np.flatnonzero(counts > 0)]
    unreachable = tuple(int(i) for i in np.flatnonzero(counts == 0))
    q = np.full((m, n), np.nan)
    switches: list = []
    checked = rejected_count = plans = 0
    node_counts = np.zeros(m, dtype=np.int64)
    step_bound = None
    if layers:
        base_start = np.concatenate([[0], np.cumsum(counts)])
        nodes = _expand(robot, bases, base_start)
        if held is not None:  # the held configuration itself, not its 2 pi copies
            nodes.kmin[0] = 0
            nodes.kcount[0] = 1
            nodes.block[:] = np.concatenate([[0], np.cumsum(nodes.kcount.prod(axis=1))])
        node_counts = np.array([nodes.layer_count(i) for i in range(m)], dtype=np.int64)
        # the bound of each step between reachable poses (a gap's steps added up), q0's step first
        if bounds is not None:
            sums = np.vstack([np.zeros((1, n)), np.cumsum(bounds, axis=0)])
            step_bound = [sums[b] - sums[a] for a, b in zip(layers[:-1], layers[1:])]
            if start_q is not None:
                step_bound.insert(0, q0_bound)
            step_bound = np.array(step_bound).reshape(-1, n)
        elif start_q is not None and q0_bound is not None:
            step_bound = np.vstack([q0_bound, np.full((len(layers) - 1, n), np.inf)])
        rejected: dict = {}
        verdicts: dict = {}
        while True:
            plans += 1
            chosen = _programme(robot, nodes, layers, step_bound, w, start_q, rejected)
            chosen_q = nodes.q_of(chosen)
            chosen_base = nodes.base_of(chosen)
            fresh = 0
            if check_depth > 0 and plans <= MAX_REPLANS:
                offset = start_q is not None
                keys, edges = [], []
                d = np.abs(_actual(robot, chosen_q[1:] - chosen_q[:-1]))  # (steps, n)
                bounded = step_bound is not None
                over = (d > step_bound[offset:offset + len(d)]).any(axis=1) if bounded else np.zeros(len(d), bool)
                for s in (np.flatnonzero(~over) + 1).tolist():  # (a step over its bound is a switch already)
                    key = (s, int(chosen_base[s - 1]), int(chosen_base[s]))
                    if key in verdicts:
                        continue  # checked
                    keys.append(key)
                    edges.append((layers[s - 1], layers[s], chosen_q[s - 1], chosen_q[s],
                                  step_bound[s - 1 + offset] if bounded else None))
                if edges and where.startswith("closed form"):
                    found = joined_closed_form(ik, positions, rotations, edges, int(check_depth))
                else:
                    found = [joined(ik, positions, rotations, *edge, int(check_depth)) for edge in edges]
                for key, verdict in zip(keys, found):
                    checked += 1
                    verdicts[key] = bool(verdict)
                    if not verdict:
                        rejected_count += 1
                        rejected.setdefault(key[0], set()).add(key[1:])
                        fresh += 1
            if fresh == 0:
                break
        if check_depth > 0 and plans > MAX_REPLANS:
            where += f"; the continuity check stopped after {MAX_REPLANS} plans, the last plan's new steps unchecked"
        q[layers] = chosen_q
        cont = np.asarray(robot.continuous, dtype=bool)
        if cont.any():  # unwrapped along the path (from q0's values when given)
            rows = q[layers]
            prev = start_q if start_q is not None else rows[0]
            for r in range(len(rows)):
                rows[r, cont] = prev[cont] + _actual(robot, rows[r] - prev)[cont]
                prev = rows[r]
            q[layers] = rows
        offset = start_q is not None
        if start_q is not None:
            d = np.abs(q[layers[0]] - start_q)
            over = np.flatnonzero(d > step_bound[0]) if step_bound is not None else np.array([], dtype=int)
            if over.size:
                switches.append(Switch(layers[0], tuple(int(x) for x in over), float(d.max()), "bound"))
        path = q[layers]
        d = np.abs(path[1:] - path[:-1])  # (steps, n)
        over = d > step_bound[offset:offset + len(d)] if step_bound is not None else np.zeros(d.shape, bool)
        broken = np.zeros(len(d), dtype=bool)  # steps whose chosen pair was found not continuous
        for (s, a, b), verdict in verdicts.items():
            if not verdict and chosen_base[s - 1] == a and chosen_base[s] == b:
                broken[s - 1] = True
        for s in (np.flatnonzero(over.any(axis=1) | broken) + 1).tolist():
            if over[s - 1].any():
                switches.append(Switch(layers[s], tuple(int(x) for x in np.flatnonzero(over[s - 1])),
                                       float(d[s - 1].max()), "bound"))
            else:
                switches.append(Switch(layers[s], (), float(d[s - 1].max()), "not continuous"))
    return q, switches, unreachable, node_counts, checked, rejected_count, plans, where


def _sigma_min(ik, q: np.ndarray, full: bool) -> np.ndarray:
    """(m,) smallest singular value of the task rows (6 for full poses, else 3) of the Jacobian at
    each row of q (m, n) at the IK's tool point (NaN rows give inf)."""
    robot = ik.robot
    rows = 6 if full else 3
    out = np.full(len(q), np.inf)
    ok = np.flatnonzero(np.all(np.isfinite(q), axis=1))
    for lo in range(0, ok.size, SIGMA_CHUNK):  # in pieces: memory stays bounded on a long path
        part = ok[lo:lo + SIGMA_CHUNK]
        J = jacobian_batch(robot, q[part], ik.options["tool"])[:, :rows]
        out[part] = np.linalg.svd(J, compute_uv=False)[:, -1]
    return out


SIGMA_CHUNK = 4096  # poses whose Jacobians are stacked at a time (_sigma_min)
