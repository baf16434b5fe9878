"""Collision-aware IK: distances against Pinocchio + coal, the allowed-collision matrix, SRDF pairs,
answers that clear a board or the robot itself, scene files."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import beekin
from beekin.exceptions import BeekinError, InvalidInputError, RobotModelError
from beekin.problem import IKProblem
from beekin.robot.collision import RobotGeometry, collision_from_urdf, read_srdf

pin = pytest.importorskip("pinocchio")
coal = pytest.importorskip("coal")

DATA = Path(__file__).parent / "data"
ARM = DATA / "collision_arm.urdf"


def _scene():
    return (beekin.Scene(margin=0.01)
            .add_box([0.45, 0.1, 0.62], [0.3, 0.6, 0.04], rpy=[0.1, -0.2, 0.3], name="board")
            .add_sphere([0.1, 0.35, 0.3], 0.08, name="ball")
            .add_capsule([-0.3, -0.3, 0.0], [-0.3, -0.2, 0.8], 0.05, name="pillar")
            .add_halfspace([0, 0, 1], -0.05, name="floor"))


# --------------------------------------------------------------------------- the independent reference

def _reference_shapes(path: Path):
    """{link: [(coal capsule or sphere, placement in the link frame)]} read from the URDF's XML."""
    from lxml import etree

    out = {}
    for link in etree.parse(str(path)).getroot().findall("link"):
        for coll in link.findall("collision"):
            o = coll.find("origin")
            xyz = [float(v) for v in (o.get("xyz") or "0 0 0").split()] if o is not None else [0, 0, 0]
            rpy = [float(v) for v in (o.get("rpy") or "0 0 0").split()] if o is not None else [0, 0, 0]
            placement = pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))
            g = coll.find("geometry")[0]
            if g.tag == "sphere":
                shape = coal.Sphere(float(g.get("radius")))
            else:  # a cylinder is modelled as the capsule around it
                shape = coal.Capsule(float(g.get("radius")), float(g.get("length")))
            out.setdefault(link.get("name"), []).append((shape, placement))
    return out


def _obstacles(scene):
    objs = {}
    for ob in scene.obstacles:
        p = ob.params
        if ob.shape == "sphere":
            objs[ob.name] = (coal.Sphere(p["radius"]), pin.SE3(np.eye(3), p["center"]))
        elif ob.shape == "capsule":
            a, b = p["a"], p["b"]
            axis = (b - a) / np.linalg.norm(b - a)
            rot = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis).matrix()
            objs[ob.name] = (coal.Capsule(p["radius"], float(np.linalg.norm(b - a))), pin.SE3(rot, 0.5 * (a + b)))
        elif ob.shape == "box":
            objs[ob.name] = (coal.Box(*p["size"]), pin.SE3(pin.rpy.rpyToMatrix(*p["rpy"]), p["center"]))
        else:
            objs[ob.name] = (coal.Halfspace(p["normal"], p["offset"]), pin.SE3.Identity())
    return objs


def _coal_distance(g1, m1, g2, m2) -> float:
    req = coal.DistanceRequest()
    res = coal.DistanceResult()
    coal.distance(g1, coal.Transform3s(m1.rotation, m1.translation), g2,
                  coal.Transform3s(m2.rotation, m2.translation), req, res)
    return float(res.min_distance)


def _reference_placements(model, data, q):
    pin.framesForwardKinematics(model, data, q)
    return {model.frames[i].name: data.oMf[i] for i in range(len(model.frames))}


def test_distances_match_pinocchio_and_coal():
    robot = beekin.load_robot(ARM)
    scene = _scene()
    problem = IKProblem.create(robot, [0.5, 0.0, 0.3], scene=scene, self_collision=True)
    model = pin.buildModelFromUrdf(str(ARM))
    data = model.createData()
    shapes = _reference_shapes(ARM)
    obstacles = _obstacles(scene)
    names = problem.pair_names
    assert any(b in obstacles for _, b in names) and any(b not in obstacles for _, b in names)
    rng = np.random.default_rng(3)
    compared = 0
    from beekin._kernels.collision import clearances

    for _ in range(25):
        q = robot.lower + rng.random(robot.dof) * (robot.upper - robot.lower)
        mine = clearances(q, problem.record.collision, problem.record.pre, problem.record.joint_types)
        placements = _reference_placements(model, data, q)
        for d, (a, b) in zip(mine, names):
            (ga, ma), = shapes[a]
            if b in obstacles:
                gb, mb = obstacles[b]
            else:
                (gb, mb), = shapes[b]
                mb = placements[b] * mb
            ref = _coal_distance(ga, placements[a] * ma, gb, mb)
            if ref > 1e-6 and d > 1e-6:
                assert d == pytest.approx(ref, abs=1e-9), (a, b)
                compared += 1
            else:  # in contact or penetrating: both must say so
                assert (ref <= 1e-6) == (d <= 1e-6) or abs(ref - d) < 1e-6, (a, b, d, ref)
    assert compared > 100


# --------------------------------------------------------------------------- IK that clears obstacles

