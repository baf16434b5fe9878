"""Collision geometry of a robot: spheres and capsules fixed to its links.

Every shape is stored as a capsule (a segment a-b and a radius; a sphere has a == b) in the frame of
the link it moves with. Links are numbered as the packed chain's frames: -1 the robot's base (shapes
stored in the world frame), k (0 <= k < n) the frame after joint k's motion (see model.py). Shapes
come from

- a URDF's ``<collision>`` elements (``collision_from_urdf``; spheres, cylinders taken as capsules,
  boxes as the capsule around them, meshes as the capsule around their minimum bounding cylinder,
  computed with ``trimesh``), on the chain's links and on links fixed to them (a hand, a camera);
- an MJCF model's colliding geoms (``collision_from_mjcf``);
- a D-H table file's ``[[collision]]`` list (``collision_from_dh_file``);
- a table per link (``RobotGeometry.from_links``, ``RobotGeometry.skeleton``), for any robot.

A capsule around a cylinder or a box is conservative: it contains the shape, so a pose found clear
of obstacles is clear of the true shape too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..exceptions import RobotModelError
from ..orientation import rpy_to_matrix
from .model import Robot


@dataclass(frozen=True, eq=False)
class RobotGeometry:
    """The collision shapes of one robot.

    Attributes:
        link: (m,) int64 link index of each capsule (-1 base, k after joint k), sorted.
        local: (m, 7) end points a, b [m] and radius [m] of each capsule in its link's frame (the
            world frame for link -1).
        names: (m,) the name of the link each capsule belongs to.
        link_names: names of links -1 .. n-1 (n + 1 entries; a link fixed to another shares its index).
        disabled: frozenset of frozenset({name, name}): link pairs never checked against each
            other (from an SRDF's ``<disable_collisions>``, or given).
    """

    link: np.ndarray
    local: np.ndarray
    names: tuple
    link_names: tuple
    disabled: frozenset = frozenset()

    @classmethod
    def from_links(cls, robot: Robot, shapes: Mapping, *, disabled: Sequence = ()) -> "RobotGeometry":
        """Geometry from a table: {link: [shape, ...]}, link an index (-1 the base, k the frame after
        joint k, 0-based) or a name "base", "link1" .. "link<n>" (link<k+1> is the frame after joint
        k); shape ("sphere", centre (3,), radius) or ("capsule", a (3,), b (3,), radius), [m], in the
        link's frame (the robot's base frame for -1)."""
        n = robot.dof
        link_names = ["base"] + [f"link{k + 1}" for k in range(n)]
        rows = []
        for key, items in shapes.items():
            if isinstance(key, str):
                if key not in link_names:
                    raise RobotModelError(f"collision shapes: unknown link {key!r}; links: {', '.join(link_names)}")
                k = link_names.index(key) - 1
            else:
                k = int(key)
                if not -1 <= k < n:
                    raise RobotModelError(f"collision shapes: link index {key} outside -1 .. {n - 1}")
            for item in items:
                rows.append((k, link_names[k + 1], *_shape_row(item, f"collision shape on {link_names[k + 1]}")))
        return cls._build(robot, rows, link_names, disabled)

    @classmethod
    def skeleton(cls, robot: Robot, radius, *, base_radius: float | None = None) -> "RobotGeometry":
        """Capsules along the links: link k (0-based, the frame after joint k) joins joint k's origin
        to joint k + 1's (the tool frame's origin for the last link); radius [m] a number or (n,) per
        link; base_radius [m]: also a capsule from the base origin to joint 0's (default none).
        A quick model for arms built from D-H tables; zero-length links become spheres."""
        n = robot.dof
        radii = np.broadcast_to(np.asarray(radius, dtype=float), (n,))
        table: dict = {}
        if base_radius is not None:
            table[-1] = [("capsule", np.zeros(3), np.asarray(robot.pre[0])[:3, 3], float(base_radius))]
        end = np.asarray(robot.post) @ np.asarray(robot.tool)
        for k in range(n):
            nxt = np.asarray(robot.pre[k + 1])[:3, 3] if k + 1 < n else end[:3, 3]
            table[k] = [("capsule", np.zeros(3), nxt, float(radii[k]))]
        return cls.from_links(robot, table)

    @classmethod
    def _build(cls, robot: Robot, rows, link_names, disabled) -> "RobotGeometry":
        rows = sorted(rows, key=lambda r: r[0])
        link = np.array([r[0] for r in rows], dtype=np.int64)
        local = np.array([np.concatenate([r[2], r[3], [r[4]]]) for r in rows], dtype=np.float64).reshape(-1, 7)
        base = np.asarray(robot.base, dtype=float)
        for i in np.flatnonzero(link == -1):  # base shapes are kept in the world frame
            local[i, 0:3] = base[:3, :3] @ local[i, 0:3] + base[:3, 3]
            local[i, 3:6] = base[:3, :3] @ local[i, 3:6] + base[:3, 3]
        pairs = frozenset(frozenset(p) for p in disabled)
        return cls(link, np.ascontiguousarray(local), tuple(r[1] for r in rows), tuple(link_names), pairs)

    def with_disabled(self, pairs: Sequence) -> "RobotGeometry":
        """A copy with more link pairs excluded from self-collision checks."""
        return RobotGeometry(self.link, self.local, self.names, self.link_names,
                             self.disabled | frozenset(frozenset(p) for p in pairs))


def _shape_row(item, what: str):
    kind = item[0] if len(item) else None
    try:
        if kind == "sphere":
            c = np.asarray(item[1], dtype=float).reshape(3)
            a, b, r = c, c, float(item[2])
        elif kind == "capsule":
            a = np.asarray(item[1], dtype=float).reshape(3)
            b = np.asarray(item[2], dtype=float).reshape(3)
            r = float(item[3])
        else:
            raise RobotModelError(f"{what}: unknown shape {kind!r}; use 'sphere' or 'capsule'")
    except (TypeError, ValueError, IndexError):
        raise RobotModelError(f"{what}: {item!r} is not (\"sphere\", centre, radius) or "
                              f"(\"capsule\", a, b, radius)") from None
    if not (np.isfinite(a).all() and np.isfinite(b).all() and math.isfinite(r)) or r < 0:
        raise RobotModelError(f"{what}: radius must be a finite number >= 0 and points finite; got {item!r}")
    return a, b, r


def _where(label, element) -> str:
    return f"{label}, line {element.sourceline}"


def _origin(label, el) -> np.ndarray:
    out = np.eye(4)
    origin = el.find("origin")
    if origin is None:
        return out
    try:
        xyz = [float(v) for v in (origin.get("xyz") or "0 0 0").split()]
        rpy = [float(v) for v in (origin.get("rpy") or "0 0 0").split()]
        assert len(xyz) == 3 and len(rpy) == 3
    except (ValueError, AssertionError):
        raise RobotModelError(f"{_where(label, origin)}: <origin> of a <collision> needs xyz and rpy of 3 numbers") from None
    out[:3, :3] = rpy_to_matrix(rpy)
    out[:3, 3] = xyz
    return out


def _numbers(label, el, attr, count):
    text = el.get(attr)
    try:
        vals = [float(v) for v in text.split()]
        if len(vals) != count or not all(math.isfinite(v) for v in vals):
            raise ValueError
    except (AttributeError, ValueError):
        raise RobotModelError(f"{_where(label, el)}: <{el.tag}> needs {attr}= with {count} finite number(s); "
                              f"got {text!r}") from None
    return vals


def _mesh_capsule(label, el, base_dir, package_dirs=()):
    """(a, b, r) in the mesh's frame: the capsule around its minimum bounding cylinder (trimesh)."""
    from .uris import resolve_uri

    path = resolve_uri(el.get("filename") or "", base_dir, package_dirs, what="mesh", where=_where(label, el))
    scale = np.array(_numbers(label, el, "scale", 3) if el.get("scale") else [1.0, 1.0, 1.0])
    return mesh_file_capsule(path, scale, _where(label, el))


