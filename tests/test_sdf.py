"""SDFormat models: random arms written as URDF (read by Pinocchio, an independent reader) and as SDF
in three styles (model-frame poses, relative_to chains with frames / degrees / quaternions, SDFormat 1.6
with parent-model-frame axes) agree to 1e-12; <include> with model:// URIs, .world files, collision
shapes equal to the URDF's, errors; example-robot-data's Cassie."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import example_robots_dir, pinocchio_frame_pose, random_configurations

import beekin
from beekin.exceptions import RobotModelError
from beekin.robot.collision import collision_from_urdf

pin = pytest.importorskip("pinocchio")
Rotation = pytest.importorskip("scipy.spatial.transform").Rotation

KINDS = ["revolute", "prismatic", "continuous", "fixed", "revolute", "revolute", "revolute"]


def _h(rot, xyz):
    out = np.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = xyz
    return out


def _rpy(t):  # roll pitch yaw of a pose: R = Rz(y) Ry(p) Rx(r) = extrinsic x, y, z
    return Rotation.from_matrix(t[:3, :3]).as_euler("xyz")


def _fmt(values):
    return " ".join(repr(float(v)) for v in values)


def _pose(t, relative_to=None, style="rpy"):
    attr = f' relative_to="{relative_to}"' if relative_to else ""
    if style == "quat":
        return f'<pose{attr} rotation_format="quat_xyzw">{_fmt(t[:3, 3])} {_fmt(Rotation.from_matrix(t[:3, :3]).as_quat())}</pose>'
    if style == "deg":
        return f'<pose{attr} degrees="true">{_fmt(t[:3, 3])} {_fmt(np.rad2deg(_rpy(t)))}</pose>'
    return f"<pose{attr}>{_fmt(t[:3, 3])} {_fmt(_rpy(t))}</pose>"


def _random_pose(rng, scale=0.3):
    return _h(Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix(), rng.normal(0, scale, 3))


class Arm:
    """A random serial arm: links base, l1 .. l7, tip (tip fixed to l7); joint j_i moves l_i."""

    def __init__(self, seed: int):
        rng = np.random.default_rng(seed)
        self.links = ["base"] + [f"l{i + 1}" for i in range(len(KINDS))] + ["tip"]
        self.joints = []  # (name, kind, parent, child, origin (4, 4) in the parent link, axis (3,), lower, upper)
        for i, kind in enumerate(KINDS):
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            lower, upper = (-0.3, 0.4) if kind == "prismatic" else (-2.5, 2.7)
            self.joints.append((f"j{i + 1}", kind, self.links[i], self.links[i + 1], _random_pose(rng), axis, lower, upper))
        self.joints.append(("tip_joint", "fixed", self.links[-2], "tip", _random_pose(rng), np.array([1.0, 0, 0]), 0, 0))
        # URDF link frames at q = 0 in the base frame; the SDF link frames are offset from them (but not base, tip)
        self.urdf_pose = {"base": np.eye(4)}
        for name, kind, parent, child, origin, *_ in self.joints:
            self.urdf_pose[child] = self.urdf_pose[parent] @ origin
        self.offset = {link: (np.eye(4) if link in ("base", "tip") else _random_pose(rng, 0.1)) for link in self.links}
        self.base_in_model = _random_pose(rng)  # the base link's pose in the model frame
        self.model_pose = _random_pose(rng)  # the model's pose in the world

    def urdf(self, collision=False) -> str:
        links = []
        for link in self.links:
            body = ""
            if collision:  # a box, a cylinder, a sphere per link, in the URDF link frame
                body = ('<collision><origin xyz="0.05 0.01 0" rpy="0.1 0.2 0.3"/><geometry><box size="0.1 0.04 0.03"/></geometry></collision>'
                        '<collision><origin xyz="0 0 0.1" rpy="0 1.2 0"/><geometry><cylinder radius="0.02" length="0.2"/></geometry></collision>'
                        '<collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>')
            links.append(f'<link name="{link}">{body}</link>')
        joints = []
        for name, kind, parent, child, origin, axis, lower, upper in self.joints:
            limit = f'<limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/>' if kind in ("revolute", "prismatic") else ""
            joints.append(f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                          f'<origin xyz="{_fmt(origin[:3, 3])}" rpy="{_fmt(_rpy(origin))}"/><axis xyz="{_fmt(axis)}"/>{limit}</joint>')
        return f'<robot name="arm">{"".join(links)}{"".join(joints)}</robot>'

    def model_frame(self, link):  # the SDF link frame in the model frame
        return self.base_in_model @ self.urdf_pose[link] @ self.offset[link]

    def _limit(self, kind, lower, upper):
        if kind in ("revolute", "prismatic"):
            return f"<limit><lower>{lower}</lower><upper>{upper}</upper></limit>"
        return ""

    def _collisions(self, link, relative_frame=None):
        """The URDF's collision shapes in the SDF link frame (or posed relative to `relative_frame`,
        the URDF link frame there)."""
        shapes = [(_h(Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_matrix(), [0.05, 0.01, 0]), "<box><size>0.1 0.04 0.03</size></box>"),
                  (_h(Rotation.from_euler("xyz", [0, 1.2, 0]).as_matrix(), [0, 0, 0.1]), "<cylinder><radius>0.02</radius><length>0.2</length></cylinder>"),
                  (_h(np.eye(3), [0.02, 0, 0]), "<sphere><radius>0.03</radius></sphere>")]
        out = []
        for k, (t, geometry) in enumerate(shapes):
            pose = _pose(t, relative_frame) if relative_frame else _pose(np.linalg.inv(self.offset[link]) @ t)
            out.append(f'<collision name="c{k}">{pose}<geometry>{geometry}</geometry></collision>')
        return "".join(out)

    def sdf_model_frame(self, version="1.9", collision=False, model="arm") -> str:
        """Links posed in the model frame, joints in their child links (the default), axes in the joint frame."""
        body = [_pose(self.model_pose)]
        for link in self.links:
            body.append(f'<link name="{link}">{_pose(self.model_frame(link))}{self._collisions(link) if collision else ""}</link>')
        for name, kind, parent, child, origin, axis, lower, upper in self.joints:
            body.append(f'<joint name="{name}" type="{kind}"><parent>{parent}</parent><child>{child}</child>'
                        f'{_pose(np.linalg.inv(self.offset[child]))}<axis><xyz>{_fmt(axis)}</xyz>'
                        f'{self._limit(kind, lower, upper)}</axis></joint>')
        return f'<?xml version="1.0"?><sdf version="{version}"><model name="{model}">{"".join(body)}</model></sdf>'

    def sdf_relative_to(self, collision=False) -> str:
        """Every pose relative to another frame: links to the joint that moves them (or an explicit
        <frame> attached to it), joints to their parent links, axes expressed in the model frame;
        euler in degrees and quaternions mixed in."""
        body = [_pose(self.model_pose)]
        styles = ["rpy", "deg", "quat"]
        body.append(f'<link name="base">{_pose(self.base_in_model, style="quat")}'
                    f'{self._collisions("base", "base") if collision else ""}</link>')
        for i, (name, kind, parent, child, origin, axis, lower, upper) in enumerate(self.joints):
            style = styles[i % 3]
            if i == 2:  # link l3 posed relative to a frame attached to joint j3, itself posed relative to j3
                helper = _random_pose(np.random.default_rng(i), 0.2)
                body.append(f'<frame name="helper" attached_to="{name}">{_pose(helper, name, style)}</frame>')
                link_pose = _pose(np.linalg.inv(helper) @ self.offset[child], "helper", style)
            else:
                link_pose = _pose(self.offset[child], name, style)
            # a joint's frame is the URDF's child link frame: in the parent's SDF frame, inv(O_parent) @ origin
            joint_pose = _pose(np.linalg.inv(self.offset[parent]) @ origin, parent, style)
            axis_model = self.model_frame(child)[:3, :3] @ np.linalg.inv(self.offset[child])[:3, :3] @ axis
            body.append(f'<joint name="{name}" type="{kind}"><parent>{parent}</parent><child>{child}</child>{joint_pose}'
                        f'<axis><xyz expressed_in="__model__">{_fmt(axis_model)}</xyz>{self._limit(kind, lower, upper)}</axis></joint>')
            # the links are written after the joints they are posed relative to: order does not matter
            collisions = ""
            if collision:
                body.append(f'<frame name="urdf_{child}" attached_to="{child}">'
                            f'{_pose(np.linalg.inv(self.offset[child]), child)}</frame>')
                collisions = self._collisions(child, f"urdf_{child}")
            body.append(f'<link name="{child}">{link_pose}{collisions}</link>')
        return f'<sdf version="1.10"><model name="arm">{"".join(body)}</model></sdf>'

    def sdf_16(self) -> str:
        """SDFormat 1.6: link poses in the model frame, joint poses in the child, axes in the model frame
        (use_parent_model_frame)."""
        body = [_pose(self.model_pose)]
        for link in self.links:
            body.append(f'<link name="{link}">{_pose(self.model_frame(link))}</link>')
        for name, kind, parent, child, origin, axis, lower, upper in self.joints:
            axis_model = self.model_frame(child)[:3, :3] @ np.linalg.inv(self.offset[child])[:3, :3] @ axis
            body.append(f'<joint name="{name}" type="{kind}"><parent>{parent}</parent><child>{child}</child>'
                        f'{_pose(np.linalg.inv(self.offset[child]))}<axis><xyz>{_fmt(axis_model)}</xyz>'
                        f'<use_parent_model_frame>true</use_parent_model_frame>{self._limit(kind, lower, upper)}</axis></joint>')
        return f'<sdf version="1.6"><model name="arm">{"".join(body)}</model></sdf>'


def _check_fk(robot, arm: Arm, count=30, seed=0):
    model = pin.buildModelFromXML(arm.urdf())
    data = model.createData()
    assert robot.joint_names == tuple(j[0] for j in arm.joints if j[1] != "fixed")
    worst = 0.0
    for q in random_configurations(robot, count, seed):
        reference = pinocchio_frame_pose(pin, model, data, robot, q, "tip", "base")
        worst = max(worst, float(np.abs(beekin.fk(robot, q) - reference).max()))
    assert worst < 1e-12, worst


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("style", ["model_frame", "relative_to", "sdf_16"])
def test_sdf_arm_fk_equals_pinocchio_on_the_same_arm_as_urdf(tmp_path, seed, style):
    arm = Arm(seed)
    path = tmp_path / "arm.sdf"
    path.write_text({"model_frame": arm.sdf_model_frame, "relative_to": arm.sdf_relative_to, "sdf_16": arm.sdf_16}[style]())
    robot = beekin.load_robot(path)  # default chain: the root link to the one leaf
    _check_fk(robot, arm, seed=seed)
    assert robot.continuous.tolist() == [kind == "continuous" for kind in KINDS if kind != "fixed"]
    assert robot.source.startswith("SDF arm.sdf, model arm, chain base -> tip")
    explicit = beekin.load_robot(f"{path}:base:tip")
    np.testing.assert_array_equal(beekin.fk(explicit, np.full(robot.dof, 0.2)), beekin.fk(robot, np.full(robot.dof, 0.2)))


def test_sdf_collision_shapes_equal_the_urdfs(tmp_path):
    arm = Arm(3)
    (tmp_path / "arm.urdf").write_text(arm.urdf(collision=True))
    reference = collision_from_urdf(beekin.load_robot(tmp_path / "arm.urdf"))
    for text in (arm.sdf_model_frame(collision=True), arm.sdf_relative_to(collision=True)):
        (tmp_path / "arm.sdf").write_text(text)
        geometry = collision_from_urdf(beekin.load_robot(tmp_path / "arm.sdf"))
        assert geometry.names == reference.names and geometry.link_names == reference.link_names
        np.testing.assert_allclose(geometry.local, reference.local, atol=1e-12)


GRIPPER = """<?xml version="1.0"?>
<sdf version="1.9">
  <model name="my_gripper">
    <pose>1 2 3 0 0 0</pose>
    <link name="palm"><pose>0 0 0.02 0 0 0</pose>
      <collision name="c"><geometry><mesh><uri>model://my_gripper/meshes/palm.stl</uri></mesh></geometry></collision>
    </link>
    <link name="finger"><pose relative_to="palm">0.03 0 0.05 0 0 0</pose></link>
    <frame name="grasp" attached_to="palm"><pose>0 0 0.1 0 0 0</pose></frame>
    <joint name="finger_joint" type="prismatic"><parent>palm</parent><child>finger</child>
      <axis><xyz>1 0 0</xyz><limit><lower>0</lower><upper>0.04</upper></limit></axis></joint>
  </model>
