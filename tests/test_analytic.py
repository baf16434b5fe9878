import pickle

import numpy as np
import pytest

import beekin
from beekin.exceptions import InvalidInputError, RobotModelError
from beekin import solve_all
from beekin.problem import IKProblem
from beekin.solvers import get_solver
from beekin.solvers.analytic import puma_solutions

from conftest import eaik_robot, example_robots_dir, random_configurations

# A generic pose: all 8 branches lie within the paper's limits.
GENERIC = np.array([2.1, -1.9, 3.5, 1.8, 1.4, -3.5])


def _wrapped(a, b):
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)


def test_eight_solutions_at_a_generic_pose_each_verified_by_fk(puma):
    T = beekin.fk(puma, GENERIC)
    sols = puma_solutions(puma, T)
    assert sols.shape == (8, 6)
    for q in sols:
        np.testing.assert_allclose(beekin.fk(puma, q), T, atol=1e-12)
        assert np.all(q >= puma.lower) and np.all(q <= puma.upper)
    assert np.min(_wrapped(sols, GENERIC)) < 1e-12
    # the 8 are distinct branches: shoulder, elbow and wrist flip
    assert len({tuple(np.round(q, 6)) for q in sols}) == 8


def test_fewer_solutions_near_the_limits(puma):
    # the generic pose with one joint moved 0.01 rad from a limit: some branches leave the range
    for joint, at_upper, count in [(1, False, 2), (2, True, 4), (3, False, 2), (3, True, 3), (4, False, 6)]:
        q = GENERIC.copy()
        q[joint] = puma.upper[joint] - 0.01 if at_upper else puma.lower[joint] + 0.01
        sols = puma_solutions(puma, beekin.fk(puma, q))
        assert len(sols) == count
        assert np.min(_wrapped(sols, q)) < 1e-12
        for s in sols:
            assert np.all(s >= puma.lower) and np.all(s <= puma.upper)


def test_random_poses_always_contain_the_original(puma):
    for q in random_configurations(puma, 50, seed=9):
        T = beekin.fk(puma, q)
        sols = puma_solutions(puma, T)
        assert np.min(_wrapped(sols, q)) < 1e-9
        for s in sols:
            np.testing.assert_allclose(beekin.fk(puma, s), T, atol=1e-9)


def test_all_turns_adds_the_2pi_representatives_of_joint_6(puma):
    T = beekin.fk(puma, GENERIC)
    turns = puma_solutions(puma, T, all_turns=True)
    assert len(turns) > 8
    for q in turns:
        np.testing.assert_allclose(beekin.fk(puma, q), T, atol=1e-12)
        assert np.all(q >= puma.lower) and np.all(q <= puma.upper)


def test_unreachable_pose_has_no_solution(puma):
    T = np.eye(4)
    T[0, 3] = 3.0
    assert puma_solutions(puma, T).shape == (0, 6)
    problem = IKProblem.create(puma, T[:3, 3], orientation=np.eye(3))
    assert not get_solver("analytic")().solve(problem).success


def test_analytic_solver_returns_the_solution_nearest_the_reference(puma):
    T = beekin.fk(puma, GENERIC)
    problem = IKProblem.create(puma, T[:3, 3], orientation=T[:3, :3], tol=1e-12, rot_tol=1e-12)
    result = get_solver("analytic")().solve(problem, x0=GENERIC + 0.01)
    assert result.success
    np.testing.assert_allclose(result.q, GENERIC, atol=1e-12)


