"""Robots from D-H table files: TOML, YAML or JSON, one schema for the three.

Schema (TOML shown; YAML and JSON hold the same keys)::

    name = "my_arm"              # optional (default: the file name)
    convention = "modified"      # "modified" (Craig) or "standard"
    angle_unit = "deg"           # "deg" or "rad" (default): alpha, theta, revolute limits and poses, rpy
    source = "where the numbers come from"

    [[joints]]                   # one table per joint, base outwards
    alpha = 0.0                  # alpha_{i-1} (modified) or alpha_i (standard)
    a = 0.0                      # a_{i-1} or a_i [m]
    d = 0.0                      # [m]; for a prismatic joint the offset added to q
    theta = 0.0                  # optional; joint offset (revolute) or fixed angle (prismatic)
    type = "revolute"            # "revolute" (default), "prismatic" or "continuous"
    limits = [-160, 160]         # [angle_unit] or [m]; needed for prismatic; revolute default +-180 deg
    name = "j1"                  # optional

    [base]                       # optional, world -> base: xyz [m] and rpy [angle_unit], or a 4x4 matrix
    xyz = [0, 0, 0.5]
    rpy = [0, 0, 0]

    [tool]                       # optional, flange -> tool, same keys as base

    [poses]                      # optional named poses [angle_unit / m]
    zero = [0, 0, 0, 0, 0, 0]

    [[collision]]                # optional collision shapes [m] (see robot/collision.py)
    link = 2                     # 0 the base, k the frame of joint k (turning with it)
    shape = "capsule"            # "capsule" (a, b, radius) or "sphere" (center, radius)
    a = [0, 0, 0]
    b = [0.43, 0, 0]
    radius = 0.05

Every error names the file and the element (``joints[2].limits``, ``base.rpy``, ...).
"""

from __future__ import annotations

import weakref
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import RobotModelError
from .model import MAX_LENGTH, Robot, from_dh
from .urdf import origin_transform

TOP_KEYS = {"name", "convention", "angle_unit", "source", "joints", "base", "tool", "poses", "collision"}
JOINT_KEYS = {"alpha", "a", "d", "theta", "type", "limits", "name"}
JOINT_TYPES = ("revolute", "prismatic", "continuous")
FRAME_KEYS = {"xyz", "rpy", "matrix"}


def _read(path: Path) -> Any:
    from .._files import load_json, read_text, safe_load_yaml

    suffix = path.suffix.lower()
    if suffix not in (".toml", ".yaml", ".yml", ".json"):
        raise RobotModelError(f"{path}: unknown robot file type {suffix!r}; use .toml, .yaml, .yml, .json or .urdf")
    text = read_text(path, RobotModelError, "robot file")  # bounded size, UTF-8 or a clear error
    try:
        if suffix == ".toml":
            try:
                import tomllib
            except ModuleNotFoundError:  # Python 3.10: the tomli backport
                import tomli as tomllib

            return tomllib.loads(text)
        if suffix in (".yaml", ".yml"):
            return safe_load_yaml(text, RobotModelError, str(path))
        return load_json(text)
    except RobotModelError:
        raise
    except RecursionError:
        raise RobotModelError(f"{path}: not valid {suffix[1:].upper()}: nested too deeply") from None
    except Exception as exc:  # tomllib.TOMLDecodeError, yaml.YAMLError, json.JSONDecodeError, ValueError (digits)
        detail = " ".join(str(exc).split())[:300]
        raise RobotModelError(f"{path}: not valid {suffix[1:].upper()}: {detail}") from None


# MAX_LENGTH (model.py): the one bound on the lengths of every robot format [m]; angles in the file's
# unit are bounded by the same figure.


