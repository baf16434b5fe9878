"""beekin.IK: one solver object per robot and options, built once, called per target.

    ik = beekin.IK("ur5", tol=1e-9)
    result = ik.solve(T)                 # a (4, 4) pose, a (3,) position, or (position, orientation)
    every = ik.solve_all(T)              # every branch
    batch = ik.solve_batch(poses)        # (m, 4, 4)
    path = ik.solve_path(poses, q0=q)    # warm-started pose by pose

The constructor validates every option once and keeps, per kind of target (position only, full
pose), the template problem and what its solver prepared of it (Solver.prepare: for the hybrid, the
arguments of its one compiled call). A call checks the target, x0 and seed, and hands them to the
solver (Solver.solve_target): one route from a target to the kernel, whatever form the target or
the options came in. The free functions (beekin.solve, ...) are one line each: an IK from a bounded
cache keyed by the options' values (`cached`), then its method.
"""

from __future__ import annotations

import math
import threading
from types import MappingProxyType

import numpy as np

from . import _validate, targets as target_forms
from .batch import run_batch
from .exceptions import InvalidInputError
from .kinematics.fk import fk as _fk
from .multi import solutions
from .path import run_path
from .problem import IKProblem
from .robot.library import load_robot
from .robot.model import Robot
from .robot.tree import RobotTree
from .scene import Scene, as_scene
from .solvers.base import Solver, get_solver
from .solvers import hybrid as _default_solver  # noqa: F401  (the default solver, imported with IK: the
# other solvers' modules are imported by get_solver on first use)

_ORIGIN = np.zeros(3)
_IDENTITY = np.eye(3)


