"""A redundant arm's self-motion, sampled: one joint (the free joint) swept over its range, the
remaining 6-joint chain solved at each sample, the samples linked into continuous branches.

At each value of the free joint the arm is a 6R chain (the joint locked into the fixed transforms
around it). When that chain has a closed-form decomposition (beekin.kinematics.decompose: e.g. the
KUKA iiwa with joint 3 locked, or the Panda with joint 7 locked, read from the tool back), every
branch is listed by the closed form at every sample; otherwise the 6 remaining joints are found by
Newton steps from the previous sample's solutions (warm-started), with a few fresh starts per
sample to catch branches that appear. Neighbouring samples are linked by a minimum-cost assignment
(scipy.optimize.linear_sum_assignment) of wrapped max-norm joint distances; a branch whose nearest
continuation is further than `jump` ends and a new one begins.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels.families import SEARCH_FAMILIES
from .._kernels.newton import newton_pose
from ..exceptions import InvalidInputError, RobotModelError
from ..kinematics.decompose import (_FLIP_Z, ANGLE_TOL, LENGTH_TOL, Decomposition, branch_distance, decompose_frames,
                                    invert_pose, joint_frames, nearest_copies)
from ..robot.model import REVOLUTE, Robot
from ..robot.transforms import rot_z, trans
from .analytic import CHECK_TOL, kernel_args, solve_with

FRESH_STARTS = 8  # random Newton starts per sample on the numerical route (the first sample: 16 x this)


@dataclass(frozen=True)
class Sweep:
    """The sampled self-motion of one tool pose.

    free_joint: the swept joint (0-based); interval: (low, high) [rad or m] it was swept over;
    values: (m,) its samples; method: how the other joints were found ("closed form: <family>" or
    "numerical, warm-started"); branches: one (k_b, n) array [rad or m] per branch, the solutions of
    consecutive samples along it; samples: one (k_b,) int array per branch, their sample indices.
    """

    free_joint: int
    interval: tuple[float, float]
    values: np.ndarray
    method: str
    branches: list
    samples: list


def locked_frames(frames: np.ndarray, tool: np.ndarray, joint_type: int, k: int, value: float):
    """The 6-joint chain left when joint k (0-based) of the chain with joint frames frames (n, 4, 4)
    and tool pose tool (4, 4) [m] at q = 0 is fixed at value [rad or m]: in product-of-exponentials
    form the joints after k move rigidly with joint k's motion E. Returns its frames (n-1, 4, 4) and
    tool pose (4, 4)."""
    motion = rot_z(value) if joint_type == REVOLUTE else trans(z=value)
    E = frames[k] @ motion @ invert_pose(frames[k])
    return np.concatenate([frames[:k], E @ frames[k + 1:]]), E @ tool


def sweep_values(robot: Robot, k: int, samples: int) -> np.ndarray:
    """(samples,) values of joint k over its range; a continuous joint's turn without its end."""
    lo, hi = float(robot.lower[k]), float(robot.upper[k])
    if robot.continuous[k]:
        return np.linspace(-np.pi, np.pi, samples, endpoint=False)
    return np.linspace(lo, hi, samples)


