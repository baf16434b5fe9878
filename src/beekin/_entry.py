"""The entry layer shared by beekin.solve, solve_all, solve_batch and solve_path: the options every
one of them takes become one validated IKProblem (a template for stacked targets, retargeted with
dataclasses.replace so q_ref, weights, tool point and tolerances carry over), one solver instance,
and the kernel seeds of beekin._seeding."""

from __future__ import annotations

import dataclasses
import math
from time import perf_counter
from typing import Mapping, NamedTuple

import numpy as np

from . import _seeding, _validate
from .exceptions import InvalidInputError
from ._kernels.record import ProblemRecord
from ._kernels.analytic_batch import solve_pose
from ._kernels.rotation import rotation_defect, rotations_exact
from ._seeding import kernel_seed
from .problem import IKProblem
from .robot.library import load_robot
from .robot.model import Robot
from .robot.limits import wrap_continuous
from .solvers.analytic import EMPTY_REF, ROWS_SHAPE, closed_form_geometry, result_of_row
from .solvers.base import Solver, get_solver, plain_fields


def problem_from_options(robot, position, rotation: np.ndarray | None = None, *, tool=None, tol=1e-6,
                         rot_tol=1e-6, orientation_weight=0.1, position_weight=1.0, q_ref=None,
                         posture_weight=0.0, limit_margin_weight=0.0, scene=None, self_collision=False,
                         geometry=None) -> IKProblem:
    """Validate the options every entry point shares and build the problem.

    Args:
        robot: a Robot, a built-in name or a robot file. position: (3,) target [m].
        rotation: (3, 3) target rotation already through `_validate` (or None, position only).
        tool: (3,) tool point [m] or None. tol [m], rot_tol [rad]: success tolerances (>= 0).
        orientation_weight [m/rad] (>= 0), position_weight (> 0): only their ratio enters the objective.
        q_ref: (n,) preferred posture or None; posture_weight [m/rad], limit_margin_weight [m]: >= 0.
        scene: a beekin.Scene, a scene file path or None; self_collision: bool; geometry: the robot's
            collision shapes (RobotGeometry; default its URDF's <collision> elements).
    """
    robot = load_robot(robot)
    weight = (_validate.as_weight(orientation_weight, "orientation_weight")
              / _validate.as_weight(position_weight, "position_weight", positive=True))
    return IKProblem.create(
        robot, _validate.as_position(position),
        tool=None if tool is None else _validate.as_position(tool, "tool point"),
        orientation=rotation, tol=_validate.as_tolerance(tol, "tol"),
        rot_tol=_validate.as_tolerance(rot_tol, "rot_tol"), orientation_weight=weight,
        q_ref=_validate.as_joint_vector(robot, q_ref, "q_ref", optional=True),
        posture_weight=_validate.as_weight(posture_weight, "posture_weight"),
        limit_margin_weight=_validate.as_weight(limit_margin_weight, "limit_margin_weight"),
        scene=scene, self_collision=self_collision, geometry=geometry,
    )


def stacked_targets(positions, orientations, **kinds) -> tuple[np.ndarray, np.ndarray | None]:
    """positions (m, 3) [m] (or (m, 4, 4) poses) and orientations None | (m, 3, 3) | (m, 4) -> (positions
    (m, 3), rotations (m, 3, 3) or None), validated under the one orientation rule (rows 0-based);
    `kinds`: poses=, rpy=, rotvec=, quat_order= as `_validate.as_targets`.

    Fast path: float64 positions (m, 3) within MAX_POSITION and matrices (m, 3, 3) exact to rounding
    (the rule orientation_for_call applies to one matrix) come back contiguous and unchanged, checked
    in one compiled pass (numpy's einsum and det took ~2 us a row, more than a closed-form solve)."""
    if (type(positions) is np.ndarray and type(orientations) is np.ndarray and positions.dtype is _FLOAT64
            and orientations.dtype is _FLOAT64 and positions.ndim == 2 and positions.shape[1:] == (3,)
            and len(positions) >= 1 and orientations.shape == (len(positions), 3, 3)
            and all(kinds.get(k) is None for k in ("poses", "rpy", "rotvec"))
            and kinds.get("quat_order", "wxyz") in ("wxyz", "xyzw")):
        pos = np.ascontiguousarray(positions)
        rot = np.ascontiguousarray(orientations)
        if np.abs(pos).max() <= _validate.MAX_POSITION and rotations_exact(rot, 1e-13):  # NaN fails both
            return pos, rot
    return _validate.as_targets(positions, orientations, **kinds)


