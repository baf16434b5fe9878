"""Mimic joints inside a chain: a joint that follows another (q_f = multiplier * q_leader + offset) is no
DOF of its own. FK against Pinocchio (which models mimic joints) on a hand-written arm and on the PR2's
gripper finger chain of example-robot-data, the Jacobian against finite differences of FK, MJCF joint
equalities against MuJoCo's own constraint residual, IK round trips through every entry point, errors."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import beekin
from beekin.kinematics.jacobian import jacobian
from beekin.exceptions import InvalidInputError, RobotModelError

from conftest import example_robots_dir, pinocchio_frame_pose, random_configurations

DATA = Path(__file__).parent / "data"
ARM = DATA / "mimic_arm.urdf"


@pytest.fixture(scope="module")
def arm():
    return beekin.load_robot(f"{ARM}:base:tip")


def test_mimic_joints_are_no_dof_and_narrow_their_leaders_limits(arm):
    assert arm.joint_names == ("j1", "j2", "slide", "j4", "j6")
    assert arm.coupling.names == ("j1", "j2", "j3", "slide", "slide2", "j4", "j5", "j6")
    assert len(arm.joint_types) == 8 and arm.dof == 5
    assert arm.dof_types.tolist() == [0, 0, 1, 0, 0]
    # j3 = -0.5 j2 + 0.2 in [-0.4, 0.6] -> j2 in [-0.8, 1.2]; slide2 = 2 slide in [0, 0.3] -> slide <= 0.15;
    # j5 = 1.5 j3 - 0.1 = -0.75 j2 + 0.2 (a follower of a follower) in [-3, 3] leaves j2 alone.
    np.testing.assert_allclose(arm.limits, [[-2, 2], [-0.8, 1.2], [0, 0.15], [-2.5, 2.5], [-3, 3]], atol=1e-15)
    np.testing.assert_allclose(arm.coupling.multiplier, [1, 1, -0.5, 1, 2, 1, -0.75, 1])
    np.testing.assert_allclose(arm.coupling.offset, [0, 0, 0.2, 0, 0, 0, 0.2, 0], atol=1e-15)
    assert arm.coupling.source.tolist() == [0, 1, 1, 2, 2, 3, 1, 4]


def test_fk_matches_pinocchio_mimic_joints(arm, tmp_path):
    pin = pytest.importorskip("pinocchio")
    # Pinocchio wants each leader parsed before its follower and no follower of a follower: its copy
    # of the file has the off-chain finger unmimicked and j5 coupled to j2 directly (the same motion).
    text = ARM.read_text().replace('<mimic joint="j6"/>', "").replace(
        '<mimic joint="j3" multiplier="1.5" offset="-0.1"/>', '<mimic joint="j2" multiplier="-0.75" offset="0.2"/>')
    (tmp_path / "arm.urdf").write_text(text)
    model = pin.buildModelFromUrdf(str(tmp_path / "arm.urdf"), mimic=True)
    assert model.nq == 6  # the chain's 5 independent joints and the off-chain finger, unmimicked here
    data = model.createData()
    worst = 0.0
    for q in random_configurations(arm, 30, seed=1):
        expected = pinocchio_frame_pose(pin, model, data, arm, q, "tip")
        np.testing.assert_allclose(beekin.fk(arm, q), expected, rtol=0, atol=1e-12)
        worst = max(worst, np.abs(beekin.fk(arm, q) - expected).max())
    qs = random_configurations(arm, 30, seed=2)
    np.testing.assert_allclose(beekin.fk_batch(arm, qs), [pinocchio_frame_pose(pin, model, data, arm, q, "tip") for q in qs],
                               rtol=0, atol=1e-12)


def test_pr2_finger_tip_chain_matches_pinocchio():
    """The PR2's r_gripper_l_finger_tip_joint mimics r_gripper_l_finger_joint, both in the chain."""
    pin = pytest.importorskip("pinocchio")
    path = example_robots_dir() / "pr2_description/urdf/pr2.urdf"
    robot = beekin.load_robot(f"{path}:base_footprint:r_gripper_l_finger_tip_link")
    assert robot.dof == 9 and len(robot.joint_types) == 10
    assert robot.joint_names[-1] == "r_gripper_l_finger_joint"
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    data = model.createData()
    for q in random_configurations(robot, 20, seed=3):
        np.testing.assert_allclose(beekin.fk(robot, q),
                                   pinocchio_frame_pose(pin, model, data, robot, q, "r_gripper_l_finger_tip_link"),
                                   rtol=0, atol=1e-12)


