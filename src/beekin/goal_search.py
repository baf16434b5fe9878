"""An IK of goals (beekin.goals) on a Robot or a RobotTree: the goals, the frozen joints and the
robot packed once for the compiled kernels (beekin._kernels.goals), then one compiled call per
solve, batch or path. beekin.IK(model, goals=[...]) holds one of these and hands its calls here.
"""

from __future__ import annotations

import os
import time
from typing import Mapping

import numpy as np

from . import _seeding, _validate
from ._kernels import goals as kernels
from ._kernels.threads import set_threads
from .batch import BatchResult
from .exceptions import BeekinError, InvalidInputError, InvalidParameterError
from .goals import Goal, GoalReport, Joint
from .kinematics.tips import frames_of, pack_tips
from .path import PathResult, joint_steps
from .result import IKResult, Status
from .robot.model import Robot
from .robot.library import link_chain
from .robot.tree import RobotTree

PARAMETERS = {
    "iterations": 30,  # Levenberg-Marquardt iterations per descent
    "sources": 20,  # the colony's food sources
    "cycles": 200,  # the colony's cycles at most
    "patience": 20,  # trials without improvement before a source is left (a scout)
    "time_limit": 0.0,  # [s] per solve, 0: none
}


def _parameters(params: Mapping) -> dict:
    unknown = sorted(set(params) - set(PARAMETERS))
    if unknown:
        raise InvalidParameterError(f"unknown parameter(s) {', '.join(unknown)} for goals; known: {', '.join(PARAMETERS)}")
    out = dict(PARAMETERS)
    for name, value in params.items():
        if name == "time_limit":
            out[name] = 0.0 if value is None else _validate.as_positive(value, "time_limit", error=InvalidParameterError)
        else:
            out[name] = _validate.as_count(value, name)
    return out


