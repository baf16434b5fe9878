"""plan_path: paths planned across every solution. Known continuous joint trajectories recovered,
forced switches reported where they happen, continuous joints unwrapped, the bounds' and times'
errors, and the jump solve_path takes where plan_path plans around it."""

import dataclasses

import numpy as np
import pytest

import beekin
from beekin.exceptions import InvalidInputError


def trajectory(start, end, m, wobble=0.0):
    """A smooth joint trajectory (m, n) [rad] from start to end, a sine of `wobble` [rad] on top."""
    t = np.linspace(0.0, 1.0, m)[:, None]
    return (1 - t) * np.asarray(start) + t * np.asarray(end) + wobble * np.sin(np.pi * t)


UR5_A = np.array([0.3, -1.3, 1.5, -0.6, 1.0, 0.2])
UR5_B = np.array([0.9, -1.0, 1.1, -0.2, 1.3, 1.4])
PUMA_A = np.array([0.3, -0.6, 0.9, 0.2, 0.5, 0.1])
PUMA_B = np.array([0.8, -0.3, 0.5, 0.7, 0.9, -0.6])


def largest_step(q):
    return np.abs(np.diff(q, axis=0)).max()


@pytest.mark.parametrize("name, a, b", [("ur5", UR5_A, UR5_B), ("puma560", PUMA_A, PUMA_B)])
def test_a_known_continuous_trajectory_is_recovered_without_a_jump(name, a, b):
    robot = beekin.load_robot(name)
    q = trajectory(a, b, 60, wobble=0.2)
    poses = beekin.fk_batch(robot, q)
    bound = 1.5 * largest_step(q)
    plan = beekin.plan_path(robot, poses=poses, q0=q[0], max_step=bound)
    assert plan.success and plan.switches == [] and plan.unreachable == ()
    np.testing.assert_allclose(plan.q, q, atol=1e-6)
    assert plan.steps.max() <= bound
    np.testing.assert_allclose(beekin.fk_batch(robot, plan.q), poses, atol=1e-9)
    assert plan.checked == len(q) - 1 and plan.rejected == 0
    # without q0 the plan starts on any branch, still the least travel: no more than the trajectory's
    free = beekin.plan_path(robot, poses=poses, max_step=bound)
    assert free.success and free.travel <= np.abs(np.diff(q, axis=0)).sum() + 1e-6
    np.testing.assert_allclose(beekin.fk_batch(robot, free.q), poses, atol=1e-9)


def test_a_path_that_forces_one_switch_reports_exactly_one_at_the_right_pose():
    robot = beekin.load_robot("ur5")
    first = trajectory(UR5_A, UR5_B, 20)
    second = trajectory(UR5_B + [1.0, 0.5, -0.6, 0.4, -0.5, 0.8], UR5_B + [1.2, 0.6, -0.7, 0.5, -0.4, 1.0], 15)
    q = np.vstack([first, second])  # the poses jump between pose 19 and pose 20
    bound = 0.2
    plan = beekin.plan_path(robot, poses=beekin.fk_batch(robot, q), q0=q[0], max_step=bound)
    assert not plan.success
    assert len(plan.switches) == 1
    switch = plan.switches[0]
    assert switch.index == 20 and switch.reason == "bound"
    assert switch.size > bound and switch.size == pytest.approx(plan.steps[19])
    assert switch.joints and all(abs(plan.q[20, j] - plan.q[19, j]) > bound for j in switch.joints)
    other = np.delete(plan.steps, 19)
    assert other.max() <= bound


def test_times_and_joint_speeds_bound_each_step():
    robot = beekin.load_robot("ur5")
    q = trajectory(UR5_A, UR5_B, 30)
    times = np.linspace(0.0, 2.9, 30)  # 0.1 s a step
    speed = np.abs(np.diff(q, axis=0)).max(axis=0) / 0.1 * 1.2 + 1e-3
    ik = beekin.IK(robot)
    plan = ik.plan_path(poses=beekin.fk_batch(robot, q), q0=q[0], times=times, max_joint_speed=speed)
    assert plan.success
    np.testing.assert_allclose(plan.bound, np.broadcast_to(0.1 * speed, (29, 6)), rtol=1e-12)
    assert np.all(np.abs(np.diff(plan.q, axis=0)) <= plan.bound)
    # a speed 20 times too slow for the path: every step is a switch
    slow = ik.plan_path(poses=beekin.fk_batch(robot, q), q0=q[0], times=times, max_joint_speed=speed / 20)
    assert not slow.success and len(slow.switches) >= 1


