"""The one result type every solver returns (field names after scipy.optimize.OptimizeResult)."""

from __future__ import annotations

import enum
from dataclasses import MISSING, dataclass, field, fields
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
        goals: for an IK of goals (beekin.goals), one beekin.goals.GoalReport per goal (its errors in
            its own units, its success); position_error and orientation_error are then the largest
            over the goals. None otherwise.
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
    goals: tuple | None = None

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
        if self.goals is not None:
            out["goals"] = [report._asdict() for report in self.goals]
        if history:
            out["history"] = [float(v) for v in self.history]
        return out


REACHED = "target reached within the tolerance"


class _SharedField:
    """A field of an IKResult built by results_of_shared_rows, derived on first read with the others of its kind
    from the instance's shared tuple (results_of_shared_rows) and its own errors (a non-data descriptor: the instance's __dict__
    answers every later read, and a result built with every field never reaches it). On the class,
    and for a result built without the field, it gives the field's dataclass default."""

    __slots__ = ("name", "default")

    def __init__(self, name: str, default):
        self.name = name
        self.default = default

    def __get__(self, obj, owner=None):
        d = None if obj is None else obj.__dict__
        shared = None if d is None else d.get("_shared")
        if shared is None:
            if self.default is MISSING:
                raise AttributeError(self.name)
            return self.default
        time_s, robot, tol, rot_tol, joint_names, params, solver, nfev, nit, missed = shared
        pe, re = d["position_error"], d["orientation_error"]
        message = REACHED if d["success"] else f"{missed}: position error {pe:.3g} m, orientation error {re:.3g} rad"
        d.update(time_s=time_s, robot=robot, tol=tol, rot_tol=rot_tol, message=message, joint_names=joint_names,
                 params=dict(params), history=np.array([d["fun"]]), solver=solver, nfev=nfev, nit=nit)
        d.pop("_shared", None)  # (another thread may have read a field first)
        return d[self.name]


for _field in fields(IKResult):
    if _field.name in ("time_s", "robot", "tol", "rot_tol", "message", "params", "history", "joint_names", "solver",
                       "nfev", "nit"):
        setattr(IKResult, _field.name, _SharedField(_field.name, _field.default))
del _field


def table_row(table, i: int, nfev: int, time_s: float, missed: str) -> IKResult:
    """IKResult of row i of a table of results (BatchResult, PathResult: q (m, n), position_error
    (m,) [m], orientation_error (m,) [rad] or None, success (m,), solver, robot, min_clearance and
    collision_free (m,) or None): q a copy of the row; status CONVERGED where the row succeeded,
    else MAX_ITERATIONS (a table does not keep why a failed row ended); fun NaN (a table does not
    keep the objective); nfev and time_s [s] as given; `missed` says why a row fails."""
    pe = float(table.position_error[i])
    re = None if table.orientation_error is None else float(table.orientation_error[i])
    ok = bool(table.success[i])
    clear = None if table.min_clearance is None else float(table.min_clearance[i])
    free = None if table.collision_free is None else bool(table.collision_free[i])
    errors = f"position error {pe:.3g} m" + ("" if re is None else f", orientation error {re:.3g} rad")
    return IKResult(np.array(table.q[i], dtype=float), float("nan"), pe, re, ok,
                    Status.CONVERGED if ok else Status.MAX_ITERATIONS, REACHED if ok else f"{missed}: {errors}",
                    int(nfev), 0, float(time_s), table.solver, {}, np.empty(0), table.robot,
                    min_clearance=clear, collision_free=free)


def results_of_shared_rows(shared: tuple, qs: np.ndarray, values: list, tol: float,
                           rot_tol: float, goals: list | None = None) -> list[IKResult]:
    """IKResults of the rows of one compiled call that answered many at once (a closed form's
    branches). shared: what they share, (time_s [s] (the call's time shared out), robot name,
    tol [m], rot_tol [rad], joint_names, params (each result gets its own copy), solver name,
    nfev, nit, missed: the start of the message of a row that misses a tolerance). Row i's q is qs[i] (k, n) (a view, kept), its position error [m], orientation error
    [rad] and objective values[i] (pe, re, fun), success and status from tol [m] and rot_tol [rad];
    the fields every row shares derived from `shared` on first read (_SharedField), so listing 16
    branches builds 7 dict entries each, not 20. goals: None, or row i's `goals` field (its goal
    reports) as goals[i]."""
    new = object.__new__
    out = []
    append = out.append
    for q, (pe, re, f) in zip(qs, values):
        ok = pe <= tol and re <= rot_tol
        r = new(IKResult)
        d = r.__dict__  # (set one key at a time: measured faster than a literal or an update)
        d["q"] = q
        d["fun"] = f
        d["position_error"] = pe
        d["orientation_error"] = re
        d["success"] = ok
        d["status"] = _CONVERGED if ok else _MISSED
        d["_shared"] = shared
        append(r)
    if goals is not None:
        for r, reports in zip(out, goals):
            r.__dict__["goals"] = reports
    return out


_CONVERGED, _MISSED = Status.CONVERGED, Status.MAX_ITERATIONS
