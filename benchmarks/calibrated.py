"""solve_all on calibrated arms: a UR5, a PUMA 560 and a KUKA KR 6-like arm whose D-H parameters are
moved as a factory calibration moves them (every a, d by up to 0.5 mm, every alpha, theta by up to
0.05 degree, uniformly at random, a new draw per arm). No exact closed form applies; the nominal
chain's closed form, polished on the true chain (beekin.solvers.nominal), does.

Per pose, through the public API the way users call it (`beekin.IK(robot, solver=..., tol=1e-10,
rot_tol=1e-10).solve_all(T)`, then every entry's q, success and errors read), interleaved pose by
pose (the order rotating; every pose's ground truth computed before any clock runs): solver="analytic", the default solver (hybrid: its solve_all takes the same route on such an
arm), and the spread search the default solve_all ran on these arms before (the hybrid given
joint_weights, which keeps it on its general route), all with seed 0; and, as the yardstick of the
machine's speed in the same run, the uncalibrated (textbook) arm's exact closed form at the same
configuration (solver="analytic"). Reported: the share of the
ground truth's roots each lists (answers polished to 1e-12 and matched within 1e-3 rad), the
largest FK residual of any answer on the true chain, the poses where the spread search filled in,
and the time per pose (median, mean, 90th and 99th percentile).

Ground truth per pose: LM descents (the hybrid's settings) from `--truth` uniform random starts, one
clipped at the limits and one through the limits that span a turn, polished to 1e-12 and
deduplicated by branch (1e-3 rad, whole turns wrapped), as benchmarks/solve_all_coverage.py.

    python benchmarks/calibrated.py --arms 3 --poses 200 --truth 1000
    python benchmarks/calibrated.py --timing-only --arms 3 --poses 1000

`--batch N`: beekin.solve_all_batch on a calibrated UR5 over N poses (FK of random configurations
within the limits), with 2 threads and 1 (the nominal closed form, polished, in one compiled
parallel call, the poses where the spread search fills in solved by solve_all one by one), against
the per-target loop solve_all_batch ran before on such an arm (the same call with a solve_all
option stated at its default, distinct_tol=1e-3, which keeps it on that loop), in the same run, and
the textbook UR5's exact closed form as the yardstick; the tables are compared entry by entry.

    python benchmarks/calibrated.py --batch 20000
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

import beekin

sys.path.insert(0, os.path.dirname(__file__))
from solve_all_coverage import branch_gap, ground_truth, polished  # noqa: E402  (the ground truth; internals)

# internals, for the row labelled "compiled call alone" (the batch kernel without the fill-in) and the
# count of poses that need the fill-in; every other figure comes from the public calls
from beekin._kernels.threads import set_threads  # noqa: E402
from beekin.solvers.nominal import fills_in, nominal_chain, nominal_geometry, solve_many_rows  # noqa: E402

TARGET_US = 25.0
TARGET_BATCH = 100_000  # poses/s of solve_all_batch on a calibrated UR5, 2 threads


def kuka_kr6() -> beekin.Robot:
    """A KUKA KR 6 R900-like spherical-wrist arm (as benchmarks/analytic_speed.py)."""
    rows = [(-np.pi / 2, 0.025, 0.400, 0.0), (0.0, 0.455, 0.0, 0.0), (-np.pi / 2, 0.035, 0.0, 0.0),
            (np.pi / 2, 0.0, 0.420, 0.0), (-np.pi / 2, 0.0, 0.0, 0.0), (0.0, 0.0, 0.080, 0.0)]
    limits = np.deg2rad([(-170, 170), (-190, 45), (-120, 156), (-185, 185), (-120, 120), (-350, 350)])
    return beekin.from_dh(rows, convention="standard", limits=limits, name="kuka_kr6_like")


BASES = {"ur5": lambda: beekin.load_robot("ur5"), "puma560": lambda: beekin.load_robot("puma560"),
         "kuka_kr6_like": kuka_kr6}


def calibrated(robot: beekin.Robot, seed: int, length: float = 5e-4, angle: float = math.radians(0.05)) -> beekin.Robot:
    """robot with every a, d moved by up to `length` [m] and every alpha, theta by up to `angle` [rad]."""
    rng = np.random.default_rng(seed)
    dh = np.array(robot.dh, dtype=float)
    dh[:, 0] += rng.uniform(-angle, angle, 6)
    dh[:, 3] += rng.uniform(-angle, angle, 6)
    dh[:, 1] += rng.uniform(-length, length, 6)
    dh[:, 2] += rng.uniform(-length, length, 6)
    return beekin.from_dh(dh, convention=robot.convention, limits=np.c_[robot.lower, robot.upper],
                          name=f"{robot.name}_calibrated_{seed}")


def read_all(sols) -> None:
    """What a user waits for: every entry's q, success and errors."""
    for r in sols:
        r.q, r.success, r.position_error, r.orientation_error


