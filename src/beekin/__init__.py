"""beekin: inverse kinematics of serial robot arms with bio-inspired optimisers."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._lazy import lazy_names
from ._version import __version__

# Each public name and the module that defines it. They are imported on first use (PEP 562), so that
# `import beekin` and the `beekin` command's help cost no solver, no numba and no scipy; `from beekin
# import IK, solve`, `beekin.solve` and `from beekin import *` work as with eager imports.
_EXPORTS = {
    "IK": "ik",
    "solve": "api", "solve_all": "api", "solve_batch": "api", "solve_path": "api", "solve_all_batch": "api",
    "plan_path": "api", "PathPlan": "planning",
    "BatchResult": "batch",
    "PathResult": "path",
    "BeekinError": "exceptions", "InvalidInputError": "exceptions", "InvalidParameterError": "exceptions",
    "MissingExtraError": "exceptions", "RobotModelError": "exceptions", "UnknownNameError": "exceptions",
    "fk": "kinematics", "fk_batch": "kinematics",
    "SolutionTable": "multi", "Solutions": "multi",
    "IKProblem": "problem",
    "IKResult": "result", "Status": "result",
    "Scene": "scene", "load_scene": "scene",
    "RobotGeometry": "robot.collision",
    "Robot": "robot", "from_dh": "robot", "load_mjcf": "robot", "load_robot": "robot", "load_urdf": "robot",
    "robot_names": "robot",
    "get_solver": "solvers", "solver_names": "solvers",
}

__all__ = [
    "IK", "Solutions", "solve", "solve_all", "solve_batch", "BatchResult", "solve_path", "PathResult", "fk", "fk_batch",
    "IKProblem", "IKResult", "Status", "Scene", "load_scene", "RobotGeometry", "Robot", "from_dh", "load_robot",
    "robot_names", "get_solver", "solver_names", "BeekinError", "InvalidInputError",
    "InvalidParameterError", "RobotModelError", "UnknownNameError", "__version__",
    "load_urdf", "load_mjcf", "MissingExtraError", "solve_all_batch", "SolutionTable",
    "plan_path", "PathPlan",
]


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, __all__)


if TYPE_CHECKING:  # what static tools (and the layer test) see: the same names, imported eagerly
    from .api import plan_path, solve, solve_all, solve_all_batch, solve_batch, solve_path
    from .batch import BatchResult
    from .exceptions import (BeekinError, InvalidInputError, InvalidParameterError, MissingExtraError,
                             RobotModelError, UnknownNameError)
    from .ik import IK
    from .kinematics import fk, fk_batch
    from .multi import SolutionTable, Solutions
    from .path import PathResult
    from .planning import PathPlan
    from .problem import IKProblem
    from .result import IKResult, Status
    from .robot import Robot, from_dh, load_mjcf, load_robot, load_urdf, robot_names
    from .robot.collision import RobotGeometry
    from .scene import Scene, load_scene
    from .solvers import get_solver, solver_names