@pytest.mark.parametrize("options, message", [
    ({"max_step": 0.0}, "a bound of 0 allows no motion"),
    ({"max_step": -0.1}, "must be > 0"),
    ({"max_joint_speed": 0.0, "times": np.arange(5.0)}, "a bound of 0 allows no motion"),
    ({"max_joint_speed": [1.0, 1.0, 0.0, 1.0, 1.0, 1.0], "times": np.arange(5.0)}, "a bound of 0"),
    ({"max_joint_speed": -1.0, "times": np.arange(5.0)}, "must be > 0"),
    ({"max_joint_speed": [1.0, 2.0], "times": np.arange(5.0)}, "one per joint"),
    ({"max_joint_speed": 1.0, "times": [0.0, 1.0, 1.0, 2.0, 3.0]}, r"strictly increasing; times\[2\]"),
    ({"max_joint_speed": 1.0, "times": [0.0, 2.0, 1.0, 3.0, 4.0]}, "strictly increasing"),
    ({"max_joint_speed": 1.0, "times": np.arange(4.0)}, r"one entry per pose \(5\)"),
    ({"max_joint_speed": 1.0, "times": [0.0, 1.0, np.nan, 3.0, 4.0]}, "finite"),
    ({"max_joint_speed": 1.0}, "needs times"),
    ({"times": np.arange(5.0)}, "only with max_joint_speed"),
    ({"weights": [1.0, 1.0, -1.0, 1.0, 1.0, 1.0]}, "weights must be >= 0"),
    ({"check_depth": -1}, "check_depth"),
])
def test_bad_bounds_and_times_get_one_line_errors(options, message):
    robot = beekin.load_robot("ur5")
    poses = beekin.fk_batch(robot, trajectory(UR5_A, UR5_B, 5))
    with pytest.raises(InvalidInputError, match=message) as info:
        beekin.plan_path(robot, poses=poses, **options)
    assert "\n" not in str(info.value)


def test_continuous_joints_are_unwrapped_across_pi():
    ur5 = beekin.load_robot("ur5")
    robot = dataclasses.replace(ur5, name="ur5_continuous", lower=np.full(6, -np.pi), upper=np.full(6, np.pi),
                                continuous=np.ones(6, dtype=bool))
    q = trajectory([0.3, -1.3, 1.5, -0.6, 1.0, 2.6], [0.6, -1.1, 1.3, -0.4, 1.2, 4.1], 40)  # joint 6 past pi
    poses = beekin.fk_batch(robot, q)
    plan = beekin.plan_path(robot, poses=poses, q0=q[0], max_step=0.2)
    assert plan.success
    np.testing.assert_allclose(plan.q, q, atol=1e-6)  # 2.6 -> 4.1 rad, not wrapped back to -pi
    assert plan.q[:, 5].max() > np.pi and np.all(np.diff(plan.q[:, 5]) > 0)
    np.testing.assert_allclose(beekin.fk_batch(robot, plan.q), poses, atol=1e-9)


def test_plan_path_keeps_clear_of_the_jump_solve_path_takes_at_a_wide_joints_limit():
    """Joint 6 travels 7 rad inside its +-2 pi limits: only a copy that starts low enough gets
    there. solve_path's first answer takes a copy near the middle and must jump at the limit;
    plan_path sees the whole path and starts on a branch and copy that make it."""
    robot = beekin.load_robot("ur5")
    q = trajectory([0.3, -1.3, 1.5, -0.6, 1.0, -6.0], [0.7, -1.0, 1.0, -0.3, 1.2, 1.0], 80)
    poses = beekin.fk_batch(robot, q)
    bound = 2 * largest_step(q)
    followed = beekin.solve_path(robot, poses=poses, max_step=bound)
    assert np.count_nonzero(followed.steps > bound) >= 1  # the warm-started path jumps
    plan = beekin.plan_path(robot, poses=poses, max_step=bound)
    assert plan.success and plan.steps.max() <= bound
    assert np.ptp(plan.q[:, 5]) > 2 * np.pi  # the whole 7 rad, in one sweep
    np.testing.assert_allclose(beekin.fk_batch(robot, plan.q), poses, atol=1e-9)


