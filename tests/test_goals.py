"""Goals (beekin.goals) and robots of several tips (RobotTree): every goal kind solved and checked by
an independent forward kinematics (beekin.kinematics.fk_reference, numpy), a tree's FK against its
single chains', frozen joints, batches, paths, the Axis goal's families, and the one-line errors."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import beekin
from beekin.exceptions import BeekinError, InvalidInputError
from beekin.goals import Axis, Bounds, Direction, Joint, LookAt, Orientation, Pose, Position
from beekin.kinematics import fk_reference, tips_fk

TOL = 1e-9

TWO_ARMS = """<robot name="two_arms">
  <link name="base"/><link name="torso"/>
  <link name="l1"/><link name="l2"/><link name="l3"/><link name="left_hand"/>
  <link name="r1"/><link name="r2"/><link name="r3"/><link name="right_hand"/>
  <link name="head"/><link name="camera"/>
  <joint name="torso_joint" type="revolute"><parent link="base"/><child link="torso"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5"/></joint>
  {left}
  {right}
  <joint name="neck" type="revolute"><parent link="torso"/><child link="head"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-1" upper="1"/></joint>
  <joint name="camera_mount" type="fixed"><parent link="head"/><child link="camera"/>
    <origin xyz="0.1 0 0.05"/></joint>
</robot>"""


TWO_ARMS_MJCF = """<mujoco model="two_arm_mj">
  <compiler angle="radian"/>
  <worldbody>
    <body name="torso" pos="0 0 0.5"><geom size="0.05"/>
      <joint name="torso_joint" type="hinge" axis="0 0 1" range="-1.5 1.5" limited="true"/>
      <body name="l1" pos="0 0.2 0.3"><geom size="0.02"/>
        <joint name="l_shoulder" type="hinge" axis="0 1 0" range="-2 2" limited="true"/>
        <body name="l2" pos="0 0 -0.3"><geom size="0.02"/>
          <joint name="l_elbow" type="hinge" axis="1 0 0" range="-2 2" limited="true"/>
          <body name="left_hand" pos="0 0 -0.25"><joint name="l_wrist" type="hinge" axis="0 0 1" range="-3 3" limited="true"/><geom size="0.02"/></body>
        </body>
      </body>
      <body name="r1" pos="0 -0.2 0.3"><geom size="0.02"/>
        <joint name="r_shoulder" type="hinge" axis="0 1 0" range="-2 2" limited="true"/>
        <body name="r2" pos="0 0 -0.3"><geom size="0.02"/>
          <joint name="r_elbow" type="hinge" axis="1 0 0" range="-2 2" limited="true"/>
          <body name="right_hand" pos="0 0 -0.25"><joint name="r_wrist" type="hinge" axis="0 0 1" range="-3 3" limited="true"/><geom size="0.02"/></body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


TWO_ARMS_SDF = """<?xml version="1.0"?>
<sdf version="1.9">
  <model name="two_arms_sdf">
    <link name="base"/>
    <link name="torso"><pose relative_to="torso_joint"/></link>
    <joint name="torso_joint" type="revolute"><parent>base</parent><child>torso</child>
      <pose relative_to="base">0 0 0.5 0 0 0</pose><axis><xyz>0 0 1</xyz><limit><lower>-1.5</lower><upper>1.5</upper></limit></axis></joint>
    <link name="left_hand"><pose relative_to="l_joint"/></link>
    <joint name="l_joint" type="revolute"><parent>torso</parent><child>left_hand</child>
      <pose relative_to="torso">0 0.2 0.3 0 0 0</pose><axis><xyz>0 1 0</xyz><limit><lower>-2</lower><upper>2</upper></limit></axis></joint>
    <link name="right_hand"><pose relative_to="r_joint"/></link>
    <joint name="r_joint" type="revolute"><parent>torso</parent><child>right_hand</child>
      <pose relative_to="torso">0 -0.2 0.3 0 0 0</pose><axis><xyz>1 0 0</xyz><limit><lower>-2</lower><upper>2</upper></limit></axis></joint>
  </model>
</sdf>
"""


