"""URDF and chain robots: the z-axis reduction, the shipped example against Pinocchio, file errors."""

from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import beekin
from beekin.exceptions import RobotModelError, UnknownNameError
from beekin.orientation import axis_angle_to_matrix, rpy_to_matrix
from beekin.robot.urdf import load_urdf

from conftest import pinocchio_frame_pose, random_configurations

SHIPPED = Path(str(resources.files("beekin") / "data" / "ur5.urdf"))

# A chain with everything the loader must handle: fixed joints before, between and after the moving
# ones, rotated origins, a negative axis, an oblique axis, a continuous and a prismatic joint, and a
# side branch (so the tip must be named).
ODD_URDF = """<?xml version="1.0"?>
<robot name="odd">
  <link name="root"/><link name="l0"/><link name="l1"/><link name="l2"/><link name="l3"/>
  <link name="l4"/><link name="l5"/><link name="tip"/><link name="camera"/>
  <joint name="mount" type="fixed"><parent link="root"/><child link="l0"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.2 0.3"/></joint>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.4"/><axis xyz="0 0 -1"/><limit lower="-2" upper="2.5" effort="1" velocity="1"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.05 0.1 0.3" rpy="1.2 -0.3 0.7"/><axis xyz="0.6 0 0.8"/></joint>
  <joint name="spacer" type="fixed"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.25 0" rpy="0 1.5707963267948966 0"/></joint>
  <joint name="slide" type="prismatic"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.02 0 0.1" rpy="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="0.05" upper="0.4" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="l4"/><child link="l5"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="flange" type="fixed"><parent link="l5"/><child link="tip"/>
    <origin xyz="0 0 0.08" rpy="-0.5 0 0.25"/></joint>
  <joint name="cam" type="fixed"><parent link="l2"/><child link="camera"/>
    <origin xyz="0 0 0.05"/></joint>
</robot>
"""

# (origin xyz, rpy, kind, axis) of the chain root -> tip above, for the plain numpy product.
ODD_CHAIN = [
    ((0.1, -0.2, 0.3), (0.1, 0.2, 0.3), "fixed", None),
    ((0, 0, 0.2), (0, 0, 0.4), "revolute", (0, 0, -1)),
    ((0.05, 0.1, 0.3), (1.2, -0.3, 0.7), "revolute", (0.6, 0, 0.8)),
    ((0, 0.25, 0), (0, np.pi / 2, 0), "fixed", None),
    ((0.02, 0, 0.1), (0.3, 0, 0), "prismatic", (0, 1, 0)),
    ((0, 0, 0.15), (0, 0, 0), "revolute", (1, 0, 0)),
    ((0, 0, 0.08), (-0.5, 0, 0.25), "fixed", None),
]


def chain_product(q):
    """The URDF semantics, by hand: prod(origin @ motion about / along the joint's own axis)."""
    pose, k = np.eye(4), 0
    for xyz, rpy, kind, axis in ODD_CHAIN:
        origin = np.eye(4)
        origin[:3, :3] = rpy_to_matrix(rpy)
        origin[:3, 3] = xyz
        motion = np.eye(4)
        if kind == "revolute":
            motion[:3, :3] = axis_angle_to_matrix(axis, q[k])
        elif kind == "prismatic":
            motion[:3, 3] = np.asarray(axis, float) * q[k]
        pose = pose @ origin @ motion
        k += kind != "fixed"
    return pose


@pytest.fixture
def odd_path(tmp_path):
    path = tmp_path / "odd.urdf"
    path.write_text(ODD_URDF)
    return path


def test_reduction_to_z_axes_equals_the_urdf_product(odd_path):
    robot = load_urdf(odd_path, tip_link="tip")
    assert robot.dof == 4 and robot.joint_names == ("j1", "j2", "slide", "j4")
    assert robot.joint_types.tolist() == [0, 0, 1, 0]
    assert robot.continuous.tolist() == [False, True, False, False]
    np.testing.assert_allclose(robot.limits, [[-2, 2.5], [-np.pi, np.pi], [0.05, 0.4], [-1.5, 1.5]])
    for q in random_configurations(robot, 25, seed=3):
        np.testing.assert_allclose(beekin.fk(robot, q), chain_product(q), atol=1e-13)


