"""The free functions: beekin.solve, solve_all, solve_batch and solve_path, each one line: the
beekin.IK of its options (from ik.cached, keyed by the options' values) and that IK's method; and
solve_all_batch, every solution of many targets in one table."""

from __future__ import annotations

import os
from typing import Callable


from . import _validate
from .exceptions import InvalidInputError

from .batch import BatchResult
from .ik import cached
from .multi import SolutionTable, Solutions, solution_table
from .targets import stacked_targets
from .path import PathResult
from .result import IKResult


def solve(robot, position=None, *, orientation=None, pose=None, rpy=None, rotvec=None, quat_order: str | None = None,
          tool=None, solver: str = "hybrid", seed=None, tol: float = 1e-6,
          rot_tol: float = 1e-6, orientation_weight: float = 0.1, position_weight: float = 1.0,
          x0=None, q_ref=None, posture_weight: float = 0.0, limit_margin_weight: float = 0.0,
          scene=None, self_collision: bool = False, geometry=None, **params) -> IKResult:
    """Solve inverse kinematics for one position (or full-pose) target (the one-off shortcut of
    ``beekin.IK(robot, ...).solve(...)``: the IK of these options is built once and kept in a bounded
    cache, so repeated calls cost what ik.solve costs).

    Args:
        robot: a Robot, a built-in name ("puma560", ...) or a robot file.
        position: (3,) target [m] in the world frame, or a (4, 4) homogeneous transform [m] (the
            full pose; the same as ``pose=``), or a (position, orientation) pair.
        orientation: optional target orientation of the tool frame: a (3, 3) rotation matrix, a (4,)
            unit quaternion in `quat_order` (which must be stated: "wxyz" or "xyzw" as ROS and scipy) or a
            scipy Rotation; a quaternion or matrix within 1e-3 of valid is normalised, anything
            further is refused. Three numbers are refused here: name their kind with ``rpy=`` or ``rotvec=``.
        pose: (4, 4) homogeneous transform [m] of the target (instead of position and orientation).
        rpy: (3,) roll, pitch, yaw [rad], ``R = RotZ(yaw) RotY(pitch) RotX(roll)``; rotvec: (3,)
            rotation vector [rad] (axis times angle); each instead of `orientation`.
        tool: (3,) optional tool point (xs, ys, zs) [m] in the tool frame (the paper's).
        solver: registry name (see beekin.solver_names()).
        seed: int >= 0, numpy Generator or None; the same int gives bit-identical results, and the
            same answer as target 0 of beekin.solve_batch with that seed.
        tol: position tolerance [m] for `success`; rot_tol: orientation tolerance [rad].
        orientation_weight, position_weight: the objective is position_error + (orientation_weight /
            position_weight) * orientation_error [m]; only the ratio matters [m/rad].
        x0: (n,) optional starting configuration (seeds one food source / the initial point).
        q_ref, posture_weight, limit_margin_weight: secondary goals (see IKProblem.create).
        scene: obstacles (a beekin.Scene or a scene file path); self_collision: check the robot
            against itself; geometry: the robot's collision shapes (a RobotGeometry; default the
            URDF's <collision> elements). With either check on, `success` needs `collision_free`.
        **params: the solver's hyper-parameters (e.g. mcn=150, mr=0.9, time_limit=0.5).
    """
    return cached(robot, solver, tol, rot_tol, orientation_weight, position_weight, tool, q_ref, posture_weight,
                  limit_margin_weight, scene, self_collision, geometry, params).solve(
        position, orientation, pose=pose, rpy=rpy, rotvec=rotvec, quat_order=quat_order, x0=x0, seed=seed)


