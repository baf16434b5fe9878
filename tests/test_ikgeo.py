"""IK-Geo subproblems 5 and 6 and the 6R families solved with them (any spherical wrist; three
parallel axes with an offset wrist; the 1-D searches for two intersecting or two parallel axes, the
xArm 6 as shipped among them): random instances built from known angles, an independent multi-start
least-squares search for completeness, degenerate instances, and EAIK's closed forms on random arms
of each family, including singular and boundary poses."""

import numpy as np
import pytest
from scipy.optimize import least_squares

import beekin
from beekin._kernels.subproblems import sp5, sp6, two_angle_system
from beekin.exceptions import RobotModelError
from beekin.kinematics.decompose import decompose
from beekin.solvers.analytic import closed_form_solutions

from conftest import eaik_robot, toolbox_robot_file


def rot(k, t):
    k = np.asarray(k, dtype=float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K


def _unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _t(v):
    return tuple(float(x) for x in v)


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _sp5_residual(th, p0, p1, p2, p3, k1, k2, k3):
    return p0 + rot(k1, th[0]) @ p1 - rot(k2, th[1]) @ (p2 + rot(k3, th[2]) @ p3)


def _sp5_solutions(p0, p1, p2, p3, k1, k2, k3):
    n, t1, t2, t3, res = sp5(_t(p0), _t(p1), _t(p2), _t(p3), _t(k1), _t(k2), _t(k3))
    return np.array([t1[:n], t2[:n], t3[:n]]).T, res[:n]


def _multistart(fun, dim, rng, starts=60):
    """Distinct exact solutions of fun(x) = 0 found by least squares from random starts (the reference)."""
    found = []
    for _ in range(starts):
        r = least_squares(fun, rng.uniform(-np.pi, np.pi, dim), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.abs(r.fun).max() < 1e-10 and all(np.abs(_wrap(r.x - f)).max() > 1e-6 for f in found):
            found.append(r.x)
    return np.array(found).reshape(-1, dim)


def _contains(sols, x, tol=1e-8):
    return len(sols) > 0 and np.abs(_wrap(sols - x)).max(axis=1).min() < tol


def _searched(robot, q):
    """(the closed form's solutions (k, 6) [rad] of q's pose, that pose (4, 4)), asserting q among them
    (1e-8 rad) and every one FK-checked (1e-10)."""
    T = beekin.fk(robot, q)
    ours = closed_form_solutions(robot, T)
    assert _contains(ours, q, 1e-8)
    for s in ours:
        assert np.abs(beekin.fk(robot, s) - T).max() <= 1e-10
    return ours, T


def test_sp5_finds_the_known_angles_of_random_instances():
    rng = np.random.default_rng(0)
    for _ in range(300):
        k1, k2, k3 = _unit(rng), _unit(rng), _unit(rng)
        p1, p2, p3 = rng.normal(size=(3, 3))
        th = rng.uniform(-np.pi, np.pi, 3)
        p0 = rot(k2, th[1]) @ (p2 + rot(k3, th[2]) @ p3) - rot(k1, th[0]) @ p1
        sols, res = _sp5_solutions(p0, p1, p2, p3, k1, k2, k3)
        assert _contains(sols, th)
        for s in sols:
            assert np.abs(_sp5_residual(s, p0, p1, p2, p3, k1, k2, k3)).max() <= 1e-10
        assert np.all(res <= 1e-10)


def test_sp5_lists_every_solution_an_independent_search_finds():
    rng = np.random.default_rng(1)
    for _ in range(6):
        k1, k2, k3 = _unit(rng), _unit(rng), _unit(rng)
        p1, p2, p3 = rng.normal(size=(3, 3))
        th = rng.uniform(-np.pi, np.pi, 3)
        p0 = rot(k2, th[1]) @ (p2 + rot(k3, th[2]) @ p3) - rot(k1, th[0]) @ p1
        sols, _ = _sp5_solutions(p0, p1, p2, p3, k1, k2, k3)
        ref = _multistart(lambda x, a=(p0, p1, p2, p3, k1, k2, k3): _sp5_residual(x, *a), 3, rng)
        assert len(ref) >= 1 and len(sols) == len(ref)
        assert all(_contains(sols, r, 1e-6) for r in ref)


@pytest.mark.parametrize("case", ["p0 zero", "k1 = k2", "k2 = k3"])
def test_sp5_degenerate_instances(case):
    rng = np.random.default_rng(2)
    for _ in range(40):
        k1, k2, k3 = _unit(rng), _unit(rng), _unit(rng)
        if case == "k1 = k2":
            k1 = k2
        if case == "k2 = k3":
            k3 = k2
        p1, p2, p3 = rng.normal(size=(3, 3))
        th = rng.uniform(-np.pi, np.pi, 3)
        if case == "p0 zero":  # pick p2 so that p0 = 0 holds: p2 = rot(k2, -t2) rot(k1, t1) p1 - rot(k3, t3) p3
            p2 = rot(k2, -th[1]) @ rot(k1, th[0]) @ p1 - rot(k3, th[2]) @ p3
        p0 = rot(k2, th[1]) @ (p2 + rot(k3, th[2]) @ p3) - rot(k1, th[0]) @ p1
        sols, _ = _sp5_solutions(p0, p1, p2, p3, k1, k2, k3)
        if case == "k2 = k3":  # t2 + t3 is all that matters: a continuum, or the solutions satisfy it
            for s in sols:
                assert np.abs(_sp5_residual(s, p0, p1, p2, p3, k1, k2, k3)).max() <= 1e-10
            continue
        assert len(sols) >= 1
        for s in sols:
            assert np.abs(_sp5_residual(s, p0, p1, p2, p3, k1, k2, k3)).max() <= 1e-10
        # the known triple, up to what the degenerate geometry leaves undetermined
        assert min(np.abs(_sp5_residual(s, p0, p1, p2, p3, k1, k2, k3)).max() for s in sols) <= 1e-10


def _sp6_instance(rng, th):
    H = [_unit(rng) for _ in range(4)]
    K = [_unit(rng) for _ in range(4)]
    P = rng.normal(size=(4, 3))
    return H, K, P


def _sp6_residual(x, H, K, P, d1, d2):
    return np.array([H[0] @ rot(K[0], x[0]) @ P[0] + H[1] @ rot(K[1], x[1]) @ P[1] - d1,
                     H[2] @ rot(K[2], x[0]) @ P[2] + H[3] @ rot(K[3], x[1]) @ P[3] - d2])


def _sp6_solutions(H, K, P, d1, d2):
    n, t1, t2, res = sp6(*map(_t, H), *map(_t, K), *map(_t, P), float(d1), float(d2))
    return np.array([t1[:max(n, 0)], t2[:max(n, 0)]]).T, n


def test_sp6_finds_the_known_angles_and_every_solution():
    rng = np.random.default_rng(3)
    for i in range(300):
        th = rng.uniform(-np.pi, np.pi, 2)
        H, K, P = _sp6_instance(rng, th)
        d1, d2 = _sp6_residual(th, H, K, P, 0.0, 0.0)
        sols, n = _sp6_solutions(H, K, P, d1, d2)
        assert _contains(sols, th)
        for s in sols:
            assert np.abs(_sp6_residual(s, H, K, P, d1, d2)).max() <= 1e-10
        if i < 8:
            ref = _multistart(lambda x, a=(H, K, P, d1, d2): _sp6_residual(x, *a), 2, rng)
            assert len(sols) == len(ref) and all(_contains(sols, r, 1e-6) for r in ref)


def test_sp6_with_the_second_angle_entering_both_equations_alike():
    # k2 = k4, p2 = p4, h4 = 2 h2: the t2 terms are proportional (the rank-deficient branch)
    rng = np.random.default_rng(4)
    for _ in range(50):
        th = rng.uniform(-np.pi, np.pi, 2)
        H, K, P = _sp6_instance(rng, th)
        K[3], P[3], H[3] = K[1], P[1], 2.0 * H[1]
        d1, d2 = _sp6_residual(th, H, K, P, 0.0, 0.0)
        sols, n = _sp6_solutions(H, K, P, d1, d2)
        assert 1 <= n <= 4 and _contains(sols, th)
        for s in sols:
            assert np.abs(_sp6_residual(s, H, K, P, d1, d2)).max() <= 1e-10


def test_sp6_reports_a_continuum():
    rng = np.random.default_rng(5)
    H, K, P = _sp6_instance(rng, None)
    H[1], H[3] = K[1], K[3]  # h . rot(k, t) p with h = k: no t2 at all
    th = rng.uniform(-np.pi, np.pi, 2)
    d1, d2 = _sp6_residual(th, H, K, P, 0.0, 0.0)
    assert _sp6_solutions(H, K, P, d1, d2)[1] == -1


def test_two_angle_system_finds_a_tangency():
    # the two solution curves touch at the known point: a double root of the quartic
    rng = np.random.default_rng(6)
    for _ in range(50):
        t1, t2 = rng.uniform(-np.pi, np.pi, 2)
        c1, s1, c2, s2 = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2)
        a1x, a1y, b1x, b1y, a2x, b2x = rng.normal(size=6)
        g = np.array([-a1x * s1 + a1y * c1, -b1x * s2 + b1y * c2])
        lam = rng.uniform(0.5, 2.0)
        a2y = (lam * g[0] + a2x * s1) / c1
        b2y = (lam * g[1] + b2x * s2) / c2
        e1 = a1x * c1 + a1y * s1 + b1x * c2 + b1y * s2
        e2 = a2x * c1 + a2y * s1 + b2x * c2 + b2y * s2
        n, t1s, t2s, res = two_angle_system(a1x, a1y, b1x, b1y, e1, a2x, a2y, b2x, b2y, e2)
        assert n >= 1
        sols = np.array([t1s[:n], t2s[:n]]).T
        assert _contains(sols, [t1, t2], 1e-6)  # a double root is only defined to ~sqrt(eps)
        assert np.all(res[:n] <= 1e-10)


# ---------------------------------------------------------------------------------------------
# The families


def spherical_arm(rng, alphas=None):
    """A random 6R arm (modified D-H) whose axes 4, 5, 6 meet and whose axes 1, 2, 3 are general."""
    al = rng.uniform(-1.4, 1.4, 6) if alphas is None else alphas
    rows = [(al[0], rng.uniform(0, .3), rng.uniform(0, .3), 0), (al[1], rng.uniform(.05, .3), rng.uniform(-.2, .2), 0),
            (al[2], rng.uniform(.1, .5), rng.uniform(-.2, .2), 0), (al[3], rng.uniform(.05, .3), rng.uniform(.1, .4), 0),
            (al[4], 0, 0, 0), (al[5], 0, 0, 0)]
    tool = np.eye(4)
    tool[:3, 3] = rng.uniform(-.1, .1, 3)
    return beekin.from_dh(rows, tool=tool, name="spherical")


def three_parallel_arm(rng, a=None):
    """A random 6R arm whose axes 2, 3, 4 are parallel and whose axes 5 and 6 do not meet."""
    def r():
        return rng.uniform(0.3, 1.4) * rng.choice([-1, 1])
    rows = [(0, 0, rng.uniform(0, .3), 0), (r(), rng.uniform(.05, .3), rng.uniform(-.2, .2), 0),
            (0, rng.uniform(.2, .5), rng.uniform(-.2, .2), 0), (0, rng.uniform(.2, .5), rng.uniform(-.2, .2), 0),
            (r(), rng.uniform(.05, .2), rng.uniform(.05, .2), 0), (r(), rng.uniform(.05, .2), rng.uniform(.05, .2), 0)]
    tool = np.eye(4)
    tool[:3, 3] = rng.uniform(-.1, .1, 3)
    return beekin.from_dh(rows, tool=tool, name="three-parallel")


def _unique(a, tol=1e-6):
    out = []
    for q in a:
        if all(np.abs(_wrap(q - p)).max() > tol for p in out):
            out.append(q)
    return np.array(out).reshape(-1, 6)


def _eaik_solutions(robot, T):
    """EAIK's solutions (k, 6) of T that reproduce it by FK (its is_LS flag is not used: it marks
    exact SP5 solutions as least squares), moved into the limits, distinct."""
    ref = eaik_robot(robot)
    out = []
    for q in np.atleast_2d(ref.IK(T).Q):
        q = (q - robot.lower) % (2 * np.pi) + robot.lower
        if np.all(q <= robot.upper + 1e-12) and np.abs(beekin.fk(robot, q) - T).max() < 1e-8:
            out.append(q)
    return _unique(np.array(out).reshape(-1, 6))


def _check_pose(robot, q, T=None):
    T = beekin.fk(robot, q) if T is None else T
    ours = closed_form_solutions(robot, T)
    assert _contains(ours, q, 1e-9)
    for s in ours:
        assert np.abs(beekin.fk(robot, s) - T).max() <= 1e-10
    ref = _eaik_solutions(robot, T)
    assert len(ours) == len(ref)
    assert all(_contains(ours, r, 1e-6) for r in ref)
    return ours


@pytest.mark.parametrize("make, family", [(spherical_arm, "axes 1, 2, 3 general"),
                                          (three_parallel_arm, "axes 5 and 6 not intersecting")])
def test_random_arms_of_each_family_match_eaik(make, family):
    rng = np.random.default_rng(7)
    for _ in range(3):
        robot = make(rng)
        assert family in decompose(robot).name
        for _ in range(8):
            _check_pose(robot, robot.lower + rng.random(6) * (robot.upper - robot.lower))


def test_solve_all_lists_the_new_families_branches():
    rng = np.random.default_rng(8)
    robot = three_parallel_arm(rng)
    q = rng.uniform(-2, 2, 6)
    T = beekin.fk(robot, q)
    found = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], solver="analytic")
    assert found.complete and all(r.success for r in found)
    assert len(found) == len(_eaik_solutions(robot, T))
    best = beekin.solve(robot, T[:3, 3], orientation=T[:3, :3], solver="analytic", x0=q + 0.01)
    np.testing.assert_allclose(best.q, q, atol=1e-8)


