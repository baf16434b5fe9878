"""The interactive viewer: a viser server showing an arm, a draggable target and a live IK solve.

The server runs in viser's own background threads; every call here returns at once, so a script
(or `beekin view`) keeps its main thread free and Ctrl-C stops it promptly. All state changes go
through one lock, whether they come from a browser (dragging the gizmo, the GUI panel) or from
Python (:meth:`Viewer.set_target`, :meth:`Viewer.set_q`, ...), so tests drive it without a browser.
"""

from __future__ import annotations

import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..api import solve
from ..exceptions import BeekinError, InvalidInputError
from ..kinematics.fk import as_joint_vector, fk
from ..api import solve_all
from ..orientation import rpy_to_matrix
from ..robot.library import load_robot
from ..robot.tree import RobotTree
from ..scene import Scene, load_scene
from ..solvers import solver_names
from . import geometry

ARM_COLOUR = (235, 110, 20)      # the arm's links: a saturated orange (the browser test looks for it)
JOINT_COLOUR = (60, 60, 70)      # joint spheres
GHOST_COLOUR = (40, 120, 230)    # other solutions, translucent
GHOST_OPACITY = 0.3
OBSTACLE_COLOUR = (120, 120, 130)  # scene obstacles, translucent grey
OBSTACLE_OPACITY = 0.45


def _viser():
    try:
        import viser
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise InvalidInputError("the viewer needs viser: pip install 'beekin[view]'") from exc
    return viser


@dataclass(frozen=True)
class ViewerState:
    """What the viewer shows now.

    Attributes:
        q: (n,) joint vector of the arm [rad or m].
        target: (4, 4) target pose in the world frame [m] (the gizmo's pose).
        result: the last IKResult (None before the first solve and while playing a path).
        solver: the solver's registry name. full_pose: position and orientation (True) or position only.
        solve_time_s: wall time of the last solve [s], as measured around beekin.solve.
        solutions: (k, n) the other solutions drawn as ghosts (k = 0 when hidden).
        path_index: the pose of the played path shown, or None.
        path_note: the panel's line for that pose (a planned path's switch into it, its nearness to
            a singularity, the plan's switches), or "".
    """

    q: np.ndarray
    target: np.ndarray
    result: object
    solver: str
    full_pose: bool
    solve_time_s: float
    solutions: np.ndarray
    path_index: int | None = None
    path_note: str = ""


@dataclass
class _ArmNodes:
    links: list = field(default_factory=list)
    joints: list = field(default_factory=list)
    frames: list = field(default_factory=list)


