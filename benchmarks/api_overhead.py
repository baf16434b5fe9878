"""Benchmark: what the public call costs above the compiled search, per solver, in one run.

For each target the variants run back to back in a rotating order (interleaved, so that load from
other jobs on a shared machine falls on all of them alike):

- public: ``ik.solve(...)`` on a ``beekin.IK`` built once, and ``beekin.solve(...)``, the one-off
  shortcut, with the arguments users pass (targets as views of a pose ``T[:3, 3]``, ``T[:3, :3]``
  or as copies; options as ``float``, ``np.float64`` or ``int``);
- internal, create + solve: ``IKProblem.create`` then ``Solver.solve_seeded`` (labelled internal);
- internal, search only: ``Solver.solve_seeded`` on a problem built beforehand (labelled internal);
- internal, compiled kernel: the one compiled call ik.solve makes (``_kernels.entry.hybrid_checked``:
  search, settling, FK re-check) on arguments prepared beforehand (labelled internal);
- peer: the Robotics Toolbox for Python's ``ets.ik_LM`` (C++) on the same target, where relevant.

Each protocol ends with its targets, met or missed; the spread is the range of the per-block
medians (the runs split into --blocks blocks), so a loaded machine shows as a wide range.

Protocols:
    paper: PUMA 560 (Table 1), position only, tol 1e-12 m (the hybrid; rtb ik_LM beside it);
    options: the same targets, ``beekin.solve`` with its options as float, np.float64 or int and its
           target as a view or a copy, and ``ik.solve``, each against the kernel alone;
    warm:  Panda full pose along a path, each pose seeded by the previous answer
           (``x0=prev``; rtb ``ik_LM(T, q0=prev)``), and ``solve_path`` on the same poses in pieces;
    limit: ``time_limit=0.001`` on an unreachable target: wall time and status;
    solvers: every registered stochastic solver on the paper's targets with its defaults
           (public vs internal only; these take milliseconds, so fewer runs);
    path:  a robot file given as a path string against the loaded Robot;
    cli:   `beekin solve-batch` on a CSV in a fresh process (wall time, CPU time, peak memory); not in the
           default set.

    python benchmarks/api_overhead.py --runs 2000 --slow-runs 30
    python benchmarks/api_overhead.py --only paper warm limit --runs 10000   # the targets
    python benchmarks/api_overhead.py --runs 2000 --markdown docs/benchmarks.md
    python benchmarks/api_overhead.py --only cli --cli-rows 100000   # the CLI on a CSV, fresh process

Needs the `bench` extra (roboticstoolbox).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import beekin
from beekin import _seeding  # internal: the seeds the public call uses, for the internal variants
from beekin._kernels.entry import hybrid_checked  # internal: the compiled call beekin.solve makes
from beekin.problem import IKProblem  # internal
from beekin.solvers import get_solver  # internal

sys.path.insert(0, str(Path(__file__).resolve().parent))
from hybrid_vs_rtb import rtb_ets  # noqa: E402  (the toolbox model, FK-checked against beekin's)


BLOCKS = 5  # per-block medians give the spread (set by --blocks)


def interleaved(variants: dict, count: int) -> dict:
    """Run variants[name](i) for i in range(count), rotating the order per i. Returns name -> (count,) [s]."""
    names = list(variants)
    times = {name: np.empty(count) for name in names}
    for i in range(count):
        shift = i % len(names)
        for name in names[shift:] + names[:shift]:
            start = time.perf_counter()
            variants[name](i)
            times[name][i] = time.perf_counter() - start
    return times


def spread(times: dict, name: str, ref: str, blocks: int) -> tuple[float, float, float]:
    """(median ratio, lowest and highest per-block median ratio) of times[name] to times[ref]."""
    ratios = [np.median(a) / np.median(b) for a, b in zip(np.array_split(times[name], blocks),
                                                           np.array_split(times[ref], blocks))]
    return float(np.median(times[name]) / np.median(times[ref])), min(ratios), max(ratios)


def verdict(label: str, value: float, limit: float, detail: str) -> str:
    return f"- {label}: {detail} (target <= {limit:g}): **{'met' if value <= limit else 'missed'}**"


def rows(title: str, times: dict, peer: str | None) -> list[str]:
    out = [f"### {title}", "", "| call | median [us] | vs " + (peer or "public") + " |", "|---|---|---|"]
    ref = np.median(times[peer or "public"])
    for name, t in times.items():
        out.append(f"| {name} | {1e6 * np.median(t):.1f} | {np.median(t) / ref:.2f}x |")
    return out + [""]


def _kernel_call(ik, robot, tol: float):
    """The compiled call ik.solve makes, on arguments prepared beforehand (internal): a function of
    (position (3,), seed) -> the kernel's outputs."""
    prepared = ik.prepared(False)
    no_start, out = np.empty(0), np.empty(robot.dof)
    identity = np.eye(3)
    settings = prepared.settings

    def call(position, i):
        return hybrid_checked(prepared.kernel_problem, position, identity, False, tol, tol, settings, no_start,
                              _seeding.seed_words(i), 0, True, out)
    return call


