"""beekin: inverse kinematics of serial robot arms with bio-inspired optimisers."""

from .ik import IK
from .api import solve, solve_all, solve_batch, solve_path
from .batch import BatchResult
from .path import PathResult
from .exceptions import (BeekinError, InvalidInputError, InvalidParameterError, MissingExtraError, RobotModelError,
                         UnknownNameError)
from .kinematics import fk, fk_batch
from .multi import SolutionTable, Solutions
from .api import solve_all_batch
from .problem import IKProblem
from .result import IKResult, Status
from .scene import Scene, load_scene
from .robot.collision import RobotGeometry
from .robot import Robot, from_dh, load_mjcf, load_robot, load_urdf, robot_names
from .solvers import get_solver, solver_names

from ._version import __version__

__all__ = [
    "IK", "Solutions", "solve", "solve_all", "solve_batch", "BatchResult", "solve_path", "PathResult", "fk", "fk_batch",
    "IKProblem", "IKResult", "Status", "Scene", "load_scene", "RobotGeometry", "Robot", "from_dh", "load_robot",
    "robot_names", "get_solver", "solver_names", "BeekinError", "InvalidInputError",
    "InvalidParameterError", "RobotModelError", "UnknownNameError", "__version__",
    "load_urdf", "load_mjcf", "MissingExtraError", "solve_all_batch", "SolutionTable",
]