def solve_all(robot, position=None, *, orientation=None, pose=None, rpy=None, rotvec=None,
              quat_order: str | None = None, solver: str = "hybrid", max_solutions: int | None = None,
              tool=None, seed=None, tol: float = 1e-6, rot_tol: float = 1e-6, distinct_tol: float = 1e-3,
              attempts: int | None = None, patience: int | None = None, starts: int | None = None, q_ref=None,
              posture_weight: float = 0.0,
              limit_margin_weight: float = 0.0, orientation_weight: float = 0.1, position_weight: float = 1.0,
              x0=None, joint_weights=None, copies: bool = False, scene=None, self_collision: bool = False,
              geometry=None, collision_free_only: bool = False, free_joint: int | None = None, samples: int = 64,
              **params) -> Solutions:
    """Every distinct IK solution (branch) of one target.

    A solver that lists its branches itself (the closed-form "analytic" solver: one kernel call,
    every branch FK-checked) gives the complete list. The hybrid solver, on a target with as many
    joints as dimensions (no collision checks, no secondary goals) and with neither `attempts` nor
    `patience` given, runs Levenberg-Marquardt descents from configurations spread over the limits
    (a randomly shifted Sobol sequence drawn from the seed) in one compiled call, joints whose
    limits span a whole turn descended through their limits and wrapped back into them, and keeps
    each success more than `distinct_tol` [rad or m] (max-norm, continuous joints and joints
    spanning a turn wrapped) from every branch kept; it runs at least SPREAD_FIRST (192) starts and
    stops once the later half of the starts run found no new branch, every branch found was
    reached by at least two descents and at least 16 descents succeeded (or, with none
    successful, after 768 starts), or at `starts`; the result's `starts` says how many ran, and
    stopping at `starts` before that is reported in `warning` (more may exist). Any other solver (or the
    hybrid given `attempts` or `patience`) runs up to `attempts` times (default 100), attempt i
    seeded by `beekin._seeding.kernel_seeds(seed, attempts)[i]` and started from a uniform random
    configuration drawn from that seed, keeping each distinct successful answer likewise; it stops
    after `patience` attempts in a row (default 30) find nothing new, at `max_solutions`, or after
    `attempts`; reaching a stated max_solutions or attempts is reported in the result's `warning`,
    as is a redundant arm's continuous family. On an arm within a tolerance of a closed-form family
    (a calibrated arm: beekin.solvers.nominal), the "analytic" solver and the hybrid (where its
    spread search would run) list the nominal chain's closed-form branches polished on the true
    chain, the spread search filling in where a branch did not converge or the pose is degenerate
    (the result's `route`, `unconverged` and `warning` say so).

    Args:
        robot: a Robot or a built-in name. position: (3,) target [m] or a (4, 4) pose.
        orientation, pose, rpy, rotvec, quat_order: the target orientation, as in beekin.solve (a
            (3, 3) matrix or a (4,) quaternion in quat_order; three numbers only as rpy= or rotvec=).
        max_solutions: at most this many branches (>= 1), or None for all found.
        starts: the spread search's largest number of descents (default SPREAD_STARTS = 2048; it
            runs at least min(starts, 192) and stops as said above).
        attempts, patience: the repeated-solve search's budget (see above).
        q_ref, x0: (n,) reference posture [rad or m]; when either is given (q_ref first) the branches are
            ordered by weighted joint distance to it (TRAC-IK's "Distance" mode) and each is shown by its
            in-limit copy nearest it; else in branch order (the closed form's), each branch's copy nearest
            the middle of the limits. q_ref is also the objective's preferred posture when posture_weight > 0.
        joint_weights: (n,) weights of the distance (default 1).
        copies: True lists every in-limit 2 pi copy as its own entry (after its branch's representative).
        tol, rot_tol, tool, posture_weight, limit_margin_weight, orientation_weight, position_weight:
            as beekin.solve.
        scene, self_collision, geometry: collision checks as beekin.solve. Every branch that reaches
            the target is listed then, each with its collision_free and min_clearance (success needs
            collision_free), the collision-free ones first (each group in the order above);
            collision_free_only=True lists only those.
        free_joint, samples: for a 7-joint arm and a full pose, sweep joint free_joint (0-based) over
            its range in `samples` steps (2 to 20,000) and solve the other six at each (in closed form where
            their chain has a decomposition, else by Newton steps warm-started along the sweep;
            `solver` and its parameters are not used): the result samples the continuous family,
            says so in `warning` and `sweep`, and lists each continuous branch's samples in order.
        **params: the solver's hyper-parameters.
    Returns:
        Solutions (a list of IKResult, see there); when nothing met the tolerances, a one-element list
        with the best attempt (success False).
    """
    return cached(robot, solver, tol, rot_tol, orientation_weight, position_weight, tool, q_ref, posture_weight,
                  limit_margin_weight, scene, self_collision, geometry, params).solve_all(
        position, orientation, pose=pose, rpy=rpy, rotvec=rotvec, quat_order=quat_order, x0=x0, seed=seed,
        max_solutions=max_solutions, distinct_tol=distinct_tol, attempts=attempts, patience=patience, starts=starts,
        joint_weights=joint_weights, copies=copies, collision_free_only=collision_free_only, free_joint=free_joint,
        samples=samples)


