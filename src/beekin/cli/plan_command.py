"""`beekin solve-path --plan`: the path planned across every solution (beekin.plan_path) instead of
warm-started pose by pose; the whole table is read and planned at once (the plan is not streamed)."""

from __future__ import annotations

import argparse

from ..exceptions import InvalidInputError
from .arguments import EXIT_NOT_REACHED, EXIT_OK, print_json, robot_from_args, solver_params


def add_plan_arguments(p) -> None:
    """--plan and its options, on the solve-path parser."""
    p.add_argument("--plan", action="store_true",
                   help="plan the path across every solution of every pose (fewest branch switches, then least "
                        "joint travel) instead of warm-starting pose by pose; the whole table at once")
    p.add_argument("--max-joint-speed", nargs="+", type=float, metavar="V", default=None,
                   help="with --plan: joint speed bound [rad/s or m/s], one value or one per joint; needs --time-column")
    p.add_argument("--time-column", metavar="NAME", default=None,
                   help="with --plan: the table's column of pose times [s] (strictly increasing)")
    p.add_argument("--check-depth", type=int, default=2,
                   help="with --plan: bisection levels of each chosen step's continuity check (0: none; default 2)")
    p.add_argument("--window", type=int, default=None, metavar="N",
                   help="with --plan: plan N poses at a time (plus N/4 of look-ahead): the planner's memory bounded "
                        "by N, not the path (the table itself is still read whole)")


def cmd_plan_path(args: argparse.Namespace, frame_of, writer_of, read_all) -> int:
    """solve-path --plan: read every pose, plan, write the joint table (row, the input's other
    columns, one column per joint [rad or m], position / orientation error, success, step, switch,
    singular, sigma_min); exit 1 when the plan has a switch or an unreachable pose."""
    import numpy as np

    from ..api import plan_path
    from ..kinematics.fk import fk_batch

    for flag, given in (("--collision / --scene / --self-collision", getattr(args, "scene", None)
                         or getattr(args, "self_collision", False)), ("--q-ref", args.q_ref), ("--plot", args.plot)):
        if given:
            raise InvalidInputError(f"{flag} does not apply to solve-path --plan")
    robot = robot_from_args(args)
    table = read_all(args.targets)
    times = None
    if args.time_column is not None:
        if args.time_column not in table.passthrough:
            raise InvalidInputError(f"{args.targets}: no column {args.time_column!r} (--time-column)")
        times = np.asarray(table.passthrough[args.time_column], dtype=float)
    speed = args.max_joint_speed
    if speed is not None and len(speed) == 1:
        speed = speed[0]
    plan = plan_path(robot, table.positions, table.quaternions, quat_order="wxyz", q0=args.q0, times=times,
                     max_joint_speed=speed, max_step=args.max_step, check_depth=args.check_depth, window=args.window,
                     solver=args.solver, seed=args.seed, tol=args.tol, rot_tol=args.rot_tol, tool=args.tool,
                     orientation_weight=args.rot_weight, **solver_params(args))
    m = len(plan.q)
    reached = np.all(np.isfinite(plan.q), axis=1)
    q = np.where(reached[:, None], plan.q, 0.0)
    poses = fk_batch(robot, q)
    tool = np.zeros(3) if args.tool is None else np.asarray(args.tool, dtype=float)
    points = poses[:, :3, :3] @ tool + poses[:, :3, 3]
    pos_err = np.where(reached, np.linalg.norm(points - table.positions, axis=1), np.inf)
    rot_err = None
    if table.quaternions is not None:
        from scipy.spatial.transform import Rotation

        wanted = Rotation.from_quat(table.quaternions, scalar_first=True)
        rot_err = np.where(reached, (Rotation.from_matrix(poses[:, :3, :3]) * wanted.inv()).magnitude(), np.inf)
    columns = plan.columns()
    switch = columns["switch"]
    success = reached & ~switch
    extra = {"step": columns["step"], "switch": switch, "singular": plan.singular, "sigma_min": plan.sigma_min}
    with writer_of(args.out) as writer:
        writer.write(frame_of(robot, table.rows, plan.q, pos_err, rot_err, success, extra, table.passthrough))
    summary = {"robot": robot.name, "solver": plan.solver, "poses": m, "ok": plan.success,
               "switches": [{"row": int(table.rows[s.index]), "joints": list(s.joints), "size": s.size,
                             "reason": s.reason} for s in plan.switches],
               "unreachable_rows": [int(table.rows[i]) for i in plan.unreachable],
               "singular_rows": int(plan.singular.sum()), "max_step": float(plan.steps.max()) if m > 1 else 0.0,
               "travel": plan.travel, "time_s": plan.time_s}
    if args.json:
        print_json(summary)
    else:
        print(f"{m} poses planned: {plan.message}; largest joint step {summary['max_step']:.4f}; "
              f"travel {plan.travel:.4f}; {plan.time_s:.3f} s")
    return EXIT_OK if plan.success else EXIT_NOT_REACHED
