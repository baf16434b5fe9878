"""Many targets at once: beekin.IK.solve_batch returns stacked arrays, parallel over cores, and gives the
same answers for the same seed whatever the number of workers (target i owns kernel seed i of
beekin._seeding)."""

from __future__ import annotations

import dataclasses
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import _cluster, _seeding, _validate
from ._kernels.threads import set_threads
from .exceptions import InvalidInputError
from .result import IKResult, table_row
from .targets import stacked_targets


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Stacked results of m solves.

    Attributes:
        q: (m, n) joint vectors [rad or m]; position_error: (m,) [m]; orientation_error: (m,) [rad]
        or None for position-only targets; success: (m,) bool; nfev: (m,) int; time_s: (m,) wall
        time of each solve [s]; total_time_s: wall time of the whole batch [s]; solver, robot: names;
        min_clearance: (m,) smallest signed distance [m] over the checked collision pairs at q (inf
        when no pair is checked), collision_free: (m,) bool, min_clearance >= the scene's margin
        (success needs it): both None without a scene or self-collision checks.
        goal_errors: (m, G, 2) for an IK of goals, each goal's errors (position-like [m], angular
        [rad], NaN where it has none; see beekin.goals.GoalReport), goal_names (G,): None otherwise.
    """

    q: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray | None
    success: np.ndarray
    nfev: np.ndarray
    time_s: np.ndarray
    total_time_s: float
    solver: str
    robot: str
    min_clearance: np.ndarray | None = None
    collision_free: np.ndarray | None = None
    goal_errors: np.ndarray | None = None
    goal_names: tuple | None = None

    def __len__(self) -> int:
        return len(self.success)

    def __getitem__(self, i: int) -> IKResult:
        """The IKResult of target i (see beekin.result.table_row: its q, errors, success, nfev,
        time and clearance; fun NaN, status converged or max_iterations)."""
        return table_row(self, i, self.nfev[i], self.time_s[i], "the target was not reached within the tolerances")

    def summary(self) -> dict:
        """count, success rate, error quantiles (50/90/99/max) and solves per second."""
        quantiles = {f"p{int(q * 100)}": float(np.quantile(self.position_error, q)) for q in (0.5, 0.9, 0.99)}
        out = {
            "robot": self.robot, "solver": self.solver, "count": len(self),
            "success_rate": float(np.mean(self.success)),
            "position_error": {**quantiles, "max": float(self.position_error.max())},
            "solves_per_second": float(len(self) / self.total_time_s) if self.total_time_s > 0 else float("inf"),
            "total_time_s": self.total_time_s,
        }
        if self.collision_free is not None:
            out["collision_free_rate"] = float(np.mean(self.collision_free)) if len(self) else 1.0
            finite = self.min_clearance[np.isfinite(self.min_clearance)]
            out["min_clearance"] = float(finite.min()) if finite.size else None
        if self.orientation_error is not None:
            out["orientation_error"] = {
                "p50": float(np.quantile(self.orientation_error, 0.5)),
                "max": float(self.orientation_error.max()),
            }
        return out


def run_batch(ik, positions=None, orientations=None, *, poses=None, rpy=None, rotvec=None,
              quat_order: str | None = None, seed=None, workers: int | None = None,
              progress: Callable[[int], None] | None = None, seed_offset: int = 0, scheduler=None,
              chunk_size: int | None = None, x0=None) -> BatchResult:
    """beekin.IK.solve_batch: m targets with the IK's robot, solver and options (see
    beekin.solve_batch)."""
    seed_offset = _seed_offset(seed_offset)
    positions, rotations = stacked_targets(positions, orientations, poses=poses, rpy=rpy, rotvec=rotvec,
                                           quat_order=quat_order)
    if progress is not None and not callable(progress):
        raise InvalidInputError(f"progress must be a callable or None; got {progress!r}")
    x0 = ik.start(x0)
    if scheduler is not None:
        return _solve_on_cluster(scheduler, chunk_size, ik, positions, rotations, seed, seed_offset, progress, x0)
    template = ik.problem_at(positions[0], None if rotations is None else rotations[0])
    workers = (os.cpu_count() or 1) if workers is None else _validate.as_count(workers, "workers", error=InvalidInputError)
    seeds = _seeding.kernel_seeds(seed, len(positions), seed_offset)  # target i: seeds[i], whichever route
    engine = ik.solver
    if engine.batches(template, x0):
        compiled = _solve_compiled(engine, template, positions, rotations, seeds, workers, progress, x0)
    else:
        compiled = _solve_per_target(engine, template, positions, rotations, seeds, workers, progress, x0)
    return with_clearance(compiled, template)


def with_clearance(result: BatchResult, template) -> BatchResult:
    """result with min_clearance and collision_free filled from the answers (one compiled loop over
    the rows, the same distances as beekin.solve reports) and success needing collision_free; the
    result itself when `template` (an IKProblem) checks no collisions."""
    if not template.checks_collisions:
        return result
    clearance = template.min_clearances(result.q)
    free = clearance >= template.record.collision.margin
    return dataclasses.replace(result, success=result.success & free, min_clearance=clearance, collision_free=free)


def _solve_compiled(engine, template, positions, rotations, seeds, workers, progress, x0=None) -> BatchResult:
    """The compiled batch (engine.batch_search, for a solver whose `batches` says it has one)."""
    m = len(positions)
    previous = set_threads(workers)
    try:  # one row first: the kernel compiled or loaded before the clock starts
        engine.batch_search(template, positions[:1], None if rotations is None else rotations[:1], seeds[:1], x0)
        chunk = m if progress is None else max(256, -(-m // 20))
        parts = []
        start = time.perf_counter()
        for lo in range(0, m, chunk):
            hi = min(m, lo + chunk)
            parts.append(engine.batch_search(template, positions[lo:hi],
                                             None if rotations is None else rotations[lo:hi], seeds[lo:hi], x0))
            if progress:
                progress(hi - lo)
        total = time.perf_counter() - start
    finally:
        set_threads(previous)
    q = np.concatenate([p[0] for p in parts])
    pos_err = np.concatenate([p[1] for p in parts])
    rot_err = None if rotations is None else np.concatenate([p[2] for p in parts])
    success = np.concatenate([p[3] for p in parts])
    nfev = np.concatenate([p[4] for p in parts])
    times = np.full(m, total / m)
    return BatchResult(q, pos_err, rot_err, success, nfev, times, total, engine.name, template.robot.name)


def _solve_per_target(engine, template, positions, rotations, seeds, workers, progress, x0=None) -> BatchResult:
    """One `solve_seeded` per target on a thread pool (solvers without a batch kernel); each target's
    problem is the template retargeted, so q_ref, weights, tool point and tolerances carry over."""
    robot = template.robot
    m, n = len(positions), robot.dof
    q = np.empty((m, n))
    pos_err = np.empty(m)
    rot_err = np.empty(m) if rotations is not None else None
    success = np.empty(m, dtype=bool)
    nfev = np.empty(m, dtype=np.int64)
    times = np.empty(m)
    engine.warm_up(template)  # compile / load the kernels before the clock starts

    def run_chunk(indices: np.ndarray) -> int:
        for i in indices:
            problem = template.aimed_at(positions[i], None if rotations is None else rotations[i])
            result = engine.solve_seeded(problem, int(seeds[i]), x0)
            q[i], pos_err[i], success[i], nfev[i], times[i] = (
                result.q, result.position_error, result.success, result.nfev, result.time_s)
            if rot_err is not None:
                rot_err[i] = result.orientation_error
        return len(indices)

    chunks = np.array_split(np.arange(m), max(1, min(m, workers * 8)))
    start = time.perf_counter()
    if workers == 1:
        for chunk in chunks:
            done = run_chunk(chunk)
            if progress:
                progress(done)
    else:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            for done in pool.map(run_chunk, chunks):
                if progress:
                    progress(done)
    total = time.perf_counter() - start
    return BatchResult(q, pos_err, rot_err, success, nfev, times, total, engine.name, robot.name)


def _seed_offset(value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise InvalidInputError(f"seed_offset must be an integer >= 0; got {value!r}")
    return int(value)


def connect_scheduler(address, timeout: float = 5.0):
    """A distributed.Client of the Dask scheduler at `address` (beekin._cluster.connect: an
    InvalidInputError within about `timeout` + 2 s when none answers there)."""
    return _cluster.connect(address, timeout, what="scheduler")


def _cluster_chunk(ik, positions, rotations, entropy, offset, x0):
    """One chunk on a Dask worker: the local batch with the chunk's seed offset (one thread, the
    workers being the parallelism). Returns the stacked arrays of its BatchResult."""
    r = run_batch(ik, positions, rotations, seed=entropy, seed_offset=offset, workers=1, x0=x0)
    return (r.q, r.position_error, r.orientation_error, r.success, r.nfev, r.time_s, r.solver, r.robot,
            r.min_clearance, r.collision_free)


def _solve_on_cluster(address, chunk_size, ik, positions, rotations, seed, seed_offset, progress, x0) -> BatchResult:
    """run_batch over a Dask cluster: validated here (the IK holds the options, checked when it was
    built), solved in chunks there (each worker gets the pickled IK), gathered in order."""
    entropy = _seeding.root_entropy(seed)  # one draw for a Generator or None: every chunk shares it
    m = len(positions)
    own = isinstance(address, str) or not callable(getattr(address, "submit", None))
    client = connect_scheduler(address) if own else address  # a Client given: used, left open
    try:
        if chunk_size is None:
            workers = max(1, len(client.scheduler_info().get("workers", {})))
            chunk_size = max(1, -(-m // (4 * workers)))
        chunk_size = _validate.as_count(chunk_size, "chunk_size", error=InvalidInputError)
        bounds = [(lo, min(m, lo + chunk_size)) for lo in range(0, m, chunk_size)]
        start = time.perf_counter()
        futures = [client.submit(_cluster_chunk, ik, positions[lo:hi], None if rotations is None else rotations[lo:hi],
                                 entropy, seed_offset + lo, x0, pure=False, retries=3) for lo, hi in bounds]
        chunk_of = {future.key: k for k, future in enumerate(futures)}
        parts = [None] * len(futures)
        for future, part in _cluster.completed(client, futures):
            k = chunk_of[future.key]
            parts[k] = part
            if progress:
                progress(bounds[k][1] - bounds[k][0])
        total = time.perf_counter() - start
    finally:
        if own:
            client.close()
    q, pos_err, rot_err, success, nfev, times, clearance, free = (
        None if parts[0][k] is None else np.concatenate([p[k] for p in parts]) for k in (0, 1, 2, 3, 4, 5, 8, 9))
    return BatchResult(q, pos_err, rot_err, success, nfev, times, total, parts[0][6], parts[0][7], clearance, free)
