"""beekin.IK, the one route from a target to the kernel: bit-identical to the solver's own answer on
the same problem and seed, whatever form the target and options come in (views, copies, lists,
numpy scalars, pairs, scipy Rotations); the free functions' cache keyed by the options' values;
an IK that pickles, is called from many threads at once and gives the answers of a sequential run;
robots from files cached until the file changes."""

from __future__ import annotations

import os

import numpy as np
import pytest

import beekin
import pickle
import threading

from beekin import _seeding, ik as ik_module, targets
from beekin.exceptions import BeekinError
from beekin.problem import IKProblem
from beekin.solvers.base import get_solver
from conftest import random_configurations


def _same(a, b):
    assert np.array_equal(a.q, b.q)
    assert a.position_error == b.position_error and a.orientation_error == b.orientation_error
    assert (a.success, a.status, a.nfev, a.nit, a.fun) == (b.success, b.status, b.nfev, b.nit, b.fun)
    assert np.array_equal(a.history, b.history)


@pytest.mark.parametrize("solver, params", [("hybrid", {}), ("mabc", {"mcn": 20})])
def test_public_solve_equals_solve_seeded_bit_for_bit(puma, solver, params):
    targets = beekin.fk_batch(puma, random_configurations(puma, 4, seed=5))[:, :3, 3]
    engine = get_solver(solver)(params)
    for i, target in enumerate(targets):  # call 0 builds the template, the others reuse it
        public = beekin.solve(puma, target, solver=solver, tol=1e-12, seed=i, **params)
        reference = engine.solve_seeded(IKProblem.create(puma, target, tol=1e-12), _seeding.kernel_seed(i))
        _same(public, reference)
        # the answer is the one FK gives for the target it was asked
        assert public.position_error == pytest.approx(np.linalg.norm(beekin.fk(puma, public.q)[:3, 3] - target),
                                                      abs=1e-12)


def test_warm_start_full_pose_equals_solve_seeded():
    panda = beekin.load_robot("panda")
    qs = random_configurations(panda, 3, seed=2)
    poses = beekin.fk_batch(panda, qs)
    engine = get_solver("hybrid")({})
    prev = qs[0] + 0.05
    for i, T in enumerate(poses):
        public = beekin.solve(panda, T[:3, 3], orientation=T[:3, :3], x0=prev, seed=i)
        reference = engine.solve_seeded(IKProblem.create(panda, T[:3, 3], orientation=T[:3, :3]),
                                        _seeding.kernel_seed(i), prev)
        _same(public, reference)
        prev = public.q


def test_aimed_problem_equals_a_fresh_problem(puma):
    ik = beekin.IK(puma, tol=1e-9)
    target = np.array([0.2, -0.2, 0.4])
    aimed = ik.problem(target)
    fresh = IKProblem.create(puma, target, tol=1e-9)
    for name in fresh.record._fields:
        a, b = getattr(aimed.record, name), getattr(fresh.record, name)
        assert (a is None and b is None) or np.array_equal(a, b), name
    assert np.array_equal(aimed.kernel_problem[0], fresh.kernel_problem[0])
    target[0] = 9.0  # the problem keeps its own copy of the target
    assert aimed.position[0] == 0.2


def test_bad_input_refused_on_a_warm_ik(puma):
    beekin.solve(puma, np.array([0.3, 0.1, 0.2]), tol=1e-9, seed=0)
    with pytest.raises(BeekinError, match="finite"):
        beekin.solve(puma, np.array([np.nan, 0.1, 0.2]), tol=1e-9, seed=0)
    with pytest.raises(BeekinError, match="beyond"):
        beekin.solve(puma, np.array([2e6, 0.1, 0.2]), tol=1e-9, seed=0)
    full = beekin.fk(puma, np.full(6, 0.2))
    beekin.solve(puma, full, seed=0)  # a full-pose IK warm, then a rotation vector that is not finite
    with pytest.raises(BeekinError, match="finite"):
        beekin.solve(puma, full[:3, 3], rotvec=[1e300, 0, 0])
    with pytest.raises(BeekinError, match="real numbers"):  # an imaginary part is never dropped
        beekin.solve(puma, np.array([0.3, 0.1, 0.2 + 1j]))
    beekin.solve(puma, np.array([0.3, 0.1, 0.2]), solver="mabc", mcn=1, seed=0)
    with pytest.raises(BeekinError):  # mcn=1 is cached; True is not the same parameter
        beekin.solve(puma, np.array([0.3, 0.1, 0.2]), solver="mabc", mcn=True, seed=0)
    with pytest.raises(BeekinError, match="tol"):  # one rule: a string is not a tolerance
        beekin.IK(puma, tol="1e-6")


def test_cache_keyed_by_values_not_types(puma):
    a = ik_module.cached(puma, tol=1e-6, position_weight=1)
    assert ik_module.cached(puma, tol=np.float64(1e-6), position_weight=1.0) is a
    assert ik_module.cached("puma560", tol=1e-6, position_weight=np.int64(1)) is a
    assert ik_module.cached(puma, tol=1e-7) is not a


