"""The plain-function API: beekin.solve."""

from __future__ import annotations

import numpy as np

from . import _entry, _validate
from .result import IKResult


def solve(robot, position=None, *, orientation=None, pose=None, rpy=None, rotvec=None, quat_order: str = "wxyz",
          tool=None, solver: str = "hybrid", seed=None, tol: float = 1e-6,
          rot_tol: float = 1e-6, orientation_weight: float = 0.1, position_weight: float = 1.0,
          x0=None, q_ref=None, posture_weight: float = 0.0, limit_margin_weight: float = 0.0,
          scene=None, self_collision: bool = False, geometry=None, **params) -> IKResult:
    """Solve inverse kinematics for one position (or full-pose) target.

    Args:
        robot: a Robot or a built-in name ("puma560", ...).
        position: (3,) target [m] in the world frame, or a (4, 4) homogeneous transform [m] (the
            full pose; the same as ``pose=``).
        orientation: optional target orientation of the tool frame: a (3, 3) rotation matrix or a (4,)
            unit quaternion in `quat_order` ("wxyz", the default, or "xyzw" as ROS and scipy); a
            quaternion or matrix within 1e-3 of valid is normalised, anything further is refused.
            Three numbers are refused here: name their kind with ``rpy=`` or ``rotvec=``.
        pose: (4, 4) homogeneous transform [m] of the target (instead of position and orientation).
        rpy: (3,) roll, pitch, yaw [rad], ``R = RotZ(yaw) RotY(pitch) RotX(roll)``; rotvec: (3,)
            rotation vector [rad] (axis times angle); each instead of `orientation`.
        tool: (3,) optional tool point (xs, ys, zs) [m] in the tool frame (the paper's).
        solver: registry name (see beekin.solver_names()).
        seed: int >= 0, numpy Generator or None; the same int gives bit-identical results, and the
            same answer as target 0 of beekin.solve_batch with that seed.
        tol: position tolerance [m] for `success`; rot_tol: orientation tolerance [rad].
        orientation_weight, position_weight: the objective is position_error + (orientation_weight /
            position_weight) * orientation_error [m]; only the ratio matters [m/rad].
        x0: (n,) optional starting configuration (seeds one food source / the initial point).
        q_ref, posture_weight, limit_margin_weight: secondary goals (see IKProblem.create).
        scene: obstacles (a beekin.Scene or a scene file path); self_collision: check the robot
            against itself; geometry: the robot's collision shapes (a RobotGeometry; default the
            URDF's <collision> elements). With either check on, `success` needs `collision_free`.
        **params: the solver's hyper-parameters (e.g. mcn=150, mr=0.9, time_limit=0.5).
    """
    if (solver == "analytic" and not params and pose is None and rpy is None and rotvec is None and tool is None
            and q_ref is None and scene is None and not self_collision and geometry is None and quat_order == "wxyz"
            and posture_weight == 0.0 and limit_margin_weight == 0.0):  # the closed form in one compiled call
        fast = _entry.analytic_solve(robot, position, orientation, x0, seed, tol, rot_tol, orientation_weight,
                                     position_weight)
        if fast is not None:
            return fast
    if (pose is None and rpy is None and rotvec is None and quat_order == "wxyz" and type(position) is np.ndarray
            and position.shape == (3,) and (orientation is None or (type(orientation) is np.ndarray
                                                                    and orientation.shape == (3, 3)))):
        # the common call (a (3,) array, a (3, 3) matrix or nothing): the fast checks of _entry
        rotation = None if orientation is None else _entry.orientation_for_call(orientation)
    elif (fast_pose := _entry.pose_for_call(position, pose, orientation, rpy, rotvec)) is not None:
        position, rotation = fast_pose  # a (4, 4) float64 transform exact to rounding
    else:
        position, rotation = _validate.as_target(position, orientation, pose=pose, rpy=rpy, rotvec=rotvec,
                                                 quat_order=quat_order)
    engine = _entry.cached_solver(solver, params)
    if tool is None and q_ref is None and (scene is not None or self_collision is True or geometry is not None):
        result = _entry.solve_scene_cached(engine, robot, position, rotation, x0, seed, scene, self_collision,
                                           geometry, (tol, rot_tol, orientation_weight, position_weight,
                                                      posture_weight, limit_margin_weight))
        if result is not None:
            return result
    if tool is None and q_ref is None and scene is None and self_collision is False and geometry is None:
        result = _entry.solve_cached(engine, robot, position, rotation, x0, seed, tol, rot_tol, orientation_weight,
                                     position_weight, posture_weight, limit_margin_weight)
        if result is not None:
            return result
    return _entry.solve_for_call(
        engine, robot, position, rotation, x0, seed, tool=tool, tol=tol, rot_tol=rot_tol,
        orientation_weight=orientation_weight, position_weight=position_weight, q_ref=q_ref,
        posture_weight=posture_weight, limit_margin_weight=limit_margin_weight, scene=scene,
        self_collision=self_collision, geometry=geometry)
