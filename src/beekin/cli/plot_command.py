"""`beekin plot ROBOT Q... [--deg] [--target X Y Z] --out FILE.png`: a 3-D picture of the arm."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..exceptions import InvalidInputError
from .._files import check_writable
from .arguments import add_xacro_argument, finite_float, joint_columns, output_path, print_json, robot_from_args
from .core_commands import ROBOT_HELP, _joint_values
from .output import plain


def add_parsers(sub) -> None:
    p = sub.add_parser("plot", help="draw the arm at one configuration (3-D, matplotlib)")
    p.add_argument("robot", help=ROBOT_HELP)
    p.add_argument("q", nargs="+", type=finite_float, metavar="Q", help="joint values [rad, or deg with --deg; m for prismatic]")
    p.add_argument("--deg", action="store_true", help="revolute joint values are in degrees")
    p.add_argument("--target", nargs=3, type=finite_float, metavar=("X", "Y", "Z"), help="mark a target point [m]")
    p.add_argument("--also", nargs="+", action="append", type=finite_float, metavar="Q", default=[],
                   help="another joint vector drawn over the first (repeat for several, e.g. every solution)")
    p.add_argument("--out", type=output_path, required=True, metavar="FILE", help="image file to write (.png, .pdf or .svg)")
    p.add_argument("--json", action="store_true", help="print {robot, joints, q, file} as JSON")
    add_xacro_argument(p)
    p.set_defaults(func=cmd_plot)


def cmd_plot(args: argparse.Namespace) -> int:
    robot = robot_from_args(args)
    q = _joint_values(robot, args.q, args.deg)
    others = [_joint_values(robot, values, args.deg) for values in args.also] or None
    out = Path(args.out)
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise InvalidInputError(f"--out {args.out!r}: use a .png, .pdf or .svg file name")
    check_writable(out, what="--out")  # its folder made if missing, as every command that writes does
    from ..problem import as_vector3

    target = None if args.target is None else as_vector3(args.target, "--target")
    from ..plotting.arm import plot_arm

    plot_arm(robot, q, out, target=target, others=others)
    if args.json:
        print_json({"robot": robot.name, "joints": dict(zip(joint_columns(robot), q.tolist())), "q": q.tolist(),
                    "file": str(out)})
    else:
        print(f"wrote {plain(out)}")
    return 0
