"""`beekin solve-batch` and `beekin solve-path`: targets from CSV or Parquet files."""

from __future__ import annotations

import argparse
import sys

from .._optional import require
from ..exceptions import InvalidInputError
from .core_commands import ROBOT_HELP, _collision_options
from .output import plain
from .goal_commands import GOAL_TARGETS_HELP, GOALS_EPILOG, GOALS_HELP
from .plan_command import add_plan_arguments, cmd_plan_path
from .arguments import (EXIT_CODES_HELP, EXIT_NOT_REACHED, EXIT_OK, add_joint_state_arguments, add_seed_argument,
                        add_time_limit_argument, add_xacro_argument, finite_float, joint_columns, output_path, parameter_help,
                        positive_int,
                        print_json, robot_from_args, solver_params)

TARGETS_HELP = ("table (.csv or .parquet) with columns x, y, z [m] and optionally one orientation: qw, qx, qy, qz "
                "or roll, pitch, yaw [rad] or rx, ry, rz [rad] (rotation vector); other columns (id, ...) are "
                "copied to the results; rows are numbered from 0")


# The solving and table modules (numba, pandas) are imported by the commands, never to build the parser;
# numpy too, so that `beekin --help` starts without it.
DEFAULT_CHUNK_ROWS = 100_000  # = beekin.targets_io.DEFAULT_CHUNK_ROWS (tests/test_startup.py checks it)

PLOT_POSES = 20_000  # solve-path --plot: poses kept for the figure (evenly spaced), and at most as many failed ones


def add_parsers(sub) -> None:
    p = sub.add_parser("solve-batch", help="solve many targets from a CSV or Parquet file",
                       epilog=EXIT_CODES_HELP + "; " + GOALS_EPILOG)
    p.add_argument("robot", help=ROBOT_HELP)
    p.add_argument("--targets", required=True, help=TARGETS_HELP + "; " + GOAL_TARGETS_HELP)
    p.add_argument("--goals", metavar="FILE", help=GOALS_HELP + "; one solve per row of --targets; the results "
                   "add '<goal name>.position_error', '.angle_error' and '.success' columns")
    p.add_argument("--out", type=output_path, help="results table (.csv or .parquet)")
    _common(p)
    p.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    p.add_argument("--all", action="store_true",
                   help="every distinct solution of every row (long format: row, branch, copies, q..., errors)")
    p.add_argument("--chunk-rows", type=positive_int, default=None, metavar="N",
                   help=f"rows read, solved and written at a time: memory stays bounded (default {DEFAULT_CHUNK_ROWS}; "
                        "not with --goals, whose table is read whole)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="solve on this Dask cluster (the cluster extra); same answers as a local run")
    add_joint_state_arguments(p, q0_help="joint-state seed: start every row's search from these joint values "
                                         "[rad or m] (one seed for every row)")
    p.set_defaults(func=cmd_solve_batch)

    p = sub.add_parser("solve-path", help="follow a path of targets, warm-starting each from the last",
                       epilog=EXIT_CODES_HELP + "; " + GOALS_EPILOG)
    p.add_argument("robot", help=ROBOT_HELP)
    p.add_argument("--targets", required=True, help=TARGETS_HELP + "; in path order; " + GOAL_TARGETS_HELP)
    p.add_argument("--goals", metavar="FILE", help=GOALS_HELP + "; the path's row i is pose i, warm-started from "
                   "the answer before; the results add the per-goal columns of solve-batch --goals")
    p.add_argument("--out", type=output_path, required=True, help="joint path table (.csv or .parquet)")
    p.add_argument("--max-step", type=finite_float, default=None, help="largest allowed joint step [rad]; larger is a jump")
    p.add_argument("--plot", help=f"PNG of the joint angles along the path (of at most {PLOT_POSES:,} evenly spaced "
                                  "poses and the failed ones: memory stays bounded)")
    p.add_argument("--chunk-rows", type=positive_int, default=None, metavar="N",
                   help=f"poses read, solved and written at a time, each piece warm-started from the last "
                        f"(default {DEFAULT_CHUNK_ROWS}; not with --goals, whose table is read whole)")
    add_joint_state_arguments(p)
    _common(p)
    add_plan_arguments(p)
    p.set_defaults(func=cmd_solve_path)


def _common(p) -> None:
    p.add_argument("--solver", default="hybrid", help="registry name (default hybrid)")
    add_seed_argument(p)
    p.add_argument("--tol", type=finite_float, default=1e-6, help="position tolerance [m] (default 1e-6)")
    p.add_argument("--rot-tol", type=finite_float, default=1e-6, help="orientation tolerance [rad] (default 1e-6)")
    p.add_argument("--rot-weight", type=finite_float, default=0.1,
                   help="objective weight of the orientation error [m/rad] (default 0.1)")
    p.add_argument("--tool", nargs=3, type=finite_float, metavar=("XS", "YS", "ZS"),
                   help="tool point in the flange/tool frame [m]")
    p.add_argument("--param", action="append", metavar="NAME=VALUE", help=parameter_help("max_starts=500"))
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--scene", metavar="FILE", help="obstacles to keep clear of (a TOML or JSON scene file); adds "
                   "the columns min_clearance [m] and collision_free (with --plan: min_clearance; no "
                   "colliding solution is planned)")
    p.add_argument("--self-collision", action="store_true",
                   help="keep the robot clear of itself (URDF <collision> shapes); adds the same columns")
    add_time_limit_argument(p)
    add_xacro_argument(p)


