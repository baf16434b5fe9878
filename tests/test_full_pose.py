"""Full-pose IK for every zoo robot and a URDF robot: FK round trips, limits, success rule, bad targets."""

from importlib import resources

import numpy as np
import pytest

import beekin
from beekin.exceptions import InvalidInputError
from beekin.orientation import geodesic_angle, matrix_to_quat, matrix_to_rpy
from beekin.problem import IKProblem
from beekin.robot.limits import enforce_limits, within_limits, wrap_continuous
from beekin.robot.urdf import ChainJoint, from_chain, origin_transform

from conftest import random_configurations

URDF = str(resources.files("beekin") / "data" / "ur5.urdf")
ROBOTS = ["puma560", "puma560_corke", "stanford", "ur5", "panda", "iiwa14", URDF]
FORMS = ["matrix", "quaternion", "rpy"]


def _kind(rotation, form):
    """The keyword that names the form: rpy= for three angles, orientation= otherwise."""
    value = _orientation(rotation, form)
    if form == "quaternion":  # matrix_to_quat writes (w, x, y, z)
        return {"orientation": value, "quat_order": "wxyz"}
    return {"rpy": value} if form == "rpy" else {"orientation": value}


def _orientation(rotation, form):
    return {"matrix": rotation, "quaternion": matrix_to_quat(rotation), "rpy": matrix_to_rpy(rotation)}[form]


@pytest.mark.parametrize("name", ROBOTS)
def test_full_pose_round_trip(name):
    """The heuristic does not reach 1e-6 in full pose within a small budget; what must hold is that the
    reported errors are those FK of the answer gives, that the answer beats the start it was given,
    that q is within limits, and that `success` is exactly the two-tolerance rule."""
    robot = beekin.load_robot(name)
    truth = random_configurations(robot, 3, seed=11)
    starts = random_configurations(robot, 3, seed=12)
    for k, (q_true, x0) in enumerate(zip(truth, starts)):
        pose = beekin.fk(robot, q_true)
        form = FORMS[k % 3]
        result = beekin.solve(robot, pose[:3, 3], **_kind(pose[:3, :3], form), seed=k,
                              x0=x0, solver="mabc", mcn=60)
        reached = beekin.fk(robot, result.q)
        assert result.position_error == pytest.approx(np.linalg.norm(reached[:3, 3] - pose[:3, 3]), abs=1e-12)
        assert result.orientation_error == pytest.approx(geodesic_angle(pose[:3, :3], reached[:3, :3]), abs=1e-9)
        problem = IKProblem.create(robot, pose[:3, 3], orientation=pose[:3, :3])
        assert result.fun == pytest.approx(result.position_error + 0.1 * result.orientation_error, abs=1e-12)
        assert result.fun <= problem.cost(x0) + 1e-12  # the answer improves on the start
        assert within_limits(robot, result.q)
        assert result.success == (result.position_error <= 1e-6 and result.orientation_error <= 1e-6)
        assert result.to_dict()["orientation_error"] == result.orientation_error


def test_success_needs_both_tolerances():
    robot = beekin.load_robot("ur5")
    q = np.array([0.3, -1.0, 1.2, 0.4, -0.5, 2.0])
    pose = beekin.fk(robot, q)
    exact = beekin.solve(robot, pose[:3, 3], orientation=pose[:3, :3], x0=q, seed=0, solver="mabc", mcn=2)
    assert exact.success and exact.position_error < 1e-12 and exact.orientation_error < 1e-12
    # Same position, an orientation no configuration near q reaches: the position alone is not enough.
    flipped = pose[:3, :3] @ np.diag([1.0, -1.0, -1.0])
    result = beekin.solve(robot, pose[:3, 3], orientation=flipped, x0=q, seed=0, solver="mabc", mcn=2, tol=1.0, rot_tol=1e-6)
    assert result.position_error <= 1.0 and result.orientation_error > 1e-6
    assert not result.success and "orientation error" in result.message
    loose = beekin.solve(robot, pose[:3, 3], orientation=flipped, x0=q, seed=0, solver="mabc", mcn=2, tol=1.0, rot_tol=np.pi)
    assert loose.success


