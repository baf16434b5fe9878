"""`beekin robots`, `beekin fk` and `beekin solve`."""

from __future__ import annotations

import argparse
import sys

from .output import plain
from .goal_commands import GOALS_EPILOG, GOALS_HELP
from .arguments import (EXIT_CODES_HELP, EXIT_NOT_REACHED, EXIT_OK, SOLVER_NAMES, add_joint_state_arguments, add_seed_argument,
                        add_time_limit_argument, add_xacro_argument, finite_float, joint_columns, parameter_help, print_json,
                        robot_from_args, solver_params)


# The solving modules (and with them numba) are imported by the commands that solve, never to build the
# parser: `beekin --help` and `beekin robots` start without them (tests/test_startup.py); numpy and the
# robot library are imported by the commands too, so that `beekin --help` starts without them.
XACRO_TRUST = ("a xacro file is a program (its expressions run as Python and may read any file or environment "
               "variable): load only xacro files you trust")
ROBOT_HELP = ("built-in robot name, or a robot file: .toml/.yaml/.json D-H table, .urdf[:BASE]:TIP, "
              ".xacro[:BASE]:TIP (with --xacro-arg), MuJoCo MJCF .xml[:BASE]:TIP, SDF .sdf/.world[:BASE]:TIP; "
              + XACRO_TRUST)


def add_parsers(sub) -> None:
    p = sub.add_parser("robots", help="list the built-in robots")
    p.add_argument("--show", metavar="NAME", help="show one robot (name or file): its table, limits and named poses; "
                   + XACRO_TRUST)
    p.add_argument("--json", action="store_true", help="print the robots (or the --show robot) as JSON")
    add_xacro_argument(p)
    p.set_defaults(func=cmd_robots)

    p = sub.add_parser("fk", help="forward kinematics of one configuration")
    p.add_argument("robot", help=ROBOT_HELP)
    p.add_argument("q", nargs="+", type=finite_float, metavar="Q", help="joint values [rad, or deg with --deg; m for prismatic]")
    p.add_argument("--deg", action="store_true", help="revolute joint values are in degrees")
    p.add_argument("--json", action="store_true",
                   help="print {robot, joints, q, T, position, quaternion_wxyz, quaternion_xyzw, rpy} as JSON")
    add_xacro_argument(p)
    p.set_defaults(func=cmd_fk)

    p = sub.add_parser("solve", help="inverse kinematics of one target, or of a goals file's goals",
                       epilog=EXIT_CODES_HELP + "; " + GOALS_EPILOG)
    p.add_argument("robot", help=ROBOT_HELP)
    p.add_argument("--position", nargs=3, type=finite_float, metavar=("X", "Y", "Z"),
                   help="target (m); required unless --goals is given")
    p.add_argument("--goals", metavar="FILE", help=GOALS_HELP + "; prints q and each goal's errors and success "
                   "(--json: the result with a 'goals' list); takes --q0, --seed, --tol, --rot-tol, --rot-weight, "
                   "--param (iterations, sources, cycles, patience) and --time-limit")
    p.add_argument("--tool", nargs=3, type=finite_float, metavar=("XS", "YS", "ZS"), help="tool point in the flange/tool frame [m]")
    p.add_argument("--solver", default="hybrid", help=f"one of: {', '.join(SOLVER_NAMES)} (default hybrid)")
    add_seed_argument(p)
    p.add_argument("--tol", type=finite_float, default=1e-6, help="position tolerance for success [m] (default 1e-6)")
    p.add_argument("--param", action="append", metavar="NAME=VALUE", help=parameter_help("mcn=300"))
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    add_orientation_arguments(p)
    p.add_argument("--all", action="store_true", help="every distinct solution (JSON: a list), nearest mid-limits first")
    p.add_argument("--max-solutions", type=int, default=None, metavar="N", help="with --all: at most N solutions")
    p.add_argument("--free-joint", type=int, default=None, metavar="K",
                   help="7-joint arm, full pose: sweep joint K (0-based) over its range and list the samples of the "
                        "continuous family, branch by branch (implies --all)")
    p.add_argument("--samples", type=int, default=64, metavar="M", help="with --free-joint: how many values of joint K "
                   "(default 64)")
    add_time_limit_argument(p)
    p.add_argument("--scene", metavar="FILE", help="obstacles to keep clear of (a TOML or JSON scene file)")
    p.add_argument("--self-collision", action="store_true", help="keep the robot clear of itself (URDF <collision> shapes)")
    add_joint_state_arguments(p)
    add_xacro_argument(p)
    p.set_defaults(func=cmd_solve)