@pytest.mark.parametrize("which", ["shipped", "odd"])
def test_urdf_loader_matches_pinocchio(which, odd_path):
    pin = pytest.importorskip("pinocchio")
    path, tip = (SHIPPED, "tool0") if which == "shipped" else (odd_path, "tip")
    robot = load_urdf(path, tip_link=tip)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    for q in random_configurations(robot, 30, seed=1):
        np.testing.assert_allclose(beekin.fk(robot, q), pinocchio_frame_pose(pin, model, data, robot, q, tip), atol=1e-12)


def test_shipped_urdf_defaults_and_load_robot_forms():
    robot = beekin.load_robot(str(SHIPPED))  # root "world", single leaf "tool0"
    assert robot.dof == 6 and robot.name == "ur5_urdf" and robot.joint_names[0] == "shoulder_pan_joint"
    same = beekin.load_robot(f"{SHIPPED}:world:tool0")
    q = [0.3, -1.0, 1.2, 0.4, -0.5, 2.0]
    np.testing.assert_array_equal(beekin.fk(robot, q), beekin.fk(same, q))
    shorter = beekin.load_robot(f"{SHIPPED}:shoulder_link:wrist_3_link")
    assert shorter.dof == 5 and shorter.joint_names[0] == "shoulder_lift_joint"
    assert beekin.load_robot(SHIPPED).dof == 6  # a Path works too


def test_default_tip_ignores_side_branches_without_joints(odd_path):
    robot = load_urdf(odd_path)  # the camera mount off l2 has no moving joint: the arm goes on to "tip"
    assert robot.source.endswith("chain root -> tip") and robot.dof == 4
    q = [0.3, -0.7, 0.2, 0.9]
    np.testing.assert_array_equal(beekin.fk(robot, q), beekin.fk(load_urdf(odd_path, tip_link="tip"), q))
    assert load_urdf(odd_path, tip_link="camera").dof == 2


def test_default_tip_names_the_candidates_where_the_arm_branches(tmp_path):
    moving = ODD_URDF.replace('<joint name="cam" type="fixed">', '<joint name="cam" type="continuous">')
    path = tmp_path / "forked.urdf"
    path.write_text(moving)
    with pytest.raises(RobotModelError, match=r"forked.urdf: the tree branches at link 'l2' into 2 moving parts "
                                              r"\(l3, camera\); name the tip link .* leaves tip, camera"):
        load_urdf(path)
    ends = ODD_URDF.replace('<parent link="l2"/><child link="camera"/>', '<parent link="l5"/><child link="camera"/>')
    path.write_text(ends)
    with pytest.raises(RobotModelError, match=r"several leaf links below 'l5' after the last joint \(camera, tip\)"):
        load_urdf(path)


def test_link_names_are_checked(odd_path):
    with pytest.raises(RobotModelError) as info:  # difflib's three nearest names and the leaves, not every link
        load_urdf(odd_path, tip_link="tiq")
    assert str(info.value) == (f"{odd_path}: unknown tip link 'tiq'; nearest: 'tip', 'root', 'l5'; possible tips "
                               f"(the tree's leaves): tip, camera; or any link below the base")
    with pytest.raises(RobotModelError, match=r"unknown base link 'bse'; nearest: .*; the tree's root: root$"):
        load_urdf(odd_path, base_link="bse", tip_link="tip")
    with pytest.raises(RobotModelError, match=r"tip link 'camera' is not below base link 'l3': no chain"):
        load_urdf(odd_path, base_link="l3", tip_link="camera")
    with pytest.raises(RobotModelError, match=r"chain 'l5' -> 'tip' has no moving joint"):
        load_urdf(odd_path, base_link="l5", tip_link="tip")


def _joint(body, kind="revolute", name="j"):
    return ('<robot name="t"><link name="a"/><link name="b"/>'
            f'<joint name="{name}" type="{kind}"><parent link="a"/><child link="b"/>{body}</joint></robot>')


