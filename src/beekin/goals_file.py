"""Goals files: the goals of one task (beekin.goals), the joints held fixed and the robot's tips,
written once and solved by ``beekin solve ROBOT --goals FILE`` (or read with read_goals_file).

A goals file is TOML (or the same keys in JSON, a .json file)::

    tips = ["arm_left_7_link", "arm_right_7_link"]   # optional: a robot of several tips (a tree)
    base = "base_link"                                # optional: the base link of the chains
    frozen = { torso_1_joint = 0.0 }                  # optional: joints held at a value [rad or m]

    [[goal]]
    type = "Pose"              # Pose, Position, Orientation, Axis, Direction, LookAt, Bounds, Joint
    name = "left hand"         # optional; default "<type> <link>"
    link = "arm_left_7_link"   # optional on a single-chain robot: its tool frame
    position = [0.3, 0.2, 0.9] # [m]
    quat = [1, 0, 0, 0]        # or rpy = [r, p, y] / rotvec = [rx, ry, rz] [rad] / matrix = 3 rows
    quat_order = "wxyz"        # with quat: "wxyz" (scalar first) or "xyzw" (scalar last)
    weight = 1.0               # optional, > 0

The keys of each type (besides type, name, link and weight):

| type | keys |
|---|---|
| Pose | position, one orientation |
| Position | position |
| Orientation | one orientation |
| Axis | position, direction; axis (default "z") |
| Direction | direction; axis (default "z") |
| LookAt | point; axis (default "z") |
| Bounds | position, one orientation, lower, upper (6 numbers each: x, y, z [m], rx, ry, rz [rad]) |
| Joint | joint (its name, instead of link), value [rad or m] |

One orientation is quat with quat_order, rpy, rotvec or matrix. ``axis`` is "x", "y", "z", "-x",
"-y", "-z" or 3 numbers in the link's frame. Goals are numbered from 0 in the order of the file.
Every error is one InvalidInputError naming the file (and the line where it can be told), the goal's
number and name, and the key.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import _validate, goals as _goals
from ._files import load_json, read_text
from .exceptions import InvalidInputError

TOP_KEYS = ("tips", "base", "frozen", "goal")
COMMON_KEYS = ("type", "name", "link", "weight")
ORIENTATION_KEYS = ("quat", "rpy", "rotvec", "matrix")
# type -> (required keys, optional keys); "orientation" stands for one of ORIENTATION_KEYS
TYPE_KEYS = {
    "Pose": (("position", "orientation"), ()),
    "Position": (("position",), ()),
    "Orientation": (("orientation",), ()),
    "Axis": (("position", "direction"), ("axis",)),
    "Direction": (("direction",), ("axis",)),
    "LookAt": (("point",), ("axis",)),
    "Bounds": (("position", "orientation", "lower", "upper"), ()),
    "Joint": (("joint", "value"), ()),
}


class GoalsFile(NamedTuple):
    """What a goals file holds: goals (a list of beekin.goals goals), frozen ({joint name: value}
    or None) and robot ({"tips": [...] or None, "base": str or None}, or None when the file names
    neither: the robot as given)."""

    goals: list
    frozen: dict | None
    robot: dict | None


def _key_line(text: str, index: int | None, key: str, toml: bool) -> int | None:
    """1-based line of `key` in goal `index` (0-based; None: the top level) of the file's text."""
    if not toml:
        return None
    seen = -1
    for i, line in enumerate(text.splitlines()):
        stripped = line.strip()
        if stripped.replace(" ", "").startswith("[[goal]]"):
            seen += 1
            continue
        if seen == (-1 if index is None else index):
            if stripped.startswith(key + " ") or stripped.startswith(key + "=") or stripped.startswith(f'"{key}"'):
                return i + 1
        elif seen > (-1 if index is None else index):
            break
    return None


def _parse(path: Path, text: str, toml: bool):
    import tomllib

    kind = "TOML" if toml else "JSON"
    try:
        return tomllib.loads(text) if toml else load_json(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError(f"{path}: not valid TOML: {exc}") from None
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path}, line {exc.lineno}: not valid JSON: {exc.msg}") from None
    except RecursionError:
        raise InvalidInputError(f"{path}: not valid {kind}: nested too deeply") from None
    except ValueError as exc:  # a key given twice (JSON), an integer beyond Python's digit limit
        raise InvalidInputError(f"{path}: not valid {kind}: {str(exc).split(';')[0]}") from None


