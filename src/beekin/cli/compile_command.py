"""`beekin compile`: every kind of solve run once on a small problem, so that numba compiles its kernels
into its cache ahead (for container images and CI); and the one-line notice the other commands print
when a kernel they need is not in the cache yet."""

from __future__ import annotations

import argparse
import os
import sys
import time

from .output import plain

# What the notice says: it is printed once, on stderr, just before the first of beekin's kernels that
# is not in numba's cache starts compiling; BEEKIN_NO_COMPILE_NOTICE=1 leaves it out (the test suite sets
# it: whether a kernel is cached depends on which tests ran before, so stderr would too).
NOTICE = ("compiling the numba kernels this command needs, once (minutes on a small machine; later runs load "
          "them from the cache; `beekin compile` compiles them all ahead)")


_announcing: list[str] = []  # the command the notice names; the listener is installed once per process


def announce_first_compile(command: str) -> None:
    """Print the notice on stderr if, and when, a kernel this process needs has to be compiled (at most
    once per process, however often the command line runs in it)."""
    if os.environ.get("BEEKIN_NO_COMPILE_NOTICE"):
        return
    if _announcing:
        _announcing[0] = command
        return
    _announcing.append(command)
    from .._kernels.compiling import on_first_compile

    def notice(_kernel: str) -> None:
        print(f"beekin {_announcing[0]}: {NOTICE}", file=sys.stderr, flush=True)

    on_first_compile(notice)


def _tasks():
    """{kind: run} for every kind of solve (KINDS): each run is a small problem through the public API,
    so it compiles (or loads) exactly the kernels that kind of call uses."""
    import numpy as np

    from ..ik import IK
    from ..kinematics import fk, fk_batch, jacobian
    from ..robot.collision import RobotGeometry
    from ..robot.library import load_robot
    from ..scene import Scene

    q6 = np.array([0.3, -0.5, 0.8, 0.2, 0.4, 0.1])
    q7 = np.array([0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.7])
    position = np.array([0.45, 0.15, 0.35])

    def pose(robot="puma560", q=q6):
        return fk(robot, q)

    def poses(k=4):  # a short line of poses near q6
        return np.stack([fk("puma560", q6 + 0.02 * i) for i in range(k)])

    def kinematics():
        fk("puma560", q6)
        fk_batch("puma560", np.stack([q6, q6]))
        jacobian("puma560", q6)

    def baselines():
        for solver in ("mabc", "abc", "pso", "hs", "ga"):
            IK("puma560", solver=solver).solve(position, seed=0)
            IK("puma560", solver=solver).solve(pose(), seed=0)

    def every_solution():
        IK("puma560").solve_all(pose(), seed=0)
        IK("puma560", solver="analytic").solve_all(pose())
        IK("panda").solve_all(pose("panda", q7), seed=0, max_solutions=2)
        IK("panda").solve_all(pose("panda", q7), seed=0, free_joint=2, samples=4)

    def batches():
        ik = IK("puma560")
        ik.solve_batch(poses()[:, :3, 3], seed=0)
        ik.solve_batch(poses=poses(), seed=0)
        IK("puma560", solver="analytic").solve_batch(poses=poses())

    def scene():
        robot = load_robot("puma560")
        geometry = RobotGeometry.from_links(robot, {2: [("capsule", [0, 0, 0], [0.4, 0, 0], 0.05)],
                                                    5: [("sphere", [0, 0, 0], 0.05)]})
        obstacles = Scene(margin=0.01).add_box([0.45, 0.0, 0.9], [0.3, 0.6, 0.04], name="board")
        IK(robot, scene=obstacles, geometry=geometry).solve(position, seed=0)
        IK(robot, scene=obstacles, geometry=geometry).solve(pose(), seed=0)

    def searches():  # the closed form's 1-D searches: axes 5 and 6 meeting alone; axes 2 and 3 parallel alone
        from ..robot.model import from_dh

        for rows in ([(0.0, 0.0, 0.3), (-1.2, 0.15, 0.05), (0.9, 0.4, -0.1), (1.1, 0.1, 0.35), (-1.3, 0.12, 0.2),
                      (1.0, 0.0, 0.0)],
                     [(0.0, 0.0, 0.3), (-1.2, 0.15, 0.05), (0.0, 0.4, -0.1), (1.1, 0.1, 0.35), (-1.3, 0.12, 0.2),
                      (1.0, 0.1, 0.1)]):
            arm = from_dh(rows)
            IK(arm, solver="analytic").solve_all(fk(arm, q6))

    def goals():
        from ..goals import Axis, Pose

        T = pose("ur5")
        ik = IK("ur5", goals=[Axis(None, T[:3, 3], T[:3, 2], axis="z")])
        ik.solve(seed=0)
        ik.solve_all(seed=0)
        IK("puma560", goals=[Pose(None, pose())]).solve_batch(targets=[np.stack([pose(), pose()])], seed=0)

    return {"fk": kinematics, "solve": lambda: IK("puma560").solve(position, seed=0),
            "pose": lambda: IK("puma560").solve(pose(), seed=0),
            "posture": lambda: IK("puma560", q_ref=q6, posture_weight=0.1).solve(pose(), seed=0),
            "scene": scene,
            "analytic": lambda: (IK("puma560", solver="analytic").solve(pose()),
                                 IK("ur5", solver="analytic").solve(pose("ur5"))),
            "all": every_solution, "batch": batches,
            "path": lambda: (IK("puma560").solve_path(poses=poses(), seed=0),
                             IK("puma560").plan_path(poses=poses(), max_step=0.5)),
            "baselines": baselines, "search": searches, "goals": goals}


