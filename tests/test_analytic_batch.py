"""The closed form through its one-call fast path, its compiled batches and the CLI's --all, against
the general route, EAIK and FK; and the numeric solve_all's spread search against a ground truth."""

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

import beekin
from beekin.cli import main
from beekin.exceptions import InvalidInputError
from beekin.kinematics.decompose import branch_distance, decompose
from beekin import solve_all, solve_all_batch

from test_analytic import _eaik_branches, _same_sets, _unique


def _kuka_like():
    d = np.deg2rad
    rows = [(-np.pi / 2, 0.025, 0.400, 0.0), (0.0, 0.455, 0.0, 0.0), (-np.pi / 2, 0.035, 0.0, 0.0),
            (np.pi / 2, 0.0, 0.420, 0.0), (-np.pi / 2, 0.0, 0.0, 0.0), (0.0, 0.0, 0.080, 0.0)]
    limits = d([(-170, 170), (-190, 45), (-120, 156), (-185, 185), (-120, 120), (-350, 350)])
    return beekin.from_dh(rows, convention="standard", limits=limits, name="kuka_like")


def _random_ur_like(seed):
    r = np.random.default_rng(seed)
    a = r.uniform(0.05, 0.5, 3)
    d = r.uniform(0.05, 0.3, 4)
    al = r.uniform(0.4, 2.7, 3) * r.choice([-1, 1], 3)
    rows = [(al[0], a[0], d[0], 0.0), (0.0, a[1], 0.0, 0.0), (0.0, a[2], 0.0, 0.0), (al[1], 0.0, d[1], 0.0),
            (al[2], 0.0, d[2], 0.0), (0.0, 0.0, d[3], 0.0)]
    return beekin.from_dh(rows, convention="standard", name="random_ur_like")


def _poses(robot, m, seed):
    rng = np.random.default_rng(seed)
    qs = robot.lower + rng.random((m, 6)) * (robot.upper - robot.lower)
    return qs, beekin.fk_batch(robot, qs)


@pytest.mark.parametrize("make", [_kuka_like, lambda: _random_ur_like(3)])
def test_solve_all_fast_path_equals_eaik_and_round_trips(make):
    robot = make()
    decompose(robot)
    qs, Ts = _poses(robot, 8, 1)
    for q, T in zip(qs, Ts):
        found = solve_all(robot, T[:3, 3].copy(), orientation=T[:3, :3].copy(), solver="analytic")
        ours = np.array([r.q for r in found])
        assert all(r.success for r in found) and found.complete
        for r in found:
            assert np.abs(beekin.fk(robot, r.q) - T).max() <= 1e-10
            assert r.position_error <= 1e-10 and r.orientation_error <= 1e-10
        assert branch_distance(robot, ours, q).min() < 1e-9  # the configuration the pose came from
        assert _same_sets(ours, _unique(_eaik_branches(robot, T)))


@pytest.mark.parametrize("name", ["ur5", "puma560"])
def test_fast_path_equals_the_general_route(name):
    robot = beekin.load_robot(name)
    qs, Ts = _poses(robot, 5, 2)
    rng = np.random.default_rng(0)
    for T in Ts:
        p, R = T[:3, 3].copy(), T[:3, :3].copy()
        x0 = robot.lower + rng.random(6) * (robot.upper - robot.lower)
        for kw in ({}, {"x0": x0}):
            fast = beekin.solve(robot, p, orientation=R, solver="analytic", **kw)
            general = beekin.solve(robot, p, orientation=R, solver="analytic", tool=np.zeros(3), **kw)  # no fast path
            np.testing.assert_array_equal(fast.q, general.q)
            assert (fast.success, fast.status, fast.message, fast.nfev) == (general.success, general.status,
                                                                             general.message, general.nfev)
            assert fast.fun == pytest.approx(general.fun, abs=1e-15)
        for kw in ({}, {"x0": x0}, {"max_solutions": 2}):
            fast = solve_all(robot, p, orientation=R, solver="analytic", **kw)
            general = solve_all(robot, p, orientation=R, solver="analytic", tool=np.zeros(3), **kw)
            assert (len(fast), fast.warning, fast.complete) == (len(general), general.warning, general.complete)
            np.testing.assert_array_equal([r.q for r in fast], [r.q for r in general])
            assert [len(c) for c in fast.copies] == [len(c) for c in general.copies]