def retarget(template: IKProblem, position: np.ndarray, rotation: np.ndarray | None) -> IKProblem:
    """The template problem with another target (q_ref, weights, tool point, tolerances kept)."""
    return dataclasses.replace(template, position=position, orientation=rotation)


def make_solver(name, params: Mapping) -> Solver:
    """A solver instance from its registry name and hyper-parameters."""
    if not isinstance(name, str):
        raise InvalidInputError(f"solver must be a registry name (a string); got {name!r}")
    return get_solver(name)(params)


# ------------------------------------------------------------------------------ per-call caches
# What does not change between calls of beekin.solve is built once: the solver instance of a
# (name, parameters) pair (its parameters validated once), and the template problem of a (robot,
# tolerances, weights) set, retargeted for each call without re-validating the options. Bounded:
# a cache that reaches _CACHE_SIZE entries is emptied and refilled.
_CACHE_SIZE = 256
_SOLVERS: dict = {}
_TEMPLATES: dict = {}
_SIX_FLOATS = (float,) * 6
_FLOAT64 = np.dtype(np.float64)
_TWO_32 = 1 << 32
_NO_WORDS = np.empty(0, dtype=np.uint32)
_TARGET_FIELDS = (ProblemRecord._fields.index("position"), ProblemRecord._fields.index("rotation"))


def cached_solver(name, params: Mapping) -> Solver:
    """make_solver(name, params), built once per distinct (name, parameters): the parameters are
    keyed with their types (so 1, 1.0 and True stay apart); unhashable values are not cached."""
    try:
        key = (name, tuple(sorted((k, type(v), v) for k, v in params.items()))) if params else name
        solver = _SOLVERS.get(key)
    except TypeError:  # an unhashable name or value: build (and validate) it every time
        return make_solver(name, params)
    if solver is None:
        solver = make_solver(name, params)
        if len(_SOLVERS) >= _CACHE_SIZE:
            _SOLVERS.clear()
        _SOLVERS[key] = solver
    return solver


def _plain_position(value) -> np.ndarray | None:
    """A copy of a (3,) float64 array of finite coordinates within MAX_POSITION, or None (the caller
    then runs the full validation, which gives the error message)."""
    if type(value) is np.ndarray and value.dtype is _FLOAT64 and value.shape == (3,):
        x, y, z = value.tolist()
        limit = _validate.MAX_POSITION
        if -limit <= x <= limit and -limit <= y <= limit and -limit <= z <= limit:  # NaN fails
            return np.array(value)
    return None


def orientation_for_call(value) -> np.ndarray | None:
    """_validate.as_orientation(value), with a fast path for what it passes unchanged: a C-ordered
    (3, 3) float64 rotation matrix (any memory layout) exact to rounding (max |R R^T - I| <= 1e-13, det R > 0) comes
    back as a copy without the general checks; anything else goes through the one rule."""
    if type(value) is np.ndarray and value.dtype is _FLOAT64 and value.shape == (3, 3):
        value = np.array(value, order="C")  # a copy, C-ordered (a slice of a pose stack often is not)
        defect, det = rotation_defect(value)
        if defect <= 1e-13 and det > 0.0:  # NaN fails both
            return value
    return _validate.as_orientation(value)


def pose_for_call(position, pose, orientation, rpy, rotvec) -> tuple[np.ndarray, np.ndarray] | None:
    """(position (3,) [m], rotation (3, 3)) of a target given as a (4, 4) float64 transform (as
    `pose`, or as `position` with nothing else) whose last row is exactly (0, 0, 0, 1), whose
    position is finite within MAX_POSITION and whose rotation is exact to rounding (the rule of
    orientation_for_call); both are C-contiguous copies. None for anything else: the caller then
    runs _validate.as_target, which gives the same target or the error message."""
    if pose is None:
        pose, position = position, None
    if (position is not None or orientation is not None or rpy is not None or rotvec is not None
            or type(pose) is not np.ndarray or pose.dtype is not _FLOAT64 or pose.shape != (4, 4)):
        return None
    r0, r1, r2, r3 = pose.tolist()
    x, y, z = r0[3], r1[3], r2[3]
    limit = _validate.MAX_POSITION
    if r3 != [0.0, 0.0, 0.0, 1.0] or not (-limit <= x <= limit and -limit <= y <= limit and -limit <= z <= limit):
        return None  # (NaN fails)
    point = np.array((x, y, z))
    rotation = np.array(pose[:3, :3], order="C")
    defect, det = rotation_defect(rotation)
    if not (defect <= 1e-13 and det > 0.0):  # NaN fails both
        return None
    return point, rotation