def sweep(robot: Robot, T: np.ndarray, free_joint: int, samples: int, *, seed: int = 0,
          jump: float | None = None) -> Sweep:
    """Sample the self-motion of the flange pose T (4, 4) [m] of a 7-joint `robot` by sweeping
    joint free_joint over its range in `samples` steps (see the module). Every returned configuration
    reproduces T by forward kinematics to CHECK_TOL and lies within the limits. jump [rad or m]: the
    largest step between neighbouring samples of one branch (default 0.5 or 8 sample spacings)."""
    n = robot.dof
    if n != 7:
        raise InvalidInputError(f"free_joint applies to an arm with 7 joints (one beyond a full pose); {robot.name} has {n}")
    if not 0 <= free_joint < n:
        raise InvalidInputError(f"free_joint must be a joint index 0..{n - 1} of {robot.name}; got {free_joint}")
    values = sweep_values(robot, free_joint, samples)
    spacing = float(values[1] - values[0]) if samples > 1 else 0.0
    jump = max(0.5, 8.0 * spacing) if jump is None else float(jump)
    frames, tool = joint_frames(robot)
    keep = [j for j in range(n) if j != free_joint]
    lower = np.ascontiguousarray(np.asarray(robot.lower, dtype=float)[keep])
    upper = np.ascontiguousarray(np.asarray(robot.upper, dtype=float)[keep])
    types = np.ascontiguousarray(np.asarray(robot.joint_types)[keep])
    closed = bool(np.all(types == REVOLUTE))
    T = np.ascontiguousarray(T, dtype=np.float64)
    rng = np.random.default_rng(seed)
    F, tools = locked_all(frames, tool, int(robot.joint_types[free_joint]), free_joint, values)
    pres, tips = packed_all(F, tools)
    followed = None
    if closed:  # the decomposition at the first sample, followed along the sweep (_Followed)
        try:
            d = decompose_frames(robot.name, F[0], tools[0])
        except RobotModelError:
            closed = False  # no family at the first sample: numerical throughout
        else:
            followed = _Followed.of(d, F, tools, pres, tips, lower, upper, types)
    per_sample: list[np.ndarray] = []
    previous = np.empty((0, n - 1))
    method = None
    for j, v in enumerate(values):
        sols = None
        if closed:
            args = followed.args(j) if followed is not None else None
            if args is None:  # the family's coincidences do not hold here: classified afresh
                try:
                    d = decompose_frames(robot.name, F[j], tools[j])
                except RobotModelError:
                    d = None
                else:
                    args = kernel_args(d, lower, upper, pres[j], tips[j], types)
            else:
                d = followed.first
            if args is not None:
                sols = solve_with(args, T)
                kind = "1-D search" if d.family in SEARCH_FAMILIES else "closed form"
                method = method or f"{kind}: {d.name}"
        if sols is None:
            sols = _newton_solutions(pres[j], tips[j], types, lower, upper, T, previous, rng,
                                     FRESH_STARTS * (16 if j == 0 else 1))
        previous = sols
        per_sample.append(np.insert(sols, free_joint, v, axis=1) if len(sols) else np.empty((0, n)))
    if method is None:
        method = "numerical, warm-started"
    branches, idx = _link(robot, per_sample, jump)
    return Sweep(free_joint, (float(values[0]), float(values[-1])), values, method, branches, idx)


def locked_all(frames: np.ndarray, tool: np.ndarray, joint_type: int, k: int, values: np.ndarray):
    """locked_frames at every value (m,) [rad or m] at once: frames (m, n-1, 4, 4) and tool poses
    (m, 4, 4) [m] of the locked chains."""
    m = len(values)
    motion = np.tile(np.eye(4), (m, 1, 1))
    if joint_type == REVOLUTE:
        c, s = np.cos(values), np.sin(values)
        motion[:, 0, 0], motion[:, 0, 1], motion[:, 1, 0], motion[:, 1, 1] = c, -s, s, c
    else:
        motion[:, 2, 3] = values
    E = frames[k] @ motion @ invert_pose(frames[k])
    n = frames.shape[0]
    F = np.empty((m, n - 1, 4, 4))
    F[:, :k] = frames[:k]
    F[:, k:] = E[:, None] @ frames[k + 1:]
    return F, E @ tool


