import numpy as np
import pytest

import beekin
from beekin import _seeding
from beekin.orientation import geodesic_angle, matrix_to_quat

from conftest import random_configurations


@pytest.fixture(scope="module")
def targets(puma):
    return beekin.fk_batch(puma, random_configurations(puma, 12, seed=7))[:, :3, 3]


def test_batch_equals_one_by_one_solves(puma, targets):
    batch = beekin.solve_batch(puma, targets, solver="mabc", seed=5, workers=1, mcn=30)
    seeds = _seeding.kernel_seeds(5, len(targets))
    engine = beekin.get_solver("mabc")({"mcn": 30})
    for i, target in enumerate(targets):
        single = engine.solve_seeded(beekin.IKProblem.create(puma, target), int(seeds[i]))
        np.testing.assert_array_equal(batch.q[i], single.q)
        assert batch.position_error[i] == single.position_error and batch.nfev[i] == single.nfev
    reached = beekin.fk_batch(puma, batch.q)[:, :3, 3]
    np.testing.assert_allclose(batch.position_error, np.linalg.norm(reached - targets, axis=1), atol=1e-15)
    for i, one in enumerate(batch):  # each row read as an IKResult
        assert isinstance(one, beekin.IKResult) and one.success == batch.success[i] and one.nfev == batch.nfev[i]
        np.testing.assert_array_equal(one.q, batch.q[i])
        assert one.position_error == batch.position_error[i]
        assert one.message.startswith("target reached" if one.success else "the target was not reached")
    assert i == len(targets) - 1


def test_worker_count_does_not_change_answers(puma, targets):
    one = beekin.solve_batch(puma, targets, solver="mabc", seed=11, workers=1, mcn=20)
    two = beekin.solve_batch(puma, targets, solver="mabc", seed=11, workers=2, mcn=20)
    np.testing.assert_array_equal(one.q, two.q)
    np.testing.assert_array_equal(one.position_error, two.position_error)


def test_summary_agrees_with_the_arrays(puma, targets):
    batch = beekin.solve_batch(puma, targets, solver="mabc", seed=1, mcn=10, tol=1e-2)
    summary = batch.summary()
    assert summary["count"] == len(targets)
    assert summary["success_rate"] == pytest.approx(np.mean(batch.position_error <= 1e-2))
    assert summary["position_error"]["max"] == batch.position_error.max()


def test_full_pose_batch_with_quaternions(puma):
    qs = random_configurations(puma, 3, seed=2)
    poses = beekin.fk_batch(puma, qs)
    quats = np.array([matrix_to_quat(r) for r in poses[:, :3, :3]])
    batch = beekin.solve_batch(puma, poses[:, :3, 3], quats, quat_order="wxyz", solver="mabc", seed=0, mcn=10)
    assert batch.orientation_error is not None and batch.orientation_error.shape == (3,)
    reached = beekin.fk_batch(puma, batch.q)  # the reported errors are the FK errors of the answers
    expected = [geodesic_angle(reached[i, :3, :3], poses[i, :3, :3]) for i in range(3)]
    np.testing.assert_allclose(batch.orientation_error, expected, atol=1e-9)
    np.testing.assert_array_equal(batch.success, (batch.position_error <= 1e-6) & (batch.orientation_error <= 1e-6))


@pytest.mark.parametrize("positions, orientations, match", [
    (np.zeros((0, 3)), None, r"shape \(m, 3\)"),
    (np.zeros((2, 2)), None, r"shape \(m, 3\)"),
    ([[0.1, 0.2, np.nan]], None, "positions row 0 is not finite"),
    (np.zeros((2, 3)), np.zeros((3, 4)), "3 orientations for 2 positions"),
    (np.zeros((1, 3)), [[2.0, 0, 0, 0]], r"orientations row 0 \[2.0, 0.0, 0.0, 0.0\] has norm 2; a unit quaternion"),
    (np.zeros((1, 3)), np.ones((1, 3, 3)), "orientations row 0 is not a rotation matrix"),
])
def test_bad_batches_raise(puma, positions, orientations, match):
    with pytest.raises(beekin.InvalidInputError, match=match):
        beekin.solve_batch(puma, positions, orientations, quat_order="wxyz", solver="mabc")


