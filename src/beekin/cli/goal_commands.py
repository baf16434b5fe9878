"""`beekin solve --goals FILE`, `beekin solve-batch --goals FILE --targets TABLE` and `beekin
solve-path --goals FILE --targets TABLE`: the goals of a goals file (beekin.goals_file) solved on
one robot, or on a robot of several tips that the file names."""

from __future__ import annotations

import argparse
import sys

from ..exceptions import BeekinError, InvalidInputError, InvalidParameterError
from .arguments import EXIT_NOT_REACHED, EXIT_OK, joint_columns, print_json, solver_params, xacro_args
from .output import plain

GOALS_HELP = ("goals file (TOML, or JSON for .json): one [[goal]] table per goal (type = Pose, Position, "
              "Orientation, Axis, Direction, LookAt, Bounds or Joint; link, name, weight and the type's keys), "
              "optional tips = [...] and base = \"...\" (a robot file of several tips) and frozen = {joint = "
              "value}; solved together by the hybrid")
GOAL_TARGETS_HELP = ("with --goals: a table (.csv or .parquet) of per-row targets, columns '<goal name>.<field>' "
                     "(fields x, y, z [m]; qw, qx, qy, qz or roll, pitch, yaw or rx, ry, rz [rad]; dx, dy, dz; "
                     "value [rad or m]); a goal or field without columns keeps the file's target in every row; "
                     "other columns (id, ...) are copied to the results; read whole")

GOALS_EPILOG = ("goals file keys by type (besides type, name, link, weight): Pose: position [m] and one orientation "
                "(quat with quat_order = \"wxyz\" or \"xyzw\", rpy [rad], rotvec [rad] or matrix, 3 rows); Position: "
                "position; Orientation: one orientation; Axis: position, direction, axis (default \"z\"); "
                "Direction: direction, axis; LookAt: point, axis; Bounds: position, one orientation, lower and "
                "upper (6 numbers: x, y, z [m], rx, ry, rz [rad]); Joint: joint (its name) and value [rad or m]; "
                "link left out: a single-chain robot's tool frame; goals are numbered from 0, and a bad file gets "
                "one line naming the file, line, goal and key, and exit status 2 (README: Goals files)")

# Options that do not apply with --goals: (attribute, its default, the flag); given, they are refused.
_SOLVE_ONLY = (("position", None, "--position"), ("quat", None, "--quat"), ("quat_xyzw", None, "--quat-xyzw"),
               ("rotvec", None, "--rotvec"), ("rpy", None, "--rpy"), ("matrix", None, "--matrix"),
               ("quat_order", None, "--quat-order"), ("all", False, "--all"), ("max_solutions", None, "--max-solutions"),
               ("free_joint", None, "--free-joint"), ("samples", 64, "--samples"))
_EVERY = (("tool", None, "--tool"), ("scene", None, "--scene"), ("self_collision", False, "--self-collision"),
          ("q_ref", None, "--q-ref"), ("posture_weight", 0.0, "--posture-weight"))
_BATCH_ONLY = (("all", False, "--all"), ("scheduler", None, "--scheduler"), ("chunk_rows", None, "--chunk-rows"))
_PATH_ONLY = (("plan", False, "--plan"), ("plot", None, "--plot"), ("chunk_rows", None, "--chunk-rows"),
              ("max_joint_speed", None, "--max-joint-speed"), ("time_column", None, "--time-column"),
              ("window", None, "--window"))


def refuse_other_options(args: argparse.Namespace, options) -> None:
    """One line naming the first option given that does not apply with --goals."""
    if getattr(args, "solver", "hybrid") != "hybrid":
        raise InvalidInputError(f"--solver {args.solver} does not apply with --goals: goals are solved by the hybrid")
    for attribute, default, flag in options:
        value = getattr(args, attribute, default)
        if value is not None and value is not default and value != default:
            raise InvalidInputError(f"{flag} does not apply with --goals (a goal names its link and its target)")