def paper(runs: int, seed: int) -> list[str]:
    robot = beekin.load_robot("puma560")
    ets = rtb_ets(robot)
    rng = np.random.default_rng(seed)
    qs = robot.lower + rng.random((runs, robot.dof)) * (robot.upper - robot.lower)
    poses = beekin.fk_batch(robot, qs)
    engine = get_solver("hybrid")()
    built = [IKProblem.create(robot, T[:3, 3], tol=1e-12) for T in poses]
    ik = beekin.IK(robot, tol=1e-12)
    kernel_call = _kernel_call(ik, robot, 1e-12)
    points = np.ascontiguousarray(poses[:, :3, 3])  # (the kernel alone is handed prepared copies)
    tol = 0.5 * 1e-12 ** 2
    mask = [1, 1, 1, 0, 0, 0]
    public, ik_name, kernel, peer = ("public `beekin.solve(robot, T[:3, 3], tol=1e-12, seed=i)`",
                                     "public `ik.solve(T[:3, 3], seed=i)`",
                                     "internal: compiled kernel `hybrid_checked` (prepared arguments)", "rtb `ets.ik_LM`")
    variants = {
        public: lambda i: beekin.solve(robot, poses[i][:3, 3], tol=1e-12, seed=i),
        ik_name: lambda i: ik.solve(poses[i][:3, 3], seed=i),
        "internal: `IKProblem.create` + `solve_seeded`": lambda i: engine.solve_seeded(
            IKProblem.create(robot, poses[i][:3, 3], tol=1e-12), _seeding.kernel_seed(i)),
        "internal: `solve_seeded` on a built problem": lambda i: engine.solve_seeded(built[i], _seeding.kernel_seed(i)),
        kernel: lambda i: kernel_call(points[i], i),
        peer: lambda i: ets.ik_LM(poses[i], tol=tol, mask=mask, joint_limits=True, ilimit=30, slimit=100),
    }
    interleaved(variants, 20)  # compile / load / warm every route
    times = interleaved(variants, runs)
    ratio, low, high = spread(times, public, peer, BLOCKS)
    return rows(f"Paper protocol (PUMA 560, position, 1e-12 m), hybrid, {runs} targets", times, peer) + [
        verdict("`beekin.solve` / ik_LM, median", ratio, 0.45, f"{ratio:.2f}x (blocks {low:.2f}-{high:.2f}x)"), ""]


def options(runs: int, seed: int) -> list[str]:
    """What the public calls cost above the kernel alone, with the options and targets in the forms
    users pass them. Each public call alternates with the kernel alone (two calls in turn: with more
    calls in the rotation, each evicts part of the processor caches the next one needs)."""
    robot = beekin.load_robot("puma560")
    rng = np.random.default_rng(seed)
    qs = robot.lower + rng.random((runs, robot.dof)) * (robot.upper - robot.lower)
    poses = beekin.fk_batch(robot, qs)
    points = np.ascontiguousarray(poses[:, :3, 3])
    ik = beekin.IK(robot, tol=1e-12)
    kernel_call = _kernel_call(ik, robot, 1e-12)
    kernel = "internal: compiled kernel alone"
    forms = {
        "`ik.solve(T[:3, 3], seed=i)`": lambda i: ik.solve(poses[i][:3, 3], seed=i),
        "`ik.solve(p, seed=i)`, p a copy": lambda i: ik.solve(points[i], seed=i),
        "`beekin.solve(robot, p, tol=1e-12)`, p a copy": lambda i: beekin.solve(robot, points[i], tol=1e-12, seed=i),
        "`beekin.solve(robot, T[:3, 3], tol=1e-12)`": lambda i: beekin.solve(robot, poses[i][:3, 3], tol=1e-12, seed=i),
        "`beekin.solve(..., tol=np.float64(1e-12))`, a view": lambda i: beekin.solve(
            robot, poses[i][:3, 3], tol=np.float64(1e-12), seed=i),
        "`beekin.solve(..., tol=1e-12, position_weight=1)` (an int), a view": lambda i: beekin.solve(
            robot, poses[i][:3, 3], tol=1e-12, position_weight=1, seed=i),
        "`beekin.solve(robot, list(p), tol=1e-12)`, a list": lambda i: beekin.solve(
            robot, points[i].tolist(), tol=1e-12, seed=i),
    }
    out = [f"### Above the kernel alone (PUMA 560, position, 1e-12 m), hybrid, {runs} targets", "",
           "| call | median [us] | kernel alone [us] | above the kernel [us] (blocks) |", "|---|---|---|---|"]
    verdicts = []
    for name, call in forms.items():
        pair = {name: call, kernel: lambda i: kernel_call(points[i], i)}
        interleaved(pair, 20)
        times = interleaved(pair, runs)
        above = [np.median(a) - np.median(b) for a, b in zip(np.array_split(times[name], BLOCKS),
                                                             np.array_split(times[kernel], BLOCKS))]
        gap = 1e6 * (np.median(times[name]) - np.median(times[kernel]))
        out.append(f"| {name} | {1e6 * np.median(times[name]):.1f} | {1e6 * np.median(times[kernel]):.1f} | "
                   f"{gap:.1f} ({1e6 * min(above):.1f}-{1e6 * max(above):.1f}) |")
        limit = 3.0 if name.startswith("`ik.solve") else 8.0
        verdicts.append(verdict(f"{name} minus the kernel [us]", gap, limit, f"{gap:.1f} us"))
    return out + [""] + verdicts + [""]


