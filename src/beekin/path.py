"""Whole paths: each pose warm-started from the previous answer so the arm stays on one branch."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from . import _seeding, _validate
from .exceptions import InvalidInputError
from .result import IKResult, table_row
from .robot.limits import wrap_continuous
from .targets import stacked_targets


def joint_steps(robot, q: np.ndarray) -> np.ndarray:
    """Largest joint change between consecutive rows of q (m, n) -> (m,) (0 for the first row);
    continuous joints are compared after wrapping the difference to [-pi, pi)."""
    diff = np.diff(q, axis=0)
    if np.any(robot.continuous):
        wrapped = (diff + np.pi) % (2 * np.pi) - np.pi
        diff = np.where(robot.continuous, wrapped, diff)
    steps = np.zeros(len(q))
    if len(q) > 1:
        steps[1:] = np.abs(diff).max(axis=1)
    return steps


@dataclass(frozen=True, eq=False)
class PathResult:
    """Joint path for m poses.

    Attributes:
        q: (m, n) joint vectors; position_error: (m,) [m]; orientation_error: (m,) [rad] or None;
        success: (m,) bool, a pose fails when it misses a tolerance or its step exceeds max_step;
        steps: (m,) largest joint change from the previous pose [rad or m]; max_step: steps.max();
        failed_index: the first failing pose, or None; time_s: wall time [s];
        min_clearance: (m,) smallest signed distance [m] over the checked collision pairs at each
        pose (inf when no pair is checked), collision_free: (m,) bool (a colliding pose fails),
        first_collision: the first pose not collision-free, or None: the three None without a
        scene or self-collision checks.
        goal_errors: (m, G, 2) for an IK of goals, each goal's errors (position-like [m], angular
        [rad], NaN where it has none; see beekin.goals.GoalReport), goal_names (G,): None otherwise.
    """

    q: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray | None
    success: np.ndarray
    steps: np.ndarray
    max_step: float
    failed_index: int | None
    time_s: float
    solver: str
    robot: str
    min_clearance: np.ndarray | None = None
    collision_free: np.ndarray | None = None
    first_collision: int | None = None
    goal_errors: np.ndarray | None = None
    goal_names: tuple | None = None

    def __len__(self) -> int:
        return len(self.success)

    def __getitem__(self, i: int) -> IKResult:
        """The IKResult of pose i (see beekin.result.table_row: its q, errors, success and
        clearance; fun NaN, status converged or max_iterations, time_s the path's time shared out)."""
        return table_row(self, i, 0, self.time_s / max(len(self), 1),
                         f"pose {i} failed (a tolerance missed, a collision or a step above max_step; step "
                         f"{float(self.steps[i]):.3g})")

    @property
    def ok(self) -> bool:
        return self.failed_index is None


def run_path(ik, positions=None, orientations=None, *, poses=None, rpy=None, rotvec=None,
             quat_order: str | None = None, q0=None, max_step: float | None = None, seed=0,
             seed_offset: int = 0) -> PathResult:
    """beekin.IK.solve_path: m poses with the IK's robot, solver and options (see beekin.solve_path)."""
    if isinstance(seed_offset, bool) or not isinstance(seed_offset, (int, np.integer)) or seed_offset < 0:
        raise InvalidInputError(f"seed_offset must be an integer >= 0; got {seed_offset!r}")
    positions, rotations = stacked_targets(positions, orientations, poses=poses, rpy=rpy, rotvec=rotvec,
                                           quat_order=quat_order)
    template = ik.problem_at(positions[0], None if rotations is None else rotations[0])
    robot = template.robot
    max_step = _validate.as_positive(max_step, "max_step", optional=True)
    start_q = _validate.as_joint_vector(robot, q0, "q0", optional=True)
    seeds = _seeding.kernel_seeds(seed, len(positions), int(seed_offset))  # pose i: seeds[i], whichever route
    engine = ik.solver
    previous = None if start_q is None else wrap_continuous(robot, start_q)  # as Solver.solve's x0
    compiled = engine.follows_paths(template)
    if compiled:  # one pose first: the kernel compiled or loaded before the clock starts
        engine.path_search(template, positions[:1], None if rotations is None else rotations[:1], seeds[:1], previous)
    start = time.perf_counter()
    if compiled:
        q, pos_err, rot_err, success, _ = engine.path_search(template, positions, rotations, seeds, previous)
    else:
        q, pos_err, rot_err, success = _per_pose(engine, template, positions, rotations, seeds, previous)
    elapsed = time.perf_counter() - start
    steps = joint_steps(robot, q)
    if start_q is not None:
        steps[0] = joint_steps(robot, np.vstack([start_q, q[:1]]))[1]
    if max_step is not None:
        success &= steps <= max_step
    clearance = free = first_collision = None
    if template.checks_collisions:
        clearance = template.min_clearances(q)
        free = clearance >= template.record.collision.margin
        success &= free
        hits = np.flatnonzero(~free)
        first_collision = int(hits[0]) if hits.size else None
    failures = np.flatnonzero(~success)
    return PathResult(q, pos_err, rot_err, success, steps, float(steps.max()),
                      int(failures[0]) if failures.size else None, elapsed, engine.name, robot.name,
                      clearance, free, first_collision)


def _per_pose(engine, template, positions, rotations, seeds, previous):
    """One `solve_seeded` per pose, x0 = the previous answer (solvers without a path kernel); each
    pose's problem is the template retargeted, so q_ref, weights, tool point and tolerances carry over."""
    robot = template.robot
    m = len(positions)
    q = np.empty((m, robot.dof))
    pos_err = np.empty(m)
    rot_err = None if rotations is None else np.empty(m)
    success = np.empty(m, dtype=bool)
    engine.warm_up(template)  # compile / load
    for i in range(m):
        problem = template.aimed_at(positions[i], None if rotations is None else rotations[i])
        result = engine.solve_seeded(problem, int(seeds[i]), x0=previous)
        q[i], pos_err[i], success[i] = result.q, result.position_error, result.success
        if rot_err is not None:
            rot_err[i] = result.orientation_error
        previous = result.q
    return q, pos_err, rot_err, success
