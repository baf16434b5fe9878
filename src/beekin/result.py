"""The one result type every solver returns (field names after scipy.optimize.OptimizeResult)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np


class Status(enum.IntEnum):
    """Why a solve ended."""

    CONVERGED = 0  # the errors are within the tolerances asked
    MAX_ITERATIONS = 1  # the cycle / evaluation budget ran out without meeting the tolerances
    STOPPED_AT_TOLERANCE = 2  # the optional stopping tolerance was met before the budget ran out
    TIME_LIMIT = 3  # a time budget ran out first

    @property
    def label(self) -> str:
        return self.name.lower()


@dataclass(frozen=True, eq=False)
class IKResult:
    """Outcome of one inverse-kinematics solve.

    Attributes:
        q: (n,) joint vector [rad or m], always within the joint limits.
        fun: the solver's objective at q (for position-only problems the position error [m]).
        position_error: (scalar) distance [m] between the target and the point reached, recomputed by
            forward kinematics from q.
        orientation_error: geodesic angle [rad] between target and reached orientation, or None for a
            position-only target.
        success: True when position_error <= tol (and orientation_error <= rot_tol when asked).
        status: a Status; message: its sentence.
        nfev: forward-kinematics (objective) evaluations; nit: cycles / iterations run.
        time_s: wall time of the solve [s].
        solver: registry name; params: the hyper-parameters used, as a dict.
        history: (nit,) best objective after each cycle.
        robot: the robot's name; tol, rot_tol: the tolerances asked.
        min_clearance: smallest signed distance [m] over the checked collision pairs at q (negative:
            penetration depth), None when no scene or self-collision check was asked;
        collision_free: min_clearance >= the scene's margin (None without checks); success needs it;
        closest_pair: (name, name) of the closest pair (a robot link and a link or an obstacle).
        joint_names: (n,) the robot's joint names, in the order of q (see `named`).
    """

    q: np.ndarray
    fun: float
    position_error: float
    orientation_error: float | None
    success: bool
    status: Status
    message: str
    nfev: int
    nit: int
    time_s: float
    solver: str
    params: Mapping[str, Any]
    history: np.ndarray = field(repr=False)
    robot: str = ""
    tol: float = 1e-6
    rot_tol: float | None = None
    min_clearance: float | None = None
    collision_free: bool | None = None
    closest_pair: tuple | None = None
    joint_names: tuple = ()

    def named(self) -> dict[str, float]:
        """{joint name: value [rad or m]} of q, in the robot's joint order."""
        return dict(zip(self.joint_names, self.q.tolist()))

    @classmethod
    def _from_fields(cls, fields: dict) -> "IKResult":
        """Build from a fresh dict holding every field (it becomes the instance's __dict__), skipping the frozen __init__'s 16 object.__setattr__
        calls (~2 us, a tenth of a hybrid solve); for the solvers' hot path, which passes every field."""
        obj = object.__new__(cls)
        object.__setattr__(obj, "__dict__", fields)  # the dict becomes the instance's own
        return obj

    def to_dict(self, *, history: bool = False) -> dict[str, Any]:
        """A JSON-ready dict (q in radians / metres)."""
        out: dict[str, Any] = {
            "robot": self.robot,
            "solver": self.solver,
            "q": [float(v) for v in self.q],
            "joint_names": list(self.joint_names),
            "position_error": float(self.position_error),
            "success": bool(self.success),
            "status": self.status.label,
            "message": self.message,
            "nfev": int(self.nfev),
            "nit": int(self.nit),
            "time_s": float(self.time_s),
            "params": dict(self.params),
        }
        if self.orientation_error is not None:
            out["orientation_error"] = float(self.orientation_error)
        if self.collision_free is not None:
            # no pair to check (an empty scene): no clearance to report
            out["min_clearance"] = float(self.min_clearance) if np.isfinite(self.min_clearance) else None
            out["collision_free"] = bool(self.collision_free)
            out["closest_pair"] = list(self.closest_pair) if self.closest_pair else None
        if history:
            out["history"] = [float(v) for v in self.history]
        return out
