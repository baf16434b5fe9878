"""The baseline solvers abc, pso, hs, ga: operators on hand-made cases, and whole runs."""

import numpy as np
import pytest

import beekin
from beekin.exceptions import InvalidParameterError
from beekin.problem import IKProblem
from beekin.solvers import get_solver
from beekin._kernels.colony import standard_move
from beekin._kernels.genetic import polynomial_delta, sbx_beta, sbx_pair
from beekin._kernels.harmony import improvise, pitch_adjust
from beekin._kernels.sampling import new_state
from beekin._kernels.swarm import move_particle, velocity_update

from conftest import random_configurations

BASELINES = ["abc", "pso", "hs", "ga"]


def _problem(robot, seed):
    # offset: the solvers' first random draw with rng=seed must not be the target configuration itself
    target = beekin.fk(robot, random_configurations(robot, 1, 1000 + seed)[0])[:3, 3]
    return IKProblem.create(robot, target)


# --- operators ------------------------------------------------------------------------------------

def test_standard_abc_move_changes_exactly_one_parameter():
    foods = np.array([[1.0, 2.0, 3.0, 4.0], [0.0, 1.0, 5.0, 4.5]])
    lower, upper = np.full(4, -10.0), np.full(4, 10.0)
    out = np.empty(4)
    state = new_state(1)
    changed_joints = set()
    for _ in range(200):
        standard_move(foods, 0, 1, lower, upper, state, out)
        changed = np.flatnonzero(out != foods[0])
        assert len(changed) <= 1
        if len(changed):
            j = changed[0]
            phi = (out[j] - foods[0, j]) / (foods[0, j] - foods[1, j])  # Eq. 4 solved for phi
            assert -1.0 <= phi <= 1.0
            changed_joints.add(j)
    assert changed_joints == {0, 1, 2, 3}  # every parameter is chosen sometimes


def test_standard_abc_move_clips_into_range():
    foods = np.array([[1.0, 2.0], [-100.0, -100.0]])
    lower, upper = np.full(2, -5.0), np.array([4.0, 5.0])
    out = np.empty(2)
    state = new_state(2)
    hits = 0
    for _ in range(200):
        standard_move(foods, 0, 1, lower, upper, state, out)
        assert np.all(out >= lower) and np.all(out <= upper)
        hits += np.sum((out == lower) | (out == upper))
    assert hits > 100  # |phi| > 0.06 leaves the range: most moves are clipped onto a bound


def test_pso_velocity_matches_a_hand_computation():
    v = np.array([0.1, -0.2])
    x = np.array([1.0, 2.0])
    pbest = np.array([1.5, 1.0])
    gbest = np.array([0.0, 3.0])
    r1 = np.array([0.5, 0.25])
    r2 = np.array([0.2, 1.0])
    out = np.empty(2)
    velocity_update(v, x, pbest, gbest, 0.5, 2.0, 1.0, r1, r2, np.array([10.0, 10.0]), out)
    # 0.5*0.1 + 2*0.5*(1.5-1) + 1*0.2*(0-1) = 0.05 + 0.5 - 0.2 = 0.35
    # 0.5*-0.2 + 2*0.25*(1-2) + 1*1*(3-2) = -0.1 - 0.5 + 1 = 0.4
    np.testing.assert_allclose(out, [0.35, 0.4], rtol=0, atol=1e-15)
    velocity_update(v, x, pbest, gbest, 0.5, 2.0, 1.0, r1, r2, np.array([0.3, 0.1]), out)
    np.testing.assert_allclose(out, [0.3, 0.1])  # clamped to vmax


def test_pso_move_absorbs_at_the_bounds():
    x = np.array([0.5, 0.5])
    v = np.array([1.0, -0.2])
    move_particle(x, v, np.zeros(2), np.ones(2))
    np.testing.assert_allclose(x, [1.0, 0.3])
    np.testing.assert_allclose(v, [0.0, -0.2])


def test_hs_pitch_adjustment_stays_within_the_bandwidth():
    assert pitch_adjust(1.0, 0.1, 0.0) == pytest.approx(0.9)
    assert pitch_adjust(1.0, 0.1, 0.5) == 1.0
    assert pitch_adjust(1.0, 0.1, 0.75) == pytest.approx(1.05)
    memory = np.array([[0.0, 5.0, -1.0], [1.0, 6.0, -2.0]])
    bw = np.array([0.1, 0.2, 0.05])
    lower, upper = np.full(3, -10.0), np.full(3, 10.0)
    out = np.empty(3)
    state = new_state(0)
    for _ in range(300):
        improvise(memory, 1.0, 1.0, bw, lower, upper, state, out)  # always memory + pitch adjustment
        for j in range(3):
            distance = np.min(np.abs(memory[:, j] - out[j]))
            assert distance <= bw[j] + 1e-15


def test_hs_without_memory_draws_within_bounds():
    memory = np.zeros((2, 2))
    out = np.empty(2)
    state = new_state(0)
    lower, upper = np.array([3.0, -2.0]), np.array([4.0, -1.0])
    for _ in range(100):
        improvise(memory, 0.0, 0.0, np.zeros(2), lower, upper, state, out)
        assert np.all(out >= lower) and np.all(out <= upper)


def test_sbx_children_keep_the_parents_mean_and_spread():
    for u in (0.1, 0.5, 0.9):
        beta = sbx_beta(u, 15.0)
        c1, c2 = sbx_pair(1.0, 3.0, beta)
        assert c1 + c2 == pytest.approx(4.0)
        assert abs(c2 - c1) == pytest.approx(beta * 2.0)
    assert sbx_beta(0.5, 15.0) == pytest.approx(1.0)  # u = 1/2: children = parents
    # beta = (2u)^(1/(eta+1)) = 0.2^(1/16) for u = 0.1
    assert sbx_beta(0.1, 15.0) == pytest.approx(0.2 ** (1 / 16))


