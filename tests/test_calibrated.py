"""Calibrated (near-decomposable) 6R arms: the nominal chain within a tolerance, its closed form
polished on the true chain (beekin.solvers.nominal), under solver="analytic" and in the default
solve_all. Every answer is FK-checked on the true chain (by the Robotics Toolbox's D-H model where
it is installed), and the list is compared with a ground truth of LM descents from spread starts."""

from __future__ import annotations

import math

import numpy as np
import pytest

import beekin
from beekin._seeding import kernel_seeds
from beekin._kernels.multistart import distinct_rows
from beekin.exceptions import RobotModelError
from beekin.kinematics.decompose import decompose, decompose_frames, near_decompose, nominal_packed
from beekin.solvers.branches import spread_joints
from beekin.problem import IKProblem
from beekin.solvers import get_solver
from beekin.solvers.analytic import FALLBACK_ROUTE
from beekin.solvers.nominal import FILLED_ROUTE, ROUTE, nominal_chain

TRUTH_STARTS = 300  # LM starts of the ground truth per pose (small: a test)


def calibrated(robot: beekin.Robot, seed: int, length: float = 5e-4, angle: float = math.radians(0.05)) -> beekin.Robot:
    """robot (built from a D-H table) with every alpha, theta moved by up to `angle` [rad] and every
    a, d by up to `length` [m], uniformly at random (a factory calibration's size by default)."""
    rng = np.random.default_rng(seed)
    dh = np.array(robot.dh, dtype=float)
    dh[:, 0] += rng.uniform(-angle, angle, 6)
    dh[:, 3] += rng.uniform(-angle, angle, 6)
    dh[:, 1] += rng.uniform(-length, length, 6)
    dh[:, 2] += rng.uniform(-length, length, 6)
    return beekin.from_dh(dh, convention=robot.convention, limits=np.c_[robot.lower, robot.upper],
                          name=f"{robot.name}_calibrated_{seed}")


def kuka_like() -> beekin.Robot:
    """A KUKA KR 6-like spherical-wrist arm (standard D-H), as benchmarks/analytic_speed.py."""
    rows = [(-np.pi / 2, 0.025, 0.400, 0.0), (0.0, 0.455, 0.0, 0.0), (-np.pi / 2, 0.035, 0.0, 0.0),
            (np.pi / 2, 0.0, 0.420, 0.0), (-np.pi / 2, 0.0, 0.0, 0.0), (0.0, 0.0, 0.080, 0.0)]
    limits = np.deg2rad([(-170, 170), (-190, 45), (-120, 156), (-185, 185), (-120, 120), (-350, 350)])
    return beekin.from_dh(rows, convention="standard", limits=limits, name="kuka_kr6_like")


ARMS = {"ur5": lambda: beekin.load_robot("ur5"), "puma560": lambda: beekin.load_robot("puma560"),
        "kuka_kr6_like": kuka_like}


def reference_fk(robot: beekin.Robot):
    """FK (4, 4) [m] of the robot's D-H table by the Robotics Toolbox (an independent reference), or
    beekin.fk where it is not installed."""
    try:
        import roboticstoolbox as rtb
    except ImportError:
        return lambda q: beekin.fk(robot, q)
    link = rtb.RevoluteDH if robot.convention == "standard" else rtb.RevoluteMDH
    model = rtb.DHRobot([link(alpha=al, a=a, d=d, offset=th) for al, a, d, th in robot.dh])
    return lambda q: np.asarray(model.fkine(q).A)


def polished(robot, T, qs):
    """qs (k, 6) moved by LM to 1e-12 towards the roots they approximate (successes only)."""
    if len(qs) == 0:
        return qs
    problem = IKProblem.create(robot, T[:3, 3], orientation=T[:3, :3], tol=1e-12, rot_tol=1e-12)
    out, ok, _ = get_solver("hybrid")().branch_search(problem, np.clip(qs, robot.lower, robot.upper))
    return out[ok]


def ground_truth(robot, T, rng) -> np.ndarray:
    """Distinct roots (k, 6) [rad] that LM reaches from TRUTH_STARTS uniform random starts (clipped
    at the limits, and through the limits spanning a turn), polished to 1e-12, 1e-3 rad apart."""
    problem = IKProblem.create(robot, T[:3, 3], orientation=T[:3, :3])
    hybrid = get_solver("hybrid")()
    unit = rng.random((TRUTH_STARTS, 6))
    clipped, ok, _ = hybrid.branch_search(problem, robot.lower + unit * (robot.upper - robot.lower))
    opened, same = spread_joints(robot)
    through, _, _, _ = hybrid.spread_search(problem, unit, np.zeros(6), TRUTH_STARTS, opened, same, 1e-3)
    ends = polished(robot, T, np.concatenate([through, clipped[ok]]))
    keep = np.empty(len(ends), dtype=np.int64)
    k = distinct_rows(ends, np.ones(len(ends), dtype=bool), same, 1e-3, keep)
    return ends[keep[:k]]


