"""The world around a robot: obstacles (spheres, boxes, capsules, half-spaces) in the world frame,
scene files, and the collision record the kernels read (robot shapes, the checked self-collision
pairs, the obstacles, the margin).

A scene file is TOML (or the same keys in JSON)::

    margin = 0.01                 # metres of clearance required
    [[obstacle]]
    shape = "box"                 # centre [m], full size [m], optional rpy [rad]
    center = [0.5, 0.0, 0.2]
    size = [0.6, 1.0, 0.05]
    [[obstacle]]
    shape = "sphere"              # center, radius
    [[obstacle]]
    shape = "capsule"             # segment a-b, radius
    [[obstacle]]
    shape = "halfspace"           # the solid side is normal . x < offset
    normal = [0, 0, 1]
    offset = -0.1

Every obstacle may carry a ``name``.
"""

from __future__ import annotations

import json
import math
import weakref
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._kernels.collision import Collision, clearances
from ._files import load_json, read_text
from ._validate import MAX_POSITION
from .exceptions import InvalidInputError
from .orientation import rpy_to_matrix
from .robot.collision import RobotGeometry
from .robot.model import Robot

SHAPES = {"sphere": ("center", "radius"), "box": ("center", "size"), "capsule": ("a", "b", "radius"),
          "halfspace": ("normal", "offset")}
OPTIONAL = {"box": ("rpy",)}
PENALTY_WEIGHT = 1.0  # objective [m] per metre of missing clearance
ACM_SAMPLES = 2000  # random configurations sampled per robot for the allowed-collision matrix
ACM_NEVER_CLOSER = 0.02  # [m] pairs never closer than this in the samples are not checked


@dataclass(frozen=True)
class Obstacle:
    """One obstacle: shape ("sphere", "box", "capsule", "halfspace"), its parameters (arrays [m],
    rpy [rad], offset [m]) and a name."""

    shape: str
    params: dict
    name: str


def _vec(value, what: str, count: int = 3) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (count,) or not np.isfinite(arr).all():
        raise InvalidInputError(f"{what} must be {count} finite numbers; got {str(value)[:80]}")
    if np.abs(arr).max() > MAX_POSITION:  # beyond it the distance kernels overflow
        raise InvalidInputError(f"{what} is {arr.tolist()}: a value beyond {MAX_POSITION:g} is refused")
    return arr


def _num(value, what: str, *, positive=False) -> float:
    if isinstance(value, bool):
        value = None
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be a number; got {str(value)[:80]}") from None
    if not math.isfinite(x) or (positive and x <= 0):
        raise InvalidInputError(f"{what} must be a {'positive' if positive else 'finite'} number; got {value!r}")
    if abs(x) > MAX_POSITION:
        raise InvalidInputError(f"{what} is {x:g}: a value beyond {MAX_POSITION:g} m is refused")
    return x


