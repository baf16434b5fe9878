"""Robot models: the frozen `Robot`, D-H construction, robot files (D-H tables, URDF, xacro, MJCF,
SDF) and the built-in library.

The public names are imported from their modules on first use (PEP 562), so that a module of this
package that needs no numpy (``catalogue``, what `beekin robots` lists) is imported without it."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_names

_EXPORTS = {
    "Robot": "model", "from_dh": "model", "REVOLUTE": "model", "PRISMATIC": "model",
    "load_robot": "library", "robot_names": "library",
    "load_dh_file": "dh_file",
    "load_urdf": "urdf", "load_urdf_string": "urdf", "from_chain": "urdf", "ChainJoint": "urdf",
    "load_mjcf": "mjcf",
    "load_sdf": "sdf",
}

__all__ = ["Robot", "from_dh", "load_robot", "robot_names", "REVOLUTE", "PRISMATIC", "load_dh_file", "load_urdf",
           "load_urdf_string", "load_mjcf", "load_sdf", "from_chain", "ChainJoint"]


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, __all__)


if TYPE_CHECKING:  # what static tools see: the same names, imported eagerly
    from .dh_file import load_dh_file
    from .library import load_robot, robot_names
    from .mjcf import load_mjcf
    from .model import PRISMATIC, REVOLUTE, Robot, from_dh
    from .sdf import load_sdf
    from .urdf import ChainJoint, from_chain, load_urdf, load_urdf_string
