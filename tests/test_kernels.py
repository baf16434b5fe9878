"""The small compiled kernels of the per-solve path (beekin._kernels) against numpy references: the
rotation defect, settling into the limits, the allocation-free pose errors against FK, the problem
record and its shared per-robot arrays, the random stream, IKResult._from_fields, seeds, and the LM
descent's in-place contract and stall rule."""

import dataclasses

import numpy as np
import pytest

import beekin
from beekin.exceptions import InvalidInputError
from beekin._kernels.limits import settle_into
from beekin._kernels.lm import LM_STALLED, LM_SUCCESS, lm_descend, make_workspace
from beekin._kernels.objective import pose_errors, settle_and_check
from beekin._kernels.rotation import rotation_defect
from beekin._kernels.sampling import new_state, next_u64, uniform
from beekin.kinematics.fk import pack_chain, tip_point
from beekin.problem import IKProblem, robot_data
from beekin.result import IKResult, Status
from beekin.robot.limits import enforce_limits

from conftest import random_configurations


def _random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def test_rotation_defect_matches_numpy():
    rng = np.random.default_rng(0)
    for _ in range(20):
        m = _random_rotation(rng) + (rng.normal(scale=1e-3, size=(3, 3)) if rng.random() < 0.5 else 0.0)
        defect, det = rotation_defect(np.ascontiguousarray(m))
        assert defect == pytest.approx(np.abs(m @ m.T - np.eye(3)).max(), abs=1e-15)
        assert det == pytest.approx(np.linalg.det(m), abs=1e-14)
    reflection = np.diag([1.0, 1.0, -1.0])
    assert rotation_defect(reflection) == (0.0, -1.0)
    assert np.isnan(rotation_defect(np.full((3, 3), np.nan))[0])


@pytest.mark.parametrize("bad, match", [
    (np.diag([1.0, 1.0, -1.0]), "not a rotation"),
    (np.eye(3) * 1.1, "not a rotation"),
    (np.full((3, 3), np.nan), "finite 3x3"),
    (np.eye(2), "finite 3x3"),
])
def test_create_still_rejects_bad_orientations(puma, bad, match):
    with pytest.raises(InvalidInputError, match=match):
        IKProblem.create(puma, [0.4, 0.1, 0.3], orientation=bad)


def test_create_rejects_non_finite_and_absurd_positions_but_not_far_ones(puma):
    with pytest.raises(InvalidInputError, match="finite"):
        IKProblem.create(puma, [0.4, np.inf, 0.3])
    with pytest.raises(InvalidInputError, match="beyond 1e\\+06 m"):
        IKProblem.create(puma, [1e308, 1e308, 0.0])  # finite, but past any arm (and the kernels' float range)
    far = IKProblem.create(puma, [1e5, 0.0, 0.0])  # unreachable, still a target: solved as well as it can be
    assert not beekin.solve(puma, far.position, solver="hybrid", max_nfev=200).success


def test_settle_matches_enforce_limits():
    robot = beekin.load_robot("puma560")
    rng = np.random.default_rng(1)
    continuous = np.array([True, False, True, False, False, True])
    lower = np.array([-np.pi, -1.0, -np.pi, -1.0, -1.0, -np.pi])
    upper = -lower
    robot = dataclasses.replace(robot, lower=lower, upper=upper, continuous=continuous)
    for _ in range(50):
        q = rng.uniform(-10, 10, 6)
        out = np.empty(6)
        settle_into(q, robot.lower, robot.upper, robot.continuous, out)
        np.testing.assert_allclose(out, enforce_limits(robot, q), rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["puma560", "stanford", "panda", "iiwa14"])
