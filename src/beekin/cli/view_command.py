"""`beekin view ROBOT [--port N] [--host H] [--solver S] [--position-only] [--path FILE] [--goals FILE]`: the
browser viewer (with --goals: a gizmo per goal of a goals file, every goal solved live)."""

from __future__ import annotations

import argparse

from .arguments import add_seed_argument, add_xacro_argument, robot_from_args
from .core_commands import ROBOT_HELP
from .output import plain


def add_parsers(sub) -> None:
    p = sub.add_parser("view", help="interactive 3-D viewer in the browser: drag the target, the arm follows (needs beekin[view])")
    p.add_argument("robot", help=ROBOT_HELP)
    p.add_argument("--host", default="127.0.0.1",
                   help="interface to listen on: a name or address of this machine (default 127.0.0.1: this machine "
                        "only; 0.0.0.0: every interface, with a warning); another is an error")
    p.add_argument("--port", type=int, default=8080,
                   help="port to listen on (default 8080; 0: any free one); a port in use is an error")
    p.add_argument("--solver", default="hybrid", help="solver used live (default hybrid)")
    p.add_argument("--position-only", action="store_true", help="solve for the position only (toggle in the panel)")
    p.add_argument("--path", metavar="FILE", help="play back a table written by `beekin solve-path` with a slider "
                   "(with --plan: its switches and the poses near a singularity said in the panel, its switches marked under the slider)")
    add_seed_argument(p)  # seeds every live solve
    p.add_argument("--scene", metavar="FILE", help="obstacles (a TOML or JSON scene file): drawn, and avoided when "
                                                   "the robot has collision shapes")
    p.add_argument("--goals", metavar="FILE", help="a goals file (beekin solve --goals: TOML, or JSON for .json): one "
                   "gizmo per goal (a Joint goal: a slider), each dragged on its own and every goal solved together; "
                   "its tips = [...] name the tips of a robot of several arms; --solver, --position-only, --path "
                   "and --scene do not apply")
    add_xacro_argument(p)
    p.set_defaults(func=cmd_view)


def _goals_viewer_arguments(args: argparse.Namespace) -> dict:
    """Viewer's robot, goals and frozen joints of `beekin view --goals FILE`, each error one line
    naming the file."""
    from ..exceptions import InvalidInputError
    from ..ik import IK
    from .goal_commands import goals_robot

    for given, flag in ((args.solver != "hybrid", f"--solver {args.solver}"), (args.position_only, "--position-only"),
                        (args.path is not None, "--path"), (args.scene is not None, "--scene")):
        if given:
            raise InvalidInputError(f"{flag} does not apply with --goals (each goal says what it asks; the hybrid "
                                    "solves them)")
    robot, spec = goals_robot(args)
    try:
        IK(robot, goals=spec.goals, frozen=spec.frozen)  # the goals checked against the robot, named by the file
    except InvalidInputError as exc:
        raise InvalidInputError(f"{args.goals}: {exc}") from None
    return {"robot": robot, "goals": spec.goals, "frozen": spec.frozen}


def cmd_view(args: argparse.Namespace) -> int:
    import sys
    import warnings

    from ..exceptions import InvalidInputError
    from ..viewer import GoalsViewer, Viewer

    if not 0 <= args.port <= 65535:
        raise InvalidInputError(f"--port {args.port}: use 0 .. 65535 (0: any free port)")
    if args.goals is not None:
        given = _goals_viewer_arguments(args)
        options = {"goals": given["goals"], "frozen": given["frozen"]}
        robot = given["robot"]
    else:
        options = {"solver": args.solver, "full_pose": not args.position_only, "path": args.path, "scene": args.scene}
        robot = robot_from_args(args)
    with warnings.catch_warnings(record=True) as caught:  # the viewer's warnings, as one line each
        warnings.simplefilter("always", UserWarning)
        viewer = (GoalsViewer if args.goals is not None else Viewer)(robot, host=args.host, port=args.port,
                                                                     seed=args.seed, **options)
    for warning in caught:
        print(f"beekin view: warning: {plain(warning.message)}", file=sys.stderr, flush=True)
    listening = "" if viewer.url.endswith("//" + viewer.address) else f", listening on {viewer.address}"
    print(f"beekin view: {plain(viewer.robot.name)} at {viewer.url}{listening}  (Ctrl-C stops)", flush=True)
    viewer.wait()  # returns by KeyboardInterrupt, after the server has stopped
    return 0