def test_analytic_refuses_position_only_and_other_arms(puma):
    with pytest.raises(InvalidInputError, match="needs a full pose"):
        get_solver("analytic")().solve(IKProblem.create(puma, [0.4, 0.1, 0.2]))
    arm = beekin.from_dh([(0, 0, 0, 0), (0, 1.0, 0, 0)])
    with pytest.raises(RobotModelError, match="needs exactly 6"):
        puma_solutions(arm, np.eye(4))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_solve_all_finds_every_analytic_solution(puma, seed):
    q = GENERIC if seed == 0 else random_configurations(puma, 1, seed=100 + seed)[0]
    T = beekin.fk(puma, q)
    expected = puma_solutions(puma, T)
    found = solve_all(puma, T[:3, 3], orientation=T[:3, :3], seed=seed, tol=1e-10, rot_tol=1e-10)
    assert all(r.success for r in found)
    for a in expected:
        assert min(_wrapped(r.q, a) for r in found) < 1e-6
    # distinct and sorted by (Euclidean) distance from the middle of the limits
    mid = 0.5 * (puma.lower + puma.upper)
    distances = [np.linalg.norm(r.q - mid) for r in found]
    assert distances == sorted(distances)
    for i in range(len(found)):
        for j in range(i):
            assert np.abs(found[i].q - found[j].q).max() > 1e-3


def test_solve_all_with_the_analytic_solver_and_max_solutions(puma):
    T = beekin.fk(puma, GENERIC)
    found = solve_all(puma, T[:3, 3], orientation=T[:3, :3], solver="analytic")
    # the 8 branches, each once; its 2*pi copies (joints whose range spans > 1 turn) beside it
    assert len(found) == len(puma_solutions(puma, T)) == 8
    assert sum(len(c) for c in found.copies) == len(puma_solutions(puma, T, all_turns=True))
    assert len(solve_all(puma, T[:3, 3], orientation=T[:3, :3], solver="analytic", copies=True)) == sum(
        len(c) for c in found.copies)
    assert all(r.success for r in found)
    assert len(solve_all(puma, T[:3, 3], orientation=T[:3, :3], max_solutions=3, seed=0)) == 3
    # read as a table: the stacked arrays are the entries' own, each entry a plain IKResult
    np.testing.assert_array_equal(found.q, [r.q for r in found])
    assert found.success.all() and found.position_error.max() <= 1e-6 and found.orientation_error.max() <= 1e-6
    np.testing.assert_allclose(beekin.fk_batch(puma, found.q), np.broadcast_to(T, (8, 4, 4)), atol=1e-9)
    copy = pickle.loads(pickle.dumps(found[0]))
    assert type(found[0]) is type(copy) is beekin.IKResult and repr(copy) == repr(found[0])
    assert copy.solver == "analytic" and copy.robot == puma.name and copy.joint_names == puma.joint_names


def test_solve_all_unreachable_and_bad_input(puma):
    found = solve_all(puma, [3.0, 0.0, 0.0], seed=0, attempts=3, max_nfev=2000)
    assert len(found) == 1 and not found[0].success
    with pytest.raises(beekin.InvalidParameterError, match="max_solutions must be an integer >= 1"):
        solve_all(puma, [0.4, 0.1, 0.2], max_solutions=0)
    with pytest.raises(beekin.InvalidInputError, match="q_ref must have 6 values"):
        solve_all(puma, [0.4, 0.1, 0.2], q_ref=[0, 0])