def solve_batch(robot, positions=None, orientations=None, *, poses=None, rpy=None, rotvec=None,
                quat_order: str | None = None, solver: str = "hybrid", seed=None,
                workers: int | None = None, tol: float = 1e-6, rot_tol: float = 1e-6, tool=None,
                orientation_weight: float = 0.1, position_weight: float = 1.0, q_ref=None,
                posture_weight: float = 0.0, limit_margin_weight: float = 0.0,
                progress: Callable[[int], None] | None = None, seed_offset: int = 0, scheduler=None,
                chunk_size: int | None = None, scene=None, self_collision: bool = False, geometry=None,
                x0=None, **params) -> BatchResult:
    """Solve m targets: positions (m, 3) [m], orientations None, (m, 3, 3) or (m, 4) quaternions in
    `quat_order` ("wxyz" or "xyzw", which must be stated); or poses (m, 4, 4) [m] (as `positions` or ``poses=``); or
    ``rpy=`` (m, 3) roll, pitch, yaw [rad] or ``rotvec=`` (m, 3) rotation vectors [rad] ((m, 3)
    `orientations` are refused: the kind must be named).

    Every option means what it means in beekin.solve (tool point, tolerances, weights, q_ref, the
    collision checks scene / self_collision / geometry, and the solver's hyper-parameters,
    time_limit included) and applies to every target; with collision checks each row carries
    min_clearance and collision_free, and success needs collision_free; orientations follow
    the same rule (within 1e-3 of valid: normalised; further: refused, naming the 0-based row).
    Target i is seeded by `beekin._seeding.kernel_seeds(seed, m)[i]` (row 0 therefore gets the
    answer of `beekin.solve(robot, positions[0], ..., seed=seed)`), so the answers depend on the
    seed alone, never on `workers` (threads; default all cores, at most NUMBA_NUM_THREADS). Solvers with a compiled batch kernel (`Solver.batch_search`; the hybrid
    has one) solve all targets in one numba prange loop, the others run one `solve_seeded` per target
    on a thread pool. `progress(k)` is called with the number of targets finished in each chunk. In
    the compiled route time_s holds the amortised time total_time_s / m (the kernel does not time
    single targets).

    `x0` (n,) [rad or m]: one joint-state seed, the start of every target's search (as `x0` of
    beekin.solve, so row i gets the answer of ``beekin.solve(..., x0=x0)`` with row i's seed).

    `seed_offset` k numbers the targets from k: target i gets the kernel seed of target k + i, so
    a table solved in chunks (chunk starting at row k, seed_offset=k) gives the answers of one call.
    `scheduler="tcp://HOST:PORT"` splits the targets into chunks of `chunk_size` (default: about
    4 per worker) and solves them on that Dask cluster (the `cluster` extra); the answers are those
    of a local run with the same seed, and a chunk lost with its worker is run again by Dask. An
    address where no Dask scheduler answers is an InvalidInputError within 10 s; a cluster left
    without any worker for beekin._cluster.NO_WORKER_S (30) seconds is a beekin.exceptions.ClusterError.
    `scheduler` may also be a connected ``distributed.Client`` (from `connect_scheduler`): calls that
    solve a table piece by piece then share one connection (the caller closes it); an address
    connects per call.
    """
    return cached(robot, solver, tol, rot_tol, orientation_weight, position_weight, tool, q_ref, posture_weight,
                  limit_margin_weight, scene, self_collision, geometry, params).solve_batch(
        positions, orientations, poses=poses, rpy=rpy, rotvec=rotvec, quat_order=quat_order, seed=seed,
        workers=workers, progress=progress, seed_offset=seed_offset, scheduler=scheduler, chunk_size=chunk_size,
        x0=x0)