def _collision_options(args: argparse.Namespace) -> dict:
    """The solve options of --scene and --self-collision (none when neither is given)."""
    out = {}
    if getattr(args, "scene", None):
        from ..scene import load_scene

        out["scene"] = load_scene(args.scene)
    if getattr(args, "self_collision", False):
        out["self_collision"] = True
    return out


def add_orientation_arguments(p) -> None:
    """--quat / --rpy / --matrix (one of them), --rot-tol, --rot-weight on a solve-like parser."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--quat", nargs=4, type=finite_float, metavar="Q",
                       help="target orientation, a unit quaternion in the order --quat-order states (norm within "
                            "1e-3 of 1 is normalised)")
    group.add_argument("--quat-xyzw", nargs=4, type=finite_float, metavar=("X", "Y", "Z", "W"),
                       help="target orientation, unit quaternion scalar last (ROS, scipy)")
    group.add_argument("--rotvec", nargs=3, type=finite_float, metavar=("RX", "RY", "RZ"),
                       help="target orientation, rotation vector (axis times angle) [rad]")
    group.add_argument("--rpy", nargs=3, type=finite_float, metavar=("R", "P", "Y"), help="target orientation, roll pitch yaw [rad] (RotZ(Y) RotY(P) RotX(R))")
    group.add_argument("--matrix", nargs=9, type=finite_float, metavar="R", help="target orientation, rotation matrix R11 R12 ... R33 (row by row)")
    p.add_argument("--quat-order", choices=("wxyz", "xyzw"),
                   help="the order of --quat's four numbers: wxyz (scalar first: MuJoCo, transforms3d, the Robotics "
                        "Toolbox, `beekin fk`) or xyzw (scalar last: ROS messages, scipy, PyBullet); required with --quat")
    p.add_argument("--rot-tol", type=finite_float, default=1e-6, help="orientation tolerance for success [rad] (default 1e-6)")
    p.add_argument("--rot-weight", type=finite_float, default=0.1, help="objective weight of the orientation error [m/rad] (default 0.1)")


def orientation_from_args(args: argparse.Namespace):
    """The orientation the flags ask for as a (3, 3) matrix, or None (the one rule of beekin._validate)."""
    from .. import _validate

    if args.quat is not None:
        if getattr(args, "quat_order", None) is None:
            from ..exceptions import InvalidInputError

            raise InvalidInputError("--quat needs --quat-order: wxyz (scalar first, as MuJoCo, transforms3d, the "
                                    "Robotics Toolbox and `beekin fk` write it) or xyzw (scalar last, as ROS "
                                    "messages, scipy and PyBullet write it)")
        return _validate.as_target([0.0, 0.0, 0.0], args.quat, quat_order=getattr(args, "quat_order", None),
                                   what="--quat")[1]
    if getattr(args, "quat_xyzw", None) is not None:
        return _validate.as_target([0.0, 0.0, 0.0], args.quat_xyzw, quat_order="xyzw", what="--quat-xyzw")[1]
    if getattr(args, "rotvec", None) is not None:
        return _validate.as_orientation(args.rotvec, "rotvec")
    if args.rpy is not None:
        return _validate.as_orientation(args.rpy, "rpy")
    if args.matrix is not None:
        return _validate.as_orientation(args.matrix, "matrix")
    return None


def cmd_robots(args: argparse.Namespace) -> int:
    if args.show:
        robot = robot_from_args(args, "show")
        if args.json:
            print_json(robot_json(robot))
            return 0
        from .show_robot import show_robot

        return show_robot(robot, args.show)
    if args.json:
        from ..robot.library import load_robot, robot_names

        print_json([{**robot_json(load_robot(name)), "name": name} for name in robot_names()])
        return 0

    from rich.table import Table

    from ..robot.catalogue import ZOO, zoo_names  # the listing builds no robot (no numpy, no scipy)
    from .output import console, text

    table = Table(title="built-in robots")
    for column in ("name", "dof", "convention", "source"):
        table.add_column(column)
    for name in zoo_names():
        entry = ZOO[name]
        table.add_row(text(name), str(entry.dof), entry.convention, text(entry.source))
    console().print(table)
    return 0


def robot_json(robot) -> dict:
    """A robot as JSON: name, dof, joint names, types and limits [rad or m]."""
    import numpy as np

    return {"name": robot.name, "dof": robot.dof, "convention": robot.convention, "source": robot.source,
            "joints": list(robot.joint_names),
            "joint_types": ["prismatic" if t == 1 else "revolute" for t in np.asarray(robot.dof_types).tolist()],
            "lower": np.asarray(robot.limits)[:, 0].tolist(), "upper": np.asarray(robot.limits)[:, 1].tolist()}


def pose_json(pose) -> dict:
    """A (4, 4) pose as position [m], quaternions in both orders (labelled) and roll-pitch-yaw [rad]."""
    from ..orientation import matrix_to_quat, matrix_to_rpy

    w, x, y, z = matrix_to_quat(pose[:3, :3])
    return {"position": pose[:3, 3].tolist(), "quaternion_wxyz": [w, x, y, z], "quaternion_xyzw": [x, y, z, w],
            "rpy": matrix_to_rpy(pose[:3, :3]).tolist()}


def _joint_values(robot, values, deg: bool):
    import numpy as np

    from ..kinematics.fk import as_joint_vector

    q = as_joint_vector(robot, values)
    if deg:
        q = np.where(robot.dof_types == 0, np.deg2rad(q), q)
    return q


def cmd_fk(args: argparse.Namespace) -> int:
    import numpy as np

    from ..kinematics import fk

    robot = robot_from_args(args)
    q = _joint_values(robot, args.q, args.deg)
    pose = fk(robot, q)
    out = pose_json(pose)
    if args.json:
        print_json({"robot": robot.name, "joints": dict(zip(joint_columns(robot), q.tolist())), "q": q.tolist(),
                    "T": pose.tolist(), **out})
        return 0
    with np.printoptions(precision=6, suppress=True):
        print(f"robot {plain(robot.name)}, q [rad] = {q}")
        print(pose)
    fmt = lambda v: " ".join(f"{x:.9g}" for x in v)  # noqa: E731
    print(f"position [m]           {fmt(out['position'])}   (--position)")
    print(f"quaternion (w x y z)   {fmt(out['quaternion_wxyz'])}   (--quat ... --quat-order wxyz)")
    print(f"quaternion (x y z w)   {fmt(out['quaternion_xyzw'])}   (--quat ... --quat-order xyzw, or --quat-xyzw)")
    print(f"roll pitch yaw [rad]   {fmt(out['rpy'])}   (--rpy)")
    return 0


def cmd_solve(args: argparse.Namespace) -> int:
    import numpy as np

    from ..robot.model import PRISMATIC
    from ..api import solve

    if args.goals is not None:
        from .goal_commands import cmd_solve_goals

        return cmd_solve_goals(args)
    if args.position is None:
        from ..exceptions import InvalidInputError

        raise InvalidInputError("give the target as --position X Y Z (or the goals of a goals file as --goals FILE)")
    robot = robot_from_args(args)
    orientation = orientation_from_args(args)
    if args.all or args.max_solutions is not None or args.free_joint is not None:
        return cmd_solve_all(args, robot, orientation)
    result = solve(robot, args.position, orientation=orientation, tool=args.tool, solver=args.solver, seed=args.seed,
                   tol=args.tol, rot_tol=args.rot_tol, orientation_weight=args.rot_weight, x0=args.q0,
                   q_ref=args.q_ref, posture_weight=args.posture_weight, **_collision_options(args),
                   **solver_params(args))
    status = EXIT_OK if result.success else EXIT_NOT_REACHED
    if args.json:
        out = result.to_dict()
        out.pop("message")
        out["joints"] = dict(zip(joint_columns(robot), result.q.tolist()))
        print_json(out)
        return status
    from rich.table import Table

    from .output import console, text

    table = Table(title=text(f"beekin solve {robot.name} ({result.solver})"), show_header=False)
    table.add_column("field")
    table.add_column("value")
    table.add_row("target (m)", " ".join(f"{v:.6g}" for v in args.position))
    for name, value, kind in zip(joint_columns(robot), result.q.tolist(), robot.dof_types):
        shown = f"{value:.6f} m" if kind == PRISMATIC else f"{value:.6f} rad ({np.rad2deg(value):.3f} deg)"
        table.add_row(text(f"joint {name}"), shown)
    table.add_row("position error (m)", f"{result.position_error:.3e}")
    if result.orientation_error is not None:
        table.add_row("orientation error (rad)", f"{result.orientation_error:.3e}")
    table.add_row("success", f"{result.success} (tol {result.tol:g} m" +
                  ("" if result.rot_tol is None else f", rot_tol {result.rot_tol:g} rad") + ")")
    table.add_row("status", text(f"{result.status.label}: {result.message}"))
    if result.collision_free is not None:
        table.add_row("clearance (m)", text(f"{result.min_clearance:.4g} ({' - '.join(result.closest_pair or ())}); "
                                            f"collision-free: {result.collision_free}"))  # obstacle names
    table.add_row("evaluations / cycles", f"{result.nfev} / {result.nit}")
    table.add_row("time (ms)", f"{result.time_s * 1e3:.3f}")
    console().print(table)
    return status


def _sweep_options(args: argparse.Namespace) -> dict:
    """solve_all's free_joint / samples from --free-joint / --samples (none without --free-joint)."""
    if args.free_joint is None:
        return {}
    return {"free_joint": args.free_joint, "samples": args.samples}