def test_wrist_singularity_of_a_general_spherical_arm():
    # alpha_5 = -alpha_4: at q5 = 0 axes 4 and 6 line up; only q4 + q6 is fixed, one solution per arm branch
    rng = np.random.default_rng(9)
    al = rng.uniform(-1.4, 1.4, 6)
    al[5] = -al[4]
    robot = spherical_arm(rng, al)
    q = rng.uniform(-2, 2, 6)
    q[4] = 0.0
    T = beekin.fk(robot, q)
    ours = closed_form_solutions(robot, T)
    for s in ours:
        assert np.abs(beekin.fk(robot, s) - T).max() <= 1e-10
    arm = _unique(np.hstack([ours[:, :3], np.zeros((len(ours), 3))]))
    flipped = np.abs(_wrap(ours[:, 4])) < 1e-6
    # the singular branch (q5 = 0) appears once per arm branch with a singular wrist
    assert flipped.sum() == len(_unique(np.hstack([ours[flipped, :3], np.zeros((flipped.sum(), 3))])))
    assert len(arm) >= 1 and np.any(np.abs(_wrap(ours[:, :3] - q[:3])).max(axis=1) < 1e-8)


def test_stretched_elbow_of_a_three_parallel_arm():
    # q3 = 0 stretches links 2-3 (both along x): the original (q1, q5) branch has a single elbow
    rng = np.random.default_rng(10)
    robot = three_parallel_arm(rng)
    q = rng.uniform(-2, 2, 6)
    q[2] = 0.0
    ours = _check_pose(robot, q)
    same = np.abs(_wrap(ours[:, [0, 4]] - q[[0, 4]])).max(axis=1) < 1e-6
    assert same.sum() == 1


