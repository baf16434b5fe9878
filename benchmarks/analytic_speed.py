"""Closed-form IK through the public API against EAIK (all solutions, C++), on the same random full
poses in the same run, per robot: beekin.solve(..., solver="analytic") and beekin.solve_all(...,
solver="analytic") median wall time per pose, the same solve_all with every entry's q, success and
errors read ("+ read": what a user waits for before using every answer), EAIK's IK call, and (labelled internal) the compiled
entry call alone (analytic_batch.solve_pose: every branch solved, FK-checked and settled); the share
of EAIK's in-limit solutions solve_all finds and the largest FK residual of what it returns. The four
calls are interleaved pose by pose and the whole measurement repeated `--rounds` times: each figure is
the median over rounds, with the spread (min-max of the rounds' medians) beside it.

Rows "sp5-arm" and "sp6-arm" are two fixed arms of the families solved with subproblems 5 and 6
(EAIK solves both with its own SP5 / SP6).

Then the batch closed form: beekin.solve_batch(..., solver="analytic") and beekin.solve_all_batch
on `--batch` poses with `--workers` threads (the target's figure) and with 1 thread, poses per
second (best of `--rounds`).

Every target of the closed-form work is printed as met or missed:

    python benchmarks/analytic_speed.py --poses 2000 --rounds 5 --batch 200000 --workers 2
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import beekin
from beekin._kernels.analytic_batch import solve_pose  # internal: the kernel column only
from beekin.kinematics.decompose import decompose, joint_frames
from beekin.problem import IKProblem  # internal: the kernel column only
from beekin.solvers.analytic import ROWS_SHAPE, closed_form_geometry  # internal: the kernel column only

TARGETS = {"solve_us": 15.0, "solve_all_us": 15.0, "solve_all_geo_us": 20.0, "max_err": 1e-10,
           "batch_per_s": 200_000.0}
# solve_all <= 15 us on the UR5, the PUMA 560, a spherical-wrist arm and a random decomposable 6R;
# the arms solved with subproblems 5 and 6 are held to the general solve_all target, 20 us
GEO_NAMES = ("sp5-arm", "sp6-arm")


def kuka_kr6() -> beekin.Robot:
    """A KUKA KR 6 R900-like spherical-wrist arm (standard D-H, ranges of the data sheet, joint 6 +-350 deg)."""
    d = np.deg2rad
    rows = [(-np.pi / 2, 0.025, 0.400, 0.0), (0.0, 0.455, 0.0, 0.0), (-np.pi / 2, 0.035, 0.0, 0.0),
            (np.pi / 2, 0.0, 0.420, 0.0), (-np.pi / 2, 0.0, 0.0, 0.0), (0.0, 0.0, 0.080, 0.0)]
    limits = d([(-170, 170), (-190, 45), (-120, 156), (-185, 185), (-120, 120), (-350, 350)])
    return beekin.from_dh(rows, convention="standard", limits=limits, name="kuka_kr6_like")


def random_ur_like(seed: int = 7) -> beekin.Robot:
    """A random 6R arm of the three-parallel-axes family (axes 2, 3, 4 parallel, 5 and 6 meeting):
    random lengths, offsets and twists of joints 1, 4, 5 (standard D-H), limits +-pi."""
    r = np.random.default_rng(seed)
    a = r.uniform(0.05, 0.5, 3)
    d = r.uniform(0.05, 0.3, 4)
    al = r.uniform(0.4, 2.7, 3) * r.choice([-1, 1], 3)
    rows = [(al[0], a[0], d[0], 0.0), (0.0, a[1], 0.0, 0.0), (0.0, a[2], 0.0, 0.0), (al[1], 0.0, d[1], 0.0),
            (al[2], 0.0, d[2], 0.0), (0.0, 0.0, d[3], 0.0)]
    return beekin.from_dh(rows, convention="standard", name=f"random_ur_like_{seed}")


# Two fixed arms (modified D-H: alpha, a, d [rad, m]) of the families solved with subproblems 5 and 6:
# a spherical wrist after three general axes, and three parallel axes with an offset wrist.
GEO_ARMS = {
    "sp5-arm": [(0.0, 0.0, 0.3), (-1.2, 0.15, 0.05), (0.9, 0.4, -0.1), (1.1, 0.1, 0.35), (-1.3, 0.0, 0.0),
                (1.0, 0.0, 0.0)],
    "sp6-arm": [(0.0, 0.0, 0.15), (np.pi / 2, 0.1, 0.0), (0.0, 0.42, 0.05), (0.0, 0.39, -0.03), (np.pi / 2, 0.05, 0.11),
                (-np.pi / 2, 0.08, 0.09)],
}


def robot_by_name(name: str) -> beekin.Robot:
    if name in GEO_ARMS:  # tool 0.08 m along the flange z
        tool = np.eye(4)
        tool[2, 3] = 0.08
        return beekin.from_dh(GEO_ARMS[name], tool=tool, name=name)
    return {"kuka_kr6_like": kuka_kr6, "random_ur_like": random_ur_like}.get(name, lambda: beekin.load_robot(name))()


def eaik_robot(robot):
    from eaik.IK_Homogeneous import HomogeneousRobot

    frames, tool = joint_frames(robot)  # (z along each joint's axis, origin on it: what EAIK reads)
    return HomogeneousRobot(np.concatenate([frames, tool[None]]))


def eaik_in_limits(robot, T, sol) -> np.ndarray:
    """EAIK's exact solutions of T moved into the limits (those outside, or not reproducing T, dropped)."""
    out = []
    for q in np.atleast_2d(sol.Q):  # EAIK's is_LS marks exact SP5 answers too: FK decides
        q = (q - robot.lower) % (2 * np.pi) + robot.lower
        if np.all(q <= robot.upper) and np.abs(beekin.fk(robot, q) - T).max() <= 1e-8:
            out.append(q)
    return np.array(out).reshape(-1, 6)


