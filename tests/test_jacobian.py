import numpy as np
import pytest

import beekin
from beekin.kinematics.jacobian import jacobian
from beekin.robot.transforms import rot_x, trans

from conftest import random_configurations


def _rotvec(R):
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if angle < 1e-12:
        return 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return angle / (2 * np.sin(angle)) * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def _finite_difference(robot, q, point, h=1e-6):
    jac = np.empty((6, robot.dof))
    for i in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[i] = h
        tp, tm = beekin.fk(robot, q + dq), beekin.fk(robot, q - dq)
        jac[:3, i] = (tp[:3, :3] @ point + tp[:3, 3] - tm[:3, :3] @ point - tm[:3, 3]) / (2 * h)
        jac[3:, i] = _rotvec(tp[:3, :3] @ tm[:3, :3].T) / (2 * h)
    return jac


def test_jacobian_matches_finite_differences_on_the_puma(puma):
    for q in random_configurations(puma, 5, seed=4):
        for point in (np.zeros(3), np.array([0.05, -0.02, 0.1])):
            np.testing.assert_allclose(jacobian(puma, q, point), _finite_difference(puma, q, point), atol=1e-8)


def test_jacobian_with_prismatic_joints_base_and_tool():
    robot = beekin.from_dh([(0, 0, 0.3, 0), (-np.pi / 2, 0.1, 0.0, 0), (np.pi / 2, 0.0, 0.2, 0.4)],
                           convention="standard", joint_types=["r", "p", "r"],
                           limits=[(-3, 3), (0, 1), (-3, 3)], base=trans(x=0.2) @ rot_x(0.3), tool=trans(z=0.1))
    for q in random_configurations(robot, 4, seed=1):
        jac = jacobian(robot, q)
        np.testing.assert_allclose(jac, _finite_difference(robot, q, np.zeros(3)), atol=1e-8)
        np.testing.assert_allclose(jac[3:, 1], 0.0)  # a prismatic joint does not rotate the tool


def test_jacobian_of_a_planar_two_link_arm_by_hand():
    robot = beekin.from_dh([(0, 0, 0, 0), (0, 1.0, 0, 0)], convention="modified", tool=trans(x=0.5))
    q = np.array([0.3, 0.4])
    l1, l2 = 1.0, 0.5
    expected = np.zeros((6, 2))
    expected[0] = [-l1 * np.sin(0.3) - l2 * np.sin(0.7), -l2 * np.sin(0.7)]
    expected[1] = [l1 * np.cos(0.3) + l2 * np.cos(0.7), l2 * np.cos(0.7)]
    expected[5] = [1.0, 1.0]
    np.testing.assert_allclose(jacobian(robot, q), expected, atol=1e-15)


def test_jacobian_batch_is_each_rows_jacobian_plain_and_mimic_chains(puma):
    from pathlib import Path

    from beekin.kinematics.jacobian import jacobian_batch

    mimic = beekin.load_robot(f"{Path(__file__).parent / 'data' / 'mimic_arm.urdf'}:base:tip")
    for robot in (puma, mimic):
        qs = random_configurations(robot, 20, seed=3)
        point = [0.01, -0.02, 0.03]
        stacked = jacobian_batch(robot, qs, point)
        assert stacked.shape == (20, 6, robot.dof)
        assert all(np.array_equal(stacked[i], jacobian(robot, q, point)) for i, q in enumerate(qs))
    with pytest.raises(beekin.InvalidInputError, match=r"qs must be \(m, 6\)"):
        jacobian_batch(puma, np.zeros((2, 5)))