def _number(path: Path, where: str, value, bound: float = MAX_LENGTH) -> float:
    """A finite float of magnitude <= bound (lengths in m; angles are bounded by the same figure)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotModelError(f"{path}: {where} must be a number; got {_short(value)}")
    try:
        number = float(value)  # an integer beyond float range raises OverflowError
    except OverflowError:
        number = float("inf")
    if not np.isfinite(number):
        raise RobotModelError(f"{path}: {where} must be finite; got {_short(value)}")
    if abs(number) > bound:
        raise RobotModelError(f"{path}: {where} = {number:g} is beyond {bound:g} (lengths in m); refusing it")
    return number


def _short(value, width: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


def _numbers(path: Path, where: str, value, count: int) -> np.ndarray:
    if not isinstance(value, (list, tuple)) or len(value) != count:
        raise RobotModelError(f"{path}: {where} must be a list of {count} numbers; got {_short(value)}")
    return np.array([_number(path, f"{where}[{i}]", v) for i, v in enumerate(value)])


def _frame(path: Path, where: str, spec, scale: float) -> np.ndarray:
    if not isinstance(spec, dict):
        raise RobotModelError(f"{path}: {where} must be a table with xyz and rpy, or matrix; got {_short(spec)}")
    unknown = set(spec) - FRAME_KEYS
    if unknown:
        raise RobotModelError(f"{path}: {where}: unknown key(s) {', '.join(sorted(unknown))}; allowed: xyz, rpy, matrix")
    if "matrix" in spec:
        if len(spec) > 1:
            raise RobotModelError(f"{path}: {where}: give either matrix or xyz/rpy, not both")
        rows = spec["matrix"]
        if not isinstance(rows, list) or len(rows) != 4:
            raise RobotModelError(f"{path}: {where}.matrix must be 4 rows of 4 numbers")
        m = np.array([_numbers(path, f"{where}.matrix[{i}]", r, 4) for i, r in enumerate(rows)])
        from .transforms import is_homogeneous

        if not is_homogeneous(m):
            raise RobotModelError(f"{path}: {where}.matrix is not a rigid transform (rotation + translation, last row 0 0 0 1)")
        return m
    xyz = _numbers(path, f"{where}.xyz", spec.get("xyz", [0, 0, 0]), 3)
    rpy = _numbers(path, f"{where}.rpy", spec.get("rpy", [0, 0, 0]), 3) * scale
    return origin_transform(xyz, rpy)


def load_dh_file(path, *, name: str | None = None) -> Robot:
    """A Robot from a D-H table file (.toml, .yaml, .yml or .json; schema in this module's docstring)."""
    path = Path(path)
    data = _read(path)  # a missing file, a folder, a FIFO or a device is said so (_files.check_input_file)
    if not isinstance(data, dict):
        raise RobotModelError(f"{path}: the file must hold a table (mapping) with a 'joints' list; got {type(data).__name__}")
    unknown = set(data) - TOP_KEYS
    if unknown:
        raise RobotModelError(f"{path}: unknown key(s) {', '.join(sorted(unknown))}; allowed: {', '.join(sorted(TOP_KEYS))}")
    unit = data.get("angle_unit", "rad")
    if unit not in ("rad", "deg"):
        raise RobotModelError(f"{path}: angle_unit must be 'rad' or 'deg'; got {_short(unit)}")
    scale = np.pi / 180.0 if unit == "deg" else 1.0
    convention = data.get("convention", "modified")
    if convention not in ("modified", "standard"):
        raise RobotModelError(f"{path}: convention must be 'modified' or 'standard'; got {_short(convention)}")
    joints = data.get("joints")
    if not isinstance(joints, list) or not joints:
        raise RobotModelError(f"{path}: 'joints' must be a non-empty list of joint tables")
    rows, types, limits, names, continuous = [], [], [], [], []
    for i, joint in enumerate(joints):
        where = f"joints[{i}]"
        if not isinstance(joint, dict):
            raise RobotModelError(f"{path}: {where} must be a table with alpha, a, d; got {_short(joint)}")
        bad = set(joint) - JOINT_KEYS
        if bad:
            raise RobotModelError(f"{path}: {where}: unknown key(s) {', '.join(sorted(bad))}; allowed: {', '.join(sorted(JOINT_KEYS))}")
        for key in ("alpha", "a", "d"):
            if key not in joint:
                raise RobotModelError(f"{path}: {where}: missing key {key!r} (each joint needs alpha, a, d)")
        kind = joint.get("type", "revolute")
        if kind not in JOINT_TYPES:
            raise RobotModelError(f"{path}: {where}.type is {_short(kind)}; allowed: {', '.join(JOINT_TYPES)}")
        row = (
            _number(path, f"{where}.alpha", joint["alpha"]) * scale,
            _number(path, f"{where}.a", joint["a"]),
            _number(path, f"{where}.d", joint["d"]),
            _number(path, f"{where}.theta", joint.get("theta", 0.0)) * scale,
        )
        rows.append(row)
        types.append("prismatic" if kind == "prismatic" else "revolute")
        continuous.append(kind == "continuous")
        if kind == "continuous":
            if "limits" in joint:
                raise RobotModelError(f"{path}: {where}: a continuous joint has no limits (it wraps to [-180, 180) deg)")
            limits.append((-np.pi, np.pi))
        elif "limits" in joint:
            lim = _numbers(path, f"{where}.limits", joint["limits"], 2) * (1.0 if kind == "prismatic" else scale)
            if not lim[0] < lim[1]:
                raise RobotModelError(f"{path}: {where}.limits {joint['limits']!r}: lower must be < upper")
            limits.append(tuple(lim))
        elif kind == "prismatic":
            raise RobotModelError(f"{path}: {where}: a prismatic joint needs limits [lower, upper] in metres")
        else:
            limits.append((-np.pi, np.pi))
        jname = joint.get("name", f"q{i + 1}")
        if not isinstance(jname, str) or not jname:
            raise RobotModelError(f"{path}: {where}.name must be a non-empty string; got {_short(jname)}")
        names.append(jname)
    n = len(rows)
    is_prismatic = np.array([t == "prismatic" for t in types])
    poses = {}
    raw_poses = data.get("poses", {})
    if not isinstance(raw_poses, dict):
        raise RobotModelError(f"{path}: poses must be a table of name = [{n} joint values]")
    for pose_name, values in raw_poses.items():
        q = _numbers(path, f"poses.{pose_name}", values, n)
        poses[pose_name] = np.where(is_prismatic, q, q * scale)
    base = _frame(path, "base", data["base"], scale) if "base" in data else None
    tool = _frame(path, "tool", data["tool"], scale) if "tool" in data else None
    robot_name = name or data.get("name") or path.stem
    if not isinstance(robot_name, str):
        raise RobotModelError(f"{path}: name must be a string; got {_short(robot_name)}")
    source = data.get("source", f"D-H file {path.name}")
    if not isinstance(source, str):
        raise RobotModelError(f"{path}: source must be a string; got {_short(source)}")
    try:
        robot = from_dh(rows, convention=convention, joint_types=types, limits=limits, base=base, tool=tool,
                        name=robot_name, joint_names=names, named_poses=poses, source=str(source))
    except RobotModelError as exc:
        raise RobotModelError(f"{path}: {exc}") from None
    for pose_name, q in poses.items():
        outside = np.flatnonzero((q < robot.lower - 1e-12) | (q > robot.upper + 1e-12))
        if outside.size and not all(continuous[j] for j in outside):
            j = int(outside[0])
            raise RobotModelError(f"{path}: poses.{pose_name}[{j}] = {raw_poses[pose_name][j]!r} is outside joints[{j}].limits")
    if any(continuous):
        robot = replace(robot, continuous=np.array(continuous, dtype=bool))
    if "collision" in data:  # read by robot/collision.py when collision checks are asked
        if not isinstance(data["collision"], list):
            raise RobotModelError(f"{path}: collision must be a list of shape tables ([[collision]])")
        COLLISION_TABLES[robot] = (str(path), data["collision"])
    return robot


COLLISION_TABLES: "weakref.WeakKeyDictionary[Robot, tuple]" = weakref.WeakKeyDictionary()