@dataclass
class Scene:
    """Obstacles in the world frame and the clearance required of every answer.

    margin [m] >= 0: a pose is collision-free when every checked pair is at least margin apart.
    Add obstacles with add_sphere, add_box, add_capsule and add_halfspace (each returns the scene).
    """

    margin: float = 0.0
    obstacles: list = field(default_factory=list)

    def __post_init__(self):
        self.margin = _num(self.margin, "scene margin [m]")
        if self.margin < 0:
            raise InvalidInputError(f"scene margin must be >= 0 m; got {self.margin:g}")

    def _name(self, shape, name):
        return str(name) if name is not None else f"obstacle {len(self.obstacles)} ({shape})"

    def add_sphere(self, center, radius, *, name=None) -> "Scene":
        """A sphere: center (3,) [m], radius [m] > 0."""
        self.obstacles.append(Obstacle("sphere", {"center": _vec(center, "sphere center [m]"),
                                                  "radius": _num(radius, "sphere radius [m]", positive=True)},
                                       self._name("sphere", name)))
        return self

    def add_box(self, center, size, rpy=(0.0, 0.0, 0.0), *, name=None) -> "Scene":
        """A box: center (3,) [m], full size (3,) [m] > 0, orientation rpy (3,) [rad]."""
        size = _vec(size, "box size [m]")
        if (size <= 0).any():
            raise InvalidInputError(f"box size must be > 0 in every direction; got {size.tolist()}")
        self.obstacles.append(Obstacle("box", {"center": _vec(center, "box center [m]"), "size": size,
                                               "rpy": _vec(rpy, "box rpy [rad]")}, self._name("box", name)))
        return self

    def add_capsule(self, a, b, radius, *, name=None) -> "Scene":
        """A capsule: segment a-b (3,) [m], radius [m] > 0."""
        self.obstacles.append(Obstacle("capsule", {"a": _vec(a, "capsule a [m]"), "b": _vec(b, "capsule b [m]"),
                                                   "radius": _num(radius, "capsule radius [m]", positive=True)},
                                       self._name("capsule", name)))
        return self

    def add_halfspace(self, normal, offset, *, name=None) -> "Scene":
        """The solid half-space normal . x < offset: normal (3,) (normalised here), offset [m]."""
        normal = _vec(normal, "halfspace normal")
        norm = float(np.linalg.norm(normal))
        if norm < 1e-12:
            raise InvalidInputError("halfspace normal must be a non-zero vector")
        self.obstacles.append(Obstacle("halfspace", {"normal": normal / norm,
                                                     "offset": _num(offset, "halfspace offset [m]") / norm},
                                       self._name("halfspace", name)))
        return self

    def arrays(self):
        """(capsules (o, 7), boxes (b, 15), planes (p, 4), names in that order): kernel form (kept
        until the obstacles change)."""
        key = tuple(map(id, self.obstacles))
        cached = self.__dict__.get("_kernel_arrays")  # (not "_arrays": that would hide the method below)
        if cached is not None and cached[0] == key:
            return cached[1]
        out = self._arrays()
        self.__dict__["_kernel_arrays"] = (key, out)
        return out

    def _arrays(self):
        caps, boxes, planes = [], [], []
        cap_names, box_names, plane_names = [], [], []
        for ob in self.obstacles:
            p = ob.params
            if ob.shape == "sphere":
                caps.append([*p["center"], *p["center"], p["radius"]])
                cap_names.append(ob.name)
            elif ob.shape == "capsule":
                caps.append([*p["a"], *p["b"], p["radius"]])
                cap_names.append(ob.name)
            elif ob.shape == "box":
                boxes.append([*p["center"], *rpy_to_matrix(p["rpy"]).reshape(9), *(0.5 * p["size"])])
                box_names.append(ob.name)
            else:
                planes.append([*p["normal"], p["offset"]])
                plane_names.append(ob.name)
        return (np.array(caps, dtype=np.float64).reshape(-1, 7), np.array(boxes, dtype=np.float64).reshape(-1, 15),
                np.array(planes, dtype=np.float64).reshape(-1, 4), cap_names + box_names + plane_names)

    def to_dict(self) -> dict:
        """The scene file's keys (load_scene reads them back)."""
        out = []
        for ob in self.obstacles:
            entry = {"shape": ob.shape, "name": ob.name}
            entry.update({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in ob.params.items()})
            out.append(entry)
        return {"margin": self.margin, "obstacle": out}


def _key_line(text: str, index: int, key: str, toml: bool) -> int | None:
    """1-based line of `key` in obstacle `index` (0-based) of a scene file's text (None: not found)."""
    lines = text.splitlines()
    marker = "[[obstacle]]" if toml else '"shape"'
    seen = -1
    for i, line in enumerate(lines):
        if marker in line.replace(" ", "") if toml else marker in line:
            seen += 1
        if seen == index:
            stripped = line.strip()
            if (toml and (stripped.startswith(key + " ") or stripped.startswith(key + "="))) or \
                    (not toml and f'"{key}"' in line):
                return i + 1
        elif seen > index:
            break
    return None