def gap(robot, qs, g) -> np.ndarray:
    same = spread_joints(robot)[1]
    d = np.asarray(qs) - g
    return np.abs(np.where(same, (d + np.pi) % (2 * np.pi) - np.pi, d)).max(axis=-1)


def coverage(robot, T, sols, truth) -> tuple[int, int]:
    """(ground-truth roots among solve_all's answers (polished likewise), answers not in the truth)."""
    ours = polished(robot, T, np.array([r.q for r in sols if r.success]).reshape(-1, 6))
    hit = sum(1 for g in truth if len(ours) and gap(robot, ours, g).min() <= 1e-3)
    extra = sum(1 for q in ours if len(truth) == 0 or gap(robot, truth, q).min() > 1e-3)
    return hit, extra


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_nominal_chain_is_exactly_decomposable_and_near(arm):
    robot = calibrated(ARMS[arm](), 3)
    with pytest.raises(RobotModelError):
        decompose(robot)
    near = near_decompose(robot)
    nominal = near.nominal
    assert nominal.name.endswith("nominal")
    # the nominal chain, built from its own geometry and classified exactly, is that family
    pre, tip = nominal_packed(nominal.H, nominal.P, nominal.rt0)
    frames = np.empty((6, 4, 4))
    running = np.eye(4)
    for i in range(6):
        running = running @ pre[i]
        frames[i] = running
    exact = decompose_frames("nominal", frames, running @ tip)
    assert exact.family == nominal.family and not exact.reversed
    # ... within a few calibration offsets of the true chain at any configuration
    assert 1e-5 < near.deviation < 1e-2
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 6)
        qn = q[::-1].copy() if nominal.reversed else q
        Tn = np.eye(4)
        for i in range(6):
            c, s = math.cos(qn[i]), math.sin(qn[i])
            Tn = Tn @ pre[i] @ np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
        Tn = Tn @ tip
        if nominal.reversed:
            Tn = np.linalg.inv(Tn)
        assert np.abs(Tn - beekin.fk(robot, q)).max() <= near.deviation * 1.5 + 1e-12


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_calibrated_arm_every_branch_polished_and_fk_checked(arm):
    robot = calibrated(ARMS[arm](), 11)
    fk_ref = reference_fk(robot)
    analytic = beekin.IK(robot, solver="analytic", tol=1e-10, rot_tol=1e-10)
    default = beekin.IK(robot, tol=1e-10, rot_tol=1e-10)
    rng = np.random.default_rng(5)
    found = total = 0
    for _ in range(4):
        q = robot.lower + rng.random(6) * (robot.upper - robot.lower)
        T = fk_ref(q)
        truth = ground_truth(robot, T, rng)
        for ik in (analytic, default):
            sols = ik.solve_all(T, seed=1)
            assert sols.route in (ROUTE, FILLED_ROUTE) and sols.unconverged is not None
            assert not sols.complete  # polished, not proven complete
            for r in sols:
                assert r.success and r.params["route"] in (ROUTE, FILLED_ROUTE)
                assert np.abs(fk_ref(r.q) - T)[:3].max() <= 1e-10
                assert np.all(r.q >= robot.lower) and np.all(r.q <= robot.upper)
            hit, extra = coverage(robot, T, sols, truth)
            assert extra == 0 or len(sols) > len(truth)  # an answer the truth lacks is a root it missed
            found += hit
            total += len(truth)
        one = analytic.solve(T)
        assert one.success and one.params["route"] in (ROUTE, FALLBACK_ROUTE) and np.abs(fk_ref(one.q) - T)[:3].max() <= 1e-10
    assert found == total  # every ground-truth root, on random poses