def test_pose_errors_match_fk(name):
    robot = beekin.load_robot(name)
    rng = np.random.default_rng(2)
    tool = np.array([0.01, -0.02, 0.05])
    for q, q_target in zip(random_configurations(robot, 10, seed=3), random_configurations(robot, 10, seed=4)):
        target = beekin.fk(robot, q_target)
        problem = IKProblem.create(robot, rng.normal(size=3), tool=tool, orientation=target[:3, :3])
        pos, ang = pose_errors(q, problem.record)
        pose = beekin.fk(robot, q)
        expected_pos = np.linalg.norm(pose[:3, :3] @ tool + pose[:3, 3] - problem.position)
        cos = np.clip((np.trace(target[:3, :3].T @ pose[:3, :3]) - 1) / 2, -1, 1)
        assert pos == pytest.approx(expected_pos, abs=1e-14)
        assert ang == pytest.approx(np.arccos(cos), abs=1e-7)  # arccos loses digits near 0 and pi


def test_settle_and_check_is_settle_then_pose_errors(puma):
    problem = IKProblem.create(puma, [0.4, 0.1, 0.3], orientation=np.eye(3))
    q = np.array([3.0, -5.0, 4.0, 0.2, 2.0, -0.3])  # outside some limits
    out = np.empty(6)
    errors = settle_and_check(q, problem.record, out)
    np.testing.assert_array_equal(out, enforce_limits(puma, q))
    assert errors == pose_errors(out, problem.record)


def test_problem_record_shares_the_robot_arrays(puma):
    a = IKProblem.create(puma, [0.4, 0.1, 0.3]).record
    b = IKProblem.create(puma, [0.3, 0.1, 0.3], tool=[0.0, 0.0, 0.1], orientation=np.eye(3)).record
    chain = pack_chain(puma)
    for record, point in ((a, None), (b, [0.0, 0.0, 0.1])):
        np.testing.assert_array_equal(record.pre, chain.pre)
        np.testing.assert_array_equal(record.tip, chain.tip)
        np.testing.assert_array_equal(record.point_last, tip_point(chain, point))
        np.testing.assert_array_equal(record.centre, 0.5 * (puma.lower + puma.upper))
        np.testing.assert_array_equal(record.lower, puma.lower)
        np.testing.assert_array_equal(record.upper, puma.upper)
    assert a.orientation_weight == 0.0 and b.orientation_weight == 0.1
    assert a.secondary is None
    assert a.pre is b.pre and a.lower is b.lower  # shared per robot, kept beside it
    assert "_beekin_arrays" not in vars(puma)  # nothing written into the frozen Robot
    other = puma.with_tool(np.eye(4))
    assert robot_data(other) is not robot_data(puma)
    with_goals = IKProblem.create(puma, [0.4, 0.1, 0.3], posture_weight=0.5).record
    assert with_goals.secondary == (0.5, 0.0)