class Viewer:
    """A browser viewer of `robot` with a draggable target solved live.

    Args:
        robot: a Robot, a built-in name or a robot file (as beekin.load_robot). A URDF file path
            (or `urdf=`) draws the file's visual meshes when they load; otherwise links are capsules.
        host: interface to bind (default 127.0.0.1, this machine only): a name or address of this
            machine; another is an InvalidInputError at once, and an address beyond this machine
            (0.0.0.0, ::, a network interface) a UserWarning naming what was bound. port: the port
            to listen on (0: any free one, see :attr:`url`); a port in use, or one not allowed, is
            an InvalidInputError at once.
        solver: registry name of the solver used live. full_pose: solve for position and orientation.
        seed: int seed of every solve (the same drag gives the same answers).
        path: optional table written by `beekin solve-path` (one column per joint) played with a slider;
            a planned path's (`--plan`) switches and poses near a singularity are said in the panel,
            and its switches marked under the slider.
        urdf: optional URDF file whose meshes draw `robot` (its joint names must match).
        verbose: let viser print its own banner.
        goals, frozen: refused here: an IK of goals (beekin.goals; a RobotTree too) is shown by
            beekin.viewer.GoalsViewer, one gizmo per goal, every goal solved together.
    """

    def __init__(self, robot, *, host: str = "127.0.0.1", port: int = 8080, solver: str = "hybrid",
                 full_pose: bool = True, seed: int = 0, path=None, urdf=None, scene=None,
                 verbose: bool = False, goals=None, frozen=None):
        _viser()
        if goals is not None or frozen is not None or isinstance(robot, RobotTree):
            raise InvalidInputError("an IK of goals (or a robot of several tips) is shown by "
                                    "beekin.viewer.GoalsViewer(model, goals=[...], frozen=...)")
        self.robot = load_robot(robot)
        self._scene = None if scene is None else (scene if isinstance(scene, Scene) else load_scene(scene))
        self._avoid = self._scene is not None  # solves keep clear of the scene while the robot has shapes for it
        self._obstacles: list = []
        if solver not in solver_names():
            raise InvalidInputError(f"unknown solver {solver!r}; choose from {', '.join(solver_names())}")
        self._lock = threading.RLock()
        self._solver = solver
        self._full_pose = bool(full_pose)
        self._seed = int(seed)
        self._show_ghosts = False
        self._path, self._path_switch, self._path_singular = (None, None, None) if path is None else _read_path_table(
            self.robot, path)
        self._path_index: int | None = None
        self._reach = geometry.reach(self.robot)
        self._radius = 0.025 * self._reach
        self._q = self._home()
        self._target = fk(self.robot, self._q)
        self._result = None
        self._solve_time = 0.0
        self._solutions = np.empty((0, self.robot.dof))
        self._ghosts: list[_ArmNodes] = []

        self._start_server(host, port, verbose)
        try:
            self._build_scene(urdf if urdf is not None else _urdf_path(robot))
            self._build_gui()
            self._solve_now()
        except BaseException:
            self.server.stop()
            raise

    def _start_server(self, host: str, port: int, verbose: bool) -> None:
        """Start viser's server on host:port, each address checked first (a one-line InvalidInputError
        when it cannot be listened on; a UserWarning for an address beyond this machine)."""
        viser = _viser()
        addresses = check_bind(host, port)  # before viser, whose server thread hangs on a failed bind
        self.server = viser.ViserServer(host=host, port=port, verbose=verbose)
        try:
            bound = self.server.get_port()
            if port and bound != port:  # taken between the check and viser's bind: viser moved on
                raise InvalidInputError(f"port {port} on {_shown(addresses[0][0])} is in use; choose another port "
                                        "(--port), or 0 for any free one")
            self._addresses = [(address, bound) for address, _ in addresses]
            if not all(_is_loopback(address) for address, _ in addresses):
                warnings.warn(f"the viewer listens on {self.address}, {_reach_text(addresses)}: anyone who can "
                              "reach this machine there can see the robot and drive the solver (host 127.0.0.1 keeps "
                              "it to this machine)", UserWarning, stacklevel=3)
        except BaseException:
            self.server.stop()
            raise

    # ----------------------------------------------------------------- public API
    @property
    def address(self) -> str:
        """The addresses really listened on, ``HOST:PORT`` (numeric; ``0.0.0.0`` / ``[::]``: every
        interface), comma-separated when a host name stands for several."""
        return ", ".join(f"{_shown(a)}:{port}" for a, port in self._addresses)

    @property
    def url(self) -> str:
        """The address to open in a browser: the one listened on (the port really bound), or, for
        every interface, this machine's own loopback address."""
        address, port = self._addresses[0]
        if _is_wildcard(address):
            address = "::1" if ":" in address else "127.0.0.1"
        return f"http://{_shown(address)}:{port}"

    @property
    def state(self) -> ViewerState:
        with self._lock:
            return ViewerState(q=self._q.copy(), target=self._target.copy(), result=self._result,
                               solver=self._solver, full_pose=self._full_pose, solve_time_s=self._solve_time,
                               solutions=self._solutions.copy(), path_index=self._path_index,
                               path_note="" if self._path_index is None else self._path_note(self._path_index))

    def set_target(self, pose=None, *, position=None, orientation=None):
        """Move the target (and its gizmo) and solve, warm-started from the current answer.

        Args:
            pose: (4, 4) target pose [m]; or give `position` (3,) [m] and optionally `orientation`
                (3, 3) rotation matrix (default: keep the current orientation).
        Returns:
            the IKResult of the solve.
        """
        with self._lock:
            target = self._target.copy()
            if pose is not None:
                target = np.asarray(pose, dtype=float)
                if target.shape != (4, 4) or not np.all(np.isfinite(target)):
                    raise InvalidInputError(f"target pose must be a finite (4, 4) matrix; got shape {target.shape}")
            if position is not None:
                target[:3, 3] = np.asarray(position, dtype=float).reshape(3)
            if orientation is not None:
                target[:3, :3] = np.asarray(orientation, dtype=float).reshape(3, 3)
            self._target = target
            self._gizmo.position = target[:3, 3]
            self._gizmo.wxyz = geometry.wxyz(target[:3, :3])
            return self._solve_now(ghosts=True)

    def set_q(self, q) -> None:
        """Show the arm at joint vector q (n,) [rad or m] without solving (the target stays)."""
        with self._lock:
            self._q = as_joint_vector(self.robot, q).copy()
            self._draw()

    def set_solver(self, name: str):
        """Solve with another registered solver from now on (and solve the current target again)."""
        if name not in solver_names():
            raise InvalidInputError(f"unknown solver {name!r}; choose from {', '.join(solver_names())}")
        with self._lock:
            self._solver = name
            if self._solver_box.value != name:
                self._solver_box.value = name
            return self._solve_now(ghosts=True)

    def set_full_pose(self, full_pose: bool):
        """Solve for position and orientation (True) or position only (False), then solve again."""
        with self._lock:
            self._full_pose = bool(full_pose)
            if self._full_box.value != self._full_pose:
                self._full_box.value = self._full_pose
            return self._solve_now(ghosts=True)

    def show_solutions(self, show: bool = True) -> np.ndarray:
        """Draw (or hide) every distinct solution of the target (beekin.solve_all) as translucent
        ghosts; returns them, (k, n)."""
        with self._lock:
            self._show_ghosts = bool(show)
            if self._ghost_box.value != self._show_ghosts:
                self._ghost_box.value = self._show_ghosts
            self._update_ghosts()
            return self._solutions.copy()

    def show_path_pose(self, index: int) -> np.ndarray:
        """Show pose `index` (0-based) of the played path; returns its joint vector (n,)."""
        if self._path is None:
            raise InvalidInputError("no path was given to the viewer")
        index = int(index)
        if not 0 <= index < len(self._path):
            raise InvalidInputError(f"path pose {index} out of range 0..{len(self._path) - 1}")
        with self._lock:
            self._path_index = index
            self._q = self._path[index].copy()
            self._result = None
            self._target = fk(self.robot, self._q)
            self._gizmo.position = self._target[:3, 3]
            self._gizmo.wxyz = geometry.wxyz(self._target[:3, :3])
            if self._path_slider.value != index:
                self._path_slider.value = index
            self._draw()
            return self._q.copy()

    def close(self) -> None:
        """Stop the server and its threads."""
        self.server.stop()

    def wait(self) -> None:
        """Block until Ctrl-C (KeyboardInterrupt propagates after the server has stopped)."""
        try:
            while True:
                time.sleep(0.2)
        finally:
            self.close()

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ----------------------------------------------------------------- internals
    def _home(self) -> np.ndarray:
        r = self.robot
        q = 0.5 * (np.asarray(r.lower) + np.asarray(r.upper))
        q = np.where(np.asarray(r.continuous), 0.0, q)
        if self._path is not None:
            q = self._path[0].copy()
        return q

    def _solve_now(self, ghosts: bool = False):
        position = self._target[:3, 3]
        orientation = self._target[:3, :3] if self._full_pose else None
        start = time.perf_counter()
        result = None
        if self._avoid:
            try:
                result = solve(self.robot, position, orientation=orientation, solver=self._solver, seed=self._seed,
                               x0=self._q, scene=self._scene)
            except BeekinError as exc:  # e.g. a robot without collision shapes: draw the scene, solve without it
                self._avoid = False
                self._scene_note = f"obstacles drawn, not avoided: {exc}"
        if result is None:
            result = solve(self.robot, position, orientation=orientation, solver=self._solver, seed=self._seed,
                           x0=self._q)
        self._solve_time = time.perf_counter() - start
        self._result = result
        self._q = np.asarray(result.q, dtype=float).copy()
        self._path_index = None
        self._draw()
        if ghosts and self._show_ghosts:
            self._update_ghosts()
        return result

    def _update_ghosts(self) -> None:
        for nodes in self._ghosts:
            for handle in nodes.links + nodes.joints + nodes.frames:
                handle.remove()
        self._ghosts = []
        self._solutions = np.empty((0, self.robot.dof))
        if not self._show_ghosts:
            return
        orientation = self._target[:3, :3] if self._full_pose else None
        found = solve_all(self.robot, self._target[:3, 3], orientation=orientation, solver=self._solver,
                          seed=self._seed, max_solutions=16, attempts=60, patience=20,
                          scene=self._scene if self._avoid else None)
        qs = np.array([r.q for r in found if r.success]).reshape(-1, self.robot.dof)
        qs = qs[geometry.joint_distance(self.robot, qs, self._q) > 1e-3]  # the arm itself is no ghost
        self._solutions = qs
        for k, q in enumerate(qs):
            nodes = self._add_arm(f"/ghosts/{k}", GHOST_COLOUR, GHOST_OPACITY, frames=False)
            self._pose_arm(nodes, q)
            self._ghosts.append(nodes)
        self._ghost_text.content = f"{len(qs) + 1} distinct solution(s) of this target: the arm and {len(qs)} ghost(s)"

    def _build_scene(self, urdf) -> None:
        scene = self.server.scene
        scene.set_up_direction("+z")
        size = float(np.ceil(4 * self._reach) / 2)
        floor_z = float(self.robot.base[2, 3])
        scene.add_grid("/floor", width=size, height=size, plane="xy", cell_size=0.1, section_size=0.5,
                       position=(float(self.robot.base[0, 3]), float(self.robot.base[1, 3]), floor_z),
                       plane_color=(235, 235, 235), plane_opacity=0.6)
        self._scene_note = ""
        if self._scene is not None:
            self._add_obstacles(scene, size)
        self._mesh_urdf = None
        if urdf is not None:
            self._mesh_urdf = self._load_urdf_meshes(Path(urdf))
        self._arm = self._add_arm("/arm", ARM_COLOUR, None, frames=True, links=self._mesh_urdf is None)
        self._gizmo = scene.add_transform_controls("/target", scale=0.3 * self._reach, line_width=3.0,
                                                   position=self._target[:3, 3],
                                                   wxyz=geometry.wxyz(self._target[:3, :3]))
        scene.add_frame("/target/axes", axes_length=0.12 * self._reach, axes_radius=0.08 * self._radius)
        self._gizmo.on_update(self._on_drag)
        eye = np.array([0.75, -0.95, 0.45]) * self._reach
        centre = self._target[:3, 3] * 0.5 + self.robot.base[:3, 3] * 0.5
        self.server.initial_camera.position = tuple(centre + eye)
        self.server.initial_camera.look_at = tuple(centre)

    def _add_obstacles(self, scene, size: float) -> None:
        """Draw every obstacle of the scene, translucent: spheres, boxes, capsules (a cylinder and two
        end spheres) and half-spaces (a thin slab of the floor's size on the boundary plane)."""
        for k, ob in enumerate(self._scene.obstacles):
            p, root = ob.params, f"/scene/{k}"
            style = dict(color=OBSTACLE_COLOUR, opacity=OBSTACLE_OPACITY)
            if ob.shape == "sphere":
                nodes = [scene.add_icosphere(root, radius=float(p["radius"]), position=tuple(p["center"]), **style)]
            elif ob.shape == "box":
                nodes = [scene.add_box(root, dimensions=tuple(p["size"]), position=tuple(p["center"]),
                                       wxyz=tuple(geometry.wxyz(rpy_to_matrix(p["rpy"]))), **style)]
            elif ob.shape == "capsule":
                a, b, r = np.asarray(p["a"]), np.asarray(p["b"]), float(p["radius"])
                nodes = [scene.add_icosphere(f"{root}/a", radius=r, position=tuple(a), **style),
                         scene.add_icosphere(f"{root}/b", radius=r, position=tuple(b), **style)]
                for centre, quat, length in geometry.segment_poses(np.array([a, b])):
                    nodes.append(scene.add_cylinder(f"{root}/body", radius=r, height=length, position=tuple(centre),
                                                    wxyz=tuple(quat), **style))
            else:  # halfspace: the solid side is normal . x < offset; its boundary drawn as a thin slab
                n = np.asarray(p["normal"], dtype=float)
                centre = self.robot.base[:3, 3] + (float(p["offset"]) - n @ self.robot.base[:3, 3]) * n
                quat = geometry.segment_poses(np.array([centre - n, centre]))[0][1]  # local z along the normal
                nodes = [scene.add_box(root, dimensions=(size, size, 0.004), position=tuple(centre),
                                       wxyz=tuple(quat), **style)]
            self._obstacles.extend(nodes)

    def show_obstacles(self, show: bool = True) -> None:
        """Show or hide the scene's obstacles (solves keep avoiding them either way)."""
        with self._lock:
            for node in self._obstacles:
                node.visible = bool(show)

    def _mesh_base_link(self) -> str | None:
        """The robot's base link in its URDF (None: the file's root)."""
        return _chain_base(self.robot.source)

    def _load_urdf_meshes(self, path: Path):
        """ViserUrdf of the file when its visual meshes load, else None (capsules are drawn)."""
        try:
            import yourdfpy
            from viser.extras import ViserUrdf

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                model = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=True)
            if model.scene is None or not model.scene.geometry:
                return None
            names = list(model.actuated_joint_names)
            if not set(self.robot.joint_names) <= set(names):
                return None
            base_link = self._mesh_base_link() or model.base_link
            frame = self.server.scene.add_frame("/urdf", show_axes=False)
            viewer_urdf = ViserUrdf(self.server, model, root_node_name="/urdf")
            return {"model": model, "handle": viewer_urdf, "frame": frame, "names": names, "base": base_link}
        except Exception:  # a file whose meshes do not load is drawn with capsules
            return None

    def _add_arm(self, root: str, colour, opacity, *, frames: bool, links: bool = True, robot=None) -> _ArmNodes:
        """The nodes of one chain (default the robot's own): capsule links, joint spheres, frames."""
        robot = self.robot if robot is None else robot
        scene = self.server.scene
        nodes = _ArmNodes()
        segments = len(robot.pre) + 1
        if links:
            for i in range(segments):
                nodes.links.append(scene.add_cylinder(f"{root}/link_{i}", radius=self._radius, height=1.0,
                                                      color=colour, opacity=opacity, cast_shadow=False))
            for i in range(len(robot.joint_types) + 2):  # every chain joint, mimic ones too
                nodes.joints.append(scene.add_icosphere(f"{root}/joint_{i}", radius=1.35 * self._radius,
                                                        color=JOINT_COLOUR if opacity is None else colour,
                                                        opacity=opacity, cast_shadow=False))
        if frames:
            for i in range(robot.dof + 2):
                nodes.frames.append(scene.add_frame(f"{root}/frame_{i}", axes_length=3.5 * self._radius,
                                                    axes_radius=0.18 * self._radius))
        return nodes

    def _pose_arm(self, nodes: _ArmNodes, q, robot=None) -> None:
        """Pose one chain's nodes (default the robot's own) at its joint vector q."""
        frames = geometry.arm_frames(self.robot if robot is None else robot, q)
        points = frames[:, :3, 3]
        if nodes.links:
            segments = geometry.segment_poses(points)
            for i, handle in enumerate(nodes.links):
                if i < len(segments):
                    centre, quat, length = segments[i]
                    handle.position, handle.wxyz, handle.scale = centre, quat, (1.0, 1.0, length)
                    handle.visible = True
                else:
                    handle.visible = False
            for handle, point in zip(nodes.joints, points):
                handle.position = point
        for handle, frame in zip(nodes.frames, frames):
            handle.position = frame[:3, 3]
            handle.wxyz = geometry.wxyz(frame[:3, :3])

    def _draw(self) -> None:
        self._pose_arm(self._arm, self._q)
        self._pose_meshes(self.robot.base)
        self._update_panel()

    def _pose_meshes(self, base_pose) -> None:
        """The URDF's meshes at the joint vector shown, its base link at base_pose (4, 4)."""
        if self._mesh_urdf is None:
            return
        m = self._mesh_urdf
        values = dict(zip(self.robot.joint_names, self._q))
        cfg = np.array([values.get(name, 0.0) for name in m["names"]])
        m["handle"].update_cfg(cfg)
        to_base = m["model"].get_transform(m["base"], m["model"].base_link)
        root = np.asarray(base_pose) @ np.linalg.inv(to_base)
        m["frame"].position = root[:3, 3]
        m["frame"].wxyz = geometry.wxyz(root[:3, :3])

    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.add_markdown(f"**{self.robot.name}**, {self.robot.dof} joints")
        self._solver_box = gui.add_dropdown("solver", tuple(solver_names()), initial_value=self._solver)
        self._full_box = gui.add_checkbox("full pose (position + orientation)", self._full_pose)
        self._ghost_box = gui.add_checkbox("all solutions (ghosts)", False)
        self._obstacle_box = None
        if self._scene is not None:
            self._obstacle_box = gui.add_checkbox("scene obstacles", True)
            self._obstacle_box.on_update(lambda _: self._from_gui(self.show_obstacles, self._obstacle_box.value))
        self._status = gui.add_markdown("")
        self._ghost_text = gui.add_markdown("")
        with gui.add_folder("joints"):
            self._sliders = []
            for j in range(self.robot.dof):
                lo, hi = float(self.robot.lower[j]), float(self.robot.upper[j])
                unit = "m" if int(self.robot.dof_types[j]) == 1 else "rad"
                name = self.robot.joint_names[j] if j < len(self.robot.joint_names) else f"q{j + 1}"
                self._sliders.append(gui.add_slider(f"{name} [{unit}]", min=lo, max=hi, step=(hi - lo) / 1000,
                                                    initial_value=float(np.clip(self._q[j], lo, hi)),
                                                    disabled=True))
        self._path_slider = None
        if self._path is not None:
            self._path_slider = gui.add_slider("path pose", min=0, max=max(len(self._path) - 1, 1), step=1,
                                               initial_value=0, marks=path_marks(len(self._path), self._path_switch))
            self._path_slider.on_update(lambda _: self._from_gui(self.show_path_pose, int(self._path_slider.value)))
        self._solver_box.on_update(lambda _: self._from_gui(self.set_solver, self._solver_box.value))
        self._full_box.on_update(lambda _: self._from_gui(self.set_full_pose, self._full_box.value))
        self._ghost_box.on_update(lambda _: self._from_gui(self.show_solutions, self._ghost_box.value))

    def _from_gui(self, method, value) -> None:
        try:
            method(value)
        except Exception as exc:  # shown in the panel: a browser click must not kill the server thread
            self._status.content = f"error: {exc}"

    def _on_drag(self, event) -> None:
        with self._lock:
            target = self._target.copy()
            target[:3, 3] = np.asarray(self._gizmo.position, dtype=float)
            target[:3, :3] = geometry.matrix_from_wxyz(self._gizmo.wxyz)
            self._target = target
            try:
                self._solve_now(ghosts=getattr(event, "phase", "end") == "end")
            except Exception as exc:
                self._status.content = f"error: {exc}"

    def _path_note(self, index: int) -> str:
        """The panel's line for pose `index` of the played path: a planned path's switch into it and
        its nearness to a singularity said, with the plan's switches listed."""
        text = f"path pose {index}"
        if self._path_switch is not None and self._path_switch[index]:
            text += ": **switch** (the arm jumps between branches to reach this pose)"
        if self._path_singular is not None and self._path_singular[index]:
            text += "  \nnear a singularity"
        if self._path_switch is not None:
            at = np.flatnonzero(self._path_switch).tolist()
            text += ("  \nplanned without a switch" if not at else
                     f"  \n{len(at)} switch(es), into pose(s) {', '.join(map(str, at[:12]))}{' ...' if len(at) > 12 else ''}")
        return text

    def _update_panel(self) -> None:
        for slider, value in zip(self._sliders, self._q):
            slider.value = float(np.clip(value, slider.min, slider.max))
        r = self._result
        if r is None:
            text = "" if self._path_index is None else self._path_note(self._path_index)
        else:
            rot = "n/a (position only)" if r.orientation_error is None else f"{np.degrees(r.orientation_error):.3g} deg"
            verdict = "reached" if r.success else "**not reached** (best answer shown)"
            text = (f"solver **{r.solver}**: {verdict}  \nposition error {r.position_error:.2e} m  \n"
                    f"orientation error {rot}  \ntime per solve {1e3 * self._solve_time:.2f} ms")
            clearance = getattr(r, "min_clearance", None)
            if self._avoid and clearance is not None:
                text += f"  \nclearance {clearance:.3f} m ({'collision-free' if r.collision_free else 'in collision'})"
            if self._scene_note:
                text += f"  \n{self._scene_note}"
        rows = ["| joint | value | limits |", "|---|---|---|"]
        for j, value in enumerate(self._q):
            rows.append(f"| {j + 1} | {value:.4f} | [{self.robot.lower[j]:.3g}, {self.robot.upper[j]:.3g}] |")
        self._status.content = text + "\n\n" + "\n".join(rows)


