"""Robot files the community publishes (example-robot-data's URDFs), loaded as they are, against Pinocchio.

Each chain lies in a file with joints beekin must ignore: gripper fingers with mimic joints (Panda,
Baxter, PR2, TIAGo Pro), a second arm, a head, wheels, and for TIAGo a floating or planar joint
added above its base (a mobile manipulator as a simulator sees it).
"""


import numpy as np
import pytest

import beekin
from beekin.exceptions import RobotModelError

from conftest import example_robots_dir, pinocchio_frame_pose, random_configurations

pin = pytest.importorskip("pinocchio")


ROBOTS = {  # id: (file below robots/, base link, tip link, expected dof)
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_link8", 7),
    "panda_hand": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand", 7),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0", 6),
    "baxter_left": ("baxter_description/urdf/baxter.urdf", "base", "left_gripper", 7),
    "baxter_right": ("baxter_description/urdf/baxter.urdf", "torso", "right_hand_link", 7),
    "pr2_right": ("pr2_description/urdf/pr2.urdf", "base_link", "r_gripper_tool_frame", 8),
    "tiago": ("tiago_description/robots/tiago.urdf", "base_footprint", "arm_tool_link", 8),
    "tiago_pro_left": ("tiago_pro_description/robots/tiago_pro.urdf", "base_footprint", "arm_left_tool_link", 8),
}


def _check_against_pinocchio(robot, path, base, tip, count=30, seed=0):
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    worst = 0.0
    for q in random_configurations(robot, count, seed=seed):
        expected = pinocchio_frame_pose(pin, model, data, robot, q, tip, base)
        got = beekin.fk(robot, q)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
        worst = max(worst, float(np.max(np.abs(got - expected))))
    return worst


@pytest.mark.parametrize("which", sorted(ROBOTS))
def test_real_urdf_chain_matches_pinocchio(which):
    rel, base, tip, dof = ROBOTS[which]
    path = example_robots_dir() / rel
    robot = beekin.load_robot(f"{path}:{base}:{tip}")
    assert robot.dof == dof
    model = pin.buildModelFromUrdf(str(path))
    for k, name in enumerate(robot.joint_names):  # the limits are the file's, as Pinocchio reads them
        iq = model.idx_qs[model.getJointId(name)]
        if not robot.continuous[k]:
            assert (robot.lower[k], robot.upper[k]) == pytest.approx(
                (model.lowerPositionLimit[iq], model.upperPositionLimit[iq]), abs=1e-12)
    _check_against_pinocchio(robot, path, base, tip)


def test_panda_default_chain_names_the_finger_branch():
    path = example_robots_dir() / "panda_description/urdf/panda.urdf"
    with pytest.raises(RobotModelError, match=r"panda.urdf: the tree branches at link 'panda_hand' into 2 moving "
                                              r"parts \(panda_leftfinger, panda_rightfinger\)"):
        beekin.load_robot(str(path))
    assert beekin.load_robot(f"{path}:panda_hand").dof == 7  # root to the hand, named as TIP only


def test_mimic_finger_whose_leader_is_on_the_other_finger_is_refused():
    path = example_robots_dir() / "panda_description/urdf/panda.urdf"
    with pytest.raises(RobotModelError, match=r"panda.urdf: line \d+: joint 'panda_finger_joint2' mimics joint "
                                              r"'panda_finger_joint1', which is not a moving joint of the chain"):
        beekin.load_robot(f"{path}:panda_link0:panda_rightfinger")


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_mobile_manipulator_with_a_moving_base_above_the_chain(tmp_path, kind):
    original = example_robots_dir() / ROBOTS["tiago"][0]
    text = original.read_text()
    head_end = text.index(">", text.index("<robot")) + 1
    extra = (f'<link name="world"/><joint name="mobile_base" type="{kind}">'
             '<parent link="world"/><child link="base_footprint"/></joint>')
    path = tmp_path / f"tiago_{kind}.urdf"  # its package:// meshes resolve nowhere: never needed
    path.write_text(text[:head_end] + extra + text[head_end:])
    robot = beekin.load_robot(f"{path}:base_footprint:arm_tool_link")
    assert robot.dof == 8 and robot.joint_names[0] == "torso_lift_joint"
    _check_against_pinocchio(robot, original, "base_footprint", "arm_tool_link", count=15, seed=2)
    with pytest.raises(RobotModelError, match=rf"tiago_{kind}.urdf: line \d+: the chain passes through the {kind} "
                                              rf"joint 'mobile_base'; .*at or below 'base_footprint'"):
        beekin.load_robot(f"{path}:world:arm_tool_link")


@pytest.mark.parametrize("which", ["panda", "ur5", "baxter_left", "tiago"])
def test_solve_round_trips_on_real_arms(which):
    rel, base, tip, _ = ROBOTS[which]
    robot = beekin.load_robot(f"{example_robots_dir() / rel}:{base}:{tip}")
    for k, q in enumerate(random_configurations(robot, 2, seed=11)):
        target = beekin.fk(robot, q)[:3, 3]
        result = beekin.solve(robot, target, seed=k)
        assert result.success, result.message
        reached = beekin.fk(robot, result.q)[:3, 3]
        assert np.linalg.norm(reached - target) <= 1e-6
        assert np.all(result.q >= robot.lower) and np.all(result.q <= robot.upper)