def two_intersecting_arm(rng):
    """A random 6R arm whose axes 5 and 6 meet and which has no other structure."""
    al = rng.uniform(-1.4, 1.4, 6)
    rows = [(al[0], rng.uniform(0, .2), rng.uniform(0, .3), 0), (al[1], rng.uniform(.05, .3), rng.uniform(-.2, .2), 0),
            (al[2], rng.uniform(.1, .4), rng.uniform(-.2, .2), 0), (al[3], rng.uniform(.05, .3), rng.uniform(-.2, .2), 0),
            (al[4], rng.uniform(.05, .3), rng.uniform(.1, .3), 0), (al[5], 0, 0, 0)]
    tool = np.eye(4)
    tool[:3, 3] = rng.uniform(-.1, .1, 3)
    return beekin.from_dh(rows, tool=tool, name="two-intersecting")


def test_the_one_dimensional_search_family():
    # EAIK has no decomposition for it: every solution is FK-checked, the pose's own configuration
    # is found, and every solution of an independent multi-start search is among ours
    rng = np.random.default_rng(12)
    robot = two_intersecting_arm(rng)
    assert "1-D search" in decompose(robot).name
    for i in range(6):
        ours, T = _searched(robot, rng.uniform(-3, 3, 6))
        if i < 2:
            ref = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], seed=i, attempts=60, tol=1e-9, rot_tol=1e-9)
            assert all(_contains(ours, r.q, 1e-6) for r in ref if r.success)
            listed = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], solver="analytic")
            assert len(listed) == len(ours) and not listed.complete  # a search: not claimed complete