def joint_vector_for_call(robot, value, name: str):
    """_validate.as_joint_vector(robot, value, name, optional=True), with a fast path for a finite
    (n,) float64 array (returned as it is: the solver copies it before use)."""
    if (type(value) is np.ndarray and value.dtype is _FLOAT64 and value.shape == (robot.dof,)
            and math.isfinite(value.sum())):
        return value
    return _validate.as_joint_vector(robot, value, name, optional=True)


def _template_key(robot, rotation, tol, rot_tol, orientation_weight, position_weight, posture_weight,
                  limit_margin_weight):
    """The _TEMPLATES key of a call's options, or None when they are not all plain floats."""
    scalars = (tol, rot_tol, orientation_weight, position_weight, posture_weight, limit_margin_weight)
    if tuple(map(type, scalars)) == _SIX_FLOATS:
        return (id(robot), rotation is not None, *scalars)
    return None


def problem_for_call(robot, position, rotation: np.ndarray | None = None, *, tool=None, tol=1e-6,
                     rot_tol=1e-6, orientation_weight=0.1, position_weight=1.0, q_ref=None,
                     posture_weight=0.0, limit_margin_weight=0.0, scene=None, self_collision=False,
                     geometry=None) -> IKProblem:
    """problem_from_options with a fast path for the common call (no tool point or q_ref, the
    scalars plain floats, the position a (3,) float64 array): the first call validates and builds
    the problem; later calls with the same robot and scalars reuse its validated options and
    replace only the target in a copy of it and of its record (the same fields IKProblem builds)."""
    robot = load_robot(robot)
    if scene is not None or self_collision or geometry is not None:
        problem = _collision_problem_for_call(robot, position, rotation, tool, q_ref, scene, self_collision, geometry,
                                              (tol, rot_tol, orientation_weight, position_weight, posture_weight,
                                               limit_margin_weight))
        if problem is not None:
            return problem
        return problem_from_options(robot, position, rotation, tool=tool, tol=tol, rot_tol=rot_tol,
                                    orientation_weight=orientation_weight, position_weight=position_weight,
                                    q_ref=q_ref, posture_weight=posture_weight,
                                    limit_margin_weight=limit_margin_weight, scene=scene,
                                    self_collision=self_collision, geometry=geometry)
    if tool is None and q_ref is None:
        key = _template_key(robot, rotation, tol, rot_tol, orientation_weight, position_weight, posture_weight,
                            limit_margin_weight)
        if key is not None:
            entry = _TEMPLATES.get(key)
            point = _plain_position(position) if entry is not None else None
            if point is not None and entry.robot is robot:
                return _retargeted(entry.problem, point, rotation)
            problem = problem_from_options(robot, position, rotation, tol=tol, rot_tol=rot_tol,
                                           orientation_weight=orientation_weight, position_weight=position_weight,
                                           posture_weight=posture_weight, limit_margin_weight=limit_margin_weight)
            _remember(key, robot, problem)
            return problem
    return problem_from_options(robot, position, rotation, tool=tool, tol=tol, rot_tol=rot_tol,
                                orientation_weight=orientation_weight, position_weight=position_weight,
                                q_ref=q_ref, posture_weight=posture_weight, limit_margin_weight=limit_margin_weight)


class _Template(NamedTuple):
    """A cached template problem: its robot (kept alive so that its id, in the key, is not reused),
    the problem, and its record's fields as plain tuples around the target (head before the
    position, middle between position and rotation, tail after the rotation; rotation: the template's
    own, the identity for position only) for Solver.solve_fields; continuous: whether the robot has
    continuous joints (x0 is then wrapped)."""

    robot: object
    problem: IKProblem
    head: tuple
    middle: tuple
    rotation: np.ndarray
    tail: tuple
    continuous: bool