</sdf>
"""


def _gripper_folder(root: Path) -> Path:
    trimesh = pytest.importorskip("trimesh")
    folder = root / "my_gripper"
    (folder / "meshes").mkdir(parents=True)
    (folder / "model.config").write_text('<?xml version="1.0"?><model><name>my_gripper</name>'
                                         '<sdf version="1.9">gripper.sdf</sdf></model>')
    (folder / "gripper.sdf").write_text(GRIPPER)
    trimesh.creation.box(extents=[0.06, 0.08, 0.02]).export(folder / "meshes" / "palm.stl")
    return folder


def _arm_with_gripper(arm: Arm) -> str:
    """The model-frame SDF arm with the gripper included at its tip: the include's pose, relative to
    the tip link, replaces the gripper's own; a fixed joint welds the palm to the tip."""
    text = arm.sdf_model_frame()
    mount = _h(Rotation.from_euler("xyz", [0.2, -0.1, 0.4]).as_matrix(), [0.01, 0.02, 0.03])
    include = (f'<include><uri>model://my_gripper</uri><name>hand</name>{_pose(mount, "tip")}</include>'
               '<joint name="mount" type="fixed"><parent>tip</parent><child>hand::palm</child></joint>')
    return text.replace("</model></sdf>", include + "</model></sdf>"), mount


