"""The closed form of a near-decomposable 6R arm: an arm within a tolerance of one a closed-form family
decomposes (a UR, PUMA or KUKA-like arm whose D-H parameters a factory calibration moved by a
fraction of a millimetre and of a degree) is solved through its nominal chain
(beekin.kinematics.decompose.near_decompose): every branch of the nominal chain in closed form, each
polished on the true chain by damped Newton steps in the same compiled call, repeats dropped,
every answer FK-checked on the true chain (beekin._kernels.nominal). The "analytic" solver takes
this route for such arms, and beekin.solve_all's spread search gives way to it (the spread search
fills in when a branch does not converge, see beekin.multi).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from .._kernels.analytic import MAX_BRANCHES
from .._kernels.analytic_batch import ROW_WIDTH, pack_geometry
from .._kernels.nominal import (NOMINAL_LIMIT, STAT_MERGED, STAT_NOMINAL, STAT_OUTSIDE, STAT_SINGULAR, STAT_UNCONVERGED, STATS,
                                nominal_many, nominal_pose, polished_branches)
from .._validate import MAX_POSITION
from ..exceptions import RobotModelError
from ..kinematics.decompose import NEAR_ANGLE_TOL, NEAR_LENGTH_TOL, NearDecomposition, decompose, near_decompose
from ..kinematics.decompose import turn_joints
from ..problem import robot_data

ROUTE = "nominal closed form, polished"  # what result.params["route"] and Solutions.route say
FILLED_ROUTE = ROUTE + "; spread search filled in"
CHECK_TOL = 1e-10  # [m and -] largest entry-wise FK residual of a returned solution (as the exact closed form)


@dataclass(frozen=True)
class PolishStats:
    """What one pose's nominal route did: nominal (branches of the nominal chain), unconverged (of
    them, polished on the true chain without converging), merged (converged onto a branch already
    kept: at a degenerate pose two nominal branches can share one true root), outside (converged
    outside the joint limits)."""

    nominal: int
    unconverged: int
    merged: int
    outside: int
    singular: bool

    @classmethod
    def of(cls, stats: np.ndarray) -> "PolishStats":
        s = stats.tolist()
        return cls(s[STAT_NOMINAL], s[STAT_UNCONVERGED], s[STAT_MERGED], s[STAT_OUTSIDE], bool(s[STAT_SINGULAR]))


_CHAINS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # robot -> {tolerances: chain or None}


def nominal_chain(robot, length_tol: float = NEAR_LENGTH_TOL, angle_tol: float = NEAR_ANGLE_TOL
                  ) -> NearDecomposition | None:
    """The nominal chain of a 6R arm without an exact decomposition that lies within length_tol [m]
    and angle_tol [rad] of one (near_decompose), or None: the arm decomposes exactly (the exact
    closed form applies), or no family fits within the tolerances, or both tolerances are 0.
    Found once per robot and tolerances."""
    per_robot = _CHAINS.get(robot)
    if per_robot is None:
        per_robot = _CHAINS[robot] = {}
    key = (length_tol, angle_tol)
    if key in per_robot:
        return per_robot[key]
    found = None
    if length_tol > 0.0 or angle_tol > 0.0:
        try:
            decompose(robot)
        except RobotModelError:
            try:
                found = near_decompose(robot, length_tol, angle_tol)
            except RobotModelError:
                pass
    per_robot[key] = found
    return found


@dataclass(frozen=True, eq=False)
class NominalGeometry:
    """The two flat geometry vectors of one robot and problem template (see _kernels.nominal):
    nominal, true (analytic_batch.GEOM_SIZE,) and reverse (the nominal chain read from the tool back)."""

    nominal: np.ndarray
    true: np.ndarray
    reverse: bool


SINGULAR_FACTOR = 5.0  # the route calls a pose degenerate within this many times the arm's deviation of a
# singularity of the nominal chain (measured: roots are lost up to about 2 deviations away, none at 7)


def _packed(robot, near: NearDecomposition, lower, upper, continuous, centre, point_tool, tip, pre, w_rot, w_posture,
            w_margin) -> NominalGeometry:
    d = near.nominal
    turn = turn_joints(robot)
    cont = np.asarray(continuous, dtype=bool)
    nc, nt = (cont[::-1], turn[::-1]) if d.reversed else (cont, turn)
    threshold = max(SINGULAR_FACTOR * near.deviation, 1e-9)
    nominal = pack_geometry(d.family, d.H, d.P, d.signs, d.rt0, np.full(6, -NOMINAL_LIMIT), np.full(6, NOMINAL_LIMIT),
                            np.ascontiguousarray(nc), np.ascontiguousarray(nt),
                            np.zeros(6), np.zeros(3), d.tip, d.pre, 0.0, threshold, threshold, 1e-9, MAX_POSITION)
    true = pack_geometry(d.family, d.H, d.P, d.signs, d.rt0, lower, upper, cont, turn, centre, point_tool, tip, pre,
                         w_rot, w_posture, w_margin, CHECK_TOL, MAX_POSITION)
    nominal.setflags(write=False)
    true.setflags(write=False)
    return NominalGeometry(nominal, true, bool(d.reversed))


_GEOMETRY: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def nominal_geometry(problem, near: NearDecomposition) -> NominalGeometry:
    """The NominalGeometry of `problem`'s robot (nominal chain `near`), tool point, objective
    weights and posture centre, built once per distinct set."""
    robot = problem.robot
    rec = problem.record
    sec = rec.secondary
    w_posture, w_margin = (0.0, 0.0) if sec is None else (float(sec.posture_weight), float(sec.limit_margin_weight))
    key = (id(near), rec.point_tool.tobytes(), float(rec.orientation_weight), w_posture, w_margin, rec.centre.tobytes())
    per_robot = _GEOMETRY.get(robot)
    if per_robot is None:
        per_robot = _GEOMETRY[robot] = {}
    found = per_robot.get(key)
    if found is None:
        found = _packed(robot, near, rec.lower, rec.upper, rec.continuous, rec.centre, rec.point_tool, rec.tip,
                        rec.pre, float(rec.orientation_weight), w_posture, w_margin)
        if len(per_robot) >= 64:
            per_robot.clear()
        per_robot[key] = (near, found)  # (near kept alive: its id is in the key)
        return found
    return found[1]


def solve_rows(geometry: NominalGeometry, position: np.ndarray, rotation: np.ndarray, ref: np.ndarray, mode: int):
    """One compiled call (_kernels.nominal.nominal_pose): (rows (MAX_BRANCHES, ROW_WIDTH), k,
    stats (STATS,) int64) for the target position (3,) [m], rotation (3, 3); mode and ref as
    analytic_batch.solve_pose."""
    rows = np.empty((MAX_BRANCHES, ROW_WIDTH))
    stats = np.zeros(STATS, dtype=np.int64)
    k = nominal_pose(geometry.nominal, geometry.true, geometry.reverse, position, rotation, ref, mode, rows, stats)
    return rows, k, stats


def solve_many_rows(geometry: NominalGeometry, positions: np.ndarray, rotations: np.ndarray, mode: int):
    """One compiled parallel call (_kernels.nominal.nominal_many) for m targets, positions (m, 3)
    [m], rotations (m, 3, 3), no reference: (rows (m, MAX_BRANCHES, ROW_WIDTH) for mode 1, (m, 1,
    ROW_WIDTH) for mode 0, counts (m,) int64, stats (m, STATS) int64), each target's as solve_rows
    gives them (its rows past its count, and all of a target without one, unwritten)."""
    m = len(positions)
    rows = np.empty((m, MAX_BRANCHES if mode == 1 else 1, ROW_WIDTH))
    counts = np.empty(m, dtype=np.int64)
    stats = np.zeros((m, STATS), dtype=np.int64)
    nominal_many(geometry.nominal, geometry.true, geometry.reverse, np.ascontiguousarray(positions, dtype=np.float64),
                 np.ascontiguousarray(rotations, dtype=np.float64), rows, counts, stats, mode)
    return rows, counts, stats


def fills_in(counts: np.ndarray, stats: np.ndarray) -> np.ndarray:
    """(m,) bool: the targets whose nominal rows (counts (m,), stats (m, STATS), as solve_many_rows
    gives them) are not solve_all's whole answer: a branch that did not converge, two merged, a pose
    near a singularity of the nominal chain, or no row (none found, or a target the compiled call
    refuses), where beekin.multi's _polished runs the spread search as well or answers otherwise."""
    return ((counts <= 0) | (stats[:, STAT_UNCONVERGED] > 0) | (stats[:, STAT_MERGED] > 0)
            | (stats[:, STAT_SINGULAR] > 0))