def _remember(key, robot, problem: IKProblem) -> None:
    fields = plain_fields(problem.record)
    at_position, at_rotation = _TARGET_FIELDS
    if len(_TEMPLATES) >= _CACHE_SIZE:
        _TEMPLATES.clear()
    _TEMPLATES[key] = _Template(robot, problem, fields[:at_position], fields[at_position + 1:at_rotation],
                                fields[at_rotation], fields[at_rotation + 1:], bool(np.any(robot.continuous)))


def solve_for_call(engine: Solver, robot, position, rotation: np.ndarray | None, x0, seed, *, tool=None,
                   tol=1e-6, rot_tol=1e-6, orientation_weight=0.1, position_weight=1.0, q_ref=None,
                   posture_weight=0.0, limit_margin_weight=0.0, scene=None, self_collision=False,
                   geometry=None):
    """engine.solve_seeded(problem_for_call(...), kernel seed of `seed`, x0), x0 validated: the
    IKResult of beekin.solve (which tries solve_cached first)."""
    problem = problem_for_call(robot, position, rotation, tool=tool, tol=tol, rot_tol=rot_tol,
                               orientation_weight=orientation_weight, position_weight=position_weight, q_ref=q_ref,
                               posture_weight=posture_weight, limit_margin_weight=limit_margin_weight, scene=scene,
                               self_collision=self_collision, geometry=geometry)
    if x0 is not None:
        x0 = joint_vector_for_call(problem.robot, x0, "x0")
    return engine.solve_seeded(problem, _seeding.kernel_seed(seed), x0)


def solve_cached(engine: Solver, robot, position, rotation, x0, seed, tol, rot_tol, orientation_weight,
                 position_weight, posture_weight, limit_margin_weight):
    """The IKResult of beekin.solve without tool point, q_ref or collision checks, or None when the
    call is not one for the fast path (a solver without Solver.solve_fields, a template not cached
    yet, options that are not plain floats, a position that is not a plain (3,) array; the caller
    then takes the full route, which also gives any error message). The cached template's record
    fields around the new target go straight to the compiled search, with the entropy words of
    `seed` (the kernel seed is derived in the same compiled call): the same values, so the same
    answer, as through solve_seeded."""
    if not (engine.takes_fields and type(tol) is type(rot_tol) is type(orientation_weight) is type(position_weight)
            is type(posture_weight) is type(limit_margin_weight) is float):
        return None
    if type(robot) is not Robot:
        robot = load_robot(robot)
    entry = _TEMPLATES.get((id(robot), rotation is not None, tol, rot_tol, orientation_weight, position_weight,
                            posture_weight, limit_margin_weight))
    if entry is None or entry.robot is not robot or not _is_plain_position(position):
        return None
    return _solve_template(engine.solve_fields, entry, robot, position, rotation, x0, seed)


def _solve_template(solve, entry, robot, position, rotation, x0, seed):
    """solve(template, fields, seed words, x0[, seed]) (Solver.solve_fields or solve_scene_fields)
    on the cached _Template `entry` retargeted: the record's fields around `position` (a plain (3,)
    array, see _is_plain_position) and `rotation` ((3, 3) or None), x0 checked and wrapped, the seed
    handed to the compiled call (one 32-bit entropy word it derives the kernel seed from, or the
    words of any other seed)."""
    fields = (*entry.head, position, *entry.middle,
              entry.rotation if rotation is None else np.ascontiguousarray(rotation, dtype=np.float64), *entry.tail)
    if x0 is not None:
        x0 = joint_vector_for_call(robot, x0, "x0")
        if entry.continuous:
            x0 = wrap_continuous(robot, x0)
    if type(seed) is int and 0 <= seed < _TWO_32:  # one entropy word: the kernel builds it
        return solve(entry.problem, fields, _NO_WORDS, x0, seed)
    return solve(entry.problem, fields, _seeding.entropy_words(_seeding.root_entropy(seed)), x0)


def _is_plain_position(value) -> bool:
    """True for a C-contiguous (3,) float64 array of finite coordinates within MAX_POSITION (used
    during the call only, so not copied); False sends the call the full route and its errors."""
    if type(value) is np.ndarray and value.dtype is _FLOAT64 and value.shape == (3,) and value.flags.c_contiguous:
        x, y, z = value.tolist()
        limit = _validate.MAX_POSITION
        return -limit <= x <= limit and -limit <= y <= limit and -limit <= z <= limit  # NaN fails
    return False