class GoalSearch:
    """Goals on one model, packed once (see the module text).

    Args:
        model: a Robot or a RobotTree.
        goals: beekin.goals goals; each names a link of the model (None: a Robot's tool frame) or,
            for Joint, a joint.
        frozen: {joint name: value [rad or m]}: joints held at a value, removed from the search.
        tol [m], rot_tol [rad]: every goal within them is success; angular_weight [m/rad]: the
            angular residuals' scale beside the positional ones; params: PARAMETERS.
    """

    def __init__(self, model, goals, *, frozen=None, tol: float, rot_tol: float, angular_weight: float,
                 params: Mapping) -> None:
        if isinstance(goals, Goal) or not isinstance(goals, (list, tuple)):
            raise InvalidInputError(f"goals must be a list of goals (beekin.goals); got {type(goals).__name__}")
        if not goals:
            raise InvalidInputError("goals is empty: give at least one goal")
        for goal in goals:
            if not isinstance(goal, Goal):
                raise InvalidInputError(f"goals must hold beekin.goals goals (Pose, Position, Axis, ...); got {goal!r}")
        names = [g.name for g in goals]
        if len(set(names)) != len(names):
            twice = sorted({n for n in names if names.count(n) > 1})
            raise InvalidInputError(f"goal names must differ; {', '.join(map(repr, twice))} name several goals "
                                    "(give name=)")
        self.model = model
        self.goals = tuple(goals)
        self.names = tuple(names)
        self.params = _parameters(params)
        n = model.dof
        joint_index = {name: i for i, name in enumerate(model.joint_names)}
        free = np.ones(n, dtype=bool)
        values = np.zeros(n)
        for name, value in (frozen or {}).items():
            if name not in joint_index:
                raise InvalidInputError(_unknown("frozen joint", name, model.joint_names))
            i = joint_index[name]
            value = _validate.as_number(value, f"frozen joint {name!r}")
            if not model.lower[i] - 1e-12 <= value <= model.upper[i] + 1e-12:
                raise InvalidInputError(f"frozen joint {name!r} at {value:g} is outside its limits "
                                        f"[{model.lower[i]:g}, {model.upper[i]:g}]")
            free[i] = False
            values[i] = value
        if not free.any():
            raise InvalidInputError("every joint is frozen: nothing left to search")
        self.free = free
        self.free_index = np.flatnonzero(free)
        self.all_free = bool(free.all())
        self.values = values
        self.frozen = {name: float(values[joint_index[name]]) for name in (frozen or {})}
        variable = np.cumsum(free) - 1
        links: dict = {}  # link -> chain number
        chains = []
        kind, chain, weight, rows = [], [], [], [0]
        prismatic = []
        for goal in self.goals:
            if isinstance(goal, Joint):
                if goal.link not in joint_index:
                    raise InvalidInputError(_unknown("joint", goal.link, model.joint_names, f"{goal.name}: "))
                i = joint_index[goal.link]
                if not free[i]:
                    raise InvalidInputError(f"{goal.name}: joint {goal.link!r} is frozen; a goal cannot move it")
                chain.append(int(variable[i]))
                prismatic.append(bool(model_joint_types(model)[i] == 1))
            else:
                if goal.link not in links:
                    links[goal.link] = len(chains)
                    chains.append((goal.link, self._chain(goal)))
                chain.append(links[goal.link])
                prismatic.append(False)
            kind.append(goal.kind)
            weight.append(goal.weight)
            rows.append(rows[-1] + kernels.ROWS[goal.kind])
        self.links = tuple(links)
        self.packed = pack_tips(model, chains, free, values)
        self.tree = tuple(self.packed)  # the kernels' form
        self.codes = (np.array(kind, dtype=np.int64), np.array(chain, dtype=np.int64), np.array(weight),
                      np.array(rows, dtype=np.int64))
        self.prismatic = np.array(prismatic)
        self.data = self._stack([None] * len(self.goals))
        self.limits = (np.ascontiguousarray(model.lower[free]), np.ascontiguousarray(model.upper[free]),
                       np.ascontiguousarray(model.continuous[free]))
        p = self.params
        self.settings = np.array([tol, rot_tol, angular_weight, p["iterations"], p["sources"], p["cycles"],
                                  p["patience"], p["time_limit"]], dtype=np.float64)
        self.tol, self.rot_tol = tol, rot_tol
        self.variables = int(free.sum())
        self.kinds = tuple(type(goal).__name__ for goal in self.goals)
        self.joint_names = tuple(model.joint_names)

    def _chain(self, goal: Goal) -> Robot:
        model = self.model
        if goal.link is None:
            if isinstance(model, RobotTree):
                raise InvalidInputError(f"{goal.name}: {model.name} has several tips ({', '.join(model.tips)}); "
                                        "name the goal's link")
            return model
        try:
            return link_chain(model, goal.link)
        except BeekinError as exc:  # the loader's one-line message, prefixed with the goal
            raise InvalidInputError(f"{goal.name}: {exc}") from None

    # ------------------------------------------------------------------ targets
    def _stack(self, targets) -> np.ndarray:
        """(G, 24) the goals' data, each aimed at its entry of targets (None: the goal's own)."""
        rows = np.empty((len(self.goals), kernels.DATA))
        for g, (goal, target) in enumerate(zip(self.goals, targets)):
            rows[g] = goal.data(goal.target if target is None else target)
            if isinstance(goal, Joint):
                rows[g, 1] = 1.0 if self.prismatic[g] else 0.0
        return rows

    def _per_goal(self, targets) -> list:
        """targets (None, a sequence with one entry per goal, or {goal name or index: target}) -> a
        list with one entry per goal (None: unchanged)."""
        count = len(self.goals)
        if targets is None:
            return [None] * count
        if isinstance(targets, Mapping):
            out = [None] * count
            for key, value in targets.items():
                if isinstance(key, (int, np.integer)) and not isinstance(key, bool) and 0 <= key < count:
                    out[int(key)] = value
                elif key in self.names:
                    out[self.names.index(key)] = value
                else:
                    raise InvalidInputError(_unknown("goal", key, self.names, "targets: "))
            return out
        if isinstance(targets, (list, tuple)) and len(targets) == count:
            return list(targets)
        raise InvalidInputError(f"targets must be a list with one entry per goal ({count}: "
                                f"{', '.join(self.names)}; None keeps a goal's target) or a dict by goal name")

    def data_of(self, targets) -> np.ndarray:
        """(G, 24) the goals' kernel data for one call's targets."""
        if targets is None:
            return self.data
        return self._stack(self._per_goal(targets))

    def stacked_data(self, targets) -> np.ndarray:
        """(m, G, 24) for stacked targets: each goal's entry holds m targets (None: its own in every row)."""
        per_goal = self._per_goal(targets)
        counts = {len(t) for t in per_goal if t is not None}
        if not counts:
            raise InvalidInputError("targets: give at least one goal's stacked targets (m of them)")
        if len(counts) > 1:
            raise InvalidInputError(f"targets: every goal's stacked targets must be as many; got counts {sorted(counts)}")
        m = counts.pop()
        if m == 0:
            raise InvalidInputError("targets: no rows (m = 0)")
        out = np.empty((m, len(self.goals), kernels.DATA))
        out[:] = self.data
        for g, (goal, stack) in enumerate(zip(self.goals, per_goal)):
            if stack is None:
                continue
            for i in range(m):
                try:
                    out[i, g] = goal.data(stack[i])
                except InvalidInputError as exc:
                    raise InvalidInputError(f"row {i}: {exc}") from None
            if isinstance(goal, Joint):
                out[:, g, 1] = 1.0 if self.prismatic[g] else 0.0
        return out

    def start(self, x0, name: str = "x0") -> np.ndarray:
        """The free joints' part (k,) of x0 (n,), or length 0 for none (read, never written)."""
        if x0 is None:
            return _NO_START
        q = _validate.as_joint_vector(self.model, x0, name)
        return q if self.all_free else np.ascontiguousarray(q[self.free_index])

    def full(self, x: np.ndarray) -> np.ndarray:
        """The model's q (n,) or (m, n) of search vectors x (k,) or (m, k) (x itself when no joint is
        frozen): the frozen joints at their values."""
        if self.all_free:
            return x
        out = np.empty(x.shape[:-1] + (self.model.dof,))
        out[...] = self.values
        out[..., self.free_index] = x
        return out

    # ------------------------------------------------------------------ calls
    def solve(self, targets=None, x0=None, seed=None) -> IKResult:
        data = self.data_of(targets)
        start = self.start(x0)
        _seeding.check_seed(seed)
        kernel_seed = _seeding.kernel_seed(seed)
        kernel_seed = kernel_seed - 2 ** 64 if kernel_seed >= 2 ** 63 else kernel_seed  # the int64 of the same bits
        x = np.empty(self.variables)
        errors = np.empty((len(self.goals), 2))
        k, c, w, r = self.codes
        t0 = time.perf_counter()
        ended, success, evaluations, cycles = kernels.solve_one(
            self.tree, (k, c, w, data, r), self.limits, self.settings, start, kernel_seed, x, errors)
        elapsed = time.perf_counter() - t0
        return self._result(self.full(x), errors, bool(success), int(ended), int(evaluations), int(cycles), elapsed)

    def _reports(self, errors: np.ndarray) -> tuple:
        out = []
        tol, rot_tol = self.tol, self.rot_tol
        for goal, kind, (pe, ae) in zip(self.goals, self.kinds, errors.tolist()):
            # NaN (no such part): None, and never a miss
            out.append(GoalReport(goal.name, kind, goal.link, None if pe != pe else pe, None if ae != ae else ae,
                                  not pe > tol and not ae > rot_tol))
        return tuple(out)

    def _result(self, q, errors, success, ended, evaluations, cycles, elapsed) -> IKResult:
        reports = self._reports(errors)
        positions = [r.position_error for r in reports if r.position_error is not None]
        angles = [r.angle_error for r in reports if r.angle_error is not None]
        position = max(positions) if positions else 0.0
        angle = max(angles) if angles else None
        if success:
            status, message = Status.CONVERGED, "every goal reached within the tolerances"
        else:
            status = Status.TIME_LIMIT if ended == kernels.ENDED_TIME else Status.MAX_ITERATIONS
            message = ("not every goal was reached within the tolerances: "
                       + ", ".join(r.name for r in reports if not r.success))
        return IKResult._from_fields({  # every field, in IKResult's order
            "q": q, "fun": position + (0.0 if angle is None else angle), "position_error": position,
            "orientation_error": angle, "success": success, "status": status, "message": message,
            "nfev": evaluations, "nit": cycles, "time_s": elapsed, "solver": "goals", "params": dict(self.params),
            "history": _NO_HISTORY, "robot": self.model.name, "tol": self.tol, "rot_tol": self.rot_tol,
            "min_clearance": None, "collision_free": None, "closest_pair": None, "joint_names": self.joint_names,
            "goals": reports})

    def solve_batch(self, targets, x0=None, seed=None, workers=None, seed_offset: int = 0, **unknown) -> BatchResult:
        _refuse(unknown, "solve_batch", "x0, seed, workers, seed_offset")
        datas = self.stacked_data(targets)
        m = len(datas)
        start = self.start(x0)
        x0s = np.ascontiguousarray(np.broadcast_to(start, (m, len(start)))) if len(start) else np.empty((0, 0))
        seeds = _seeding.kernel_seeds(seed, m, _validate.as_count(seed_offset, "seed_offset", error=InvalidInputError)
                                      if seed_offset else 0).view(np.int64)
        workers = (os.cpu_count() or 1) if workers is None else _validate.as_count(workers, "workers",
                                                                                  error=InvalidInputError)
        nvar = len(self.limits[0])
        x = np.empty((m, nvar))
        errors = np.empty((m, len(self.goals), 2))
        success = np.empty(m, dtype=np.bool_)
        evaluations = np.empty(m, dtype=np.int64)
        if x0s.shape[1] != nvar:
            x0s = np.empty((0, nvar))
        previous = set_threads(workers)
        try:
            t0 = time.perf_counter()
            kernels.solve_many(self.tree, self.codes, datas, self.limits, self.settings, x0s, seeds, x,
                               errors, success, evaluations)
            elapsed = time.perf_counter() - t0
        finally:
            set_threads(previous)
        position, angle = _worst_rows(errors)
        return BatchResult(q=self.full(x), position_error=position, orientation_error=angle, success=success,
                           nfev=evaluations, time_s=np.full(m, elapsed / m), total_time_s=elapsed, solver="goals",
                           robot=self.model.name, goal_errors=errors, goal_names=self.names)

    def solve_path(self, targets, q0=None, seed=None, max_step=None, **unknown) -> PathResult:
        _refuse(unknown, "solve_path", "q0, seed, max_step")
        datas = self.stacked_data(targets)
        m = len(datas)
        start = self.start(q0, "q0")
        seeds = _seeding.kernel_seeds(seed, m, 0).view(np.int64)
        bound = None if max_step is None else _validate.as_positive(max_step, "max_step")
        x = np.empty((m, len(self.limits[0])))
        errors = np.empty((m, len(self.goals), 2))
        success = np.empty(m, dtype=np.bool_)
        evaluations = np.empty(m, dtype=np.int64)
        t0 = time.perf_counter()
        kernels.solve_path(self.tree, self.codes, datas, self.limits, self.settings, start, seeds, x, errors,
                           success, evaluations)
        elapsed = time.perf_counter() - t0
        q = self.full(x)
        steps = joint_steps(self.model, q)  # (continuous joints' changes wrapped, as solve_path's)
        if len(start):
            steps[0] = joint_steps(self.model, np.vstack([self.full(start), q[0]]))[1]
        if bound is not None:
            success = success & (steps <= bound)
        failed = np.flatnonzero(~success)
        position, angle = _worst_rows(errors)
        return PathResult(q=q, position_error=position, orientation_error=angle, success=success, steps=steps,
                          max_step=float(steps.max()), failed_index=int(failed[0]) if failed.size else None,
                          time_s=elapsed, solver="goals", robot=self.model.name, goal_errors=errors,
                          goal_names=self.names)

    def fk(self, q) -> dict:
        """{link: (4, 4) pose [m]} of every link the goals name, at q (n,), in one compiled pass."""
        q = _validate.as_joint_vector(self.model, q, "q")
        packed = pack_tips(self.model, [(link, self._chain_of(link)) for link in self.links],
                           np.ones(self.model.dof, dtype=bool), q)
        return dict(zip(self.links, frames_of(packed, q)))

    def _chain_of(self, link):
        return self.model if link is None else link_chain(self.model, link)