_POLISHED: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def polished_solutions(robot, T: np.ndarray, near: NearDecomposition) -> tuple[np.ndarray, PolishStats]:
    """Every polished branch (k, 6) [rad] of the flange pose T (4, 4) [m] of a near-decomposable
    robot (nominal chain `near`), within the limits (the 2 pi representative nearest the middle)
    and FK-checked on the true chain to CHECK_TOL, with what the polish did."""
    per_robot = _POLISHED.get(robot)
    if per_robot is None:
        per_robot = _POLISHED[robot] = {}
    found = per_robot.get(id(near))
    if found is None:
        data = robot_data(robot)
        lower, upper = data.lower, data.upper
        found = per_robot[id(near)] = (near, _packed(robot, near, lower, upper, robot.continuous, 0.5 * (lower + upper),
                                                     np.zeros(3), data.chain.tip, data.chain.pre, 0.0, 0.0, 0.0))
    geometry = found[1]
    out = np.empty((MAX_BRANCHES, 18))
    stats = np.zeros(STATS, dtype=np.int64)
    k = polished_branches(geometry.nominal, geometry.true, geometry.reverse, np.ascontiguousarray(T, dtype=np.float64),
                          out, stats)
    return out[:k, :6].copy(), PolishStats.of(stats)


def describe_tolerances(near: NearDecomposition) -> str:
    """'within 5 mm and 1 degree of <family>' for messages."""
    return (f"within {near.length_tol * 1e3:g} mm and {math.degrees(near.angle_tol):g} degrees of "
            f"{near.nominal.name}")
