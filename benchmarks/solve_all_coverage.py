"""Numeric solve_all on arms without a closed form: does beekin.solve_all(..., solver="hybrid") find
every branch? Random 6R arms (random modified D-H twists, lengths and offsets, limits +-pi; each
checked to have no closed-form decomposition), random reachable full poses (FK of a random in-limit
configuration). Ground truth per pose: two LM descents (the hybrid's settings) from each of
`--truth` uniform random starts, one clipped at the limits and one through the limits that span a
turn, the successes polished to 1e-12 (`polished`) and deduplicated by branch (1e-3 rad max-norm,
whole turns wrapped). Reported: the share of ground-truth branches that solve_all lists (its
answers polished likewise, within 1e-3 rad), branches per pose, the starts it ran, and
solve_all's wall time per pose (median and 90th percentile, the public call, timed with
time.perf_counter). Targets: coverage >= 99 %, median time <= 5 ms.

The figures (coverage, time) are the public beekin.solve_all's; the internals imported below
(IKProblem, get_solver, multistart.distinct_rows, branches.spread_joints) build only the ground truth
it is compared with and polish both for the comparison (timed: solve_all alone).

    python benchmarks/solve_all_coverage.py --arms 10 --poses 10 --truth 10000

--family two-parallel: random arms whose axes 2 and 3 are parallel (nothing else), and --family
xarm6: UFactory's xArm 6 as the Robotics Toolbox's data package ships it (--arms ignored), each
solved by the closed form's 1-D search (beekin.solve_all(..., solver="analytic", tol=rot_tol=1e-10));
targets there: coverage 100 %, median <= 300 us a pose.

    python benchmarks/solve_all_coverage.py --family xarm6 --poses 100 --truth 10000
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import beekin
from beekin._kernels.multistart import distinct_rows  # internal: the ground truth only
from beekin.exceptions import RobotModelError
from beekin.kinematics.decompose import decompose
from beekin.solvers.branches import spread_joints  # internal: the ground truth only
from beekin.problem import IKProblem  # internal: the ground truth only
from beekin.solvers import get_solver  # internal: the ground truth only

TARGET_COVERAGE = 0.99
TARGET_MS = 5.0


def random_arm(seed: int) -> beekin.Robot:
    """A random 6R arm (modified D-H) with no closed-form decomposition."""
    rng = np.random.default_rng(seed)
    while True:
        rows = [(rng.uniform(-np.pi, np.pi), rng.uniform(0.0, 0.4), rng.uniform(0.0, 0.3), 0.0) for _ in range(6)]
        robot = beekin.from_dh(rows, name=f"random6r_{seed}")
        try:
            decompose(robot)
        except RobotModelError:
            return robot


def two_parallel_arm(seed: int) -> beekin.Robot:
    """A random 6R arm (modified D-H) whose axes 2 and 3 are parallel, with no other structure."""
    rng = np.random.default_rng(seed)
    rows = [(rng.uniform(-np.pi, np.pi), rng.uniform(0.0, 0.4), rng.uniform(0.0, 0.3), 0.0) for _ in range(6)]
    rows[2] = (0.0, rng.uniform(0.1, 0.4), rng.uniform(-0.1, 0.1), 0.0)
    return beekin.from_dh(rows, name=f"two_parallel_{seed}")


def xarm6() -> beekin.Robot:
    """UFactory's xArm 6 from the Robotics Toolbox's data package (rtbdata, a bench dependency)."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.find_spec("rtbdata")
    if spec is None or spec.origin is None:
        raise SystemExit("--family xarm6 needs rtbdata (pip install roboticstoolbox-python)")
    return beekin.load_robot(Path(spec.origin).parent / "armer_xarm/data/xacro/robots/xarm6/xarm6.xacro")


FAMILIES = {"general": random_arm, "two-parallel": two_parallel_arm, "xarm6": lambda seed: xarm6()}


def ground_truth(robot, T, starts: int, rng) -> np.ndarray:
    """The distinct branches (k, 6) [rad] LM reaches from `starts` uniform random starts: the union of
    two descents from each, one clipped at the joint limits (the hybrid's LM as beekin.solve runs
    it) and one moving through the limits that span a turn and wrapped back (as solve_all's search
    runs it, but from uniform random starts and without its stopping rule)."""
    problem = IKProblem.create(robot, T[:3, 3], orientation=T[:3, :3])
    hybrid = get_solver("hybrid")()
    unit = rng.random((starts, 6))
    clipped, ok, _ = hybrid.branch_search(problem, robot.lower + unit * (robot.upper - robot.lower))
    opened, same = spread_joints(robot)
    opened, _, _, _ = hybrid.spread_search(problem, unit, np.zeros(6), starts, opened, same, 1e-3)
    ends = polished(robot, T, np.concatenate([opened, clipped[ok]]))
    keep = np.empty(len(ends), dtype=np.int64)
    k = distinct_rows(ends, np.ones(len(ends), dtype=bool), same, 1e-3, keep)
    return ends[keep[:k]]