def _collision_template(robot, rotation, scene, self_collision, geometry, scalars):
    """(the _TEMPLATES key, the cached _Template or None) of a call with collision checks that can
    take the fast path (a beekin.Scene, not a file, or None; self_collision a bool; plain float
    scalars), or (None, None) when it cannot. The key holds the robot, the scene's identity, its
    obstacles (their identities: adding one makes a new key) and margin, the geometry and
    self_collision, so a changed scene is never served from an old record."""
    from .scene import Scene

    if tuple(map(type, scalars)) != _SIX_FLOATS or type(self_collision) is not bool:
        return None, None
    if not (scene is None or type(scene) is Scene):
        return None, None
    scene_key = None if scene is None else (id(scene), tuple(map(id, scene.obstacles)), scene.margin)
    key = ("collision", id(robot), rotation is not None, scene_key, id(geometry), self_collision, *scalars)
    entry = _TEMPLATES.get(key)
    if entry is not None and entry[0] is robot and entry[1] is scene and entry[2] is geometry:
        return key, entry[3]
    return key, None


def _collision_problem_for_call(robot, position, rotation, tool, q_ref, scene, self_collision, geometry,
                                scalars) -> IKProblem | None:
    """The fast path of problem_for_call with collision checks (see _collision_template; no tool
    point or q_ref): the cached template retargeted, or the problem built and its template cached.
    None: not this case."""
    if tool is not None or q_ref is not None:
        return None
    key, template = _collision_template(robot, rotation, scene, self_collision, geometry, scalars)
    if key is None:
        return None
    point = _plain_position(position) if template is not None else None
    if point is not None:
        return _retargeted(template.problem, point, rotation)
    tol, rot_tol, orientation_weight, position_weight, posture_weight, limit_margin_weight = scalars
    problem = problem_from_options(robot, position, rotation, tol=tol, rot_tol=rot_tol,
                                   orientation_weight=orientation_weight, position_weight=position_weight,
                                   posture_weight=posture_weight, limit_margin_weight=limit_margin_weight,
                                   scene=scene, self_collision=self_collision, geometry=geometry)
    if len(_TEMPLATES) >= _CACHE_SIZE:
        _TEMPLATES.clear()
    fields = plain_fields(problem.record)
    at_position, at_rotation = _TARGET_FIELDS
    template = _Template(robot, problem, fields[:at_position], fields[at_position + 1:at_rotation],
                         fields[at_rotation], fields[at_rotation + 1:], bool(np.any(robot.continuous)))
    _TEMPLATES[key] = (robot, scene, geometry, template)  # kept alive so that their ids are not reused
    return problem


def solve_scene_cached(engine: Solver, robot, position, rotation, x0, seed, scene, self_collision, geometry,
                       scalars):
    """The IKResult of beekin.solve with collision checks (a scene, self_collision or geometry) and
    no tool point or q_ref, or None when the call is not one for this fast path (a solver without
    solve_scene_fields, a template not cached yet, options that are not plain, a position that is
    not a plain (3,) array; the caller then takes the full route, which also gives any error
    message and caches the template). As solve_cached: the cached template's record fields around
    the new target go straight to one compiled call, which also returns the answer's clearance."""
    if not hasattr(engine, "solve_scene_fields"):
        return None
    if type(robot) is not Robot:
        robot = load_robot(robot)
    key, entry = _collision_template(robot, rotation, scene, self_collision, geometry, scalars)
    if entry is None or entry.problem.record.collision is None or not _is_plain_position(position):
        return None  # (no record: geometry given without a scene or self_collision checks nothing)
    return _solve_template(engine.solve_scene_fields, entry, robot, position, rotation, x0, seed)


def _retargeted(template: IKProblem, position: np.ndarray, rotation: np.ndarray | None) -> IKProblem:
    """`template` aimed at another target: position (3,) [m] (validated, contiguous float64) and
    rotation (3, 3) (validated) or None as the template's. A shallow copy of the frozen problem
    whose record has the two target fields replaced: what IKProblem._build_record gives for them."""
    if rotation is not None:
        rotation = np.ascontiguousarray(rotation, dtype=np.float64)
    fields = template.__dict__.copy()
    fields["position"] = position
    fields["orientation"] = rotation
    record = template.record  # (NamedTuple._replace costs 2.5 us; this 1 us)
    at_position, at_rotation = _TARGET_FIELDS
    fields["record"] = tuple.__new__(ProblemRecord, (
        *record[:at_position], position, *record[at_position + 1:]) if rotation is None else
        (*record[:at_position], position, *record[at_position + 1:at_rotation], rotation, *record[at_rotation + 1:]))
    problem = object.__new__(IKProblem)
    object.__setattr__(problem, "__dict__", fields)
    return problem