def test_a_line_through_the_wrist_singularity():
    """A straight line whose wrist angle (joint 5) crosses 0: solve_path warm-started from q0
    steps above the bound there; plan_path from the same q0 has fewer switches (each listed),
    and its joints reach every pose."""
    from scipy.spatial.transform import Rotation, Slerp

    robot = beekin.load_robot("ur5")
    qa = np.array([0.2, -1.2, 1.4, -0.3, 0.25, 0.4])
    qb = np.array([0.5, -1.0, 1.2, -0.1, -0.25, 0.6])
    Ta, Tb = beekin.fk(robot, qa), beekin.fk(robot, qb)
    s = np.linspace(0.0, 1.0, 60)
    positions = (1 - s)[:, None] * Ta[:3, 3] + s[:, None] * Tb[:3, 3]
    rotations = Slerp([0, 1], Rotation.from_matrix([Ta[:3, :3], Tb[:3, :3]]))(s).as_matrix()
    bound = 0.1
    followed = beekin.solve_path(robot, positions, rotations, q0=qa, max_step=bound)
    jumps = np.count_nonzero(followed.steps > bound)
    plan = beekin.plan_path(robot, positions, rotations, q0=qa, max_step=bound)
    assert jumps >= 2 and 1 <= len(plan.switches) < jumps
    over = np.flatnonzero(np.r_[np.abs(plan.q[0] - qa).max(), plan.steps] > bound)
    assert sorted(plan.switch_indices) == over.tolist()
    poses = beekin.fk_batch(robot, plan.q)
    np.testing.assert_allclose(poses[:, :3, 3], positions, atol=1e-9)
    np.testing.assert_allclose(poses[:, :3, :3], rotations, atol=1e-9)


def test_poses_near_the_wrist_singularity_are_flagged():
    """Joint 5 of the UR5 crosses 0 (its wrist singularity, where axes 4 and 6 line up): the
    poses with small |q5| are flagged, those far from it are not."""
    robot = beekin.load_robot("ur5")
    q = trajectory([0.2, -1.2, 1.4, -0.3, 0.4, 0.4], [0.5, -1.0, 1.2, -0.1, -0.4, 0.6], 41)
    plan = beekin.plan_path(robot, poses=beekin.fk_batch(robot, q), q0=q[0], check_depth=0, singular_tol=0.02)
    np.testing.assert_allclose(plan.q, q, atol=1e-6)
    assert plan.singular[20] and plan.sigma_min[20] < 1e-6  # q5 = 0 exactly
    assert not plan.singular[np.abs(q[:, 4]) > 0.2].any()
    assert np.all(plan.sigma_min[plan.singular] < 0.02)


def test_csv_and_frame_carry_the_joint_names(tmp_path):
    robot = beekin.load_robot("puma560")
    q = trajectory(PUMA_A, PUMA_B, 8)
    plan = beekin.IK(robot).plan_path(poses=beekin.fk_batch(robot, q), q0=q[0], max_step=0.3)
    path = tmp_path / "plan.csv"
    plan.to_csv(path)
    lines = path.read_text().splitlines()
    assert lines[0].split(",") == ["pose", *robot.joint_names, "step", "switch", "singular", "sigma_min"]
    assert len(lines) == 1 + len(q)
    np.testing.assert_allclose(np.loadtxt(path, delimiter=",", skiprows=1, usecols=range(1, 7)), plan.q, rtol=0,
                               atol=1e-15)
    frame = plan.to_frame()
    assert list(frame.columns)[1:7] == list(robot.joint_names)