def _independent_check(robot_path, q, scene, tol):
    """Position of the tool and the smallest robot-obstacle distance, by Pinocchio + coal."""
    model = pin.buildModelFromUrdf(str(robot_path))
    data = model.createData()
    placements = _reference_placements(model, data, q)
    shapes = _reference_shapes(robot_path)
    dmin = math.inf
    for link, items in shapes.items():
        if link == "base_link":
            continue
        for g, m in items:
            for gb, mb in _obstacles(scene).values():
                dmin = min(dmin, _coal_distance(g, placements[link] * m, gb, mb))
    return placements["tool"].translation, dmin


def test_colliding_branch_is_left_for_a_clear_one():
    robot = beekin.load_robot(ARM)
    scene = beekin.Scene(margin=0.01).add_box([0.45, 0, 0.62], [0.3, 0.6, 0.04], name="board")
    target = np.array([0.55, 0.0, 0.25])
    elbow_up = [0.0, -1.2, 1.5, 0.0]
    free = beekin.solve(robot, target, seed=0, x0=elbow_up)
    assert free.success and free.collision_free is None
    _, d_free = _independent_check(ARM, free.q, scene, free.tol)
    assert d_free < 0.0  # the unconstrained answer from this start passes through the board

    res = beekin.solve(robot, target, seed=0, x0=elbow_up, scene=scene, self_collision=True)
    assert res.success and res.collision_free
    tool, d = _independent_check(ARM, res.q, scene, res.tol)
    assert np.linalg.norm(tool - target) <= res.tol
    assert d >= scene.margin - 1e-9
    assert res.min_clearance == pytest.approx(min(d, res.min_clearance), abs=1e-9)
    assert res.to_dict()["collision_free"] is True


@pytest.mark.parametrize("solver", ["mabc", "pso"])
def test_population_solvers_carry_the_penalty(solver):
    robot = beekin.load_robot(ARM)
    scene = beekin.Scene(margin=0.01).add_box([0.45, 0, 0.62], [0.3, 0.6, 0.04], name="board")
    res = beekin.solve(robot, [0.55, 0.0, 0.25], solver=solver, seed=1, tol=1e-3, scene=scene)
    assert res.collision_free is not None
    _, d = _independent_check(ARM, res.q, scene, res.tol)
    assert res.collision_free == (d >= scene.margin - 1e-9)
    if res.success:
        assert d >= scene.margin - 1e-9


def test_target_inside_an_obstacle_is_no_success():
    robot = beekin.load_robot(ARM)
    scene = beekin.Scene().add_sphere([0.55, 0.0, 0.25], 0.05, name="ball")
    res = beekin.solve(robot, [0.55, 0.0, 0.25], seed=0, scene=scene, max_starts=20)
    assert not res.success and res.collision_free is False
    assert res.min_clearance < 0 and "ball" in res.closest_pair
    _, d = _independent_check(ARM, res.q, scene, res.tol)
    assert res.min_clearance == pytest.approx(d, abs=1e-6)


def test_solve_all_can_keep_only_clear_solutions():
    robot = beekin.load_robot(ARM)
    scene = beekin.Scene(margin=0.01).add_box([0.45, 0, 0.62], [0.3, 0.6, 0.04], name="board")
    results = beekin.solve_all(robot, [0.55, 0.0, 0.25], seed=0, scene=scene, attempts=20, patience=10,
                               collision_free_only=True)
    assert results and all(r.success and r.collision_free for r in results)
    for r in results:
        _, d = _independent_check(ARM, r.q, scene, r.tol)
        assert d >= scene.margin - 1e-9


def test_problems_without_geometry_keep_no_collision_record():
    problem = IKProblem.create("puma560", [0.4, 0.1, 0.3])
    assert problem.record.collision is None
    res = beekin.solve("puma560", [0.4, 0.1, 0.3], seed=0)
    assert res.collision_free is None and "collision_free" not in res.to_dict()


def test_robot_without_shapes_is_refused_with_geometry_checks():
    with pytest.raises(RobotModelError, match="has no collision shapes"):
        beekin.solve("puma560", [0.4, 0.1, 0.3], self_collision=True)


def test_declared_shapes_per_link():
    robot = beekin.load_robot("puma560")
    geometry = RobotGeometry.from_links(robot, {"link2": [("capsule", [0, 0, 0], [0.43, 0, 0], 0.05)],
                                                 "link3": [("sphere", [0, 0, 0], 0.06)]})
    scene = beekin.Scene().add_halfspace([0, 0, 1], -0.2)
    problem = IKProblem.create(robot, [0.4, 0.1, 0.3], geometry=geometry, scene=scene)
    q = np.zeros(6)
    d, pair = problem.clearance(q)
    frames = beekin.fk(robot, q)  # the tool pose; the link-3 sphere sits at the third joint frame
    assert math.isfinite(d) and pair[1] == "obstacle 0 (halfspace)"
    with pytest.raises(RobotModelError, match="unknown link"):
        RobotGeometry.from_links(robot, {"link9": [("sphere", [0, 0, 0], 0.1)]})
    with pytest.raises(RobotModelError, match="radius"):
        RobotGeometry.from_links(robot, {"link2": [("sphere", [0, 0, 0], -0.1)]})
    assert frames.shape == (4, 4)


# --------------------------------------------------------------------------- Panda: self-collision, SRDF