def test_near_tolerance_is_a_parameter_and_beyond_it_the_arm_is_refused():
    base = beekin.load_robot("ur5")
    far = calibrated(base, 2, length=0.02, angle=math.radians(3.0))  # 2 cm and 3 degrees: not a calibration
    assert nominal_chain(far) is None
    with pytest.raises(RobotModelError, match="none within 5 mm and 1 degrees"):
        near_decompose(far)
    T = beekin.fk(far, np.array([0.3, -1.0, 1.1, 0.4, 0.6, -0.2]))
    with pytest.raises(RobotModelError):
        beekin.IK(far, solver="analytic").solve(T)
    sols = beekin.IK(far, tol=1e-10, rot_tol=1e-10).solve_all(T, seed=0)
    assert sols.route is None and sols.starts is not None  # the spread search, as for any general arm
    # widened tolerances take it as near-decomposable
    wide = beekin.IK(far, solver="analytic", near_length_tol=0.05, near_angle_tol=math.radians(8), tol=1e-10,
                     rot_tol=1e-10)
    sols = wide.solve_all(T)
    assert sols.route in (ROUTE, FILLED_ROUTE) and len(sols) >= 1
    assert all(r.success and np.abs(beekin.fk(far, r.q) - T)[:3].max() <= 1e-10 for r in sols)
    # and zero tolerances refuse even a calibrated arm
    with pytest.raises(RobotModelError):
        beekin.IK(calibrated(base, 2), solver="analytic", near_length_tol=0, near_angle_tol=0).solve(T)


def test_exact_arm_keeps_its_routes():
    ur5 = beekin.load_robot("ur5")
    assert nominal_chain(ur5) is None
    T = beekin.fk(ur5, np.array([0.3, -1.0, 1.1, 0.4, 0.6, -0.2]))
    exact = beekin.IK(ur5, solver="analytic").solve_all(T)
    assert exact.complete and exact.route is None and exact[0].params.get("route") is None
    spread = beekin.IK(ur5).solve_all(T, seed=0)
    assert spread.route is None and spread.starts is not None


@pytest.mark.parametrize("arm", ["ur5", "kuka_kr6_like"])
def test_degenerate_wrist_poses_fill_in_with_the_spread_search(arm):
    """Poses at the wrist singularity (q5 = 0): the nominal chain's solutions form a continuum there,
    so one polished root per nominal branch may not be enough; where the nominal branches are close
    enough to it the route says the spread search filled in, and the list keeps the ground truth's
    roots (measured: 95-100 %; asserted: 90 %)."""
    robot = calibrated(ARMS[arm](), 4)
    ik = beekin.IK(robot, solver="analytic", tol=1e-10, rot_tol=1e-10)
    rng = np.random.default_rng(9)
    found = total = filled = 0
    for _ in range(3):
        q = robot.lower + rng.random(6) * (robot.upper - robot.lower)
        q[4] = 0.0
        T = beekin.fk(robot, q)
        truth = ground_truth(robot, T, rng)
        sols = ik.solve_all(T, seed=0)
        filled += sols.route == FILLED_ROUTE
        for r in sols:
            assert r.success and np.abs(beekin.fk(robot, r.q) - T)[:3].max() <= 1e-10
        hit, _ = coverage(robot, T, sols, truth)
        found += hit
        total += len(truth)
    assert filled >= 1 and found >= 0.9 * total


def test_unconverged_branches_are_reported_and_filled_in():
    """A pose whose nominal branches include some with no true root near them (there the nominal
    chain's elbow and wrist branches meet): counted in `unconverged`, said in `warning`, and the
    spread search fills in."""
    robot = calibrated(beekin.load_robot("puma560"), 1)
    ik = beekin.IK(robot, solver="analytic", tol=1e-10, rot_tol=1e-10)
    rng = np.random.default_rng(5)
    for _ in range(40):
        q = robot.lower + rng.random(6) * (robot.upper - robot.lower)
        T = beekin.fk(robot, q)
        sols = ik.solve_all(T, seed=0)
        if sols.unconverged:
            break
    else:
        pytest.fail("no pose with an unconverged branch among 40")
    assert sols.route == FILLED_ROUTE and "did not converge" in sols.warning
    assert any(np.abs(beekin.fk(robot, r.q) - T)[:3].max() <= 1e-10 for r in sols)
    assert all(r.success for r in sols)


def test_batches_paths_and_ordering_take_the_route():
    robot = calibrated(beekin.load_robot("ur5"), 3)
    rng = np.random.default_rng(0)
    Q = robot.lower + rng.random((6, 6)) * (robot.upper - robot.lower)
    poses = np.array([beekin.fk(robot, q) for q in Q])
    batch = beekin.solve_batch(robot, poses=poses, solver="analytic", tol=1e-10, rot_tol=1e-10)
    assert batch.success.all()
    table = beekin.solve_all_batch(robot, poses=poses, tol=1e-10, rot_tol=1e-10)
    assert table.success.all() and not table.complete and set(table.row.tolist()) == set(range(6))
    for i, q in zip(table.row, table.q):
        assert np.abs(beekin.fk(robot, q) - poses[i])[:3].max() <= 1e-10
    nearest = beekin.solve_all(robot, poses[0], solver="analytic", x0=Q[0], tol=1e-10, rot_tol=1e-10)
    assert nearest.route in (ROUTE, FILLED_ROUTE) and np.abs(nearest[0].q - Q[0]).max() < 1e-6