def read_goals_file(path) -> GoalsFile:
    """The goals, frozen joints and tips of a goals file (TOML, or JSON for a .json file; see this
    module's docstring) -> GoalsFile(goals, frozen, robot); every error one InvalidInputError."""
    path = Path(path)
    text = read_text(path, InvalidInputError, "goals file")  # UTF-8, at most 16 MiB
    toml = path.suffix.lower() != ".json"
    data = _parse(path, text, toml)

    def where(key, index=None):
        line = _key_line(text, index, key, toml)
        return f"{path}, line {line}" if line else f"{path}"

    if not isinstance(data, dict):
        raise InvalidInputError(f"{path}: a goals file holds a table with {', '.join(map(repr, TOP_KEYS))}")
    for key in data:
        if key not in TOP_KEYS:
            raise InvalidInputError(f"{where(key)}: unknown key {key!r}; a goals file has "
                                    f"{', '.join(map(repr, TOP_KEYS))} ([[goal]] tables)")
    robot = _robot_keys(data, where)
    frozen = _frozen(data.get("frozen"), where)
    entries = data.get("goal")
    if entries is None:
        raise InvalidInputError(f"{path}: no goals: give at least one [[goal]] table")
    if not isinstance(entries, list) or not entries:
        raise InvalidInputError(f"{where('goal')}: 'goal' must be a non-empty list of tables ([[goal]])")
    goals = [_goal(entry, i, where) for i, entry in enumerate(entries)]
    names = [g.name for g in goals]
    for i, name in enumerate(names):
        if names.index(name) != i:
            raise InvalidInputError(f"{where('name', i)}: goal {i}: the name {name!r} is also goal "
                                    f"{names.index(name)}'s; goal names must differ (give name = \"...\")")
    return GoalsFile(goals, frozen, robot)


def _robot_keys(data: dict, where) -> dict | None:
    tips, base = data.get("tips"), data.get("base")
    if tips is not None:
        if not isinstance(tips, list) or not tips or not all(isinstance(t, str) and t for t in tips):
            raise InvalidInputError(f"{where('tips')}: key 'tips' must be a non-empty list of link names; got "
                                    f"{_validate._shown(tips)}")
        if len(set(tips)) != len(tips):
            raise InvalidInputError(f"{where('tips')}: key 'tips' names a link twice: {tips!r}")
    if base is not None and (not isinstance(base, str) or not base):
        raise InvalidInputError(f"{where('base')}: key 'base' must be a link name; got {_validate._shown(base)}")
    if tips is None and base is None:
        return None
    return {"tips": tips, "base": base}


def _frozen(value, where) -> dict | None:
    if value is None:
        return None
    if not isinstance(value, dict):
        raise InvalidInputError(f"{where('frozen')}: key 'frozen' must be a table {{joint name = value}}; got "
                                f"{_validate._shown(value)}")
    out = {}
    for name, number in value.items():
        try:
            out[name] = _validate.as_number(number, f"frozen joint {name!r}")
        except InvalidInputError as exc:
            raise InvalidInputError(f"{where('frozen')}: key 'frozen': {exc} [rad or m]") from None
    return out


def _goal(entry, i: int, where):
    if not isinstance(entry, dict):
        raise InvalidInputError(f"{where('goal')}: goal {i} must be a table of keys ([[goal]])")
    name = entry.get("name")
    label = f"goal {i}" + (f" ({name!r})" if isinstance(name, str) else "")
    kind = entry.get("type")
    if kind is None:
        raise InvalidInputError(f"{where('name', i)}: {label} needs key 'type' (one of {', '.join(TYPE_KEYS)})")
    if kind not in TYPE_KEYS:
        raise InvalidInputError(f"{where('type', i)}: {label} key 'type': unknown goal type {kind!r}; types: "
                                f"{', '.join(TYPE_KEYS)}")
    label = f"goal {i} ({name!r}, {kind})" if isinstance(name, str) else f"goal {i} ({kind})"
    required, optional = TYPE_KEYS[kind]
    allowed = [k for k in COMMON_KEYS if not (kind == "Joint" and k == "link")]
    allowed += [k for k in (*required, *optional) if k != "orientation"]
    if "orientation" in required:
        allowed += [*ORIENTATION_KEYS, "quat_order"]
    for key in entry:
        if key not in allowed:
            hint = " (a Joint goal names its joint with 'joint')" if kind == "Joint" and key == "link" else ""
            raise InvalidInputError(f"{where(key, i)}: {label}: unknown key {key!r}{hint}; keys: "
                                    f"{', '.join(sorted(allowed))}")
    for key in required:
        if key == "orientation":
            given = [k for k in ORIENTATION_KEYS if k in entry]
            if not given:
                raise InvalidInputError(f"{where('type', i)}: {label} needs an orientation: one of the keys "
                                        f"{', '.join(ORIENTATION_KEYS)}")
            if len(given) > 1:
                raise InvalidInputError(f"{where(given[1], i)}: {label}: keys {' and '.join(map(repr, given))} "
                                        "both give the orientation; keep one")
        elif key not in entry:
            raise InvalidInputError(f"{where('type', i)}: {label} needs key {key!r}")
    if "quat_order" in entry and "quat" not in entry:
        raise InvalidInputError(f"{where('quat_order', i)}: {label}: key 'quat_order' applies to 'quat' only")

    def check(key, convert):
        try:
            return convert(entry[key])
        except InvalidInputError as exc:
            raise InvalidInputError(f"{where(key, i)}: {label} key {key!r}: {exc}") from None

    common = {"weight": check("weight", _weight) if "weight" in entry else 1.0}
    if name is not None:
        common["name"] = check("name", _name)
    if kind == "Joint":
        link = check("joint", lambda v: _name(v, "the joint's name"))
    else:
        link = check("link", lambda v: _name(v, "a link name")) if "link" in entry else None
    values = {}
    for key in (*required, *optional):
        if key == "orientation":
            values[key] = _orientation(entry, check, where, i, label)
        elif key in entry and key != "joint":
            values[key] = check(key, _CONVERT[key])
    cls = _goals.GOAL_TYPES[kind]
    try:
        if kind in ("Pose", "Bounds"):
            extra = {"lower": values["lower"], "upper": values["upper"]} if kind == "Bounds" else {}
            return cls(link, (values["position"], values["orientation"]), **extra, **common)
        if kind == "Position":
            return cls(link, values["position"], **common)
        if kind == "Orientation":
            return cls(link, values["orientation"], **common)
        if kind == "Axis":
            return cls(link, values["position"], values["direction"], values.get("axis", "z"), **common)
        if kind == "Direction":
            return cls(link, values["direction"], values.get("axis", "z"), **common)
        if kind == "LookAt":
            return cls(link, values["point"], values.get("axis", "z"), **common)
        return cls(link, values["value"], **common)
    except InvalidInputError as exc:  # what the goal class checks across keys (Bounds: lower <= upper)
        raise InvalidInputError(f"{where('type', i)}: {label}: {exc}") from None