def test_polynomial_mutation_step():
    assert polynomial_delta(0.5, 20.0) == pytest.approx(0.0)
    assert polynomial_delta(0.0, 20.0) == pytest.approx(-1.0)
    assert polynomial_delta(0.25, 20.0) == pytest.approx(0.5 ** (1 / 21) - 1)
    assert polynomial_delta(0.75, 20.0) == pytest.approx(1 - 0.5 ** (1 / 21))


# --- whole runs -----------------------------------------------------------------------------------

@pytest.mark.parametrize("name", BASELINES)
def test_run_best_never_worsens_stays_in_bounds_and_round_trips(puma, name):
    solver = get_solver(name)(max_nfev=800)
    improved = 0
    for seed in range(3):
        problem = _problem(puma, seed)
        result = solver.solve(problem, rng=seed)
        assert result.nfev == 800
        assert np.all(np.diff(result.history) <= 0), "best-so-far must never worsen"
        assert result.history[-1] == pytest.approx(result.fun)
        assert np.all(result.q >= puma.lower) and np.all(result.q <= puma.upper)
        reached = beekin.fk(puma, result.q)[:3, 3]
        assert result.position_error == pytest.approx(np.linalg.norm(reached - problem.position), abs=1e-15)
        assert result.fun == pytest.approx(result.position_error, abs=1e-12)
        improved += result.history[0] > result.history[-1]
    assert improved >= 2  # it did search (a run of 800 evaluations may keep its initial best)


@pytest.mark.parametrize("name", BASELINES)
def test_same_seed_same_answer(puma, name):
    solver = get_solver(name)(max_nfev=500)
    problem = _problem(puma, 7)
    a, b = solver.solve(problem, rng=11), solver.solve(problem, rng=11)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.history, b.history)
    c = solver.solve(problem, rng=12)
    assert not np.array_equal(a.q, c.q)


@pytest.mark.parametrize("name", BASELINES)
def test_own_budget_and_evaluation_axis(puma, name):
    solver = get_solver(name)()
    result = solver.solve(_problem(puma, 3), rng=0)
    axis = solver.evaluation_axis(result.nit, result.nfev)
    assert len(axis) == result.nit == len(result.history)
    assert np.all(np.diff(axis) > 0) and axis[-1] <= result.nfev
    if name != "abc":  # no scouts: the nominal axis is exact
        assert axis[-1] == result.nfev


def test_stop_tol_ends_early(puma):
    solver = get_solver("pso")(max_nfev=20000, stop_tol=1e-3)
    result = solver.solve(_problem(puma, 1), rng=0)
    assert result.fun <= 1e-3 and result.nfev < 20000


def test_bad_parameters_are_refused():
    with pytest.raises(InvalidParameterError, match="hmcr"):
        get_solver("hs")(hmcr=1.5)
    with pytest.raises(InvalidParameterError, match="max_nfev"):
        get_solver("pso")(max_nfev=0)
    with pytest.raises(InvalidParameterError, match="unknown parameter"):
        get_solver("ga")(mcn=10)



def test_every_parameter_of_every_solver_has_a_range_its_errors_name():
    """Each parameter of each solver is declared with both ends of its range; a value beyond the
    maximum (an integer too large for a float included, from the API or as CLI text) is one
    InvalidParameterError naming the parameter and the range, never an OverflowError or a MemoryError."""
    import dataclasses
    import re

    from beekin.solvers import solver_names
    from beekin.solvers.parameters import _number, param

    with pytest.raises(TypeError, match="give its range"):
        param(1, low=0, high=None)  # a parameter cannot be declared without its maximum
    checked = 0
    for name in solver_names():
        Params = get_solver(name).Params
        for field in dataclasses.fields(Params):
            meta = field.metadata
            assert meta["low"] is not None and meta["high"] is not None, (name, field.name)
            high = meta["high"]
            assert f"{_number(high)}]" in Params.describe()[field.name] or f"{_number(high)})" in Params.describe()[field.name]
            beyond = [high * 2 + 1, 10 ** 400, -(10 ** 400)]
            if meta["integer"]:
                beyond.append(int(high) + 1)
            for value in beyond:
                with pytest.raises(InvalidParameterError, match=rf"parameter {field.name}=.* is out of range; it must be "
                                                                rf"an? (integer|number) in [\[(].*, {re.escape(_number(high))}[\])]"):
                    Params(**{field.name: value})
            with pytest.raises(InvalidParameterError, match=rf"{field.name}=.*out of range"):
                Params.from_mapping({field.name: "9" * 400}, solver=name)  # CLI text
            checked += 1
    assert checked >= 30


def test_every_candidate_in_bounds_on_a_tight_box(puma):
    """Narrow limits around a known configuration: the bounds are active, and the raw answer of each
    search kernel (before Solver.solve settles it into the limits) is already inside them."""
    from dataclasses import replace

    q_true = random_configurations(puma, 1, 5)[0]
    target = beekin.fk(puma, q_true)[:3, 3]
    lower = np.maximum(puma.lower, q_true - 0.05)
    upper = np.minimum(puma.upper, q_true + 0.05)
    robot = replace(puma, lower=lower, upper=upper)
    problem = IKProblem.create(robot, target)
    for name in BASELINES + ["mabc"]:
        solver = get_solver(name)(max_nfev=600) if name != "mabc" else get_solver(name)(mcn=20)
        solver.warm_up(problem)
        q, *_ = solver.search(problem, 0, None)  # the kernel's own answer, not clipped afterwards
        assert np.all(q >= lower) and np.all(q <= upper), name
        assert not np.allclose(q, q_true)  # a search happened: it did not start at the answer