def polished(robot, T, qs: np.ndarray) -> np.ndarray:
    """qs (k, 6) [rad], each moved by LM (clipped, from itself) towards the root it approximates, to
    1e-12 m / rad where LM gets there: near a singular configuration the points within 1e-6 of the
    pose spread over more than 1e-3 rad, so unpolished ends of one root would count as several
    branches. Branches are compared as roots: ground truth and solve_all's answers alike (the
    answers themselves are left as solve_all returned them)."""
    if len(qs) == 0:
        return qs
    problem = IKProblem.create(robot, T[:3, 3], orientation=T[:3, :3], tol=1e-12, rot_tol=1e-12)
    out, _, _ = get_solver("hybrid")().branch_search(problem, np.clip(qs, robot.lower, robot.upper))
    return out


def branch_gap(robot, qs: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Max-norm distances (k,) [rad] of the rows of qs (k, 6) from g (6,), differences wrapped into
    [-pi, pi) in every joint whose limits span a turn (a whole turn of it is the same pose)."""
    same = spread_joints(robot)[1]
    d = np.asarray(qs) - g
    d = np.where(same, (d + np.pi) % (2 * np.pi) - np.pi, d)
    return np.abs(d).max(axis=-1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arms", type=int, default=10)
    parser.add_argument("--poses", type=int, default=10, help="poses per arm")
    parser.add_argument("--truth", type=int, default=10_000, help="ground-truth starts per pose")
    parser.add_argument("--starts", type=int, default=None, help="solve_all's starts (default its own)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--family", choices=tuple(FAMILIES), default="general",
                        help="the arms: random ones without a closed form (the spread search), or a 1-D search family")
    args = parser.parse_args()
    searched = args.family != "general"
    options = {"solver": "analytic", "tol": 1e-10, "rot_tol": 1e-10} if searched else {"solver": "hybrid"}
    target_coverage, target_ms = (1.0, 0.3) if searched else (TARGET_COVERAGE, TARGET_MS)
    if searched:
        args.arms = 1 if args.family == "xarm6" else args.arms
    found = total = 0
    times, branches, missed_poses, ran = [], [], 0, []
    warm = FAMILIES[args.family](10_000)
    Tw = beekin.fk(warm, np.zeros(6))
    beekin.solve_all(warm, Tw[:3, 3], orientation=Tw[:3, :3], seed=0, **options)  # compile / load
    ground_truth(warm, Tw, 10, np.random.default_rng(0))
    extra = {} if args.starts is None else {"starts": args.starts}
    for a in range(args.arms):
        robot = FAMILIES[args.family](args.seed + a)
        rng = np.random.default_rng(1000 + args.seed + a)
        for p in range(args.poses):
            q = robot.lower + rng.random(6) * (robot.upper - robot.lower)
            T = beekin.fk(robot, q)
            truth = ground_truth(robot, T, args.truth, rng)
            start = time.perf_counter()
            sols = beekin.solve_all(robot, T[:3, 3], orientation=T[:3, :3], seed=p, **options, **extra)
            answers = np.array([r.q for r in sols if r.success]).reshape(-1, 6)  # every entry read
            times.append(time.perf_counter() - start)
            ran.append(sols.starts or 0)
            ours = polished(robot, T, answers)
            hit = sum(1 for g in truth if len(ours) and branch_gap(robot, ours, g).min() <= 1e-3)
            found += hit
            total += len(truth)
            branches.append(len(truth))
            missed_poses += hit < len(truth)
    ms = 1e3 * np.asarray(times)
    coverage = found / max(total, 1)
    kind = {"general": "random 6R", "two-parallel": "random two-parallel", "xarm6": "xArm 6"}[args.family]
    print(f"{args.arms} {kind} arms x {args.poses} poses, ground truth {args.truth} LM starts per pose")
    print(f"ground-truth branches per pose: mean {np.mean(branches):.2f}, max {max(branches)}")
    print(f"solve_all ({options['solver']}) coverage {100 * coverage:.2f}% ({found}/{total}; {missed_poses} poses "
          "missed a branch)")
    print(f"solve_all time per pose: median {np.median(ms):.2f} ms, p90 {np.quantile(ms, 0.9):.2f} ms, max {ms.max():.2f} ms")
    print(f"starts run per pose: median {np.median(ran):.0f}, max {max(ran)}")
    print(f"targets: coverage >= {100 * target_coverage:g}% {'met' if coverage >= target_coverage else 'MISSED'}; "
          f"median <= {target_ms:g} ms {'met' if np.median(ms) <= target_ms else 'MISSED'}")


if __name__ == "__main__":
    main()
