"""Robots from joint chains: URDF files (through ``yourdfpy``) and explicit chains.

A chain joint moves about (or along) an arbitrary unit axis ``a`` in its own frame, after a fixed
``origin`` transform. The core Robot only knows motions about / along the local z axis, so every
joint is reduced to that form exactly: with ``R`` a rotation taking z onto ``a``,

    Rot(a, q) = R RotZ(q) R^T,   Trans(a q) = R TransZ(q) R^T,

so ``R`` is folded into this joint's ``pre`` and ``R^T`` into the next fixed transform (the next
joint's ``pre``, or ``post`` after the last). Fixed joints are multiplied into the same running
fixed transform. The compiled kernels then serve URDF robots unchanged.
"""

from __future__ import annotations

import os
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..exceptions import RobotModelError
from ..orientation import rotation_z_onto, rpy_to_matrix
from .model import MAX_ANGLE, MAX_LENGTH, MAX_MULTIPLIER, PRISMATIC, REVOLUTE, JointCoupling, Robot
from .trees import check_tree, children_of, default_tip, path_between, split_chain, unknown_link_error

JOINT_KINDS = ("revolute", "continuous", "prismatic", "fixed")


@dataclass(frozen=True)
class ChainJoint:
    """One joint of a serial chain.

    Attributes:
        name: joint name.
        kind: "revolute", "continuous", "prismatic" or "fixed".
        origin: (4, 4) parent link frame -> joint frame at q = 0 [m].
        axis: (3,) unit axis of motion in the joint frame (ignored for fixed joints).
        lower, upper: limits [rad or m] (revolute, prismatic); continuous joints get [-pi, pi].
        mimic: None, or (leader joint name, multiplier, offset [rad or m]): this joint moves by
            multiplier * q_leader + offset and is no independent joint (URDF ``<mimic>``).
        where: where the joint is defined, for error messages (e.g. "arm.urdf: line 12").
    """

    name: str
    kind: str
    origin: np.ndarray
    axis: tuple | np.ndarray = (0.0, 0.0, 1.0)
    lower: float = -np.pi
    upper: float = np.pi
    mimic: tuple | None = None
    where: str = ""


def _h(rotation: np.ndarray | None = None, translation=None) -> np.ndarray:
    out = np.eye(4)
    if rotation is not None:
        out[:3, :3] = rotation
    if translation is not None:
        out[:3, 3] = translation
    return out