def goals_robot(args: argparse.Namespace):
    """(the robot, the goals file read) of a command's ROBOT and --goals FILE: the robot loaded with
    the file's tips and base where it names them (an error in those names the file's keys)."""
    from ..goals_file import read_goals_file
    from ..robot.library import load_robot

    spec = read_goals_file(args.goals)
    tree = spec.robot or {}
    try:
        robot = load_robot(args.robot, xacro_args=xacro_args(args), package_dirs=getattr(args, "package_dir", None),
                           tips=tree.get("tips"), base=tree.get("base"))
    except BeekinError as exc:
        if not tree:
            raise
        keys = " and ".join(repr(k) for k in ("tips", "base") if tree.get(k) is not None)
        raise type(exc)(f"{args.goals}: key {keys}: {exc}") from None
    return robot, spec


def _load(args: argparse.Namespace):
    """(the robot, the goals file, the IK of its goals) of a command's arguments."""
    from ..ik import IK

    robot, spec = goals_robot(args)
    params = solver_params(args)
    try:
        ik = IK(robot, goals=spec.goals, frozen=spec.frozen, tol=args.tol, rot_tol=args.rot_tol,
                orientation_weight=args.rot_weight, **params)
    except InvalidParameterError:
        raise
    except InvalidInputError as exc:  # a goal's link or joint, a frozen joint, against the robot
        raise InvalidInputError(f"{args.goals}: {exc}") from None
    return robot, spec, ik


def _error_text(report, robot) -> tuple[str, str]:
    """A goal's two errors as text with their units ('-' where the goal has no such part)."""
    from ..goal_search import model_joint_types

    unit = "m"
    if report.kind == "Joint":
        index = list(robot.joint_names).index(report.link)
        unit = "m" if int(model_joint_types(robot)[index]) == 1 else "rad"
    outside = " outside" if report.kind == "Bounds" else ""
    position = "-" if report.position_error is None else f"{report.position_error:.3e} {unit}{outside}"
    angle = "-" if report.angle_error is None else f"{report.angle_error:.3e} rad{outside}"
    return position, angle


def cmd_solve_goals(args: argparse.Namespace) -> int:
    import numpy as np

    refuse_other_options(args, _SOLVE_ONLY + _EVERY)
    robot, spec, ik = _load(args)
    result = ik.solve(x0=args.q0, seed=args.seed)
    status = EXIT_OK if result.success else EXIT_NOT_REACHED
    if args.json:
        out = result.to_dict()
        out["joints"] = dict(zip(joint_columns(robot), result.q.tolist()))
        print_json(out)
        return status
    from rich.table import Table

    from .output import console, text

    types = robot.joint_types if hasattr(robot, "joint_types") else robot.dof_types
    table = Table(title=text(f"beekin solve {robot.name} (goals {args.goals})"), show_header=False)
    table.add_column("field")
    table.add_column("value")
    for name, value, kind in zip(joint_columns(robot), result.q.tolist(), types):
        frozen = " (frozen)" if spec.frozen and name in spec.frozen else ""
        shown = f"{value:.6f} m" if int(kind) == 1 else f"{value:.6f} rad ({np.rad2deg(value):.3f} deg)"
        table.add_row(text(f"joint {name}"), text(shown + frozen))
    table.add_row("success", f"{result.success} (tol {result.tol:g} m, rot_tol {result.rot_tol:g} rad)")
    table.add_row("status", text(f"{result.status.label}: {result.message}"))
    table.add_row("evaluations / cycles", f"{result.nfev} / {result.nit}")
    table.add_row("time (ms)", f"{result.time_s * 1e3:.3f}")
    goals = Table(title="goals")
    for column in ("#", "goal", "type", "link", "position error", "angle error", "success"):
        goals.add_column(column)
    for i, report in enumerate(result.goals):
        position, angle = _error_text(report, robot)
        goals.add_row(str(i), text(report.name), report.kind, text(report.link or "(tool)"), position, angle,
                      str(report.success))
    out = console()
    out.print(table)
    out.print(goals)
    return status