def cmd_solve_all(args: argparse.Namespace, robot, orientation=None) -> int:
    import numpy as np

    from ..api import solve_all

    if args.q0 is not None:
        from ..exceptions import InvalidInputError

        raise InvalidInputError("--q0 does not apply with --all (every attempt starts from its own random seed)")

    results = solve_all(robot, args.position, orientation=orientation, tool=args.tool, solver=args.solver,
                        seed=args.seed, tol=args.tol, rot_tol=args.rot_tol, orientation_weight=args.rot_weight,
                        max_solutions=args.max_solutions, q_ref=args.q_ref, posture_weight=args.posture_weight,
                        **_collision_options(args), **_sweep_options(args), **solver_params(args))
    swept = getattr(results, "sweep", None) is not None
    status = EXIT_OK if any(r.success for r in results) else EXIT_NOT_REACHED
    if args.json:
        out = []
        for k, result in enumerate(results):
            item = result.to_dict()
            item.pop("message")
            if swept:  # one sample of a continuous branch
                item["branch"] = results.branch[k]
                item["sample"] = results.sample[k]
            elif hasattr(results, "copies"):  # the branch's in-limit 2 pi copies
                item["copies"] = len(results.copies[k])
            item["joints"] = dict(zip(joint_columns(robot), result.q.tolist()))
            out.append(item)
        print_json(out)
        if getattr(results, "warning", None):
            print(f"note: {plain(results.warning)}", file=sys.stderr)
        return status
    from rich.table import Table

    from .output import console, text

    table = Table(title=text(f"beekin solve --all {robot.name} ({args.solver}): {sum(r.success for r in results)} solutions"))
    last = "branch/sample" if swept else "2pi copies"
    checked = any(r.collision_free is not None for r in results)
    for column in ("#", "q (deg)", "position error (m)", "success", last,
                   *(("collision-free", "min clearance (m)") if checked else ())):
        table.add_column(column)
    copies = [()] * len(results) if swept else (getattr(results, "copies", None) or [()] * len(results))
    for i, (result, cs) in enumerate(zip(results, copies), 1):
        tail = f"{results.branch[i - 1]}/{results.sample[i - 1]}" if swept else str(len(cs))
        table.add_row(str(i), " ".join(f"{v:.3f}" for v in np.rad2deg(result.q)), f"{result.position_error:.3e}",
                      str(result.success), tail,
                      *((str(result.collision_free), f"{result.min_clearance:.4g}") if checked else ()))
    console().print(table)
    if getattr(results, "warning", None):
        print(f"note: {plain(results.warning)}", file=sys.stderr)
    return status