def options_of(column: str) -> dict:
    """The spread-search column keeps the hybrid on its general route (joint_weights given)."""
    return {"joint_weights": np.ones(6)} if column.startswith("spread") else {}


def timed(ik, T, **options):
    start = time.perf_counter()
    sols = ik.solve_all(T, seed=0, **options)
    read_all(sols)
    return time.perf_counter() - start, sols


def timing_only(args) -> None:
    """solve_all + read per pose, each IK in a loop of its own over precomputed poses."""
    print(f"solve_all(solver='analytic') + read, tol = rot_tol = 1e-10, {args.arms} arms x {args.poses} poses, "
          "each loop alone")
    for family, make in BASES.items():
        loops = [("calibrated", [calibrated(make(), args.seed + 100 * a + 1) for a in range(args.arms)]),
                 ("textbook arm", [make()])]
        for label, robots in loops[1:] if args.textbook_only else loops:
            times, filled = [], 0
            for robot in robots:
                ik = beekin.IK(robot, solver="analytic", tol=1e-10, rot_tol=1e-10)
                rng = np.random.default_rng(args.seed)
                poses = [beekin.fk(robot, robot.lower + rng.random(6) * (robot.upper - robot.lower))
                         for _ in range(args.poses)]
                for T in poses[:20]:  # compiled or loaded, warm
                    timed(ik, T)
                for T in poses:
                    elapsed, sols = timed(ik, T)
                    times.append(elapsed)
                    filled += sols.route is not None and "filled" in sols.route
            us = 1e6 * np.asarray(times)
            print(f"{family:15s} {label:13s} median {np.median(us):7.1f} us  mean {us.mean():7.1f}  p90 "
                  f"{np.quantile(us, 0.9):7.1f}  p99 {np.quantile(us, 0.99):8.1f}  spread filled in {filled}/{len(us)}")


def same_tables(a, b) -> bool:
    """Whether two SolutionTables hold the same entries, bit for bit, and the same warnings."""
    names = ("row", "branch", "q", "position_error", "orientation_error", "success", "copies", "fun")
    return all(np.array_equal(getattr(a, n), getattr(b, n)) for n in names) and a.warnings == b.warnings