class IK:
    """Inverse kinematics of one robot with one set of options.

    Args:
        robot: a Robot, a built-in name ("ur5", "puma560", ...) or a robot file (as beekin.load_robot).
        solver: registry name (beekin.solver_names()): "hybrid" (default), "analytic", "mabc", ...
        tol: position tolerance [m] for success; rot_tol: orientation tolerance [rad].
        orientation_weight, position_weight: the objective is position_error + (orientation_weight /
            position_weight) * orientation_error [m]; only the ratio matters [m/rad].
        tool: (3,) tool point [m] in the tool frame (default its origin).
        q_ref: (n,) preferred posture [rad or m]; posture_weight [m/rad], limit_margin_weight [m]:
            the secondary goals' weights (0 = off; success is decided by the errors alone).
        scene: obstacles (a beekin.Scene or a scene file; read when the IK is built: a Scene changed
            afterwards needs a new IK, see `replace`); self_collision: check the robot against
            itself; geometry: the robot's collision shapes (default its file's <collision>).
            With either check on, success needs collision_free.
        goals: instead of one target per call, goals on any links of the robot (beekin.goals: Pose,
            Position, Orientation, Axis, Direction, LookAt, Bounds, Joint), solved together by the
            hybrid (a bee colony and Levenberg-Marquardt on their stacked, weighted residual); a
            RobotTree (a robot of several tips, beekin.load_robot(file, tips=[...])) needs them.
            `solve(targets=...)` aims them anew per call. frozen: {joint name: value [rad or m]}
            held fixed, out of the search. With goals, orientation_weight / position_weight scales
            the angular residuals, and tool, q_ref, the secondary weights, scene, self_collision
            and geometry are refused.
        **params: the solver's hyper-parameters (e.g. max_starts=500, time_limit=0.01); with goals:
            iterations, sources, cycles, patience, time_limit (beekin.goal_search.PARAMETERS).

    An IK is immutable, pickles (the copy is built anew from its robot and options) and may be
    called from several threads at once (every call allocates its own scratch).
    """

    def __init__(self, robot, *, solver: str = "hybrid", tol: float = 1e-6, rot_tol: float = 1e-6,
                 orientation_weight: float = 0.1, position_weight: float = 1.0, tool=None, q_ref=None,
                 posture_weight: float = 0.0, limit_margin_weight: float = 0.0, scene=None,
                 self_collision: bool = False, geometry=None, goals=None, frozen=None, **params) -> None:
        robot = load_robot(robot)
        self._goals = None
        if goals is not None or frozen is not None or isinstance(robot, RobotTree):
            self._build_goals(robot, goals, frozen, solver, tol, rot_tol, orientation_weight, position_weight,
                              params, tool=tool, q_ref=q_ref, posture_weight=posture_weight,
                              limit_margin_weight=limit_margin_weight, scene=scene, self_collision=self_collision,
                              geometry=geometry)
            return
        if not isinstance(solver, str):
            raise InvalidInputError(f"solver must be a registry name (a string); got {solver!r}")
        if not isinstance(self_collision, (bool, np.bool_)):
            raise InvalidInputError(f"self_collision must be True or False; got {self_collision!r}")
        options = {
            "solver": solver,
            "tol": _validate.as_tolerance(tol, "tol"),
            "rot_tol": _validate.as_tolerance(rot_tol, "rot_tol"),
            "orientation_weight": _validate.as_weight(orientation_weight, "orientation_weight"),
            "position_weight": _validate.as_weight(position_weight, "position_weight", positive=True),
            "tool": None if tool is None else _validate.as_position(tool, "tool point"),
            "q_ref": _validate.as_joint_vector(robot, q_ref, "q_ref", optional=True),
            "posture_weight": _validate.as_weight(posture_weight, "posture_weight"),
            "limit_margin_weight": _validate.as_weight(limit_margin_weight, "limit_margin_weight"),
            "scene": as_scene(scene),
            "self_collision": bool(self_collision),
            "geometry": geometry,
        }
        self._robot = robot
        self._solver: Solver = get_solver(solver)(params)  # the hyper-parameters validated here
        self._params = dict(params)
        self._options = MappingProxyType(options)
        self._continuous = bool(np.any(robot.continuous))
        self._lock = threading.Lock()
        # position-only and full-pose templates: (problem, what the solver prepared), built on first use
        self._templates: list = [None, None]
        self._template(False)  # every option checked against the robot now (scene, geometry, ...)

    def _build_goals(self, robot, goals, frozen, solver, tol, rot_tol, orientation_weight, position_weight, params,
                     **refused) -> None:
        """The IK of goals (beekin.goal_search.GoalSearch): every option checked once."""
        from .goal_search import GoalSearch

        if goals is None:
            what = f"{robot.name} has several tips" if isinstance(robot, RobotTree) else "frozen= applies to goals"
            raise InvalidInputError(f"{what}: give goals=[...] (beekin.goals: Pose, Position, Axis, LookAt, ...)")
        if solver != "hybrid":
            raise InvalidInputError(f"goals are solved by the hybrid; solver={solver!r} is refused with goals")
        defaults = {"tool": None, "q_ref": None, "posture_weight": 0.0, "limit_margin_weight": 0.0, "scene": None,
                    "self_collision": False, "geometry": None}
        given = [name for name, value in refused.items() if value is not defaults[name] and value != defaults[name]]
        if given:
            raise InvalidInputError(f"{', '.join(given)} cannot be combined with goals yet "
                                    "(a goal names its link; no scene or posture goals with goals)")
        if frozen is not None and not isinstance(frozen, dict):
            raise InvalidInputError(f"frozen must be a dict {{joint name: value}}; got {frozen!r}")
        options = {"solver": solver, "tol": _validate.as_tolerance(tol, "tol"),
                   "rot_tol": _validate.as_tolerance(rot_tol, "rot_tol"),
                   "orientation_weight": _validate.as_weight(orientation_weight, "orientation_weight"),
                   "position_weight": _validate.as_weight(position_weight, "position_weight", positive=True),
                   "goals": goals, "frozen": None if frozen is None else dict(frozen)}
        self._robot = robot
        self._params = dict(params)
        self._options = MappingProxyType(options)
        self._goals = GoalSearch(robot, goals, frozen=frozen, tol=options["tol"], rot_tol=options["rot_tol"],
                                 angular_weight=options["orientation_weight"] / options["position_weight"],
                                 params=params)
        self._solver = None

    def _no_goals(self, what: str) -> None:
        if self._goals is not None:  # (an IK of goals holds no single-target template)
            raise InvalidInputError(f"{what} takes one target; this IK has goals: use solve, solve_batch or "
                                    "solve_path with targets=")

    def _solve_all_goals(self, targets, max_solutions, distinct_tol, samples, seed):
        """solve_all with goals (beekin.goal_families): the closed form swept where the goals reduce to it."""
        from .goal_families import axis_sweep_applies, solve_all_goals
        from .exceptions import BeekinError

        closed_form = None
        if axis_sweep_applies(self._goals):
            o = self._options
            try:
                closed_form = cached(self._robot, "analytic", o["tol"], o["rot_tol"])
            except BeekinError:  # no closed form for this arm: repeated searches
                closed_form = None
        return solve_all_goals(self._goals, closed_form, targets, samples=samples, max_solutions=max_solutions,
                               distinct_tol=distinct_tol, seed=seed)

    @property
    def goals(self) -> tuple | None:
        """The goals (beekin.goals), or None for an IK of one target per call."""
        return None if self._goals is None else self._goals.goals

    # ---------------------------------------------------------------------------- the templates
    def _template(self, full: bool):
        """(template IKProblem, the solver's prepared form) for position-only or full-pose targets."""
        self._no_goals("an IKProblem")
        entry = self._templates[full]
        if entry is None:
            with self._lock:
                entry = self._templates[full]
                if entry is None:
                    o = self._options
                    problem = IKProblem.create(
                        self._robot, _ORIGIN, tool=o["tool"], orientation=_IDENTITY if full else None, tol=o["tol"],
                        rot_tol=o["rot_tol"], orientation_weight=o["orientation_weight"] / o["position_weight"],
                        q_ref=o["q_ref"], posture_weight=o["posture_weight"],
                        limit_margin_weight=o["limit_margin_weight"], geometry=o["geometry"], scene=o["scene"],
                        self_collision=o["self_collision"])
                    entry = (problem, None)
                    self._templates[full] = entry
        return entry

    def prepared(self, full: bool):
        """What the solver prepared of the position-only (full False) or full-pose template
        (Solver.prepare), built on first use; what Solver.solve_target and branch_rows take."""
        problem, prepared = self._template(full)
        if prepared is None:
            prepared = self._solver.prepare(problem)  # compiles or loads the kernels (once)
            self._templates[full] = (problem, prepared)
        return prepared

    def problem(self, target=None, orientation=None, *, pose=None, rpy=None, rotvec=None,
                quat_order: str | None = None) -> IKProblem:
        """The IKProblem of one target with this IK's options (target forms as `solve`)."""
        position, rotation = target_forms.one_target(target, orientation, pose=pose, rpy=rpy, rotvec=rotvec,
                                                quat_order=quat_order)
        return self._template(rotation is not None)[0].aimed_at(position, rotation)

    def problem_at(self, position: np.ndarray, rotation: np.ndarray | None) -> IKProblem:
        """The IKProblem of a validated target (position (3,) [m], rotation (3, 3) or None, as
        beekin.targets.one_target gives them) with this IK's options."""
        return self._template(rotation is not None)[0].aimed_at(position, rotation)

    def start(self, x0, name: str = "x0") -> np.ndarray | None:
        """x0 (n,) [rad or m] validated (a contiguous float64 copy, continuous joints wrapped into
        [-pi, pi) as the answers are), or None."""
        if x0 is None:
            return None
        x0 = _validate.as_joint_vector(self._robot, x0, name)
        if x0 is not None and self._continuous:
            x0 = x0.copy()
            cont = self._robot.continuous
            x0[cont] = (x0[cont] + math.pi) % (2 * math.pi) - math.pi
        return x0

    # ---------------------------------------------------------------------------- calls
    def solve(self, target=None, orientation=None, *, pose=None, rpy=None, rotvec=None, quat_order: str | None = None,
              x0=None, seed=None, targets=None):
        """Solve one target -> beekin.IKResult.

        Args:
            target: (3,) position [m]; a (4, 4) pose [m]; or a (position, orientation) pair.
            orientation: a (3, 3) matrix, a (4,) quaternion in `quat_order` ("wxyz" or "xyzw", as
                ROS and scipy write them) or a scipy Rotation; or rpy= (3,) roll, pitch, yaw [rad]
                (R = RotZ(yaw) RotY(pitch) RotX(roll)) or rotvec= (3,) [rad]. A quaternion or matrix
                within 1e-3 of valid is normalised, anything further refused.
            pose: (4, 4) instead of target.
            x0: (n,) start [rad or m]; seed: int >= 0, numpy Generator or None (the same int gives
                bit-identical answers, and the answer of row 0 of solve_batch with that seed).
            targets: with goals (and then instead of target), each goal's target for this call: a
                list with one entry per goal (None keeps that goal's own), or {goal name: target};
                the result's `goals` reports each goal.
        """
        if self._goals is not None:
            if target is not None or orientation is not None or pose is not None or rpy is not None \
                    or rotvec is not None:
                raise InvalidInputError("this IK has goals: give their targets as targets=[...], not a target")
            return self._goals.solve(targets, x0, seed)
        if targets is not None:
            raise InvalidInputError("targets= aims an IK's goals; this IK has none (give the target itself)")
        position, rotation = target_forms.one_target(target, orientation, pose=pose, rpy=rpy, rotvec=rotvec,
                                                quat_order=quat_order)
        if x0 is not None:
            x0 = self.start(x0)
        return self._solver.solve_target(self.prepared(rotation is not None), position, rotation, x0, seed)

    def solve_all(self, target=None, orientation=None, *, pose=None, rpy=None, rotvec=None,
                  quat_order: str | None = None, x0=None, seed=None, max_solutions: int | None = None,
                  distinct_tol: float = 1e-3, attempts: int | None = None, patience: int | None = None,
                  starts: int | None = None, joint_weights=None, copies: bool = False,
                  collision_free_only: bool = False, free_joint: int | None = None, samples: int = 64, targets=None):
        """Every distinct solution (branch) of one target -> beekin.Solutions; the target as for
        `solve`. max_solutions: at most this many; distinct_tol [rad or m]: branches closer than this
        are one; attempts, patience, starts: the searches' budgets; x0 / joint_weights: order by
        weighted joint distance to x0 (the IK's q_ref first); copies: every in-limit 2 pi copy as its
        own entry; collision_free_only; free_joint, samples: a 7-joint arm's self-motion sampled
        (see beekin.solve_all for each in full)."""
        if self._goals is not None:
            if target is not None or orientation is not None or pose is not None or rpy is not None \
                    or rotvec is not None:
                raise InvalidInputError("this IK has goals: give their targets as targets=[...], not a target")
            return self._solve_all_goals(targets, max_solutions, distinct_tol, samples, seed)
        if targets is not None:
            raise InvalidInputError("targets= aims an IK's goals; this IK has none (give the target itself)")
        position, rotation = target_forms.one_target(target, orientation, pose=pose, rpy=rpy, rotvec=rotvec,
                                                quat_order=quat_order)
        return solutions(self, position, rotation, x0, seed, max_solutions, distinct_tol, attempts, patience, starts,
                         joint_weights, copies, collision_free_only, free_joint, samples)

    def solve_batch(self, targets_=None, orientations=None, *, poses=None, rpy=None, rotvec=None,
                    quat_order: str | None = None, targets=None, **options):
        """Many targets at once -> beekin.BatchResult (see beekin.solve_batch for the options:
        seed, workers, x0, progress, seed_offset, scheduler, chunk_size). With goals: targets= a
        list with one entry per goal, each m stacked targets of that goal (or None: its own in
        every row), or {goal name: stacked targets}; options seed, workers, x0, seed_offset."""
        if self._goals is not None:
            if targets_ is not None or orientations is not None or poses is not None:
                raise InvalidInputError("this IK has goals: give their stacked targets as targets=[...]")
            return self._goals.solve_batch(targets, **options)
        return run_batch(self, targets_, orientations, poses=poses, rpy=rpy, rotvec=rotvec, quat_order=quat_order,
                         **options)

    def solve_path(self, targets_=None, orientations=None, *, poses=None, rpy=None, rotvec=None,
                   quat_order: str | None = None, targets=None, **options):
        """A path of poses, each warm-started from the answer before -> beekin.PathResult (see
        beekin.solve_path for the options: q0, max_step, seed, seed_offset). With goals: targets=
        as for solve_batch, row i the path's step i; options q0, seed, max_step."""
        if self._goals is not None:
            if targets_ is not None or orientations is not None or poses is not None:
                raise InvalidInputError("this IK has goals: give their stacked targets as targets=[...]")
            return self._goals.solve_path(targets, **options)
        return run_path(self, targets_, orientations, poses=poses, rpy=rpy, rotvec=rotvec, quat_order=quat_order,
                        **options)

    def plan_path(self, targets_=None, orientations=None, *, poses=None, rpy=None, rotvec=None,
                  quat_order: str | None = None, q0=None, times=None, max_joint_speed=None, max_step=None,
                  weights=None, **options):
        """A path of poses planned across every solution -> beekin.planning.PathPlan (see
        beekin.plan_path for the options: q0, times, max_joint_speed, max_step, weights,
        check_depth, singular_tol, free_joint, samples, seed, window). With this IK's scene or
        self-collision checks, solutions that collide are left out; its posture goals (q_ref,
        posture_weight, limit_margin_weight) are refused."""
        from .planning import plan

        self._no_goals("plan_path")
        return plan(self, targets_, orientations, poses=poses, rpy=rpy, rotvec=rotvec, quat_order=quat_order, q0=q0,
                    times=times, max_joint_speed=max_joint_speed, max_step=max_step, weights=weights, **options)

    def fk(self, q, *, link: str | None = None):
        """The tool frame's pose (4, 4) [m] at q (n,) [rad or m] (the tool point is not applied), or
        link's (any link of a robot from a file); with goals and no link, {link: (4, 4)} of every
        link the goals name, in one compiled pass."""
        if self._goals is not None and link is None:
            return self._goals.fk(q)
        return _fk(self._robot, q, link=link)

    # ---------------------------------------------------------------------------- read-only views
    @property
    def robot(self) -> Robot:
        return self._robot

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self._robot.joint_names)

    @property
    def solver(self) -> Solver:
        """The solver instance (its validated hyper-parameters in .params)."""
        return self._solver

    @property
    def options(self) -> MappingProxyType:
        """The validated options (solver name, tolerances, weights, tool, q_ref, scene, ...), read-only;
        the solver's hyper-parameters are in `params`."""
        return self._options

    @property
    def params(self) -> dict:
        """The solver's hyper-parameters as given (validated values in solver.params)."""
        return dict(self._params)

    def replace(self, **changes) -> "IK":
        """A new IK with some options or hyper-parameters changed: ik.replace(tol=1e-9)."""
        options = {k: v for k, v in self._options.items()}
        return IK(self._robot, **{**options, **self._params, **changes})

    def __reduce__(self):
        return _rebuilt, (self._robot, dict(self._options), dict(self._params))

    def __repr__(self) -> str:
        shown = {k: v for k, v in self._options.items() if v is not None and k != "solver"}
        return (f"IK({self._robot.name!r}, solver={self._options['solver']!r}, "
                + ", ".join(f"{k}={v!r}" for k, v in shown.items() if not isinstance(v, np.ndarray)) + ")")


