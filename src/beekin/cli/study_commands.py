"""`beekin study` (the factorial parameter study of Table 2) and `beekin analyse` (ANOVA + Duncan)."""

from __future__ import annotations

import argparse
import shlex
import sys

from .arguments import (add_seed_argument, add_xacro_argument, finite_float, output_path, positive_int, print_json,
                        robot_from_args)
from .core_commands import XACRO_TRUST
from .output import plain


def add_parsers(sub) -> None:
    p = sub.add_parser("study", help="run the factorial parameter study (Table 2), resumable")
    p.add_argument("robot", nargs="?", default="puma560", help="built-in robot name or robot file (default puma560); " + XACRO_TRUST)
    p.add_argument("--grid", default="paper",
                   help="'paper' (560 sets: NP x MCN x limit x MR) or a TOML/JSON grid file (default paper)")
    p.add_argument("--runs-per-set", type=positive_int, default=10, help="runs of each set (default 10)")
    add_seed_argument(p)  # the study seed: every run's seed derives from it
    p.add_argument("--db", default="study.db", help="SQLite database; rerunning resumes it (default study.db)")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="local worker processes (default: the CPU count; 1 = this process)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="Dask scheduler, tcp://HOST:PORT (needs beekin[cluster]); the runs go there")
    p.add_argument("--json", action="store_true",
                   help='print {"db", "sets", "runs_total", "runs_done", "runs_skipped"} at the end')
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_xacro_argument(p)
    # No --q0: the study measures the modified ABC's parameters from its own random starts (Table 2's
    # protocol); a fixed start would measure something else.
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("analyse", aliases=["analyze"], help="ANOVA + Duncan of a study database: Table 2 and 3")
    p.add_argument("db", help="study database written by `beekin study`")
    p.add_argument("--alpha", type=finite_float, default=0.05, help="level of Duncan's test (default 0.05)")
    p.add_argument("--out", type=output_path, default=None, help="folder for table2.md, table2.csv, anova.csv, effects.png "
                                               "(default: DB name + '_analysis' beside it)")
    p.add_argument("--interactions", type=positive_int, default=None,
                   help="highest ANOVA interaction order (default: all the design allows)")
    p.add_argument("--json", action="store_true", help='print {"anova", "duncan", "choice", ...} as JSON')
    p.set_defaults(func=cmd_analyse)


def _resume_command(args: argparse.Namespace) -> str:
    words = ["beekin", "study", args.robot, "--grid", args.grid, "--runs-per-set", str(args.runs_per_set),
             "--seed", str(args.seed), "--db", args.db]
    if args.workers is not None:
        words += ["--workers", str(args.workers)]
    if args.scheduler is not None:
        words += ["--scheduler", args.scheduler]
    for item in args.xacro_arg or ():
        words += ["--xacro-arg", item]
    return shlex.join(words)


def cmd_study(args: argparse.Namespace) -> int:
    from ..exceptions import ClusterError
    from ..experiments.study import load_grid, run_study

    grid = load_grid(args.grid)
    robot = robot_from_args(args)
    bar = None
    task = None
    state = {"done": None, "total": None}
    if not args.no_progress:
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                                   TimeRemainingColumn)

        bar = Progress(TextColumn("study"), BarColumn(), MofNCompleteColumn(), TextColumn("elapsed"),
                       TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                       console=Console(stderr=True), transient=False)

    def progress(done: int, total: int) -> None:
        nonlocal task
        state.update(done=done, total=total)
        if bar is None:
            return
        if task is None:
            task = bar.add_task("runs", total=total, completed=done)
            bar.start()
        bar.update(task, completed=done)

    def stopped(what: str, code: int) -> int:
        """Say why the study stopped, what it stored and how to resume; the exit code."""
        if bar is not None:
            bar.stop()
        stored = "" if state["done"] is None else f"{state['done']} of {state['total']} runs are stored in {args.db}; "
        print(plain(f"beekin study: {what}; {stored}what is stored is kept. To resume: {_resume_command(args)}"),
              file=sys.stderr)
        return code

    try:
        summary = run_study(robot, grid, runs_per_set=args.runs_per_set, seed=args.seed, db=args.db,
                            workers=args.workers, scheduler=args.scheduler, progress=progress)
    except KeyboardInterrupt:
        return stopped("interrupted", 130)
    except ClusterError as exc:
        return stopped(f"error: {exc}", 2)
    finally:
        if bar is not None:
            bar.stop()
    if args.json:
        print_json(summary.to_dict())
    else:
        rate = summary.runs_new / summary.wall_s if summary.wall_s > 0 else float("nan")
        print(f"{plain(summary.db)}: {summary.runs_done}/{summary.runs_total} runs stored over {summary.sets} sets "
              f"({summary.runs_skipped} already there, {summary.runs_new} new in {summary.wall_s:.1f} s, "
              f"{rate:.0f} runs/s)")
    return 0


def cmd_analyse(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..experiments.analysis import analyse_study, write_outputs
    from ..exceptions import InvalidInputError

    if not 0.0 < args.alpha < 1.0:
        raise InvalidInputError(f"--alpha must be strictly between 0 and 1; got {args.alpha:g}")
    result = analyse_study(args.db, alpha=args.alpha, interactions=args.interactions)
    db = Path(args.db)
    out = Path(args.out) if args.out else db.with_name(db.stem + "_analysis")
    files = write_outputs(result, out)
    if args.json:
        print_json({**result.to_dict(), "files": files})
        return 0
    from rich.table import Table

    from .output import console as make_console
    from .output import text

    console = make_console()
    for factor in result.factors:
        table = Table(title=text(f"{factor}: Duncan (alpha {result.alpha:g})"))
        for col in ("value", "mean error (m)", "geo. mean (m)", "subset", "value ", "mean time (s)", "subset "):
            table.add_column(col)
        for e, t in zip(result.duncan[factor]["error"], result.duncan[factor]["time"]):
            table.add_row(f"{e['value']:g}", f"{e['mean']:.3g}", f"{e['geo_mean']:.3g}", e["letters"],
                          f"{t['value']:g}", f"{t['mean']:.4g}", t["letters"])
        console.print(table)
    console.print(text("choice (best error subset, then least time): "
                       + ", ".join(f"{k}={v:g}" for k, v in result.choice.items())))
    console.print(text(f"wrote {', '.join(files.values())}"))
    sys.stdout.flush()
    return 0