def test_cli_solve_all_prints_a_json_list(capsys):
    from beekin.cli import main

    assert main(["solve", "puma560", "--position", "0.45", "0.15", "0.35", "--seed", "1", "--all",
                 "--max-solutions", "2", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert isinstance(out, list) and len(out) == 2 and all(item["success"] for item in out)
    assert main(["solve", "puma560", "--position", "0.45", "0.15", "0.35", "--all", "--max-solutions", "0"]) == 2


# ---- the decomposition on other arms, against EAIK (Ostermeier et al.), a test-only reference ----


from beekin.kinematics.decompose import decompose, turn_joints  # noqa: E402
from beekin.solvers.analytic import closed_form_solutions  # noqa: E402


def _ur5_urdf():
    path = example_robots_dir() / "ur_description/urdf/ur5_robot.urdf"
    return beekin.load_robot(path, base_link="base_link", tip_link="tool0")


def _eaik_branches(robot, T):
    """EAIK's exact solutions (k, 6) of T (4, 4), moved into the limits (branches outside dropped)."""
    ref = eaik_robot(robot)
    sol = ref.IK(T)
    out = []
    for q, ls in zip(np.atleast_2d(sol.Q), np.atleast_1d(sol.is_LS)):
        if ls or len(q) != 6:
            continue
        q = (q - robot.lower) % (2 * np.pi) + robot.lower  # smallest in-limit representative
        if np.all(q <= robot.upper + 1e-12) and np.allclose(beekin.fk(robot, q), T, atol=1e-8):
            out.append(q)
    return np.array(out).reshape(-1, 6)


def _same_sets(a, b, tol=1e-6):
    def key(x):
        return np.abs((x[:, None, :] - x[None, :, :] + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)
    both = np.vstack([a, b])
    d = key(both)
    # every row of a has a partner in b and vice versa (wrapped by 2 pi)
    ab = d[: len(a), len(a):]
    return ab.shape == (len(a), len(b)) and bool(np.all(ab.min(axis=1) < tol)) and bool(np.all(ab.min(axis=0) < tol))


def _unique(a, tol=1e-6):
    out = []
    for q in a:
        if all(np.abs((q - p + np.pi) % (2 * np.pi) - np.pi).max() > tol for p in out):
            out.append(q)
    return np.array(out).reshape(-1, 6)


@pytest.mark.parametrize("name", ["ur5", "ur5_urdf", "puma560", "puma560_corke"])
def test_closed_form_matches_eaik_and_round_trips(name):
    robot = _ur5_urdf() if name == "ur5_urdf" else beekin.load_robot(name)
    decompose(robot)  # has a decomposition
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = robot.lower + rng.random(6) * (robot.upper - robot.lower)
        T = beekin.fk(robot, q)
        ours = closed_form_solutions(robot, T)
        assert np.min(_wrapped(ours, q)) < 1e-9  # the configuration the pose came from is found
        for s in ours:
            np.testing.assert_allclose(beekin.fk(robot, s), T, atol=1e-10)
            assert np.all(s >= robot.lower) and np.all(s <= robot.upper)
        ref = _unique(_eaik_branches(robot, T))
        assert len(ours) == len(ref), (name, len(ours), len(ref))
        assert _same_sets(ours, ref)


def test_families_are_detected_from_the_chain():
    assert "axes 2, 3, 4 parallel" in decompose(beekin.load_robot("ur5")).name
    assert "spherical wrist" in decompose(beekin.load_robot("puma560")).name
    ur = _ur5_urdf()
    assert decompose(ur).family == decompose(beekin.load_robot("ur5")).family
    assert turn_joints(ur).all()  # +-2 pi joints: copies, not branches


@pytest.mark.parametrize("name,match", [("panda", "7 joints"), ("stanford", "prismatic")])
def test_arms_without_a_decomposition_are_refused_clearly(name, match):
    robot = beekin.load_robot(name)
    with pytest.raises(RobotModelError, match=match):
        closed_form_solutions(robot, np.eye(4))


def test_a_random_dh_arm_is_refused_naming_what_is_missing():
    arm = beekin.from_dh([(0.3, 0.1, 0.2, 0), (1.1, 0.4, 0.05, 0), (-0.7, 0.3, 0.1, 0), (0.9, 0.05, 0.3, 0),
                          (-1.2, 0.1, 0.02, 0), (0.5, 0.07, 0.1, 0)])
    with pytest.raises(RobotModelError, match="no spherical wrist"):
        beekin.solve(arm, beekin.fk(arm, np.zeros(6))[:3, 3], orientation=np.eye(3), solver="analytic")


@pytest.mark.parametrize("name,fixed", [("ur5", [0, 4]), ("puma560", [0, 1, 2, 4])])
def test_wrist_singularity_gives_verified_representatives(name, fixed):
    # q5 = 0 lines axis 6 up with axis 4 (PUMA: q4, q6 trade) or with axes 2-4 (UR: q2..q4, q6 trade);
    # the `fixed` joints are still determined
    robot = beekin.load_robot(name)
    q = np.array([0.3, -1.0, 0.5, 0.2, 0.0, 0.4])
    T = beekin.fk(robot, q)
    sols = closed_form_solutions(robot, T)
    assert len(sols) >= 1
    for s in sols:
        np.testing.assert_allclose(beekin.fk(robot, s), T, atol=1e-10)
    assert np.min(_wrapped(sols[:, fixed], q[fixed])) < 1e-6
