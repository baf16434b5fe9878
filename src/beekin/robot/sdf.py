"""Robots from SDFormat files (``.sdf`` models, ``.world`` files holding one model), read with lxml.

No maintained SDFormat parser installs from PyPI on its own: Gazebo's ``sdformat14-py-bindings``
wheel needs Gazebo's shared library ``libsdformat14`` installed beside it, and ``python-sdformat``
(last release 2022) binds the elements without their frame semantics or ``<include>``. So the file
is read here, following the SDFormat specification:

- every ``<link>``, ``<joint>``, ``<frame>`` and nested ``<model>`` is a frame; nested names are
  scoped (``gripper::palm``), ``__model__`` is the model frame of a scope, ``world`` the world;
- ``<pose relative_to="F">`` (SDFormat 1.7+) gives a frame's pose in frame F; without it a link or
  a nested model is posed in its model's frame, a joint in its child link's frame, a ``<frame>`` in
  the frame it is ``attached_to`` (default ``__model__``); a model's ``placement_frame`` is honoured;
  poses are ``x y z roll pitch yaw`` (``degrees="true"``) or ``rotation_format="quat_xyzw"``;
- a joint's ``<axis><xyz>`` is expressed in the joint frame, or in ``expressed_in="F"`` (1.7+); in
  SDFormat 1.5 and 1.6 in the model frame where ``<use_parent_model_frame>`` is true, in 1.4 always;
- ``<include>`` with a ``model://NAME`` URI (or a path) is looked for as robot/uris.py says, as a
  folder holding ``model.config`` (which names the ``.sdf``) or ``model.sdf``; its ``<name>``,
  ``<pose>`` and ``<placement_frame>`` replace the model's own.

The chain between two links is then built as for URDF: revolute, continuous and prismatic joints move
(a revolute joint without finite limits is continuous), fixed joints are folded in; ball, universal
and other joints outside the chain are ignored, and so are loops: a link that is the child of one
chain-able joint and of ball (universal, ...) joints is reached through the chain-able one, and a loop
elsewhere in the model never matters (a chain through a link with two chain-able parents is refused).
Collision shapes are kept for robot/collision.py.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..exceptions import RobotModelError
from ..orientation import rpy_to_matrix
from .model import Robot
from .trees import (
    check_tree,
    children_of,
    default_tip,
    path_between,
    split_chain,
    unknown_link_error,
)
from .urdf import ChainJoint, from_chain

SDF_SUFFIXES = (".sdf", ".world")
MOVING = ("revolute", "continuous", "prismatic")
UNLIMITED = 1e15  # |limit| at or beyond this is no limit (SDFormat's default is 1e16)


# --------------------------------------------------------------------------- reading XML

def _parse_xml(path: Path):
    from lxml import etree

    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RobotModelError(f"{path}: cannot read the SDF file ({exc})") from None
    try:
        return etree.fromstring(data, etree.XMLParser(remove_comments=True), base_url=str(path))
    except etree.XMLSyntaxError as exc:
        # Some shipped files put a comment before the XML declaration: read them without it.
        text = data.decode("utf-8", "replace")
        start = text.find("<?xml")
        if start > 0:
            end = text.find("?>", start)
            try:
                return etree.fromstring((text[:start] + text[end + 2:]).encode(),
                                        etree.XMLParser(remove_comments=True), base_url=str(path))
            except etree.XMLSyntaxError:
                pass
        raise RobotModelError(f"{path}: not valid XML: {exc}") from None


def _where(label: str, element) -> str:
    line = getattr(element, "sourceline", None)
    return f"{label}: line {line}" if line else label


def _text(el, tag: str, default=None):
    child = el.find(tag)
    if child is None or child.text is None or not child.text.strip():
        return default
    return child.text.strip()


def _numbers(label: str, el, count: int | Sequence[int], what: str) -> list:
    counts = (count,) if isinstance(count, int) else tuple(count)
    text = (el.text or "").strip()
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        values = None
    if values is None or len(values) not in counts or not all(math.isfinite(v) for v in values):
        need = " or ".join(str(c) for c in counts)
        raise RobotModelError(f"{_where(label, el)}: {what} <{el.tag}>{text}</{el.tag}>: need {need} finite numbers")
    return values


def _number(label: str, parent, tag: str, what: str, default=None) -> float:
    el = parent.find(tag)
    if el is None:
        if default is None:
            raise RobotModelError(f"{_where(label, parent)}: {what} needs <{tag}>")
        return default
    return _numbers(label, el, 1, what)[0]


def _version(label: str, root) -> tuple:
    text = root.get("version") or "1.7"
    try:
        return tuple(int(p) for p in text.split(".")[:2])
    except ValueError:
        raise RobotModelError(f"{_where(label, root)}: <sdf version={text!r}> is not a version number") from None


def _pose_matrix(label: str, pose_el) -> np.ndarray:
    """(4, 4) of a <pose> element: x y z roll pitch yaw (rad, or deg with degrees="true"), or with
    rotation_format="quat_xyzw" x y z qx qy qz qw."""
    out = np.eye(4)
    if pose_el is None or not (pose_el.text or "").strip():
        return out
    form = pose_el.get("rotation_format", "euler_rpy")
    if form == "quat_xyzw":
        v = _numbers(label, pose_el, 7, "pose")
        q = np.array(v[3:7])
        norm = float(np.linalg.norm(q))
        if norm < 1e-12:
            raise RobotModelError(f"{_where(label, pose_el)}: <pose> quaternion is zero")
        x, y, z, w = q / norm
        out[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                       [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                       [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    elif form == "euler_rpy":
        v = _numbers(label, pose_el, 6, "pose")
        rpy = np.array(v[3:6])
        if (pose_el.get("degrees") or "false").strip().lower() in ("true", "1"):
            rpy = np.deg2rad(rpy)
        out[:3, :3] = rpy_to_matrix(rpy)
    else:
        raise RobotModelError(f"{_where(label, pose_el)}: <pose rotation_format={form!r}>; use euler_rpy or quat_xyzw")
    out[:3, 3] = v[:3]
    return out


def _inv(t: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


# --------------------------------------------------------------------------- the frame graph

@dataclass
class _Frame:
    ref: str  # scoped name of the frame the pose is given in ("world" for a top model)
    pose: np.ndarray
    kind: str  # "link", "joint", "frame", "model" (a scope's __model__), "alias" (a nested model's name)
    where: str
    attached_to: str | None = None  # frames: the frame they are attached to; models: the canonical link
    placement: str | None = None  # models: the placement frame (scoped), whose pose `pose` gives


@dataclass
class _Joint:
    name: str
    kind: str
    parent: str  # scoped frame names as written
    child: str
    element: object
    label: str
    scope: str
    version: tuple


@dataclass
class _Link:
    name: str
    element: object
    label: str
    directory: Path
    scope: str


@dataclass
class _Model:
    """A model flattened: every frame, link and joint of it and of its nested and included models."""

    frames: dict = field(default_factory=dict)
    links: dict = field(default_factory=dict)
    joints: list = field(default_factory=list)


class _Reader:
    def __init__(self, package_dirs: tuple):
        self.package_dirs = package_dirs
        self.files: list = []  # every file read (the top one and each include)

    def scoped(self, scope: str, name: str) -> str:
        if name == "world":
            return "world"
        return scope + name

    def add_model(self, out: _Model, model_el, scope: str, label: str, directory: Path, version: tuple,
                  ref: str, pose: np.ndarray, placement: str | None, where: str) -> None:
        """Add model `model_el` at `scope` ('' for the top, 'name::' nested) with its model frame posed
        by `pose` in frame `ref` (or its placement frame there)."""
        model_frame = scope + "__model__"
        if model_frame in out.frames:
            raise RobotModelError(f"{where}: model name {scope[:-2]!r} is used twice")
        canonical = model_el.get("canonical_link")
        out.frames[model_frame] = _Frame(ref, pose, "model", where,
                                         attached_to=None if canonical is None else scope + canonical,
                                         placement=None if placement is None else scope + placement)
        first_link = None
        for el in model_el:
            if not isinstance(el.tag, str):
                continue
            tag = el.tag
            if tag in ("link", "joint", "frame", "model"):
                name = el.get("name")
                if not name:
                    raise RobotModelError(f"{_where(label, el)}: <{tag}> without a name")
                if "::" in name or name in ("world", "__model__"):
                    raise RobotModelError(f"{_where(label, el)}: <{tag} name={name!r}> is a reserved name")
                full = scope + name
                if full in out.frames:
                    raise RobotModelError(f"{_where(label, el)}: the name {full!r} is used twice in the model; "
                                          f"link, joint, frame and model names must be unique")
            if tag == "link":
                pose_el = el.find("pose")
                rel = None if pose_el is None else pose_el.get("relative_to")
                out.frames[full] = _Frame(self.scoped(scope, rel) if rel else model_frame,
                                          _pose_matrix(label, pose_el), "link", _where(label, el))
                out.links[full] = _Link(full, el, label, directory, scope)
                first_link = first_link or full
            elif tag == "joint":
                kind = el.get("type")
                parent, child = _text(el, "parent"), _text(el, "child")
                if not kind or not parent or not child:
                    raise RobotModelError(f"{_where(label, el)}: joint {name!r} needs type=, <parent> and <child>")
                pose_el = el.find("pose")
                rel = None if pose_el is None else pose_el.get("relative_to")
                out.frames[full] = _Frame(self.scoped(scope, rel or child), _pose_matrix(label, pose_el), "joint",
                                          _where(label, el), attached_to=self.scoped(scope, child))
                out.joints.append(_Joint(full, kind, self.scoped(scope, parent), self.scoped(scope, child), el,
                                         label, scope, version))
            elif tag == "frame":
                attached = el.get("attached_to") or "__model__"
                pose_el = el.find("pose")
                rel = None if pose_el is None else pose_el.get("relative_to")
                out.frames[full] = _Frame(self.scoped(scope, rel or attached), _pose_matrix(label, pose_el), "frame",
                                          _where(label, el), attached_to=self.scoped(scope, attached))
            elif tag == "model":
                pose_el = el.find("pose")
                rel = None if pose_el is None else pose_el.get("relative_to")
                out.frames[full] = _Frame(full + "::__model__", np.eye(4), "alias", _where(label, el))
                self.add_model(out, el, full + "::", label, directory, version,
                               self.scoped(scope, rel) if rel else model_frame, _pose_matrix(label, pose_el),
                               el.get("placement_frame"), _where(label, el))
                first_link = first_link or out.frames[full + "::__model__"].attached_to
            elif tag == "include":
                first = self.add_include(out, el, scope, label, directory, model_frame)
                first_link = first_link or first
        if out.frames[model_frame].attached_to is None:
            out.frames[model_frame].attached_to = first_link

    def include_target(self, label: str, el, directory: Path):
        """(model element, its file label, its folder, its SDF version) of an <include>."""
        from .uris import resolve_uri

        uri = _text(el, "uri")
        if not uri:
            raise RobotModelError(f"{_where(label, el)}: <include> needs a <uri>")
        where = _where(label, el)
        try:
            found = resolve_uri(uri, directory, self.package_dirs, what="included model", where=where, directory=True)
        except RobotModelError:
            found = resolve_uri(uri, directory, self.package_dirs, what="included model", where=where)
        if found.is_dir():
            found = _model_file(found, where)
        root = _parse_xml(found)
        self.files.append(str(found))
        inner = root.find("model")
        if root.tag != "sdf" or inner is None:
            raise RobotModelError(f"{where}: included file {found} holds no <sdf><model>")
        return inner, str(found), found.parent, _version(str(found), root)

    def add_include(self, out: _Model, el, scope: str, label: str, directory: Path, model_frame: str):
        if (_text(el, "merge") or "false").lower() in ("true", "1"):
            raise RobotModelError(f"{_where(label, el)}: <include> with <merge>true</merge> is not supported; "
                                  f"include the model without merging")
        inner, inner_label, inner_dir, inner_version = self.include_target(label, el, directory)
        name = _text(el, "name") or inner.get("name")
        if not name:
            raise RobotModelError(f"{_where(label, el)}: the included model has no name")
        full = scope + name
        if full in out.frames:
            raise RobotModelError(f"{_where(label, el)}: the name {full!r} is used twice in the model")
        pose_el = el.find("pose")
        own_pose = inner.find("pose")
        if pose_el is None:
            pose_el, rel = own_pose, None
        else:
            rel = pose_el.get("relative_to")
        placement = _text(el, "placement_frame") or inner.get("placement_frame")
        out.frames[full] = _Frame(full + "::__model__", np.eye(4), "alias", _where(label, el))
        self.add_model(out, inner, full + "::", inner_label, inner_dir, inner_version,
                       self.scoped(scope, rel) if rel else model_frame,
                       _pose_matrix(inner_label if pose_el is own_pose else label, pose_el), placement,
                       _where(label, el))
        return out.frames[full + "::__model__"].attached_to


def _model_file(folder: Path, where: str) -> Path:
    """The .sdf file of a model folder: the one its model.config names (the newest <sdf version>), else
    model.sdf."""
    config = folder / "model.config"
    if config.is_file():
        from lxml import etree

        try:
            root = etree.parse(str(config)).getroot()
        except (OSError, etree.XMLSyntaxError) as exc:
            raise RobotModelError(f"{config}: cannot read the model.config ({exc})") from None
        entries = [(_version(str(config), e), (e.text or "").strip()) for e in root.findall("sdf")]
        entries = [(v, name) for v, name in entries if name]
        if entries:
            path = folder / max(entries)[1]
            if not path.is_file():
                raise RobotModelError(f"{config}: names {path.name}, which is not in {folder}")
            return path
    if (folder / "model.sdf").is_file():
        return folder / "model.sdf"
    raise RobotModelError(f"{where}: model folder {folder} has neither a model.config naming its .sdf nor a model.sdf")


class _Poses:
    """Frame poses in the world (or in any frame of the chain that leads to it), with cycle checks."""

    def __init__(self, label: str, frames: dict):
        self.label = label
        self.frames = frames
        self.memo: dict = {"world": np.eye(4)}

    def _frame(self, name: str, asked_by: str) -> _Frame:
        if name not in self.frames:
            raise RobotModelError(f"{asked_by}: frame {name!r} is not in the model; frames: "
                                  f"{', '.join(n for n in self.frames if not n.endswith('__model__'))}")
        return self.frames[name]

    def local(self, name: str) -> np.ndarray:
        """The pose of frame `name` in the frame its pose is given in."""
        f = self.frames[name]
        if f.kind == "model" and f.placement is not None:
            return f.pose @ _inv(self.within(f.placement, name))
        return f.pose

    def within(self, name: str, stop: str) -> np.ndarray:
        """The pose of frame `name` in frame `stop`, which its chain of relative_to frames reaches."""
        chain, node, seen = [], name, set()
        while node != stop:
            if node == "world":
                raise RobotModelError(f"{self.label}: frame {name!r} is not posed within {stop!r}")
            if node in seen:
                raise RobotModelError(f"{self._frame(node, self.label).where}: the poses of frames "
                                      f"{', '.join(sorted(seen))} are relative to each other in a cycle")
            seen.add(node)
            chain.append(node)
            node = self._frame(node, self.label).ref
        out = np.eye(4)
        for node in reversed(chain):
            out = out @ self.local(node)
        return out

    def world(self, name: str) -> np.ndarray:
        """The pose of frame `name` in the world."""
        if name in self.memo:
            return self.memo[name]
        chain, node, seen = [], name, set()
        while node not in self.memo:
            if node in seen:
                raise RobotModelError(f"{self.frames[node].where}: the poses of frames {', '.join(sorted(seen))} "
                                      f"are relative to each other in a cycle")
            seen.add(node)
            f = self._frame(node, self.frames[chain[-1]].where if chain else self.label)
            chain.append(node)
            node = f.ref
        out = self.memo[node]
        for node in reversed(chain):
            out = out @ self.local(node)
            self.memo[node] = out
        return out

    def link_of(self, name: str, asked_by: str) -> str:
        """The link frame `name` is attached to (a link itself, a frame's attached_to, a model's canonical
        link, a joint's child), or 'world'."""
        node, seen = name, set()
        while True:
            if node == "world":
                return node
            f = self._frame(node, asked_by)
            if f.kind == "link":
                return node
            if node in seen or (f.kind != "alias" and f.attached_to is None):
                raise RobotModelError(f"{asked_by}: frame {name!r} is attached to no link")
            seen.add(node)
            node = f.ref if f.kind == "alias" else f.attached_to


# --------------------------------------------------------------------------- the robot

@dataclass(frozen=True)
class SdfChainSource:
    """Where a Robot came from in its SDF file, for the collision geometry (robot/collision.py).

    label: the file (for errors); base_link; steps: ((ChainJoint, link reached after it or None), ...)
    from the base outwards; links: {link name: _Link}; poses: the frame poses; fixed_children:
    {link: [(child link, (4, 4) child in link), ...]} links welded to a link by fixed joints off the
    chain; package_dirs."""

    label: str
    base_link: str
    steps: tuple
    links: dict
    poses: object
    fixed_children: dict
    package_dirs: tuple = ()


CHAIN_SOURCES: weakref.WeakKeyDictionary[Robot, SdfChainSource] = weakref.WeakKeyDictionary()
INCLUDED: weakref.WeakKeyDictionary[Robot, tuple] = weakref.WeakKeyDictionary()


def _choose_model(label: str, root, reader: _Reader, path: Path, model: str | None):
    """(model element, label, folder, version, pose element or None, placement) of the file's model."""
    version = _version(label, root)
    if root.tag != "sdf":
        raise RobotModelError(f"{_where(label, root)}: the root element is <{root.tag}>, an SDF file needs <sdf>")
    models = [(el, label, path.parent, version, el.find("pose"), el.get("placement_frame"))
              for el in root.findall("model")]
    worlds = root.findall("world")
    if len(worlds) > 1:
        raise RobotModelError(f"{label}: the file holds {len(worlds)} worlds; give a file with one")
    skipped = []
    for world in worlds:
        for el in world:
            if not isinstance(el.tag, str):
                continue
            if el.tag == "model":
                models.append((el, label, path.parent, version, el.find("pose"), el.get("placement_frame")))
            elif el.tag == "include":
                try:
                    inner, inner_label, inner_dir, inner_version = reader.include_target(label, el, path.parent)
                except RobotModelError as exc:
                    skipped.append(f"{_text(el, 'uri')} ({exc})")
                    continue
                inner = _renamed(inner, _text(el, "name"))
                pose = el.find("pose") if el.find("pose") is not None else inner.find("pose")
                models.append((inner, inner_label, inner_dir, inner_version, pose,
                               _text(el, "placement_frame") or inner.get("placement_frame")))
    names = [m[0].get("name") for m in models]
    if model is not None:
        chosen = [m for m in models if m[0].get("name") == model]
        if not chosen:
            raise RobotModelError(f"{label}: no model {model!r}; models: {', '.join(map(str, names)) or 'none'}"
                                  + (f"; includes not read: {'; '.join(skipped)}" if skipped else ""))
        return chosen[0]
    if len(models) > 1:  # a world: the one model with moving joints (ground planes and props have none)
        movers = [m for m in models if any(j.get("type") in MOVING for j in m[0].iter("joint"))]
        if len(movers) == 1:
            return movers[0]
        raise RobotModelError(f"{label}: the file holds {len(models)} models ({', '.join(map(str, names))}); "
                              f"choose one with model=")
    if not models:
        raise RobotModelError(f"{label}: no <model> in the file"
                              + (f"; includes not read: {'; '.join(skipped)}" if skipped else ""))
    return models[0]


def _renamed(model_el, name):
    if name:
        import copy

        model_el = copy.copy(model_el)
        model_el.set("name", name)
    return model_el


def _axis(label: str, joint: _Joint, poses: _Poses) -> np.ndarray:
    """The joint's axis (3,) in its joint frame."""
    axis_el = joint.element.find("axis")
    if axis_el is None or axis_el.find("xyz") is None:
        if joint.kind in MOVING:
            raise RobotModelError(f"{_where(joint.label, joint.element)}: joint {joint.name!r} needs <axis><xyz>")
        return np.array([0.0, 0.0, 1.0])
    xyz_el = axis_el.find("xyz")
    axis = np.array(_numbers(joint.label, xyz_el, 3, f"joint {joint.name!r}:"))
    if np.linalg.norm(axis) < 1e-12:
        raise RobotModelError(f"{_where(joint.label, xyz_el)}: joint {joint.name!r} <axis><xyz> is the zero vector")
    frame = None  # the frame the axis is expressed in; None: the joint frame
    if joint.version >= (1, 7):
        expressed = xyz_el.get("expressed_in")
        if expressed:
            frame = joint.scope + "__model__" if expressed == "__model__" else poses_scoped(joint.scope, expressed)
    elif joint.version < (1, 5) or (_text(axis_el, "use_parent_model_frame") or "false").lower() in ("true", "1"):
        frame = joint.scope + "__model__"
    if frame is not None:
        rot = poses.world(joint.name)[:3, :3].T @ poses.world(frame)[:3, :3]
        axis = rot @ axis
    return axis


def poses_scoped(scope: str, name: str) -> str:
    return "world" if name == "world" else scope + name


def _limits(joint: _Joint) -> tuple[str, float, float]:
    """(kind, lower, upper): a revolute joint without finite limits becomes continuous."""
    kind = joint.kind
    if kind == "continuous" or kind == "fixed":
        return kind, -np.pi, np.pi
    limit = None if joint.element.find("axis") is None else joint.element.find("axis").find("limit")
    what = f"joint {joint.name!r}"
    lower = -np.inf if limit is None else _number(joint.label, limit, "lower", what, -np.inf)
    upper = np.inf if limit is None else _number(joint.label, limit, "upper", what, np.inf)
    finite = abs(lower) < UNLIMITED and abs(upper) < UNLIMITED
    if kind == "revolute" and not finite:
        return "continuous", -np.pi, np.pi
    if not finite:
        raise RobotModelError(f"{_where(joint.label, joint.element)}: prismatic joint {joint.name!r} needs finite "
                              f"<axis><limit><lower> and <upper>")
    if not lower < upper:
        raise RobotModelError(f"{_where(joint.label, joint.element)}: joint {joint.name!r} limits lower {lower:g} >= "
                              f"upper {upper:g}; lower must be < upper")
    return kind, lower, upper


def load_sdf(path, base_link: str | None = None, tip_link: str | None = None, *, name: str | None = None,
             chain: str | None = None, model: str | None = None, package_dirs=None) -> Robot:
    """A Robot from the chain of an SDFormat model between two links.

    Args:
        path: a ``.sdf`` file holding a model, or a ``.world`` (or ``.sdf``) file whose world holds one
            model with moving joints (or name it with `model`).
        base_link, tip_link: the chain's ends, as scoped link names (``arm::link1`` in a nested or
            included model); default the root link and the one leaf below the moving joints.
        name: the Robot's name (default the model's name).
        chain: ``"TIP"`` or ``"BASE:TIP"`` instead of base_link and tip_link (``model.sdf:BASE:TIP``).
        model: the model's name where the file holds several.
        package_dirs: folders to look for ``model://`` and ``package://`` files in (robot/uris.py).
    """
    from .uris import package_dirs_option

    package_dirs = package_dirs_option(package_dirs)
    path = Path(path)
    if not path.is_file():
        raise RobotModelError(f"{path}: no such SDF file")
    label = str(path)
    root = _parse_xml(path)
    reader = _Reader(package_dirs)
    model_el, model_label, model_dir, version, pose_el, placement = _choose_model(label, root, reader, path, model)
    flat = _Model()
    reader.add_model(flat, model_el, "", model_label, model_dir, version, "world",
                     _pose_matrix(model_label, pose_el), placement, _where(model_label, model_el))
    poses = _Poses(label, flat.frames)
    robot_name = name or model_el.get("name") or path.stem

    # The link graph: every joint whose ends are links (frames resolved to the links they are attached to).
    parent_joints: dict = {}
    for joint in flat.joints:
        where = _where(joint.label, joint.element)
        joint.parent_link = poses.link_of(joint.parent, where)
        joint.child_link = poses.link_of(joint.child, where)
        if joint.child_link == "world":
            raise RobotModelError(f"{where}: joint {joint.name!r} has the world as its child")
        parent_joints.setdefault(joint.child_link, []).append(joint)
    for child, joints in parent_joints.items():  # a loop closed by a ball (universal, ...) joint: the other is the tree's
        chainable = [j for j in joints if j.kind in MOVING + ("fixed",)]
        if len(joints) > 1 and len(chainable) == 1:
            parent_joints[child] = chainable
    nodes = list(flat.links) + (["world"] if any(j.parent_link == "world" for j in flat.joints) else [])
    is_tree = all(len(js) == 1 for js in parent_joints.values())
    if chain is not None:
        if base_link is not None or tip_link is not None:
            raise RobotModelError(f"{label}: give the chain either as {chain!r} or as base and tip links, not both")
        base_link, tip_link = split_chain(label, chain, nodes.__contains__, nodes.__contains__)
    parent = {child: js[0].parent_link for child, js in parent_joints.items() if len(js) == 1}
    for role, link in (("base", base_link), ("tip", tip_link)):
        if link is not None and link not in nodes:
            raise RobotModelError(unknown_link_error(label, role, link, nodes, children_of(nodes, parent)))
    if base_link is None or tip_link is None:
        if not is_tree:
            loops = sorted(c for c, js in parent_joints.items() if len(js) > 1)
            raise RobotModelError(f"{label}: links {', '.join(loops)} are children of several joints (kinematic "
                                  f"loops); name the chain's base and tip links (FILE:BASE:TIP)")
        tree_root = check_tree(label, nodes, parent)
        base_link = base_link or tree_root
        if tip_link is None:
            into = {c: js[0] for c, js in parent_joints.items()}
            tip_link = default_tip(label, base_link, children_of(nodes, parent),
                                   lambda link: into[link].kind != "fixed")
    path_links = _path(label, base_link, tip_link, parent_joints, parent)
    steps, joints_used = [], []
    for link in path_links:
        joint = parent_joints[link][0]
        joints_used.append(joint)
        where = _where(joint.label, joint.element)
        if joint.kind not in MOVING + ("fixed",):
            raise RobotModelError(f"{where}: the chain passes through the {joint.kind} joint {joint.name!r}; a chain "
                                  f"may only hold revolute, continuous, prismatic and fixed joints")
        kind, lower, upper = _limits(joint)
        x_parent = poses.world(joint.parent_link)
        x_joint = poses.world(joint.name)
        x_child = poses.world(link)
        steps.append((ChainJoint(joint.name, kind, _inv(x_parent) @ x_joint, _axis(label, joint, poses), lower, upper,
                                 None, where), None))
        steps.append((ChainJoint(f"{joint.name} -> {link}", "fixed", _inv(x_joint) @ x_child, where=where), link))
    if not any(j.kind != "fixed" for j in joints_used):
        raise RobotModelError(f"{label}: the chain {base_link!r} -> {tip_link!r} has no moving joint")
    robot = from_chain([s[0] for s in steps], name=robot_name,
                       source=f"SDF {path.name}, model {model_el.get('name')}, chain {base_link} -> {tip_link}")
    on_chain = {base_link, *path_links}
    fixed_children: dict = {}
    for joint in flat.joints:
        if joint.kind == "fixed" and joint.child_link not in on_chain and joint.parent_link in flat.links \
                and len(parent_joints[joint.child_link]) == 1:
            offset = _inv(poses.world(joint.parent_link)) @ poses.world(joint.child_link)
            fixed_children.setdefault(joint.parent_link, []).append((joint.child_link, offset))
    CHAIN_SOURCES[robot] = SdfChainSource(label, base_link, tuple(steps), dict(flat.links), poses, fixed_children,
                                          package_dirs)
    INCLUDED[robot] = tuple(reader.files)
    return robot


def _path(label: str, base: str, tip: str, parent_joints: dict, parent: dict) -> list:
    """The links below `base` down to `tip` (base excluded), walking up from the tip through the one
    joint each link is the child of."""
    if all(len(js) == 1 for js in parent_joints.values()):
        return path_between(label, base, tip, parent)
    out, node, seen = [], tip, set()
    while node != base:
        joints = parent_joints.get(node, [])
        if not joints:
            raise RobotModelError(f"{label}: tip link {tip!r} is not below base link {base!r}: no chain between them")
        if len(joints) > 1:
            raise RobotModelError(f"{label}: link {node!r} on the chain is the child of several joints "
                                  f"({', '.join(j.name for j in joints)}): a kinematic loop; choose a chain without it")
        if node in seen:
            raise RobotModelError(f"{label}: the joints form a cycle through link {node!r}")
        seen.add(node)
        out.append(node)
        node = joints[0].parent_link
    out.reverse()
    return out


def collision_shapes(source: SdfChainSource, link: str) -> list:
    """[(shape, (4, 4) shape in link, where, folder)] of a link's <collision> elements; shape is
    ("sphere", r), ("cylinder", r, length), ("capsule", r, length), ("box", (3,)), ("ellipsoid", (3,)),
    ("mesh", uri, scale (3,)), or None for a plane (no solid)."""
    info = source.links[link]
    label = info.label
    out = []
    x_link_inv = _inv(source.poses.world(link))
    for index, coll in enumerate(info.element.findall("collision")):
        pose_el = coll.find("pose")
        rel = None if pose_el is None else pose_el.get("relative_to")
        base = source.poses.world(poses_scoped(info.scope, rel)) if rel else source.poses.world(link)
        offset = x_link_inv @ base @ _pose_matrix(label, pose_el)
        geometry = coll.find("geometry")
        shape_el = None if geometry is None else next((c for c in geometry if isinstance(c.tag, str)), None)
        where = _where(label, coll)
        if shape_el is None:
            raise RobotModelError(f"{where}: <collision> without a <geometry> shape")
        kind = shape_el.tag
        what = f"<collision> of link {link!r}:"
        if kind == "sphere":
            shape = ("sphere", _number(label, shape_el, "radius", what))
        elif kind in ("cylinder", "capsule"):
            shape = (kind, _number(label, shape_el, "radius", what), _number(label, shape_el, "length", what))
        elif kind == "box":
            size_el = shape_el.find("size")
            if size_el is None:
                raise RobotModelError(f"{_where(label, shape_el)}: {what} <box> needs <size>")
            shape = ("box", np.array(_numbers(label, size_el, 3, what)))
        elif kind == "ellipsoid":
            radii_el = shape_el.find("radii")
            if radii_el is None:
                raise RobotModelError(f"{_where(label, shape_el)}: {what} <ellipsoid> needs <radii>")
            shape = ("ellipsoid", np.array(_numbers(label, radii_el, 3, what)))
        elif kind == "mesh":
            uri = _text(shape_el, "uri")
            scale_el = shape_el.find("scale")
            scale = np.ones(3) if scale_el is None else np.array(_numbers(label, scale_el, 3, what))
            shape = ("mesh", uri or "", scale)
        elif kind == "plane":
            shape = None
        else:
            raise RobotModelError(f"{_where(label, shape_el)}: unknown collision shape <{kind}>; supported: sphere, "
                                  f"cylinder, capsule, box, ellipsoid, mesh, plane")
        out.append((shape, offset, f"{where} (collision {coll.get('name') or index})", info.directory))
    return out