def mesh_file_capsule(path, scale, where: str):
    """(a, b, r) in the mesh's frame of the mesh file `path` scaled by `scale` (3,): the capsule around its
    minimum bounding cylinder (trimesh); `where` starts the error messages."""
    try:
        import trimesh
    except ImportError:
        raise RobotModelError(f"{where}: a <mesh> collision shape needs trimesh "
                              f"(pip install 'beekin[collision]')") from None
    try:
        mesh = trimesh.load(str(path), force="mesh")
        vertices = np.asarray(mesh.vertices, dtype=float) * np.asarray(scale, dtype=float)
        if len(vertices) < 4:
            raise ValueError("fewer than 4 vertices")
        cloud = trimesh.points.PointCloud(vertices)
        cyl = cloud.convex_hull.bounding_cylinder
    except Exception as exc:
        raise RobotModelError(f"{where}: cannot read mesh {str(path)!r} ({type(exc).__name__}: {exc})") from None
    t = np.asarray(cyl.primitive.transform, dtype=float)
    h = 0.5 * float(cyl.primitive.height)
    axis = t[:3, 2]
    return t[:3, 3] - h * axis, t[:3, 3] + h * axis, float(cyl.primitive.radius)


def _collision_shapes(label, link_el, base_dir, package_dirs=()):
    """[(a, b, r)] in the link's frame for every <collision> of a URDF <link>."""
    out = []
    for coll in link_el.findall("collision"):
        origin = _origin(label, coll)
        geom = coll.find("geometry")
        shape = None if geom is None else next((c for c in geom if isinstance(c.tag, str)), None)
        if shape is None:
            raise RobotModelError(f"{_where(label, coll)}: <collision> without a <geometry> shape")
        if shape.tag == "sphere":
            (r,) = _numbers(label, shape, "radius", 1)
            a = b = np.zeros(3)
        elif shape.tag in ("cylinder", "capsule"):
            r, length = _numbers(label, shape, "radius", 1)[0], _numbers(label, shape, "length", 1)[0]
            a, b = np.array([0.0, 0.0, -0.5 * length]), np.array([0.0, 0.0, 0.5 * length])
        elif shape.tag == "box":
            size = np.array(_numbers(label, shape, "size", 3))
            if (size <= 0).any():
                raise RobotModelError(f"{_where(label, shape)}: <box size> must be > 0; got {size.tolist()}")
            a, b, r = _box_capsule(size)
        elif shape.tag == "mesh":
            a, b, r = _mesh_capsule(label, shape, base_dir, package_dirs)
        else:
            raise RobotModelError(f"{_where(label, shape)}: unknown collision shape <{shape.tag}>; "
                                  f"supported: sphere, cylinder, capsule, box, mesh")
        if r < 0:
            raise RobotModelError(f"{_where(label, shape)}: negative radius {r:g}")
        rot, tr = origin[:3, :3], origin[:3, 3]
        out.append((rot @ a + tr, rot @ b + tr, float(r)))
    return out


