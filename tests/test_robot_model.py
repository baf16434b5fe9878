import numpy as np
import pytest

import beekin
from beekin.kinematics import fk_reference
from beekin.robot.transforms import rot_x, rot_z, trans


def test_puma560_is_table_1_of_the_paper(puma):
    deg = np.pi / 180
    expected_rows = np.array([
        [0, 0, 0, 0], [-90 * deg, 0, 0, 0], [0, 0.4318, 0.1491, 0],
        [-90 * deg, -0.0203, 0.4331, 0], [90 * deg, 0, 0, 0], [-90 * deg, 0, 0, 0],
    ])
    np.testing.assert_array_equal(puma.dh, expected_rows)
    limits_deg = [[-160, 160], [-245, 45], [-45, 225], [-110, 170], [-100, 100], [-266, 266]]
    np.testing.assert_allclose(puma.limits, np.deg2rad(limits_deg), rtol=0, atol=1e-15)
    assert puma.convention == "modified" and "Cavdar" in puma.source
    assert "puma560" in beekin.robot_names()


def test_robot_is_frozen(puma):
    with pytest.raises(Exception):
        puma.name = "other"
    with pytest.raises(ValueError):
        puma.lower[0] = 0.0


def test_standard_dh_matches_the_textbook_product():
    # Standard D-H: A_i = RotZ(theta_i + q_i) TransZ(d_i) TransX(a_i) RotX(alpha_i)
    rows = [(0.3, 0.5, 0.1, 0.2), (-1.2, 0.25, -0.05, 0.0), (0.7, 0.0, 0.3, -0.4)]
    robot = beekin.from_dh(rows, convention="standard")
    q = np.array([0.4, -0.9, 1.3])
    expected = np.eye(4)
    for (alpha, a, d, theta), qi in zip(rows, q):
        expected = expected @ rot_z(theta + qi) @ trans(z=d) @ trans(x=a) @ rot_x(alpha)
    np.testing.assert_allclose(beekin.fk(robot, q), expected, atol=1e-14)


def test_modified_dh_with_prismatic_joint_base_and_tool():
    rows = [(0.0, 0.0, 0.2, 0.0), (-np.pi / 2, 0.1, 0.0, 0.3), (np.pi / 2, 0.05, 0.15, 0.0)]
    base, tool = trans(1.0, 2.0, 0.5) @ rot_z(0.3), trans(z=0.1) @ rot_x(0.2)
    robot = beekin.from_dh(rows, joint_types=["r", "p", "r"], limits=[[-3, 3], [0, 0.5], [-3, 3]],
                           base=base, tool=tool)
    q = np.array([0.5, 0.25, -1.0])
    # Craig: A_i = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i), q added to theta or d
    a1 = rot_x(0.0) @ trans(x=0.0) @ rot_z(0.0 + 0.5) @ trans(z=0.2)
    a2 = rot_x(-np.pi / 2) @ trans(x=0.1) @ rot_z(0.3) @ trans(z=0.0 + 0.25)
    a3 = rot_x(np.pi / 2) @ trans(x=0.05) @ rot_z(0.0 - 1.0) @ trans(z=0.15)
    np.testing.assert_allclose(beekin.fk(robot, q), base @ a1 @ a2 @ a3 @ tool, atol=1e-14)
    np.testing.assert_allclose(fk_reference(robot, q), base @ a1 @ a2 @ a3 @ tool, atol=1e-14)


@pytest.mark.parametrize("kwargs, match", [
    (dict(limits=[[1.0, -1.0], [-1, 1]]), "inverted"),
    (dict(limits=[[-1, 1]]), "limits must be"),
    (dict(convention="craig"), "unknown D-H convention"),
    (dict(joint_types=["r", "x"]), "not revolute or prismatic"),
    (dict(joint_types=["r", "p"]), "prismatic joints need explicit limits"),
])
def test_bad_dh_descriptions_raise(kwargs, match):
    with pytest.raises(beekin.RobotModelError, match=match):
        beekin.from_dh([(0, 0, 0, 0), (0.1, 0.2, 0.0, 0.0)], **kwargs)


def test_nan_dh_row_raises():
    with pytest.raises(beekin.RobotModelError, match="NaN"):
        beekin.from_dh([(0, np.nan, 0, 0)])


def test_unknown_robot_lists_the_valid_names():
    with pytest.raises(beekin.UnknownNameError, match="built-in robots: .*puma560"):
        beekin.load_robot("puma561")


@pytest.mark.parametrize("source", ["ur5", "mimic_arm.urdf:base:tip"])
def test_a_robot_pickles_and_deep_copies_with_its_named_poses_and_coupling(source):
    import copy
    import pickle
    from pathlib import Path

    if ".urdf" in source:
        robot = beekin.load_robot(str(Path(__file__).parent / "data" / source))
    else:
        robot = beekin.load_robot(source)
    q = np.linspace(-0.4, 0.5, robot.dof)
    for back in (pickle.loads(pickle.dumps(robot)), copy.deepcopy(robot)):
        assert type(back) is beekin.Robot and back is not robot
        assert back.name == robot.name and back.joint_names == robot.joint_names
        assert dict(back.named_poses).keys() == dict(robot.named_poses).keys()
        assert (back.coupling is None) == (robot.coupling is None)
        np.testing.assert_array_equal(beekin.fk(back, q), beekin.fk(robot, q))
        with pytest.raises(Exception):
            back.named_poses["new"] = q  # still read-only