def packed_all(F: np.ndarray, tools: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """packed_from_frames of m chains at once: frames F (m, n, 4, 4), tool poses (m, 4, 4) [m] ->
    pre (m, n, 4, 4), tip (m, 4, 4), each C-contiguous."""
    R = F[..., :3, :3]
    inv = np.zeros_like(F)
    inv[..., :3, :3] = R.swapaxes(-1, -2)
    inv[..., :3, 3] = -np.einsum("...ji,...j->...i", R, F[..., :3, 3])
    inv[..., 3, 3] = 1.0
    pre = np.concatenate([F[:, :1], inv[:, :-1] @ F[:, 1:]], axis=1)
    return np.ascontiguousarray(pre), np.ascontiguousarray(inv[:, -1] @ tools)


def _inverse_all(T: np.ndarray) -> np.ndarray:
    """invert_pose of m transforms T (m, 4, 4) at once."""
    out = np.zeros_like(T)
    R = T[:, :3, :3].swapaxes(-1, -2)
    out[:, :3, :3] = R
    out[:, :3, 3] = -np.einsum("mij,mj->mi", R, T[:, :3, 3])
    out[:, 3, 3] = 1.0
    return out


def _line_pattern(A: np.ndarray, O: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """(m, 20) bool: for m chains of 6 axes A (m, 6, 3) [-] (unit) through points O (m, 6, 3) [m],
    which of the 15 pairs of axes are parallel and which of the 5 consecutive pairs meet (the
    tests and tolerances of beekin.kinematics.decompose, scale (m,) [m] its length scale)."""
    i, j = np.triu_indices(6, 1)
    cross = np.linalg.norm(np.cross(A[:, i], A[:, j]), axis=-1)
    parallel = cross < ANGLE_TOL
    c = np.cross(A[:, :-1], A[:, 1:])
    s = np.linalg.norm(c, axis=-1)
    gap = np.abs(np.einsum("mij,mij->mi", O[:, 1:] - O[:, :-1], c)) / np.maximum(s, 1e-300)
    meet = (s >= ANGLE_TOL) & (gap <= LENGTH_TOL * scale[:, None])
    return np.concatenate([parallel, meet], axis=1)


@dataclass(frozen=True, eq=False)
class _Followed:
    """A locked chain's closed-form decomposition found once, at the first sample, and carried along
    the sweep instead of classifying the chain again at every sample (which cost most of a sample).

    Each of the decomposition's points lies on its axis (a point where two axes meet lies on both);
    every axis is a z axis of the (possibly reversed) chain's joint frames, which the free joint
    moves rigidly. So at another sample each point is the same distance along its axis from the
    frame's origin, each axis the frame's z axis (with the sign and the parallel group's shared
    direction of the first sample), the tool rotation the chain's own. The family's coincidences
    are then checked at every sample: the points that coincided (P[i] = 0) still do within the
    decomposition's length tolerance, and the same pairs of axes are parallel and the same
    consecutive pairs meet; where not, args() gives None and the sample is classified afresh.
    Every closed-form solution is FK-checked on the sample's packed chain by the kernel as before.

    first: the Decomposition at the first sample; H (m, 6, 3), P (m, 7, 3), rt0 (m, 3, 3): the
    decomposition's geometry at each of the m samples; ok (m,) bool: where it holds; fixed: the
    kernel arguments other than the geometry (limits, packed chain, joint types, reversed)."""

    first: Decomposition
    H: np.ndarray
    P: np.ndarray
    rt0: np.ndarray
    ok: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    pre: np.ndarray
    tip: np.ndarray
    types: np.ndarray

    @classmethod
    def of(cls, d: Decomposition, F: np.ndarray, tools: np.ndarray, pres: np.ndarray, tips: np.ndarray,
           lower: np.ndarray, upper: np.ndarray, types: np.ndarray) -> "_Followed | None":
        """d found at sample 0 of the locked chains F (m, 6, 4, 4), tools (m, 4, 4), packed pres
        (m, 6, 4, 4), tips (m, 4, 4) with limits lower, upper (6,) and joint types (6,); None when
        d's points or axes cannot be read as lying on the chain's axes (never for the families of
        beekin.kinematics.decompose: then every sample is classified afresh)."""
        if d.reversed:  # the chain read from the tool back, in the frame of its tool at q = 0
            inv = _inverse_all(tools)
            G = inv[:, None] @ F[:, ::-1] @ _FLIP_Z
            tool_frame = inv
            pre, tip = packed_all(G, inv)
            lower, upper, types = (np.ascontiguousarray(x[::-1]) for x in (lower, upper, types))
        else:
            G, tool_frame, pre, tip = F, tools, pres, tips
        A = G[:, :, :3, 2] / np.linalg.norm(G[:, :, :3, 2], axis=-1, keepdims=True)
        O = G[:, :, :3, 3]
        scale = np.maximum(1.0, np.maximum(np.abs(O).max(axis=(1, 2)), np.abs(tool_frame[:, :3, 3]).max(axis=1)))
        points = np.cumsum(d.P[:6], axis=0)
        along = np.einsum("ij,ij->i", points - O[0], A[0])
        off_axis = np.abs(O[0] + along[:, None] * A[0] - points).max()
        if off_axis > LENGTH_TOL * scale[0] or np.abs(d.rt0 - tool_frame[0, :3, :3]).max() > 1e-9:
            return None
        merged = np.array([i > 0 and not d.P[i].any() for i in range(6)])
        H = A.copy()
        axis_ok = np.ones(len(F), dtype=bool)
        for i in range(6):
            lead = next((j for j in range(i) if np.array_equal(np.abs(d.H[i]), np.abs(d.H[j]))
                         and abs(abs(float(d.H[i] @ d.H[j])) - 1.0) < 1e-12), None)
            if lead is None:
                sign = 1.0 if float(d.H[i] @ A[0, i]) > 0 else -1.0
                if np.abs(d.H[i] - sign * A[0, i]).max() > 1e-9:
                    return None
                H[:, i] = sign * A[:, i]
            else:  # a parallel group's member: its shared direction, as the classifier set it
                sign = float(np.sign(d.H[i] @ d.H[lead]))
                H[:, i] = sign * H[:, lead]
                axis_ok &= np.linalg.norm(np.cross(A[:, i], A[:, lead]), axis=-1) < ANGLE_TOL
        p = O + along[None, :, None] * A
        for i in range(1, 6):
            if merged[i]:
                axis_ok &= np.linalg.norm(p[:, i] - p[:, i - 1], axis=-1) < LENGTH_TOL * scale
                p[:, i] = p[:, i - 1]
        P = np.empty((len(F), 7, 3))
        P[:, 0] = p[:, 0]
        P[:, 1:6] = p[:, 1:] - p[:, :-1]
        P[:, 6] = tool_frame[:, :3, 3] - p[:, 5]
        pattern = _line_pattern(A, O, scale)
        ok = axis_ok & np.all(pattern == pattern[0], axis=1)
        return cls(d, np.ascontiguousarray(H), P, np.ascontiguousarray(tool_frame[:, :3, :3]), ok, lower, upper,
                   pre, tip, types)

    def args(self, j: int):
        """The closed-form kernel's arguments (solvers.analytic.kernel_args) at sample j, or None."""
        if not self.ok[j]:
            return None
        d = self.first
        return (d.family, self.H[j], self.P[j], d.signs, self.rt0[j], self.lower, self.upper, self.pre[j],
                self.tip[j], self.types, d.reversed)


def _newton_solutions(pre, tip, types, lower, upper, T, starts: np.ndarray, rng, fresh: int) -> np.ndarray:
    """Distinct solutions (k, 6) [rad or m] of T for the 6-joint packed chain (pre, tip, types) with
    limits lower, upper, found by Newton steps from each row of starts and from `fresh` uniform
    random configurations."""
    point_last = np.ascontiguousarray(tip[:3, 3])
    trial = np.vstack([starts, lower + rng.random((fresh, len(lower))) * (upper - lower)])
    found: list[np.ndarray] = []
    for q0 in trial:
        q = np.array(q0, dtype=np.float64)
        err = newton_pose(pre, tip, types, point_last, q, T, lower, upper, 60)
        if err <= CHECK_TOL and all(np.abs(q - f).max() > 1e-6 for f in found):
            found.append(q)
    return np.array(found).reshape(-1, len(lower))


def _link(robot: Robot, per_sample: list, jump: float):
    """Branches (arrays of consecutive samples' configurations) linking per_sample[j] (k_j, n) to
    per_sample[j + 1] by a minimum-cost assignment with steps <= jump."""
    branches: list[list] = []
    indices: list[list] = []
    active: list[int] = []  # branch ids continued from the previous sample
    for j, qs in enumerate(per_sample):
        taken = np.zeros(len(qs), dtype=bool)
        still: list[int] = []
        if active and len(qs):
            last = np.array([branches[b][-1] for b in active])
            cost = branch_distance(robot, qs[None, :, :], last[:, None, :])  # (active, k_j)
            from scipy.optimize import linear_sum_assignment  # (scipy.optimize: 0.5 s to import, needed here only)

            rows, cols = linear_sum_assignment(cost)
            for r, c in zip(rows, cols):
                if cost[r, c] <= jump:
                    b = active[r]
                    branches[b].append(nearest_copies(robot, qs[c:c + 1], branches[b][-1])[0])
                    indices[b].append(j)
                    taken[c] = True
                    still.append(b)
        for c in np.flatnonzero(~taken):
            branches.append([qs[c]])
            indices.append([j])
            still.append(len(branches) - 1)
        active = still
    order = sorted(range(len(branches)), key=lambda b: (-len(branches[b]), indices[b][0]))
    return ([np.array(branches[b]) for b in order], [np.array(indices[b], dtype=int) for b in order])