@pytest.mark.parametrize("text, match", [
    ('<robot name="t"><link name="a"/>\n<joint name="j" type="revolute"><parent link="a"/>\n',
     r"bad.urdf: not valid XML: .*line 3"),
    ("<robots/>", r"bad.urdf: line 1: the root element is <robots>, a URDF needs <robot>"),
    ('<robot name="t"/>', r"bad.urdf: the URDF has no <link>"),
    (_joint('<limit lower="0" upper="1"/>', kind="floating"),
     r"bad.urdf: line 1: the chain passes through the floating joint 'j'; .* choose a base link at or below 'b'"),
    (_joint("", kind="planar"), r"bad.urdf: line 1: the chain passes through the planar joint 'j'"),
    (_joint("", kind="spherical"), r"joint 'j' has type 'spherical'; supported: revolute, continuous, prismatic, fixed"),
    (_joint(""), r"revolute joint 'j' needs <limit lower=... upper=...>"),
    (_joint('<limit lower="1" upper="-1"/>'), r"joint 'j' limits lower 1 >= upper -1"),
    (_joint('<origin xyz="0 0 one"/><limit lower="0" upper="1"/>'),
     r"bad.urdf: line 1: joint 'j': <origin xyz='0 0 one'>: not 3 numbers"),
    (_joint('<origin xyz="0 0 nan"/><limit lower="0" upper="1"/>'), r"need 3 finite numbers"),
    (_joint('<axis xyz="0 0 0"/><limit lower="0" upper="1"/>'), r"joint 'j' <axis xyz> is the zero vector"),
    (_joint('<mimic joint="k"/><limit lower="0" upper="1"/>'),
     r"bad.urdf: line 1: joint 'j' mimics joint 'k', which is not a moving joint of the chain"),
    ('<robot name="t"><link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="c"/></joint></robot>',
     r"joint 'j' child link 'c' is not a <link> of the file"),
    ('<robot name="t"><link name="a"/><link name="b"/><joint name="j" type="fixed"><parent link="a"/></joint></robot>',
     r"joint 'j' needs <child link=...>"),
    ('<robot name="t"><link name="a"/><link name="b"/></robot>', r"the links form 2 separate trees \(roots a, b\)"),
    ('<robot name="t"><link name="a"/>\n<link/></robot>', r"bad.urdf: line 2: <link> without a name"),
    ('<robot name="t"><link name="a"/>\n<joint type="fixed"/></robot>', r"bad.urdf: line 2: <joint> without a name"),
    ('<robot name="t"><link name="a"/>\n<link name="a"/></robot>',
     r"bad.urdf: line 2: link 'a' is defined twice \(first on line 1\); link names must be unique"),
    ('<robot name="t"><link name="a"/><link name="b"/><link name="c"/>\n'
     '<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>\n'
     '<joint name="j" type="fixed"><parent link="b"/><child link="c"/></joint></robot>',
     r"bad.urdf: line 3: joint 'j' is defined twice \(first on line 2\); joint names must be unique"),
    ('<robot name="t"><link name="a"/><link name="b"/><link name="c"/>'
     '<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>'
     '<joint name="j2" type="fixed"><parent link="c"/><child link="b"/></joint></robot>',
     r"link 'b' is the child of two joints \('j1', 'j2'\); a URDF is a tree"),
    ('<robot name="t"><link name="a"/><link name="b"/><link name="c"/>'
     '<joint name="j1" type="fixed"><parent link="b"/><child link="c"/></joint>'
     '<joint name="j2" type="fixed"><parent link="c"/><child link="b"/></joint></robot>',
     r"bad.urdf: links b, c form a cycle detached from the root link 'a'; a robot is a tree"),
    ('<robot name="t"><link name="a"/><link name="b"/>'
     '<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>'
     '<joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>',
     r"every link has a parent link: the joints form a cycle"),
])
def test_malformed_urdf_names_the_file_and_element(tmp_path, text, match):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(RobotModelError, match=match):
        load_urdf(path)