def collision_from_urdf(robot: Robot, *, srdf=None) -> RobotGeometry:
    """The collision geometry of a robot loaded from a URDF (beekin.load_robot / load_urdf) or an SDF
    model, with the link pairs of an SRDF file's ``<disable_collisions>`` excluded when `srdf` (a path)
    is given."""
    from . import sdf
    from .urdf import CHAIN_SOURCES

    if robot in sdf.CHAIN_SOURCES:
        return collision_from_sdf(robot, srdf=srdf)
    source = CHAIN_SOURCES.get(robot)
    if source is None:
        raise RobotModelError(f"robot {robot.name!r} has no collision shapes: give them in its file "
                              f"([[collision]] in a D-H file, <collision> in a URDF) or with RobotGeometry.from_links")
    label, root = source.label, source.root
    url = root.getroottree().docinfo.URL
    base_dir = source.directory if source.directory is not None else (Path(url).parent if url else None)
    links = {el.get("name"): el for el in root.findall("link")}
    children: dict[str, list] = {}
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            children.setdefault(parent.get("link"), []).append(joint)
    on_chain = {source.base_link, *source.path_links}

    rows = []
    link_names = [source.base_link]
    base_inv = np.eye(4)

    def add(link_name, k, offset, seen):
        for a, b, r in _collision_shapes(label, links[link_name], base_dir, source.package_dirs):
            rows.append((k, link_name, offset[:3, :3] @ a + offset[:3, 3], offset[:3, :3] @ b + offset[:3, 3], r))
        for joint in children.get(link_name, []):  # links fixed to this one, off the chain
            child = joint.find("child").get("link")
            if joint.get("type") == "fixed" and child not in on_chain and child not in seen:
                seen.add(child)
                add(child, k, offset @ _origin(label, joint), seen)

    from ..orientation import rotation_z_onto

    k = -1
    running = base_inv
    add(source.base_link, -1, running, set())
    for joint, link_name in zip(source.joints, source.path_links):
        origin = np.asarray(joint.origin, dtype=float)
        if joint.kind == "fixed":
            running = running @ origin
        else:
            axis = np.asarray(joint.axis, dtype=float)
            align = np.eye(4)
            align[:3, :3] = rotation_z_onto(axis / np.linalg.norm(axis))
            k += 1
            running = align.T.copy()
            link_names.append(link_name)
        add(link_name, k, running, set())
    if len(link_names) != robot.dof + 1:
        raise RobotModelError(f"{label}: the chain's links do not match robot {robot.name!r}")
    disabled = read_srdf(srdf) if srdf is not None else ()
    return RobotGeometry._build(robot, rows, link_names, disabled)