def _warn_skipped(skipped: list[str], path: str) -> None:
    for message in skipped:
        print(plain(f"beekin: warning: {path}: {message}; row skipped"), file=sys.stderr)


def _result_frame(robot, rows, q, pos_err, rot_err, success, extra=None, passthrough=None):
    """The results table: row (0-based, of the input file), the input's other columns (id, ...), one
    column per joint named as the robot's joints [rad or m], the errors and success."""
    pd = require("pandas", "writing result tables")
    fixed = ["row", "position_error", "orientation_error", "success", *(extra or {})]
    data = {"row": rows}
    for name, values in (passthrough or {}).items():
        if name not in fixed:
            data[name] = values
    for j, name in enumerate(joint_columns(robot, taken=set(data) | set(fixed))):
        data[name] = q[:, j]
    data["position_error"] = pos_err
    if rot_err is not None:
        data["orientation_error"] = rot_err
    data["success"] = success
    data.update(extra or {})
    return pd.DataFrame(data)


class _NoBar:
    """What _progress_bar gives when it is off: the same calls, doing nothing (rich not imported)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        return None

    def add_task(self, *args, **kwargs) -> int:
        return 0

    def advance(self, task, count) -> None:
        return None


def _progress_bar(disable: bool):
    """A rich progress bar with the count, the rate (targets per second) and the time remaining
    (with `disable`, a stand-in that draws nothing)."""
    if disable:
        return _NoBar()
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TimeRemainingColumn
    from rich.text import Text

    class Rate(ProgressColumn):
        def render(self, task):
            return Text("" if not task.speed else f"{task.speed:,.0f} targets/s")

    return Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(), Rate(),
                    TimeRemainingColumn(), transient=True, disable=disable)


def cmd_solve_batch(args: argparse.Namespace) -> int:
    from ..batch import connect_scheduler
    from ..targets_io import check_table_path, iter_targets, read_targets

    if args.goals is not None:
        from .goal_commands import cmd_solve_batch_goals

        return cmd_solve_batch_goals(args, _result_frame)
    robot = robot_from_args(args)
    if getattr(args, "all", False):
        if args.q0 is not None:
            raise InvalidInputError("--q0 does not apply with --all (every attempt starts from its own random seed)")
        table = read_targets(args.targets)
        _warn_skipped(table.skipped, args.targets)
        if args.out:
            check_table_path(args.out)  # fail on an unwritable path before the work, leaving the file alone
        return _cmd_solve_batch_all(args, robot, table)
    options = dict(solver=args.solver, seed=args.seed, workers=args.workers, tol=args.tol, rot_tol=args.rot_tol,
                   tool=args.tool, orientation_weight=args.rot_weight, q_ref=args.q_ref,
                   posture_weight=args.posture_weight, x0=args.q0, **_collision_options(args), **solver_params(args))
    chunks = iter_targets(args.targets, args.chunk_rows or DEFAULT_CHUNK_ROWS)
    first = next(chunks)  # the file's first chunk read (and its errors raised) before the output is opened
    client = None if args.scheduler is None else connect_scheduler(args.scheduler)  # one connection per run
    try:
        return _solve_batch_chunks(args, robot, options, first, chunks, client)
    finally:
        if client is not None:
            client.close()


def _solve_batch_chunks(args, robot, options, first, chunks, client) -> int:
    """solve-batch on the file's chunks (the first one read), on the Dask `client` when given."""
    import numpy as np

    from ..batch import BatchResult
    from ..api import solve_batch
    from ..targets_io import ChunkedTableWriter, count_rows

    writer = ChunkedTableWriter(args.out) if args.out else None
    errors, rot_errors, successes = [], [], []  # kept for the summary's quantiles: 17 bytes a row
    clearances, frees = [], []  # with collision checks: 9 bytes a row more
    solved, skipped, solve_time = 0, 0, 0.0
    try:
        with _progress_bar(args.json or not sys.stderr.isatty()) as bar:
            task = bar.add_task("solving", total=count_rows(args.targets))
            pending: list[str] = []  # skip warnings wait for a valid row (a file with none is one error)
            for table in _chain(first, chunks):
                pending += table.skipped
                skipped += len(table.skipped)
                bar.advance(task, len(table.skipped))
                if len(table.rows) == 0:
                    continue
                _warn_skipped(pending, args.targets)
                pending = []
                result = solve_batch(robot, table.positions, table.quaternions, quat_order="wxyz", seed_offset=solved, scheduler=client,
                                     progress=None if isinstance(bar, _NoBar) else lambda k: bar.advance(task, k),
                                     **options)
                solved += len(table.rows)
                solve_time += result.total_time_s
                extra = {"nfev": result.nfev}
                if result.collision_free is not None:
                    extra.update(min_clearance=result.min_clearance, collision_free=result.collision_free)
                    clearances.append(result.min_clearance)
                    frees.append(result.collision_free)
                if writer is not None:
                    writer.write(_result_frame(robot, table.rows, result.q, result.position_error,
                                               result.orientation_error, result.success, extra,
                                               table.passthrough))
                errors.append(result.position_error)
                rot_errors.append(result.orientation_error)
                successes.append(result.success)
                solver_name = result.solver
            _warn_skipped(pending, args.targets)
    except BaseException:
        if writer is not None:
            writer.discard()
        raise
    if writer is not None:
        writer.close()
    rot = None if rot_errors[0] is None else np.concatenate(rot_errors)
    result = BatchResult(np.empty((solved, 0)), np.concatenate(errors), rot, np.concatenate(successes),
                         np.empty(0, dtype=np.int64), np.empty(0), solve_time, solver_name, robot.name,
                         np.concatenate(clearances) if clearances else None, np.concatenate(frees) if frees else None)
    summary = {**result.summary(), "skipped_rows": skipped, "targets": args.targets}
    if args.json:
        print_json(summary)
    else:
        e = summary["position_error"]
        print(f"{summary['count']} targets ({skipped} rows skipped), solver {result.solver}: "
              f"success {summary['success_rate']:.2%}, position error p50 {e['p50']:.2e} p90 {e['p90']:.2e} "
              f"p99 {e['p99']:.2e} max {e['max']:.2e} m, {summary['solves_per_second']:.0f} solves/s"
              + (f", collision-free {summary['collision_free_rate']:.2%}" if "collision_free_rate" in summary else ""))
    return EXIT_OK if bool(np.all(result.success)) else EXIT_NOT_REACHED