# The kinds of solve `beekin compile` runs, in its order, with what each compiles.
KINDS = (
    ("fk", "forward kinematics and the Jacobian"),
    ("solve", "solve, position target (hybrid)"),
    ("pose", "solve, full pose (hybrid)"),
    ("posture", "solve with a preferred posture"),
    ("scene", "solve among obstacles"),
    ("analytic", "closed form (spherical wrist, three parallel axes)"),
    ("all", "every solution: closed form, spread starts, a 7-joint sweep"),
    ("batch", "batches of targets"),
    ("path", "paths: warm-started and planned across every solution"),
    ("baselines", "the paper's solvers: mabc, abc, pso, hs, ga"),
    ("search", "the closed form's 1-D searches (two intersecting or two parallel axes)"),
    ("goals", "goals: a free tool axis, every solution of it, a batch"),
)
TASK_KEYS = tuple(key for key, _ in KINDS)


def add_parsers(sub) -> None:
    p = sub.add_parser("compile", help="compile every numba kernel ahead into numba's cache (for images and CI)",
                       description="Run every kind of solve once on a small problem, so that numba compiles its "
                                   "kernels into its cache now instead of at the first solve (a few minutes on "
                                   "2 cores; kernels already in the cache are loaded, not compiled again).")
    p.add_argument("--only", action="append", choices=TASK_KEYS, metavar="KIND",
                   help=f"compile only these kinds, repeatable: {', '.join(TASK_KEYS)} (default: all)")
    p.add_argument("--list", action="store_true", help="list the kinds and exit")
    p.set_defaults(func=cmd_compile)


def cmd_compile(args: argparse.Namespace) -> int:
    kinds = [(key, label) for key, label in KINDS if not args.only or key in args.only]
    if args.list:
        for key, label in kinds:
            print(f"{key:10s} {label}")
        return 0
    runs = _tasks()
    return _run([(label, runs[key]) for key, label in kinds])


def _run(tasks) -> int:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from .._kernels.compiling import CompileCounter
    from .output import console

    rows = []
    start = time.perf_counter()
    with CompileCounter() as counter, Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                               TimeElapsedColumn(), console=console(stderr=True)) as progress:
        bar = progress.add_task("compiling", total=len(tasks))
        for label, run in tasks:
            progress.update(bar, description=label)
            before, t0 = counter.compiled, time.perf_counter()
            run()
            rows.append((label, counter.compiled - before, time.perf_counter() - t0))
            progress.advance(bar)
    width = max((len(label) for label, _, _ in rows), default=0)
    for label, compiled, seconds in rows:
        print(plain(f"{label:{width}s} {compiled:4d} compiled  {seconds:7.1f} s"))
    print(f"{counter.compiled} kernels compiled, the rest loaded from numba's cache, in {time.perf_counter() - start:.1f} s")
    return 0