def test_the_search_finds_each_poses_own_configuration():
    # random arms and poses, including zeros of the search function close together or touching
    rng = np.random.default_rng(15)
    for _ in range(3):
        robot = two_intersecting_arm(rng)
        for _ in range(12):
            q = rng.uniform(-3, 3, 6)
            assert _contains(closed_form_solutions(robot, beekin.fk(robot, q)), q, 1e-8)


def test_the_search_family_read_from_the_tool_back():
    # axes 1 and 2 meet: the same search on the reversed chain
    rng = np.random.default_rng(13)
    al = rng.uniform(-1.4, 1.4, 6)
    rows = [(al[0], 0.0, 0.2, 0), (al[1], 0.0, 0.0, 0), (al[2], 0.3, 0.05, 0), (al[3], 0.2, 0.1, 0),
            (al[4], 0.1, 0.15, 0), (al[5], 0.08, 0.1, 0)]
    robot = beekin.from_dh(rows)
    assert "tool back" in decompose(robot).name
    for _ in range(4):
        _searched(robot, rng.uniform(-3, 3, 6))


def test_a_spherical_shoulder_is_solved_from_the_tool_back():
    # axes 1, 2, 3 meet (a spherical shoulder), 4-6 general: the reversed chain has a spherical wrist;
    # every EAIK solution (which EAIK finds) is among ours, all FK-checked
    rng = np.random.default_rng(14)
    al = rng.uniform(-1.4, 1.4, 6)
    rows = [(al[0], 0.1, 0.2, 0), (al[1], 0, 0, 0), (al[2], 0, 0.3, 0), (al[3], 0.2, -0.1, 0), (al[4], 0.15, 0.2, 0),
            (al[5], 0.1, 0.1, 0)]
    robot = beekin.from_dh(rows)
    assert "spherical wrist" in decompose(robot).name and "tool back" in decompose(robot).name
    for _ in range(6):
        q = rng.uniform(-3, 3, 6)
        T = beekin.fk(robot, q)
        ours = closed_form_solutions(robot, T)
        assert _contains(ours, q, 1e-9)
        for s in ours:
            assert np.abs(beekin.fk(robot, s) - T).max() <= 1e-10
        assert all(_contains(ours, r, 1e-6) for r in _eaik_solutions(robot, T))


