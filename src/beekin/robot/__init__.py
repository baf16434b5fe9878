"""Robot models: the frozen `Robot`, D-H construction, robot files (D-H tables, URDF, xacro, MJCF,
SDF) and the built-in library."""

from .library import load_robot, robot_names
from .model import PRISMATIC, REVOLUTE, Robot, from_dh
from .dh_file import load_dh_file
from .urdf import ChainJoint, from_chain, load_urdf, load_urdf_string
from .mjcf import load_mjcf
from .sdf import load_sdf

__all__ = ["Robot", "from_dh", "load_robot", "robot_names", "REVOLUTE", "PRISMATIC", "load_dh_file", "load_urdf",
           "load_urdf_string", "load_mjcf", "load_sdf", "from_chain", "ChainJoint"]
