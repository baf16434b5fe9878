"""Argument types and output helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from ..exceptions import InvalidInputError


def output_path(text: str) -> str:
    """argparse type of --out: a file or folder name; an empty one is refused (it named nothing, and
    the run would have written nothing without a word)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("is empty: give a file or folder name")
    return text


def finite_float(text: str) -> float:
    """argparse type: a finite float ('nan', 'inf' and non-numbers are refused with a clear message)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _int_at_least(text: str, low: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer >= {low}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1 (run counts, workers)."""
    return _int_at_least(text, 1)


def non_negative_int(text: str) -> int:
    """argparse type: an integer >= 0 (seeds)."""
    return _int_at_least(text, 0)


DEFAULT_SEED = 0

# The registry's solver names for help texts, written out so that building the parser imports no solver
# (tests/test_startup.py checks them against beekin.solver_names()).
SOLVER_NAMES = ("abc", "analytic", "ga", "hs", "hybrid", "mabc", "pso")
PARAMETER_RANGES = {  # solver -> its --param names and ranges (checked against the solvers by tests/test_startup.py)
    'abc': (
        'sn [2, 100000]', 'np [1, 100000]', 'mcn [1, 1e+07]', 'limit [0, 1e+07]', 'stop_tol [0, 1000000]',
        'max_nfev [1, 1e+10]',
    ),
    'analytic': ('near_length_tol [0, 0.1]', 'near_angle_tol [0, 0.2]'),
    'ga': (
        'pop_size [2, 100000]', 'generations [1, 1e+07]', 'p_cross [0, 1]', 'eta_c [0, 1000]', 'p_mut [0, 1]',
        'eta_m [0, 1000]', 'max_nfev [1, 1e+10]', 'stop_tol [0, 1000000]',
    ),
    'hs': (
        'hms [1, 100000]', 'improvisations [1, 1e+09]', 'hmcr [0, 1]', 'par [0, 1]', 'bw_frac [0, 10]',
        'max_nfev [1, 1e+10]', 'stop_tol [0, 1000000]',
    ),
    'hybrid': (
        'sn [2, 100000]', 'np [0, 100000]', 'cycles [0, 1e+07]', 'limit [0, 1e+07]', 'mr [0, 1]', 'sf (0, 100]',
        'lm_iters [1, 100000]', 'lam0 (0, 1000000]', 'max_step (0, 1000000]', 'max_nfev [1, 1e+10]',
        'max_starts [1, 1e+07]', 'polish_iters [0, 100000]', 'central_starts [0, 100000]',
    ),
    'mabc': (
        'sn [2, 100000]', 'np [1, 100000]', 'mcn [1, 1e+07]', 'limit [0, 1e+07]', 'stop_tol [0, 1000000]',
        'mr [0, 1]', 'sf (0, 100]', 'sf_window [1, 1e+07]',
    ),
    'pso': (
        'n_particles [2, 100000]', 'iterations [1, 1e+07]', 'w [0, 10]', 'c1 [0, 10]', 'c2 [0, 10]',
        'vmax_frac (0, 10]', 'max_nfev [1, 1e+10]', 'stop_tol [0, 1000000]',
    ),
}


def parameter_help(example: str = "mcn=300") -> str:
    """The --param help: every solver's parameters with their ranges (and time_limit, in (0, 1e6] s)."""
    listed = "; ".join(f"{name}: {', '.join(ranges)}" for name, ranges in PARAMETER_RANGES.items() if ranges)
    return (f"solver hyper-parameter, repeatable (e.g. {example}); every solver takes time_limit (0, 1e+06] s; "
            f"{listed}").replace("%", "%%")


def add_seed_argument(p) -> None:
    """--seed, the same on every command: an integer >= 0, default 0."""
    p.add_argument("--seed", type=non_negative_int, default=DEFAULT_SEED,
                   help=f"random seed, an integer >= 0 (default {DEFAULT_SEED}); the same seed gives the same answer")