def test_fast_path_refuses_bad_input_clearly():
    robot = beekin.load_robot("ur5")
    T = beekin.fk(robot, np.full(6, 0.3))
    with pytest.raises(InvalidInputError, match="rotation|orientation"):
        beekin.solve(robot, T[:3, 3].copy(), orientation=2.0 * T[:3, :3], solver="analytic")
    with pytest.raises(InvalidInputError):
        beekin.solve(robot, np.array([np.nan, 0.0, 0.0]), orientation=T[:3, :3].copy(), solver="analytic")
    with pytest.raises(InvalidInputError, match="x0"):
        solve_all(robot, T[:3, 3].copy(), orientation=T[:3, :3].copy(), solver="analytic", x0=np.zeros(5))
    far = beekin.solve(robot, np.array([5.0, 0.0, 0.0]), orientation=np.eye(3), solver="analytic")
    assert not far.success  # out of reach: reported, not a wrong answer


@pytest.mark.parametrize("name", ["ur5", "puma560"])
def test_batches_equal_the_per_target_calls(name):
    robot = beekin.load_robot(name)
    qs, Ts = _poses(robot, 40, 3)
    Ts[5, :3, 3] = [5.0, 0.0, 0.0]  # out of reach
    pos, rot = Ts[:, :3, 3].copy(), Ts[:, :3, :3].copy()
    batch = beekin.solve_batch(robot, pos, rot, solver="analytic", workers=2)
    table = solve_all_batch(robot, pos, rot, workers=2)
    assert table.complete and not batch.success[5]
    for i in range(len(pos)):
        one = beekin.solve(robot, pos[i], orientation=rot[i], solver="analytic")
        np.testing.assert_allclose(batch.q[i], one.q, atol=1e-12)
        assert batch.success[i] == one.success
        every = solve_all(robot, pos[i], orientation=rot[i], solver="analytic")
        mine = table.row == i
        assert mine.sum() == len(every)
        np.testing.assert_allclose(table.q[mine], [r.q for r in every], atol=1e-12)
        np.testing.assert_array_equal(table.success[mine], [r.success for r in every])
        np.testing.assert_array_equal(table.copies[mine], [len(c) for c in every.copies])
        np.testing.assert_array_equal(table.branch[mine], every.branch)


def test_cli_solve_batch_all_with_an_unreachable_row(tmp_path):
    robot = beekin.load_robot("puma560")
    qs, Ts = _poses(robot, 4, 4)
    Ts[2, :3, 3] = [3.0, 0.0, 0.0]
    quats = Rotation.from_matrix(Ts[:, :3, :3]).as_quat(scalar_first=True)
    frame = pd.DataFrame({"x": Ts[:, 0, 3], "y": Ts[:, 1, 3], "z": Ts[:, 2, 3], "qw": quats[:, 0],
                          "qx": quats[:, 1], "qy": quats[:, 2], "qz": quats[:, 3]})
    frame.to_csv(tmp_path / "t.csv", index=False)
    rc = main(["solve-batch", "puma560", "--targets", str(tmp_path / "t.csv"), "--out", str(tmp_path / "o.csv"),
               "--solver", "analytic", "--all"])
    assert rc == 1  # a row was not reached
    out = pd.read_csv(tmp_path / "o.csv")
    for i in range(4):
        ref = solve_all(robot, frame.loc[i, ["x", "y", "z"]].to_numpy(float), orientation=quats[i], quat_order="wxyz", solver="analytic")
        mine = out[out["row"] == i]
        assert len(mine) == len(ref)
        np.testing.assert_allclose(mine[list(robot.joint_names)].to_numpy(), [r.q for r in ref], atol=1e-9)
        assert list(mine["success"]) == [r.success for r in ref]