def test_include_with_model_uri_relative_to_and_nested_names(tmp_path, monkeypatch):
    for name in ("GZ_SIM_RESOURCE_PATH", "IGN_GAZEBO_RESOURCE_PATH", "GAZEBO_MODEL_PATH", "SDF_PATH",
                 "ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH"):
        monkeypatch.delenv(name, raising=False)
    _gripper_folder(tmp_path / "models")
    arm = Arm(4)
    text, mount = _arm_with_gripper(arm)
    path = tmp_path / "models" / "arm" / "arm.sdf"  # my_gripper is found beside the arm's folder
    path.parent.mkdir(parents=True)
    path.write_text(text)
    robot = beekin.load_robot(f"{path}:base:hand::finger")
    assert robot.joint_names[-1] == "hand::finger_joint"
    q = random_configurations(robot, 10, 5)
    plain = beekin.load_robot(f"{path}:base:tip")
    palm = mount @ _h(np.eye(3), [0, 0, 0.02])  # the include's pose places the model frame; palm at 0.02 in it
    finger = _h(np.eye(3), [0.03, 0, 0.05])
    for row in q:
        expected = beekin.fk(plain, row[:-1]) @ palm @ finger
        expected[:3, 3] += expected[:3, 0] * row[-1]  # the prismatic finger along the palm's x axis
        np.testing.assert_allclose(beekin.fk(robot, row), expected, atol=1e-12)
    geometry = collision_from_urdf(robot)  # the palm's mesh through model://my_gripper/...
    assert "hand::palm" in geometry.names
    # elsewhere: found through package_dirs, or through Gazebo's resource path, else an error naming the places
    away = tmp_path / "away" / "arm.sdf"
    away.parent.mkdir()
    away.write_text(text)
    with pytest.raises(RobotModelError, match=r"included model 'model://my_gripper' not found; looked in: .*"
                                              r"--package-dir"):
        beekin.load_robot(away)
    robot2 = beekin.load_robot(f"{away}:base:hand::finger", package_dirs=[tmp_path / "models"])
    np.testing.assert_allclose(beekin.fk(robot2, q[0]), beekin.fk(robot, q[0]), atol=1e-15)
    monkeypatch.setenv("GZ_SIM_RESOURCE_PATH", str(tmp_path / "models"))
    from beekin.robot.sdf import load_sdf

    robot3 = load_sdf(away, "base", "hand::finger")
    np.testing.assert_allclose(beekin.fk(robot3, q[0]), beekin.fk(robot, q[0]), atol=1e-15)


