import numpy as np
import pytest

import beekin
from beekin.exceptions import InvalidInputError, InvalidParameterError
from beekin.problem import IKProblem
from beekin.robot.transforms import trans
from beekin.solvers import get_solver
from beekin._kernels.lm import damped_solve
from beekin._kernels.rotation import rotation_log_into

from conftest import random_configurations


def _arm7():
    """A 7-joint arm (one prismatic) to show the solver is not PUMA-specific."""
    rows = [(0, 0, 0.34, 0), (-np.pi / 2, 0, 0, 0), (np.pi / 2, 0, 0.4, 0), (np.pi / 2, 0.08, 0, 0),
            (-np.pi / 2, -0.08, 0.38, 0), (np.pi / 2, 0, 0, 0), (np.pi / 2, 0.09, 0.0, 0)]
    limits = [(-2.9, 2.9), (-1.8, 1.8), (-2.9, 2.9), (-3.0, -0.07), (-2.9, 2.9), (-0.01, 3.7), (-2.9, 2.9)]
    return beekin.from_dh(rows, convention="modified", limits=limits, tool=trans(z=0.1), name="arm7")


@pytest.mark.parametrize("robot_name", ["puma560", "arm7"])
@pytest.mark.parametrize("full", [False, True])
def test_hybrid_round_trips_at_1e_12(puma, robot_name, full):
    robot = puma if robot_name == "puma560" else _arm7()
    solver = get_solver("hybrid")()
    configs = random_configurations(robot, 25, seed=11)
    for i, q in enumerate(configs):
        T = beekin.fk(robot, q)
        problem = IKProblem.create(robot, T[:3, 3], orientation=T[:3, :3] if full else None, tol=1e-12, rot_tol=1e-12)
        result = solver.solve(problem, rng=i)
        assert result.success, (i, result.message)
        reached = beekin.fk(robot, result.q)
        assert np.linalg.norm(reached[:3, 3] - T[:3, 3]) <= 1e-12
        if full:
            # |R_t^T R - I|_F = 2 sqrt(2) sin(angle / 2) ~ sqrt(2) angle
            assert np.linalg.norm(T[:3, :3].T @ reached[:3, :3] - np.eye(3)) / np.sqrt(2) <= 1.01e-12
            assert result.orientation_error <= 1e-12
        assert np.all(result.q >= robot.lower) and np.all(result.q <= robot.upper)


def test_hybrid_is_the_default_and_reproducible(puma):
    target = beekin.fk(puma, random_configurations(puma, 1, seed=3)[0])[:3, 3]
    a, b = beekin.solve(puma, target, seed=5), beekin.solve(puma, target, seed=5)
    assert a.solver == "hybrid" and a.success
    assert np.array_equal(a.q, b.q)


def test_unreachable_target_returns_the_best_found(puma):
    result = beekin.solve(puma, [3.0, 0.0, 0.0], seed=0, max_nfev=3000)
    assert not result.success
    assert result.position_error == pytest.approx(3.0 - 0.8, abs=0.05)  # reach of the arm ~0.86 m
    assert result.nfev <= 3000 + 100
    assert np.all(result.q >= puma.lower) and np.all(result.q <= puma.upper)


def test_time_budget_stops_an_unreachable_solve(puma):
    result = beekin.solve(puma, [3.0, 0.0, 0.0], seed=0, time_limit=0.01)
    assert not result.success and result.time_s < 1.0


def test_x0_at_a_solution_is_kept(puma):
    q = random_configurations(puma, 1, seed=8)[0]
    result = beekin.solve(puma, beekin.fk(puma, q)[:3, 3], x0=q, seed=0, tol=1e-12)
    np.testing.assert_array_equal(result.q, q)
    assert result.nfev == 1


@pytest.mark.parametrize("params, match", [
    ({"max_nfev": 0}, "max_nfev=0 is out of range"),
    ({"max_nfev": -5}, "max_nfev=-5 is out of range"),
    ({"time_limit": 0}, "time_limit=0.0 is out of range"),
    ({"time_limit": -1.0}, "time_limit=-1.0 is out of range"),
    ({"max_starts": 0}, "max_starts=0 is out of range"),
])
def test_bad_budgets_raise(puma, params, match):
    with pytest.raises(InvalidParameterError, match=match):
        beekin.solve(puma, [0.4, 0.1, 0.2], **params)


def test_q_ref_of_the_wrong_length_raises(puma):
    with pytest.raises(InvalidInputError, match="q_ref must have 6 values"):
        beekin.solve(puma, [0.4, 0.1, 0.2], q_ref=[0.0] * 5, posture_weight=0.1)


def test_posture_weight_pulls_the_free_wrist_to_q_ref(puma):
    # Position only with a zero tool point: joints 4-6 do not move the point, so the preferred
    # posture decides them exactly.
    q = random_configurations(puma, 1, seed=2)[0]
    target = beekin.fk(puma, q)[:3, 3]
    q_ref = q.copy()
    q_ref[3:] = [0.3, -0.4, 0.5]
    plain = beekin.solve(puma, target, seed=1, tol=1e-10)
    preferred = beekin.solve(puma, target, seed=1, tol=1e-10, q_ref=q_ref, posture_weight=0.05)
    assert plain.success and preferred.success
    np.testing.assert_allclose(preferred.q[3:], q_ref[3:], atol=1e-3)
    assert np.linalg.norm(preferred.q - q_ref) < np.linalg.norm(plain.q - q_ref)


