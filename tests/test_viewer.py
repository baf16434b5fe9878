"""The browser viewer: driven through its Python API, and loaded in a real headless Chromium.

The screenshot test needs Debian's `chromium` (installed by `make test` when missing); without it
that test is skipped and says why. With BEEKIN_DOCS_IMAGES=1 the screenshot is also written to
docs/viewer.png, so the docs show what the tests' own browser drew.
"""

import os
import shutil
import signal
import socket
import subprocess
import sys
import urllib.request
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("viser")

import beekin  # noqa: E402
from beekin.exceptions import InvalidInputError  # noqa: E402
from beekin.viewer import GoalsViewer, Viewer  # noqa: E402
from beekin.viewer.app import MAX_SWITCH_MARKS  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ROBOT = "puma560"
# A configuration away from the viewer's start; its FK is a reachable full-pose target.
Q_NEW = np.array([0.4, -1.3, 1.2, 0.8, 0.6, -0.3])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture()
def viewer():
    v = Viewer(ROBOT, port=_free_port())
    yield v
    v.close()


def test_binds_to_localhost_by_default(viewer):
    assert viewer.server.get_host() == "127.0.0.1"
    assert viewer.url.startswith("http://127.0.0.1:")
    with urllib.request.urlopen(viewer.url, timeout=30) as page:
        assert page.status == 200 and b"<html" in page.read().lower()


def test_moving_the_target_solves_and_moves_the_arm(viewer):
    before = viewer.state.q
    target = beekin.fk(ROBOT, Q_NEW)
    result = viewer.set_target(target)
    state = viewer.state
    assert result.success
    assert not np.allclose(state.q, before)
    reached = beekin.fk(ROBOT, state.q)  # independent FK of the joint state the viewer shows
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-6
    assert np.linalg.norm(reached[:3, :3] - target[:3, :3]) < 1e-5
    np.testing.assert_allclose(viewer._gizmo.position, target[:3, 3], atol=1e-6)  # the handle moved too
    assert np.all(state.q >= beekin.load_robot(ROBOT).lower) and np.all(state.q <= beekin.load_robot(ROBOT).upper)
    # The panel's joint sliders show the same joint vector.
    np.testing.assert_allclose([s.value for s in viewer._sliders], state.q, atol=1e-9)


def test_position_only_and_solver_toggles(viewer):
    viewer.set_full_pose(False)
    viewer.set_solver("mabc")
    target = beekin.fk(ROBOT, Q_NEW)[:3, 3]
    result = viewer.set_target(position=target)
    state = viewer.state
    assert state.solver == "mabc" and not state.full_pose and result.orientation_error is None
    assert np.linalg.norm(beekin.fk(ROBOT, state.q)[:3, 3] - target) == pytest.approx(result.position_error, abs=1e-12)
    with pytest.raises(InvalidInputError, match="unknown solver"):
        viewer.set_solver("nope")


def test_ghosts_are_distinct_solutions_of_the_target(viewer):
    target = beekin.fk(ROBOT, Q_NEW)
    viewer.set_target(target)
    qs = viewer.show_solutions(True)
    assert len(qs) >= 1  # the PUMA has up to 8 solutions; the arm's own is not drawn as a ghost
    assert np.all(np.abs(qs - viewer.state.q).max(axis=1) > 1e-3)
    for q in qs:
        assert np.linalg.norm(beekin.fk(ROBOT, q)[:3, 3] - target[:3, 3]) < 1e-6
    assert len(viewer._ghosts) == len(qs)
    assert len(viewer.show_solutions(False)) == 0 and not viewer._ghosts