def _rebuilt(robot, options, params) -> IK:
    return IK(robot, **options, **params)


# -------------------------------------------------------------------------------- the cache
# The free functions' IKs, keyed by the options' values: 1e-6 and np.float64(1e-6) are one key, so
# are 1 and 1.0 for a weight. A robot by identity (names and files resolve to one Robot through
# beekin.load_robot's own cache, a file by its path, modification time and size), a scene by
# identity with its obstacles and margin (a Scene changed between calls gets a new IK). Bounded: a
# full cache is emptied and refilled. An option that cannot be a key (an unhashable value) builds
# its IK on every call.
CACHE_SIZE = 256
_CACHE: dict = {}


def _array_key(value):
    if value is None:
        return None
    if isinstance(value, np.ndarray):
        return (value.shape, value.tobytes()) if value.dtype == np.float64 else (value.dtype.str, value.tolist())
    return ("seq", tuple(value))


def cached(robot, solver="hybrid", tol=1e-6, rot_tol=1e-6, orientation_weight=0.1, position_weight=1.0, tool=None,
           q_ref=None, posture_weight=0.0, limit_margin_weight=0.0, scene=None, self_collision=False, geometry=None,
           params=None) -> IK:
    """The IK of these options, from the bounded cache (built on the first call of a key)."""
    robot = load_robot(robot)
    try:
        if scene is not None and not isinstance(scene, Scene):
            raise TypeError  # a scene file: read again on every call (it may have changed)
        scene_key = None if scene is None else (id(scene), tuple(map(id, scene.obstacles)), scene.margin)
        key = (id(robot), solver, tol, rot_tol, orientation_weight, position_weight, _array_key(tool), _array_key(q_ref),
               posture_weight, limit_margin_weight, scene_key, self_collision is True, self_collision,
               None if geometry is None else id(geometry),
               tuple(sorted((k, v, v is True or v is False) for k, v in params.items())) if params else ())
        entry = _CACHE.get(key)
    except TypeError:  # something unhashable: no key
        key = entry = None
    if entry is not None and entry[0] is robot and entry[1] is scene and entry[2] is geometry:
        return entry[3]
    ik = IK(robot, solver=solver, tol=tol, rot_tol=rot_tol, orientation_weight=orientation_weight,
            position_weight=position_weight, tool=tool, q_ref=q_ref, posture_weight=posture_weight,
            limit_margin_weight=limit_margin_weight, scene=scene, self_collision=self_collision, geometry=geometry,
            **(params or {}))
    if key is not None:
        if len(_CACHE) >= CACHE_SIZE:
            _CACHE.clear()
        _CACHE[key] = (robot, scene, geometry, ik)  # kept alive so that the ids in the key are not reused
    return ik