@pytest.mark.parametrize("body, kind, match", [
    ('<origin xyz="1e155 0 0"/><limit lower="0" upper="1"/>', "revolute", r"<origin xyz='1e155 0 0'>: beyond 1e\+06 m"),
    ('<origin xyz="0 -2e6 0"/>', "continuous", r"<origin xyz='0 -2e6 0'>: beyond 1e\+06 m"),
    ('<origin rpy="0 1e300 0"/><limit lower="0" upper="1"/>', "revolute", r"<origin rpy='0 1e300 0'>: beyond 1e\+06 rad"),
    ('<limit lower="-1e300" upper="1e300"/>', "revolute", r"<limit lower='-1e300'>: beyond 1e\+06 rad"),
    ('<limit lower="0" upper="3e7"/>', "prismatic", r"<limit upper='3e7'>: beyond 1e\+06 m"),
    ('<limit lower="-1e300" upper="1e300"/>', "prismatic", r"<limit lower='-1e300'>: beyond 1e\+06 m"),
])
def test_urdf_numbers_beyond_the_model_bounds_are_refused_naming_the_element(tmp_path, body, kind, match):
    path = tmp_path / "far.urdf"
    path.write_text(_joint(body, kind=kind))
    with pytest.raises(RobotModelError, match=r"far.urdf: line 1: joint 'j': " + match):
        load_urdf(path)


def test_every_robot_model_keeps_lengths_and_limits_within_one_bound():
    from beekin.robot.model import MAX_ANGLE, MAX_LENGTH
    from beekin.robot.urdf import ChainJoint, from_chain, origin_transform

    far = origin_transform([MAX_LENGTH * 3, 0, 0])
    with pytest.raises(RobotModelError, match=r"pre\[0\] has an offset of 3e\+06 m; lengths beyond 1e\+06 m"):
        from_chain([ChainJoint("j", "revolute", far, (0, 0, 1), -1, 1)])
    with pytest.raises(RobotModelError, match=r"joint 'j' upper limit 1e\+300 rad is beyond 1e\+06 rad"):
        from_chain([ChainJoint("j", "revolute", np.eye(4), (0, 0, 1), -1, 1e300)])
    with pytest.raises(RobotModelError, match=r"joint 'j' lower limit -2e\+06 m is beyond 1e\+06 m"):
        from_chain([ChainJoint("j", "prismatic", np.eye(4), (0, 0, 1), -2e6, 1)])
    with pytest.raises(RobotModelError, match=r"tool has an offset"):
        beekin.load_robot("puma560").with_tool(origin_transform([0, 0, -5e6]))
    ok = from_chain([ChainJoint("j", "prismatic", origin_transform([MAX_LENGTH, 0, 0]), (0, 0, 1), -MAX_LENGTH, MAX_LENGTH),
                     ChainJoint("k", "revolute", np.eye(4), (0, 0, 1), -MAX_ANGLE, MAX_ANGLE)])
    assert np.all(np.isfinite(beekin.fk(ok, [1e6, 1e6])))


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(RobotModelError, match=r"nothere.urdf: no such URDF file"):
        beekin.load_robot(str(tmp_path / "nothere.urdf"))
    with pytest.raises(UnknownNameError, match=r"unknown robot 'pumaa'; built-in robots: .*or give a robot file"):
        beekin.load_robot("pumaa")


# The odd chain inside a robot with everything that must not matter outside it: a floating joint
# from the world to the mobile base, a planar joint of another part, a mimic gripper finger at the
# tip, a joint of an unknown type on a side branch, and meshes in a ROS package that does not exist.
EXTRAS = """
  <link name="world"/><link name="cart"/><link name="finger_a"/><link name="finger_b"/><link name="gadget"/>
  <link name="mesh_link"><visual><geometry><mesh filename="package://no_such_package/meshes/x.stl"/></geometry></visual></link>
  <joint name="float" type="floating"><parent link="world"/><child link="root"/></joint>
  <joint name="drive" type="planar"><parent link="world"/><child link="cart"/></joint>
  <joint name="finger_a_joint" type="prismatic"><parent link="tip"/><child link="finger_a"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="finger_b_joint" type="prismatic"><parent link="tip"/><child link="finger_b"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/><mimic joint="finger_a_joint"/></joint>
  <joint name="odd_type" type="spherical"><parent link="l1"/><child link="gadget"/></joint>
  <joint name="mesh_mount" type="fixed"><parent link="l4"/><child link="mesh_link"/></joint>
"""