def _arm(side: str, y: float) -> str:
    s = side[0]
    return f"""
  <joint name="{s}_shoulder" type="revolute"><parent link="torso"/><child link="{s}1"/>
    <origin xyz="0 {y} 0.3" rpy="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5"/></joint>
  <joint name="{s}_upper" type="revolute"><parent link="{s}1"/><child link="{s}2"/>
    <origin xyz="0 0 -0.1"/><axis xyz="1 0 0"/><limit lower="-2.5" upper="2.5"/></joint>
  <joint name="{s}_elbow" type="revolute"><parent link="{s}2"/><child link="{s}3"/>
    <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5"/></joint>
  <joint name="{s}_wrist" type="revolute"><parent link="{s}3"/><child link="{side}_hand"/>
    <origin xyz="0 0 -0.25"/><axis xyz="0 0 1"/><limit lower="-3" upper="3"/></joint>"""


@pytest.fixture(scope="module")
def two_arms(tmp_path_factory):
    path = tmp_path_factory.mktemp("tree") / "two_arms.urdf"
    path.write_text(TWO_ARMS.format(left=_arm("left", 0.2), right=_arm("right", -0.2)))
    return str(path)


@pytest.fixture(scope="module")
def tree(two_arms):
    return beekin.load_robot(two_arms, base="base", tips=["left_hand", "right_hand", "camera"])


@pytest.fixture(scope="module")
def ur5():
    return beekin.load_robot("ur5")


def _random_q(model, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.8 * model.lower, 0.8 * model.upper)


def _pose(robot, q):
    return fk_reference(robot, q)


# ------------------------------------------------------------------ the tree model
def test_a_tree_shares_its_torso_and_its_fk_equals_each_single_chain(two_arms, tree):
    assert tree.joint_names[:1] == ("torso_joint",)
    assert tree.joint_names.count("torso_joint") == 1 and tree.dof == 10  # torso, 4 + 4 arm joints, neck
    q = _random_q(tree, 1)
    every = tips_fk(tree, q)
    for tip in tree.tips:
        chain = beekin.load_robot(two_arms, base_link="base", tip_link=tip)
        q_chain = q[[tree.joint_names.index(name) for name in chain.joint_names]]
        np.testing.assert_allclose(beekin.fk(tree, q, link=tip), fk_reference(chain, q_chain), atol=1e-12)
        np.testing.assert_allclose(every[tip], fk_reference(chain, q_chain), atol=1e-12)


def test_fk_of_any_link_of_a_chain_from_a_file(two_arms):
    arm = beekin.load_robot(two_arms, base_link="base", tip_link="left_hand")
    q = _random_q(arm, 2)
    elbow = beekin.load_robot(two_arms, base_link="base", tip_link="l3")
    np.testing.assert_allclose(beekin.fk(arm, q, link="l3"), fk_reference(elbow, q[:elbow.dof]), atol=1e-12)


def test_an_mjcf_tree_from_its_bodies_solves_both_hands(tmp_path):
    path = tmp_path / "two_arms.xml"
    path.write_text(TWO_ARMS_MJCF)
    tree = beekin.load_robot(str(path), tips=["left_hand", "right_hand"])
    assert tree.joint_names.count("torso_joint") == 1 and tree.dof == 7
    q = _random_q(tree, 3)
    hands = [beekin.fk(tree, q, link=tip)[:3, 3] for tip in tree.tips]
    chain = beekin.load_robot(str(path), tip_link="right_hand")
    np.testing.assert_allclose(
        beekin.fk(tree, q, link="right_hand"),
        fk_reference(chain, q[[tree.joint_names.index(n) for n in chain.joint_names]]), atol=1e-12)
    result = beekin.IK(tree, goals=[Position(tip, p) for tip, p in zip(tree.tips, hands)], tol=TOL).solve(seed=0)
    assert result.success
    for tip, p in zip(tree.tips, hands):
        assert np.linalg.norm(beekin.fk(tree, result.q, link=tip)[:3, 3] - p) < 1e-8


def test_an_sdf_tree_shares_its_torso(tmp_path):
    path = tmp_path / "two_arms.sdf"
    path.write_text(TWO_ARMS_SDF)
    tree = beekin.load_robot(str(path), base="base", tips=["left_hand", "right_hand"])
    assert tree.joint_names == ("torso_joint", "l_joint", "r_joint")
    q = np.array([0.3, 0.2, -0.1])
    for tip, joints in (("left_hand", [0, 1]), ("right_hand", [0, 2])):
        chain = beekin.load_robot(str(path), base_link="base", tip_link=tip)
        np.testing.assert_allclose(beekin.fk(tree, q, link=tip), fk_reference(chain, q[joints]), atol=1e-12)