def speed(robot, poses: int, rounds: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    qs = robot.lower + rng.random((poses, 6)) * (robot.upper - robot.lower)
    Ts = [beekin.fk(robot, q) for q in qs]
    targets = [(T[:3, 3].copy(), T[:3, :3].copy()) for T in Ts]
    ref = eaik_robot(robot)
    geom = closed_form_geometry(IKProblem.create(robot, targets[0][0], orientation=targets[0][1]))
    empty = np.empty(0)
    p0, r0 = targets[0]
    beekin.solve(robot, p0, orientation=r0, solver="analytic")  # compile / load
    beekin.solve_all(robot, p0, orientation=r0, solver="analytic")
    medians = {"solve": [], "solve_all": [], "read": [], "kernel": [], "eaik": []}
    clock = time.perf_counter
    alls = sols = None
    for _ in range(rounds):
        t = {k: np.empty(poses) for k in medians}
        alls, sols = [], []
        for i, ((p, R), T) in enumerate(zip(targets, Ts)):
            a = clock()
            beekin.solve(robot, p, orientation=R, solver="analytic")
            b = clock()
            alls.append(beekin.solve_all(robot, p, orientation=R, solver="analytic"))
            c = clock()
            rows = np.empty(ROWS_SHAPE)
            solve_pose(geom, p, R, empty, 1, rows)
            d = clock()
            sols.append(ref.IK(T))
            e = clock()
            for r in beekin.solve_all(robot, p, orientation=R, solver="analytic"):  # every entry read
                r.q, r.success, r.position_error, r.orientation_error
            f = clock()
            t["solve"][i], t["solve_all"][i], t["kernel"][i], t["eaik"][i], t["read"][i] = (b - a, c - b, d - c, e - d,
                                                                                            f - e)
        for k in medians:
            medians[k].append(1e6 * float(np.median(t[k])))
    found = total = 0
    err = 0.0
    for T, res, sol in zip(Ts, alls, sols):
        ours = np.array([r.q for r in res if r.success]).reshape(-1, 6)
        for r in ours:
            err = max(err, float(np.abs(beekin.fk(robot, r) - T).max()))
        for q in eaik_in_limits(robot, T, sol):
            total += 1
            if len(ours) and np.abs((ours - q + np.pi) % (2 * np.pi) - np.pi).max(axis=1).min() < 1e-6:
                found += 1
    out = {k: (float(np.median(v)), min(v), max(v)) for k, v in medians.items()}
    out["branches"] = float(np.mean([len(r) for r in alls]))
    out["share"] = found / max(total, 1)
    out["err"] = err
    return out


def batch(robot, m: int, workers: int, rounds: int, seed: int) -> tuple[float, float, int]:
    rng = np.random.default_rng(seed)
    qs = robot.lower + rng.random((m, 6)) * (robot.upper - robot.lower)
    Ts = beekin.fk_batch(robot, qs)
    pos = np.ascontiguousarray(Ts[:, :3, 3])
    rot = np.ascontiguousarray(Ts[:, :3, :3])
    beekin.solve_batch(robot, pos[:10], rot[:10], solver="analytic", workers=workers)  # compile / load
    beekin.solve_all_batch(robot, pos[:10], rot[:10], workers=workers)
    one, every, entries = [], [], 0
    for _ in range(rounds):
        t = time.perf_counter()
        beekin.solve_batch(robot, pos, rot, solver="analytic", workers=workers)
        one.append(m / (time.perf_counter() - t))
        t = time.perf_counter()
        table = beekin.solve_all_batch(robot, pos, rot, workers=workers)
        every.append(m / (time.perf_counter() - t))
        entries = len(table)
    return max(one), max(every), entries


def verdict(ok: bool) -> str:
    return "met" if ok else "MISSED"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--poses", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--batch", type=int, default=200_000, help="poses of the batch measurement (0: skip)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("robots", nargs="*", default=["ur5", "puma560", "kuka_kr6_like", "random_ur_like", "sp5-arm",
                                                           "sp6-arm"])
    args = parser.parse_args()
    print(f"{args.poses} poses x {args.rounds} rounds; median [min-max over rounds] per pose, microseconds")
    print(f"{'robot':16s} {'family':>6s} {'solve':>18s} {'solve_all':>18s} {'solve_all + read':>18s} "
          f"{'kernel (internal)':>18s} {'EAIK':>18s} {'branches':>8s} {'of EAIK':>8s} {'max FK err':>10s}")
    verdicts = []
    for name in args.robots:
        robot = robot_by_name(name)
        r = speed(robot, args.poses, args.rounds, args.seed)

        def cell(k, r=r):
            m, lo, hi = r[k]
            return f"{m:6.1f} [{lo:5.1f}-{hi:5.1f}]"

        print(f"{robot.name[:16]:16s} {decompose(robot).family:6d} {cell('solve'):>18s} {cell('solve_all'):>18s} "
              f"{cell('read'):>18s} {cell('kernel'):>18s} {cell('eaik'):>18s} {r['branches']:8.2f} "
              f"{100 * r['share']:7.1f}% {r['err']:10.1e}")
        all_us = TARGETS["solve_all_geo_us" if name in GEO_NAMES else "solve_all_us"]
        verdicts += [
            (robot.name, f"solve <= {TARGETS['solve_us']:g} us", r["solve"][0], r["solve"][0] <= TARGETS["solve_us"]),
            (robot.name, f"solve_all <= {all_us:g} us", r["solve_all"][0], r["solve_all"][0] <= all_us),
            (robot.name, f"solve_all + read <= {all_us:g} us", r["read"][0], r["read"][0] <= all_us),
            (robot.name, "100% of EAIK's solutions", 100 * r["share"], r["share"] == 1.0),
            (robot.name, f"FK error <= {TARGETS['max_err']:g}", r["err"], r["err"] <= TARGETS["max_err"]),
            (robot.name, "kernel <= EAIK (us)", r["kernel"][0], r["kernel"][0] <= r["eaik"][0]),
        ]
    if args.batch:
        print(f"\nbatch: {args.batch} poses, best of {args.rounds} (poses per second); 1 thread beside "
              f"{args.workers} (the target's), for the scaling")
        for name in args.robots[:2]:
            robot = robot_by_name(name)
            for workers in sorted({1, args.workers}):
                one, every, entries = batch(robot, args.batch, workers, args.rounds, args.seed)
                print(f"{robot.name[:16]:16s} {workers} thread(s)  solve_batch {one:12,.0f}/s   solve_all_batch "
                      f"{every:12,.0f}/s ({entries / args.batch:.2f} solutions per pose)")
            verdicts += [(robot.name, f"solve_batch >= {TARGETS['batch_per_s']:,.0f}/s", one,
                          one >= TARGETS["batch_per_s"]),
                         (robot.name, f"solve_all_batch >= {TARGETS['batch_per_s']:,.0f}/s", every,
                          every >= TARGETS["batch_per_s"])]
    print("\ntargets:")
    for robot, what, value, ok in verdicts:
        print(f"  {verdict(ok):6s} {robot[:16]:16s} {what:32s} {value:.4g}")


if __name__ == "__main__":
    main()