MAX_SWITCH_MARKS = 40  # switch poses marked on the path slider at most (the first ones); the panel lists them all
MAX_SWITCH_LABELS = 8  # marks labelled "switch" at most: more would overlap on the slider


def path_marks(m: int, switch) -> tuple | None:
    """The marks under the path slider of m poses: the first and last pose numbered, and each pose
    a planned path switches into (switch (m,) bool; None for an unplanned table: no marks) marked,
    labelled "switch" while there are at most MAX_SWITCH_LABELS of them."""
    if switch is None:
        return None
    at = np.flatnonzero(switch)[:MAX_SWITCH_MARKS].tolist()
    label = "switch" if len(at) <= MAX_SWITCH_LABELS else None
    ends = {0: "0", max(m - 1, 1): str(max(m - 1, 1))}
    marks = [(i, label) if label else i for i in at]
    marks += [(i, text) for i, text in ends.items() if i not in at]
    return tuple(sorted(marks, key=lambda x: x[0] if isinstance(x, tuple) else x))


def read_joint_path(robot, path) -> np.ndarray:
    """Joint vectors (m, n) [rad or m] from a table written by `beekin solve-path` (with or without
    --plan; one column per joint, named after the robot's joints, or q_1 .. q_n; .csv or .parquet)."""
    return _read_path_table(robot, path)[0]


