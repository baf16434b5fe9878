"""solve_all(..., free_joint=k, samples=m) on 7-joint arms: one joint swept, the other six solved at
every sample (closed form where the locked chain decomposes, checked against EAIK; warm-started
Newton otherwise), every sample FK-checked, branches continuous and in sweep order; the CLI."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import beekin
from beekin.cli import main
from beekin.exceptions import BeekinError
from beekin.kinematics.decompose import joint_frames
from beekin.solvers.redundant import locked_frames


def _pose(robot, seed):
    rng = np.random.default_rng(seed)
    q = robot.lower + (0.2 + 0.6 * rng.random(robot.dof)) * (robot.upper - robot.lower)
    return q, beekin.fk(robot, q)


def _check_sweep(robot, q, T, sols, k, m):
    assert sols.sweep is not None and sols.sweep.free_joint == k and len(sols.sweep.values) == m
    assert f"joint {k} swept over" in sols.warning and f"{m} samples" in sols.warning
    values = sols.sweep.values
    for r, s in zip(sols, sols.sample):
        assert r.success
        assert np.abs(beekin.fk(robot, r.q) - T).max() <= 1e-9
        assert r.q[k] == pytest.approx(values[s], abs=1e-12)
        assert np.all(r.q >= robot.lower) and np.all(r.q <= robot.upper)
    # the entries of one branch are consecutive and in sweep order
    branch = np.array(sols.branch)
    sample = np.array(sols.sample)
    assert np.all(np.diff(branch) >= 0)
    steps = []
    for b in np.unique(branch):
        idx = sample[branch == b]
        assert np.all(np.diff(idx) >= 1)
        qs = np.array([sols[i].q for i in np.flatnonzero(branch == b)])
        if len(qs) > 1:
            steps.append(float(np.abs(np.diff(qs, axis=0)).max()))
    # the configuration the pose came from lies on a branch: near it at the nearest sample with
    # solutions (the family may end between samples)
    populated = np.unique(sample)
    j = int(populated[np.argmin(np.abs(values[populated] - q[k]))])
    near = min(np.abs(sols[i].q - q).max() for i in range(len(sols)) if sols.sample[i] == j)
    return max(steps), near, max(np.bincount(branch))


def test_iiwa_sweep_of_joint_3_is_closed_form_and_continuous():
    robot = beekin.load_robot("iiwa14")
    q, T = _pose(robot, 0)
    sols = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], free_joint=2, samples=120)
    assert sols.sweep.method.startswith("closed form")
    step, near, longest = _check_sweep(robot, q, T, sols, 2, 120)
    assert step <= 0.25  # ~ 5 sample spacings: no branch jumps
    assert near <= 0.05
    assert longest >= 40


def test_a_locked_sample_matches_eaik():
    eaik = pytest.importorskip("eaik.IK_Homogeneous")
    robot = beekin.load_robot("iiwa14")
    q, T = _pose(robot, 1)
    sols = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], free_joint=2, samples=9)
    j = 4
    v = sols.sweep.values[j]
    frames, tool = locked_frames(*joint_frames(robot), 0, 2, v)
    ref = eaik.HomogeneousRobot(np.array(list(frames) + [tool])).IK(T)
    keep = [0, 1, 3, 4, 5, 6]
    theirs = []
    for s in np.atleast_2d(ref.Q):
        full = np.insert(s, 2, v)
        full = (full - robot.lower) % (2 * np.pi) + robot.lower
        if np.all(full <= robot.upper) and np.abs(beekin.fk(robot, full) - T).max() < 1e-8:
            if all(np.abs(full - t).max() > 1e-6 for t in theirs):
                theirs.append(full)
    ours = [r.q for r, s in zip(sols, sols.sample) if s == j]
    assert len(ours) == len(theirs) >= 1
    for t in theirs:
        assert min(np.abs(o - t)[keep].max() for o in ours) < 1e-6


def test_panda_sweep_of_joint_7_is_solved_from_the_tool_back():
    robot = beekin.load_robot("panda")
    q, T = _pose(robot, 2)
    sols = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], free_joint=6, samples=150)
    assert sols.sweep.method.startswith("closed form") and "tool back" in sols.sweep.method
    step, near, longest = _check_sweep(robot, q, T, sols, 6, 150)
    assert step <= 0.5 and near <= 0.05 and longest >= 20


def test_panda_sweep_of_joint_3_uses_the_one_dimensional_search():
    robot = beekin.load_robot("panda")
    q, T = _pose(robot, 3)
    sols = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], free_joint=2, samples=60)
    assert sols.sweep.method.startswith("1-D search")
    _, near, _ = _check_sweep(robot, q, T, sols, 2, 60)
    assert near <= 0.3  # samples 0.1 rad apart


def test_a_sweep_without_a_closed_form_is_solved_numerically():
    rng = np.random.default_rng(5)
    rows = [(rng.uniform(-1.4, 1.4), rng.uniform(.05, .2), rng.uniform(.05, .2), 0) for _ in range(7)]
    robot = beekin.from_dh(rows, limits=[(-2.5, 2.5)] * 7, name="offset7")
    q, T = _pose(robot, 6)
    sols = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], free_joint=3, samples=12, seed=1)
    assert sols.sweep.method.startswith("numerical")
    assert len(sols) >= 1
    _check_sweep(robot, q, T, sols, 3, 12)


@pytest.mark.parametrize("name, kwargs, match", [
    ("ur5", {"free_joint": 1}, "7 joints"),
    ("iiwa14", {"free_joint": 7}, "joint index 0..6"),
    ("iiwa14", {"free_joint": 2, "samples": 1}, "samples must be between 2 and 20,000"),
    ("iiwa14", {"free_joint": 2.5}, "joint index"),
])
def test_bad_sweeps_are_refused(name, kwargs, match):
    robot = beekin.load_robot(name)
    T = beekin.fk(robot, np.zeros(robot.dof))
    with pytest.raises(BeekinError, match=match):
        beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], **kwargs)
    with pytest.raises(BeekinError, match="full pose"):
        beekin.solve_all(beekin.load_robot("iiwa14"), T[:3, 3], free_joint=2)


def test_cli_free_joint(capsys):
    robot = beekin.load_robot("iiwa14")
    q, T = _pose(robot, 4)
    quat = Rotation.from_matrix(T[:3, :3]).as_quat(scalar_first=True)
    args = ["solve", "iiwa14", "--position", *map(str, T[:3, 3]), "--quat", *map(str, quat), "--quat-order", "wxyz"]
    assert main(args + ["--free-joint", "2", "--samples", "10", "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out and all(item["success"] for item in out)
    assert {"branch", "sample"} <= set(out[0]) and "joint 2 swept over" in captured.err
    assert main(args + ["--free-joint", "9"]) == 2
    assert "free_joint" in capsys.readouterr().err


@pytest.mark.parametrize("name, k", [("iiwa14", 2), ("panda", 6), ("panda", 2), ("iiwa14", 1)])
def test_the_followed_decomposition_solves_as_a_fresh_classification(name, k):
    # The decomposition found at the first sample and carried along the sweep gives, at every
    # sample where it holds, the branches of the chain classified afresh there (within 1e-7 rad);
    # where the first sample's coincidences do not hold (iiwa14 joint 2 locked at its limit) it
    # holds nowhere else and every sample is classified afresh.
    from beekin.kinematics.decompose import decompose_frames
    from beekin.solvers.analytic import kernel_args, solve_with
    from beekin.solvers.redundant import _Followed, locked_all, packed_all, sweep_values

    robot = beekin.load_robot(name)
    frames, tool = joint_frames(robot)
    values = sweep_values(robot, k, 12)
    F, tools = locked_all(frames, tool, int(robot.joint_types[k]), k, values)
    pres, tips = packed_all(F, tools)
    for j, v in enumerate(values):  # the batched locked chains are locked_frames' one by one
        f, t = locked_frames(frames, tool, int(robot.joint_types[k]), k, float(v))
        np.testing.assert_allclose(F[j], f, atol=1e-12)
        np.testing.assert_allclose(tools[j], t, atol=1e-12)
    keep = [j for j in range(7) if j != k]
    lower, upper = np.ascontiguousarray(robot.lower[keep]), np.ascontiguousarray(robot.upper[keep])
    types = np.ascontiguousarray(np.asarray(robot.joint_types)[keep])
    followed = _Followed.of(decompose_frames(name, F[0], tools[0]), F, tools, pres, tips, lower, upper, types)
    assert followed is not None and followed.ok[0]
    assert followed.ok.sum() == (1 if (name, k) == ("iiwa14", 1) else len(values))
    rng = np.random.default_rng(k)
    compared = 0
    for j in np.flatnonzero(followed.ok):
        q = robot.lower + (0.1 + 0.8 * rng.random(7)) * (robot.upper - robot.lower)
        q[k] = values[j]
        T = beekin.fk(robot, q)
        mine = solve_with(followed.args(j), T)
        fresh = solve_with(kernel_args(decompose_frames(name, F[j], tools[j]), lower, upper, pres[j], tips[j], types),
                           T)
        assert len(mine) == len(fresh)
        if len(mine):
            np.testing.assert_allclose(np.sort(mine, axis=0), np.sort(fresh, axis=0), atol=1e-7)
            compared += 1
    assert compared >= 1


def test_a_sweep_beyond_its_stated_sample_count_is_refused_at_once():
    import time

    panda = beekin.load_robot("panda")
    T = beekin.fk(panda, 0.5 * (panda.lower + panda.upper))
    start = time.perf_counter()
    with pytest.raises(beekin.InvalidParameterError, match="between 2 and 20,000"):
        beekin.solve_all(panda, T, free_joint=2, samples=10**7)
    assert time.perf_counter() - start < 5.0
