"""Loading robots: built-in names (the zoo) and robot files (D-H tables, URDF, xacro, MJCF, SDF)."""

from __future__ import annotations

import os
from typing import Mapping

from ..exceptions import RobotModelError, UnknownNameError
from . import zoo  # noqa: F401  (fills the registry with the model zoo)
from .model import Robot
from .registry import BUILDERS

_CACHE: dict[str, Robot] = {}

DH_SUFFIXES = (".toml", ".yaml", ".yml", ".json")
SDF_SUFFIXES = (".sdf", ".world")
CHAIN_SUFFIXES = (".urdf", ".xacro", ".xml") + SDF_SUFFIXES  # files whose chain can be named as FILE:BASE:TIP
ROBOT_FILE_SUFFIXES = DH_SUFFIXES + CHAIN_SUFFIXES


def robot_names() -> list[str]:
    """Names of the built-in robots, sorted."""
    return sorted(BUILDERS)


def load_robot(name: "str | Robot | os.PathLike", *, xacro_args: Mapping[str, object] | None = None,
               package_dirs=None, tips=None, base: str | None = None, **options):
    """A Robot from a built-in name, or from a file.

    Files: a D-H table (.toml, .yaml, .yml, .json), a URDF (.urdf), a xacro file expanded to URDF
    (.xacro, e.g. ``arm.urdf.xacro``; needs the ``xacro`` extra), a MuJoCo MJCF model (.xml with a
    ``<mujoco>`` root; needs the ``mujoco`` extra; an .xml with a ``<robot>`` root is read as URDF) or
    an SDFormat model (.sdf, or a .world holding one model; ``model=`` names it where there are
    several; robot/sdf.py). A Robot passes through unchanged.

    For URDF, xacro, SDF and MJCF files ``base_link=`` and ``tip_link=`` choose the chain (MJCF: body
    names, the tip may also be a site; ``base_body=`` and ``tip=`` work too); in a string they can follow the path as
    ``arm.urdf:TIP`` or ``arm.urdf:BASE:TIP`` (names holding ':' are split where both parts are names). ``xacro_args`` maps xacro argument names to values (``$(arg NAME)``).

    ``package_dirs`` (URDF, xacro and SDF files): folders to look for ``package://PKG/...`` and
    ``model://NAME/...`` files in, after the robot file's own folder tree and the ROS (and, for
    ``model://``, Gazebo) search paths; see ``beekin.robot.uris``.

    ``tips=[LINK, ...]`` (URDF, xacro, MJCF, SDF) gives one model of several tips instead, a
    beekin.robot.tree.RobotTree: one chain per tip from ``base=`` (or ``base_link=``; default the
    file's root), their shared joints one entry of q.
    """
    if type(name) is Robot and base is None and tips is None:
        return name  # (the common call, before the function-level import below: ~2 us)
    from .tree import RobotTree

    if base is not None:
        if "base_link" in options:
            raise RobotModelError("give the base link as base= or base_link=, not both")
        options["base_link"] = base
    if tips is not None:
        return _load_tree(name, tips, xacro_args, package_dirs, options)
    if isinstance(name, (Robot, RobotTree)):
        return name
    from .uris import package_dirs_option

    package_dirs = package_dirs_option(package_dirs)
    if isinstance(name, os.PathLike):
        name = os.fspath(name)
    if not isinstance(name, str):
        raise UnknownNameError(f"robot must be a Robot, a name or a file path; got {type(name).__name__}")
    if name in BUILDERS:
        if package_dirs:
            raise RobotModelError(f"package_dirs apply to URDF, xacro and SDF robot files, not to the built-in robot {name!r}")
        if name not in _CACHE:
            _CACHE[name] = BUILDERS[name]()
        return _CACHE[name]
    path, links = _split_robot_path(name)
    if path is None:
        raise UnknownNameError(
            f"unknown robot {name!r}; built-in robots: {', '.join(robot_names())}; "
            f"or give a robot file ({', '.join(ROBOT_FILE_SUFFIXES)})"
        )
    if package_dirs:
        options["package_dirs"] = package_dirs
    key = _file_key(path, links, xacro_args, options)
    if key is not None and key in _FILE_CACHE:
        robot, included = _FILE_CACHE[key]
        if _stats(f for f, *_ in included) == included:
            return robot
    robot = _load_file(path, links, xacro_args, options)
    _remember_origin(robot, path, xacro_args, options)
    if key is not None:
        from . import sdf
        from .xacro_file import INCLUDED_FILES

        included = _stats(INCLUDED_FILES.get(robot) or sdf.INCLUDED.get(robot, ()))
        if included is not None:
            if len(_FILE_CACHE) >= _FILE_CACHE_SIZE:
                _FILE_CACHE.clear()
            _FILE_CACHE[key] = (robot, included)
    return robot


def _load_tree(name, tips, xacro_args, package_dirs, options):
    """The RobotTree of a robot file with several tips (see load_robot)."""
    from .tree import load_tree

    if isinstance(name, os.PathLike):
        name = os.fspath(name)
    if not isinstance(name, str) or not name.lower().endswith(CHAIN_SUFFIXES):
        raise RobotModelError(f"tips= needs a URDF, xacro, MJCF or SDF robot file; got {name!r}")
    for word in ("tip_link", "tip", "chain"):
        if word in options:
            raise RobotModelError(f"give the tips as tips=[...], not also {word}=")
    base = options.get("base_link", options.get("base_body"))
    return load_tree(name, tips, base, lambda tip: load_robot(name, xacro_args=xacro_args, package_dirs=package_dirs,
                                                               tip_link=tip, **options))