def _cmd_solve_batch_all(args: argparse.Namespace, robot, table) -> int:
    """solve-batch --all: beekin.solve_all_batch (one compiled parallel call for a closed-form solver,
    solve_all row by row otherwise), one output row per solution."""
    import numpy as np

    from ..targets_io import write_table
    from ..api import solve_all
    from ..api import solve_all_batch

    collision = _collision_options(args)
    posture = {} if args.q_ref is None and not args.posture_weight else dict(q_ref=args.q_ref,
                                                                             posture_weight=args.posture_weight)
    if collision:  # solve_all row by row, each branch with its clearance
        frames, notes = [], 0
        params = solver_params(args)
        for i, row in enumerate(table.rows):
            orientation = None if table.quaternions is None else table.quaternions[i]
            found = solve_all(robot, table.positions[i], orientation=orientation, quat_order="wxyz", solver=args.solver, seed=args.seed,
                              tol=args.tol, rot_tol=args.rot_tol, tool=args.tool, orientation_weight=args.rot_weight,
                              q_ref=args.q_ref, posture_weight=args.posture_weight, **collision, **params)
            if found.warning:
                notes += 1
            q = np.array([r.q for r in found]).reshape(-1, robot.dof)
            rot = None if orientation is None else np.array([r.orientation_error for r in found])
            frames.append(_result_frame(robot, [row] * len(found), q, np.array([r.position_error for r in found]),
                                        rot, np.array([r.success for r in found]),
                                        {"branch": found.branch, "copies": [len(c) for c in found.copies],
                                         "min_clearance": [r.min_clearance for r in found],
                                         "collision_free": [bool(r.collision_free) for r in found]}))
    else:
        found = solve_all_batch(robot, table.positions, table.quaternions, quat_order="wxyz", solver=args.solver, seed=args.seed,
                                workers=args.workers, tol=args.tol, rot_tol=args.rot_tol, tool=args.tool,
                                orientation_weight=args.rot_weight, **posture, **solver_params(args))
        notes = len(found.warnings)  # targets whose list reported a limit or a continuous family
        frames = [_result_frame(robot, np.asarray(table.rows)[found.row], found.q, found.position_error,
                                found.orientation_error, found.success,
                                {"branch": found.branch, "copies": found.copies})]
    pd = require("pandas", "solve-batch --all")
    out = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame({"row": []})
    if args.out:
        write_table(args.out, out)
    solved = out[out["success"]] if len(out) else out
    summary = {"robot": robot.name, "solver": args.solver, "targets": len(table.rows),
               "solutions": int(len(solved)), "rows_with_a_note": notes, "skipped_rows": len(table.skipped)}
    if args.json:
        print_json(summary)
    else:
        print(f"{summary['targets']} targets, {summary['solutions']} solutions (solver {args.solver})"
              + (f"; {notes} rows with a note (a limit reached or a continuous family)" if notes else ""))
    reached = set(solved["row"].tolist()) if len(solved) else set()
    return EXIT_OK if all(row in reached for row in table.rows) else EXIT_NOT_REACHED


