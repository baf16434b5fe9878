"""The browser viewer of an IK of goals (beekin.goals): one gizmo per goal, every goal solved together.

    viewer = Viewer(tree, goals=[Pose("left_hand", T), LookAt("camera", point, axis="x"),
                                 Joint("neck", 0.2)], frozen={"torso_joint": 0.0})
    viewer.set_goal_target("Pose left_hand", T2)     # or by index; returns the new state
    viewer.state.goals                               # each goal's errors and success

What each goal shows, labelled with its name: Pose and Bounds a full transform gizmo at the target;
Position a translation gizmo; LookAt a translation gizmo at the point, a sphere there and a line
from the link to it; Axis a gizmo at the point whose z axis (drawn as an arrow) is the direction
(turning it about that axis changes nothing, as for the goal); Direction and Orientation a rotation
gizmo at the link (Direction's arrow along the direction); Joint a slider in the panel. Dragging any
of them solves every goal again, warm-started from the joint vector shown, and redraws the robot:
each tip's chain of a RobotTree with its own links and frames, and each goal's link frame.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidInputError
from ..goal_search import model_joint_types
from ..goals import Axis, Bounds, Direction, Joint, LookAt, Orientation, Pose, Position
from ..ik import IK
from ..robot.library import load_robot
from ..robot.tree import ORIGINS, RobotTree
from . import geometry
from .app import ARM_COLOUR, Viewer, _urdf_path

GOAL_COLOUR = (30, 150, 90)      # goal markers: points, arrows, lines
LINK_FRAME_SCALE = 5.0           # a goal link's frame, in capsule radii


@dataclass(frozen=True)
class GoalsViewerState:
    """What a viewer of goals shows now.

    Attributes:
        q: (n,) joint vector of the model [rad or m].
        names: (G,) the goals' names.
        targets: (G,) each goal's target now, in the form ``targets=`` takes: Pose and Bounds a
            (4, 4) pose, Position and LookAt a (3,) point [m], Orientation a (3, 3) rotation, Axis a
            ((3,) point, (3,) unit direction) pair, Direction a (3,) unit direction, Joint a number.
        result: the last IKResult (its `goals`: each goal's report).
        goals: (G,) beekin.goals.GoalReport of each goal: position_error [m], angle_error [rad]
            (None where the goal has no such part), success.
        success: every goal reached within the tolerances.
        solve_time_s: wall time of the last solve [s].
        link_poses: {link: (4, 4)} of every link the goals name, at q (None: the tool frame).
    """

    q: np.ndarray
    names: tuple
    targets: tuple
    result: object
    goals: tuple
    success: bool
    solve_time_s: float
    link_poses: dict


def normal_target(goal, target):
    """A goal's target validated by the goal itself (goal.data: a one-line InvalidInputError when
    bad) and given back in one plain form (see GoalsViewerState.targets)."""
    d = goal.data(target)
    if isinstance(goal, (Pose, Bounds)):
        out = np.eye(4)
        out[:3, 3], out[:3, :3] = d[0:3], d[3:12].reshape(3, 3)
        return out
    if isinstance(goal, Position):
        return d[0:3].copy()
    if isinstance(goal, Orientation):
        return d[3:12].reshape(3, 3).copy()
    if isinstance(goal, Axis):
        return (d[0:3].copy(), d[15:18].copy())
    if isinstance(goal, (Direction, LookAt)):
        return d[15:18].copy()
    if isinstance(goal, Joint):
        return float(d[0])
    raise InvalidInputError(f"the viewer cannot show a goal of kind {type(goal).__name__}")


def _along_z(direction) -> np.ndarray:
    """A rotation (3, 3) whose z axis is `direction` (3,), unit."""
    return geometry.matrix_from_wxyz(geometry.segment_poses(np.array([np.zeros(3), np.asarray(direction,
                                                                                          dtype=float)]))[0][1])


class GoalsViewer(Viewer):
    """A browser viewer of an IK of goals on a Robot or a RobotTree (made by ``Viewer(model,
    goals=[...])``): one gizmo per goal, dragged on its own, every goal solved live.

    Args:
        robot: a Robot, a RobotTree (beekin.load_robot(file, tips=[...])), a built-in name or a
            robot file.
        goals: beekin.goals goals (Pose, Position, Orientation, Axis, Direction, LookAt, Bounds,
            Joint); frozen: {joint name: value} held fixed.
        host, port, seed, verbose: as Viewer. urdf: a URDF file whose meshes draw the model (default
            the model's own file when it is a URDF; capsules when its meshes do not load).
        tol [m], rot_tol [rad], **params: the IK's options (beekin.IK with goals).
    """

    def __init__(self, robot, *, goals=None, frozen=None, host: str = "127.0.0.1", port: int = 8080,
                 seed: int = 0, urdf=None, verbose: bool = False, tol: float = 1e-6, rot_tol: float = 1e-6,
                 solver: str = "hybrid", full_pose=None, path=None, scene=None, **params):
        from . import app

        app._viser()
        for given, what in ((solver != "hybrid", f"solver={solver!r}"), (full_pose is not None, "full_pose"),
                            (path is not None, "path"), (scene is not None, "scene")):
            if given:
                raise InvalidInputError(f"a viewer of goals solves them with the hybrid; {what} does not apply "
                                        "with goals")
        self.robot = load_robot(robot)
        self.ik = IK(self.robot, goals=goals, frozen=frozen, tol=tol, rot_tol=rot_tol, **params)
        self.goals = self.ik.goals
        self.names = tuple(goal.name for goal in self.goals)
        self._seed = int(seed)
        self._lock = threading.RLock()
        self._syncing = False  # True while Python moves a GUI value (its callback then does nothing)
        model = self.robot
        if isinstance(model, RobotTree):
            self._chains = [(tip, chain, np.asarray(entries)) for tip, chain, entries in
                            zip(model.tips, model.chains, model.chain_joints)]
        else:
            self._chains = [(None, model, np.arange(model.dof))]
        self._base_pose = np.asarray(self._chains[0][1].base, dtype=float)
        self._reach = max(geometry.reach(chain) for _, chain, _ in self._chains)
        self._radius = 0.025 * self._reach
        self._targets = [normal_target(goal, goal.target) for goal in self.goals]
        self._q = self._home(frozen or {})
        self._result = None
        self._solve_time = 0.0
        self._link_poses = self.ik.fk(self._q)
        self._scene_note = ""
        self._start_server(host, port, verbose)
        try:
            self._build_goal_scene(urdf if urdf is not None else _model_urdf(robot, model))
            self._build_goal_gui()
            self._solve(self._targets)
            self._place_all()
        except BaseException:
            self.server.stop()
            raise

    # ----------------------------------------------------------------- public API
    @property
    def state(self) -> GoalsViewerState:
        with self._lock:
            r = self._result
            return GoalsViewerState(q=self._q.copy(), names=self.names, targets=tuple(_copy(t) for t in self._targets),
                                    result=r, goals=() if r is None else tuple(r.goals),
                                    success=bool(r is not None and r.success), solve_time_s=self._solve_time,
                                    link_poses={k: v.copy() for k, v in self._link_poses.items()})

    def goal_index(self, name_or_index) -> int:
        """The 0-based index of a goal given by its name or its index."""
        if isinstance(name_or_index, (int, np.integer)) and not isinstance(name_or_index, bool):
            if 0 <= int(name_or_index) < len(self.goals):
                return int(name_or_index)
            raise InvalidInputError(f"goal {int(name_or_index)} out of range 0..{len(self.goals) - 1}")
        if name_or_index in self.names:
            return self.names.index(name_or_index)
        raise InvalidInputError(f"unknown goal {name_or_index!r}; the goals: {', '.join(map(repr, self.names))}")

    def set_goal_target(self, name_or_index, target) -> GoalsViewerState:
        """Aim one goal (by name or index) at `target` (its form as in ``targets=``: see
        beekin.goals), move its gizmo or slider, and solve every goal, warm-started from the joint
        vector shown. A bad target is a one-line InvalidInputError, and nothing changes.

        Returns:
            the new state (GoalsViewerState).
        """
        with self._lock:
            i = self.goal_index(name_or_index)
            targets = list(self._targets)
            targets[i] = self._normal(i, target)
            self._solve(targets)
            self._place_all()  # its gizmo, and the rotation gizmos that sit at their links
            return self.state

    def set_goal_targets(self, targets) -> GoalsViewerState:
        """Aim several goals at once: a list with one entry per goal (None keeps a goal's target) or
        {goal name or index: target}; then one solve. A bad target changes nothing."""
        with self._lock:
            new = list(self._targets)
            if isinstance(targets, dict):
                items = [(self.goal_index(key), value) for key, value in targets.items()]
            elif isinstance(targets, (list, tuple)) and len(targets) == len(self.goals):
                items = [(i, value) for i, value in enumerate(targets) if value is not None]
            else:
                raise InvalidInputError(f"targets must be a list with one entry per goal ({len(self.goals)}) or a "
                                        "dict by goal name")
            for i, value in items:
                new[i] = self._normal(i, value)
            self._solve(new)
            self._place_all()
            return self.state

    def set_q(self, q) -> None:
        """Show the model at joint vector q (n,) [rad or m] without solving (the targets stay)."""
        from .. import _validate

        with self._lock:
            self._q = _validate.as_joint_vector(self.robot, q, "q").copy()
            self._draw()

    def set_target(self, *args, **kwargs):
        raise InvalidInputError("this viewer has goals: aim one with set_goal_target(name, target)")

    def set_solver(self, name: str):
        raise InvalidInputError("a viewer of goals solves them with the hybrid")

    def set_full_pose(self, full_pose: bool):
        raise InvalidInputError("a viewer of goals: each goal says what it asks (full_pose does not apply)")

    def show_solutions(self, show: bool = True):
        raise InvalidInputError("a viewer of goals draws one solution (no ghosts)")

    def show_path_pose(self, index: int):
        raise InvalidInputError("a viewer of goals plays no path")

    def show_obstacles(self, show: bool = True) -> None:
        raise InvalidInputError("a viewer of goals has no scene")

    # ----------------------------------------------------------------- internals
    def _home(self, frozen: dict) -> np.ndarray:
        model = self.robot
        q = 0.5 * (np.asarray(model.lower) + np.asarray(model.upper))
        q = np.where(np.asarray(model.continuous), 0.0, q)
        for name, value in frozen.items():
            q[list(model.joint_names).index(name)] = float(value)
        return q

    def _normal(self, i: int, target):
        """Goal i's target validated (normal_target), its error naming the goal."""
        try:
            return normal_target(self.goals[i], target)
        except InvalidInputError as exc:
            message = str(exc)
            raise InvalidInputError(message if self.names[i] in message else f"{self.names[i]}: {message}") from None

    def _solve(self, targets) -> None:
        """Solve every goal at `targets`, warm-started from the q shown; the state changes only
        when the solve returns."""
        start = time.perf_counter()
        result = self.ik.solve(targets=list(targets), x0=self._q, seed=self._seed)
        self._solve_time = time.perf_counter() - start
        self._targets = list(targets)
        self._result = result
        self._q = np.asarray(result.q, dtype=float).copy()
        self._draw()

    def _mesh_base_link(self) -> str | None:
        return self.robot.base if isinstance(self.robot, RobotTree) else super()._mesh_base_link()

    def _build_goal_scene(self, urdf) -> None:
        scene = self.server.scene
        scene.set_up_direction("+z")
        size = float(np.ceil(4 * self._reach) / 2)
        base = self._base_pose[:3, 3]
        scene.add_grid("/floor", width=size, height=size, plane="xy", cell_size=0.1, section_size=0.5,
                       position=(float(base[0]), float(base[1]), float(base[2])), plane_color=(235, 235, 235),
                       plane_opacity=0.6)
        self._mesh_urdf = None if urdf is None else self._load_urdf_meshes(Path(urdf))
        self._arms = [self._add_arm(f"/arm/{k}", ARM_COLOUR, None, frames=True, links=self._mesh_urdf is None,
                                    robot=chain) for k, (_, chain, _) in enumerate(self._chains)]
        self._link_frames = {link: scene.add_frame(f"/goal_links/{k}", axes_length=LINK_FRAME_SCALE * self._radius,
                                                   axes_radius=0.3 * self._radius)
                             for k, link in enumerate(self._link_poses)}
        self._gizmos: dict[int, object] = {}
        self._lines: dict[int, object] = {}
        scale, r = 0.25 * self._reach, self._radius
        for i, goal in enumerate(self.goals):
            if isinstance(goal, Joint):
                continue
            root = f"/goals/{i}"
            rotations_only = isinstance(goal, (Orientation, Direction))
            gizmo = scene.add_transform_controls(
                root, scale=scale, line_width=3.0, disable_rotations=isinstance(goal, (Position, LookAt)),
                disable_axes=rotations_only, disable_sliders=rotations_only)
            self._gizmos[i] = gizmo
            scene.add_label(f"{root}/label", goal.name, position=(0.0, 0.0, 0.6 * r))
            if isinstance(goal, (Pose, Bounds, Orientation)):
                scene.add_frame(f"{root}/axes", axes_length=0.4 * scale, axes_radius=0.3 * r)
            elif isinstance(goal, (Position, LookAt)):
                scene.add_icosphere(f"{root}/point", radius=1.2 * r, color=GOAL_COLOUR, cast_shadow=False)
            if isinstance(goal, (Axis, Direction)):  # the direction: the gizmo's z axis, as an arrow
                length = 0.6 * scale
                scene.add_cylinder(f"{root}/arrow", radius=0.35 * r, height=length, color=GOAL_COLOUR,
                                   position=(0.0, 0.0, 0.5 * length), cast_shadow=False)
                scene.add_icosphere(f"{root}/arrow_head", radius=0.9 * r, color=GOAL_COLOUR,
                                    position=(0.0, 0.0, length), cast_shadow=False)
            if isinstance(goal, LookAt):  # a line from the link to the point, posed at each redraw
                self._lines[i] = scene.add_cylinder(f"/goal_lines/{i}", radius=0.25 * r, height=1.0,
                                                    color=GOAL_COLOUR, opacity=0.7, cast_shadow=False)
            gizmo.on_update(lambda event, i=i: self._on_goal_drag(i, event))
        # the camera: on the base, the goals' links and their gizmos, far enough to hold them all
        points = np.array([base] + [pose[:3, 3] for pose in self._link_poses.values()]
                          + [np.asarray(self._gizmo_pose(i)[0], dtype=float) for i in self._gizmos])
        centre = points.mean(axis=0)
        extent = max(float(np.linalg.norm(points - centre, axis=1).max()), 0.5 * self._reach)
        eye = np.array([0.75, -0.95, 0.45]) / np.linalg.norm([0.75, -0.95, 0.45]) * 2.6 * extent
        self.server.initial_camera.position = tuple(centre + eye)
        self.server.initial_camera.look_at = tuple(centre)

    def _build_goal_gui(self) -> None:
        gui = self.server.gui
        model = self.robot
        tips = f", tips {', '.join(model.tips)}" if isinstance(model, RobotTree) else ""
        gui.add_markdown(f"**{model.name}**, {model.dof} joints{tips}, {len(self.goals)} goal(s)")
        self._status = gui.add_markdown("")
        self._goal_sliders: dict[int, object] = {}
        joint_goals = [i for i, goal in enumerate(self.goals) if isinstance(goal, Joint)]
        if joint_goals:
            with gui.add_folder("joint goals"):
                for i in joint_goals:
                    j = list(model.joint_names).index(self.goals[i].link)
                    lo, hi = float(model.lower[j]), float(model.upper[j])
                    slider = gui.add_slider(self.goals[i].name, min=lo, max=hi, step=(hi - lo) / 1000,
                                            initial_value=float(np.clip(self._targets[i], lo, hi)))
                    slider.on_update(lambda _, i=i: self._on_goal_slider(i))
                    self._goal_sliders[i] = slider
        types = model_joint_types(model)
        with gui.add_folder("joints", expand_by_default=False):
            self._sliders = []
            for j, name in enumerate(model.joint_names):
                lo, hi = float(model.lower[j]), float(model.upper[j])
                unit = "m" if int(types[j]) == 1 else "rad"
                self._sliders.append(gui.add_slider(f"{name} [{unit}]", min=lo, max=hi, step=(hi - lo) / 1000,
                                                    initial_value=float(np.clip(self._q[j], lo, hi)), disabled=True))

    def _gizmo_pose(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), rotation (3, 3)) of goal i's gizmo for its target now."""
        goal, target = self.goals[i], self._targets[i]
        link = self._link_poses.get(goal.link, np.eye(4))[:3, 3]
        if isinstance(goal, (Pose, Bounds)):
            return target[:3, 3], target[:3, :3]
        if isinstance(goal, (Position, LookAt)):
            return target, np.eye(3)
        if isinstance(goal, Orientation):
            return link, target
        if isinstance(goal, Axis):
            return target[0], self._keep_spin(i, target[1])
        return link, self._keep_spin(i, target)  # Direction

    def _keep_spin(self, i: int, direction) -> np.ndarray:
        """A rotation whose z axis is `direction`: the gizmo's own when it already points so (a
        drag's spin about the axis kept), else the shortest turn to it."""
        current = geometry.matrix_from_wxyz(self._gizmos[i].wxyz)
        if np.linalg.norm(current[:, 2] - direction) < 1e-9:
            return current
        return _along_z(direction)

    def _place(self, i: int) -> None:
        """Move goal i's gizmo (or slider) to its target."""
        self._syncing = True
        try:
            if i in self._gizmos:
                position, rotation = self._gizmo_pose(i)
                self._gizmos[i].position = np.asarray(position, dtype=float)
                self._gizmos[i].wxyz = geometry.wxyz(rotation)
            elif i in self._goal_sliders:
                slider = self._goal_sliders[i]
                slider.value = float(np.clip(self._targets[i], slider.min, slider.max))
        finally:
            self._syncing = False

    def _place_all(self) -> None:
        for i in range(len(self.goals)):
            self._place(i)

    def _target_from_gizmo(self, i: int):
        goal, gizmo = self.goals[i], self._gizmos[i]
        position = np.asarray(gizmo.position, dtype=float)
        rotation = geometry.matrix_from_wxyz(gizmo.wxyz)
        if isinstance(goal, (Pose, Bounds)):
            pose = np.eye(4)
            pose[:3, :3], pose[:3, 3] = rotation, position
            return pose
        if isinstance(goal, (Position, LookAt)):
            return position
        if isinstance(goal, Orientation):
            return rotation
        if isinstance(goal, Axis):
            return (position, rotation[:, 2])
        return rotation[:, 2]  # Direction

    def _on_goal_drag(self, i: int, event=None) -> None:
        """A browser dragged goal i's gizmo: solve at its new pose."""
        with self._lock:
            if self._syncing:
                return
            try:
                targets = list(self._targets)
                targets[i] = self._normal(i, self._target_from_gizmo(i))
                self._solve(targets)
                if getattr(event, "phase", "end") == "end":  # the rotation gizmos follow their links
                    for k in self._gizmos:
                        if isinstance(self.goals[k], (Orientation, Direction)):
                            self._place(k)
            except Exception as exc:  # shown in the panel: a drag must not kill the server thread
                self._status.content = f"error: {exc}"

    def _on_goal_slider(self, i: int) -> None:
        with self._lock:
            if self._syncing:
                return
            try:
                targets = list(self._targets)
                targets[i] = self._normal(i, float(self._goal_sliders[i].value))
                self._solve(targets)
            except Exception as exc:
                self._status.content = f"error: {exc}"

    def _draw(self) -> None:
        for nodes, (_, chain, entries) in zip(self._arms, self._chains):
            self._pose_arm(nodes, self._q[entries], robot=chain)
        self._pose_meshes(self._base_pose)
        self._link_poses = self.ik.fk(self._q)
        for link, frame in self._link_frames.items():
            pose = self._link_poses[link]
            frame.position, frame.wxyz = pose[:3, 3], geometry.wxyz(pose[:3, :3])
        for i, line in self._lines.items():  # LookAt: the link to the point
            start, end = self._link_poses[self.goals[i].link][:3, 3], self._targets[i]
            segment = geometry.segment_poses(np.array([start, end]))
            if segment:
                centre, quat, length = segment[0]
                line.position, line.wxyz, line.scale = centre, quat, (1.0, 1.0, length)
            line.visible = bool(segment)
        self._update_panel()

    def _update_panel(self) -> None:
        for slider, value in zip(self._sliders, self._q):
            slider.value = float(np.clip(value, slider.min, slider.max))
        r = self._result
        if r is None:
            self._status.content = ""
            return
        verdict = "every goal reached" if r.success else "**not every goal reached** (best answer shown)"
        rows = [f"{verdict}  \ntime per solve {1e3 * self._solve_time:.2f} ms", "",
                "| goal | position | angle | |", "|---|---|---|---|"]
        for report in r.goals:
            position = "" if report.position_error is None else _error(report, report.position_error, "m")
            angle = "" if report.angle_error is None else _error(report, report.angle_error, "rad")
            rows.append(f"| {report.name} | {position} | {angle} | {'ok' if report.success else '**miss**'} |")
        model = self.robot
        rows += ["", "| joint | value | limits |", "|---|---|---|"]
        for j, value in enumerate(self._q):
            rows.append(f"| {model.joint_names[j]} | {value:.4f} | [{model.lower[j]:.3g}, {model.upper[j]:.3g}] |")
        self._status.content = "\n".join(rows)


def _error(report, value: float, unit: str) -> str:
    """A goal's error in the panel: a Joint goal's in its joint's unit."""
    if report.kind == "Joint":
        return f"{value:.2e}"
    return f"{value:.2e} {unit}"


def _copy(target):
    if isinstance(target, tuple):
        return tuple(np.array(t) for t in target)
    return np.array(target) if isinstance(target, np.ndarray) else target


def _model_urdf(robot, model):
    """The URDF file behind the model: the path it was given as, or the file a loaded model came from."""
    found = _urdf_path(robot)
    if found is not None:
        return found
    first = model.chains[0] if isinstance(model, RobotTree) else model
    origin = ORIGINS.get(first)
    if origin is None or not str(origin[0]).lower().endswith(".urdf"):
        return None
    path = Path(origin[0])
    return path if path.is_file() else None