@pytest.fixture
def crowded_path(tmp_path):
    path = tmp_path / "crowded.urdf"
    path.write_text(ODD_URDF.replace("</robot>", EXTRAS + "</robot>"))
    return path


def test_joints_outside_the_chain_are_ignored_whatever_their_type(crowded_path):
    robot = load_urdf(crowded_path, "root", "tip")
    assert robot.joint_names == ("j1", "j2", "slide", "j4")
    for q in random_configurations(robot, 10, seed=4):
        np.testing.assert_allclose(beekin.fk(robot, q), chain_product(q), atol=1e-13)
    assert beekin.load_robot(f"{crowded_path}:root:tip").joint_names == robot.joint_names
    finger = load_urdf(crowded_path, "root", "finger_a")  # a chain through the (unmimicked) finger
    assert finger.joint_names[-1] == "finger_a_joint"


def test_chain_through_floating_or_planar_joints_or_to_an_absent_leader_is_refused(crowded_path):
    with pytest.raises(RobotModelError, match=r"crowded.urdf: line \d+: the chain passes through the floating joint "
                                              r"'float'; .*choose a base link at or below 'root'"):
        load_urdf(crowded_path, "world", "tip")
    with pytest.raises(RobotModelError, match=r"the planar joint 'drive'"):
        load_urdf(crowded_path, "world", "cart")
    with pytest.raises(RobotModelError, match=r"crowded.urdf: line \d+: joint 'finger_b_joint' mimics joint "
                                              r"'finger_a_joint', which is not a moving joint of the chain"):
        load_urdf(crowded_path, "root", "finger_b")
    with pytest.raises(RobotModelError, match=r"joint 'odd_type' has type 'spherical'"):
        load_urdf(crowded_path, "root", "gadget")
    # by default the chain starts at the root, 'world', above the floating joint
    with pytest.raises(RobotModelError, match=r"the tree branches at link 'world' into 2 moving parts \(root, cart\)"):
        load_urdf(crowded_path)


def test_chain_syntax_with_both_forms_is_refused(odd_path):
    with pytest.raises(RobotModelError, match=r"give the chain either as 'root:tip' or as base and tip links"):
        load_urdf(odd_path, "root", chain="root:tip")


# --------------------------------------------------------------------------- xacro

XACRO = Path(__file__).parent / "data" / "arm.urdf.xacro"


def test_xacro_file_expands_with_its_arguments():
    pytest.importorskip("xacro")
    robot = beekin.load_robot(str(XACRO), xacro_args={"upper_length": 0.5, "prefix": "left_"})
    assert robot.name == "xacro_arm" and robot.dof == 3
    assert robot.joint_names == ("left_shoulder", "left_elbow", "left_wrist")
    # q = 0: the arm stands along z: base 0.1 + upper 0.5 + forearm (default 0.3) + flange 0.05
    np.testing.assert_allclose(beekin.fk(robot, np.zeros(3))[:3, 3], [0, 0, 0.95], atol=1e-15)
    longer = beekin.load_robot(str(XACRO), xacro_args={"upper_length": "0.7", "forearm_length": "0.4"})
    np.testing.assert_allclose(beekin.fk(longer, np.zeros(3))[:3, 3], [0, 0, 1.25], atol=1e-15)
    # elbow at 90 deg: the forearm and flange swing into x (the elbow axis is y)
    pose = beekin.fk(longer, [0.0, np.pi / 2, 0.0])
    np.testing.assert_allclose(pose[:3, 3], [0.45, 0, 0.8], atol=1e-15)
    short = beekin.load_robot(f"{XACRO}:upper:flange", xacro_args={"upper_length": 0.5})
    assert short.joint_names == ("elbow", "wrist") and short.source == "URDF arm.urdf.xacro, chain upper -> flange"