def _panda():
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (test extra)")
    root = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots/panda_description"))
    return root / "urdf" / "panda_collision.urdf", root / "srdf" / "panda.srdf"


def test_srdf_pairs_are_honoured_and_panda_self_collision_is_found():
    urdf, srdf = _panda()
    robot = beekin.load_robot(f"{urdf}:panda_link0:panda_link8")
    geometry = collision_from_urdf(robot, srdf=srdf)
    disabled = {frozenset(p) for p in read_srdf(srdf)}
    assert disabled and geometry.disabled == disabled
    problem = IKProblem.create(robot, [0.4, 0.0, 0.4], geometry=geometry, self_collision=True)
    checked = {frozenset(p) for p in problem.pair_names}
    assert checked and not (checked & disabled)
    assert all(len(p) == 2 for p in checked)  # never a link against itself

    # a pose that folds the wrist into the base: found by sampling, confirmed by coal on the capsules
    rng = np.random.default_rng(5)
    plain = IKProblem.create(robot, [0.4, 0.0, 0.4], geometry=collision_from_urdf(robot), self_collision=True)
    for _ in range(3000):
        q = robot.lower + rng.random(7) * (robot.upper - robot.lower)
        d, pair = plain.clearance(q)
        if d < -0.01:
            break
    else:
        pytest.fail("no self-colliding Panda pose in 3000 samples")
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    qp = pin.neutral(model)
    qp[:7] = q
    placements = _reference_placements(model, data, qp)
    shapes = _reference_shapes(urdf)
    ref = min(_coal_distance(g1, placements[pair[0]] * m1, g2, placements[pair[1]] * m2)
              for g1, m1 in shapes[pair[0]] for g2, m2 in shapes[pair[1]])
    assert ref < 0.0

    target = beekin.fk(robot, q)[:3, 3]
    res = beekin.solve(robot, target, seed=0, x0=q, geometry=geometry, self_collision=True, tol=1e-5)
    assert res.success and res.collision_free and res.min_clearance >= 0
    assert problem.clearance(res.q)[0] == pytest.approx(res.min_clearance, abs=1e-12)
    assert np.linalg.norm(beekin.fk(robot, res.q)[:3, 3] - target) <= 1e-5


def test_null_space_clearing_lowers_the_penalty_and_keeps_the_target():
    """The hybrid's clearing step at kernel level (no restart can hide it): from floor-colliding Panda
    configurations it moves within the position task's null space; an accepted move lowers the
    penalty, keeps the tool point on target and the joints in their limits, a refused one leaves q."""
    from beekin._kernels.collision import collision_penalty
    from beekin._kernels.hybrid import clear_in_null_space
    from beekin._kernels.lm import make_workspace

    urdf, srdf = _panda()
    robot = beekin.load_robot(f"{urdf}:panda_link0:panda_link8")
    geometry = collision_from_urdf(robot, srdf=srdf)
    scene = beekin.Scene(margin=0.01).add_halfspace([0, 0, 1], 0.05, name="floor")
    rng = np.random.default_rng(5)
    moved = 0
    for _ in range(300):
        q = robot.lower + rng.random(7) * (robot.upper - robot.lower)
        target = beekin.fk(robot, q)[:3, 3]
        record = IKProblem.create(robot, target, scene=scene, self_collision=True, geometry=geometry).record
        before = collision_penalty(q, record)
        if before <= 0.0:
            continue
        cleared = q.copy()
        after, nfev = clear_in_null_space(record, cleared, False, 1e-6, math.inf, 30, 1e-3, 0.5, 2000,
                                          make_workspace(7), np.empty(7))
        assert after == collision_penalty(cleared, record) and after <= before and 1 <= nfev <= 2000
        if after < before:
            moved += 1
            assert np.linalg.norm(beekin.fk(robot, cleared)[:3, 3] - target) <= 1e-6
            assert np.all(cleared >= robot.lower) and np.all(cleared <= robot.upper)
        else:
            np.testing.assert_array_equal(cleared, q)
        if moved == 3:
            break
    assert moved == 3


# --------------------------------------------------------------------------- scene files

ISSUE_SCENE = """margin = 0.01
[[obstacle]]
shape = "box"
center = [0.5, 0.0, 0.2]
size = [0.6, 1.0, 0.05]
[[obstacle]]
shape = "sphere"
center = [0.3, 0.3, 0.5]
radius = 0.1
[[obstacle]]
shape = "capsule"
a = [0.4, -0.3, 0.0]
b = [0.4, -0.3, 1.0]
radius = 0.05
[[obstacle]]
shape = "halfspace"
normal = [0, 0, 1]
offset = -0.1
"""


