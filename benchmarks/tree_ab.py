"""Benchmark: the same public-API benchmarks against two source trees, interleaved, to tell whether
a change to the code (a refactoring of a compiled kernel, say) made anything slower.

Each round runs every benchmark below once with the base tree on PYTHONPATH and once with the new
tree, in an order that alternates from round to round, so that load from other jobs on a shared
machine falls on both alike. For each figure it prints the base and new medians over the rounds and
the new/base ratio of each round (median, and the spread from the lowest to the highest round),
and the ratio of the lowest figures (on a shared machine a whole run is now and then slowed by
other work; the lowest run of each tree is the one least disturbed).
Each tree runs its own copy of the benchmark scripts (benchmarks/ beside its src/). Both trees
need their numba caches warm (run any benchmark in each once first); the first round also warms
the OS caches.

    git worktree add /tmp/base <commit>    # or: git archive <commit> | tar -x -C /tmp/base
    python benchmarks/tree_ab.py --base /tmp/base --new . --rounds 3

The benchmarks: solve_puma.py (modified ABC, paper protocol, beekin.solve), full_pose_zoo.py on the
PUMA 560 (modified ABC, full pose), api_overhead.py (hybrid on the paper's targets; every
stochastic solver), collision_ik.py (hybrid with a scene: the PUMA 560 at a table), the closed form
(beekin.solve and solve_all, UR5 and the SP5 / SP6 arms) and the mimic-joint arm (see calls()); and, labelled
internal, the compiled FK pose loop and the collision kernel's link frames alone (see kernels()),
and the machine-code size of the kernels around the frame chain and the null-space move (asm()).
Needs the `bench` extra (roboticstoolbox), as those scripts do.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

FLOAT = r"([0-9.]+(?:e[-+]?[0-9]+)?)"

# (name, script arguments, [(figure label, regex with one captured number)])
JOBS = [
    ("solve_puma", ["solve_puma.py", "--runs", "300"], [
        ("mabc beekin.solve median [ms]", rf"beekin\.solve wall time per call \[ms\]: median {FLOAT}"),
        ("mabc internal search median [ms]", rf"search time \(IKResult\.time_s\) \[ms\]: median {FLOAT}"),
        ("internal: bare FK loop [ms]", rf"bare compiled FK of that many \[ms\]: {FLOAT}"),
    ]),
    ("full_pose_zoo", ["full_pose_zoo.py", "--robots", "puma560", "--runs", "20"], [
        ("mabc position, mean search time [ms]", rf"\bposition\b[^\n]* {FLOAT}(?:\n|$)"),
        ("mabc full pose, mean search time [ms]", rf"\bpose\b[^\n]* {FLOAT}(?:\n|$)"),
    ]),
    ("api_overhead", ["api_overhead.py", "--only", "paper", "solvers", "--runs", "1000", "--slow-runs", "20"], [
        ("hybrid paper beekin.solve median [us]", rf"\| public[^|]*\| {FLOAT} \|"),
        *[(f"{s} beekin.solve median [us]", rf"\| {s} \| {FLOAT} \|") for s in ("abc", "mabc", "pso", "hs", "ga")],
    ]),
    ("kernels", ["tree_ab.py", "--kernels"], [
        ("internal: FK pose, PUMA [ns]", rf"fk pose {FLOAT} ns"),
        ("internal: link frames, PUMA skeleton [ns]", rf"link frames {FLOAT} ns"),
    ]),
    ("calls", ["tree_ab.py", "--calls"], [
        *[(f"analytic {name} beekin.solve median [us]", rf"analytic {name} {FLOAT} us")
          for name in ("ur5", "sp5-arm", "sp6-arm")],
        ("analytic ur5 beekin.solve_all median [us]", rf"analytic-all ur5 {FLOAT} us"),
        ("mimic arm mabc beekin.solve median [us]", rf"mimic mabc {FLOAT} us"),
        ("mimic arm hybrid beekin.solve median [us]", rf"mimic hybrid {FLOAT} us"),
    ]),
    ("asm", ["tree_ab.py", "--asm"], [
        (f"internal: machine instructions, {name}", rf"{name} {FLOAT} instructions")
        for name in ("fk_pose_batch_into", "world_capsules", "colony_search", "polish_secondary", "clear_in_null_space")
    ]),
    ("collision", ["collision_ik.py", "--scenario", "puma-table", "--targets", "30"], [
        ("PUMA table scene: beekin.solve median [ms]", rf"beekin\.solve \(wall\)\s+[0-9.]+%\s+{FLOAT} ms"),
        ("internal: capsule-box distance [M/s]", rf"capsule-box distance alone: exact {FLOAT} M/s"),
    ]),
]


def kernels(count: int = 200_000, repeats: int = 7) -> None:
    """Internal: the compiled loops around the frame chain, timed alone (best of `repeats` over
    `count` random PUMA 560 configurations): the tool pose (fk_pose_batch_into, the chain product
    of fk_pose_scalars) and the link frames of a capsule skeleton with no pair to check
    (penetrations_into: world_capsules and nothing else)."""
    import time

    import beekin
    from beekin._kernels.collision import penetrations_into
    from beekin._kernels.fk import fk_pose_batch_into
    from beekin.problem import IKProblem

    robot = beekin.load_robot("puma560")
    qs = robot.lower + np.random.default_rng(0).random((count, robot.dof)) * (robot.upper - robot.lower)
    rec = IKProblem.create(robot, [0.4, 0.0, 0.0], geometry=beekin.RobotGeometry.skeleton(robot, 0.05),
                           self_collision=True).record
    assert len(rec.collision.pairs) == 0 and len(rec.collision.obstacles) == 0
    poses, depth = np.empty((count, 4, 4)), np.empty(count)
    calls = {"fk pose": lambda k: fk_pose_batch_into(rec.pre, rec.tip, rec.joint_types, qs[:k], poses[:k]),
             "link frames": lambda k: penetrations_into(qs[:k], rec.collision, rec.pre, rec.joint_types, depth[:k])}
    for name, call in calls.items():
        call(2)
        best = np.inf
        for _ in range(repeats):
            start = time.perf_counter()
            call(count)
            best = min(best, time.perf_counter() - start)
        print(f"{name} {best / count * 1e9:.2f} ns per configuration")


def calls(count: int = 300) -> None:
    """Public calls the frame-chain kernels serve besides the searches above: beekin.solve with the
    closed form (UR5; the SP5 and SP6 arms of analytic_speed.py) and beekin.solve_all on the UR5,
    and beekin.solve (mabc, hybrid) on the mimic-joint arm of the tests (coupled FK and Jacobian);
    the median of `count` calls over random reachable targets, after one call that compiles."""
    import time

    import beekin

    sys.path.insert(0, str(Path.cwd() / "benchmarks"))
    from analytic_speed import robot_by_name

    def median_us(call, targets):
        call(targets[0])
        times = []
        for t in targets:
            start = time.perf_counter()
            call(t)
            times.append(time.perf_counter() - start)
        return float(np.median(times)) * 1e6

    rng = np.random.default_rng(0)
    for name in ("ur5", "sp5-arm", "sp6-arm"):
        robot = robot_by_name(name)
        poses = beekin.fk_batch(robot, robot.lower + rng.random((count, 6)) * (robot.upper - robot.lower))
        print(f"analytic {name} {median_us(lambda T, robot=robot: beekin.solve(robot, T, solver='analytic'), poses):.2f} us")
        if name == "ur5":
            every = median_us(lambda T, robot=robot: beekin.solve_all(robot, T, solver="analytic"), poses)
            print(f"analytic-all ur5 {every:.2f} us")
    mimic = beekin.load_robot("tests/data/mimic_arm.urdf:base:tip")
    qs = mimic.lower + rng.random((count // 3, mimic.dof)) * (mimic.upper - mimic.lower)
    points = beekin.fk_batch(mimic, qs)[:, :3, 3]
    for solver in ("mabc", "hybrid"):
        print(f"mimic {solver} {median_us(lambda p, solver=solver: beekin.solve(mimic, p, solver=solver, seed=1), points):.2f} us")


def asm() -> None:
    """Internal: the machine code of the kernels around the frame chain and the null-space move,
    compiled afresh (NUMBA_CACHE_DIR is a new folder: code loaded from a cache cannot be read):
    instructions of each, with the number of reference-count (NRT) calls among them. Noise-free,
    unlike timings: the same count means the same work."""
    import beekin
    from beekin._kernels.collision import world_capsules
    from beekin._kernels.colony import colony_search
    from beekin._kernels.fk import fk_pose_batch_into
    from beekin._kernels.hybrid import clear_in_null_space
    from beekin._kernels.lm import polish_secondary
    from beekin.robot.collision import RobotGeometry

    puma = beekin.load_robot("puma560")
    pose = beekin.fk(puma, np.full(6, 0.3))
    beekin.solve(puma, pose, solver="mabc", seed=0, mcn=2)  # colony_search, full pose
    beekin.solve(puma, pose, solver="hybrid", seed=0, q_ref=np.zeros(6), posture_weight=0.1)  # polish_secondary
    beekin.solve(puma, pose[:3, 3], solver="hybrid", seed=0, self_collision=True,  # world_capsules, clearing
                 geometry=RobotGeometry.skeleton(puma, 0.05))
    beekin.fk_batch(puma, np.zeros((2, 6)))  # fk_pose_batch_into
    for kernel in (fk_pose_batch_into, world_capsules, colony_search, polish_secondary, clear_in_null_space):
        for code in kernel.inspect_asm().values():
            body = [line for line in code.splitlines() if line.startswith("\t") and not line.startswith("\t.")]
            nrt = sum("NRT_" in line for line in body if "call" in line)
            print(f"{kernel.__name__} {len(body)} instructions, {nrt} NRT calls")


def run(tree: Path, args: list[str]) -> str:
    env = dict(os.environ, PYTHONPATH=str((tree / "src").resolve()))
    script = Path(__file__).resolve() if args[0] == "tree_ab.py" else tree / "benchmarks" / args[0]
    with tempfile.TemporaryDirectory() as cache:
        if args[1:] == ["--asm"]:
            env["NUMBA_CACHE_DIR"] = cache
        done = subprocess.run([sys.executable, str(script), *args[1:]], env=env, capture_output=True,
                              text=True, cwd=tree)
    if done.returncode:
        raise SystemExit(f"{args[0]} failed in {tree}:\n{done.stderr[-2000:]}")
    return done.stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--base", type=Path, required=True, help="the tree before the change (has src/beekin)")
    parser.add_argument("--new", type=Path, required=True, help="the tree after it")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--only", nargs="*", choices=[name for name, _, _ in JOBS])
    parser.add_argument("--show", action="store_true", help="print each benchmark's own output too")
    if "--kernels" in sys.argv:  # the internal kernel timings, in the tree on PYTHONPATH (run by the job above)
        return kernels()
    if "--calls" in sys.argv:  # the closed-form and mimic-arm calls, likewise
        return calls()
    if "--asm" in sys.argv:  # the internal machine-code counts, likewise
        return asm()
    args = parser.parse_args()
    jobs = [job for job in JOBS if not args.only or job[0] in args.only]
    values: dict[str, dict[str, list[float]]] = {}
    for r in range(args.rounds):
        for name, script, figures in jobs:
            order = ("base", "new") if r % 2 == 0 else ("new", "base")
            for side in order:
                out = run(args.base if side == "base" else args.new, script)
                if args.show:
                    print(f"--- {name} ({side}, round {r + 1})\n{out}", flush=True)
                for label, pattern in figures:
                    match = re.search(pattern, out)
                    if match is None:
                        raise SystemExit(f"{name}: no figure {label!r} in its output:\n{out}")
                    values.setdefault(label, {"base": [], "new": []})[side].append(float(match.group(1)))
        table(values, f"after round {r + 1} of {args.rounds}: base {args.base}, new {args.new}")


def table(values: dict, title: str) -> None:
    """Print, per figure, the base and new medians and the new / base ratio of each round."""
    print(f"{title}; ratio = new / base per round (median, spread); best = lowest new / lowest base")
    print(f"{'figure':44s} {'base':>10s} {'new':>10s} {'ratio':>7s} {'spread':>13s} {'best':>6s}")
    for label, sides in values.items():
        base, new = np.array(sides["base"]), np.array(sides["new"])
        ratio = new / base
        print(f"{label:44s} {np.median(base):10.4g} {np.median(new):10.4g} {np.median(ratio):7.3f} "
              f"{ratio.min():6.3f}-{ratio.max():.3f} {new.min() / base.min():6.3f}", flush=True)


if __name__ == "__main__":
    main()