def test_path_playback_of_solved_and_planned_paths_as_the_cli_writes_them(tmp_path):
    from beekin.cli import main

    robot = beekin.load_robot(ROBOT)
    t = np.linspace(0.0, 1.0, 12)[:, None]
    q_true = (1 - t) * np.array([0.0, -1.0, 1.0, 0.0, 0.5, 0.0]) + t * np.array([0.4, -1.2, 1.2, 0.2, 0.7, 0.2])
    poses = beekin.fk_batch(robot, q_true)
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(poses[:, :3, :3]).as_quat().T
    targets = tmp_path / "t.csv"
    pd.DataFrame({"x": poses[:, 0, 3], "y": poses[:, 1, 3], "z": poses[:, 2, 3], "qw": w, "qx": x, "qy": y,
                  "qz": z}).to_csv(targets, index=False)
    solved, planned = tmp_path / "solved.csv", tmp_path / "planned.csv"
    assert main(["solve-path", ROBOT, "--targets", str(targets), "--out", str(solved), "--q0", *map(str, q_true[0])]) == 0
    # a bound far below the steps: the plan switches at every step, and says so
    main(["solve-path", ROBOT, "--targets", str(targets), "--out", str(planned), "--plan", "--max-step", "1e-4"])
    table = pd.read_csv(solved)
    with Viewer(ROBOT, port=_free_port(), path=solved) as v:
        np.testing.assert_allclose(v.show_path_pose(2), table[list(robot.joint_names)].to_numpy()[2])
        assert v.state.path_index == 2 and v._path_slider.value == 2 and "switch" not in v.state.path_note
        np.testing.assert_allclose(v.state.target, poses[2], atol=1e-9)
        with pytest.raises(InvalidInputError, match="out of range"):
            v.show_path_pose(len(poses))
    plan = pd.read_csv(planned)
    switches = np.flatnonzero(plan["switch"].to_numpy()).tolist()
    assert switches
    with Viewer(ROBOT, port=_free_port(), path=planned) as v:
        v.show_path_pose(switches[0])
        assert "**switch**" in v.state.path_note and f"{len(switches)} switch(es)" in v.state.path_note
        marks = v._path_slider._impl.props._marks  # the switches marked under the path slider, the ends numbered
        marked = sorted(int(mark.value) for mark in marks if mark.label in (None, "switch"))
        assert marked == switches[:MAX_SWITCH_MARKS]
        assert {(int(mark.value), mark.label) for mark in marks if mark.value not in switches} <= {(0, "0"), (11, "11")}
    with Viewer(ROBOT, port=_free_port(), path=solved) as v:  # a table that was not planned: no marks
        assert v._path_slider._impl.props._marks is None
    # a plan with a few switches: each marked and labelled
    few = plan.assign(switch=np.isin(np.arange(len(plan)), [3, 7]))
    few.to_csv(planned, index=False)
    with Viewer(ROBOT, port=_free_port(), path=planned) as v:
        labels = {int(mark.value): mark.label for mark in v._path_slider._impl.props._marks}
        assert labels == {0: "0", 3: "switch", 7: "switch", 11: "11"}
    table.drop(columns=robot.joint_names[5]).to_csv(solved, index=False)
    with pytest.raises(InvalidInputError, match="missing column"):
        Viewer(ROBOT, port=_free_port(), path=solved)


def _screenshot(url: str, out: Path, size=(1000, 700)) -> None:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("no chromium on this machine (make test installs Debian's chromium package when it can)")
    cmd = [browser, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
           "--hide-scrollbars", f"--window-size={size[0]},{size[1]}", "--virtual-time-budget=10000",
           f"--screenshot={out}", url]
    subprocess.run(cmd, capture_output=True, timeout=180, check=True)


def test_browser_draws_the_arm(viewer, tmp_path):
    from matplotlib.image import imread

    viewer.set_target(beekin.fk(ROBOT, Q_NEW))
    viewer.show_solutions(True)
    shot = tmp_path / "viewer.png"
    _screenshot(viewer.url, shot)
    image = (imread(shot)[..., :3] * 255).astype(int)  # (700, 1000, 3)
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    orange = (r > 140) & (r - b > 100) & (r - g > 50) & (g - b > 20)  # ARM_COLOUR, shaded
    # The 3-D view is the window left of the panel (the panel is about 330 px wide at the right).
    view = orange[80:680, 60:640]
    assert view.sum() > 300, f"only {view.sum()} arm-coloured pixels in the 3-D view"
    assert orange[:, 660:].sum() < 0.05 * view.sum()  # the panel does not hold the arm
    if os.environ.get("BEEKIN_DOCS_IMAGES"):
        shutil.copyfile(shot, ROOT / "docs" / "viewer.png")