def test_a_seven_joint_arm_plans_over_its_self_motion_samples():
    robot = beekin.load_robot("panda")
    middle = 0.5 * (robot.lower + robot.upper)
    q = trajectory(middle + 0.1, middle + [0.2, 0.15, 0.05, 0.1, 0.1, 0.2, 0.1], 6)
    poses = beekin.fk_batch(robot, q)
    plan = beekin.plan_path(robot, poses=poses, max_step=0.3, samples=24)
    assert plan.success
    np.testing.assert_allclose(beekin.fk_batch(robot, plan.q), poses, atol=1e-8)
    assert np.all((plan.q >= robot.lower - 1e-12) & (plan.q <= robot.upper + 1e-12))


def _pose_table(robot, q, path):
    """A target table (x, y, z, qw, qx, qy, qz, t) of the poses at q (m, n), written to path."""
    import pandas as pd
    from scipy.spatial.transform import Rotation

    poses = beekin.fk_batch(robot, q)
    quat = Rotation.from_matrix(poses[:, :3, :3]).as_quat()  # x, y, z, w
    pd.DataFrame({"x": poses[:, 0, 3], "y": poses[:, 1, 3], "z": poses[:, 2, 3], "qw": quat[:, 3],
                  "qx": quat[:, 0], "qy": quat[:, 1], "qz": quat[:, 2],
                  "t": np.arange(len(q)) * 0.1}).to_csv(path, index=False)
    return poses