# ------------------------------------------------------------------ compiled batch (hybrid)
def test_compiled_child_seeds_equal_numpys_seed_sequence():
    from beekin._kernels.seeding import child_seeds

    for seed in (0, 5, 2**40 + 3, 2**130 + 17, None):
        parent = np.random.SeedSequence(seed)
        expected = [child.generate_state(1, np.uint64)[0] for child in parent.spawn(40)]
        got = child_seeds(_seeding.entropy_words(parent.entropy), 30, 10)
        np.testing.assert_array_equal(got, expected[10:])


def test_compiled_batch_equals_one_by_one_hybrid_solves(puma, targets):
    batch = beekin.solve_batch(puma, targets, seed=5, workers=2, tol=1e-10)
    assert batch.solver == "hybrid" and batch.success.all()
    seeds = _seeding.kernel_seeds(5, len(targets))
    solver = beekin.get_solver("hybrid")()
    for i, target in enumerate(targets):
        result = solver.solve_seeded(beekin.IKProblem.create(puma, target, tol=1e-10), int(seeds[i]))
        np.testing.assert_array_equal(batch.q[i], result.q)
        assert batch.nfev[i] == result.nfev and batch.position_error[i] == result.position_error
    reached = beekin.fk_batch(puma, batch.q)[:, :3, 3]
    np.testing.assert_allclose(batch.position_error, np.linalg.norm(reached - targets, axis=1), atol=1e-15)
    assert np.all(batch.position_error <= 1e-10)


def test_compiled_batch_thread_count_does_not_change_answers(puma):
    import numba

    qs = random_configurations(puma, 64, seed=9)
    targets = beekin.fk_batch(puma, qs)[:, :3, 3]
    one = beekin.solve_batch(puma, targets, seed=11, workers=1, tol=1e-10)
    two = beekin.solve_batch(puma, targets, seed=11, workers=2, tol=1e-10)
    np.testing.assert_array_equal(one.q, two.q)
    np.testing.assert_array_equal(one.nfev, two.nfev)
    np.testing.assert_array_equal(one.position_error, two.position_error)
    assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS  # restored afterwards
    progress = []
    chunked = beekin.solve_batch(puma, targets, seed=11, progress=progress.append, tol=1e-10)
    assert sum(progress) == len(targets)
    np.testing.assert_array_equal(chunked.q, one.q)


def test_compiled_full_pose_batch_round_trips(puma):
    qs = random_configurations(puma, 16, seed=4)
    poses = beekin.fk_batch(puma, qs)
    batch = beekin.solve_batch(puma, poses[:, :3, 3], poses[:, :3, :3], seed=2, tol=1e-10, rot_tol=1e-10)
    assert batch.success.all() and batch.orientation_error.max() <= 1e-10
    reached = beekin.fk_batch(puma, batch.q)
    np.testing.assert_allclose(reached[:, :3, 3], poses[:, :3, 3], atol=1e-10)
    np.testing.assert_allclose(reached[:, :3, :3], poses[:, :3, :3], atol=1e-9)
    assert np.all(batch.q >= puma.lower) and np.all(batch.q <= puma.upper)


def test_unreachable_target_fails_without_stopping_the_others(puma, targets):
    positions = targets[:4].copy()
    positions[2] = [3.0, 0.0, 0.0]
    batch = beekin.solve_batch(puma, positions, seed=1, max_nfev=3000)
    assert batch.success.tolist() == [True, True, False, True]
    assert batch.position_error[2] > 1.0


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_bad_worker_counts_raise(puma, workers):
    with pytest.raises(beekin.InvalidInputError, match="workers must be an integer >= 1"):
        beekin.solve_batch(puma, np.full((1, 3), 0.3), workers=workers)