def _box_capsule(size) -> tuple:
    """(a, b, r): the capsule around a box of edge lengths `size` (3,) centred at the origin."""
    axis = int(np.argmax(size))
    others = [i for i in range(3) if i != axis]
    a, b = np.zeros(3), np.zeros(3)
    a[axis], b[axis] = -0.5 * size[axis], 0.5 * size[axis]
    return a, b, 0.5 * float(np.hypot(size[others[0]], size[others[1]]))


def _sdf_capsule(shape, where: str, directory, package_dirs) -> tuple:
    """(a, b, r) in the shape's frame of one robot/sdf.py collision shape (SDF cylinders and capsules
    lie along z, their length the cylinder's: a capsule's caps beyond it)."""
    kind = shape[0]
    if kind == "sphere":
        a = b = np.zeros(3)
        r = float(shape[1])
    elif kind in ("cylinder", "capsule"):
        r, length = float(shape[1]), float(shape[2])
        a, b = np.array([0.0, 0.0, -0.5 * length]), np.array([0.0, 0.0, 0.5 * length])
    elif kind == "box":
        size = np.asarray(shape[1], dtype=float)
        if (size <= 0).any():
            raise RobotModelError(f"{where}: <box><size> must be > 0; got {size.tolist()}")
        a, b, r = _box_capsule(size)
    elif kind == "ellipsoid":
        radii = np.asarray(shape[1], dtype=float)
        axis = int(np.argmax(radii))
        a, b = np.zeros(3), np.zeros(3)
        r = float(np.max(np.delete(radii, axis)))
        a[axis], b[axis] = -(radii[axis] - r), radii[axis] - r  # the capsule around the ellipsoid
    else:  # mesh
        from .uris import resolve_uri

        path = resolve_uri(shape[1], directory, package_dirs, what="mesh", where=where)
        a, b, r = mesh_file_capsule(path, shape[2], where)
    if r < 0:
        raise RobotModelError(f"{where}: negative radius {r:g}")
    return a, b, r



def _advanced(joint, running: np.ndarray) -> tuple[np.ndarray, bool]:
    """The running frame (4, 4) after `joint` of a chain walk: a fixed joint's origin multiplied in
    (moved False), or for a moving joint the frame restarted on its axis, z along it (moved True)."""
    from ..orientation import rotation_z_onto

    if joint.kind == "fixed":
        return running @ np.asarray(joint.origin, dtype=float), False
    align = np.eye(4)
    axis = np.asarray(joint.axis, dtype=float)
    align[:3, :3] = rotation_z_onto(axis / np.linalg.norm(axis))
    return align.T.copy(), True