def warm(runs: int, seed: int) -> list[str]:
    robot = beekin.load_robot("panda")
    ets = rtb_ets(robot)
    rng = np.random.default_rng(seed)
    start = 0.5 * (robot.lower + robot.upper)
    steps = rng.normal(scale=0.01, size=(runs, robot.dof))  # a random walk: ~0.6 degree per joint and pose
    qs = np.clip(start + np.cumsum(steps, axis=0), robot.lower + 0.05, robot.upper - 0.05)
    poses = beekin.fk_batch(robot, qs)
    points = np.ascontiguousarray(poses[:, :3, 3])
    rotations = np.ascontiguousarray(poses[:, :3, :3])
    ik = beekin.IK(robot)
    previous = {"ik": qs[0], "public": qs[0], "rtb": qs[0]}
    tol = 0.5 * 1e-6 ** 2

    def with_ik(i):
        T = poses[i]
        previous["ik"] = ik.solve(T[:3, 3], T[:3, :3], x0=previous["ik"], seed=i).q

    def public(i):
        T = poses[i]
        previous["public"] = beekin.solve(robot, T[:3, 3], orientation=T[:3, :3], x0=previous["public"], seed=i).q

    def peer(i):
        previous["rtb"] = np.asarray(ets.ik_LM(poses[i], q0=previous["rtb"], tol=tol, joint_limits=True,
                                               ilimit=30, slimit=100)[0], dtype=float)

    ik_name = "public `ik.solve(T[:3, 3], T[:3, :3], x0=prev)`"
    name, peer_name = "public `beekin.solve(panda, T[:3, 3], orientation=T[:3, :3], x0=prev)`", "rtb `ets.ik_LM(T, q0=prev)`"
    variants = {ik_name: with_ik, name: public, peer_name: peer}
    interleaved(variants, 20)
    times = interleaved(variants, runs)
    mean_ik = float(np.mean(times[ik_name]) / np.mean(times[peer_name]))
    mean_public = float(np.mean(times[name]) / np.mean(times[peer_name]))
    path_ratio, path_low, path_high, per_pose = path_pieces(robot, ets, qs, poses, points, rotations, tol)
    return rows(f"Warm start along a path (Panda, full pose as views of T, 1e-6 m / rad), hybrid, {runs} poses",
                times, peer_name) + [
        verdict("`ik.solve(x0=prev)` / ik_LM(q0=prev), mean", mean_ik, 1.0, f"{mean_ik:.2f}x"),
        verdict("`beekin.solve(x0=prev)` / ik_LM(q0=prev), mean", mean_public, 1.0, f"{mean_public:.2f}x"),
        verdict("`solve_path` per pose / ik_LM(q0=prev) per pose", path_ratio, 1.0,
                f"{path_ratio:.2f}x, {1e6 * per_pose:.1f} us a pose (pieces {path_low:.2f}-{path_high:.2f}x)"), ""]