def _goal_columns(ik, errors, tol: float, rot_tol: float) -> dict:
    """The per-goal columns of a results table: '<name>.position_error', '<name>.angle_error' (where
    the goal has that part) and '<name>.success'."""
    import numpy as np

    out = {}
    for g, name in enumerate(goal.name for goal in ik.goals):
        pe, ae = errors[:, g, 0], errors[:, g, 1]
        if not np.isnan(pe).all():
            out[f"{name}.position_error"] = pe
        if not np.isnan(ae).all():
            out[f"{name}.angle_error"] = ae
        with np.errstate(invalid="ignore"):
            out[f"{name}.success"] = ~(pe > tol) & ~(ae > rot_tol)
    return out


def _warn(skipped: list[str], path: str) -> None:
    for message in skipped:
        print(plain(f"beekin: warning: {path}: {message}; row skipped"), file=sys.stderr)


def _read_targets(args: argparse.Namespace, ik):
    from ..targets_io import check_table_path, read_goal_targets

    table = read_goal_targets(args.targets, list(ik.goals))
    _warn(table.skipped, args.targets)
    if args.out:
        check_table_path(args.out)  # fail on an unwritable path before the work, leaving the file alone
    return table


def cmd_solve_batch_goals(args: argparse.Namespace, result_frame) -> int:
    """solve-batch --goals; result_frame: solve-batch's results table (batch_commands._result_frame)."""
    import numpy as np

    from ..targets_io import write_table

    refuse_other_options(args, _EVERY + _BATCH_ONLY)
    robot, spec, ik = _load(args)
    table = _read_targets(args, ik)
    result = ik.solve_batch(targets=table.targets, seed=args.seed, workers=args.workers, x0=args.q0)
    if args.out:
        extra = {**_goal_columns(ik, result.goal_errors, args.tol, args.rot_tol), "nfev": result.nfev}
        write_table(args.out, result_frame(robot, table.rows, result.q, result.position_error,
                                            result.orientation_error, result.success, extra, table.passthrough))
    summary = {**result.summary(), "skipped_rows": len(table.skipped), "targets": args.targets, "goals": args.goals,
               "goal_success_rates": {name: float(np.mean(values)) for name, values in
                                      _goal_columns(ik, result.goal_errors, args.tol, args.rot_tol).items()
                                      if name.endswith(".success")}}
    if args.json:
        print_json(summary)
    else:
        rates = ", ".join(f"{name[:-len('.success')]} {rate:.2%}" for name, rate in summary["goal_success_rates"].items())
        print(plain(f"{summary['count']} rows ({len(table.skipped)} skipped), goals of {args.goals}: success "
                    f"{summary['success_rate']:.2%} ({rates}); {summary['solves_per_second']:.0f} solves/s"))
    return EXIT_OK if bool(np.all(result.success)) else EXIT_NOT_REACHED


def cmd_solve_path_goals(args: argparse.Namespace, result_frame) -> int:
    """solve-path --goals; result_frame as for cmd_solve_batch_goals."""
    from ..targets_io import write_table

    refuse_other_options(args, _EVERY + _PATH_ONLY)
    robot, spec, ik = _load(args)
    table = _read_targets(args, ik)
    result = ik.solve_path(targets=table.targets, q0=args.q0, seed=args.seed, max_step=args.max_step)
    extra = {**_goal_columns(ik, result.goal_errors, args.tol, args.rot_tol), "step": result.steps}
    write_table(args.out, result_frame(robot, table.rows, result.q, result.position_error, result.orientation_error,
                                        result.success, extra, table.passthrough))
    failed = result.failed_index
    summary = {"robot": robot.name, "solver": result.solver, "goals": args.goals, "poses": len(result.q),
               "ok": failed is None, "failed_index": failed,
               "failed_row": None if failed is None else int(table.rows[failed]), "max_step": result.max_step,
               "max_position_error": float(result.position_error.max()), "time_s": result.time_s,
               "skipped_rows": len(table.skipped)}
    if args.json:
        print_json(summary)
    else:
        state = "every goal reached at every pose" if failed is None else \
            f"first failure at pose {failed} (row {summary['failed_row']})"
        print(f"{summary['poses']} poses, {state}; largest joint step {result.max_step:.4f}; "
              f"max position error {summary['max_position_error']:.2e} m; {result.time_s:.3f} s")
    return EXIT_OK if failed is None else EXIT_NOT_REACHED