def origin_transform(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """URDF <origin xyz rpy>: (4, 4) = Trans(xyz) @ RotZ(y) RotY(p) RotX(r)."""
    return _h(rpy_to_matrix(rpy), xyz)


def from_chain(
    joints: Sequence[ChainJoint],
    *,
    name: str = "robot",
    base: np.ndarray | None = None,
    tool: np.ndarray | None = None,
    named_poses: Mapping[str, Sequence[float]] | None = None,
    source: str = "",
) -> Robot:
    """Build a Robot from a chain of joints (moving and fixed), ordered from the base outwards.

    The Robot's joints are the moving ones, in order; fixed joints are folded into the transforms.
    """
    pre, types, lower, upper, continuous, names = [], [], [], [], [], []
    running = np.eye(4)  # fixed transform since the last moving joint's (z-aligned) frame
    for joint in joints:
        if joint.kind not in JOINT_KINDS:
            raise RobotModelError(f"robot {name!r}: joint {joint.name!r} has type {joint.kind!r}; supported: {', '.join(JOINT_KINDS)}")
        origin = np.asarray(joint.origin, dtype=float)
        if joint.kind == "fixed":
            running = running @ origin
            continue
        axis = np.asarray(joint.axis, dtype=float)
        norm = float(np.linalg.norm(axis))
        if axis.shape != (3,) or not np.isfinite(norm) or norm < 1e-12:
            raise RobotModelError(f"robot {name!r}: joint {joint.name!r} axis {axis.tolist()} is not a non-zero 3-vector")
        align = _h(rotation_z_onto(axis / norm))
        pre.append(running @ origin @ align)
        running = align.T.copy()  # inverse of a pure rotation
        types.append(PRISMATIC if joint.kind == "prismatic" else REVOLUTE)
        is_cont = joint.kind == "continuous"
        continuous.append(is_cont)
        lower.append(-np.pi if is_cont else float(joint.lower))
        upper.append(np.pi if is_cont else float(joint.upper))
        names.append(joint.name)
    if not pre:
        raise RobotModelError(f"robot {name!r}: the chain has no moving joint (revolute, continuous or prismatic)")
    coupling = None
    moving = [j for j in joints if j.kind != "fixed"]
    if any(j.mimic is not None for j in moving):
        coupling, lower, upper, continuous, names = couple_mimic_joints(name, moving, types, lower, upper, continuous)
    return Robot(
        name=name,
        joint_types=np.array(types, dtype=np.int8),
        pre=np.array(pre),
        post=running,
        base=np.eye(4) if base is None else np.asarray(base, dtype=float),
        tool=np.eye(4) if tool is None else np.asarray(tool, dtype=float),
        lower=np.array(lower),
        upper=np.array(upper),
        continuous=np.array(continuous, dtype=bool),
        convention="chain",
        joint_names=tuple(names),
        named_poses=dict(named_poses or {}),
        source=source,
        coupling=coupling,
    )


def couple_mimic_joints(name: str, moving: Sequence[ChainJoint], types, lower, upper, continuous):
    """The JointCoupling of a chain's moving joints where some mimic others, and the independent
    joints' (lower, upper, continuous, names), each follower's limits intersected into its leader's
    range. A leader that mimics another joint is followed to its own leader."""
    index = {j.name: i for i, j in enumerate(moving)}
    m = len(moving)
    leader = list(range(m))
    mult = np.ones(m)
    off = np.zeros(m)
    for i, joint in enumerate(moving):
        if joint.mimic is None:
            continue
        lead, k, c = joint.mimic
        if lead not in index:
            raise RobotModelError(f"{joint.where or 'robot ' + repr(name)}: joint {joint.name!r} mimics joint {lead!r}, "
                                  f"which is not a moving joint of the chain; the leader of a mimic joint must be in the chain")
        seen = {i}
        j = index[lead]
        k, c = float(k), float(c)
        while moving[j].mimic is not None:  # a leader that itself mimics another: compose the two
            if j in seen:
                raise RobotModelError(f"{joint.where or 'robot ' + repr(name)}: mimic joints form a loop through {joint.name!r}")
            seen.add(j)
            lead2, k2, c2 = moving[j].mimic
            if lead2 not in index:
                raise RobotModelError(f"{moving[j].where or 'robot ' + repr(name)}: joint {moving[j].name!r} mimics joint "
                                      f"{lead2!r}, which is not a moving joint of the chain; the leader of a mimic joint must be in the chain")
            k, c = k * float(k2), k * float(c2) + c
            j = index[lead2]
        leader[i], mult[i], off[i] = j, k, c
    independent = [i for i in range(m) if moving[i].mimic is None]
    slot = {chain_i: dof_i for dof_i, chain_i in enumerate(independent)}
    lo = [float(lower[i]) for i in independent]
    hi = [float(upper[i]) for i in independent]
    cont = [bool(continuous[i]) for i in independent]
    for i in range(m):
        if moving[i].mimic is None:
            continue
        d, k, c = slot[leader[i]], mult[i], off[i]
        where = moving[i].where or f"robot {name!r}"
        # A continuous leader wraps by 2 pi; its follower then moves by 2 pi k, a no-op only for a
        # continuous or revolute follower with an integer k: any other follower stops the wrapping.
        whole_turn = types[i] == REVOLUTE and float(k).is_integer()
        if cont[d] and not whole_turn:
            cont[d] = False
        if continuous[i]:
            continue
        if k == 0.0:
            if not lower[i] <= c <= upper[i]:
                raise RobotModelError(f"{where}: joint {moving[i].name!r} mimics with multiplier 0 at offset {c:g}, "
                                      f"outside its limits [{lower[i]:g}, {upper[i]:g}]")
            continue
        a, b = sorted(((lower[i] - c) / k, (upper[i] - c) / k))
        new_lo, new_hi = max(lo[d], a), min(hi[d], b)
        if not new_lo < new_hi:
            raise RobotModelError(f"{where}: the limits of joint {moving[i].name!r} [{lower[i]:g}, {upper[i]:g}] leave no "
                                  f"range to its leader {moving[independent[d]].name!r} [{lo[d]:g}, {hi[d]:g}]")
        if cont[d]:
            cont[d] = False
        lo[d], hi[d] = new_lo, new_hi
    coupling = JointCoupling(source=[slot[leader[i]] for i in range(m)], multiplier=mult, offset=off,
                             independent=independent, names=tuple(j.name for j in moving))
    return coupling, lo, hi, cont, [moving[i].name for i in independent]


# --------------------------------------------------------------------------- URDF files

URDF_JOINT_TYPES = JOINT_KINDS + ("floating", "planar")
_LIMIT_BOUND = {"prismatic": (MAX_LENGTH, "m"), "revolute": (MAX_ANGLE, "rad"), "continuous": (MAX_ANGLE, "rad"),
                "fixed": (MAX_ANGLE, "rad")}  # limits and mimic offsets, by joint type


def _where(label: str, element) -> str:
    line = getattr(element, "sourceline", None)
    return f"{label}: line {line}" if line else f"{label}"


def _floats(label: str, element, attr: str, count: int, default: str | None, what: str,
            bound: tuple[float, str] | None = None) -> np.ndarray:
    text = element.get(attr, default)
    if text is None:
        raise RobotModelError(f"{_where(label, element)}: {what} <{element.tag}> needs attribute {attr!r}")
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError:
        raise RobotModelError(f"{_where(label, element)}: {what} <{element.tag} {attr}={text!r}>: not {count} numbers") from None
    if values.shape != (count,) or not np.all(np.isfinite(values)):
        raise RobotModelError(f"{_where(label, element)}: {what} <{element.tag} {attr}={text!r}>: need {count} finite numbers")
    if bound is not None and np.any(np.abs(values) > bound[0]):  # the one bound of robot/model.py
        raise RobotModelError(f"{_where(label, element)}: {what} <{element.tag} {attr}={text!r}>: beyond "
                              f"{bound[0]:g} {bound[1]}; refusing it")
    return values


@dataclass(frozen=True)
class _UrdfTree:
    """The link tree of a URDF: link names, {child link: parent link}, {child link: joint element}."""

    name: str
    links: list
    parent: dict
    joint_into: dict


def _unique_name(label: str, element, seen: dict) -> str:
    """The name of a <link> or <joint> element, refused when missing or already in `seen` (name ->
    line of its first definition, which this adds to)."""
    name = element.get("name")
    if not name:
        raise RobotModelError(f"{_where(label, element)}: <{element.tag}> without a name")
    if name in seen:
        raise RobotModelError(f"{_where(label, element)}: {element.tag} {name!r} is defined twice (first on line "
                              f"{seen[name]}); {element.tag} names must be unique")
    seen[name] = element.sourceline
    return name


def _parse_tree(label: str, root) -> _UrdfTree:
    """Links and joints of the <robot> element `root`: names unique, every joint with a parent and child
    link of the file, one tree. The joints' own data (type, origin, axis, limits) are not checked here:
    only the chain's joints are (`_chain_joint`), so that joints elsewhere never refuse a file."""
    if root.tag != "robot":
        raise RobotModelError(f"{_where(label, root)}: the root element is <{root.tag}>, a URDF needs <robot>")
    links, link_line = [], {}
    for link in root.findall("link"):
        links.append(_unique_name(label, link, link_line))
    if not links:
        raise RobotModelError(f"{label}: the URDF has no <link>")
    parent, joint_into, joint_line = {}, {}, {}
    for joint in root.findall("joint"):
        jname = _unique_name(label, joint, joint_line)
        ends = []
        for tag in ("parent", "child"):
            el = joint.find(tag)
            if el is None or not el.get("link"):
                raise RobotModelError(f"{_where(label, joint)}: joint {jname!r} needs <{tag} link=...>")
            if el.get("link") not in link_line:
                raise RobotModelError(f"{_where(label, el)}: joint {jname!r} {tag} link {el.get('link')!r} is not a <link> of the file")
            ends.append(el.get("link"))
        if ends[1] in joint_into:
            raise RobotModelError(f"{_where(label, joint)}: link {ends[1]!r} is the child of two joints "
                                  f"({joint_into[ends[1]].get('name')!r}, {jname!r}); a URDF is a tree")
        if ends[0] == ends[1]:
            raise RobotModelError(f"{_where(label, joint)}: joint {jname!r} connects link {ends[0]!r} to itself")
        parent[ends[1]] = ends[0]
        joint_into[ends[1]] = joint
    return _UrdfTree(root.get("name") or "robot", links, parent, joint_into)


def _is_moving(joint) -> bool:
    return joint.get("type") not in ("fixed", None)


def _chain_joint(label: str, joint, by_name: Mapping[str, object] | None) -> ChainJoint:
    """A joint of the chosen chain, checked: its type, origin, axis and limits (from yourdfpy's
    parse where given, else from the XML)."""
    jname = joint.get("name")
    kind = joint.get("type")
    if kind in ("floating", "planar"):
        child = joint.find("child").get("link")
        raise RobotModelError(f"{_where(label, joint)}: the chain passes through the {kind} joint {jname!r}; "
                              f"a chain may only hold revolute, continuous, prismatic and fixed joints: choose a base "
                              f"link at or below {child!r}")
    if kind not in JOINT_KINDS:
        raise RobotModelError(f"{_where(label, joint)}: joint {jname!r} has type {kind!r}; supported: {', '.join(URDF_JOINT_TYPES)}")
    what = f"joint {jname!r}:"
    mimic_el = joint.find("mimic")
    mimic = None
    if mimic_el is not None and kind != "fixed":
        if not mimic_el.get("joint"):
            raise RobotModelError(f"{_where(label, mimic_el)}: joint {jname!r} <mimic> needs attribute 'joint' (the leader)")
        mimic = (mimic_el.get("joint"), float(_floats(label, mimic_el, "multiplier", 1, "1", what, (MAX_MULTIPLIER, ""))[0]),
                 float(_floats(label, mimic_el, "offset", 1, "0", what, _LIMIT_BOUND[kind])[0]))
        if mimic[0] == jname:
            raise RobotModelError(f"{_where(label, mimic_el)}: joint {jname!r} mimics itself")
    origin_el = joint.find("origin")
    if origin_el is None:
        origin = np.eye(4)
    else:
        origin = origin_transform(_floats(label, origin_el, "xyz", 3, "0 0 0", what, (MAX_LENGTH, "m")),
                                  _floats(label, origin_el, "rpy", 3, "0 0 0", what, (MAX_ANGLE, "rad")))
    axis_el = joint.find("axis")
    axis = np.array([1.0, 0.0, 0.0]) if axis_el is None else _floats(label, axis_el, "xyz", 3, None, what)
    if kind != "fixed" and np.linalg.norm(axis) < 1e-12:
        raise RobotModelError(f"{_where(label, axis_el)}: joint {jname!r} <axis xyz> is the zero vector")
    lower, upper = -np.pi, np.pi
    if kind in ("revolute", "prismatic"):
        limit = joint.find("limit")
        if limit is None:
            raise RobotModelError(f"{_where(label, joint)}: {kind} joint {jname!r} needs <limit lower=... upper=...>")
        lower = float(_floats(label, limit, "lower", 1, "0", what, _LIMIT_BOUND[kind])[0])
        upper = float(_floats(label, limit, "upper", 1, "0", what, _LIMIT_BOUND[kind])[0])
        if not lower < upper:
            raise RobotModelError(f"{_where(label, limit)}: joint {jname!r} limits lower {lower:g} >= upper {upper:g}; lower must be < upper")
    if by_name is not None and jname in by_name:
        # yourdfpy read the same element; its origin and axis are the ones used (they agree with the above).
        parsed = by_name[jname]
        origin = origin if parsed.origin is None else np.asarray(parsed.origin, dtype=float)
        axis = axis if parsed.axis is None else np.asarray(parsed.axis, dtype=float)
    return ChainJoint(jname, kind, origin, axis, lower, upper, mimic, _where(label, joint))


def _yourdfpy_joints(label: str, source) -> dict:
    """{joint name: yourdfpy Joint} of the URDF `source` (a path or a file object), meshes not loaded;
    None when yourdfpy is not installed (it is optional: beekin's own lxml reading of the chain is
    complete, yourdfpy only cross-reads the same elements where it is there)."""
    import logging

    try:
        import yourdfpy
    except ImportError:
        return None

    logging.getLogger("yourdfpy").setLevel(logging.ERROR)
    try:
        model = yourdfpy.URDF.load(source, build_scene_graph=False, load_meshes=False,
                                   build_collision_scene_graph=False, load_collision_meshes=False)
    except Exception as exc:  # yourdfpy raises assorted types on malformed files
        raise RobotModelError(f"{label}: yourdfpy cannot read the URDF ({type(exc).__name__}: {exc})") from None
    return {joint.name: joint for joint in model.robot.joints}


def load_urdf(path, base_link: str | None = None, tip_link: str | None = None, *, name: str | None = None,
              xacro_args: Mapping[str, object] | None = None, chain: str | None = None,
              package_dirs=None) -> Robot:
    """A Robot from the chain of a URDF file (or a xacro file expanding to one) between two links.

    Args:
        path: the .urdf file, or a .xacro file (expanded with the ``xacro`` package, the ``[xacro]``
            extra; no ROS needed).
        base_link: the link the chain starts from (default: the tree's root).
        tip_link: the link it ends at, the robot's flange (default: follow the one branch with moving
            joints below base_link to its single leaf; an error names the candidates where the arm
            branches, e.g. into gripper fingers).
        name: the Robot's name (default: the URDF's robot name).
        xacro_args: xacro argument values, {name: value} for ``$(arg name)`` (xacro files only).
        chain: instead of base_link and tip_link, ``"TIP"`` or ``"BASE:TIP"`` (the text after the file
            name in ``arm.urdf:BASE:TIP``).
        package_dirs: folders to look for ``package://PKG/...`` meshes in (``DIR/PKG``), after the
            file's own folder tree and ROS_PACKAGE_PATH / AMENT_PREFIX_PATH (robot/uris.py); or
            {PKG: folder}. Meshes are read only for the collision geometry.

    Only the chain's joints matter: they may be revolute, continuous, prismatic or fixed, with any
    axis; a floating or planar joint inside the chain is refused. A ``<mimic>`` joint of the chain
    follows its leader (``q = multiplier * q_leader + offset``), which must be in the chain too, and is
    no joint of the Robot's q; its limits narrow the leader's. Joints outside the
    chain (grippers, other arms, a mobile base above base_link) are ignored whatever their type. Meshes
    are never read. The returned Robot's joints are the chain's moving joints, in order; continuous
    joints get limits [-pi, pi] and wrap.
    """
    from .uris import package_dirs_option

    package_dirs = package_dirs_option(package_dirs)
    path = Path(path)
    if not path.is_file():
        raise RobotModelError(f"{path}: no such URDF file")
    # relative meshes are found from the file's folder, taken absolute now: the collision geometry is
    # built later, perhaps after the working directory changed
    folder = Path(os.path.abspath(path)).parent
    if path.suffix.lower() == ".xacro":
        from .xacro_file import INCLUDED_FILES, expand_xacro_with_includes

        text, includes = expand_xacro_with_includes(path, xacro_args, package_dirs)
        robot = load_urdf_string(text, base_link, tip_link, name=name, label=f"{path} (expanded by xacro)",
                                 source_name=path.name, chain=chain, package_dirs=package_dirs,
                                 directory=folder)
        INCLUDED_FILES[robot] = includes
        return robot
    if xacro_args:
        raise RobotModelError(f"{path}: xacro_args apply to .xacro files only")
    from lxml import etree

    try:
        root = etree.parse(str(path)).getroot()
    except OSError as exc:
        raise RobotModelError(f"{path}: cannot read the URDF file ({exc})") from None
    except etree.XMLSyntaxError as exc:
        raise RobotModelError(f"{path}: not valid XML: {exc}") from None
    return _robot_from_tree(str(path), root, lambda: _yourdfpy_joints(str(path), str(path)),
                            base_link, tip_link, chain, name, path.name, stem=path.stem, directory=folder,
                            package_dirs=package_dirs)


def load_urdf_string(text: str, base_link: str | None = None, tip_link: str | None = None, *,
                     name: str | None = None, label: str = "<URDF text>", source_name: str = "URDF text",
                     chain: str | None = None, package_dirs=None, directory=None) -> Robot:
    """As `load_urdf`, from the URDF's XML `text`; `label` starts every error message; relative mesh
    paths and ``package://`` URIs are looked for from `directory` (default: none, only `package_dirs`
    and the environment's package paths)."""
    from .uris import package_dirs_option

    import io

    from lxml import etree

    data = text.encode() if isinstance(text, str) else bytes(text)
    try:
        root = etree.fromstring(data, etree.XMLParser(remove_blank_text=False))
    except etree.XMLSyntaxError as exc:
        raise RobotModelError(f"{label}: not valid XML: {exc}") from None
    return _robot_from_tree(label, root, lambda: _yourdfpy_joints(label, io.BytesIO(data)),
                            base_link, tip_link, chain, name, source_name,
                            directory=None if directory is None else Path(directory),
                            package_dirs=package_dirs_option(package_dirs))


def _robot_from_tree(label: str, root, parsed_joints, base_link, tip_link, chain_spec, name, source_name,
                     stem=None, directory=None, package_dirs=()) -> Robot:
    tree = _parse_tree(label, root)
    tree_root = check_tree(label, tree.links, tree.parent)
    children = children_of(tree.links, tree.parent)
    if chain_spec is not None:
        if base_link is not None or tip_link is not None:
            raise RobotModelError(f"{label}: give the chain either as {chain_spec!r} or as base and tip links, not both")
        base_link, tip_link = split_chain(label, chain_spec, children.__contains__, children.__contains__)
    if base_link is None:
        base_link = tree_root
    elif base_link not in children:
        raise RobotModelError(unknown_link_error(label, "base", base_link, tree.links, children))
    if tip_link is None:
        tip_link = default_tip(label, base_link, children, lambda link: _is_moving(tree.joint_into[link]))
    elif tip_link not in children:
        raise RobotModelError(unknown_link_error(label, "tip", tip_link, tree.links, children))
    path_links = path_between(label, base_link, tip_link, tree.parent)
    elements = [tree.joint_into[link] for link in path_links]
    for joint in elements:  # check the chain's joints from the XML first: errors with line numbers
        _chain_joint(label, joint, None)
    by_name = parsed_joints()
    chain = [_chain_joint(label, joint, by_name) for joint in elements]
    if not any(j.kind != "fixed" for j in chain):
        raise RobotModelError(f"{label}: the chain {base_link!r} -> {tip_link!r} has no moving joint")
    robot_name = name or (root.get("name") or stem or "robot")
    robot = from_chain(chain, name=robot_name, source=f"URDF {source_name}, chain {base_link} -> {tip_link}")
    # For the collision geometry (robot/collision.py): the parsed file and the chain's links.
    CHAIN_SOURCES[robot] = UrdfChainSource(label, root, base_link, tuple(path_links), tuple(chain), tree,
                                           directory, tuple(package_dirs))
    return robot


@dataclass(frozen=True)
class UrdfChainSource:
    """Where a Robot came from in its URDF: label (the file, for errors), root (the lxml root),
    base_link, the child links of the chain's joints (path_links), the ChainJoints, the link tree, the
    folder relative mesh paths start from (None: none) and the package_dirs given."""

    label: str
    root: object
    base_link: str
    path_links: tuple
    joints: tuple
    tree: object
    directory: object = None
    package_dirs: tuple = ()


CHAIN_SOURCES: "weakref.WeakKeyDictionary[Robot, UrdfChainSource]" = weakref.WeakKeyDictionary()
