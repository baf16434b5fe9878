"""Where the files a robot file names lie: ``package://``, ``model://`` and ``file://`` URIs and plain paths.

A URDF names its meshes as ROS does (``package://PKG/meshes/link0.stl``), an SDF model its meshes and
included models as Gazebo does (``model://NAME/...``). Neither needs ROS or Gazebo installed here:
``package://PKG/REST`` is looked for, in this order,

1. in a folder named PKG at or above the robot file: the robot file's folder or one of its parents is
   called PKG, or one of them holds a folder PKG;
2. under each folder of ``ROS_PACKAGE_PATH`` (``DIR/PKG``, or ``DIR`` itself when it is called PKG),
   then of ``AMENT_PREFIX_PATH`` (``PREFIX/share/PKG``);
3. under each of the ``package_dirs`` given (``DIR/PKG``, or ``DIR`` itself when it is called PKG;
   a mapping ``{PKG: DIR}`` names the package's own folder).

``model://NAME/REST`` is looked for in the same places, Gazebo's resource paths
(``GZ_SIM_RESOURCE_PATH``, ``IGN_GAZEBO_RESOURCE_PATH``, ``GAZEBO_MODEL_PATH``, ``SDF_PATH``) after
ROS's. ``file:///abs/path`` is that path; a plain relative path (or ``file://`` followed by one) is
relative to the robot file's folder. The first existing file wins; when there is none, the error names
every place looked.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from urllib.parse import unquote

from ..exceptions import RobotModelError

ROS_PATH_VARIABLES = ("ROS_PACKAGE_PATH",)
GAZEBO_PATH_VARIABLES = ("GZ_SIM_RESOURCE_PATH", "IGN_GAZEBO_RESOURCE_PATH", "GAZEBO_MODEL_PATH", "SDF_PATH")


def package_dirs_option(value) -> tuple:
    """`package_dirs=` as a hashable tuple: a folder or a sequence of folders -> (str, ...); a mapping
    {package: folder} -> ((package, str), ...). None -> ()."""
    if value is None:
        return ()
    if isinstance(value, (str, os.PathLike)):
        return (os.fspath(value),)
    if isinstance(value, Mapping):
        return tuple((str(k), os.fspath(v)) for k, v in value.items())
    try:
        items = list(value)
    except TypeError:
        raise RobotModelError(f"package_dirs must be a folder, a list of folders or {{package: folder}}; "
                              f"got {type(value).__name__}") from None
    out = []
    for item in items:
        if isinstance(item, tuple) and len(item) == 2:  # the tuple form of a mapping, passed on again
            out.append((str(item[0]), os.fspath(item[1])))
        elif isinstance(item, (str, os.PathLike)):
            out.append(os.fspath(item))
        else:
            raise RobotModelError(f"package_dirs: {item!r} is not a folder")
    return tuple(out)


def _split(uri: str) -> tuple[str, str, str]:
    """(scheme, package, rest) of 'package://PKG/REST' / 'model://NAME/REST'; scheme '' otherwise."""
    for scheme in ("package", "model"):
        prefix = f"{scheme}://"
        if uri.startswith(prefix):
            package, _, rest = uri[len(prefix):].partition("/")
            return scheme, unquote(package), unquote(rest)
    return "", "", uri


def _env_dirs(names: Iterable[str]) -> list[Path]:
    out = []
    for name in names:
        for item in os.environ.get(name, "").split(os.pathsep):
            if item:
                out.append(Path(item))
    return out


def package_candidates(package: str, rest: str, base_dir: Path | None, package_dirs: Sequence = (),
                       scheme: str = "package") -> list[tuple[str, Path]]:
    """Every place `package`/`rest` is looked for, in order: [(where it comes from, path)]."""
    out: list[tuple[str, Path]] = []

    def under_root(origin: str, root: Path):
        if root.name == package:
            out.append((origin, root / rest))
        out.append((origin, root / package / rest))

    if base_dir is not None:
        for folder in [Path(base_dir).resolve(), *Path(base_dir).resolve().parents]:
            under_root("the robot file's folder tree", folder)
    for name in ROS_PATH_VARIABLES:
        for root in _env_dirs([name]):
            under_root(name, root)
    for root in _env_dirs(["AMENT_PREFIX_PATH"]):
        out.append(("AMENT_PREFIX_PATH", root / "share" / package / rest))
    if scheme == "model":
        for name in GAZEBO_PATH_VARIABLES:
            for root in _env_dirs([name]):
                under_root(name, root)
    for item in package_dirs:
        if isinstance(item, tuple):
            if item[0] == package:
                out.append(("package_dirs", Path(item[1]) / rest))
        else:
            under_root("package_dirs", Path(item))
    seen, unique = set(), []
    for origin, path in out:
        if path not in seen:
            seen.add(path)
            unique.append((origin, path))
    return unique


def resolve_uri(uri: str, base_dir: Path | str | None, package_dirs: Sequence = (), *, what: str = "file",
                where: str = "", directory: bool = False) -> Path:
    """The existing file (or folder, with `directory`) that `uri` names, as explained in the module
    docstring; `where` starts the error message (file and line), `what` names the thing ("mesh")."""
    package_dirs = package_dirs_option(package_dirs)
    prefix = f"{where}: " if where else ""
    exists = Path.is_dir if directory else Path.is_file
    if not uri:
        raise RobotModelError(f"{prefix}{what} with an empty file name")
    scheme, package, rest = _split(uri)
    if scheme:
        if not package:
            raise RobotModelError(f"{prefix}{what} {uri!r}: no package name after {scheme}://")
        candidates = package_candidates(package, rest, None if base_dir is None else Path(base_dir), package_dirs,
                                        scheme)
        for _, path in candidates:
            if exists(path):
                return path
        lines = "; ".join(f"{path} ({origin})" for origin, path in candidates) or "nowhere"
        hint = ("ROS_PACKAGE_PATH, AMENT_PREFIX_PATH" +
                (", GZ_SIM_RESOURCE_PATH, GAZEBO_MODEL_PATH" if scheme == "model" else ""))
        raise RobotModelError(f"{prefix}{what} {uri!r} not found; looked in: {lines}. Give the folder holding "
                              f"{package!r} with package_dirs= (CLI: --package-dir DIR), or set {hint}")
    if "://" in uri and not uri.startswith("file://"):
        raise RobotModelError(f"{prefix}{what} {uri!r}: unsupported URI scheme; use package://, model://, "
                              f"file:// or a path")
    text = unquote(uri[len("file://"):]) if uri.startswith("file://") else uri
    path = Path(text).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    if not exists(path):
        raise RobotModelError(f"{prefix}{what} {uri!r} not found; looked in: {path}"
                              + ("" if Path(text).is_absolute() else " (relative to the robot file's folder)"))
    return path