def path_pieces(robot, ets, qs, poses, points, rotations, tol, piece: int = 100):
    """`beekin.solve_path` on the path in pieces of `piece` poses (each from the last answer of the
    one before), against ik_LM(q0=prev) on the same poses, piece by piece in turns. Returns
    (ratio of the totals, lowest and highest per-piece ratio, solve_path seconds per pose)."""
    beekin.solve_path(robot, points[:2], rotations[:2], q0=qs[0])  # compile / load
    ours, theirs = [], []
    previous, prev_rtb = qs[0], qs[0]
    for k, lo in enumerate(range(0, len(points), piece)):
        hi = min(len(points), lo + piece)
        for turn in ((0, 1) if k % 2 == 0 else (1, 0)):
            start = time.perf_counter()
            if turn == 0:
                previous = beekin.solve_path(robot, points[lo:hi], rotations[lo:hi], q0=previous, seed_offset=lo).q[-1]
                ours.append((time.perf_counter() - start) / (hi - lo))
            else:
                for i in range(lo, hi):
                    prev_rtb = np.asarray(ets.ik_LM(poses[i], q0=prev_rtb, tol=tol, joint_limits=True, ilimit=30,
                                                    slimit=100)[0], dtype=float)
                theirs.append((time.perf_counter() - start) / (hi - lo))
    ratios = np.array(ours) / np.array(theirs)
    return float(np.sum(ours) / np.sum(theirs)), float(ratios.min()), float(ratios.max()), float(np.mean(ours))


def time_limit(runs: int, seed: int) -> list[str]:
    """beekin.solve(..., time_limit=0.001) on an unreachable target: how soon it stops, and its status."""
    robot = beekin.load_robot("puma560")
    far = np.array([5.0, 0.0, 0.0])  # beyond the arm's reach: only the time limit stops the search
    beekin.solve(robot, far, time_limit=0.001, seed=0)
    walls, cpus, statuses = [], [], set()
    for i in range(min(runs, 200)):
        start, cpu = time.perf_counter(), time.thread_time()
        result = beekin.solve(robot, far, time_limit=0.001, seed=i)
        walls.append(time.perf_counter() - start)
        cpus.append(time.thread_time() - cpu)
        statuses.add(result.status.label)
    walls, cpus = np.array(walls), np.array(cpus)
    return [f"### `time_limit=0.001` (PUMA 560, an unreachable target), {len(walls)} calls", "",
            f"wall per call: median {1e3 * np.median(walls):.3f} ms, 99th percentile "
            f"{1e3 * np.quantile(walls, 0.99):.3f} ms, max {1e3 * walls.max():.3f} ms; this thread's CPU time per "
            f"call: max {1e3 * cpus.max():.3f} ms (a wall time far above it is the process waiting for a core); "
            f"status {', '.join(sorted(statuses))}", "",
            verdict("max wall [ms]", 1e3 * walls.max(), 2.0, f"{1e3 * walls.max():.3f} ms")
            + ("" if statuses == {"time_limit"} else " (status not always time_limit: **missed**)"), ""]


def solvers(runs: int, seed: int) -> list[str]:
    robot = beekin.load_robot("puma560")
    rng = np.random.default_rng(seed)
    qs = robot.lower + rng.random((runs, robot.dof)) * (robot.upper - robot.lower)
    points = np.ascontiguousarray(beekin.fk_batch(robot, qs)[:, :3, 3])
    out = ["### Every solver, PUMA 560 position, defaults (tol 1e-6 m)", "",
           "| solver | public median [us] | internal create + solve_seeded [us] | difference [us] |", "|---|---|---|---|"]
    for name in beekin.solver_names():
        if name == "analytic":
            continue
        engine = get_solver(name)()
        variants = {
            "public": lambda i, name=name: beekin.solve(robot, points[i], solver=name, seed=i),
            "internal": lambda i, engine=engine: engine.solve_seeded(IKProblem.create(robot, points[i]),
                                                                     _seeding.kernel_seed(i)),
        }
        interleaved(variants, 2)
        times = interleaved(variants, runs)
        pub, internal = (1e6 * np.median(times[k]) for k in ("public", "internal"))
        out.append(f"| {name} | {pub:.1f} | {internal:.1f} | {pub - internal:+.1f} |")
    return out + [""]