def _fd_jacobian(robot, q, h=1e-6):
    jac = np.empty((6, robot.dof))
    for j in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[j] = h
        plus, minus = beekin.fk(robot, q + dq), beekin.fk(robot, q - dq)
        jac[:3, j] = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
        jac[3:, j] = Rotation.from_matrix(plus[:3, :3] @ minus[:3, :3].T).as_rotvec() / (2 * h)
    return jac


def test_jacobian_sums_the_columns_a_leader_drives(arm):
    for q in random_configurations(arm, 10, seed=4):
        np.testing.assert_allclose(jacobian(arm, q), _fd_jacobian(arm, q), rtol=0, atol=1e-7)
    point = np.array([0.01, -0.02, 0.03])
    q = random_configurations(arm, 1, seed=5)[0]
    jac = jacobian(arm, q, point)
    h = 1e-6
    for j in range(arm.dof):
        dq = np.zeros(arm.dof)
        dq[j] = h
        p = [(beekin.fk(arm, q + s * dq) @ np.r_[point, 1])[:3] for s in (1, -1)]
        np.testing.assert_allclose(jac[:3, j], (p[0] - p[1]) / (2 * h), rtol=0, atol=1e-7)


def _check(robot, q, position, rotation=None, tol=1e-6, rot_tol=1e-6):
    q = np.asarray(q)
    assert np.all(q >= robot.lower - 1e-12) and np.all(q <= robot.upper + 1e-12)
    pose = beekin.fk(robot, q)
    assert np.linalg.norm(pose[:3, 3] - position) <= tol
    if rotation is not None:
        assert np.linalg.norm(Rotation.from_matrix(pose[:3, :3] @ rotation.T).as_rotvec()) <= rot_tol


@pytest.mark.parametrize("solver", ["hybrid", "mabc", "abc", "pso", "hs", "ga"])
def test_every_solver_round_trips_on_a_mimic_chain(arm, solver):
    q_true = random_configurations(arm, 1, seed=6)[0]
    target = beekin.fk(arm, q_true)[:3, 3]
    tol = 1e-6 if solver == "hybrid" else 1e-3
    result = beekin.solve(arm, target, solver=solver, seed=1, tol=tol)
    assert result.success, (solver, result.position_error)
    _check(arm, result.q, target, tol=tol)
    assert result.position_error == pytest.approx(np.linalg.norm(beekin.fk(arm, result.q)[:3, 3] - target), abs=1e-12)


def test_full_pose_solve_all_batch_and_path_on_a_mimic_chain(arm):
    qs = random_configurations(arm, 4, seed=7)
    poses = beekin.fk_batch(arm, qs)
    one = beekin.solve(arm, pose=poses[0], seed=2, x0=qs[0] + 0.05)
    assert one.success
    _check(arm, one.q, poses[0][:3, 3], poses[0][:3, :3])
    sols = beekin.solve_all(arm, pose=poses[1], seed=3, attempts=20)
    assert len(sols) >= 1
    for s in sols:
        _check(arm, s.q, poses[1][:3, 3], poses[1][:3, :3])
    batch = beekin.solve_batch(arm, poses=poses, seed=4)
    assert batch.success.all()
    for k in range(len(poses)):
        _check(arm, batch.q[k], poses[k][:3, 3], poses[k][:3, :3])
    # a short path: a straight line of positions from the first configuration's tool point
    start = poses[0][:3, 3]
    line = start + np.linspace(0, 1, 5)[:, None] * np.array([0.0, 0.0, 0.01])
    path = beekin.solve_path(arm, line, q0=qs[0], seed=5)
    assert path.success.all()
    for k in range(len(line)):
        _check(arm, path.q[k], line[k])


def test_analytic_solver_and_collision_checks_refuse_a_mimic_chain(arm):
    with pytest.raises(InvalidInputError, match=r"mimic joints: collision checking .* not supported"):
        beekin.solve(arm, [0.3, 0.0, 0.3], self_collision=True)
    with pytest.raises(beekin.exceptions.BeekinError, match=r"analytic|closed"):
        beekin.solve(arm, pose=beekin.fk(arm, np.zeros(5)), solver="analytic")


def test_leader_outside_the_chain_names_both_joints_and_the_line():
    # panda_finger_joint2 (right finger) mimics panda_finger_joint1, on the left finger's branch
    path = example_robots_dir() / "panda_description/urdf/panda.urdf"
    with pytest.raises(RobotModelError, match=r"panda.urdf: line \d+: joint 'panda_finger_joint2' mimics joint "
                                              r"'panda_finger_joint1', which is not a moving joint of the chain"):
        beekin.load_robot(f"{path}:panda_link0:panda_rightfinger")
    # the arm's own finger mimics j6, which is not in the chain base -> finger
    with pytest.raises(RobotModelError, match=r"mimic_arm.urdf: line \d+: joint 'finger_joint' mimics joint 'j6'"):
        beekin.load_robot(f"{ARM}:base:finger")