def _name(value, what: str = "a string") -> str:
    if not isinstance(value, str) or not value:
        raise InvalidInputError(f"must be {what}; got {_validate._shown(value)}")
    return value


def _weight(value) -> float:
    if isinstance(value, bool):
        raise InvalidInputError(f"must be a number > 0; got {value!r}")
    return _validate.as_weight(value, "the weight", positive=True)


def _numbers(count: int, what: str):
    def convert(value):
        if not isinstance(value, list) or len(value) != count \
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
            raise InvalidInputError(f"must be {count} numbers ({what}); got {_validate._shown(value)}")
        return _validate.float_array(value, f"{count} numbers")
    return convert


def _position(value):
    return _validate.as_position(_numbers(3, "x, y, z [m]")(value), "the position")


def _direction(value):
    return _goals.unit_vector(_numbers(3, "x, y, z")(value), "the direction")


def _axis(value):
    if isinstance(value, str):
        return _goals.unit_vector(value, "the axis")
    return _goals.unit_vector(_numbers(3, "x, y, z in the link frame, or \"x\", \"-z\", ...")(value), "the axis")


def _bound(value):
    arr = _numbers(6, "x, y, z [m], rx, ry, rz [rad]")(value)
    if np.isnan(arr).any():
        raise InvalidInputError(f"must be 6 numbers, not NaN; got {_validate._shown(value)}")
    return arr


def _value(value):
    return _validate.as_number(value, "the joint value [rad or m]")


_CONVERT = {"position": _position, "point": _position, "direction": _direction, "axis": _axis, "lower": _bound,
            "upper": _bound, "value": _value}


def _orientation(entry: dict, check, where, i: int, label: str):
    """The (3, 3) rotation of the goal's one orientation key."""
    if "quat" in entry:
        order = entry.get("quat_order")
        if order not in ("wxyz", "xyzw"):
            raise InvalidInputError(f"{where('quat_order' if 'quat_order' in entry else 'quat', i)}: {label}: key "
                                    f"'quat' needs quat_order = \"wxyz\" (scalar first) or \"xyzw\" (scalar last); "
                                    f"got {_validate._shown(order)}")
        return check("quat", lambda v: _validate.as_target([0.0, 0.0, 0.0], _numbers(4, "a quaternion")(v),
                                                           quat_order=order, what="quaternion")[1])
    if "rpy" in entry:
        return check("rpy", lambda v: _validate.as_orientation(_numbers(3, "roll, pitch, yaw [rad]")(v), "rpy"))
    if "rotvec" in entry:
        return check("rotvec", lambda v: _validate.as_orientation(_numbers(3, "rx, ry, rz [rad]")(v), "rotvec"))

    def matrix(v):
        if not isinstance(v, list) or len(v) != 3 or not all(isinstance(row, list) and len(row) == 3 for row in v):
            raise InvalidInputError(f"must be 3 rows of 3 numbers; got {_validate._shown(v)}")
        flat = _numbers(9, "a rotation matrix, row by row")([x for row in v for x in row])
        return _validate.as_orientation(flat, "matrix")
    return check("matrix", matrix)