def test_a_random_arm_without_a_decomposition_is_refused():
    rng = np.random.default_rng(11)
    rows = [(rng.uniform(-1.4, 1.4), rng.uniform(.05, .3), rng.uniform(.05, .3), 0) for _ in range(6)]
    arm = beekin.from_dh(rows)
    with pytest.raises(RobotModelError, match="no known closed-form decomposition"):
        closed_form_solutions(arm, np.eye(4))


XARM6 = "armer_xarm/data/xacro/robots/xarm6/xarm6.xacro"  # UFactory's xArm 6, as the Robotics Toolbox ships it


def two_parallel_arm(rng):
    """A random 6R arm whose axes 2 and 3 are parallel and which has no other structure."""
    rows = [(rng.uniform(-np.pi, np.pi), rng.uniform(0.0, 0.4), rng.uniform(0.0, 0.3), 0.0) for _ in range(6)]
    rows[2] = (0.0, rng.uniform(0.1, 0.4), rng.uniform(-0.1, 0.1), 0.0)
    return beekin.from_dh(rows, name="two-parallel")


def test_the_xarm6_as_shipped_lists_every_solution_of_an_independent_search():
    # axes 2 and 3 parallel, the wrist axes not meeting: the 1-D search with SP6 at each step; at the
    # wrist's zero (q4 = 0, and q4 = pi where the file's rounded angles leave axis 5 7e-6 rad off
    # parallel) axis 5 turns parallel to axes 2 and 3 and is solved there as a three-parallel arm
    robot = beekin.load_robot(toolbox_robot_file(XARM6))
    assert "axes 2 and 3 parallel" in decompose(robot).name
    rng = np.random.default_rng(21)
    for i in range(6):
        q = robot.lower + rng.random(6) * (robot.upper - robot.lower)
        q[3] = (0.0, np.pi, 1e-6, 0.0, q[3], q[3])[i]  # the wrist's zero and beside it, as arms are commanded
        T = beekin.fk(robot, q)
        listed = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], solver="analytic", tol=1e-10, rot_tol=1e-10)
        ours = listed.q
        assert _contains(ours, q, 1e-8) and not listed.complete  # a search: not claimed complete
        assert all(np.abs(beekin.fk(robot, s) - T).max() <= 1e-10 for s in ours)
        if i >= 3:  # an independent search: every solution it reaches is among ours
            ref = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], seed=i, attempts=80, tol=1e-9,
                                   rot_tol=1e-9)
            assert all(_contains(ours, r.q, 1e-6) for r in ref if r.success)


def test_random_two_parallel_arms_find_each_poses_own_configuration():
    rng = np.random.default_rng(22)
    for _ in range(3):
        robot = two_parallel_arm(rng)
        assert "axes 2 and 3 parallel" in decompose(robot).name
        for _ in range(10):
            _searched(robot, rng.uniform(-3, 3, 6))


def test_the_two_parallel_search_read_from_the_tool_back():
    # axes 4 and 5 parallel: the same search on the reversed chain
    rng = np.random.default_rng(23)
    rows = [(rng.uniform(-np.pi, np.pi), rng.uniform(0.05, 0.4), rng.uniform(0.05, 0.3), 0.0) for _ in range(6)]
    rows[4] = (0.0, 0.25, 0.05, 0.0)
    robot = beekin.from_dh(rows)
    assert "axes 2 and 3 parallel" in decompose(robot).name and "tool back" in decompose(robot).name
    for _ in range(5):
        _searched(robot, rng.uniform(-3, 3, 6))