def load_scene(path) -> Scene:
    """A Scene from a TOML (.toml) or JSON (.json) scene file (see this module's docstring); errors
    name the file, line and key."""
    import tomllib

    path = Path(path)
    text = read_text(path, InvalidInputError, "scene file")  # UTF-8, at most 16 MiB
    toml = path.suffix.lower() != ".json"
    kind = "TOML" if toml else "JSON"
    try:
        data = tomllib.loads(text) if toml else load_json(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError(f"{path}: not valid TOML: {exc}") from None
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path}, line {exc.lineno}: not valid JSON: {exc.msg}") from None
    except RecursionError:
        raise InvalidInputError(f"{path}: not valid {kind}: nested too deeply") from None
    except ValueError as exc:  # an integer beyond Python's digit limit
        raise InvalidInputError(f"{path}: not valid {kind}: {str(exc).split(';')[0]}") from None
    if not isinstance(data, dict):
        raise InvalidInputError(f"{path}: a scene file holds a table with 'margin' and 'obstacle'")
    unknown = set(data) - {"margin", "obstacle"}
    if unknown:
        raise InvalidInputError(f"{path}: unknown key {sorted(unknown)[0]!r}; a scene has 'margin' and 'obstacle'")
    try:
        scene = Scene(margin=data.get("margin", 0.0))
    except InvalidInputError as exc:
        raise InvalidInputError(f"{path}: key 'margin': {exc}") from None
    obstacles = data.get("obstacle", [])
    if not isinstance(obstacles, list):
        raise InvalidInputError(f"{path}: 'obstacle' must be a list of tables ([[obstacle]])")
    for i, ob in enumerate(obstacles):
        def where(key, i=i):
            line = _key_line(text, i, key, toml)
            return f"{path}, line {line}" if line else f"{path}"
        if not isinstance(ob, dict):
            raise InvalidInputError(f"{path}: obstacle {i} must be a table of keys")
        shape = ob.get("shape")
        if shape not in SHAPES:
            raise InvalidInputError(f"{where('shape')}: obstacle {i} key 'shape': unknown shape {shape!r}; "
                                    f"shapes: {', '.join(SHAPES)}")
        allowed = set(SHAPES[shape]) | set(OPTIONAL.get(shape, ())) | {"shape", "name"}
        for key in ob:
            if key not in allowed:
                raise InvalidInputError(f"{where(key)}: obstacle {i} ({shape}): unknown key {key!r}; "
                                        f"keys: {', '.join(sorted(allowed))}")
        for key in SHAPES[shape]:
            if key not in ob:
                raise InvalidInputError(f"{where('shape')}: obstacle {i} ({shape}) needs key {key!r}")
        adder = getattr(scene, f"add_{shape}")
        kwargs = {k: ob[k] for k in SHAPES[shape] + OPTIONAL.get(shape, ()) if k in ob}
        for key, value in kwargs.items():  # checked one key at a time, so the error names it
            try:
                if key in ("radius", "offset"):
                    _num(value, key, positive=key == "radius")
                elif key == "size":
                    arr = _vec(value, key)
                    if (arr <= 0).any():
                        raise InvalidInputError(f"box size must be > 0 in every direction; got {arr.tolist()}")
                else:
                    _vec(value, key)
            except InvalidInputError as exc:
                raise InvalidInputError(f"{where(key)}: obstacle {i} ({shape}) key {key!r}: {exc}") from None
        try:
            adder(**kwargs, name=ob.get("name"))
        except InvalidInputError as exc:
            raise InvalidInputError(f"{where('shape')}: obstacle {i} ({shape}): {exc}") from None
    return scene


def as_scene(scene) -> Scene | None:
    """None, a Scene, or a scene file path -> Scene or None."""
    if scene is None or isinstance(scene, Scene):
        return scene
    if isinstance(scene, (str, Path)):
        return load_scene(scene)
    raise InvalidInputError(f"scene must be a beekin.Scene or a scene file path; got {type(scene).__name__}")