def test_xacro_missing_argument_and_missing_package_are_clear(monkeypatch):
    pytest.importorskip("xacro")
    with pytest.raises(RobotModelError, match=r"arm.urdf.xacro: xacro argument 'upper_length' is required .*"
                                              r"give it in xacro_args, or --xacro-arg NAME:=VALUE on the command line \(given: prefix\)"):
        beekin.load_robot(str(XACRO), xacro_args={"prefix": "x_"})
    with pytest.raises(RobotModelError, match=r"xacro_args apply to .xacro files only"):
        load_urdf(SHIPPED, xacro_args={"a": 1})
    import sys
    monkeypatch.setitem(sys.modules, "xacro", None)  # as if not installed
    with pytest.raises(RobotModelError, match=r"needs the xacro package: pip install 'beekin\[xacro\]'"):
        beekin.load_robot(str(XACRO), xacro_args={"upper_length": 0.5})


def test_xacro_errors_inside_the_file_name_it(tmp_path):
    pytest.importorskip("xacro")
    bad = tmp_path / "bad.xacro"
    bad.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="b"><xacro:no_such_macro/></robot>')
    with pytest.raises(RobotModelError, match=r"bad.xacro: xacro cannot expand the file"):
        beekin.load_robot(str(bad))


_PATHS_XACRO = """<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="paths_arm">
  <xacro:include filename="parts/links.xacro"/>
  <xacro:property name="pkg" value="$(find my_pkg)"/>
  <xacro:property name="here" value="$(dirname)"/>
  <xacro:property name="top" value="$(cwd)"/>
  <xacro:property name="b" value="${xacro.load_yaml(pkg + '/config/b.yaml')['length']}"/>
  <xacro:property name="c" value="${xacro.load_yaml(top + '/c.yaml')['length']}"/>
  <xacro:property name="d" value="${xacro.load_yaml(here + '/d.yaml')['length']}"/>
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tip"/>
  <xacro:joint name="ja" parent="base" child="l1" length="${a}"/>
  <xacro:joint name="jb" parent="l1" child="l2" length="${b}"/>
  <xacro:joint name="jc" parent="l2" child="l3" length="${c}"/>
  <xacro:joint name="jd" parent="l3" child="tip" length="${d}"/>
</robot>
"""
_PATHS_LINKS = """<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="a" value="${xacro.load_yaml('a.yaml')['length']}" lazy_eval="false"/>
  <xacro:macro name="joint" params="name parent child length">
    <joint name="${name}" type="revolute"><parent link="${parent}"/><child link="${child}"/>
      <origin xyz="0 0 ${length}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  </xacro:macro>
</robot>
"""


def _yaml(path: Path, length: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"length: {length}\n")


def test_every_path_a_xacro_reads_is_found_from_its_own_folder_never_the_working_directory(tmp_path, monkeypatch):
    """Includes, load_yaml (from the included file's folder), $(find PKG) (the file's own folder tree),
    $(cwd) and $(dirname): the same robot from any working directory, and never the working
    directory's files of the same names (decoys of 100 m there)."""
    pytest.importorskip("xacro")
    for name in ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH"):
        monkeypatch.delenv(name, raising=False)
    urdf = tmp_path / "ws" / "my_pkg" / "urdf"
    (urdf / "parts").mkdir(parents=True)
    (urdf / "arm.urdf.xacro").write_text(_PATHS_XACRO)
    (urdf / "parts" / "links.xacro").write_text(_PATHS_LINKS)
    _yaml(urdf / "parts" / "a.yaml", 0.1)  # relative to the including file's folder: parts/
    _yaml(tmp_path / "ws" / "my_pkg" / "config" / "b.yaml", 0.2)
    _yaml(urdf / "c.yaml", 0.3)
    _yaml(urdf / "d.yaml", 0.4)
    elsewhere = tmp_path / "elsewhere"  # the working directory, holding every name the file reads
    (elsewhere / "parts").mkdir(parents=True)
    (elsewhere / "parts" / "links.xacro").write_text(_PATHS_LINKS.replace("'a.yaml'", "'../a.yaml'"))
    for decoy in ("a.yaml", "parts/a.yaml", "my_pkg/config/b.yaml", "config/b.yaml", "c.yaml", "d.yaml"):
        _yaml(elsewhere / decoy, 100.0)
    monkeypatch.chdir(elsewhere)
    from beekin.robot.xacro_file import INCLUDED_FILES

    for path in (urdf / "arm.urdf.xacro", Path("../ws/my_pkg/urdf/arm.urdf.xacro")):
        robot = load_urdf(path)
        np.testing.assert_allclose(beekin.fk(robot, np.zeros(4))[:3, 3], [0, 0, 1.0], atol=1e-15)
        assert set(INCLUDED_FILES[robot]) == {str(urdf / "parts" / "links.xacro"), str(urdf / "parts" / "a.yaml"),
                                              str(tmp_path / "ws" / "my_pkg" / "config" / "b.yaml"),
                                              str(urdf / "c.yaml"), str(urdf / "d.yaml")}
    monkeypatch.chdir(tmp_path / "ws")
    robot = load_urdf("my_pkg/urdf/arm.urdf.xacro")
    np.testing.assert_allclose(beekin.fk(robot, np.zeros(4))[:3, 3], [0, 0, 1.0], atol=1e-15)