def collision_from_sdf(robot: Robot, *, srdf=None) -> RobotGeometry:
    """The collision geometry of a robot loaded from an SDF model (robot/sdf.py): the <collision>
    shapes of the chain's links and of links welded to them by fixed joints off the chain, as for URDF
    (ellipsoids as the capsule around them; planes skipped)."""
    from .sdf import CHAIN_SOURCES, collision_shapes

    source = CHAIN_SOURCES.get(robot)
    if source is None:
        raise RobotModelError(f"robot {robot.name!r} was not loaded from an SDF model")
    rows = []

    def add(link, k, offset, seen):
        for shape, local, where, directory in collision_shapes(source, link):
            if shape is None:
                continue
            a, b, r = _sdf_capsule(shape, where, directory, source.package_dirs)
            t = offset @ local
            rows.append((k, link, t[:3, :3] @ a + t[:3, 3], t[:3, :3] @ b + t[:3, 3], r))
        for child, child_offset in source.fixed_children.get(link, []):
            if child not in seen:
                seen.add(child)
                add(child, k, offset @ child_offset, seen)

    k, running = -1, np.eye(4)
    link_names = [source.base_link]
    if source.base_link in source.links:  # not the world
        add(source.base_link, -1, running, set())
    name_next = False
    for joint, link in source.steps:
        running, moved = _advanced(joint, running)
        if moved:
            k += 1
            name_next = True
        if link is not None:
            if name_next:
                link_names.append(link)
                name_next = False
            add(link, k, running, set())
    if len(link_names) != robot.dof + 1:
        raise RobotModelError(f"{source.label}: the chain's links do not match robot {robot.name!r}")
    disabled = read_srdf(srdf) if srdf is not None else ()
    return RobotGeometry._build(robot, rows, link_names, disabled)


def collision_from_mjcf(robot: Robot) -> RobotGeometry:
    """The collision geometry of a robot loaded from a MuJoCo MJCF model: the geoms that collide
    (contype or conaffinity non-zero) of the chain's bodies and of bodies welded to them (no
    joint). Spheres, capsules and cylinders (as capsules) exactly, boxes as the capsule around them,
    meshes and other shapes as MuJoCo's bounding sphere (geom_rbound); planes are skipped."""
    import mujoco

    from .mjcf import CHAIN_SOURCES, _pose

    source = CHAIN_SOURCES.get(robot)
    if source is None:
        raise RobotModelError(f"robot {robot.name!r} was not loaded from an MJCF model")
    label, model, chain, names, parent = source
    index = {name: i for i, name in enumerate(names)}
    kids: dict = {}
    for child, par in parent.items():
        kids.setdefault(par, []).append(child)
    on_chain = {j.name for j in chain if j.kind == "fixed" and j.name in index}
    g = mujoco.mjtGeom

    def geoms(body):
        b = index[body]
        out = []
        for i in range(int(model.body_geomadr[b]), int(model.body_geomadr[b] + model.body_geomnum[b])):
            if model.geom_contype[i] == 0 and model.geom_conaffinity[i] == 0:
                continue
            kind, size = int(model.geom_type[i]), np.asarray(model.geom_size[i], dtype=float)
            pose = _pose(mujoco, model.geom_pos[i], model.geom_quat[i])
            if kind == g.mjGEOM_PLANE or kind == g.mjGEOM_HFIELD:
                continue
            if kind == g.mjGEOM_SPHERE:
                a, b_, r = np.zeros(3), np.zeros(3), size[0]
            elif kind in (g.mjGEOM_CAPSULE, g.mjGEOM_CYLINDER):
                a, b_, r = np.array([0, 0, -size[1]]), np.array([0, 0, size[1]]), size[0]
            elif kind == g.mjGEOM_BOX:
                axis = int(np.argmax(size))
                others = [k for k in range(3) if k != axis]
                a, b_ = np.zeros(3), np.zeros(3)
                a[axis], b_[axis] = -size[axis], size[axis]
                r = float(np.hypot(size[others[0]], size[others[1]]))
            else:
                a, b_, r = np.zeros(3), np.zeros(3), float(model.geom_rbound[i])
            out.append((pose[:3, :3] @ a + pose[:3, 3], pose[:3, :3] @ b_ + pose[:3, 3], float(r)))
        return out

    rows = []

    def add(body, k, offset):
        for a, b_, r in geoms(body):
            rows.append((k, body, offset[:3, :3] @ a + offset[:3, 3], offset[:3, :3] @ b_ + offset[:3, 3], r))
        for child in kids.get(body, []):
            c = index[child]
            if child not in on_chain and model.body_jntnum[c] == 0:
                add(child, k, offset @ _pose(mujoco, model.body_pos[c], model.body_quat[c]))

    # Walk the chain as from_chain does; a body's frame is the running frame after its own entries.
    k, running = -1, np.eye(4)
    link_names = ["base"]
    current = None
    for joint in chain:
        if joint.kind == "fixed" and joint.name in index and joint.name != current:
            if current is not None:
                add(current, k, running)
            current = joint.name
        running, moved = _advanced(joint, running)
        if moved:
            k += 1
            link_names.append(current)
    if current is not None:
        add(current, k, running)
    return RobotGeometry._build(robot, rows, link_names, ())