def _read_path_table(robot, path) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(q (m, n), switch (m,) bool or None, singular (m,) bool or None) of a `beekin solve-path`
    table: a planned path's table (--plan) says which steps switch branch and which poses lie near a
    singularity."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"--path {str(path)!r}: no such file")
    frame = pd.read_parquet(path) if path.suffix.lower() == ".parquet" else pd.read_csv(path)
    numbered = [f"q_{j + 1}" for j in range(robot.dof)]
    named = list(robot.joint_names)
    columns = named if len(set(named)) == robot.dof and all(c in frame.columns for c in named) else numbered
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise InvalidInputError(f"{path}: missing column(s) {', '.join(missing)} for {robot.name}'s "
                                f"{robot.dof} joints (a table written by `beekin solve-path`)")
    if columns is numbered and f"q_{robot.dof + 1}" in frame.columns:
        raise InvalidInputError(f"{path}: has more joint columns than {robot.name}'s {robot.dof} joints")
    q = frame[columns].to_numpy(dtype=float)
    if len(q) == 0:
        raise InvalidInputError(f"{path}: the path has no poses")
    bad = np.flatnonzero(~np.all(np.isfinite(q), axis=1))
    if len(bad):
        raise InvalidInputError(f"{path}: row {int(bad[0])} holds a missing or non-finite joint value")
    marks = []
    for name in ("switch", "singular"):
        if name not in frame.columns:
            marks.append(None)
            continue
        values = frame[name].astype(str).str.strip().str.lower()
        if not values.isin(["true", "false"]).all():
            raise InvalidInputError(f"{path}: column {name!r} holds something other than True / False")
        marks.append((values == "true").to_numpy())
    return q, marks[0], marks[1]