def test_cli_view_prints_url_and_stops_on_ctrl_c():
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "beekin", "view", ROBOT, "--port", str(_free_port())],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = ""
        while not line.startswith("beekin view:"):
            line = proc.stdout.readline()
            assert line or proc.poll() is None, proc.stderr.read()
        url = line.split()[line.split().index("at") + 1]
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=30) as page:
            assert page.status == 200
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 130
    finally:
        if proc.poll() is None:
            proc.kill()


def test_cli_view_bad_input_is_one_line():
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-m", "beekin", "view", ROBOT, "--solver", "nope"],
                         capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 2 and "unknown solver" in out.stderr and "Traceback" not in out.stderr


def test_scene_obstacles_drawn_toggled_and_avoided():
    urdf = ROOT / "tests" / "data" / "collision_arm.urdf"
    robot = beekin.load_robot(urdf)
    q = 0.5 * (robot.lower + robot.upper)
    tool = beekin.fk(robot, q)[:3, 3]
    scene = (beekin.Scene(margin=0.01)
             .add_sphere(tool + [0.0, 0.0, 0.6], 0.05, name="ball")
             .add_box([0.0, 0.0, -0.3], [0.4, 0.4, 0.05], name="plate")
             .add_capsule([0.8, -0.8, 0.0], [0.8, 0.8, 0.0], 0.03, name="rail")
             .add_halfspace([0, 0, 1], -0.5))
    with Viewer(urdf, port=_free_port(), scene=scene) as v:
        # sphere 1 node, box 1, capsule 3 (two end spheres and a cylinder), half-space 1
        assert len(v._obstacles) == 6 and v._obstacle_box is not None
        v.show_obstacles(False)
        assert not any(node.visible for node in v._obstacles)
        v.show_obstacles(True)
        assert all(node.visible for node in v._obstacles)
        target = beekin.fk(robot, q)
        v.set_target(target)
        result = v.state.result
        assert v._avoid and result.min_clearance is not None  # solved with the scene
        assert result.success and result.collision_free and result.min_clearance >= 0.01
        reached = beekin.fk(robot, v.state.q)
        np.testing.assert_allclose(reached[:3, 3], target[:3, 3], atol=1e-6)
    with Viewer(ROBOT, port=_free_port(), scene=scene) as v:  # a robot without collision shapes
        assert len(v._obstacles) == 6 and v.state.result.success  # drawn; solved without the scene


def test_urdf_visual_meshes_are_drawn_when_they_load(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    trimesh.creation.box(extents=(0.05, 0.05, 0.3)).export(tmp_path / "link.stl")
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
        f'<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>'
        for i in (1, 2))
    links = "".join(f'<link name="l{i}"><visual><origin xyz="0 0 0.15"/><geometry><mesh filename="link.stl"/>'
                    f'</geometry></visual></link>' for i in range(3))
    (tmp_path / "arm.urdf").write_text(f'<robot name="meshy">{links}{joints}</robot>')
    with Viewer(str(tmp_path / "arm.urdf"), port=_free_port(), full_pose=False) as v:
        assert v._mesh_urdf is not None  # the file's own meshes, not capsules
        robot = beekin.load_robot(tmp_path / "arm.urdf")
        target = beekin.fk(robot, [0.5, -0.7])
        v.set_target(position=target[:3, 3])
        np.testing.assert_allclose(beekin.fk(robot, v.state.q)[:3, 3], target[:3, 3], atol=1e-6)
    (tmp_path / "link.stl").unlink()  # meshes that do not resolve: capsules instead, no error
    with Viewer(str(tmp_path / "arm.urdf"), port=_free_port(), full_pose=False) as v:
        assert v._mesh_urdf is None and v.state.result is not None


# --------------------------------------------------------------------------- binding: host and port

FOREIGN_HOST = "203.0.113.7"  # TEST-NET-3 (RFC 5737): never an address of this machine


def _listening_socket(port: int = 0) -> socket.socket:
    s = socket.socket()
    s.bind(("127.0.0.1", port))
    s.listen()
    return s