def test_every_target_form_takes_the_one_route():
    panda = beekin.load_robot("panda")
    T = beekin.fk(panda, 0.5 * (panda.lower + panda.upper) + 0.3)
    ik = beekin.IK(panda)
    reference = ik.solve(np.ascontiguousarray(T[:3, 3]), np.ascontiguousarray(T[:3, :3]), seed=3)
    from scipy.spatial.transform import Rotation

    quat = Rotation.from_matrix(T[:3, :3]).as_quat()  # x, y, z, w
    for answer in (ik.solve(T, seed=3), ik.solve(T[:3, 3], T[:3, :3], seed=3), ik.solve((T[:3, 3], T[:3, :3]), seed=3),
                   ik.solve(pose=T.tolist(), seed=3), beekin.solve(panda, T[:3, 3], orientation=T[:3, :3], seed=3),
                   beekin.solve(panda, T, seed=np.int64(3), tol=np.float64(1e-6))):
        _same(answer, reference)
    rotated = ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]), seed=3)  # matrix from scipy: equal to rounding
    assert rotated.success and np.allclose(rotated.q, reference.q, atol=1e-6)
    assert ik.solve(T[:3, 3], quat, quat_order="xyzw", seed=3).success
    exact = np.ascontiguousarray(T[:3, :3])
    assert np.array_equal(targets.one_target(T[:3, 3], exact)[1], beekin._validate.as_orientation(exact))
    off = exact + 1e-6  # within the rule's tolerance: projected, not passed through
    assert np.array_equal(targets.one_target(T[:3, 3], off)[1], beekin._validate.as_orientation(off))
    with pytest.raises(BeekinError, match="not a rotation"):
        ik.solve(T[:3, 3], -exact)
    with pytest.raises(BeekinError, match="finite"):
        ik.solve(T, x0=np.full(panda.dof, np.nan))
    with pytest.raises(BeekinError, match="values"):
        ik.solve(T, x0=np.zeros(3))


def test_ik_pickles_replaces_and_serves_threads_as_a_sequential_run():
    ur5 = beekin.load_robot("ur5")
    ik = beekin.IK(ur5, tol=1e-9, max_starts=50)
    poses = beekin.fk_batch(ur5, random_configurations(ur5, 16, seed=4))
    sequential = [ik.solve(T, seed=i) for i, T in enumerate(poses)]
    copy = pickle.loads(pickle.dumps(ik))
    assert copy.options["tol"] == 1e-9 and copy.params == {"max_starts": 50}
    _same(copy.solve(poses[0], seed=0), sequential[0])
    assert ik.replace(tol=1e-6).options["tol"] == 1e-6 and ik.options["tol"] == 1e-9
    with pytest.raises(TypeError):
        ik.options["tol"] = 1.0  # read-only
    answers = [None] * len(poses)

    def run(k):
        for i in range(k, len(poses), 4):
            answers[i] = ik.solve(poses[i], seed=i)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(answers, sequential):
        _same(a, b)
    np.testing.assert_allclose(ik.fk(sequential[0].q), beekin.fk(ur5, sequential[0].q))
    assert ik.joint_names == tuple(ur5.joint_names)


def _dh_text(a2: float) -> str:
    rows = [(0, 0, 0), (-np.pi / 2, 0, 0), (0, a2, 0.15), (-np.pi / 2, 0.02, 0.43)]
    return "".join(f"[[joints]]\nalpha = {al!r}\na = {a!r}\nd = {d!r}\nlimits = [-3.0, 3.0]\n" for al, a, d in rows)


def test_robot_file_cached_until_it_changes(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text(_dh_text(0.43))
    first = beekin.load_robot(str(path))
    assert beekin.load_robot(str(path)) is first
    assert beekin.load_robot(path) is first  # a PathLike is the same file
    q = np.array([0.1, -0.4, 0.3, 0.2])
    before = beekin.fk(first, q)[:3, 3]
    path.write_text(_dh_text(0.50))  # another link length: another size or modification time
    stat = os.stat(path)
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000))
    second = beekin.load_robot(str(path))
    assert second is not first
    assert not np.allclose(beekin.fk(second, q)[:3, 3], before)
    # beekin.solve with the path string: the robot of the current file
    target = beekin.fk(second, q)[:3, 3]
    result = beekin.solve(str(path), target, tol=1e-9, seed=1)
    assert result.success
    assert np.linalg.norm(beekin.fk(second, result.q)[:3, 3] - target) <= 1e-9


def test_results_name_their_joints():
    ur5 = beekin.load_robot("ur5")
    T = beekin.fk(ur5, np.full(ur5.dof, 0.3))
    for result in (beekin.IK(ur5).solve(T, seed=0), beekin.IK(ur5, solver="analytic").solve(T),
                   *beekin.IK(ur5, solver="analytic").solve_all(T)):
        assert result.joint_names == tuple(ur5.joint_names)
        assert list(result.named()) == list(ur5.joint_names)
        assert list(result.named().values()) == result.q.tolist()