# ------------------------------------------------------------------ each goal kind, single chain
def _solve(robot, goals, **options):
    ik = beekin.IK(robot, goals=goals, tol=TOL, rot_tol=TOL, **options)
    result = ik.solve(seed=0)
    assert result.success, result.message
    assert len(result.goals) == len(goals) and all(g.success for g in result.goals)
    assert np.all(result.q >= robot.lower) and np.all(result.q <= robot.upper)
    return result


def _angle(a, b):
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b))


def test_pose_position_orientation_goals_meet_their_targets_by_fk(ur5):
    T = _pose(ur5, _random_q(ur5, 3))
    T_found = _pose(ur5, _solve(ur5, [Pose(None, T)]).q)
    assert np.linalg.norm(T_found[:3, 3] - T[:3, 3]) < 1e-8
    assert Rotation.from_matrix(T_found[:3, :3].T @ T[:3, :3]).magnitude() < 1e-8
    p_found = _pose(ur5, _solve(ur5, [Position(None, T[:3, 3])]).q)[:3, 3]
    assert np.linalg.norm(p_found - T[:3, 3]) < 1e-8
    R_found = _pose(ur5, _solve(ur5, [Orientation(None, T[:3, :3])]).q)[:3, :3]
    assert Rotation.from_matrix(R_found.T @ T[:3, :3]).magnitude() < 1e-8


def test_an_axis_goal_pins_the_point_and_the_axis_and_leaves_the_spin_free(ur5):
    T = _pose(ur5, _random_q(ur5, 4))
    direction = T[:3, 1]
    result = _solve(ur5, [Axis(None, T[:3, 3], direction, axis="y")])
    T_found = _pose(ur5, result.q)
    assert np.linalg.norm(T_found[:3, 3] - T[:3, 3]) < 1e-8
    assert _angle(T_found[:3, 1], direction) < 1e-8
    d = _solve(ur5, [Direction(None, -direction, axis="-y")])
    assert _angle(_pose(ur5, d.q)[:3, 1], direction) < 1e-8


def test_a_solved_look_at_points_its_axis_at_the_point(ur5):
    T = _pose(ur5, _random_q(ur5, 5))
    point = T[:3, 3] + 0.7 * T[:3, 0] + np.array([0.05, -0.02, 0.03])
    result = _solve(ur5, [LookAt(None, point, axis="x")])
    T_found = _pose(ur5, result.q)
    assert _angle(T_found[:3, 0], point - T_found[:3, 3]) < 1e-8
    assert result.goals[0].position_error is None


def test_a_bounds_answer_lies_inside_its_bounds(ur5):
    T = _pose(ur5, _random_q(ur5, 6))
    goal = T.copy()
    goal[:3, 3] += [0.01, -0.01, 0.0]  # off the reachable pose by more than the bounds in x, y
    lower = np.array([-0.002, -0.002, -0.002, -0.035, -0.035, -np.inf])
    upper = -lower
    result = _solve(ur5, [Bounds(None, goal, lower, upper)])
    T_found = _pose(ur5, result.q)
    e_p = goal[:3, :3].T @ (T_found[:3, 3] - goal[:3, 3])
    e_r = Rotation.from_matrix(goal[:3, :3].T @ T_found[:3, :3]).as_rotvec()
    e = np.concatenate([e_p, e_r])
    assert np.all(e >= lower - 1e-9) and np.all(e <= upper + 1e-9), e


def test_a_joint_goal_beside_a_position_goal_and_a_frozen_joint_that_never_moves(ur5):
    T = _pose(ur5, _random_q(ur5, 7))
    q_true = _random_q(ur5, 7)
    result = _solve(ur5, [Position(None, T[:3, 3]), Joint(ur5.joint_names[5], q_true[5])],
                    frozen={ur5.joint_names[0]: q_true[0]})
    assert result.q[0] == q_true[0]
    assert abs(result.q[5] - q_true[5]) < 1e-8
    assert np.linalg.norm(_pose(ur5, result.q)[:3, 3] - T[:3, 3]) < 1e-8