@pytest.mark.parametrize("mimic, match", [
    ('<mimic joint="j1" multiplier="x"/>', r"bad.urdf: line \d+: joint 'j2': <mimic multiplier='x'>: not 1 numbers"),
    ("<mimic/>", r"bad.urdf: line \d+: joint 'j2' <mimic> needs attribute 'joint'"),
    ('<mimic joint="j2"/>', r"joint 'j2' mimics itself"),
    ('<mimic joint="j1" multiplier="0" offset="5"/>', r"joint 'j2' mimics with multiplier 0 at offset 5, outside its limits"),
    ('<mimic joint="j1" offset="3"/>', r"the limits of joint 'j2' \[-1, 1\] leave no range to its leader 'j1'"),
])
def test_bad_mimic_elements(tmp_path, mimic, match):
    text = ('<robot name="t"><link name="a"/><link name="b"/><link name="c"/>\n'
            '<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><limit lower="-1" upper="1"/></joint>\n'
            f'<joint name="j2" type="revolute"><parent link="b"/><child link="c"/><limit lower="-1" upper="1"/>{mimic}'
            '</joint>\n</robot>')
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(RobotModelError, match=match):
        beekin.load_robot(str(path))


MJCF = """<mujoco model="coupled">
  <compiler angle="radian"/>
  <worldbody>
    <body name="b1" pos="0 0 0.1">
      <joint name="j1" type="hinge" axis="0 0 1" range="-2 2" ref="0.1"/><geom size="0.05"/>
      <body name="b2" pos="0.2 0 0">
        <joint name="j2" type="hinge" axis="0 1 0" range="-1.5 1.5"/><geom size="0.05"/>
        <body name="b3" pos="0.2 0 0">
          <joint name="j3" type="hinge" axis="0 1 0" range="-1 1" ref="0.2"/><geom size="0.05"/>
          <body name="b4" pos="0.1 0 0">
            <joint name="j4" type="slide" axis="1 0 0" range="0 0.1"/><geom size="0.02"/>
            <site name="tool" pos="0.05 0 0"/>
          </body>
        </body>
      </body>
    </body>
    <body name="free_thing" pos="1 0 0"><freejoint name="loose"/><geom size="0.05"/></body>
  </worldbody>
  <equality>EQUALITY</equality>
</mujoco>
"""


def test_mjcf_joint_equality_is_a_mimic_joint(tmp_path):
    mujoco = pytest.importorskip("mujoco")
    path = tmp_path / "coupled.xml"
    path.write_text(MJCF.replace("EQUALITY", '<joint name="couple" joint1="j3" joint2="j2" polycoef="0.1 -0.5 0 0 0"/>'))
    robot = beekin.load_robot(f"{path}:world:tool")
    assert robot.joint_names == ("j1", "j2", "j4") and len(robot.joint_types) == 4
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    for q in random_configurations(robot, 10, seed=8):
        chain = robot.chain_q(q)
        for name, value in zip(robot.coupling.names, chain):
            data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
        mujoco.mj_forward(model, data)
        # MuJoCo's own residual of the equality at the chain's values is zero ...
        rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert rows.sum() == 1 and abs(data.efc_pos[rows][0]) < 1e-12
        # ... and the tool pose is MuJoCo's
        s = model.site("tool").id
        expected = np.eye(4)
        expected[:3, :3] = data.site_xmat[s].reshape(3, 3)
        expected[:3, 3] = data.site_xpos[s]
        np.testing.assert_allclose(beekin.fk(robot, q), expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("equality, match", [
    ('<joint joint1="j3" joint2="j2" polycoef="0 1 0.5 0 0"/>', r"coupled.xml: joint 'j3' in the chain is coupled by the "
                                                                r"joint equality .* only linear couplings"),
    ('<joint name="hold" joint1="j3"/>', r"coupled.xml: joint 'j3' in the chain is held fixed by the joint equality 'hold'"),
])
def test_mjcf_couplings_that_are_no_mimic_joint(tmp_path, equality, match):
    pytest.importorskip("mujoco")
    path = tmp_path / "coupled.xml"
    path.write_text(MJCF.replace("EQUALITY", equality))
    with pytest.raises(RobotModelError, match=match):
        beekin.load_robot(f"{path}:world:tool")


def test_mjcf_free_joint_in_the_chain_is_refused(tmp_path):
    pytest.importorskip("mujoco")
    path = tmp_path / "coupled.xml"
    path.write_text(MJCF.replace("EQUALITY", ""))
    with pytest.raises(RobotModelError, match=r"coupled.xml: the chain passes through the free joint 'loose' of body "
                                              r"'free_thing'"):
        beekin.load_robot(f"{path}:world:free_thing")