def path_string(runs: int, seed: int) -> list[str]:
    robot = beekin.load_robot("puma560")
    text = f"convention = {robot.convention!r}\n" + "".join(
        f"[[joints]]\nalpha = {float(a)!r}\na = {float(aa)!r}\nd = {float(d)!r}\ntheta = {float(th)!r}\n"
        f"limits = [{float(lo)!r}, {float(hi)!r}]\n" for (a, aa, d, th), lo, hi in zip(robot.dh, robot.lower, robot.upper))
    rng = np.random.default_rng(seed)
    with tempfile.TemporaryDirectory() as folder:
        path = str(Path(folder) / "puma.toml")
        Path(path).write_text(text)
        loaded = beekin.load_robot(path)
        qs = loaded.lower + rng.random((runs, loaded.dof)) * (loaded.upper - loaded.lower)
        points = np.ascontiguousarray(beekin.fk_batch(loaded, qs)[:, :3, 3])
        variants = {"public, loaded Robot": lambda i: beekin.solve(loaded, points[i], seed=i),
                    "public, path string": lambda i: beekin.solve(path, points[i], seed=i)}
        interleaved(variants, 5)
        times = interleaved(variants, runs)
    return rows(f"A robot file as a path string (a D-H table, {runs} targets)", times, "public, loaded Robot")


def cli_batch(rows: int, seed: int) -> list[str]:
    """`beekin solve-batch` on a CSV of `rows` targets in a fresh process: wall time including
    start-up, and the process's peak resident memory."""
    import resource
    import subprocess

    import pandas as pd

    robot = beekin.load_robot("puma560")
    rng = np.random.default_rng(seed)
    out = ["### `beekin solve-batch puma560 --targets FILE.csv --out FILE` (a fresh process)", "",
           "| rows | output | wall incl. start-up [s] | CPU time, user + system [s] | peak memory [MiB] |",
           "|---|---|---|---|---|"]
    walls = []
    with tempfile.TemporaryDirectory() as folder:
        targets = Path(folder) / "targets.csv"
        block = 100_000
        with open(targets, "w") as handle:
            handle.write("x,y,z\n")
            for lo in range(0, rows, block):
                qs = robot.lower + rng.random((min(block, rows - lo), robot.dof)) * (robot.upper - robot.lower)
                pd.DataFrame(beekin.fk_batch(robot, qs)[:, :3, 3]).to_csv(handle, header=False, index=False)
        for suffix in ("csv", "parquet"):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "beekin", "solve-batch", "puma560", "--targets", str(targets),
                            "--out", str(Path(folder) / f"out.{suffix}"), "--json"], check=True, capture_output=True)
            wall = time.perf_counter() - start
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
            peak = after.ru_maxrss  # KiB, the largest child so far
            walls.append(wall)
            out.append(f"| {rows:,} | .{suffix} | {wall:.2f} | {cpu:.2f} | "
                       f"{peak / 1024:.0f}{'' if peak > before.ru_maxrss else ' (or less)'} |")
    out.append("")
    if rows == 100_000:
        out.append(verdict("wall incl. start-up, 100,000 rows to .csv [s]", walls[0], 4.0, f"{walls[0]:.2f} s"))
    return out + [""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=2000, help="targets for the fast protocols")
    parser.add_argument("--slow-runs", type=int, default=30, help="targets per stochastic solver")
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--only", choices=("paper", "options", "warm", "limit", "solvers", "path", "cli"), nargs="*")
    parser.add_argument("--blocks", type=int, default=5, help="blocks whose medians give the spread")
    parser.add_argument("--cli-rows", type=int, default=100_000, help="rows of the solve-batch CSV (with --only cli)")
    parser.add_argument("--markdown", type=Path, help="also write the tables into this file's api-overhead region")
    args = parser.parse_args()
    global BLOCKS
    BLOCKS = args.blocks
    chosen = args.only or ("paper", "options", "warm", "limit", "path", "solvers")
    lines = []
    for name in chosen:
        runs = {"solvers": args.slow_runs, "cli": args.cli_rows}.get(name, args.runs)
        part = {"paper": paper, "options": options, "warm": warm, "limit": time_limit, "solvers": solvers, "path": path_string,
                "cli": cli_batch}[name](
            runs, args.seed)
        print("\n".join(part), flush=True)
        lines += part
    if args.markdown:
        start, end = "<!-- api-overhead:start -->", "<!-- api-overhead:end -->"
        doc = args.markdown.read_text()
        body = "\n".join(lines).strip()
        if start in doc:
            head, rest = doc.split(start, 1)
            doc = f"{head}{start}\n{body}\n{end}{rest.split(end, 1)[1]}"
        else:
            doc = doc.rstrip("\n") + f"\n\n{start}\n{body}\n{end}\n"
        args.markdown.write_text(doc)


if __name__ == "__main__":
    main()