def test_world_file_with_one_model_and_placement_frame(tmp_path):
    arm = Arm(5)
    model = arm.sdf_model_frame().split("?>", 1)[1].replace('<sdf version="1.9">', "").replace("</sdf>", "")
    world = (f'<?xml version="1.0"?><sdf version="1.9"><world name="w">'
             f'<include><uri>model://ground_plane</uri></include>'  # not found here: skipped, it is no robot
             f'<model name="table"><static>true</static><link name="top"/></model>{model}</world></sdf>')
    path = tmp_path / "scene.world"
    path.write_text(world)
    robot = beekin.load_robot(path)
    _check_fk(robot, arm, count=10)
    with pytest.raises(RobotModelError, match=r"no model 'nope'; models: table, arm; includes not read: model://ground_plane"):
        beekin.load_robot(path, model="nope")
    with pytest.raises(RobotModelError, match=r"chain 'top' -> 'top'|no moving joint"):
        beekin.load_robot(f"{path}:top", model="table")
    # placement_frame: the model's pose places frame l3 instead of the model frame; the chain is unchanged
    placed = world.replace('<model name="arm">', '<model name="arm" placement_frame="l3">')
    path.write_text(placed)
    _check_fk(beekin.load_robot(path), arm, count=5)


def test_errors_name_the_file_and_suffixes(tmp_path):
    arm = Arm(6)
    path = tmp_path / "arm.sdf"
    path.write_text(arm.sdf_model_frame())
    with pytest.raises(RobotModelError) as info:
        beekin.load_robot(f"{path}:base:tpi")
    assert str(info.value).startswith(f"{path}: unknown tip link 'tpi'; nearest: 'tip'")
    assert "possible tips (the tree's leaves): tip" in str(info.value)
    ball = arm.sdf_model_frame().replace('<joint name="j2" type="prismatic">', '<joint name="j2" type="ball">')
    path.write_text(ball)
    with pytest.raises(RobotModelError, match=r"arm.sdf: line \d+: the chain passes through the ball joint 'j2'"):
        beekin.load_robot(path)
    assert beekin.load_robot(f"{path}:l2:tip").dof == 4  # a ball joint outside the chain is ignored
    loop = arm.sdf_model_frame().replace(
        "</model>", '<joint name="loop" type="revolute"><parent>base</parent><child>l5</child>'
                    '<axis><xyz>0 0 1</xyz></axis></joint></model>')
    path.write_text(loop)
    with pytest.raises(RobotModelError, match=r"children of several joints \(kinematic loops\); name the chain"):
        beekin.load_robot(path)
    with pytest.raises(RobotModelError, match=r"link 'l5' on the chain is the child of several joints"):
        beekin.load_robot(f"{path}:base:tip")
    assert beekin.load_robot(f"{path}:l5:tip").dof == 2  # the loop is outside this chain
    cycle = arm.sdf_relative_to().replace('<pose relative_to="j1">', '<pose relative_to="l2">', 1)
    path.write_text(cycle)
    with pytest.raises(RobotModelError, match=r"relative to each other in a cycle"):
        beekin.load_robot(path)
    other = tmp_path / "arm.dae"
    other.write_text("<COLLADA/>")
    with pytest.raises(RobotModelError) as info:
        beekin.load_robot(str(other))
    for suffix in (".toml", ".yaml", ".yml", ".json", ".urdf", ".xacro", ".xml", ".sdf", ".world"):
        assert suffix in str(info.value)
    assert "unknown robot file type '.dae'" in str(info.value)


def test_example_robot_data_cassie_leg():
    """Cassie (SDFormat 1.6, model:// meshes, ball joints and closed loops in its legs): the leg chain
    pelvis -> left-foot loads; at q = 0 the foot's pose equals the one its <pose> elements give."""
    folder = example_robots_dir() / "cassie_description" / "robots"
    path = folder / "cassie_v2.sdf"
    robot = beekin.load_robot(f"{path}:pelvis:left-foot")
    from lxml import etree

    root = etree.parse(str(path)).getroot()

    def link_pose(name):
        values = [float(v) for v in root.find(f".//link[@name='{name}']/pose").text.split()]
        return _h(Rotation.from_euler("xyz", values[3:]).as_matrix(), values[:3])

    expected = np.linalg.inv(link_pose("pelvis")) @ link_pose("left-foot")
    np.testing.assert_allclose(beekin.fk(robot, np.zeros(robot.dof)), expected, atol=1e-12)
    assert robot.dof >= 5 and np.isfinite(beekin.fk(robot, np.full(robot.dof, 0.1))).all()
    geometry = collision_from_urdf(robot)  # its model://example-robot-data/... meshes, found in its own tree
    assert "left-foot" in geometry.names