def _urdf_path(robot):
    """The URDF file behind a robot given as a path string (``arm.urdf`` or ``arm.urdf:TIP``), else None
    (``arm.urdf.xacro`` is no URDF file: an ``arm.urdf`` beside it is another robot's)."""
    if not isinstance(robot, (str, Path)):
        return None
    import re

    match = re.search(r"\.urdf(?=$|:)", str(robot), flags=re.IGNORECASE)
    if match is None:
        return None
    candidate = Path(str(robot)[:match.end()])
    return candidate if candidate.is_file() else None


def check_bind(host: str, port: int) -> list[tuple[str, int]]:
    """[(numeric address, port)] that a server on `host`:`port` listens on, each checked now by binding
    it as asyncio's server will (SO_REUSEADDR; IPv6 sockets IPv6-only); an InvalidInputError when
    `host` is no name or address of this machine, or the port is in use or not allowed. Host "" is
    every interface."""
    import errno
    import socket

    if not isinstance(port, int) or isinstance(port, bool) or not 0 <= port <= 65535:
        raise InvalidInputError(f"port {port!r}: use an integer 0 .. 65535 (0: any free port)")
    try:
        infos = socket.getaddrinfo(host or None, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (socket.gaierror, UnicodeError, ValueError) as exc:
        why = getattr(exc, "strerror", None) or str(exc)
        raise InvalidInputError(f"host {host!r} is no name or address of this machine ({why}); use 127.0.0.1 "
                                "(this machine only), one of its own addresses, or 0.0.0.0 (every interface)") from None
    out: list[tuple[str, int]] = []
    sockets = []
    try:
        for family, kind, proto, _, address in dict.fromkeys(infos):
            numeric = address[0]
            try:
                sock = socket.socket(family, kind, proto)
            except OSError:  # an address family this machine lacks: asyncio skips it too
                continue
            sockets.append(sock)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if family == socket.AF_INET6 and hasattr(socket, "IPPROTO_IPV6"):
                sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            try:
                sock.bind(address)
            except OSError as exc:
                where = f"{_shown(numeric)}:{port}"
                if exc.errno == errno.EADDRNOTAVAIL:
                    raise InvalidInputError(f"host {host!r} ({numeric}) is not an address of this machine; use "
                                            "127.0.0.1 (this machine only), one of its own addresses, or 0.0.0.0 "
                                            "(every interface)") from None
                if exc.errno == errno.EADDRINUSE:
                    raise InvalidInputError(f"port {port} on {_shown(numeric)} is in use; choose another port "
                                            "(--port), or 0 for any free one") from None
                if exc.errno in (errno.EACCES, errno.EPERM):
                    raise InvalidInputError(f"cannot listen on {where}: permission denied (ports below 1024 need "
                                            "privileges); choose another port (--port), or 0 for any free one") from None
                raise InvalidInputError(f"cannot listen on {where}: {exc.strerror or exc}") from None
            out.append((numeric, port))
    finally:
        for sock in sockets:
            sock.close()
    if not out:
        raise InvalidInputError(f"host {host!r} gives no address to listen on")
    return out


def _shown(address: str) -> str:
    """A numeric address as written before ``:PORT`` (IPv6 in brackets)."""
    return f"[{address}]" if ":" in address else address


def _is_wildcard(address: str) -> bool:
    return address in ("0.0.0.0", "::")


def _is_loopback(address: str) -> bool:
    import ipaddress

    try:
        return ipaddress.ip_address(address.split("%", 1)[0]).is_loopback
    except ValueError:
        return False


def _reach_text(addresses) -> str:
    """Where the addresses listened on can be reached from, in words."""
    if any(_is_wildcard(a) for a, _ in addresses):
        return "every network interface of this machine"
    return "a network interface of this machine"


def _chain_base(source: str) -> str | None:
    """The base link named in a URDF robot's source (``"URDF arm.urdf, chain BASE -> TIP"``)."""
    marker = ", chain "
    if marker not in source or " -> " not in source:
        return None
    return source.split(marker, 1)[1].split(" -> ", 1)[0].strip()