# --------------------------------------------------------------------------- the kernel record

_EMPTY7 = np.zeros((0, 7))
_SAMPLED: "weakref.WeakKeyDictionary[RobotGeometry, np.ndarray]" = weakref.WeakKeyDictionary()


def _starts(geometry: RobotGeometry, n: int) -> np.ndarray:
    return np.searchsorted(geometry.link, np.arange(-1, n + 1)).astype(np.int64)


def _candidate_pairs(geometry: RobotGeometry) -> np.ndarray:
    """Capsule pairs on links more than one joint apart, less the disabled link pairs."""
    out = []
    m = len(geometry.link)
    for i in range(m):
        for j in range(i + 1, m):
            if abs(int(geometry.link[i]) - int(geometry.link[j])) <= 1:
                continue  # the same or adjacent links: always touching at the joint
            if frozenset((geometry.names[i], geometry.names[j])) in geometry.disabled:
                continue
            out.append((i, j))
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def self_pairs(robot: Robot, geometry: RobotGeometry, pre, joint_types) -> np.ndarray:
    """The allowed-collision matrix as the list of checked capsule pairs (p, 2): pairs on links
    more than one joint apart, not disabled, and not found always in collision or never within
    ACM_NEVER_CLOSER in ACM_SAMPLES uniform random configurations (sampled once per geometry, with
    a fixed seed, as MoveIt's setup assistant does)."""
    cached = _SAMPLED.get(geometry)
    if cached is not None:
        return cached
    pairs = _candidate_pairs(geometry)
    if len(pairs):
        col = Collision(geometry.link, _starts(geometry, robot.dof), geometry.local, pairs, _EMPTY7,
                        np.zeros((0, 15)), np.zeros((0, 4)), 0.0, 1.0)
        rng = np.random.default_rng(0)
        lower, upper = np.asarray(robot.lower, float), np.asarray(robot.upper, float)
        dmin = np.full(len(pairs), np.inf)
        dmax = np.full(len(pairs), -np.inf)
        for _ in range(ACM_SAMPLES):
            d = clearances(lower + rng.random(robot.dof) * (upper - lower), col, pre, joint_types)
            np.minimum(dmin, d, out=dmin)
            np.maximum(dmax, d, out=dmax)
        pairs = pairs[(dmax >= 0.0) & (dmin < ACM_NEVER_CLOSER)]
    pairs = np.ascontiguousarray(pairs)
    _SAMPLED[geometry] = pairs
    return pairs


def collision_record(robot: Robot, geometry: RobotGeometry | None, scene: Scene | None, self_collision: bool,
                     pre, joint_types) -> tuple[Collision, list]:
    """The Collision the kernels read, and the names of the two sides of every checked pair in
    the order of _kernels.collision.pair_distances."""
    if geometry is None:
        geometry = RobotGeometry(np.zeros(0, np.int64), np.zeros((0, 7)), (), ("base",), frozenset())
    pairs = self_pairs(robot, geometry, pre, joint_types) if self_collision else np.zeros((0, 2), np.int64)
    if scene is not None:
        caps, boxes, planes, names = scene.arrays()
        margin = scene.margin
    else:
        caps, boxes, planes, names = _EMPTY7, np.zeros((0, 15)), np.zeros((0, 4)), []
        margin = 0.0
    col = Collision(geometry.link, _starts(geometry, robot.dof), geometry.local, pairs, caps, boxes, planes,
                    float(margin), PENALTY_WEIGHT)
    labels = [(geometry.names[i], geometry.names[j]) for i, j in pairs]
    for i in range(len(geometry.link)):
        if geometry.link[i] < 0:
            continue  # shapes fixed to the base are not checked against the world
        labels.extend((geometry.names[i], name) for name in names)
    return col, labels