def solve_path(robot, positions=None, orientations=None, *, poses=None, rpy=None, rotvec=None,
               quat_order: str | None = None, q0=None, max_step: float | None = None,
               solver: str = "hybrid", seed=0, tol: float = 1e-6, rot_tol: float = 1e-6, tool=None,
               orientation_weight: float = 0.1, position_weight: float = 1.0, q_ref=None,
               posture_weight: float = 0.0, limit_margin_weight: float = 0.0, seed_offset: int = 0,
               scene=None, self_collision: bool = False, geometry=None, **params) -> PathResult:
    """Follow a path of poses: positions (m, 3) [m], orientations None, (m, 3, 3) or (m, 4)
    quaternions in `quat_order`; or poses (m, 4, 4), ``rpy=`` or ``rotvec=`` (m, 3), as solve_batch.

    Pose 0 starts from q0 (n,) when given (else from the solver's own search); pose i > 0 starts
    from the answer at pose i - 1. A step larger than `max_step` [rad or m] counts as a jump and
    fails that pose. Every other option means what it means in beekin.solve and applies to every
    pose; pose i is seeded by `beekin._seeding.kernel_seeds(seed, m)[i]` (the default seed 0 makes
    a path reproducible). `seed_offset` k numbers the poses from k (pose i gets the seed of pose
    k + i): a long path solved in pieces, each piece's q0 the last answer of the one before and its
    seed_offset the number of poses before it, gives the answers of one call.

    With collision checks (scene, self_collision, geometry as in beekin.solve) every pose is solved
    with the obstacles in its objective, keeps the clearance where it can (a warm start that ends in
    collision is searched further), and carries min_clearance and collision_free; the first pose
    that is not collision-free is reported as first_collision (and fails).
    """
    return cached(robot, solver, tol, rot_tol, orientation_weight, position_weight, tool, q_ref, posture_weight,
                  limit_margin_weight, scene, self_collision, geometry, params).solve_path(
        positions, orientations, poses=poses, rpy=rpy, rotvec=rotvec, quat_order=quat_order, q0=q0,
        max_step=max_step, seed=seed, seed_offset=seed_offset)