@pytest.mark.parametrize("host, match", [
    (FOREIGN_HOST, rf"host '{FOREIGN_HOST}' \({FOREIGN_HOST}\) is not an address of this machine"),
    ("192.0.2.1", r"host '192.0.2.1' \(192.0.2.1\) is not an address of this machine"),
    ("no-such-host.invalid", r"host 'no-such-host.invalid' is no name or address of this machine"),
])
def test_a_host_that_is_not_this_machine_is_refused_at_once(host, match):
    import time

    started = time.perf_counter()
    with pytest.raises(InvalidInputError, match=match):
        Viewer(ROBOT, host=host, port=0)
    assert time.perf_counter() - started < 15  # (viser hung for ever; a name lookup may take a few seconds)


def test_a_busy_port_is_refused_at_once_even_the_last_one():
    import time

    busy = _listening_socket()
    try:
        port = busy.getsockname()[1]
        started = time.perf_counter()
        with pytest.raises(InvalidInputError, match=rf"port {port} on 127.0.0.1 is in use; choose another port"):
            Viewer(ROBOT, port=port)
        assert time.perf_counter() - started < 5
    finally:
        busy.close()
    try:
        last = _listening_socket(65535)  # viser moved on to 65536: an OverflowError in its thread, then a hang
    except OSError:
        pytest.skip("port 65535 is taken on this machine")
    try:
        with pytest.raises(InvalidInputError, match=r"port 65535 on 127.0.0.1 is in use"):
            Viewer(ROBOT, port=65535)
    finally:
        last.close()


def test_every_interface_is_bound_with_a_warning_naming_the_address():
    with pytest.warns(UserWarning, match=r"the viewer listens on 0\.0\.0\.0:(\d+), every network interface") as caught:
        v = Viewer(ROBOT, host="0.0.0.0", port=0)
    try:
        port = v.server.get_port()
        assert port > 0 and v.address == f"0.0.0.0:{port}" and f"0.0.0.0:{port}" in str(caught[0].message)
        assert v.url == f"http://127.0.0.1:{port}"
        with urllib.request.urlopen(v.url, timeout=30) as page:  # it really listens there
            assert page.status == 200
    finally:
        v.close()
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a loopback address: no warning
        with Viewer(ROBOT, host="127.0.0.1", port=0) as local:
            assert local.address == f"127.0.0.1:{local.server.get_port()}" and local.url.startswith("http://127.0.0.1:")


