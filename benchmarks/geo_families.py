"""The families solved with IK-Geo's subproblems 5 and 6 and the redundant-arm sweep, timed against
EAIK in the same run, interleaved pose by pose (so machine load hits both alike), repeated.

Rows (all solutions of one full pose):
  - "sp5-arm", "sp6-arm" (benchmarks/analytic_speed.GEO_ARMS): beekin.solve_all(solver="analytic")
    through the public API, and (internal) the one compiled kernel call, each against EAIK's IK
    on the same pose right after it; the ratio kernel / EAIK per repeat, median and spread;
  - "search-arm" (axes 5 and 6 meet, nothing else: the 1-D search; EAIK has no decomposition
    for it, so no peer column);
  - "iiwa14 q3" / "panda q7" / "panda q3": beekin.solve_all(..., free_joint=k, samples=m) (closed
    form, or the 1-D search for panda q3, per sample), per pose, and per sample; beside them
    (internal) what classifying the locked chain at every sample would cost per sample (the sweep
    finds the decomposition once and follows it along the sweep).

    python benchmarks/geo_families.py --poses 300 --repeats 5
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import beekin
from analytic_speed import eaik_robot, robot_by_name
from beekin.kinematics.decompose import decompose_frames, joint_frames
from beekin.solvers.analytic import branch_solutions  # internal: the kernel column only
from beekin.solvers.redundant import locked_all, sweep_values  # internal: the classify column only

# axes 5 and 6 meet, nothing else (modified D-H: alpha, a, d [rad, m]): the 1-D search family
SEARCH_ARM = [(0.0, 0.0, 0.3), (-1.2, 0.15, 0.05), (0.9, 0.4, -0.1), (1.1, 0.1, 0.35), (-1.3, 0.12, 0.2),
              (1.0, 0.0, 0.0)]


def load(name):
    """One of analytic_speed.GEO_ARMS, or "search-arm" (SEARCH_ARM), each with the tool 0.08 m along
    the flange z."""
    if name == "search-arm":
        tool = np.eye(4)
        tool[2, 3] = 0.08
        return beekin.from_dh(SEARCH_ARM, tool=tool, name=name)
    return robot_by_name(name)


def _median_us(times):
    return 1e6 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--poses", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--samples", type=int, default=64, help="free-joint samples of the sweep rows")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--sweeps-only", action="store_true", help="only the redundant arms' sweep rows")
    args = parser.parse_args()
    if not args.sweeps_only:
        families(args)
    sweeps(args)


def families(args) -> None:
    """The sp5-arm, sp6-arm and search-arm rows."""
    print(f"{'arm':10s} {'solve_all us':>12s} {'kernel us':>10s} {'EAIK us':>8s} {'kernel/EAIK (min-max)':>24s}")
    for name in ("sp5-arm", "sp6-arm"):
        robot = load(name)
        rng = np.random.default_rng(args.seed)
        qs = robot.lower + rng.random((args.poses, 6)) * (robot.upper - robot.lower)
        Ts = [beekin.fk(robot, q) for q in qs]
        ref = eaik_robot(robot)
        beekin.solve_all(robot, Ts[0][:3, 3], orientation=Ts[0][:3, :3], solver="analytic")
        t_all, t_k, t_e, ratios = [], [], [], []
        for _ in range(args.repeats):
            rk, re_ = [], []
            for T in Ts:
                p, R = T[:3, 3].copy(), T[:3, :3].copy()
                t = time.perf_counter()
                beekin.solve_all(robot, p, orientation=R, solver="analytic")
                t_all.append(time.perf_counter() - t)
                t = time.perf_counter()
                branch_solutions(robot, T)
                rk.append(time.perf_counter() - t)
                t = time.perf_counter()
                ref.IK(T)
                re_.append(time.perf_counter() - t)
            t_k += rk
            t_e += re_
            ratios.append(np.median(rk) / np.median(re_))
        print(f"{name:10s} {_median_us(t_all):12.1f} {_median_us(t_k):10.1f} {_median_us(t_e):8.1f} "
              f"{np.median(ratios):10.2f} ({min(ratios):.2f}-{max(ratios):.2f})")
    robot = load("search-arm")
    rng = np.random.default_rng(args.seed)
    qs = robot.lower + rng.random((max(args.poses // 5, 10), 6)) * (robot.upper - robot.lower)
    Ts = [beekin.fk(robot, q) for q in qs]
    beekin.solve_all(robot, Ts[0][:3, 3], orientation=Ts[0][:3, :3], solver="analytic")
    t_all, t_k = [], []
    for _ in range(args.repeats):
        for T in Ts:
            t = time.perf_counter()
            beekin.solve_all(robot, T[:3, 3].copy(), orientation=T[:3, :3].copy(), solver="analytic")
            t_all.append(time.perf_counter() - t)
            t = time.perf_counter()
            branch_solutions(robot, T)
            t_k.append(time.perf_counter() - t)
    print(f"{'search-arm':10s} {_median_us(t_all):12.1f} {_median_us(t_k):10.1f} {'-':>8s} {'(no EAIK decomposition)':>24s}")


def sweeps(args) -> None:
    """The redundant arms' sweep rows."""
    print(f"\nsweeps, {args.samples} samples: beekin.solve_all(..., free_joint=k, samples={args.samples})")
    print(f"{'arm':10s} {'per pose ms':>12s} {'per sample us':>14s} {'classify us':>12s} {'solutions':>10s} "
          f"{'branches':>9s}  method")
    for name, k in (("iiwa14", 2), ("panda", 6), ("panda", 2)):
        robot = beekin.load_robot(name)
        rng = np.random.default_rng(args.seed)
        qs = robot.lower + (0.1 + 0.8 * rng.random((max(args.poses // 20, 5), 7))) * (robot.upper - robot.lower)
        Ts = [beekin.fk(robot, q) for q in qs]
        beekin.solve_all(robot, Ts[0][:3, 3], orientation=Ts[0][:3, :3], free_joint=k, samples=args.samples)
        times, counts, branches = [], [], []
        for _ in range(args.repeats):
            for T in Ts:
                t = time.perf_counter()
                out = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], free_joint=k, samples=args.samples)
                times.append(time.perf_counter() - t)
                counts.append(len(out))
                branches.append(len(out.sweep.branches))
        med = float(np.median(times))
        # internal: what classifying the locked chain afresh would add per sample (the sweep finds its
        # decomposition once and follows it, solvers/redundant._Followed)
        frames, tool = joint_frames(robot)
        values = sweep_values(robot, k, args.samples)
        F, tools = locked_all(frames, tool, int(robot.joint_types[k]), k, values)
        classify = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            for j in range(len(values)):
                decompose_frames(robot.name, F[j], tools[j])
            classify.append((time.perf_counter() - t) / len(values))
        print(f"{name + ' q' + str(k + 1):10s} {1e3 * med:12.1f} {1e6 * med / args.samples:14.1f} "
              f"{_median_us(classify):12.1f} {np.median(counts):10.0f} {np.median(branches):9.0f}  {out.sweep.method}")


if __name__ == "__main__":
    main()