def test_weights_set_the_objective():
    robot = beekin.load_robot("panda")
    pose = beekin.fk(robot, robot.named_poses["qr"])
    a = beekin.solve(robot, pose[:3, 3], orientation=pose[:3, :3], seed=1, solver="mabc", mcn=5, orientation_weight=2.0)
    assert a.fun == pytest.approx(a.position_error + 2.0 * a.orientation_error, abs=1e-12)
    b = beekin.solve(robot, pose[:3, 3], orientation=pose[:3, :3], seed=1, solver="mabc", mcn=5, orientation_weight=2.0,
                     position_weight=4.0)
    assert b.fun == pytest.approx(b.position_error + 0.5 * b.orientation_error, abs=1e-12)
    with pytest.raises(InvalidInputError, match="position_weight must be > 0"):
        beekin.solve(robot, pose[:3, 3], orientation=pose[:3, :3], position_weight=0)


def test_limits_respected_over_many_random_solves():
    for name in ("puma560_corke", "stanford", "panda", "iiwa14"):
        robot = beekin.load_robot(name)
        for k, q in enumerate(random_configurations(robot, 15, seed=21)):
            pose = beekin.fk(robot, q)
            orientation = pose[:3, :3] if k % 2 else None
            result = beekin.solve(robot, pose[:3, 3], orientation=orientation, seed=k, solver="mabc", mcn=20)
            assert within_limits(robot, result.q), (name, result.q)


def _continuous_robot():
    joints = [
        ChainJoint("spin", "continuous", origin_transform((0, 0, 0.1))),
        ChainJoint("lift", "revolute", origin_transform((0, 0, 0.2)), (0, 1, 0), -1.0, 1.0),
        ChainJoint("turn", "continuous", origin_transform((0.3, 0, 0)), (1, 0, 0)),
        ChainJoint("tip", "fixed", origin_transform((0.1, 0.05, 0))),
    ]
    return from_chain(joints, name="spinner")


def test_continuous_joints_wrap():
    robot = _continuous_robot()
    assert robot.continuous.tolist() == [True, False, True]
    q = np.array([3 * np.pi + 0.25, 0.5, -2 * np.pi - 0.5])
    np.testing.assert_allclose(wrap_continuous(robot, q), [-np.pi + 0.25, 0.5, -0.5], atol=1e-12)
    np.testing.assert_allclose(beekin.fk(robot, wrap_continuous(robot, q)), beekin.fk(robot, q), atol=1e-12)
    np.testing.assert_allclose(enforce_limits(robot, [7.0, 3.0, 0.0]), [7.0 - 2 * np.pi, 1.0, 0.0], atol=1e-12)
    for k, q_true in enumerate(random_configurations(robot, 10, seed=2)):
        target = beekin.fk(robot, q_true)[:3, 3]
        result = beekin.solve(robot, target, seed=k, solver="mabc", mcn=30)
        assert within_limits(robot, result.q) and np.all(np.abs(result.q[[0, 2]]) <= np.pi)


@pytest.mark.parametrize("orientation, match", [
    ([1.0, 0.2, 0.0, 0.0], r"norm 1.0198"),
    (np.diag([1.0, 2.0, 1.0]), r"not a rotation matrix"),
    (np.full((3, 3), np.nan), r"must be finite"),
    ([0.1, float("nan"), 0.0], r"could be roll-pitch-yaw"),
    ([[1, 0], [0, 1]], r"orientation has shape \(2, 2\)"),
])
def test_bad_orientation_targets_raise(orientation, match):
    with pytest.raises(InvalidInputError, match=match):
        beekin.solve("puma560", [0.4, 0.1, 0.3], orientation=orientation, quat_order="wxyz")


@pytest.mark.parametrize("name", ROBOTS)
def test_hybrid_full_pose_round_trip_is_exact_on_every_zoo_robot(name):
    """The default (hybrid) solver reaches full-pose targets of every zoo robot to 1e-10."""
    robot = beekin.load_robot(name)
    for k, q_true in enumerate(random_configurations(robot, 4, seed=21)):
        pose = beekin.fk(robot, q_true)
        result = beekin.solve(robot, pose[:3, 3], **_kind(pose[:3, :3], FORMS[k % 3]), seed=k,
                              tol=1e-10, rot_tol=1e-10)
        reached = beekin.fk(robot, result.q)
        assert result.success, (name, k, result.position_error, result.orientation_error)
        assert np.linalg.norm(reached[:3, 3] - pose[:3, 3]) <= 1e-10
        assert geodesic_angle(pose[:3, :3], reached[:3, :3]) <= 1e-10
        assert within_limits(robot, result.q)