def test_cli_solve_path_plan_writes_the_joint_table(tmp_path, capsys):
    import json

    import pandas as pd

    from beekin.cli import main

    robot = beekin.load_robot("ur5")
    q = trajectory(UR5_A, UR5_B, 25)
    src, out = tmp_path / "t.csv", tmp_path / "plan.csv"
    poses = _pose_table(robot, q, src)
    code = main(["solve-path", "ur5", "--targets", str(src), "--out", str(out), "--plan", "--max-joint-speed", "1.0",
                 "--time-column", "t", "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["ok"] and summary["switches"] == [] and summary["poses"] == 25
    table = pd.read_csv(out)
    plan_q = table[list(robot.joint_names)].to_numpy()
    np.testing.assert_allclose(beekin.fk_batch(robot, plan_q), poses, atol=1e-9)
    assert table["success"].all() and not table["switch"].any()
    assert np.abs(np.diff(plan_q, axis=0)).max() <= 0.1 + 1e-12  # 1 rad/s over 0.1 s
    # the same path at a tenth of the speed: exit 1, the switches listed with their rows
    code = main(["solve-path", "ur5", "--targets", str(src), "--out", str(out), "--plan", "--max-joint-speed", "0.1",
                 "--time-column", "t", "--json"])
    slow = json.loads(capsys.readouterr().out)
    assert code == 1 and not slow["ok"] and slow["switches"]
    assert pd.read_csv(out)["switch"].sum() == len(slow["switches"])


@pytest.mark.parametrize("extra, message", [
    (["--max-joint-speed", "0", "--time-column", "t"], "a bound of 0"),
    (["--max-joint-speed", "1", "--time-column", "nope"], "no column 'nope'"),
    (["--max-joint-speed", "1"], "needs times"),
    (["--max-step", "-1"], "must be > 0"),
])
def test_cli_solve_path_plan_refuses_bad_input_with_exit_2(tmp_path, capsys, extra, message):
    from beekin.cli import main

    src = tmp_path / "t.csv"
    _pose_table(beekin.load_robot("ur5"), trajectory(UR5_A, UR5_B, 5), src)
    code = main(["solve-path", "ur5", "--targets", str(src), "--out", str(tmp_path / "p.csv"), "--plan", *extra])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err
    assert not (tmp_path / "p.csv").exists()


def explicit_programme(robot, layers, q0, bound):
    """The numpy reference: every node (each solution's in-limit 2 pi copies) against every node
    of the layer before, lexicographic (steps above `bound`, then travel sum |dq|)."""
    from beekin.kinematics.decompose import turn_copies

    nodes = [np.vstack([turn_copies(robot, b) for b in layer]) for layer in layers]
    d = np.abs(nodes[0] - q0)
    S, C = (d.max(axis=1) > bound).astype(float), d.sum(axis=1)
    for prev, cur in zip(nodes[:-1], nodes[1:]):
        d = np.abs(cur[:, None, :] - prev[None, :, :])
        s_c = S[None, :] + (d.max(axis=2) > bound)
        c_c = C[None, :] + d.sum(axis=2)
        best = s_c.min(axis=1)
        S, C = best, np.where(s_c == best[:, None], c_c, np.inf).min(axis=1)
    return int(S.min()), float(C[S == S.min()].min())


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_programme_equals_the_explicit_one_on_random_layers(seed):
    """Random solution sets on the UR5's +-2 pi joints (so every joint has copies), random bounds:
    the plan's switches and travel equal the explicit all-pairs programme's."""
    from beekin.planning import _expand, _programme

    robot = beekin.load_robot("ur5")
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.normal(0.0, 0.15, (12, 6)), axis=0) + rng.uniform(-2, 2, 6)
    layers = [np.clip(np.vstack([walk[i], rng.uniform(-6, 6, (rng.integers(0, 3), 6))]), -6.28, 6.28)
              for i in range(len(walk))]
    q0 = walk[0] + 0.05
    bound = float(rng.uniform(0.2, 0.5))
    counts = [len(x) for x in layers]
    base_start = np.concatenate([[0], np.cumsum(counts)])
    bases = np.vstack(layers)
    nodes = _expand(robot, bases, base_start)
    bounds = np.full((len(layers), 6), bound)
    chosen = _programme(robot, nodes, list(range(len(layers))), bounds, np.ones(6), q0, {})
    q = nodes.q_of(chosen)
    steps = np.abs(np.diff(np.vstack([q0, q]), axis=0))
    switches, travel = explicit_programme(robot, layers, q0, bound)
    assert np.count_nonzero(steps.max(axis=1) > bound) == switches
    assert steps.sum() == pytest.approx(travel, rel=1e-12)


def test_the_interpolated_poses_follow_the_geodesic():
    from scipy.spatial.transform import Rotation

    from beekin.planning import _interpolated, _rotation_vector

    rng = np.random.default_rng(5)
    for angle in (1e-9, 0.3, 2.0, np.pi - 1e-6):
        Ra = Rotation.random(random_state=rng).as_matrix()
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        Rb = Ra @ Rotation.from_rotvec(angle * axis).as_matrix()
        rv = _rotation_vector(Ra.T @ Rb)
        np.testing.assert_allclose(rv, Rotation.from_matrix(Ra.T @ Rb).as_rotvec(), atol=1e-9)
        p, R = _interpolated(np.zeros(3), Ra, np.ones(3), rv, 0.25)
        np.testing.assert_allclose(p, 0.25)
        np.testing.assert_allclose(R, Ra @ Rotation.from_rotvec(0.25 * angle * axis).as_matrix(), atol=1e-9)


def test_a_windowed_plan_joins_its_windows_and_reports_switches_where_they_are():
    robot = beekin.load_robot("ur5")
    first = trajectory(UR5_A, UR5_B, 23)
    second = trajectory(UR5_B + [1.0, 0.5, -0.6, 0.4, -0.5, 0.8], UR5_B + [1.2, 0.6, -0.7, 0.5, -0.4, 1.0], 19)
    q = np.vstack([first, second])  # a forced switch into pose 23
    poses = beekin.fk_batch(robot, q)
    times = np.arange(len(q)) * 0.1
    whole = beekin.plan_path(robot, poses=poses, q0=q[0], times=times, max_joint_speed=2.0)
    for window in (5, 8, 23):
        windowed = beekin.plan_path(robot, poses=poses, q0=q[0], times=times, max_joint_speed=2.0, window=window)
        np.testing.assert_allclose(windowed.q, whole.q, atol=1e-9)
        assert windowed.switch_indices == whole.switch_indices == [23]
        assert windowed.travel == pytest.approx(whole.travel, rel=1e-12)
        assert f"planned {window} poses at a time" in windowed.message
    with pytest.raises(InvalidInputError, match="window must be at least 2"):
        beekin.plan_path(robot, poses=poses, window=1)