def test_replace_rebuilds_the_record(puma):
    problem = IKProblem.create(puma, [0.4, 0.1, 0.3])
    moved = dataclasses.replace(problem, position=np.array([0.1, 0.2, 0.3]))
    np.testing.assert_array_equal(moved.record.position, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(problem.record.position, [0.4, 0.1, 0.3])


def _xoshiro256ss_reference(seed, count):
    """xoshiro256** seeded by splitmix64 in plain Python integers (Blackman & Vigna's reference C)."""
    mask = (1 << 64) - 1
    z, state = seed & mask, []
    for _ in range(4):
        z = (z + 0x9E3779B97F4A7C15) & mask
        x = z
        x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & mask
        x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & mask
        state.append(x ^ (x >> 31))
    rotl = lambda x, k: ((x << k) | (x >> (64 - k))) & mask  # noqa: E731
    out = []
    for _ in range(count):
        s0, s1, s2, s3 = state
        out.append((rotl((s1 * 5) & mask, 7) * 9) & mask)
        t = (s1 << 17) & mask
        s2 ^= s0
        s3 ^= s1
        s1 ^= s2
        s0 ^= s3
        s2 ^= t
        s3 = rotl(s3, 45)
        state = [s0, s1, s2, s3]
    return out


@pytest.mark.parametrize("seed", [0, 1, 2**63 - 1, 12345678901234])
def test_random_stream_is_xoshiro256starstar(seed):
    state = new_state(seed)
    expected = _xoshiro256ss_reference(seed, 20)
    assert [int(next_u64(state)) for _ in range(20)] == expected
    draws = np.array([uniform(state) for _ in range(20000)])
    assert draws.min() >= 0.0 and draws.max() < 1.0
    assert abs(draws.mean() - 0.5) < 0.01 and abs(draws.var() - 1 / 12) < 0.003


def test_ikresult_from_fields_equals_the_constructor():
    fields = dict(q=np.zeros(2), fun=0.5, position_error=0.5, orientation_error=None, success=False,
                  status=Status.MAX_ITERATIONS, message="m", nfev=3, nit=2, time_s=0.1, solver="hybrid",
                  params={"sn": 6}, history=np.ones(2), robot="r", tol=1e-6, rot_tol=None,
                  min_clearance=0.02, collision_free=True, closest_pair=("link3", "table"), joint_names=("a", "b"),
                  goals=None)
    assert {f.name for f in dataclasses.fields(IKResult)} == set(fields)
    fast, slow = IKResult._from_fields(dict(fields)), IKResult(**fields)
    assert repr(fast) == repr(slow) and fast.to_dict(history=True) == slow.to_dict(history=True)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.fun = 1.0


def test_int_seeds_and_generators_both_reproduce(puma):
    target = beekin.fk(puma, random_configurations(puma, 1, seed=9)[0])
    problem = IKProblem.create(puma, target[:3, 3], orientation=target[:3, :3])
    solver = beekin.solvers.get_solver("hybrid")()
    for rng in (7, 2**40):
        a, b = solver.solve(problem, rng=rng), solver.solve(problem, rng=rng)
        assert a.success and np.array_equal(a.q, b.q)
    g1, g2 = np.random.default_rng(3), np.random.default_rng(3)
    assert np.array_equal(solver.solve(problem, rng=g1).q, solver.solve(problem, rng=g2).q)
    with pytest.raises(InvalidInputError):
        solver.solve(problem, rng=-1)


def test_lm_descent_writes_its_answer_into_the_callers_array(puma):
    q_true = random_configurations(puma, 1, seed=10)[0]
    T = beekin.fk(puma, q_true)
    problem = IKProblem.create(puma, T[:3, 3], orientation=T[:3, :3])
    ws = make_workspace(6)
    for k in range(1, 6):  # an odd and an even number of accepted steps both end in q
        q = np.clip(q_true + 0.02 * k, puma.lower, puma.upper)
        code, nfev, it, pe, ae = lm_descend(problem.record, q, True, 1e-12, 1e-12, 40, 0.05, 1.0, 10_000, ws)
        assert code == LM_SUCCESS and nfev >= it + 1
        assert pose_errors(q, problem.record)[0] <= 1e-12


def test_lm_descent_gives_up_on_an_unreachable_target(puma):
    problem = IKProblem.create(puma, [3.0, 0.0, 0.0])
    q = 0.5 * (puma.lower + puma.upper)
    code, nfev, it, pe, ae = lm_descend(problem.record, q, False, 1e-12, np.inf, 40, 0.05, 1.0, 10_000,
                                        make_workspace(6))
    assert code == LM_STALLED and it < 40
    assert pe == pytest.approx(3.0 - 0.86, abs=0.1)


@pytest.mark.parametrize("params", [{"max_nfev": 1}, {"max_nfev": 5, "cycles": 3}, {"max_starts": 1}])
def test_tiny_budgets_still_return_a_configuration_within_limits(puma, params):
    result = beekin.solve(puma, [3.0, 0.0, 0.0], seed=0, **params)
    assert not result.success and np.all(np.isfinite(result.q))
    assert np.all(result.q >= puma.lower) and np.all(result.q <= puma.upper)