_NO_HISTORY = np.empty(0)
_NO_HISTORY.setflags(write=False)
_NO_START = np.empty(0)  # (writable: numba would compile a second kernel for a read-only array)


def _refuse(unknown: dict, call: str, known: str) -> None:
    if unknown:
        raise InvalidInputError(f"{call} with goals takes {known}; not {', '.join(sorted(unknown))}")


def model_joint_types(model) -> np.ndarray:
    """(n,) 0 revolute, 1 prismatic, of a Robot's or a RobotTree's joints."""
    return model.joint_types if isinstance(model, RobotTree) else model.dof_types


def _worst_rows(errors: np.ndarray) -> tuple:
    """As _worst for errors (m, G, 2): ((m,), (m,) or None)."""
    with np.errstate(invalid="ignore"):
        pe = np.where(np.isnan(errors[..., 0]), 0.0, errors[..., 0]).max(axis=1)
        has_angle = ~np.isnan(errors[0, :, 1])
        ae = np.nanmax(errors[..., 1], axis=1) if has_angle.any() else None
    return pe, ae


def _unknown(what: str, name, names, prefix: str = "") -> str:
    import difflib

    near = difflib.get_close_matches(str(name), list(names), n=3, cutoff=0.0)
    return f"{prefix}unknown {what} {name!r}; nearest: {', '.join(map(repr, near))}"
