"""xacro files: expanded to URDF text by the ``xacro`` package from PyPI (no ROS installation needed).

A xacro file is a program: its ``${...}`` expressions are Python, evaluated as ROS evaluates them, and
it may read any file (``xacro:include``, ``xacro.load_yaml``) and environment variable (``$(env ...)``)
it names. Load only xacro files you trust. What beekin does decide is where the paths it reads lead:
every relative path (includes, ``load_yaml``, ``xacro.abs_filename``, meshes of the expanded URDF) is
taken from the folder of the file that names it, ``$(dirname)`` is that folder, ``$(cwd)`` the top
file's folder, and ``$(find PKG)`` the package folder found as ``package://PKG`` is (robot/uris.py:
the file's own folder tree, ROS_PACKAGE_PATH, AMENT_PREFIX_PATH, package_dirs), never the working
directory. The xacro package keeps its state in module globals (the file stack, the arguments, the
list of includes), so expansions take one lock: loads from many threads at once each see their own
arguments.
"""

from __future__ import annotations

import os
import threading
import weakref
from contextlib import contextmanager
from pathlib import Path
from typing import Mapping

from ..exceptions import RobotModelError

# Robot -> the absolute paths of the files its xacro file included (xacro:include, load_yaml), for the
# file cache of robot/library.py: a robot read from a xacro file is read again when one of them changes.
INCLUDED_FILES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()

# One expansion at a time: xacro's file stack, arguments and include list are module globals.
_LOCK = threading.Lock()


def expand_xacro(path, args: Mapping[str, object] | None = None, package_dirs=()) -> str:
    """The XML text that the xacro file `path` expands to (see expand_xacro_with_includes)."""
    return expand_xacro_with_includes(path, args, package_dirs)[0]


def expand_xacro_with_includes(path, args: Mapping[str, object] | None = None,
                               package_dirs=()) -> tuple[str, tuple[str, ...]]:
    """(the XML text that the xacro file `path` expands to, the absolute paths of the files it included).

    Args:
        path: the .xacro file; its ``xacro:include`` and ``load_yaml`` files are found relative to
            the file naming them, ``$(find PKG)`` as ``package://PKG`` (see the module docstring).
        args: values of its arguments, {name: value} (``$(arg name)``); values are passed as text.
        package_dirs: folders holding packages, for ``$(find PKG)`` (as ``package_dirs=`` of load_robot).
    Raises RobotModelError when the ``xacro`` package is missing, an argument the file uses is not
    given (and has no default), or xacro cannot expand the file.
    """
    try:
        import xacro
    except ImportError:
        raise RobotModelError(f"{path}: reading .xacro files needs the xacro package: "
                              "pip install 'beekin[xacro]'") from None
    path = Path(path)
    mappings = {}
    for key, value in dict(args or {}).items():
        if not isinstance(key, str) or not key:
            raise RobotModelError(f"{path}: xacro argument names must be non-empty strings; got {key!r}")
        mappings[key] = value if isinstance(value, str) else _text(value)
    top = os.path.abspath(path)  # the file stack starts absolute: no path of it depends on the working directory
    with _LOCK, _file_relative_paths(xacro, top, package_dirs):
        # xacro lists every file it includes in its module-level `all_includes` (what `xacro --deps`
        # prints); it only ever appends to it, so it is emptied first.
        xacro.all_includes = []
        try:
            # xacro adds the file's argument defaults into the mapping it is given: give it a copy
            document = xacro.process_file(top, mappings=dict(mappings))
        except xacro.XacroException as exc:
            cause = getattr(exc, "exc", None)
            ours = _our_message(exc)
            if ours:
                raise RobotModelError(f"{path}: {ours}") from None
            if type(cause).__name__ == "ArgException":
                given = ", ".join(sorted(mappings)) or "none"
                raise RobotModelError(f"{path}: xacro argument {_one_line(cause)!r} is required (the file uses $(arg {cause}) "
                                      f"without a default); give it in xacro_args, or --xacro-arg NAME:=VALUE on the command line (given: {given})") from None
            raise RobotModelError(f"{path}: xacro cannot expand the file: {_one_line(exc)}") from None
        except Exception as exc:  # xacro raises assorted types (XML errors, missing includes, Python errors)
            raise RobotModelError(f"{path}: xacro cannot expand the file ({type(exc).__name__}: {_one_line(exc)})") from None
        finally:
            xacro.substitution_args_context["arg"] = {}  # (xacro leaves them behind when it fails)
        includes = tuple(dict.fromkeys(os.path.abspath(f) for f in getattr(xacro, "all_includes", ())))
        return document.toxml(), includes


@contextmanager
def _file_relative_paths(xacro, top: str, package_dirs):
    """While xacro expands `top` (under _LOCK): its root folder (what relative opens and ``$(cwd)``
    start from) is the top file's folder, ``$(dirname)`` the folder of the file being read, and
    ``$(find PKG)`` the package folder that robot/uris.py finds; xacro's own functions are put back
    afterwards."""
    from xacro import substitution_args as subst

    from .uris import resolve_uri

    def find(package):
        try:
            return str(resolve_uri(f"package://{package}", os.path.dirname(top), package_dirs,
                                   what="package", directory=True))
        except RobotModelError as exc:  # raised through xacro as its own kind; reported whole, naming every place looked
            error = subst.SubstitutionException(f"$(find {package}): {exc}")
            error.beekin_message = f"$(find {package}): {exc}"
            raise error from None

    def dirname(filename=None):
        current = filename or (xacro.filestack[-1] if xacro.filestack else None) or top
        return os.path.dirname(os.path.abspath(current))

    saved = (xacro.root_dir, subst._eval_find, subst._eval_dict.get("find"), subst._eval_dirname)
    xacro.root_dir = os.path.dirname(top)
    subst._eval_find = subst._eval_dict["find"] = find
    subst._eval_dirname = dirname
    try:
        yield
    finally:
        xacro.root_dir, subst._eval_find, subst._eval_dict["find"], subst._eval_dirname = saved


def _our_message(exc) -> str | None:
    """The message of a beekin error raised inside xacro (``$(find PKG)``), however xacro wrapped it."""
    for _ in range(20):
        if exc is None:
            return None
        message = getattr(exc, "beekin_message", None)
        if message:
            return message
        exc = getattr(exc, "exc", None) or exc.__cause__ or exc.__context__
    return None


def _one_line(exc: object, limit: int = 300) -> str:
    """xacro's message on one line (its own span several), at most `limit` characters."""
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)