def plan_path(robot, positions=None, orientations=None, *, poses=None, rpy=None, rotvec=None,
              quat_order: str | None = None, q0=None, times=None, max_joint_speed=None, max_step=None, weights=None,
              check_depth: int = 2, singular_tol: float = 1e-3, free_joint: int | None = None, samples: int = 32,
              window: int | None = None, solver: str = "hybrid", seed=0, tol: float = 1e-6, rot_tol: float = 1e-6, tool=None,
              orientation_weight: float = 0.1, position_weight: float = 1.0, q_ref=None, posture_weight: float = 0.0,
              limit_margin_weight: float = 0.0, scene=None, self_collision: bool = False, geometry=None, **params):
    """Plan a path of poses across every solution -> beekin.planning.PathPlan (targets as solve_path).

    Every pose's solutions (the closed form's branches, solve_all's searches, or for a 7-joint arm
    `samples` values of its free joint `free_joint`, by default the one whose locked chain, solved in
    closed form, has the most solutions at pose 0, beside warm-started tracks), with their in-limit
    2 pi copies, and the path through them with the fewest switches
    (steps above the bound), then the least travel sum_j weights_j |dq_j| [rad or m]. The bound of a
    step: max_step [rad or m] (a number or (n,)), and/or max_joint_speed (n,) [rad/s] times the step's
    duration from times (m,) [s]; none: every step allowed. q0 (n,): where the arm starts (its step to
    pose 0 bounded as the first step). Each chosen step within its bound is bisected `check_depth`
    levels (interpolated poses solved warm-started; a pair that does not join counts as a switch and
    the path is planned again); poses with sigma_min of the Jacobian below singular_tol are flagged.
    window: plan at most this many poses at a time (plus window // 4 of look-ahead, each window held
    to the last configuration of the one before): memory bounded by the window, not the path.

    With collision checks (scene, self_collision, geometry as in beekin.solve) a solution that
    collides is no node of the graph, and the interpolated poses of the continuity check are solved
    clear too; the plan's min_clearance (m,) [m] holds each pose's clearance. The posture goals
    (q_ref, posture_weight, limit_margin_weight) are refused with an InvalidInputError: the plan
    chooses among every solution by joint travel (weights, q0).
    """
    return cached(robot, solver, tol, rot_tol, orientation_weight, position_weight, tool, q_ref, posture_weight,
                  limit_margin_weight, scene, self_collision, geometry, params).plan_path(
        positions, orientations, poses=poses, rpy=rpy, rotvec=rotvec, quat_order=quat_order, q0=q0, times=times,
        max_joint_speed=max_joint_speed, max_step=max_step, weights=weights, check_depth=check_depth,
        singular_tol=singular_tol, free_joint=free_joint, samples=samples, seed=seed, window=window)


_IK_OPTIONS = ("q_ref", "posture_weight", "limit_margin_weight", "scene", "self_collision", "geometry")
_SOLVE_ALL_OPTIONS = ("x0", "max_solutions", "distinct_tol", "attempts", "patience", "starts", "joint_weights",
                      "copies", "collision_free_only", "free_joint", "samples")


def solve_all_batch(robot, positions=None, orientations=None, *, poses=None, rpy=None, rotvec=None,
                    quat_order: str | None = None, solver: str = "analytic", workers: int | None = None, seed=None,
                    tol: float = 1e-6, rot_tol: float = 1e-6, tool=None, orientation_weight: float = 0.1,
                    position_weight: float = 1.0, **options) -> SolutionTable:
    """beekin.solve_all for each of m targets, in one SolutionTable (long format).

    Targets as beekin.solve_batch: positions (m, 3) [m] with orientations (m, 3, 3) or (m, 4)
    quaternions in `quat_order`, or poses (m, 4, 4), or ``rpy=`` / ``rotvec=`` (m, 3) [rad]. A
    closed-form solver (solver "analytic") solves every target in one compiled parallel call
    (`workers` threads, default all cores); entries equal solve_all's target by target, in its
    order (branch order, each branch's copy nearest the middle of the limits). On a calibrated
    (near-decomposable) arm that call is the nominal closed form, polished, and the targets where
    solve_all's spread search fills in (docs/robots.md) are solved by solve_all one by one, with
    `seed`, their entries and warnings in the table; `complete` is then False. Any other solver,
    or any further solve_all option in `options` (max_solutions, q_ref, x0, attempts, ...), runs
    solve_all target by target with that seed and those options.
    """
    positions, rotations = stacked_targets(positions, orientations, poses=poses, rpy=rpy, rotvec=rotvec,
                                           quat_order=quat_order)
    workers = (os.cpu_count() or 1) if workers is None else _validate.as_count(workers, "workers", error=InvalidInputError)
    shared = {k: options.pop(k) for k in _IK_OPTIONS if k in options}  # the IK's own options
    params = {k: options.pop(k) for k in list(options) if k not in _SOLVE_ALL_OPTIONS}  # the solver's
    ik = cached(robot, solver, tol, rot_tol, orientation_weight, position_weight, tool, params=params, **shared)
    return solution_table(ik, positions, rotations, seed=seed, workers=workers,
                          one_call=not options and not shared and not params, options=options)