def batch(args) -> None:
    """solve_all_batch throughput on a calibrated UR5: the compiled route (2 and 1 threads) against
    the per-target loop, and the textbook UR5, in one run."""
    robot = calibrated(beekin.load_robot("ur5"), args.seed + 1)
    textbook = beekin.load_robot("ur5")
    rng = np.random.default_rng(args.seed)
    Q = robot.lower + rng.random((args.batch, 6)) * (robot.upper - robot.lower)
    poses = np.array([beekin.fk(robot, q) for q in Q])
    exact = np.array([beekin.fk(textbook, q) for q in Q])
    options = {"tol": 1e-10, "rot_tol": 1e-10, "seed": 0}
    print(f"solve_all_batch, calibrated UR5 (seed {args.seed + 1}), {args.batch} poses (FK of random q), "
          f"tol = rot_tol = 1e-10; load average {os.getloadavg()[0]:.2f}")
    beekin.solve_all_batch(robot, poses=poses[:50], workers=2, **options)  # compiled or loaded
    beekin.solve_all_batch(textbook, poses=exact[:50], workers=2, **options)
    runs = {}
    for label, workers in (("compiled, 2 threads", 2), ("compiled, 1 thread", 1)):
        start = time.perf_counter()
        runs[label] = beekin.solve_all_batch(robot, poses=poses, workers=workers, **options)
        runs[label + " wall"] = time.perf_counter() - start
    start = time.perf_counter()
    runs["per-target loop"] = beekin.solve_all_batch(robot, poses=poses, distinct_tol=1e-3, **options)
    runs["per-target loop wall"] = time.perf_counter() - start
    for workers in (2, 1):
        start = time.perf_counter()
        beekin.solve_all_batch(textbook, poses=exact, workers=workers, **options)
        runs[f"textbook UR5, {workers} thread{'s' if workers > 1 else ''}"] = None
        runs[f"textbook UR5, {workers} thread{'s' if workers > 1 else ''} wall"] = time.perf_counter() - start
    before = runs["per-target loop"]
    problem = beekin.IK(robot, solver="analytic", tol=1e-10, rot_tol=1e-10).problem(poses[0])
    _, counts, stats = solve_many_rows(nominal_geometry(problem, nominal_chain(robot)), poses[:, :3, 3].copy(),
                                       poses[:, :3, :3].copy(), 1)
    print(f"poses where the spread search fills in (solved by solve_all one by one): "
          f"{int(fills_in(counts, stats).sum())}/{args.batch}")
    geometry = nominal_geometry(problem, nominal_chain(robot))
    for workers in (2, 1):  # the compiled call alone, every pose (what the table costs without the fill-in)
        previous = set_threads(workers)
        try:
            start = time.perf_counter()
            solve_many_rows(geometry, poses[:, :3, 3].copy(), poses[:, :3, :3].copy(), 1)
            wall = time.perf_counter() - start
        finally:
            set_threads(previous)
        print(f"{'compiled call alone, ' + str(workers) + ' thr':26s} {args.batch / wall:10.0f} poses/s  ({wall:.3f} s)"
              "  (the fill-in poses' solve_all left out)")
    for label in [k for k in runs if not k.endswith(" wall")]:
        wall = runs[label + " wall"]
        table = runs[label]
        extra = ""
        if table is not None:
            extra = f"  entries {len(table)}  reached {int(table.success.sum())}"
            if table is not before:
                extra += f"  equal to the loop's: {same_tables(table, before)}"
        print(f"{label:26s} {args.batch / wall:10.0f} poses/s  ({wall:.3f} s){extra}")
    rate = args.batch / runs["compiled, 2 threads wall"]
    print(f"goal: >= {TARGET_BATCH:,} poses/s with 2 threads: {'met' if rate >= TARGET_BATCH else 'missed'} "
          f"({rate:,.0f}); load average {os.getloadavg()[0]:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arms", type=int, default=4, help="calibrated arms per family")
    parser.add_argument("--poses", type=int, default=250, help="poses per arm")
    parser.add_argument("--truth", type=int, default=2000, help="ground-truth starts per pose")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-spread", action="store_true", help="skip the spread-search column")
    parser.add_argument("--timing-only", action="store_true",
                        help="no ground truth: each arm's solve_all (analytic) timed alone, pose after pose, "
                             "then the textbook arm's in its own loop (no other kernel between the calls)")
    parser.add_argument("--textbook-only", action="store_true",
                        help="with --timing-only: the textbook arms alone (runs on a tree without the nominal route, "
                             "to compare two trees: PYTHONPATH=<tree>/src)")
    parser.add_argument("--batch", type=int, default=0, metavar="N",
                        help="solve_all_batch on a calibrated UR5 over N poses, 2 and 1 threads, against the per-target loop")
    args = parser.parse_args()
    if args.batch:
        return batch(args)
    if args.timing_only:
        return timing_only(args)
    print(f"calibration offsets: a, d up to 0.5 mm, alpha, theta up to 0.05 deg; {args.arms} arms per family x "
          f"{args.poses} poses; ground truth {args.truth} LM starts per pose; tol = rot_tol = 1e-10")
    print(f"{'arm':15s} {'route':17s} {'coverage':>18s} {'max FK err':>10s} {'filled':>7s} "
          f"{'median us':>9s} {'mean us':>9s} {'p90 us':>9s} {'p99 us':>9s}")
    columns = ["analytic", "default"] + ([] if args.no_spread else ["spread search"])
    exact_column = "textbook arm"  # the uncalibrated arm's exact closed form (solver="analytic"), same q, same run
    for family, make in BASES.items():
        stats = {c: {"t": [], "hit": 0, "err": 0.0, "filled": 0} for c in columns + [exact_column]}
        total = 0
        exact = beekin.IK(make(), solver="analytic", tol=1e-10, rot_tol=1e-10)
        for a in range(args.arms):
            robot = calibrated(make(), args.seed + 100 * a + 1)
            iks = {"analytic": beekin.IK(robot, solver="analytic", tol=1e-10, rot_tol=1e-10),
                   "default": beekin.IK(robot, tol=1e-10, rot_tol=1e-10), exact_column: exact}
            iks["spread search"] = iks["default"]
            rng = np.random.default_rng(args.seed + a)
            qs = [robot.lower + rng.random(6) * (robot.upper - robot.lower) for _ in range(args.poses)]
            poses = [beekin.fk(robot, q) for q in qs]
            truths = [ground_truth(robot, T, args.truth, rng) for T in poses]  # before any clock runs
            warm = beekin.fk(robot, 0.5 * (robot.lower + robot.upper))
            for c in columns:  # compiled or loaded before the clock starts
                timed(iks[c], warm, **options_of(c))
            timed(exact, beekin.fk(exact.robot, np.zeros(6)))
            order = columns + [exact_column]
            answers = {c: [] for c in columns}
            for p, (q, T, truth) in enumerate(zip(qs, poses, truths)):
                total += len(truth)
                turn = order[p % len(order):] + order[:p % len(order)]  # interleaved, the order rotating
                for c in turn:
                    if c == exact_column:  # the textbook arm at the same configuration
                        stats[c]["t"].append(timed(exact, beekin.fk(exact.robot, q))[0])
                        continue
                    elapsed, sols = timed(iks[c], T, **options_of(c))
                    s = stats[c]
                    s["t"].append(elapsed)
                    s["filled"] += sols.route is not None and "filled" in sols.route
                    answers[c].append([r.q for r in sols if r.success])
            for c in columns:  # checked after the clocks (the polish is a parallel kernel: its threads linger)
                s = stats[c]
                for T, truth, ok in zip(poses, truths, answers[c]):
                    for q in ok:
                        s["err"] = max(s["err"], float(np.abs(beekin.fk(robot, q) - T)[:3].max()))
                    ours = polished(robot, T, np.array(ok).reshape(-1, 6))
                    s["hit"] += sum(1 for g in truth if len(ours) and branch_gap(robot, ours, g).min() <= 1e-3)
        for c in columns + [exact_column]:
            s = stats[c]
            us = 1e6 * np.asarray(s["t"])
            if c == exact_column:
                cov, err, filled = "-", "-", "-"
            else:
                cov = f"{100 * s['hit'] / max(total, 1):.2f}% ({s['hit']}/{total})"
                err, filled = f"{s['err']:.1e}", str(s["filled"])
            print(f"{family:15s} {c:17s} {cov:>18s} {err:>10s} {filled:>7s} {np.median(us):9.1f} "
                  f"{us.mean():9.1f} {np.quantile(us, 0.9):9.1f} {np.quantile(us, 0.99):9.1f}")
    print(f"goal: 100 % of the ground truth's branches, every one to 1e-10; <= {TARGET_US:g} us per pose")


if __name__ == "__main__":
    main()
