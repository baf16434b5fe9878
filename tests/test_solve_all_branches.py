"""solve_all lists branches, not 2 pi copies; ordering, limits reached and redundant arms are reported."""

import numpy as np
import pytest

import beekin
from beekin import solve_all
from beekin.solvers.analytic import closed_form_solutions


def _pose(robot, seed):
    rng = np.random.default_rng(seed)
    q = robot.lower + rng.random(robot.dof) * (robot.upper - robot.lower)
    return q, beekin.fk(robot, q)


def test_ur5_solve_all_gives_distinct_branches_with_their_copies():
    ur5 = beekin.load_robot("ur5")
    q, T = _pose(ur5, 3)
    found = solve_all(ur5, T[:3, 3], orientation=T[:3, :3], solver="analytic", tol=1e-10, rot_tol=1e-10)
    assert found.complete and found.warning is None
    assert 1 <= len(found) <= 8 and all(r.success for r in found)
    qs = np.array([r.q for r in found])
    wrapped = np.abs((qs[:, None] - qs[None] + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)
    assert np.all(wrapped[~np.eye(len(qs), dtype=bool)] > 1e-6)  # no two are 2 pi copies
    for r, copies in zip(found, found.copies):
        np.testing.assert_allclose(copies[0], r.q)
        assert len(copies) == 2 ** 6  # every UR5 joint spans 4 pi: 2 copies each at a generic pose
        for c in copies:
            assert np.all(c >= ur5.lower) and np.all(c <= ur5.upper)
            np.testing.assert_allclose(beekin.fk(ur5, c), T, atol=1e-10)
    expanded = solve_all(ur5, T[:3, 3], orientation=T[:3, :3], solver="analytic", copies=True)
    assert len(expanded) == sum(len(c) for c in found.copies)
    assert sorted(set(expanded.branch)) == list(range(len(found)))


def test_copies_at_the_2pi_limits_are_grouped():
    ur5 = beekin.load_robot("ur5")
    q = np.array([2 * np.pi - 1e-9, 0.3, -1.0, 0.4, 1.2, -2 * np.pi + 1e-9])  # two joints at their limits
    T = beekin.fk(ur5, q)
    found = solve_all(ur5, T[:3, 3], orientation=T[:3, :3], solver="analytic", q_ref=q)
    assert np.abs(found[0].q - q).max() < 1e-8  # the copy nearest q_ref represents its branch
    copies = found.copies[0]
    assert len(copies) == 2 ** 6
    assert np.any(np.isclose(copies[:, 0], q[0] - 2 * np.pi)) and np.any(np.isclose(copies[:, 5], q[5] + 2 * np.pi))


def test_order_is_by_weighted_distance_to_the_reference(puma):
    q, T = _pose(puma, 11)
    ref = q + 0.05
    w = np.array([1.0, 2.0, 1.0, 0.5, 0.5, 0.1])
    found = solve_all(puma, T[:3, 3], orientation=T[:3, :3], solver="analytic", x0=ref, joint_weights=w)
    d = [np.sqrt(((w * (r.q - ref)) ** 2).sum()) for r in found]
    assert d == sorted(d)
    assert len(found) == len(closed_form_solutions(puma, T))


def test_max_solutions_reached_is_reported(puma):
    q, T = _pose(puma, 12)
    n = len(closed_form_solutions(puma, T))
    assert n >= 2
    found = solve_all(puma, T[:3, 3], orientation=T[:3, :3], solver="analytic", max_solutions=1)
    assert len(found) == 1 and "max_solutions=1 reached" in found.warning and not found.complete


def test_numeric_solve_all_groups_copies_and_reports_attempts():
    ur5 = beekin.load_robot("ur5")
    q, T = _pose(ur5, 4)
    found = solve_all(ur5, T[:3, 3], orientation=T[:3, :3], solver="hybrid", seed=0, attempts=12, patience=12,
                      tol=1e-8, rot_tol=1e-8)
    assert "attempts=12 reached" in found.warning
    exact = closed_form_solutions(ur5, T)
    for r in found:  # each numeric branch is one closed-form branch, listed once
        d = np.abs((exact - r.q + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
        assert d.min() < 1e-5
    qs = np.array([r.q for r in found])
    wrapped = np.abs((qs[:, None] - qs[None] + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)
    assert np.all(wrapped[~np.eye(len(qs), dtype=bool)] > 1e-3)


def test_redundant_arm_says_it_samples_a_continuous_family():
    panda = beekin.load_robot("panda")
    q, T = _pose(panda, 5)
    found = solve_all(panda, T[:3, 3], orientation=T[:3, :3], seed=1, attempts=4, patience=4)
    assert "continuous" in found.warning and "samples" in found.warning
    assert not found.complete


def test_analytic_solve_picks_the_copy_nearest_x0():
    ur5 = beekin.load_robot("ur5")
    q, T = _pose(ur5, 6)
    from beekin.problem import IKProblem
    from beekin.solvers import get_solver
    problem = IKProblem.create(ur5, T[:3, 3], orientation=T[:3, :3], tol=1e-10, rot_tol=1e-10)
    result = get_solver("analytic")().solve(problem, x0=q + 0.01)
    assert result.success
    np.testing.assert_allclose(result.q, q, atol=1e-9)


@pytest.fixture(scope="module")
def puma():
    return beekin.load_robot("puma560")