def parse_assignments(items: list[str] | None) -> dict[str, str]:
    """['mcn=300', 'mr=0.5'] -> {'mcn': '300', 'mr': '0.5'}."""
    out: dict[str, str] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InvalidInputError(f"--param expects NAME=VALUE; got {item!r}")
        out[name.strip()] = value.strip()
    return out


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2)
    sys.stdout.write("\n")


def positive_seconds(text: str) -> float:
    """argparse type: a finite number of seconds > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a number of seconds > 0")
    return value


def add_time_limit_argument(p) -> None:
    """--time-limit SECONDS, the same on every solving command (the solvers' time_limit parameter)."""
    p.add_argument("--time-limit", type=positive_seconds, default=None, metavar="SECONDS",
                   help="stop each solve after this many seconds [s]; it then reports status time_limit "
                        "with its best answer and that answer's errors (default: no limit)")


def solver_params(args) -> dict[str, Any]:
    """The solver hyper-parameters of a solving command: --param NAME=VALUE items plus --time-limit."""
    params: dict[str, Any] = parse_assignments(args.param)
    limit = getattr(args, "time_limit", None)
    if limit is not None:
        if "time_limit" in params:
            raise InvalidInputError("the time limit is given twice: use --time-limit or --param time_limit=, not both")
        params["time_limit"] = limit
    return params


# ------------------------------------------------------------ robot files, joint states, exit codes
EXIT_OK, EXIT_NOT_REACHED, EXIT_BAD_INPUT = 0, 1, 2  # every command: all reached / some not / bad input
EXIT_CODES_HELP = ("exit status: 0 every target reached, 1 it ran but some target was not reached, "
                   "2 bad input")


def add_xacro_argument(p) -> None:
    """The options of robot files on a command that takes a robot: --xacro-arg NAME:=VALUE (repeatable,
    .xacro files) and --package-dir DIR (repeatable: where package:// and model:// files are looked for)."""
    p.add_argument("--xacro-arg", action="append", metavar="NAME:=VALUE", default=None,
                   help="xacro argument for a .xacro robot file, repeatable (e.g. --xacro-arg arm_id:=fr3)")
    p.add_argument("--package-dir", action="append", metavar="DIR", default=None,
                   help="folder holding the packages that package:// (URDF) and model:// (SDF) files name, "
                        "repeatable; looked in after the robot file's own folder tree, ROS_PACKAGE_PATH and "
                        "AMENT_PREFIX_PATH")


def xacro_args(args) -> dict[str, str] | None:
    """The --xacro-arg values as {name: value}, or None."""
    items = getattr(args, "xacro_arg", None)
    if not items:
        return None
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition(":=")
        if not sep or not name.strip():
            raise InvalidInputError(f"--xacro-arg expects NAME:=VALUE; got {item!r}")
        out[name.strip()] = value.strip()
    return out


def robot_from_args(args, attribute: str = "robot"):
    """The robot named by args.<attribute>, with the --xacro-arg and --package-dir values when there are any."""
    from ..robot.library import load_robot

    return load_robot(getattr(args, attribute), xacro_args=xacro_args(args),
                      package_dirs=getattr(args, "package_dir", None))


def add_joint_state_arguments(p, *, q0: bool = True, q0_help: str | None = None) -> None:
    """--q0 (joint-state seed, the API's x0 / q0), --q-ref and --posture-weight (the preferred posture)."""
    if q0:
        p.add_argument("--q0", nargs="+", type=finite_float, metavar="Q", default=None,
                       help=q0_help or "joint-state seed: start the search from these joint values [rad or m]")
    p.add_argument("--q-ref", nargs="+", type=finite_float, metavar="Q", default=None,
                   help="preferred posture [rad or m]: solutions near it are preferred (with --posture-weight)")
    p.add_argument("--posture-weight", type=finite_float, default=0.0,
                   help="objective weight of the distance to --q-ref [m/rad] (default 0: --q-ref only orders --all)")


def joint_columns(robot, taken=()) -> list[str]:
    """Output column names of the joints: the robot's joint names (q_1.. where a name clashes)."""
    names = list(robot.joint_names)
    if len(set(names)) != len(names) or set(names) & set(taken):
        return [f"q_{j + 1}" for j in range(len(names))]
    return names