def collision_from_dh_file(robot: Robot) -> RobotGeometry:
    """The ``[[collision]]`` shapes of a D-H table file (robot/dh_file.py); errors name
    ``collision[i].key``."""
    from .dh_file import COLLISION_TABLES

    entry = COLLISION_TABLES.get(robot)
    if entry is None:
        raise RobotModelError(f"robot {robot.name!r} has no collision shapes: give them in its file "
                              f"([[collision]] in a D-H file, <collision> in a URDF) or with RobotGeometry.from_links")
    path, items = entry
    table: dict = {}
    keys = {"sphere": ("center", "radius"), "capsule": ("a", "b", "radius")}
    for i, item in enumerate(items):
        where = f"{path}: collision[{i}]"
        if not isinstance(item, dict):
            raise RobotModelError(f"{where} must be a table with link, shape and its keys")
        shape = item.get("shape")
        if shape not in keys:
            raise RobotModelError(f"{where}.shape is {shape!r}; allowed: capsule, sphere")
        extra = set(item) - {"link", "shape", *keys[shape]}
        if extra:
            raise RobotModelError(f"{where}: unknown key(s) {', '.join(sorted(extra))}; a {shape} has link, "
                                  f"{', '.join(keys[shape])}")
        link = item.get("link")
        if isinstance(link, bool) or not isinstance(link, int) or not 0 <= link <= robot.dof:
            raise RobotModelError(f"{where}.link must be an integer in 0 .. {robot.dof}; got {link!r}")
        for key in keys[shape]:
            if key not in item:
                raise RobotModelError(f"{where}: missing key {key!r}")
        try:
            row = (shape, *(item[k] for k in keys[shape]))
            table.setdefault(link - 1, []).append(row)
            _shape_row(row, where)
        except RobotModelError as exc:
            raise RobotModelError(str(exc)) from None
    return RobotGeometry.from_links(robot, table)


def read_srdf(path) -> list:
    """The link pairs [(link1, link2)] of an SRDF file's ``<disable_collisions>`` elements."""
    from lxml import etree

    try:
        root = etree.parse(str(path)).getroot()
    except (OSError, etree.XMLSyntaxError) as exc:
        raise RobotModelError(f"{path}: cannot read the SRDF file ({exc})") from None
    pairs = []
    for el in root.iter("disable_collisions"):
        a, b = el.get("link1"), el.get("link2")
        if not a or not b:
            raise RobotModelError(f"{path}, line {el.sourceline}: <disable_collisions> needs link1= and link2=")
        pairs.append((a, b))
    return pairs