def _chain(first, rest):
    yield first
    yield from rest


class _PlotSample:
    """The poses solve-path --plot keeps: every stride-th pose (about PLOT_POSES of a file of `rows`
    rows) and the first PLOT_POSES failed ones, so that memory stays bounded on any path."""

    def __init__(self, rows: int | None) -> None:
        self.stride = max(1, -(-(rows or 0) // PLOT_POSES))
        self.failures = 0

    def keep(self, result, first: int) -> tuple:
        """(pose index (k,), q (k, n), success (k,)) kept of a piece whose pose 0 is pose `first`."""
        import numpy as np

        index = first + np.arange(len(result.q))
        failed = ~result.success
        failed &= np.cumsum(failed) + self.failures <= PLOT_POSES
        self.failures += int(failed.sum())
        chosen = np.flatnonzero((index % self.stride == 0) | failed)
        return index[chosen], result.q[chosen].copy(), result.success[chosen]


def cmd_solve_path(args: argparse.Namespace) -> int:
    import numpy as np

    from ..api import solve_path
    from ..targets_io import ChunkedTableWriter, count_rows, iter_targets, read_targets

    if args.goals is not None:
        from .goal_commands import cmd_solve_path_goals

        return cmd_solve_path_goals(args, _result_frame)
    if args.plan:
        return cmd_plan_path(args, _result_frame, read_targets)
    for flag in ("max_joint_speed", "time_column", "window"):
        if getattr(args, flag) is not None:
            raise InvalidInputError(f"--{flag.replace('_', '-')} applies to solve-path --plan only")

    robot = robot_from_args(args)
    options = dict(max_step=args.max_step, solver=args.solver, seed=args.seed, tol=args.tol, rot_tol=args.rot_tol,
                   tool=args.tool, orientation_weight=args.rot_weight, q_ref=args.q_ref,
                   posture_weight=args.posture_weight, **_collision_options(args), **solver_params(args))
    if args.plot:
        from ..plotting._figure import check_figure_path

        check_figure_path(args.plot)  # refuse an unusable figure name before the work
    chunks = iter_targets(args.targets, args.chunk_rows or DEFAULT_CHUNK_ROWS)
    first = next(chunks)
    sampler = _PlotSample(count_rows(args.targets) if args.plot else None)
    pending: list[str] = []
    poses, skipped, elapsed, worst_step, worst_error = 0, 0, 0.0, 0.0, 0.0
    failed_index, previous, solver_name, pieces = None, args.q0, args.solver, []
    first_collision, least_clearance = None, None
    with ChunkedTableWriter(args.out) as writer:
        for table in _chain(first, chunks):
            pending += table.skipped
            skipped += len(table.skipped)
            if len(table.rows) == 0:
                continue
            _warn_skipped(pending, args.targets)
            pending = []
            # each piece starts from the last answer of the one before: the answers of one call
            result = solve_path(robot, table.positions, table.quaternions, quat_order="wxyz", q0=previous, seed_offset=poses,
                                **options)
            extra = {"step": result.steps}
            if result.collision_free is not None:
                extra.update(min_clearance=result.min_clearance, collision_free=result.collision_free)
                finite = result.min_clearance[np.isfinite(result.min_clearance)]
                if finite.size:
                    low = float(finite.min())
                    least_clearance = low if least_clearance is None else min(least_clearance, low)
                if first_collision is None and result.first_collision is not None:
                    first_collision = poses + result.first_collision
            writer.write(_result_frame(robot, table.rows, result.q, result.position_error,
                                       result.orientation_error, result.success, extra, table.passthrough))
            if failed_index is None and result.failed_index is not None:
                failed_index = poses + result.failed_index
            poses += len(result.q)
            elapsed += result.time_s
            worst_step = max(worst_step, result.max_step)
            worst_error = max(worst_error, float(result.position_error.max()))
            previous, solver_name = result.q[-1], result.solver
            if args.plot:
                pieces.append(sampler.keep(result, poses - len(result.q)))
        _warn_skipped(pending, args.targets)
    if args.plot:
        from ..path import PathResult
        from ..plotting.path import plot_joint_path

        index, q, success = (np.concatenate([piece[k] for piece in pieces]) for k in range(3))
        kept = PathResult(q, np.empty(0), None, success, np.empty(0), worst_step, failed_index, elapsed, solver_name,
                          robot.name)
        plot_joint_path(robot, kept, args.plot, index=index)
    summary = {
        "robot": robot.name, "solver": solver_name, "poses": poses, "ok": failed_index is None,
        "failed_index": failed_index, "max_step": worst_step, "max_position_error": worst_error,
        "time_s": elapsed, "skipped_rows": skipped,
    }
    collision = bool(getattr(args, "scene", None) or getattr(args, "self_collision", False))
    if collision:
        summary.update(first_collision=first_collision, min_clearance=least_clearance)
    if args.json:
        print_json(summary)
    else:
        state = "all poses reached" if failed_index is None else f"first failure at pose {failed_index}"
        if collision:
            state += ("; collision-free" if first_collision is None else f"; first collision at pose {first_collision}")
        print(f"{summary['poses']} poses, {state}; largest joint step {worst_step:.4f}; "
              f"max position error {worst_error:.2e} m; {elapsed:.3f} s")
    return EXIT_OK if failed_index is None else EXIT_NOT_REACHED