def test_conflicting_goals_meet_where_their_weights_say_and_are_not_called_a_success(ur5):
    T = _pose(ur5, _random_q(ur5, 10))
    a = T[:3, 3]
    b = a + np.array([0.06, -0.03, 0.04])
    ik = beekin.IK(ur5, goals=[Position(None, a, name="a"), Position(None, b, weight=3.0, name="b")], cycles=5)
    result = ik.solve(seed=0)
    assert not result.success and "a" in result.message and not any(g.success for g in result.goals)
    reached = _pose(ur5, result.q)[:3, 3]  # the weighted least squares: (1 a + 3 b) / 4
    assert np.linalg.norm(reached - (a + 3 * b) / 4) < 1e-6
    np.testing.assert_allclose([g.position_error for g in result.goals],
                               [np.linalg.norm(reached - a), np.linalg.norm(reached - b)], rtol=1e-9)


def test_a_time_limit_ends_an_unreachable_goal_set_with_its_status(ur5):
    far = Position(None, (5.0, 0.0, 0.0))  # beyond the arm's reach
    result = beekin.IK(ur5, goals=[far], cycles=10 ** 6, time_limit=0.005).solve(seed=0)
    assert not result.success and result.status.label == "time_limit"


# ------------------------------------------------------------------ the tree: two hands and a gaze
def test_two_hands_and_a_gaze_on_one_torso(tree, two_arms):
    q = _random_q(tree, 8)
    left, right, camera = (beekin.fk(tree, q, link=tip) for tip in tree.tips)
    point = camera[:3, 3] + 1.2 * camera[:3, 0]
    goals = [Pose("left_hand", left), Pose("right_hand", right), LookAt("camera", point, axis="x")]
    ik = beekin.IK(tree, goals=goals, tol=TOL, rot_tol=TOL)
    q2 = _random_q(tree, 9)  # another reachable set of targets, given by list and by name
    left2, right2, camera2 = (beekin.fk(tree, q2, link=tip) for tip in tree.tips)
    point2 = camera2[:3, 3] + 0.8 * camera2[:3, 0]
    by_name = {"Pose left_hand": left2, "Pose right_hand": right2, "LookAt camera": point2}
    for targets in (None, [left2, right2, point2], by_name):
        result = ik.solve(targets=targets, seed=1)
        assert result.success, result.message
        if targets is not None:
            left, right, point = left2, right2, point2
        for link, want in (("left_hand", left), ("right_hand", right)):
            chain = beekin.load_robot(two_arms, base_link="base", tip_link=link)
            found = fk_reference(chain, result.q[[tree.joint_names.index(n) for n in chain.joint_names]])
            assert np.linalg.norm(found[:3, 3] - want[:3, 3]) < 1e-8
        cam = beekin.fk(tree, result.q, link="camera")
        assert _angle(cam[:3, 0], point - cam[:3, 3]) < 1e-8


def test_pr2_two_grippers_and_a_gaze_over_a_prismatic_torso():
    """A real robot file: example-robot-data's PR2, whose torso (shared by both arms and the head)
    is prismatic and whose forearm and wrist rolls are continuous."""
    from conftest import example_robots_dir

    tips = ["l_gripper_tool_frame", "r_gripper_tool_frame", "head_tilt_link"]
    pr2 = beekin.load_robot(str(example_robots_dir() / "pr2_description/urdf/pr2.urdf"), base="base_link", tips=tips)
    assert pr2.joint_types[pr2.joint_names.index("torso_lift_joint")] == 1 and pr2.continuous.any()
    rng = np.random.default_rng(4)
    ik = None
    for i in range(3):
        q = rng.uniform(pr2.lower, pr2.upper)
        left, right, head = (beekin.fk(pr2, q, link=tip) for tip in tips)
        point = head[:3, 3] + head[:3, 0]
        if ik is None:
            ik = beekin.IK(pr2, goals=[Pose(tips[0], left), Pose(tips[1], right), LookAt(tips[2], point, axis="x")],
                           tol=TOL, rot_tol=TOL)
        result = ik.solve(targets=[left, right, point], seed=i)
        assert result.success, result.message
        found = [fk_reference(chain, result.q[joints]) for chain, joints in zip(pr2.chains, pr2.chain_joints)]
        for T, want in zip(found, (left, right)):  # the numpy FK of each single chain
            assert np.linalg.norm(T[:3, 3] - want[:3, 3]) < 1e-8
            assert Rotation.from_matrix(T[:3, :3].T @ want[:3, :3]).magnitude() < 1e-8
        head = found[2]
        assert _angle(head[:3, 0], point - head[:3, 3]) < 1e-8


