"""Seeded answers through the public API, saved for a before/after bit-identity check of a change
that must not change any answer: every solver, the closed forms, tool points, q_ref, scenes and
self-collision, a mimic arm, batches, paths, solve_all and a redundant arm's sweep.

    python benchmarks/seeded_answers.py before.pkl          # on the old tree
    python benchmarks/seeded_answers.py after.pkl           # on the new tree
    python benchmarks/seeded_answers.py --compare before.pkl after.pkl
"""
import pickle
import sys
from pathlib import Path

import numpy as np

import beekin
from beekin import fk

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"

def compare(a_path, b_path) -> int:
    with open(a_path, "rb") as fa, open(b_path, "rb") as fb:
        a, b = pickle.load(fa), pickle.load(fb)
    bad = 0
    for k in a:
        if k not in b or not same(a[k], b[k]):
            print("differs:", k)
            bad += 1
    print(len(a), "compared,", bad, "differ")
    return 1 if bad else 0


def same(x, y) -> bool:
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        return np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True)
    if isinstance(x, (tuple, list)):
        return len(x) == len(y) and all(same(p, q) for p, q in zip(x, y))
    if isinstance(x, float) and isinstance(y, float) and x != x and y != y:
        return True
    return x == y


if __name__ == "__main__" and sys.argv[1] == "--compare":
    sys.exit(compare(sys.argv[2], sys.argv[3]))


def snapshot(out_file) -> None:
    out = {}
    puma = beekin.load_robot("puma560")
    ur5 = beekin.load_robot("ur5")
    panda = beekin.load_robot("panda")
    mimic = beekin.load_robot(str(DATA / "mimic_arm.urdf") + ":base:tip")
    col = beekin.load_robot(str(DATA / "collision_arm.urdf"))

    def qs(robot, k, seed):
        r = np.random.default_rng(seed)
        return robot.lower + r.random((k, robot.dof)) * (robot.upper - robot.lower)

    def rec(name, r):
        if isinstance(r, beekin.IKResult):
            out[name] = (np.array(r.q), r.position_error, r.orientation_error, r.success, r.nfev, r.nit, str(r.status), r.message,
                         r.min_clearance, r.collision_free)
        else:
            out[name] = r

    for robot in (puma, ur5, panda, mimic):
        for i, q in enumerate(qs(robot, 4, 1)):
            T = fk(robot, q)
            for solver in ("hybrid", "mabc", "abc", "pso", "hs", "ga"):
                kw = dict(mcn=30) if solver in ("mabc", "abc") else {}
                if solver in ("pso", "hs", "ga") and i > 0:
                    continue
                rec(f"{robot.name}-{solver}-pos-{i}", beekin.solve(robot, T[:3, 3].copy(), solver=solver, seed=i, **kw))
            rec(f"{robot.name}-hyb-pose-{i}", beekin.solve(robot, T, seed=i))
            rec(f"{robot.name}-hyb-pose-x0-{i}", beekin.solve(robot, T, seed=i, x0=q + 0.05))
            rec(f"{robot.name}-hyb-pose-ow-{i}", beekin.solve(robot, T, seed=i, orientation_weight=0.3, tol=1e-9, rot_tol=1e-9))
            rec(f"{robot.name}-hyb-tool-{i}", beekin.solve(robot, T[:3, 3].copy(), seed=i, tool=[0, 0, 0.05]))
            rec(f"{robot.name}-hyb-qref-{i}", beekin.solve(robot, T[:3, 3].copy(), seed=i, q_ref=q, posture_weight=0.01))
            rec(f"{robot.name}-hyb-gen-{i}", beekin.solve(robot, T, seed=np.random.default_rng(i)) .success)
            if robot in (puma, ur5):
                rec(f"{robot.name}-an-{i}", beekin.solve(robot, T, solver="analytic"))
                rec(f"{robot.name}-an-x0-{i}", beekin.solve(robot, T, solver="analytic", x0=q))
                s = beekin.solve_all(robot, T, solver="analytic")
                rec(f"{robot.name}-all-an-{i}", np.array([r.q for r in s]))
                s = beekin.solve_all(robot, T, solver="analytic", x0=q, max_solutions=3)
                rec(f"{robot.name}-all-an-x0-{i}", (np.array([r.q for r in s]), s.warning))
            if robot is not panda:
                s = beekin.solve_all(robot, T, seed=i)
                rec(f"{robot.name}-all-hyb-{i}", (np.array([r.q for r in s]), s.starts, s.warning))
        Q = qs(robot, 20, 2)
        Ts = np.array([fk(robot, q) for q in Q])
        b = beekin.solve_batch(robot, Ts[:, :3, 3], seed=3)
        rec(f"{robot.name}-batch-pos", (b.q, b.success, b.nfev))
        b = beekin.solve_batch(robot, Ts, seed=4, x0=Q[0])
        rec(f"{robot.name}-batch-pose", (b.q, b.success, b.nfev))
        b = beekin.solve_batch(robot, Ts[:5], seed=4, solver="mabc", mcn=20, workers=2)
        rec(f"{robot.name}-batch-mabc", (b.q, b.success, b.nfev))
        # a path along a line
        q0 = Q[0]
        T0 = fk(robot, q0)
        path = np.repeat(T0[None], 10, axis=0)
        path[:, 0, 3] += np.linspace(0, 0.05, 10)
        p = beekin.solve_path(robot, path, q0=q0)
        rec(f"{robot.name}-path", (p.q, p.success, p.steps))
        p = beekin.solve_path(robot, path[:, :3, 3], seed=5)
        rec(f"{robot.name}-path-pos", (p.q, p.success))

    # scenes and self-collision
    scene = beekin.Scene().add_sphere([0.3, 0.0, 0.3], 0.08, name="ball")
    for i, q in enumerate(qs(col, 4, 7)):
        T = fk(col, q)
        rec(f"col-self-{i}", beekin.solve(col, T[:3, 3].copy(), seed=i, self_collision=True))
        rec(f"col-scene-{i}", beekin.solve(col, T[:3, 3].copy(), seed=i, scene=scene))
        rec(f"col-scene-pose-{i}", beekin.solve(col, T, seed=i, scene=scene, self_collision=True))
        s = beekin.solve_all(col, T[:3, 3].copy(), seed=i, self_collision=True, attempts=10)
        rec(f"col-all-{i}", (np.array([r.q for r in s]), [r.collision_free for r in s]))
    Qc = qs(col, 8, 8)
    b = beekin.solve_batch(col, np.array([fk(col, q)[:3, 3] for q in Qc]), seed=1, self_collision=True)
    rec("col-batch", (b.q, b.success, b.min_clearance))
    # redundant sweep
    T = fk(panda, qs(panda, 1, 9)[0])
    s = beekin.solve_all(panda, T, free_joint=2, samples=16)
    rec("panda-sweep", np.array([r.q for r in s]))
    rec("ur5-all-batch", beekin.solve_all_batch(ur5, np.array([fk(ur5, q) for q in qs(ur5, 5, 3)])).q)
    with open(out_file, "wb") as f:
        pickle.dump(out, f)
    print(len(out), "entries")


if __name__ == "__main__" and sys.argv[1] != "--compare":
    snapshot(sys.argv[1])