def test_numeric_solve_all_finds_the_branches_of_a_ground_truth():
    # Ground truth: the union of two LM descents from each of 3000 uniform random starts, one
    # clipped at the limits (as beekin.solve runs LM) and one through the limits that span a turn
    # (as the spread search runs it); solve_all, from its own Sobol starts and stopping rule, must
    # list every branch of it, each once, FK-checked and within the limits.
    from beekin._kernels.multistart import distinct_rows
    from beekin.solvers.branches import SPREAD_FIRST, SPREAD_STARTS, spread_joints
    from beekin.problem import IKProblem
    from beekin.solvers import get_solver

    rows = [(0.3, 0.1, 0.2, 0), (1.1, 0.4, 0.05, 0), (-0.7, 0.3, 0.1, 0), (0.9, 0.05, 0.3, 0), (-1.2, 0.1, 0.02, 0),
            (0.5, 0.07, 0.1, 0)]
    robot = beekin.from_dh(rows)  # no closed form; limits +-pi
    opened, same = spread_joints(robot)
    assert opened.all()
    hybrid = get_solver("hybrid")()
    rng = np.random.default_rng(2)
    for _ in range(3):
        T = beekin.fk(robot, robot.lower + rng.random(6) * (robot.upper - robot.lower))
        problem = IKProblem.create(robot, T[:3, 3], orientation=T[:3, :3])
        unit = rng.random((3000, 6))
        clipped, ok, _ = hybrid.branch_search(problem, robot.lower + unit * (robot.upper - robot.lower))
        through, ran, _, _ = hybrid.spread_search(problem, unit, np.zeros(6), 3000, opened, same, 1e-3)
        assert ran == 3000
        ends = np.concatenate([through, clipped[ok]])
        keep = np.empty(len(ends), dtype=np.int64)
        truth = ends[keep[:distinct_rows(ends, np.ones(len(ends), dtype=bool), same, 1e-3, keep)]]
        assert len(truth) >= 1
        found = solve_all(robot, T[:3, 3], orientation=T[:3, :3], solver="hybrid", seed=0)
        assert SPREAD_FIRST <= found.starts <= SPREAD_STARTS
        ours = np.array([r.q for r in found])
        assert all(r.success for r in found) and not found.complete
        for r in found:
            assert np.abs(beekin.fk(robot, r.q) - T).max() <= 1e-5
            assert np.all(r.q >= robot.lower) and np.all(r.q <= robot.upper)
        for g in truth:
            d = np.abs((ours - g + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
            assert d.min() <= 1e-3
        d = np.array([[branch_distance(robot, a, b) for b in ours] for a in ours])
        assert np.all(d[~np.eye(len(ours), dtype=bool)] > 1e-3)  # one entry per branch


def test_numeric_solve_all_keeps_limits_narrower_than_a_turn():
    # Joints whose limits span less than a turn are clipped, not descended through: every answer
    # stays inside them, and the configuration the pose came from is found.
    rows = [(0.3, 0.1, 0.2, 0), (1.1, 0.4, 0.05, 0), (-0.7, 0.3, 0.1, 0), (0.9, 0.05, 0.3, 0), (-1.2, 0.1, 0.02, 0),
            (0.5, 0.07, 0.1, 0)]
    limits = [(-2.0, 2.5), (-np.pi, np.pi), (-1.5, 2.8), (-np.pi, np.pi), (-2.9, 1.0), (-4.0, 4.0)]
    robot = beekin.from_dh(rows, limits=limits)
    from beekin.solvers.branches import spread_joints

    opened, same = spread_joints(robot)
    assert list(opened) == [False, True, False, True, False, True]
    q = np.array([1.9, -2.8, 2.5, 3.0, -2.5, 3.5])
    T = beekin.fk(robot, q)
    found = solve_all(robot, T[:3, 3], orientation=T[:3, :3], seed=4)
    assert found.starts >= 1
    for r in found:
        assert r.success and np.abs(beekin.fk(robot, r.q) - T).max() <= 1e-5
        assert np.all(r.q >= robot.lower) and np.all(r.q <= robot.upper)
    assert min(branch_distance(robot, r.q, q) for r in found) <= 1e-5


def test_numeric_solve_all_runs_the_starts_asked_and_says_so():
    rows = [(0.3, 0.1, 0.2, 0), (1.1, 0.4, 0.05, 0), (-0.7, 0.3, 0.1, 0), (0.9, 0.05, 0.3, 0), (-1.2, 0.1, 0.02, 0),
            (0.5, 0.07, 0.1, 0)]
    from beekin.solvers.branches import SPREAD_FIRST

    robot = beekin.from_dh(rows)
    T = beekin.fk(robot, np.array([0.4, -1.0, 2.0, 0.3, -0.6, 1.1]))
    few = solve_all(robot, T[:3, 3], orientation=T[:3, :3], seed=1, starts=3)
    assert few.starts == 3 and all(r.success for r in few)
    assert few.warning is None or "starts=3 reached while still finding new branches" in few.warning
    again = solve_all(robot, T[:3, 3], orientation=T[:3, :3], seed=1, starts=3)
    np.testing.assert_array_equal([r.q for r in few], [r.q for r in again])  # the seed fixes the list
    many = solve_all(robot, T[:3, 3], orientation=T[:3, :3], seed=1)
    assert many.starts >= SPREAD_FIRST and len(many) >= len(few)
    for r in few:  # each branch the first 3 starts list is one of the longer search's
        assert np.abs(beekin.fk(robot, r.q) - T).max() <= 1e-5
        assert min(branch_distance(robot, m.q, r.q) for m in many) <= 1e-3


def test_numeric_solve_all_of_an_unreachable_pose_stops_and_fails():
    from beekin.solvers.branches import SPREAD_FIRST

    rows = [(0.3, 0.1, 0.2, 0), (1.1, 0.4, 0.05, 0), (-0.7, 0.3, 0.1, 0), (0.9, 0.05, 0.3, 0), (-1.2, 0.1, 0.02, 0),
            (0.5, 0.07, 0.1, 0)]
    robot = beekin.from_dh(rows)
    T = beekin.fk(robot, np.zeros(6))
    far = T[:3, 3] * (3.0 / np.linalg.norm(T[:3, 3]))  # 3 m away: the arm reaches about 1.5 m
    found = solve_all(robot, far, orientation=T[:3, :3], seed=0)
    assert found.starts == 4 * SPREAD_FIRST  # no descent succeeded: the search gave up
    assert len(found) == 1 and not found[0].success and found[0].position_error > 1.0


@pytest.mark.parametrize("tol", [1e-6, 1e-30])  # 1e-30: every branch misses (its message, status)
def test_fast_path_results_read_print_copy_and_pickle_as_the_general_routes(tol):
    import copy
    import dataclasses
    import pickle

    robot = beekin.load_robot("ur5")
    T = beekin.fk(robot, np.array([0.3, -1.1, 1.4, -0.6, 0.9, 0.2]))
    p, R = T[:3, 3].copy(), T[:3, :3].copy()
    fast = solve_all(robot, p, orientation=R, solver="analytic", tol=tol)
    general = solve_all(robot, p, orientation=R, solver="analytic", tol=tol, tool=np.zeros(3))  # no fast path
    assert fast[0].message == general[0].message  # read first, before any other field
    assert [r.success for r in fast] == [r.success for r in general] and fast[0].success == (tol > 1e-20)
    for name in ("branch", "complete", "warning", "sweep", "sample", "starts"):
        assert getattr(fast, name) == getattr(general, name), name
    assert [c.shape for c in fast.copies] == [c.shape for c in general.copies]
    back = pickle.loads(pickle.dumps(fast))  # the list, its attributes and its robot
    assert type(back) is type(fast) and back.branch == fast.branch and back.warning == fast.warning
    np.testing.assert_array_equal([r.q for r in back], [r.q for r in fast])
    assert [c.shape for c in back.copies] == [c.shape for c in fast.copies]
    for a, b in zip(fast, general):
        assert isinstance(a, beekin.IKResult)
        da, db = a.to_dict(history=True), b.to_dict(history=True)
        for d in (da, db):
            d.pop("time_s")
        assert da.keys() == db.keys()
        for key in da:
            if key in ("q", "history", "position_error", "orientation_error"):
                np.testing.assert_allclose(da[key], db[key], atol=1e-14)
            else:
                assert da[key] == db[key], key
        assert repr(a).startswith("IKResult(q=array(")
        for c in (pickle.loads(pickle.dumps(a)), copy.deepcopy(a), dataclasses.replace(a)):
            assert type(c) is beekin.IKResult or isinstance(c, beekin.IKResult)
            np.testing.assert_array_equal(c.q, a.q)
            assert (c.success, c.message, c.fun) == (a.success, a.message, a.fun)
        with pytest.raises(dataclasses.FrozenInstanceError):
            a.q = np.zeros(6)
    one = beekin.solve(robot, p, orientation=R, solver="analytic", tol=tol)
    ref = beekin.solve(robot, p, orientation=R, solver="analytic", tol=tol, tool=np.zeros(3))
    assert (one.status, one.message, one.success) == (ref.status, ref.message, ref.success)
    assert one.robot == "ur5" and one.min_clearance is None and one.params == ref.params and one.history.shape == (1,)
    assert pickle.loads(pickle.dumps(one)).to_dict() == one.to_dict()


def test_a_nearly_ideal_model_is_polished_to_rounding():
    # alpha written to 7 digits: the closed form of the ideal geometry misses by ~1e-8, Newton steps
    # (damped, on the 6x6 Jacobian) take every branch to the FK check's 1e-10
    a = 1.5707963
    rows = [(a, 0.0, 0.6718, 0.0), (0.0, 0.4318, 0.0, 0.0), (-a, 0.0203, 0.15005, 0.0), (a, 0.0, 0.4318, 0.0),
            (-a, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)]
    robot = beekin.from_dh(rows, convention="standard", name="near_ideal")
    qs, Ts = _poses(robot, 6, 5)
    for q, T in zip(qs, Ts):
        found = solve_all(robot, T[:3, 3].copy(), orientation=T[:3, :3].copy(), solver="analytic")
        ours = np.array([r.q for r in found])
        assert found.complete and len(found) >= 2
        for r in found:
            assert r.success and np.abs(beekin.fk(robot, r.q) - T).max() <= 1e-10
        assert branch_distance(robot, ours, q).min() < 1e-8
