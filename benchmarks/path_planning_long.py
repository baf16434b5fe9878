"""A long path planned in windows: beekin.plan_path(..., window=N) on a smooth UR5 path of m
poses (a joint trajectory with a sine on top, as poses), wall time and peak resident memory.

    python benchmarks/path_planning_long.py --poses 1000000 --window 10000
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

import beekin


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--poses", type=int, default=1_000_000)
    parser.add_argument("--window", type=int, default=10_000)
    args = parser.parse_args()
    m = args.poses
    robot = beekin.load_robot("ur5")
    t = np.linspace(0.0, 1.0, m)[:, None]
    a = np.array([0.3, -1.3, 1.5, -0.6, 1.0, 0.2])
    b = np.array([0.9, -1.0, 1.1, -0.2, 1.3, 1.4])
    q = (1 - t) * a + t * b + 0.2 * np.sin(60 * np.pi * t)
    poses = beekin.fk_batch(robot, q)
    bound = 3 * np.abs(np.diff(q, axis=0)).max()
    beekin.plan_path(robot, poses=poses[:50], q0=q[0], max_step=bound, window=20)  # compile / load
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = time.perf_counter()
    plan = beekin.plan_path(robot, poses=poses, q0=q[0], max_step=bound, window=args.window)
    wall = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"{m} poses, window {args.window}: {wall:.1f} s ({wall / m * 1e6:.0f} us/pose), success {plan.success}, "
          f"switches {len(plan.switches)}, max |q - q_true| {np.abs(plan.q - q).max():.1e}; peak resident memory "
          f"{peak / 1024:.0f} MB ({before / 1024:.0f} MB before the plan, the poses included)")


if __name__ == "__main__":
    main()
