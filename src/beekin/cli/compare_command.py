"""`beekin compare`: the paper's Table 4 rerun, every solver on the same targets at equal budgets."""

from __future__ import annotations

import argparse
import os
import sys

from .arguments import (add_seed_argument, add_xacro_argument, finite_float, output_path, positive_int, print_json,
                        robot_from_args)
from .core_commands import XACRO_TRUST
from .output import plain


# = beekin.experiments.comparison.DEFAULT_SOLVERS, written out so that building the parser imports no
# solver (tests/test_startup.py checks that they agree)
DEFAULT_SOLVERS = ("mabc", "abc", "pso", "hs", "ga")


def add_parsers(sub) -> None:
    p = sub.add_parser("compare", help="the paper's Table 4: several solvers on the same random targets")
    p.add_argument("robot", nargs="?", default="puma560", help="built-in robot name or robot file (default puma560); " + XACRO_TRUST)
    p.add_argument("--solvers", default=",".join(DEFAULT_SOLVERS),
                   help=f"comma-separated solver names (default {','.join(DEFAULT_SOLVERS)})")
    p.add_argument("--runs", type=positive_int, default=1000, help="targets per solver (default 1000)")
    add_seed_argument(p)  # seeds the targets and every run
    p.add_argument("--budget", choices=("same", "own"), default="same",
                   help="same: every solver gets the modified ABC's FK evaluations (default); own: each its defaults")
    p.add_argument("--tool", nargs=3, type=finite_float, metavar=("XS", "YS", "ZS"),
                   help="tool point in the tool frame [m] (default 0 0 0)")
    p.add_argument("--workers", type=positive_int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="run on this Dask cluster (needs beekin[cluster]) instead of local processes")
    p.add_argument("--out", type=output_path, default="compare-out", help="folder for results.csv, summary.json and the plots")
    p.add_argument("--json", action="store_true", help="print summary.json's object instead of the table")
    add_xacro_argument(p)
    # No --q0: compare reruns the paper's protocol, every solver from its own random start on random
    # targets; one fixed start for every random target would measure something else.
    p.set_defaults(func=cmd_compare)


def _fmt(value, spec: str) -> str:
    return "—" if value is None else format(value, spec)


def print_table(summary: dict) -> None:
    """Table 4's layout (figures as rows, solvers as columns), the paper's figures beside ours."""
    from rich.table import Table

    from ..experiments.comparison import PAPER_TABLE4
    from .output import console, text

    solvers = summary["solvers"]
    table = Table(title=text(f"beekin compare {summary['robot']}: {summary['runs']} runs, seed {summary['seed']}, "
                             f"budget {summary['budget']}"))
    table.add_column("figure")
    for name in solvers:
        table.add_column(text(name), justify="right")

    def paper(name, key, scale=1.0, spec=".3g"):
        value = PAPER_TABLE4.get(name, {}).get(key)
        return _fmt(None if value is None else scale * value, spec)

    rows = [
        ("mean error (m)", lambda n, s: f"{s['mean_error']:.3g}"),
        ("  paper, Table 4", lambda n, s: paper(n, "mean_error")),
        ("median error (m)", lambda n, s: f"{s['median_error']:.3g}"),
        ("std error (m)", lambda n, s: f"{s['std_error']:.3g}"),
        ("max error (m)", lambda n, s: f"{s['max_error']:.3g}"),
        (f"success <= {summary['success_tol']:g} m", lambda n, s: f"{100 * s['success_rate']:.1f} %"),
        ("mean time (ms)", lambda n, s: f"{1e3 * s['mean_time_s']:.3g}"),
        ("  paper (MATLAB)", lambda n, s: paper(n, "mean_time_s", 1e3)),
        ("median time (ms)", lambda n, s: f"{1e3 * s['median_time_s']:.3g}"),
        ("mean nfev", lambda n, s: f"{s['mean_nfev']:.0f}"),
    ]
    for label, cell in rows:
        table.add_row(label, *[cell(name, s) for name, s in solvers.items()])
    console().print(table)


def cmd_compare(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from ..exceptions import ClusterError
    from ..experiments.comparison import check_output_dir, parse_solver_list, run_comparison, write_outputs

    # Every check before any work starts.
    names = parse_solver_list(args.solvers)
    robot = robot_from_args(args)
    out = check_output_dir(args.out)
    workers = args.workers or os.cpu_count() or 1

    console = Console(stderr=True)
    total = args.runs * len(names)
    with Progress(TextColumn("compare"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                  console=console, transient=True, disable=not console.is_terminal) as bar:
        task = bar.add_task("runs", total=total)
        finished = [0]

        def progress(k: int) -> None:
            finished[0] += k
            bar.advance(task, k)

        try:
            comp = run_comparison(robot, solvers=names, runs=args.runs, seed=args.seed, budget=args.budget,
                                  tool=args.tool, workers=workers, scheduler=args.scheduler, progress=progress)
        except KeyboardInterrupt:
            bar.stop()
            print(f"beekin compare: interrupted after {finished[0]} of {total} runs; a comparison is written "
                  f"only when complete, so nothing was written to {out}. Run the same command again to "
                  "start over.", file=sys.stderr)
            return 130
        except ClusterError as exc:
            bar.stop()
            raise ClusterError(f"{exc}; a comparison is written only when complete, so nothing was written "
                               f"to {out}") from None
    paths = write_outputs(comp, out)
    summary = comp.summary()
    if args.json:
        print_json(summary)
        return 0
    print_table(summary)
    print(plain("wrote " + ", ".join(str(p) for p in paths.values())))
    return 0