# ------------------------------------------------------------------------------ closed-form fast path
# beekin.solve / solve_all with solver="analytic": one compiled call (analytic_batch.solve_pose)
# solves, picks or orders, settles and FK-checks every branch; the robot's geometry, tool point
# and weights travel as one flat vector built once per (robot, tolerances, weights). Any call
# outside the common case (a tool point, q_ref, secondary goals, collision checks, a quaternion,
# a target the kernel refuses, a pose without a branch) returns None and takes the general route,
# which gives the same answer (or the error message).
_ANALYTIC: dict = {}


def _analytic_entry(robot, position, orientation, key):
    """(robot, geometry vector, robot name, any continuous joint) for the fast path, validated and
    built once per key (id(robot), tol, rot_tol, orientation_weight, position_weight); None when the
    general route must answer (it raises what is wrong)."""
    _, tol, rot_tol, orientation_weight, position_weight = key
    try:
        rotation = orientation_for_call(orientation)
        problem = problem_from_options(robot, position, rotation, tol=tol, rot_tol=rot_tol,
                                       orientation_weight=orientation_weight, position_weight=position_weight)
        geom = closed_form_geometry(problem)
    except Exception:
        return None
    entry = (robot, geom, robot.name, bool(np.any(robot.continuous)))
    if len(_ANALYTIC) >= _CACHE_SIZE:
        _ANALYTIC.clear()
    _ANALYTIC[key] = entry  # the robot kept alive so that its id is not reused
    return entry


def analytic_solve(robot, position, orientation, x0, seed, tol, rot_tol, orientation_weight, position_weight):
    """beekin.solve(..., solver="analytic") in one kernel call, or None (take the general route)."""
    done = analytic_rows(robot, position, orientation, x0, seed, (tol, rot_tol, orientation_weight,
                                                                    position_weight), 0)
    if done is None:
        return None
    entry, rows, k, elapsed = done
    return result_of_row(rows, k, elapsed, entry[2], tol, rot_tol)


def analytic_rows(robot, position, orientation, x0, seed, scalars, every):
    """(entry, rows ROWS_SHAPE, k, elapsed [s]) of one closed-form kernel call (solve_pose; every: 0,
    the branch nearest x0 in rows[0], k its count (beekin.solve); 1, every branch in rows[:k],
    ordered by distance to x0 when given (beekin.solve_all)), or None where the call takes the
    general route or no branch is found; entry[0] is the robot.
    scalars: (tol, rot_tol, orientation_weight, position_weight), floats on the fast path."""
    tol, rot_tol, orientation_weight, position_weight = scalars
    if (type(position) is not np.ndarray or type(orientation) is not np.ndarray or type(tol) is not float
            or type(rot_tol) is not float or type(orientation_weight) is not float or type(position_weight) is not float):
        return None
    if (position.dtype is not _FLOAT64 or position.shape != (3,) or orientation.dtype is not _FLOAT64
            or orientation.shape != (3, 3)):
        return None
    robot = load_robot(robot)
    key = (id(robot), tol, rot_tol, orientation_weight, position_weight)
    entry = _ANALYTIC.get(key)
    if entry is None or entry[0] is not robot:
        entry = _analytic_entry(robot, position, orientation, key)
        if entry is None:
            return None
    if seed is not None and not (type(seed) is int and seed >= 0):
        kernel_seed(seed)  # validated (the answer does not depend on it)
    if x0 is not None:
        x0 = joint_vector_for_call(robot, x0, "x0")
        if entry[3]:
            x0 = wrap_continuous(robot, x0)
        x0 = np.ascontiguousarray(x0, dtype=np.float64)
        if every:
            x0 = np.concatenate([x0, np.ones(6)])  # (reference, weights)
    if not position.flags.c_contiguous:
        position = np.ascontiguousarray(position)
    if not orientation.flags.c_contiguous:
        orientation = np.ascontiguousarray(orientation)
    rows = np.empty(ROWS_SHAPE)
    start = perf_counter()
    k = solve_pose(entry[1], position, orientation, EMPTY_REF if x0 is None else x0, every, rows)
    elapsed = perf_counter() - start
    if k <= 0:
        return None
    return entry, rows, k, elapsed
