"""`beekin view ROBOT [--port N] [--host H] [--solver S] [--position-only] [--path FILE]`: the browser viewer."""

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
                   "(with --plan: its switches and the poses near a singularity said in the panel)")
    add_seed_argument(p)  # seeds every live solve
    p.add_argument("--scene", metavar="FILE", help="obstacles (a TOML or JSON scene file): drawn, and avoided when "
                                                   "the robot has collision shapes")
    add_xacro_argument(p)
    p.set_defaults(func=cmd_view)


def cmd_view(args: argparse.Namespace) -> int:
    import sys
    import warnings

    from ..exceptions import InvalidInputError
    from ..viewer import Viewer

    if not 0 <= args.port <= 65535:
        raise InvalidInputError(f"--port {args.port}: use 0 .. 65535 (0: any free port)")
    with warnings.catch_warnings(record=True) as caught:  # the viewer's warnings, as one line each
        warnings.simplefilter("always", UserWarning)
        viewer = Viewer(robot_from_args(args), host=args.host, port=args.port, solver=args.solver,
                        full_pose=not args.position_only, seed=args.seed, path=args.path, scene=args.scene)
    for warning in caught:
        print(f"beekin view: warning: {plain(warning.message)}", file=sys.stderr, flush=True)
    listening = "" if viewer.url.endswith("//" + viewer.address) else f", listening on {viewer.address}"
    print(f"beekin view: {plain(viewer.robot.name)} at {viewer.url}{listening}  (Ctrl-C stops)", flush=True)
    viewer.wait()  # returns by KeyboardInterrupt, after the server has stopped
    return 0