def test_a_batch_and_a_path_of_goals_each_row_checked_by_fk(ur5):
    qs = [_random_q(ur5, 20 + i) for i in range(4)]
    poses = np.array([_pose(ur5, q) for q in qs])
    ik = beekin.IK(ur5, goals=[Axis(None, poses[0, :3, 3], poses[0, :3, 2])], tol=TOL, rot_tol=TOL)
    targets = [[(T[:3, 3], T[:3, 2]) for T in poses]]
    batch = ik.solve_batch(targets=targets, seed=0)
    assert batch.success.all() and batch.goal_errors.shape == (4, 1, 2)
    path = ik.solve_path(targets=targets, q0=qs[0], seed=0)
    assert path.success.all()
    for rows in (batch.q, path.q):
        for T, q in zip(poses, rows):
            found = _pose(ur5, q)
            assert np.linalg.norm(found[:3, 3] - T[:3, 3]) < 1e-8 and _angle(found[:3, 2], T[:3, 2]) < 1e-8
    np.testing.assert_array_equal(ik.solve(targets=[targets[0][0]], seed=0).q, batch.q[0])


def test_solve_all_of_an_axis_goal_gives_its_families(ur5):
    q = _random_q(ur5, 30)
    T = _pose(ur5, q)
    ik = beekin.IK(ur5, goals=[Axis(None, T[:3, 3], T[:3, 0], axis="x")], tol=TOL, rot_tol=TOL)
    every = ik.solve_all(samples=48)
    assert every.sweep is not None and len(every) >= 48 * 4
    for entry in every[::7]:
        found = _pose(ur5, entry.q)
        assert np.linalg.norm(found[:3, 3] - T[:3, 3]) < 1e-8 and _angle(found[:3, 0], T[:3, 0]) < 1e-8
    # the configuration the target came from lies on one of the families (to the sampling's spacing)
    apart = (every.q - q + np.pi) % (2 * np.pi) - np.pi  # the UR5's joints span two turns: up to a turn
    assert np.abs(apart).max(axis=1).min() < 0.4
    assert len(every.sweep.branches) == len(set(every.branch)) >= 2


# ------------------------------------------------------------------ bad input: one line each
@pytest.mark.parametrize("build, words", [
    (lambda: beekin.IK("ur5", goals=[LookAt("no_such_link", (1, 0, 0))]), "link"),
    (lambda: Axis(None, (0.3, 0, 0.3), (0, 0, 0)), "zero vector"),
    (lambda: Bounds(None, np.eye(4), [0, 0, 0, 0, 0, 1], [0, 0, 0, 0, 0, -1]), "lower bound"),
    (lambda: beekin.IK("ur5", goals=[Joint("wrist_9", 0.0)]), "unknown joint"),
    (lambda: beekin.IK("ur5", goals=[Position(None, (0.3, 0, 0.3))], frozen={"nope": 0.0}), "unknown frozen joint"),
    (lambda: beekin.IK("ur5", goals=[]), "empty"),
])
def test_bad_goals_get_one_line_errors(build, words):
    with pytest.raises(BeekinError) as info:
        build()
    assert words in str(info.value) and "\n" not in str(info.value)


def test_an_unknown_link_of_a_tree_names_the_nearest(tree):
    with pytest.raises(BeekinError, match="left_hand") as info:
        beekin.IK(tree, goals=[Position("left_hnd", (0.3, 0.2, 0.5))])
    assert "\n" not in str(info.value)
    with pytest.raises(InvalidInputError, match="targets"):
        beekin.IK(tree, goals=[Position("left_hand", (0.3, 0.2, 0.5))]).solve(targets=[1, 2])