@pytest.mark.parametrize("arm", ["ur5", "puma560"])
def test_solve_all_batch_is_solve_all_target_by_target(arm):
    """solve_all_batch on a calibrated arm: one compiled call, the poses where the spread search
    fills in solved by solve_all itself; every entry equals solve_all's (same order, same bits,
    warnings alike), whatever the thread count, and every reached one is FK-checked on the true chain."""
    robot = calibrated(ARMS[arm](), 1 if arm == "puma560" else 3)
    fk_ref = reference_fk(robot)
    rng = np.random.default_rng(2)
    Q = robot.lower + rng.random((30, 6)) * (robot.upper - robot.lower)
    Q[::6, 4] = 0.0  # wrist-singular poses: the spread search fills in there
    poses = np.array([fk_ref(q) for q in Q])
    poses[7, :3, 3] = [5.0, 0.0, 0.0]  # out of reach
    table = beekin.solve_all_batch(robot, poses=poses, seed=3, workers=2, tol=1e-10, rot_tol=1e-10)
    one = beekin.solve_all_batch(robot, poses=poses, seed=3, workers=1, tol=1e-10, rot_tol=1e-10)
    for name in ("row", "branch", "q", "position_error", "orientation_error", "success", "copies", "fun"):
        np.testing.assert_array_equal(getattr(table, name), getattr(one, name))
    assert not table.complete and np.all(np.diff(table.row) >= 0)
    ik = beekin.IK(robot, solver="analytic", tol=1e-10, rot_tol=1e-10)
    filled = 0
    for i in range(len(poses)):
        every = ik.solve_all(poses[i], seed=3)
        mine = np.flatnonzero(table.row == i)
        assert len(mine) == len(every) >= 1
        np.testing.assert_array_equal(table.q[mine], every.q)
        np.testing.assert_array_equal(table.position_error[mine], every.position_error)
        np.testing.assert_array_equal(table.orientation_error[mine], every.orientation_error)
        np.testing.assert_array_equal(table.fun[mine], [r.fun for r in every])
        np.testing.assert_array_equal(table.success[mine], every.success)
        np.testing.assert_array_equal(table.copies[mine], [len(c) for c in every.copies])
        np.testing.assert_array_equal(table.branch[mine], every.branch)
        assert table.warnings.get(i) == (every.warning or None)
        filled += every.route == FILLED_ROUTE
        for o in mine[table.success[mine]]:
            assert np.abs(fk_ref(table.q[o]) - poses[i])[:3].max() <= 1e-10
    assert filled >= 2 and not table.success[table.row == 7].any()
    assert table.success[table.row != 7].all()
    # a Generator seed: each target's seed drawn in target order, as the per-target loop draws them
    drawn = beekin.solve_all_batch(robot, poses=poses[:12], seed=np.random.default_rng(4), tol=1e-10, rot_tol=1e-10)
    loop = beekin.solve_all_batch(robot, poses=poses[:12], seed=np.random.default_rng(4), distinct_tol=1e-3,
                                  tol=1e-10, rot_tol=1e-10)  # (a solve_all option stated: the per-target loop)
    for name in ("row", "branch", "q", "position_error", "success", "copies", "fun"):
        np.testing.assert_array_equal(getattr(drawn, name), getattr(loop, name))
    assert drawn.warnings == loop.warnings
    # solve_batch: the polished branch nearest the middle, as solve gives it; where there is none, the
    # hybrid's answer from the target's own seed (as solve's fallback from that seed)
    batch = beekin.solve_batch(robot, poses=poses, solver="analytic", seed=3, workers=2, tol=1e-10, rot_tol=1e-10)
    seeds = kernel_seeds(3, len(poses))
    fallback = 0
    for i in range(len(poses)):
        single = ik.solve(poses[i], seed=3)
        if single.params["route"] == FALLBACK_ROUTE:
            fallback += 1
            single = get_solver("hybrid")().solve_seeded(ik.problem(poses[i]), int(seeds[i]))
        np.testing.assert_array_equal(batch.q[i], single.q)
        assert batch.position_error[i] == single.position_error and batch.success[i] == single.success
        if i != 7:
            assert np.abs(fk_ref(batch.q[i]) - poses[i])[:3].max() <= 1e-10
    assert fallback >= 1 and not batch.success[7]
