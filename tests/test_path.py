"""solve_path: continuity on circles (PUMA 560 position only, Panda full pose), the compiled path
kernel against one-by-one warm-started hybrid solves, failures reported by index, jump detection."""

import numpy as np
import pytest

import beekin
from beekin import _seeding
from beekin.kinematics.jacobian import jacobian

PUMA_START = np.array([0.3, -0.6, 0.9, 0.2, 0.5, 0.1])


def rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def circle(robot, q_start, radius, count, twist=None):
    """A circle of `radius` [m] in the world y-z plane through the tool point at q_start, `count`
    poses; with twist [rad], the orientation turns about world z from 0 to twist along the path."""
    pose = beekin.fk(robot, q_start)
    u, v = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    t = np.linspace(0.0, 2.0 * np.pi, count)
    positions = pose[:3, 3] - radius * u + radius * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)
    if twist is None:
        return positions, None
    rotations = np.stack([rot_z(twist * k / (count - 1)) @ pose[:3, :3] for k in range(count)])
    return positions, rotations


def step_bound(robot, q_start, result, positions, rotations):
    """Per-step bound on the largest joint change, derived from the path: to first order the
    minimum-norm step is dq = J^+ dx, so |dq|_inf <= |dq|_2 <= |dx| / sigma_min(J), dx the
    Cartesian step (position [m], and rotation angle [rad] for full pose), sigma_min the smallest
    singular value of the task rows of the Jacobian, the smaller of the two ends; a factor 1.5
    covers the second-order terms of steps of a few mm."""
    rows = 3 if rotations is None else 6
    qs = np.vstack([q_start, result.q])
    sigma = np.array([np.linalg.svd(jacobian(robot, q)[:rows], compute_uv=False)[-1] for q in qs])
    dx = np.linalg.norm(np.diff(np.vstack([beekin.fk(robot, q_start)[:3, 3], positions]), axis=0), axis=1)
    if rotations is not None:
        start = beekin.fk(robot, q_start)[:3, :3]
        rs = np.concatenate([start[None], rotations])
        cos = (np.einsum("mij,mij->m", rs[:-1], rs[1:]) - 1.0) / 2.0
        dx = np.hypot(dx, np.arccos(np.clip(cos, -1.0, 1.0)))
    return 1.5 * dx / np.minimum(sigma[:-1], sigma[1:])


@pytest.mark.parametrize("name, q_start, twist", [("puma560", PUMA_START, None), ("panda", None, 0.3)])
def test_circle_is_followed_continuously(name, q_start, twist):
    robot = beekin.load_robot(name)
    if q_start is None:
        q_start = 0.5 * (robot.lower + robot.upper) + 0.3
    positions, rotations = circle(robot, q_start, 0.1, 200, twist)
    result = beekin.solve_path(robot, positions, rotations, q0=q_start, tol=1e-10, rot_tol=1e-10, seed=3)
    assert result.ok and result.failed_index is None and result.success.all()
    poses = beekin.fk_batch(robot, result.q)
    np.testing.assert_allclose(poses[:, :3, 3], positions, atol=1e-10)
    if rotations is not None:
        np.testing.assert_allclose(poses[:, :3, :3], rotations, atol=1e-9)
    bound = step_bound(robot, q_start, result, positions, rotations)
    assert np.all(result.steps <= bound), np.max(result.steps / bound)
    assert result.max_step == result.steps.max() < 0.05  # 200 poses on a 0.63 m circle: ~3 mm apart


def test_compiled_path_equals_one_by_one_warm_started_solves(puma):
    positions, _ = circle(puma, PUMA_START, 0.1, 30)
    result = beekin.solve_path(puma, positions, q0=PUMA_START, seed=4, tol=1e-10)
    seeds = _seeding.kernel_seeds(4, len(positions))
    solver = beekin.get_solver("hybrid")()
    previous = PUMA_START.copy()
    for i, target in enumerate(positions):
        one = solver.solve_seeded(beekin.IKProblem.create(puma, target, tol=1e-10), int(seeds[i]), x0=previous)
        np.testing.assert_array_equal(result.q[i], one.q)
        assert result.position_error[i] == one.position_error
        previous = one.q


def test_per_pose_route_for_solvers_without_a_path_kernel(puma):
    positions, _ = circle(puma, PUMA_START, 0.05, 5)
    result = beekin.solve_path(puma, positions, q0=PUMA_START, solver="mabc", mcn=20, tol=1e-3)
    assert result.solver == "mabc" and result.q.shape == (5, 6)
    reached = beekin.fk_batch(puma, result.q)[:, :3, 3]
    np.testing.assert_allclose(result.position_error, np.linalg.norm(reached - positions, axis=1), atol=1e-15)


def test_unreachable_pose_is_reported_by_index(puma):
    positions, _ = circle(puma, PUMA_START, 0.05, 20)
    positions[13] = [3.0, 0.0, 0.0]  # 3 m away: beyond the PUMA's reach
    result = beekin.solve_path(puma, positions, q0=PUMA_START, max_nfev=2000)
    assert result.failed_index == 13 and not result.ok
    assert not result.success[13] and result.success[:13].all()
    assert len(result) == 20 and result[12].success and not result[13].success  # a pose read as an IKResult
    assert result[13].message.startswith("pose 13 failed") and result[13].position_error == result.position_error[13]
    np.testing.assert_array_equal(result[12].q, result.q[12])


def test_max_step_flags_a_jump(puma):
    positions, _ = circle(puma, PUMA_START, 0.05, 20)
    # the second half of the path is the first half mirrored through the base axis: the arm must
    # swing joint 1 by about pi between poses 9 and 10
    positions[10:] = positions[:10] * [-1.0, -1.0, 1.0]
    free = beekin.solve_path(puma, positions, q0=PUMA_START)
    assert free.ok and free.steps[10] > 1.0 and free.steps[1:10].max() < 0.2
    guarded = beekin.solve_path(puma, positions, q0=PUMA_START, max_step=0.5)
    assert guarded.failed_index == 10 and not guarded.success[10]
    np.testing.assert_array_equal(guarded.q, free.q)  # detection only: the answers are the same


@pytest.mark.parametrize("kwargs, match", [
    ({"max_step": 0.0}, "max_step must be a positive number"),
    ({"max_step": float("nan")}, "max_step must be a positive number"),
    ({"q0": [0.0, 0.0]}, "q0"),
    ({"orientations": np.tile(np.eye(3), (3, 1, 1))}, "3 orientations for 2 positions"),
])
def test_bad_paths_raise(puma, kwargs, match):
    with pytest.raises(beekin.InvalidInputError, match=match):
        beekin.solve_path(puma, np.full((2, 3), 0.3), **kwargs)