def link_chain(model, link: str) -> Robot:
    """The chain from the model's base to `link` (any link of its file below the base), for a Robot
    or a RobotTree loaded from a file; a one-line error for a robot built otherwise."""
    from .tree import ORIGINS, RobotTree

    if isinstance(model, RobotTree):
        if link in model.tips:
            return model.chain(link)
        first = model.chains[0]
    else:
        first = model
    origin = ORIGINS.get(first)
    if origin is None:
        raise RobotModelError(f"robot {first.name!r} was not loaded from a robot file, so its links have no names; "
                              f"link= needs a URDF, xacro, MJCF or SDF robot")
    path, xacro_args, options, base, tip = origin
    if link == tip:
        return first
    return load_robot(path, xacro_args=xacro_args, base_link=base, tip_link=link, **options)


_CHAIN_WORDS = ("base_link", "tip_link", "base_body", "tip", "chain")


def _remember_origin(robot: Robot, path: str, xacro_args, options) -> None:
    """Record where a chain file's robot came from (robot.tree.ORIGINS), for the chain to another link."""
    from .tree import ORIGINS

    _, sep, ends = robot.source.rpartition(", chain ")
    if not sep or " -> " not in ends:
        return
    base, tip = ends.split(" -> ", 1)
    ORIGINS[robot] = (path, xacro_args, {k: v for k, v in options.items() if k not in _CHAIN_WORDS}, base, tip)


def _stats(paths) -> "tuple | None":
    """((path, modification time [ns], size [bytes]), ...) of files, or None when one cannot be stat-ed."""
    try:
        return tuple((p, os.stat(p).st_mtime_ns, os.stat(p).st_size) for p in paths)
    except OSError:
        return None


# Robots loaded from files, keyed by the absolute path, the file's modification time and size (os.stat
# follows links to the file itself) and the loading options, each stored with the same figures of
# every file a xacro file included: a changed file, or a changed include, is read again.
_FILE_CACHE: dict = {}
_FILE_CACHE_SIZE = 64


def _file_key(path: str, links, xacro_args, options):
    """The cache key of a robot file and its loading options, or None (no cache: the file cannot
    be stat-ed, and the loader reports why, or an option is unhashable)."""
    try:
        stat = os.stat(path)
        key = (os.path.abspath(path), stat.st_mtime_ns, stat.st_size, tuple(links),
               tuple(sorted((xacro_args or {}).items())), tuple(sorted(options.items())))
        hash(key)
    except (OSError, TypeError):
        return None
    return key


def _load_file(path: str, links, xacro_args, options) -> Robot:
    """Read a robot file (no cache)."""
    options = dict(options)
    lower = path.lower()
    if not lower.endswith(ROBOT_FILE_SUFFIXES):
        suffix = os.path.splitext(path)[1] or "(none)"
        raise RobotModelError(f"{path}: unknown robot file type {suffix!r}; robot files: "
                              f"{', '.join(ROBOT_FILE_SUFFIXES)} (.xml: URDF or MuJoCo MJCF; .world: SDF)")
    if lower.endswith(SDF_SUFFIXES):
        from .sdf import load_sdf

        if xacro_args:
            raise RobotModelError(f"{path}: xacro_args apply to .xacro files, not to an SDF model")
        if links:
            options["chain"] = ":".join(links)
        return load_sdf(path, **options)
    if "model" in options:
        raise RobotModelError(f"{path}: model= chooses the model of an SDF file (.sdf, .world)")
    if lower.endswith(CHAIN_SUFFIXES):
        if links:
            options["chain"] = ":".join(links)
        if lower.endswith(".xml") and _xml_root_tag(path) == "mujoco":
            from .mjcf import load_mjcf

            if xacro_args:
                raise RobotModelError(f"{path}: xacro_args apply to .xacro files, not to an MJCF model")
            if options.pop("package_dirs", None):
                raise RobotModelError(f"{path}: package_dirs apply to URDF, xacro and SDF files; MuJoCo finds an "
                                      f"MJCF model's meshes itself (<compiler meshdir>)")
            for urdf_word, mjcf_word in (("base_link", "base_body"), ("tip_link", "tip")):
                if urdf_word in options:  # one vocabulary for every chain file
                    options[mjcf_word] = options.pop(urdf_word)
            return load_mjcf(path, **options)
        from .urdf import load_urdf

        return load_urdf(path, xacro_args=xacro_args, **options)
    if xacro_args:
        raise RobotModelError(f"{path}: xacro_args apply to .xacro files, not to a D-H table")
    if options.pop("package_dirs", None):
        raise RobotModelError(f"{path}: package_dirs apply to URDF, xacro and SDF files, not to a D-H table")
    from .dh_file import load_dh_file

    return load_dh_file(path, **options)


def _xml_root_tag(path: str) -> str | None:
    """The root element's tag of an XML file, or None when it cannot be read (the loader then reports why)."""
    from lxml import etree

    try:
        for _, element in etree.iterparse(path, events=("start",)):
            return element.tag
    except (OSError, etree.XMLSyntaxError):
        return None
    return None


def _split_robot_path(text: str) -> "tuple[str | None, list[str]]":
    """'arm.urdf' -> ('arm.urdf', []); 'arm.urdf:base:tip' -> ('arm.urdf', ['base:tip']) when the
    whole string is not itself a file (the loader splits BASE:TIP where both parts are names);
    (None, []) when `text` names no robot file."""
    if text.lower().endswith(ROBOT_FILE_SUFFIXES) or os.path.isfile(text):
        return text, []
    head, *links = text.split(":")
    for i in range(len(links), 0, -1):  # allow ':' inside the path itself
        path = ":".join([head, *links[: len(links) - i]])
        rest = text[len(path) + 1:]  # BASE:TIP, whose names may hold ':' (SDF's scoped names a::b)
        if path.lower().endswith(CHAIN_SUFFIXES) and rest.strip(":"):
            return path, [rest]
    return None, []