def test_limit_margin_term_moves_joints_away_from_limits(puma):
    target = beekin.fk(puma, random_configurations(puma, 1, seed=6)[0])[:3, 3]
    result = beekin.solve(puma, target, seed=4, tol=1e-10, limit_margin_weight=0.05)
    assert result.success
    band = 0.1 * (puma.upper - puma.lower)
    free = slice(3, 6)  # the wrist is free for a position target: it must leave the 10% bands
    assert np.all(np.minimum(result.q - puma.lower, puma.upper - result.q)[free] >= band[free] - 1e-9)


def test_secondary_cost_by_hand(puma):
    from beekin._kernels.objective import secondary_cost

    problem = IKProblem.create(puma, [0.4, 0.1, 0.2], q_ref=np.zeros(6), posture_weight=2.0, limit_margin_weight=3.0)
    q = np.array([0.1, -0.2, 0.0, 0.0, 0.0, 0.0])
    q[4] = puma.upper[4] - 0.05 * (puma.upper[4] - puma.lower[4])  # half-way into the 10% band
    rms = np.sqrt(np.mean(q ** 2))
    assert secondary_cost(q, problem.record) == pytest.approx(2.0 * rms + 3.0 * 0.5 ** 2, rel=1e-12)


def test_damped_solve_matches_numpy():
    rng = np.random.default_rng(0)
    jac = rng.normal(size=(6, 7))
    rhs = rng.normal(size=6)
    for m in (3, 6):
        y = np.empty(6)
        damped_solve(jac, m, 1e-3, rhs, np.empty((6, 6)), y)
        np.testing.assert_allclose(y[:m], np.linalg.solve(jac[:m] @ jac[:m].T + 1e-3 * np.eye(m), rhs[:m]), rtol=1e-10)


@pytest.mark.parametrize("angle", [0.0, 1e-9, 0.7, 3.0, np.pi - 1e-7, np.pi])
def test_rotation_log_matches_the_axis_angle(angle):
    from scipy.spatial.transform import Rotation

    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    R_err = Rotation.from_rotvec(angle * axis).as_matrix()
    R = Rotation.from_rotvec([0.2, 0.1, -0.4]).as_matrix()
    pose = np.eye(4)
    pose[:3, :3] = R
    out = np.zeros(6)
    got = rotation_log_into(R_err @ R, pose, out)
    assert got == pytest.approx(angle, abs=1e-12)
    expected = angle * axis
    if angle > np.pi - 1e-6:  # the sign of the axis at pi is arbitrary
        assert min(np.abs(out[3:] - expected).max(), np.abs(out[3:] + expected).max()) < 1e-6
    else:
        np.testing.assert_allclose(out[3:], expected, atol=1e-12)


def test_colony_first_order_is_exact_too(puma):
    """central_starts=0 runs the hybrid in the order it was specified: the bee colony first, then LM
    from its best and most diverse sources; it must still reach the targets exactly."""
    for seed, q in enumerate(random_configurations(puma, 10, seed=31)):
        pose = beekin.fk(puma, q)
        for orientation in (None, pose[:3, :3]):
            result = beekin.solve(puma, pose[:3, 3], orientation=orientation, seed=seed, tol=1e-12,
                                  rot_tol=1e-12, central_starts=0)
            assert result.success and result.params["central_starts"] == 0
            assert np.linalg.norm(beekin.fk(puma, result.q)[:3, 3] - pose[:3, 3]) <= 1e-12
    with pytest.raises(beekin.InvalidParameterError, match="central_starts"):
        beekin.solve(puma, [0.4, 0.1, 0.2], central_starts=-1)


def test_central_starts_beyond_its_maximum_is_refused_at_once_in_the_api_and_the_cli(puma, capsys):
    """central_starts sizes the hybrid's table of starts: 10^9 was a MemoryError traceback; now it is
    beyond the stated maximum, refused before any memory is asked for."""
    import time

    from beekin.cli import main

    started = time.perf_counter()
    message = r"parameter central_starts=1000000000 is out of range; it must be an integer in \[0, 100000\]"
    with pytest.raises(InvalidParameterError, match=message):
        beekin.solve(puma, [0.4, 0.1, 0.2], central_starts=1_000_000_000)
    with pytest.raises(InvalidParameterError, match=message):
        beekin.IK(puma, central_starts=10 ** 9)
    with pytest.raises(InvalidParameterError, match=r"central_starts=1e\+30 is out of range"):
        beekin.IK(puma, central_starts=10 ** 30)
    assert time.perf_counter() - started < 5
    assert main(["solve", "puma560", "--position", "0.4", "0.1", "0.2", "--param", "central_starts=1000000000"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "[0, 100000]" in err
    assert beekin.IK(puma, central_starts=100_000).solve([0.4, 0.1, 0.2], seed=0).success  # the maximum itself runs