def test_cli_view_binding_errors_are_one_line_exit_2_and_every_interface_warns():
    import time

    env = dict(os.environ, PYTHONPATH=str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    busy = _listening_socket()
    try:
        for args, needle in ((["--host", FOREIGN_HOST], "is not an address of this machine"),
                             (["--port", str(busy.getsockname()[1])], "is in use")):
            started = time.perf_counter()
            out = subprocess.run([sys.executable, "-m", "beekin", "view", ROBOT, *args], capture_output=True,
                                 text=True, env=env, timeout=300)
            assert out.returncode == 2, out.stderr[-500:]
            assert out.stderr.count("\n") == 1 and needle in out.stderr and "Traceback" not in out.stderr
            assert out.stderr.startswith("beekin view: error: ")
            assert time.perf_counter() - started < 120  # start-up included; viser hung for ever
    finally:
        busy.close()
    proc = subprocess.Popen([sys.executable, "-m", "beekin", "view", ROBOT, "--host", "0.0.0.0", "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = ""
        while not line.startswith("beekin view:"):
            line = proc.stdout.readline()
            assert line or proc.poll() is None, proc.stderr.read()
        words = line.split()
        url = words[words.index("at") + 1].rstrip(",")
        port = url.rsplit(":", 1)[1]
        assert url == f"http://127.0.0.1:{port}" and f"listening on 0.0.0.0:{port}" in line
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 130
        err = proc.stderr.read()
        assert f"beekin view: warning: the viewer listens on 0.0.0.0:{port}, every network interface" in err
        assert "Traceback" not in err
    finally:
        if proc.poll() is None:
            proc.kill()


# --------------------------------------------------------------------------- a viewer of goals (beekin.goals)

TWO_ARMS = """<robot name="two_arms">
  <link name="base"/><link name="torso"/><link name="head"/><link name="camera"/>
  {links}
  <joint name="torso_joint" type="revolute"><parent link="base"/><child link="torso"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5"/></joint>
  <joint name="neck" type="revolute"><parent link="torso"/><child link="head"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-1" upper="1"/></joint>
  <joint name="camera_mount" type="fixed"><parent link="head"/><child link="camera"/>
    <origin xyz="0.1 0 0.05"/></joint>
  {joints}
</robot>"""


def _two_arm_urdf(path: Path) -> str:
    links, joints = [], []
    for side, y in (("left", 0.2), ("right", -0.2)):
        s = side[0]
        links.append(f'<link name="{s}1"/><link name="{s}2"/><link name="{s}3"/><link name="{side}_hand"/>')
        chain = [("shoulder", "torso", f"{s}1", f"0 {y} 0.3", "0 1 0"), ("upper", f"{s}1", f"{s}2", "0 0 -0.1", "1 0 0"),
                 ("elbow", f"{s}2", f"{s}3", "0 0 -0.3", "0 1 0"), ("wrist", f"{s}3", f"{side}_hand", "0 0 -0.25", "0 0 1")]
        for name, parent, child, xyz, axis in chain:
            joints.append(f'<joint name="{s}_{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
                          f'<origin xyz="{xyz}"/><axis xyz="{axis}"/><limit lower="-2.5" upper="2.5"/></joint>')
    path.write_text(TWO_ARMS.format(links="\n  ".join(links), joints="\n  ".join(joints)))
    return str(path)


@pytest.fixture(scope="module")
def two_arms(tmp_path_factory):
    urdf = _two_arm_urdf(tmp_path_factory.mktemp("tree") / "two_arms.urdf")
    return beekin.load_robot(urdf, base="base", tips=["left_hand", "right_hand", "camera"])


def _tree_targets(tree, q):
    left, right, camera = (beekin.fk(tree, q, link=tip) for tip in tree.tips)
    return [left, right[:3, 3], camera[:3, 3] + 0.9 * camera[:3, 0], float(q[tree.joint_names.index("r_wrist")])]


def _q_of(tree, seed, torso):
    q = np.random.default_rng(seed).uniform(0.7 * tree.lower, 0.7 * tree.upper)
    q[tree.joint_names.index("torso_joint")] = torso
    return q


def test_a_viewer_of_goals_on_a_two_arm_tree_solves_each_goal_and_draws_every_chain(two_arms):
    from beekin.goals import Joint, LookAt, Pose, Position

    tree = two_arms
    torso = 0.3
    left, right, point, wrist = _tree_targets(tree, _q_of(tree, 1, torso))
    goals = [Pose("left_hand", left), Position("right_hand", right), LookAt("camera", point, axis="x"),
             Joint("r_wrist", wrist)]
    with GoalsViewer(tree, goals=goals, frozen={"torso_joint": torso}, port=_free_port(), tol=1e-8, rot_tol=1e-8) as v:
        assert type(v).__name__ == "GoalsViewer" and v.state.success
        assert set(v._gizmos) == {0, 1, 2} and set(v._goal_sliders) == {3}  # a gizmo per spatial goal, a slider
        new = _tree_targets(tree, _q_of(tree, 2, torso))
        for name, target in zip(v.names, new):  # each goal aimed anew, one at a time, by name
            state = v.set_goal_target(name, target)
        state = v.set_goal_target(0, new[0])  # by index
        assert state.success and len(state.goals) == 4 and all(g.success for g in state.goals)
        for report in state.goals:
            assert report.position_error is None or report.position_error < 1e-8
            assert report.angle_error is None or report.angle_error < 1e-8
        q = state.q
        assert q[tree.joint_names.index("torso_joint")] == torso  # frozen
        # every chain drawn: its tip frame where beekin.fk puts that tip
        for nodes, tip in zip(v._arms, tree.tips):
            np.testing.assert_allclose(nodes.frames[-1].position, beekin.fk(tree, q, link=tip)[:3, 3], atol=1e-6)
        hand = beekin.fk(tree, q, link="left_hand")
        np.testing.assert_allclose(hand, new[0], atol=1e-7)
        np.testing.assert_allclose(beekin.fk(tree, q, link="right_hand")[:3, 3], new[1], atol=1e-7)
        camera = beekin.fk(tree, q, link="camera")
        look = (new[2] - camera[:3, 3]) / np.linalg.norm(new[2] - camera[:3, 3])
        assert np.linalg.norm(camera[:3, 0] - look) < 1e-7
        assert abs(q[tree.joint_names.index("r_wrist")] - new[3]) < 1e-8
        np.testing.assert_allclose(v._gizmos[1].position, new[1], atol=1e-6)  # the handle moved with its target
        assert "| Pose left_hand |" in v._status.content and "every goal reached" in v._status.content
        # a bad target: one line, nothing changed
        before = v.state
        for key, bad, words in ((1, (0.1, 0.2), "Position right_hand"), ("LookAt camera", (np.nan, 0, 0), "camera"),
                                (0, (0.1, 0.2, 0.3), "Pose left_hand"), ("nope", new[1], "unknown goal"),
                                (7, new[1], "out of range")):
            with pytest.raises(InvalidInputError, match=words) as info:
                v.set_goal_target(key, bad)
            assert "\n" not in str(info.value)
        after = v.state
        np.testing.assert_array_equal(after.q, before.q)
        np.testing.assert_array_equal(after.targets[1], before.targets[1])
        np.testing.assert_array_equal(v._gizmos[1].position, before.targets[1])
        with pytest.raises(InvalidInputError, match="set_goal_target"):
            v.set_target(np.eye(4))


def test_dragging_a_goal_gizmo_or_its_slider_solves_from_the_shown_q(two_arms):
    from beekin.goals import Joint, Position

    tree = two_arms
    q0 = _q_of(tree, 3, 0.0)
    hand = beekin.fk(tree, q0, link="left_hand")[:3, 3]
    with GoalsViewer(tree, goals=[Position("left_hand", hand), Joint("l_wrist", 0.5)], port=_free_port()) as v:
        assert v.state.success
        moved = hand + np.array([0.02, -0.01, 0.015])
        v._gizmos[0].position = moved  # as a browser's drag sets it, then its callback
        v._on_goal_drag(0, None)
        state = v.state
        assert state.success and np.linalg.norm(beekin.fk(tree, state.q, link="left_hand")[:3, 3] - moved) < 1e-6
        np.testing.assert_allclose(state.targets[0], moved)
        v._goal_sliders[1].value = -0.4  # the slider's callback solves
        assert abs(v.state.q[tree.joint_names.index("l_wrist")] - v._goal_sliders[1].value) < 1e-6
        assert v.state.targets[1] == pytest.approx(v._goal_sliders[1].value)


def test_a_viewer_of_an_axis_goal_on_the_ur5_tool_frame():
    from beekin.goals import Axis

    ur5 = beekin.load_robot("ur5")
    T = beekin.fk(ur5, [0.3, -1.0, 1.2, -0.5, 0.8, 0.2])
    with GoalsViewer("ur5", goals=[Axis(None, T[:3, 3], T[:3, 2])], port=_free_port()) as v:
        T2 = beekin.fk(ur5, [0.5, -1.2, 1.0, -0.3, 0.6, 0.0])
        state = v.set_goal_target("Axis tool", (T2[:3, 3], 2 * T2[:3, 2]))  # any length: a direction
        found = beekin.fk(ur5, state.q)
        np.testing.assert_allclose(v._arms[0].frames[-1].position, found[:3, 3], atol=1e-6)  # the drawn tool
        assert state.success and state.goals[0].position_error < 1e-6 and state.goals[0].angle_error < 1e-6
        assert np.linalg.norm(found[:3, 3] - T2[:3, 3]) < 1e-6 and found[:3, 2] @ T2[:3, 2] > 1 - 1e-9
        gizmo_z = beekin.viewer.geometry.matrix_from_wxyz(v._gizmos[0].wxyz)[:, 2]
        np.testing.assert_allclose(gizmo_z, T2[:3, 2], atol=1e-6)  # the gizmo's z axis is the direction
        with pytest.raises(InvalidInputError, match="zero vector"):
            v.set_goal_target(0, (T2[:3, 3], (0, 0, 0)))
    with pytest.raises(InvalidInputError, match="does not apply"):
        GoalsViewer("ur5", goals=[Axis(None, T[:3, 3], T[:3, 2])], solver="mabc", port=_free_port())


def test_every_goal_kind_gets_its_gizmo_and_a_rotation_drag_turns_a_direction():
    from scipy.spatial.transform import Rotation

    from beekin.goals import Bounds, Direction, LookAt, Orientation

    ur5 = beekin.load_robot("ur5")
    T = beekin.fk(ur5, [0.3, -1.0, 1.2, -0.5, 0.8, 0.2])
    loose = np.array([0.01, 0.01, 0.01, 0.05, 0.05, 0.05])
    goals = [Bounds(None, T, -loose, loose), Orientation(None, T[:3, :3]), Direction(None, T[:3, 2]),
             LookAt(None, T[:3, 3] + 0.5 * T[:3, 0], axis="x")]
    with GoalsViewer("ur5", goals=goals, port=_free_port()) as v:
        assert v.state.success
        flags = {i: (g._impl.props.disable_axes, g._impl.props.disable_rotations) for i, g in v._gizmos.items()}
        assert flags == {0: (False, False), 1: (True, False), 2: (True, False), 3: (False, True)}
        tool = beekin.fk(ur5, v.state.q)[:3, 3]
        np.testing.assert_allclose(v._gizmos[2].position, tool, atol=1e-6)  # a rotation gizmo sits at its link
        np.testing.assert_allclose(v._lines[3].position, 0.5 * (tool + goals[3].point), atol=1e-6)  # link -> point
        turn = beekin.viewer.geometry.wxyz(beekin.viewer.geometry.matrix_from_wxyz(v._gizmos[2].wxyz)
                                           @ Rotation.from_rotvec([0.01, 0.0, 0.0]).as_matrix())
        v._gizmos[2].wxyz = turn  # a small turn of the Direction goal's gizmo
        v._on_goal_drag(2, None)
        z = beekin.viewer.geometry.matrix_from_wxyz(turn)[:, 2]
        np.testing.assert_allclose(v.state.targets[2], z, atol=1e-9)
        assert v.state.goals[2].name == "Direction tool"  # solved again (its report may miss: the goals now disagree)


def test_cli_view_goals_file_starts_and_bad_goals_are_one_line(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    p = beekin.fk("ur5", [0.3, -1.0, 1.2, -0.5, 0.8, 0.2])[:3, 3]
    goals = tmp_path / "goals.toml"
    goals.write_text(f'[[goal]]\ntype = "Position"\nname = "grip"\nposition = [{p[0]}, {p[1]}, {p[2]}]\n\n'
                     '[[goal]]\ntype = "Joint"\njoint = "q6"\nvalue = 0.2\n')
    proc = subprocess.Popen([sys.executable, "-m", "beekin", "view", "ur5", "--goals", str(goals), "--port",
                             str(_free_port())], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = ""
        while not line.startswith("beekin view:"):
            line = proc.stdout.readline()
            assert line or proc.poll() is None, proc.stderr.read()
        url = line.split()[line.split().index("at") + 1]
        with urllib.request.urlopen(url, timeout=30) as page:
            assert page.status == 200
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 130
    finally:
        if proc.poll() is None:
            proc.kill()
    bad = tmp_path / "bad.toml"
    bad.write_text('[[goal]]\ntype = "Joint"\njoint = "q9"\nvalue = 0.2\n')
    for args, needle in ((["--goals", str(bad)], "unknown joint 'q9'"),
                         (["--goals", str(goals), "--position-only"], "--position-only does not apply with --goals")):
        out = subprocess.run([sys.executable, "-m", "beekin", "view", "ur5", *args], capture_output=True, text=True,
                             env=env, timeout=300)
        assert out.returncode == 2, out.stderr[-500:]
        assert out.stderr.count("\n") == 1 and needle in out.stderr and "Traceback" not in out.stderr