def test_scene_file_round_trip(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(ISSUE_SCENE)
    scene = beekin.load_scene(path)
    assert scene.margin == 0.01 and [o.shape for o in scene.obstacles] == ["box", "sphere", "capsule", "halfspace"]
    again = tmp_path / "scene.json"
    again.write_text(json.dumps(scene.to_dict(), indent=1))
    back = beekin.load_scene(again)
    for x, y in zip(scene.arrays()[:3], back.arrays()[:3]):
        np.testing.assert_array_equal(x, y)
    assert scene.arrays()[3] == back.arrays()[3]


@pytest.mark.parametrize("edit, match", [
    (('shape = "sphere"', 'shape = "cone"'), r"line 7: obstacle 1 key 'shape': unknown shape 'cone'"),
    (("radius = 0.1", "radius = -0.1"), r"line 9: obstacle 1 \(sphere\) key 'radius'"),
    (("size = [0.6, 1.0, 0.05]", "size = [0.6, 0.0, 0.05]"), r"line 5: obstacle 0 \(box\) key 'size'"),
    (("offset = -0.1", "offest = -0.1"), r"line 18: obstacle 3 \(halfspace\): unknown key 'offest'"),
    (("margin = 0.01", "margin = = 1"), r"not valid TOML"),
])
def test_scene_file_errors_name_file_line_and_key(tmp_path, edit, match):
    path = tmp_path / "bad.toml"
    path.write_text(ISSUE_SCENE.replace(*edit))
    with pytest.raises(InvalidInputError, match=match) as err:
        beekin.load_scene(path)
    assert str(path) in str(err.value)


@pytest.mark.parametrize("text, key", [
    ('{"margin": 0.1, "margin": 0.2, "obstacle": []}', "margin"),
    ('{"obstacle": [{"shape": "sphere", "center": [1, 0, 0], "radius": 0.1, "radius": 0.3}]}', "radius"),
])
def test_scene_json_with_a_key_given_twice_is_refused(tmp_path, text, key):
    path = tmp_path / "scene.json"
    path.write_text(text)
    with pytest.raises(InvalidInputError, match=f"key '{key}' is given twice"):
        beekin.load_scene(path)


def test_cli_scene_json_and_bad_scene(tmp_path):
    good = tmp_path / "scene.toml"
    good.write_text('margin = 0.01\n[[obstacle]]\nshape = "box"\ncenter = [0.45, 0, 0.62]\nsize = [0.3, 0.6, 0.04]\n')
    env_cmd = [sys.executable, "-m", "beekin", "solve", str(ARM), "--position", "0.55", "0", "0.25",
               "--seed", "0", "--json", "--self-collision", "--scene"]
    out = subprocess.run(env_cmd + [str(good)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["success"] and result["collision_free"] and result["min_clearance"] >= 0.01
    bad = tmp_path / "bad.toml"
    bad.write_text('[[obstacle]]\nshape = "box"\ncenter = [0, 0, 0]\nsize = [1, 0, 1]\n')
    out = subprocess.run(env_cmd + [str(bad)], capture_output=True, text=True)
    assert out.returncode == 2 and "Traceback" not in out.stderr and "size" in out.stderr


@pytest.mark.parametrize("obstacle, key, line", [
    ('shape = "cone"\ncenter = [0, 0, 0]\nradius = 0.1', "shape", 3),
    ('shape = "sphere"\ncenter = [0, 0, 0]\nradius = -0.1', "radius", 5),
    ('shape = "box"\ncenter = [0, 0, 0]\nsize = [0.2, 0.0, 0.2]', "size", 5),
])
def test_cli_bad_scene_file_is_one_line_and_exit_2(tmp_path, obstacle, key, line):
    bad = tmp_path / "bad.toml"
    bad.write_text(f"margin = 0.01\n[[obstacle]]\n{obstacle}\n")
    out = subprocess.run([sys.executable, "-m", "beekin", "solve", str(ARM), "--position", "0.55", "0", "0.25",
                          "--scene", str(bad)], capture_output=True, text=True)
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in out.stderr
    assert str(bad) in lines[0] and f"'{key}'" in lines[0] and f"line {line}" in lines[0]


def test_bad_urdf_collision_element_is_named(tmp_path):
    text = ARM.read_text().replace('<sphere radius="0.045"/>', '<box size="0.1 0 0.1"/>')
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    robot = beekin.load_robot(path)
    with pytest.raises(BeekinError, match=r"arm.urdf, line \d+: <box size> must be > 0"):
        beekin.solve(robot, [0.5, 0, 0.3], self_collision=True)


# --------------------------------------------------------------------------- MJCF geoms, against MuJoCo

def test_mjcf_geoms_match_mujoco_geom_distance():
    mujoco = pytest.importorskip("mujoco")
    path = DATA / "collision_arm.xml"
    robot = beekin.load_robot(f"{path}:world:link4")
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    wall = model.geom("wall")
    mujoco.mj_forward(model, data)
    rot = data.geom_xmat[wall.id].reshape(3, 3)
    from scipy.spatial.transform import Rotation

    scene = beekin.Scene().add_box(data.geom_xpos[wall.id], [0.1, 0.8, 0.6],
                                   Rotation.from_matrix(rot).as_euler("xyz"), name="wall")
    problem = IKProblem.create(robot, [0.5, 0.0, 0.3], scene=scene, self_collision=True)
    geom_of = {"link1": "g1", "link2": "g2", "link3": "g3", "link4": "g4", "wall": "wall"}
    names = problem.pair_names
    assert "visual" not in str(names) and any("tool" in p for p in names)  # welded body kept, visual geom not
    rng = np.random.default_rng(0)
    from beekin._kernels.collision import clearances

    compared = 0
    for _ in range(30):
        q = robot.lower + rng.random(robot.dof) * (robot.upper - robot.lower)
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        mine = clearances(q, problem.record.collision, problem.record.pre, problem.record.joint_types)
        for d, (a, b) in zip(mine, names):
            if a not in geom_of or b not in geom_of:
                continue
            ref = mujoco.mj_geomDistance(model, data, model.geom(geom_of[a]).id, model.geom(geom_of[b]).id, 10.0, None)
            if ref > 1e-4:
                assert d == pytest.approx(ref, abs=1e-6), (a, b)
                compared += 1
    assert compared > 50


def test_dh_file_collision_shapes(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text("""convention = "modified"
[[joints]]
alpha = 0.0
a = 0.0
d = 0.0
[[joints]]
alpha = 0.0
a = 0.5
d = 0.0
[base]
xyz = [0, 0, 0.3]
[[collision]]
link = 1
shape = "capsule"
a = [0, 0, 0]
b = [0.5, 0, 0]
radius = 0.05
[[collision]]
link = 2
shape = "sphere"
center = [0.2, 0, 0]
radius = 0.04
""")
    robot = beekin.load_robot(path)
    ball = np.array([0.25, 0.3, 0.3])
    problem = IKProblem.create(robot, [0.5, 0.2, 0.3], scene=beekin.Scene().add_sphere(ball, 0.05, name="ball"))
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 2)
        end = np.array([0.5 * np.cos(q[0]), 0.5 * np.sin(q[0]), 0.3])
        start = np.array([0.0, 0.0, 0.3])
        t = np.clip(np.dot(ball - start, end - start) / 0.25, 0, 1)
        d1 = np.linalg.norm(start + t * (end - start) - ball) - 0.1
        centre = end + 0.2 * np.array([np.cos(q[0] + q[1]), np.sin(q[0] + q[1]), 0.0])
        d2 = np.linalg.norm(centre - ball) - 0.09
        d, pair = problem.clearance(q)
        assert d == pytest.approx(min(d1, d2), abs=1e-12)
        assert pair == (("link1", "ball") if d1 < d2 else ("link2", "ball"))
    path.write_text(path.read_text().replace('shape = "sphere"', 'shape = "cone"'))
    with pytest.raises(RobotModelError, match=r"arm.toml: collision\[1\].shape is 'cone'"):
        beekin.solve(beekin.load_robot(path), [0.5, 0.2, 0.3], self_collision=True)


def test_mesh_collision_becomes_an_enclosing_capsule(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    mesh = trimesh.creation.box(extents=[0.3, 0.08, 0.05])
    mesh.apply_translation([0.15, 0.0, 0.0])
    mesh.export(tmp_path / "forearm.stl")
    text = ARM.read_text().replace(
        '<cylinder radius="0.035" length="0.3"/>', '<mesh filename="forearm.stl" scale="1 1 1"/>').replace(
        '<collision><origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/><geometry><mesh',
        '<collision><origin xyz="0 0 0"/><geometry><mesh')
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    robot = beekin.load_robot(path)
    geometry = collision_from_urdf(robot)
    (i,) = [k for k, name in enumerate(geometry.names) if name == "link3"]
    a, b, r = geometry.local[i, 0:3], geometry.local[i, 3:6], geometry.local[i, 6]
    # the mesh's vertices placed by Pinocchio must lie inside the capsule placed by beekin's chain
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    q = np.array([0.3, -0.4, 0.7, 0.2])
    placements = _reference_placements(model, data, q)
    from beekin._kernels.collision import world_capsules

    problem = IKProblem.create(robot, [0.5, 0, 0.3], geometry=geometry, self_collision=True)
    world = np.empty((len(geometry.link), 6))
    world_capsules(problem.record.collision, problem.record.pre, problem.record.joint_types, q, world)
    wa, wb = world[i, :3], world[i, 3:]
    m3 = placements["link3"]
    verts = np.asarray(mesh.vertices) @ m3.rotation.T + m3.translation
    seg = wb - wa
    t = np.clip((verts - wa) @ seg / (seg @ seg), 0, 1)
    dist = np.linalg.norm(verts - (wa + t[:, None] * seg), axis=1)
    assert dist.max() <= r + 1e-9  # every vertex inside the capsule
    assert r < 0.1 and np.linalg.norm(b - a) < 0.35  # and the capsule is a tight fit, not a huge ball


# --------------------------------------------------------------------------- batches, paths, every branch

BOARD = dict(center=[0.45, 0, 0.62], size=[0.3, 0.6, 0.04])


def _board_scene():
    return beekin.Scene(margin=0.01).add_box(BOARD["center"], BOARD["size"], name="board")


def test_batch_with_a_scene_equals_per_row_solves_and_every_row_is_rechecked():
    robot = beekin.load_robot(ARM)
    scene = _board_scene()
    targets = np.array([[0.55, 0.0, 0.25], [0.5, 0.1, 0.3], [0.45, -0.1, 0.2], [0.4, 0.0, 0.45]])
    batch = beekin.solve_batch(robot, targets, seed=7, scene=scene, workers=1)
    assert batch.collision_free is not None and batch.min_clearance.shape == (len(targets),)
    from beekin import _seeding

    seeds = _seeding.kernel_seeds(7, len(targets))
    for i, target in enumerate(targets):
        problem = IKProblem.create(robot, target, scene=scene)
        one = beekin.get_solver("hybrid")().solve_seeded(problem, int(seeds[i]))
        np.testing.assert_allclose(batch.q[i], one.q, atol=1e-12)
        assert batch.collision_free[i] == one.collision_free and batch.success[i] == one.success
        assert batch.min_clearance[i] == pytest.approx(one.min_clearance, abs=1e-12)
        tool, d = _independent_check(ARM, batch.q[i], scene, 1e-6)
        assert batch.collision_free[i] == (d >= scene.margin - 1e-9)
        assert batch.min_clearance[i] == pytest.approx(d, abs=1e-9)
        if batch.success[i]:
            assert np.linalg.norm(tool - target) <= 1e-6
    assert batch.success.all() and batch.summary()["collision_free_rate"] == 1.0


def test_path_keeps_clear_of_the_board_or_reports_the_first_colliding_pose():
    robot = beekin.load_robot(ARM)
    scene = _board_scene()
    line = np.linspace([0.55, -0.05, 0.25], [0.5, 0.05, 0.3], 6)
    path = beekin.solve_path(robot, line, scene=scene, seed=1)
    assert path.first_collision is None and path.collision_free.all() and path.ok
    for q, target in zip(path.q, line):
        tool, d = _independent_check(ARM, q, scene, 1e-6)
        assert d >= scene.margin - 1e-9 and np.linalg.norm(tool - target) <= 1e-6
    # a pose inside a ball: the path goes on, and that pose is the first collision
    line = np.array([[0.55, -0.2, 0.25], [0.55, -0.15, 0.25], [0.55, -0.1, 0.25], [0.5, 0.15, 0.3],
                     [0.5, 0.2, 0.3], [0.5, 0.25, 0.3]])
    ball = beekin.Scene(margin=0.0).add_sphere(line[3], 0.01, name="ball")
    path = beekin.solve_path(robot, line, scene=ball, seed=1, max_starts=10)
    assert path.first_collision == 3 and not path.collision_free[3] and path.failed_index == 3
    assert path.collision_free[:3].all() and path.min_clearance[3] < 0
    _, d = _independent_check(ARM, path.q[3], ball, 1e-6)
    assert path.min_clearance[3] == pytest.approx(d, abs=1e-6)


def test_solve_all_labels_every_branch_clear_ones_first():
    robot = beekin.load_robot(ARM)
    scene = _board_scene()
    target = [0.55, 0.0, 0.25]
    everything = beekin.solve_all(robot, target, seed=0, scene=scene, attempts=20, patience=10)
    labels = [r.collision_free for r in everything]
    assert True in labels and False in labels  # the elbow-up branch passes through the board
    assert labels == sorted(labels, reverse=True)  # collision-free first
    for r in everything:
        tool, d = _independent_check(ARM, r.q, scene, r.tol)
        assert np.linalg.norm(tool - np.array(target)) <= r.tol
        assert r.collision_free == (d >= scene.margin - 1e-9) and r.success == r.collision_free
        assert r.min_clearance == pytest.approx(d, abs=1e-9)
    clear = beekin.solve_all(robot, target, seed=0, scene=scene, attempts=20, patience=10, collision_free_only=True)
    assert clear and all(r.collision_free and r.success for r in clear)


def test_cli_batch_and_path_carry_the_clearance_columns(tmp_path):
    pd = pytest.importorskip("pandas")
    scene = tmp_path / "scene.toml"
    scene.write_text('margin = 0.01\n[[obstacle]]\nshape = "box"\ncenter = [0.45, 0, 0.62]\nsize = [0.3, 0.6, 0.04]\n')
    targets = tmp_path / "targets.csv"
    targets.write_text("x,y,z\n0.55,0.0,0.25\n0.5,0.1,0.3\n")
    out = tmp_path / "out.csv"
    run = subprocess.run([sys.executable, "-m", "beekin", "solve-batch", str(ARM), "--targets", str(targets),
                          "--out", str(out), "--scene", str(scene), "--seed", "0", "--json"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    table = pd.read_csv(out)
    assert table["collision_free"].all() and (table["min_clearance"] >= 0.01).all()
    assert json.loads(run.stdout)["collision_free_rate"] == 1.0
    path_out = tmp_path / "path.csv"
    run = subprocess.run([sys.executable, "-m", "beekin", "solve-path", str(ARM), "--targets", str(targets),
                          "--out", str(path_out), "--scene", str(scene), "--json"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout)
    assert summary["first_collision"] is None and summary["min_clearance"] >= 0.01
    assert pd.read_csv(path_out)["collision_free"].all()


def test_cli_unreadable_urdf_collision_element_exits_2(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(ARM.read_text().replace('<sphere radius="0.045"/>', '<box size="0.1 0 0.1"/>'))
    run = subprocess.run([sys.executable, "-m", "beekin", "solve", str(path), "--position", "0.5", "0", "0.3",
                          "--self-collision"], capture_output=True, text=True)
    assert run.returncode == 2 and "Traceback" not in run.stderr and "<box size>" in run.stderr


def test_exact_box_distance_and_penalty_gradient():
    from beekin._kernels.collision import penetration, penetration_gradient, segment_box_distance
    from beekin.orientation import rpy_to_matrix

    rng = np.random.default_rng(5)
    for _ in range(300):  # against coal outside the box, a dense numpy sampling of the segment inside
        c, rpy, h = rng.normal(size=3) * 0.2, rng.normal(size=3), 0.02 + 0.2 * rng.random(3)
        rot = rpy_to_matrix(rpy)
        box = np.array([*c, *rot.reshape(9), *h])
        a = rng.normal(size=3) * 0.3
        b = a + rng.normal(size=3) * 0.3
        d = segment_box_distance(*a, *b, box)
        pts = (a + np.linspace(0, 1, 20001)[:, None] * (b - a) - c) @ rot
        e = np.abs(pts) - h
        sd = np.linalg.norm(np.maximum(e, 0), axis=1) + np.minimum(e.max(axis=1), 0)
        assert d <= sd.min() + 1e-12 and d == pytest.approx(sd.min(), abs=1e-4 * np.linalg.norm(b - a) + 1e-12)
        if d > 1e-6:
            seg = coal.Capsule(0.0, float(np.linalg.norm(b - a)))
            axis = (b - a) / np.linalg.norm(b - a)
            placement = pin.SE3(pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis).matrix(), 0.5 * (a + b))
            assert d == pytest.approx(_coal_distance(seg, placement, coal.Box(*(2 * h)), pin.SE3(rot, c)), abs=1e-9)
    robot = beekin.load_robot(ARM)
    problem = IKProblem.create(robot, [0.5, 0.0, 0.3], scene=_scene(), self_collision=True)
    col, rec = problem.record.collision, problem.record
    g = np.empty(robot.dof)
    checked = penetrating = 0
    for _ in range(200):  # the compiled gradient against central differences, where the penalty is smooth
        q = robot.lower + rng.random(robot.dof) * (robot.upper - robot.lower)
        total = penetration_gradient(q, col, rec.pre, rec.joint_types, g)
        assert total == pytest.approx(penetration(q, col, rec.pre, rec.joint_types), abs=1e-12)
        if total == 0.0:
            continue
        penetrating += 1
        fd = np.empty(robot.dof)
        for k in range(robot.dof):
            step = np.zeros(robot.dof)
            step[k] = 1e-7
            fd[k] = (penetration(q + step, col, rec.pre, rec.joint_types)
                     - penetration(q - step, col, rec.pre, rec.joint_types)) / 2e-7
        if np.abs(fd - g).max() < 1e-5:
            checked += 1
    assert penetrating > 20 and checked >= 0.9 * penetrating  # (a kink within the step: rare)


def test_cli_solve_all_json_labels_every_branch(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text('margin = 0.01\n[[obstacle]]\nshape = "box"\ncenter = [0.45, 0, 0.62]\nsize = [0.3, 0.6, 0.04]\n')
    run = subprocess.run([sys.executable, "-m", "beekin", "solve", str(ARM), "--position", "0.55", "0", "0.25",
                          "--all", "--json", "--seed", "0", "--scene", str(scene)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    items = json.loads(run.stdout)
    labels = [item["collision_free"] for item in items]
    assert True in labels and False in labels and labels == sorted(labels, reverse=True)
    robot = beekin.load_robot(ARM)
    board = _board_scene()
    for item in items:
        _, d = _independent_check(ARM, np.array(item["q"]), board, 1e-6)
        assert item["collision_free"] == (d >= 0.01 - 1e-9) and item["success"] == item["collision_free"]
        assert item["min_clearance"] == pytest.approx(d, abs=1e-9)
    assert robot.dof == len(items[0]["q"])


# --------------------------------------------------------------------------- the beekin.solve fast path

def test_repeated_scene_solves_match_the_general_route_and_are_rechecked():
    # From the second call on, beekin.solve with a scene runs the cached template's record in one
    # compiled call that also returns the answer's clearance: it must give what the general route
    # (a problem built from scratch, solve_seeded) gives, and every collision_free answer must clear
    # the obstacles by coal's distances too.
    from beekin import _seeding

    robot = beekin.load_robot(ARM)
    scene = _scene()
    targets = [[0.55, 0.0, 0.25], [0.5, 0.1, 0.3], [0.45, -0.1, 0.2], [0.4, 0.0, 0.45], [0.1, 0.35, 0.3]]
    beekin.solve(robot, np.array(targets[0]), seed=0, scene=scene, self_collision=True)  # caches the template
    seen_free = seen_blocked = False
    for i, target in enumerate(targets):
        fast = beekin.solve(robot, np.array(target), seed=i, scene=scene, self_collision=True)
        problem = IKProblem.create(robot, target, scene=scene, self_collision=True)
        general = beekin.get_solver("hybrid")().solve_seeded(problem, _seeding.kernel_seed(i))
        np.testing.assert_array_equal(fast.q, general.q)
        assert (fast.success, fast.status, fast.message, fast.collision_free, fast.closest_pair, fast.nfev) == (
            general.success, general.status, general.message, general.collision_free, general.closest_pair,
            general.nfev)
        clearance, pair = problem.clearance(fast.q)
        assert fast.min_clearance == clearance and fast.closest_pair == pair
        tool, d = _independent_check(ARM, fast.q, scene, 1e-6)
        assert fast.min_clearance <= d + 1e-9  # robot-obstacle pairs are among the checked ones
        if fast.collision_free:
            assert d >= scene.margin - 1e-9
        if fast.success:
            seen_free = True
            assert fast.collision_free and np.linalg.norm(tool - np.array(target)) <= 1e-6
        elif fast.collision_free is False:
            seen_blocked = True
    assert seen_free and seen_blocked  # the last target lies inside the ball


def test_scene_fast_path_sees_an_added_obstacle_and_a_pose_target():
    robot = beekin.load_robot(ARM)
    scene = beekin.Scene(margin=0.01)
    target = np.array([0.55, 0.0, 0.25])
    first = beekin.solve(robot, target, seed=0, x0=[0.0, -1.2, 1.5, 0.0], scene=scene)
    assert first.success and first.collision_free
    _, d = _independent_check(ARM, first.q, _board_scene(), 1e-6)
    assert d < 0.0  # this answer passes through the board added next
    geometry = RobotGeometry.skeleton(robot, 0.03)  # shapes given without a check: nothing is checked
    for _ in range(2):  # (the second call finds the template)
        unchecked = beekin.solve(robot, target, seed=0, x0=[0.0, -1.2, 1.5, 0.0], geometry=geometry)
        assert unchecked.success and unchecked.collision_free is None and unchecked.min_clearance is None
    scene.add_box(BOARD["center"], BOARD["size"], name="board")
    again = beekin.solve(robot, target, seed=0, x0=[0.0, -1.2, 1.5, 0.0], scene=scene)
    assert again.success and again.collision_free and again.closest_pair is not None
    _, d = _independent_check(ARM, again.q, scene, 1e-6)
    assert d >= scene.margin - 1e-9


def test_pose_target_takes_the_same_answer_as_position_and_orientation():
    robot = beekin.load_robot("puma560")
    pose = beekin.fk(robot, np.array([0.3, -0.5, 0.4, 0.2, 0.6, -0.1]))
    by_parts = beekin.solve(robot, pose[:3, 3].copy(), orientation=pose[:3, :3].copy(), seed=3)
    for kwargs in (dict(pose=pose), dict(position=pose), dict(pose=np.asfortranarray(pose))):
        res = beekin.solve(robot, seed=3, **kwargs)
        np.testing.assert_array_equal(res.q, by_parts.q)
    near = pose.copy()
    near[:3, :3] *= 1.0 + 1e-7  # not exact: the orientation rule projects it, as for a (3, 3) matrix
    a = beekin.solve(robot, pose=near, seed=3)
    b = beekin.solve(robot, near[:3, 3].copy(), orientation=near[:3, :3].copy(), seed=3)
    np.testing.assert_array_equal(a.q, b.q)
    bad = pose.copy()
    bad[3, 0] = 0.5
    with pytest.raises(InvalidInputError, match="last row"):
        beekin.solve(robot, pose=bad)


def test_analytic_with_a_scene_returns_the_nearest_collision_free_branch():
    robot = beekin.load_robot("puma560")
    geometry = RobotGeometry.skeleton(robot, 0.05)
    scene = beekin.Scene(margin=0.01).add_box([0.55, 0.0, -0.25], [0.5, 1.2, 0.05], name="table")
    kw = dict(geometry=geometry, scene=scene, self_collision=True)
    check = IKProblem.create(robot, [0.4, 0.0, 0.0], **kw)
    rng = np.random.default_rng(4)
    qs = robot.lower + rng.random((200_000, 6)) * (robot.upper - robot.lower)
    frames = beekin.fk_batch(robot, qs)
    p = frames[:, :3, 3]
    under = (0.35 < p[:, 0]) & (p[:, 0] < 0.75) & (np.abs(p[:, 1]) < 0.5) & (-0.6 < p[:, 2]) & (p[:, 2] < -0.32)
    under[under] = check.min_clearances(qs[under]) >= 0.01  # reachable there without collision
    blocked = 0
    for pose in frames[under]:  # poses under the table whose closed-form answer without the scene collides
        plain = beekin.solve(robot, pose=pose, solver="analytic")
        if not plain.success or check.clearance(plain.q)[0] >= 0.01:
            continue
        res = beekin.solve(robot, pose=pose, solver="analytic", **kw)
        assert res.success and res.collision_free  # q itself is a collision-free solution
        T = beekin.fk(robot, res.q)
        assert np.linalg.norm(T[:3, 3] - pose[:3, 3]) <= 1e-6 and np.abs(T[:3, :3] - pose[:3, :3]).max() < 1e-6
        assert (res.min_clearance, res.closest_pair) == check.clearance(res.q)
        assert res.min_clearance >= 0.01
        # no collision-free branch lies nearer the middle of the limits
        centre = 0.5 * (robot.lower + robot.upper)
        for b in beekin.solve_all(robot, pose=pose, solver="analytic"):
            if np.linalg.norm(b.q - centre) < np.linalg.norm(res.q - centre) - 1e-9:
                assert check.clearance(b.q)[0] < 0.01
        blocked += 1
        if blocked == 3:
            break
    assert blocked == 3
