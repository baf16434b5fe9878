"""MuJoCo MJCF models: the chain against MuJoCo's own forward kinematics (mj_kinematics), and errors.

Real models: the Fetch mobile manipulator and the Franka Panda of the kitchen scene, as shipped
(with their meshes) in the gymnasium-robotics package; and a small model written here with every
MJCF feature the loader must follow (degrees, euler and axisangle frames, off-centre hinges, joint
reference positions, two joints in one body, sites, free and ball joints off the chain).
"""

import warnings
from importlib import util
from pathlib import Path

import numpy as np
import pytest

import beekin
from beekin.exceptions import RobotModelError
from beekin.robot import load_mjcf

from conftest import random_configurations

mujoco = pytest.importorskip("mujoco")

SMALL = """<mujoco model="small">
  <compiler angle="degree"/>
  <worldbody>
    <body name="ball_thing" pos="1 1 0"><joint type="ball"/><geom size="0.05"/></body>
    <body name="box" pos="-1 0 0.2"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
    <body name="base" pos="0.1 -0.2 0.3" euler="10 20 30">
      <geom size="0.05"/>
      <body name="link1" pos="0 0 0.2" axisangle="0.3 0.4 0.5 40">
        <joint name="j1" type="hinge" axis="0 0 1" range="-150 150" pos="0.01 0.02 0.03" ref="15"/>
        <geom size="0.05"/>
        <body name="link2" pos="0.05 0.1 0.3" quat="0.9 0.1 -0.2 0.3">
          <joint name="j2a" type="hinge" axis="0.6 0 0.8" pos="0 0.05 0"/>
          <joint name="j2b" type="slide" axis="0 1 1" range="-0.1 0.3" ref="0.05"/>
          <geom size="0.05"/>
          <body name="link3" pos="0 0 0.25" euler="0 90 0">
            <joint name="j3" type="hinge" axis="1 0 0" range="-90 120"/>
            <geom size="0.05"/>
            <site name="tool" pos="0.02 0 0.08" euler="-30 0 15"/>
            <body name="finger" pos="0 0 0.1">
              <joint name="finger_joint" type="slide" axis="0 1 0" range="0 0.04"/>
              <geom size="0.01"/>
            </body>
          </body>
        </body>
        <body name="elsewhere" pos="0 0.3 0"><joint name="jb" type="ball"/><geom size="0.02"/></body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture
def small_path(tmp_path):
    path = tmp_path / "small.xml"
    path.write_text(SMALL)
    return path


def _gymnasium_robotics_assets() -> Path:
    spec = util.find_spec("gymnasium_robotics")  # found without importing it (it imports gymnasium)
    if spec is None or not spec.submodule_search_locations:
        pytest.skip("gymnasium-robotics is not installed (test extra)")
    return Path(list(spec.submodule_search_locations)[0]) / "envs" / "assets"


def _pose(pos, mat) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = np.asarray(mat).reshape(3, 3)
    out[:3, 3] = pos
    return out


def mujoco_relative_pose(model, data, robot, q, base, tip):
    """(4, 4) pose of body or site `tip` in body `base` from mj_kinematics, chain joints at q (n,)."""
    data.qpos[:] = model.qpos0
    for k, name in enumerate(robot.joint_names):
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = q[k]
    mujoco.mj_kinematics(model, data)
    b = model.body(base).id
    world_base = _pose(data.xpos[b], data.xmat[b])
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, tip) >= 0:
        t = model.body(tip).id
        world_tip = _pose(data.xpos[t], data.xmat[t])
    else:
        s = model.site(tip).id
        world_tip = _pose(data.site_xpos[s], data.site_xmat[s])
    return np.linalg.solve(world_base, world_tip)


def check_against_mujoco(path, base, tip, robot, count=40, seed=0):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    worst = 0.0
    for q in random_configurations(robot, count, seed=seed):
        expected = mujoco_relative_pose(model, data, robot, q, base, tip)
        got = beekin.fk(robot, q)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
        worst = max(worst, float(np.abs(got - expected).max()))
    return worst


@pytest.mark.parametrize("base, tip, joints", [
    ("world", "tool", ("j1", "j2a", "j2b", "j3")),
    ("world", "link3", ("j1", "j2a", "j2b", "j3")),
    ("base", "finger", ("j1", "j2a", "j2b", "j3", "finger_joint")),
    ("link1", "tool", ("j2a", "j2b", "j3")),
])
def test_small_model_matches_mj_kinematics(small_path, base, tip, joints):
    robot = beekin.load_robot(f"{small_path}:{base}:{tip}")
    assert robot.joint_names == joints and robot.name == "small"
    assert robot.source == f"MJCF small.xml, chain {base} -> {tip}"
    check_against_mujoco(small_path, base, tip, robot)


def test_small_model_joint_kinds_and_limits(small_path):
    robot = load_mjcf(small_path, "world", "tool")
    assert robot.joint_types.tolist() == [0, 0, 1, 0]
    assert robot.continuous.tolist() == [False, True, False, False]  # j2a has no range
    deg = np.pi / 180
    np.testing.assert_allclose(robot.limits, [[-150 * deg, 150 * deg], [-np.pi, np.pi], [-0.1, 0.3],
                                              [-90 * deg, 120 * deg]], atol=1e-15)


def test_default_tip_and_chain_errors(small_path):
    with pytest.raises(RobotModelError, match=r"small.xml: the tree branches at body 'world' into 3 moving parts "
                                              r"\(ball_thing, box, base\)"):
        load_mjcf(small_path)
    with pytest.raises(RobotModelError, match=r"small.xml: the tree branches at body 'link1' into 2 moving parts"):
        load_mjcf(small_path, "base")
    with pytest.raises(RobotModelError, match=r"small.xml: the chain passes through the free joint '<unnamed joint 1>' "
                                              r"of body 'box'; .*choose a base body at or below 'box'"):
        load_mjcf(small_path, "world", "box")
    with pytest.raises(RobotModelError, match=r"the chain passes through the ball joint 'jb' of body 'elsewhere'"):
        beekin.load_robot(f"{small_path}:base:elsewhere")
    with pytest.raises(RobotModelError, match=r"unknown tip 'tol': neither a body nor a site; bodies: world, ball_thing"):
        load_mjcf(small_path, "world", "tol")
    with pytest.raises(RobotModelError, match=r"unknown base body 'bse'"):
        load_mjcf(small_path, "bse", "tool")
    with pytest.raises(RobotModelError, match=r"tip body 'link1' is not below base body 'link3'"):
        load_mjcf(small_path, "link3", "link1")
    with pytest.raises(RobotModelError, match=r"the chain 'world' -> 'base' has no joint"):
        load_mjcf(small_path, "world", "base")


def test_unlimited_slide_coupled_joints_and_bad_files(tmp_path, small_path):
    path = tmp_path / "loose.xml"
    path.write_text(SMALL.replace('range="-0.1 0.3" ', ""))
    with pytest.raises(RobotModelError, match=r"loose.xml: slide joint 'j2b' in the chain has no range"):
        load_mjcf(path, "world", "tool")
    path.write_text(SMALL.replace("</mujoco>", '<equality><joint joint1="j3" joint2="j1"/></equality></mujoco>'))
    coupled = load_mjcf(path, "world", "tool")  # j3 follows j1 (polycoef defaults 0 1: j3 - ref3 = j1 - ref1)
    assert coupled.joint_names == ("j1", "j2a", "j2b") and len(coupled.joint_types) == 4
    with pytest.raises(RobotModelError, match=r"loose.xml: joint 'j3' mimics joint 'j1', which is not a moving joint "
                                              r"of the chain"):
        load_mjcf(path, "link1", "tool")
    assert load_mjcf(path, "link1", "link2").dof == 2  # the coupling is outside this chain
    path.write_text(SMALL.replace("<geom size=\"0.05\"/>", '<geom type="mesh" mesh="nothere"/>', 1))
    with pytest.raises(RobotModelError, match=r"loose.xml: MuJoCo cannot compile the model: .*nothere"):
        load_mjcf(path, "world", "tool")
    with pytest.raises(RobotModelError, match=r"nothere.xml: no such MJCF file"):
        load_mjcf(tmp_path / "nothere.xml")


@pytest.mark.parametrize("edit, match", [
    (('<body name="link1" pos="0 0 0.2"', '<body name="link1" pos="0 0 1e155"'), r"body 'link1' pos .* beyond 1e\+06 m"),
    (('range="-150 150" pos="0.01 0.02 0.03"', 'range="-150 150" pos="0.01 3e6 0.03"'), r"joint 'j1' pos .* beyond 1e\+06 m"),
    (('range="-0.1 0.3"', 'range="-1e300 1e300"'), r"joint 'j2b' range .* beyond 1e\+06 m"),
    (('range="-90 120"', 'range="-1e300 1e300"'), r"joint 'j3' range .* beyond 1e\+06 rad"),
    (('<site name="tool" pos="0.02 0 0.08"', '<site name="tool" pos="0.02 0 -4e7"'), r"site 'tool' pos .* beyond 1e\+06 m"),
])
def test_mjcf_numbers_beyond_the_model_bounds_are_refused(tmp_path, edit, match):
    path = tmp_path / "far.xml"
    assert edit[0] in SMALL
    path.write_text(SMALL.replace(*edit))
    with pytest.raises(RobotModelError, match=r"far.xml: " + match):
        load_mjcf(path, "world", "tool")


def test_xml_with_a_robot_root_is_read_as_urdf(tmp_path):
    path = tmp_path / "arm.xml"
    path.write_text('<robot name="x"><link name="a"/><link name="b"/><joint name="j" type="continuous">'
                    '<parent link="a"/><child link="b"/></joint></robot>')
    robot = beekin.load_robot(str(path))
    assert robot.source == "URDF arm.xml, chain a -> b" and robot.continuous.tolist() == [True]


def test_fetch_mobile_manipulator_of_gymnasium_robotics():
    path = _gymnasium_robotics_assets() / "fetch" / "reach.xml"
    arm = beekin.load_robot(f"{path}:robot0:base_link:robot0:grip")  # names with ':' split where both are names
    assert arm.dof == 8 and arm.joint_names[0] == "robot0:torso_lift_joint"
    assert arm.continuous.tolist() == [False, False, False, True, False, True, False, True]
    check_against_mujoco(path, "robot0:base_link", "robot0:grip", arm)
    head = beekin.load_robot(f"{path}:robot0:torso_lift_link:robot0:head_camera_rgb_optical_frame")
    assert head.joint_names == ("robot0:head_pan_joint", "robot0:head_tilt_joint")  # head tilt has ref="0.06"
    check_against_mujoco(path, "robot0:torso_lift_link", "robot0:head_camera_rgb_optical_frame", head)
    with pytest.raises(RobotModelError, match=r"slide joint 'robot0:slide0' in the chain has no range"):
        beekin.load_robot(f"{path}:robot0:grip")  # from the world: through the unlimited base slides
    with pytest.raises(RobotModelError, match=r"the tree branches at body 'robot0:torso_lift_link' into 2 moving parts"):
        load_mjcf(path, "robot0:base_link")


def test_fetch_pick_and_place_object_has_a_free_joint():
    path = _gymnasium_robotics_assets() / "fetch" / "pick_and_place.xml"
    with pytest.raises(RobotModelError, match=r"the chain passes through the free joint 'object0:joint' of body 'object0'"):
        load_mjcf(path, "world", "object0")


def test_franka_panda_of_the_kitchen_scene():
    path = _gymnasium_robotics_assets() / "kitchen_franka" / "kitchen_assets" / "kitchen_env_model.xml"
    robot = beekin.load_robot(f"{path}:end_effector")  # a site, from the world body
    assert robot.dof == 7 and robot.joint_names[-1] == "robot:panda0_joint7"
    np.testing.assert_allclose(robot.limits[3], [-3.0718, -0.4])
    check_against_mujoco(path, "world", "end_effector", robot)
    for k, q in enumerate(random_configurations(robot, 2, seed=5)):
        target = beekin.fk(robot, q)[:3, 3]
        result = beekin.solve(robot, target, seed=k)
        assert result.success and np.linalg.norm(beekin.fk(robot, result.q)[:3, 3] - target) <= 1e-6


def test_load_robot_takes_the_chain_as_keywords_too(small_path):
    a = beekin.load_robot(small_path, base_link="link1", tip_link="tool")
    b = beekin.load_robot(str(small_path), base_body="link1", tip="tool")
    c = beekin.load_robot(f"{small_path}:link1:tool")
    q = [0.2, -0.1, 0.4]
    np.testing.assert_array_equal(beekin.fk(a, q), beekin.fk(c, q))
    np.testing.assert_array_equal(beekin.fk(b, q), beekin.fk(c, q))
    with pytest.raises(RobotModelError, match=r"xacro_args apply to .xacro files, not to an MJCF model"):
        beekin.load_robot(small_path, xacro_args={"a": "1"})


def test_a_nan_in_the_file_gets_beekins_error_alone_and_mujocos_warnings_pass_on(tmp_path, capfd):
    from beekin.cli import main

    path = tmp_path / "nan.xml"
    path.write_text(SMALL.replace('<body name="link1" pos="0 0 0.2"', '<body name="link1" pos="0 0 nan"', 1))
    assert main(["fk", f"{path}:world:tool", "0", "0", "0", "0"]) == 2
    out, err = capfd.readouterr()  # (MuJoCo writes from C: only the file descriptors see it)
    assert "NaN" not in out + err and err.count("\n") == 1 and "body 'link1' pos" in err
    # a model beekin takes keeps MuJoCo's warnings, as Python warnings
    warn = tmp_path / "warn.xml"
    warn.write_text(SMALL.replace('<geom size="0.05"/>', '<geom size="0.05" rgba="nan 0 0 1"/>', 1))  # a colour
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = load_mjcf(warn, "world", "tool")
    assert robot.dof == 4 and [str(w.message) for w in caught] == [f"{warn}: MuJoCo: XML contains a 'NaN'. Please check it carefully."]
    capfd.readouterr()