def test_xacro_find_looks_in_the_package_roots_and_names_them_when_it_fails(tmp_path, monkeypatch):
    pytest.importorskip("xacro")
    for name in ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH"):
        monkeypatch.delenv(name, raising=False)
    path = tmp_path / "robot" / "arm.urdf.xacro"
    path.parent.mkdir()
    path.write_text(_PATHS_XACRO.replace("my_pkg", "far_pkg").replace('<xacro:include filename="parts/links.xacro"/>',
                                                                       '<xacro:include filename="$(find far_pkg)/urdf/links.xacro"/>')
                    .replace("${xacro.load_yaml(top + '/c.yaml')['length']}", "0.3")
                    .replace("${xacro.load_yaml(here + '/d.yaml')['length']}", "0.4"))
    store = tmp_path / "store"
    (store / "far_pkg" / "urdf").mkdir(parents=True)
    (store / "far_pkg" / "urdf" / "links.xacro").write_text(_PATHS_LINKS)
    _yaml(store / "far_pkg" / "urdf" / "a.yaml", 0.1)
    _yaml(store / "far_pkg" / "config" / "b.yaml", 0.2)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RobotModelError) as info:
        load_urdf(path)
    text = str(info.value)
    assert "\n" not in text and "$(find far_pkg)" in text and "not found" in text
    assert str(tmp_path / "robot" / "far_pkg") in text and "--package-dir" in text
    for dirs in ([store], {"far_pkg": store / "far_pkg"}):
        robot = load_urdf(path, package_dirs=dirs)
        np.testing.assert_allclose(beekin.fk(robot, np.zeros(4))[:3, 3], [0, 0, 1.0], atol=1e-15)
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(store))
    robot = beekin.load_robot(path)
    np.testing.assert_allclose(beekin.fk(robot, np.zeros(4))[:3, 3], [0, 0, 1.0], atol=1e-15)


def test_xacro_loads_from_eight_threads_each_see_their_own_arguments():
    """xacro keeps its arguments and file stack in module globals: without beekin's lock, about one
    load in thousands from 8 threads failed ("Undefined substitution argument") or read another
    thread's arguments. Thread switches are forced every microsecond to make the race likely."""
    pytest.importorskip("xacro")
    import sys
    from concurrent.futures import ThreadPoolExecutor

    def load(k: int):
        upper = 0.2 + 0.01 * k
        robot = load_urdf(XACRO, xacro_args={"upper_length": upper, "prefix": f"t{k}_"})
        return k, upper, robot

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        with ThreadPoolExecutor(8) as pool:
            loaded = list(pool.map(load, range(160)))
    finally:
        sys.setswitchinterval(interval)
    for k, upper, robot in loaded:
        assert robot.joint_names == (f"t{k}_shoulder", f"t{k}_elbow", f"t{k}_wrist")
        np.testing.assert_allclose(beekin.fk(robot, np.zeros(3))[:3, 3], [0, 0, 0.1 + upper + 0.3 + 0.05], atol=1e-12)
