"""The one experiment runner behind the comparison (Table 4) and the parameter study (Table 2).

Target protocol (the paper's), for an experiment seed ``seed`` (an int >= 0):

    k_i      = beekin._seeding.kernel_seeds(seed, i + 1)[i]          run i's 64-bit seed
    q_i      = lower + default_rng(k_i).random(n) * (upper - lower)   (n,) configuration [rad or m]
    target_i = R(q_i) @ tool + p(q_i)                                (3,) the tool point by FK [m]

and the solver of run i is seeded as ``beekin.solve(target_i, seed=k_i)`` seeds its only target:
``solve_seeded(problem, kernel_seed(k_i))``. (Not with k_i itself: a solver drawing its first
candidates from default_rng(k_i) would start at q_i, the answer.) Run i depends on (seed, i) and
the solver's parameters only, never on the worker count, the scheduler, the chunking or the order
of work, so the results are the same however they are computed.

Execution: :func:`run_experiment` sends tasks (lists of ``(label, run index)``; a label names one
solver configuration of the :class:`Experiment`) to this process (``workers=1``), to local worker
processes, or to a Dask scheduler. Every worker builds the solvers once and calls each one's public
``warm_up(problem)`` before its first timed run. Results come back task by task through
``on_results``, in the order they finish. On Ctrl-C (KeyboardInterrupt) or SIGTERM the pending
work is cancelled, the local workers are terminated at once, and KeyboardInterrupt propagates:
whatever ``on_results`` stored stays stored.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import pickle
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from .. import _cluster
from .._seeding import check_seed, kernel_seed, kernel_seeds
from ..exceptions import InvalidInputError
from ..kinematics import fk_batch
from ..problem import IKProblem, as_vector3
from ..result import IKResult
from ..robot import Robot
from ..solvers import get_solver

__all__ = [
    "PROTOCOL", "SolverSpec", "Experiment", "RunOutcome", "run_seeds", "draw_targets", "make_tasks",
    "connect_scheduler", "run_experiment", "robot_geometry_hash", "chunk_size",
]

# Names the target protocol above; stored with a study (a database made under another refuses to mix).
PROTOCOL = "fk-uniform-within-limits/kernel_seeds(seed)[run]/v2"

Task = Sequence[tuple[str, int]]


@dataclass(frozen=True)
class SolverSpec:
    """One solver configuration: registry name and its parameters (a plain mapping)."""

    name: str
    params: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def build(self):
        return get_solver(self.name)(dict(self.params))


def robot_geometry_hash(robot: Robot) -> str:
    """sha256 (hex) of what decides a robot's kinematics: pre (n,4,4), post, base, tool (4,4) [m],
    joint_types (n,), lower, upper (n,) [rad or m], continuous (n,), as float64 / int64 bytes."""
    h = hashlib.sha256()
    for name in ("pre", "post", "base", "tool", "lower", "upper"):
        h.update(name.encode())
        h.update(np.ascontiguousarray(getattr(robot, name), dtype=np.float64).tobytes())
    for name in ("joint_types", "continuous"):
        h.update(name.encode())
        h.update(np.ascontiguousarray(getattr(robot, name), dtype=np.int64).tobytes())
    if robot.coupling is not None:  # mimic joints (absent: the hash is as before)
        c = robot.coupling
        h.update(b"coupling")
        h.update(np.ascontiguousarray(c.source, dtype=np.int64).tobytes())
        h.update(np.ascontiguousarray(np.r_[c.multiplier, c.offset], dtype=np.float64).tobytes())
    return h.hexdigest()


@dataclass(frozen=True, eq=False)
class Experiment:
    """What every run of an experiment shares.

    Attributes:
        robot: the Robot (sent to workers field by field).
        solvers: label -> SolverSpec; a task's runs name their solver by label.
        seed: the experiment seed (int >= 0); run i is seeded by kernel_seeds(seed, i + 1)[i].
        tool: (3,) tool point in the tool frame [m], or None for the flange origin.
        tol: the problems' position tolerance [m] (None: IKProblem's default).
    """

    robot: Robot
    solvers: Mapping[str, SolverSpec]
    seed: int
    tool: tuple[float, float, float] | None = None
    tol: float | None = None

    def __post_init__(self) -> None:
        check_seed(self.seed)
        if not isinstance(self.seed, (int, np.integer)):
            raise InvalidInputError(f"an experiment seed must be a non-negative integer; got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "solvers", dict(self.solvers))
        if self.tool is not None:
            object.__setattr__(self, "tool", tuple(as_vector3(self.tool, "tool point").tolist()))

    def __reduce__(self):
        return _rebuild_experiment, (self.robot, self.solvers, self.seed, self.tool, self.tol)  # (not the cached key)

    @property
    def key(self) -> str:
        """A digest of the whole experiment (a worker's cache key)."""
        cached = self.__dict__.get("_key")
        if cached is None:
            payload = pickle.dumps((robot_geometry_hash(self.robot), self.robot.name,
                                    sorted((k, v.name, sorted(v.params.items())) for k, v in self.solvers.items()),
                                    self.seed, self.tool, self.tol))
            cached = hashlib.sha256(payload).hexdigest()
            object.__setattr__(self, "_key", cached)
        return cached

    def problem(self, position) -> IKProblem:
        """The experiment's IKProblem for a target position (3,) [m]."""
        options = {} if self.tol is None else {"tol": self.tol}
        return IKProblem.create(self.robot, position, tool=self.tool, **options)


def _rebuild_experiment(robot, solvers, seed, tool, tol) -> Experiment:
    return Experiment(robot, solvers, seed, tool, tol)


@dataclass(frozen=True, eq=False)
class RunOutcome:
    """One finished run: its solver label, run index, run seed k_i (a 64-bit int), target (3,) [m]
    and the solver's IKResult."""

    label: str
    index: int
    seed: int
    target: np.ndarray
    result: IKResult


def run_seeds(seed: int, indices) -> np.ndarray:
    """(k,) uint64 kernel seeds of the runs `indices` (k,) of an experiment with this seed."""
    indices = np.asarray(indices, dtype=np.int64).reshape(-1)
    if indices.size == 0:
        return np.empty(0, dtype=np.uint64)
    if indices.min() < 0:
        raise InvalidInputError("run indices must be >= 0")
    lo, hi = int(indices.min()), int(indices.max())
    return kernel_seeds(seed, hi - lo + 1, start=lo)[indices - lo]


def draw_targets(robot: Robot, seeds, tool=None) -> tuple[np.ndarray, np.ndarray]:
    """Configurations (k, n) [rad or m], uniform within the limits, from default_rng(seeds[j]), and
    their targets (k, 3) [m]: the tool point (3,) [m] (default 0) carried by FK of each."""
    seeds = np.asarray(seeds, dtype=np.uint64).reshape(-1)
    lower, upper = np.asarray(robot.lower, float), np.asarray(robot.upper, float)
    configs = np.empty((len(seeds), robot.dof))
    for j, k in enumerate(seeds):
        configs[j] = lower + np.random.default_rng(int(k)).random(robot.dof) * (upper - lower)
    if len(seeds) == 0:
        return configs, np.empty((0, 3))
    poses = fk_batch(robot, configs)
    point = np.zeros(3) if tool is None else np.asarray(tool, float)
    return configs, poses[:, :3, :3] @ point + poses[:, :3, 3]


def make_tasks(items: Iterable[tuple[str, int]], size: int) -> list[list[tuple[str, int]]]:
    """Consecutive groups of at most `size` (label, run index) pairs, in the given order."""
    items = list(items)
    size = max(1, int(size))
    return [items[a:a + size] for a in range(0, len(items), size)]


# --------------------------------------------------------------------------------------------
# Worker side
# --------------------------------------------------------------------------------------------

def _solve(solver, problem: IKProblem, seed: int) -> IKResult:
    """The solver's answer from a ready 64-bit kernel seed."""
    return solver.solve_seeded(problem, seed)


class _Worker:
    """The solvers of one experiment in one process, warmed up before any run is timed."""

    def __init__(self, experiment: Experiment) -> None:
        self.experiment = experiment
        robot = experiment.robot
        self.solvers = {label: spec.build() for label, spec in experiment.solvers.items()}
        middle = fk_batch(robot, (0.5 * (robot.lower + robot.upper))[None, :])[0, :3, 3]
        self.template = experiment.problem(middle)
        for solver in self.solvers.values():
            solver.warm_up(self.template)
        self.template.errors(self.template.lower)  # the objective's own kernels

    def run(self, task: Sequence[tuple[str, int, int]]) -> list[RunOutcome]:
        seeds = np.array([k for _, _, k in task], dtype=np.uint64)
        _, targets = draw_targets(self.experiment.robot, seeds, self.experiment.tool)
        out = []
        for (label, index, k), target in zip(task, targets):
            problem = dataclasses.replace(self.template, position=target)
            result = _solve(self.solvers[label], problem, kernel_seed(int(k)))
            out.append(RunOutcome(label, int(index), int(k), target, result))
        return out


_POOL_WORKER: list[_Worker] = []


def _exit_with_parent(parent: int) -> None:
    """Daemon thread of a pool worker: exit when the owning process is gone (after `kill -9` of the
    owner the workers would otherwise block on the task queue forever)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="beekin-parent-watch").start()


def _init_pool_worker(parent: int, experiment: Experiment) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the owner handles Ctrl-C and terminates us
    _exit_with_parent(parent)
    _POOL_WORKER[:] = [_Worker(experiment)]


def _pool_task(task) -> list[RunOutcome]:
    return _POOL_WORKER[0].run(task)


_DASK_WORKERS: dict[str, _Worker] = {}
_DASK_LOCK = threading.Lock()


def _dask_task(experiment: Experiment, task) -> list[RunOutcome]:
    with _DASK_LOCK:  # threads of one Dask worker share one warmed-up set of solvers
        worker = _DASK_WORKERS.get(experiment.key)
        if worker is None:
            worker = _DASK_WORKERS[experiment.key] = _Worker(experiment)
    return worker.run(task)


# --------------------------------------------------------------------------------------------
# Owner side
# --------------------------------------------------------------------------------------------

def connect_scheduler(address: str, timeout: float = 5.0):
    """A distributed.Client of the Dask scheduler at tcp://HOST:PORT; InvalidInputError when
    distributed is missing or no Dask scheduler answers there within about `timeout` seconds
    (:func:`beekin._cluster.connect`)."""
    try:
        return _cluster.connect(address, timeout, what="--scheduler")
    except InvalidInputError as exc:
        raise InvalidInputError(f"{exc}; nothing was computed, the database and outputs were not touched") from None


@contextmanager
def _sigterm_as_interrupt():
    """While inside: SIGTERM raises KeyboardInterrupt in the main thread (so it stops like Ctrl-C)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _abort_pool(pool: ProcessPoolExecutor, futures) -> None:
    """Cancel what has not started, stop the pool without waiting, and terminate its workers."""
    # (shutdown() forgets these; ProcessPoolExecutor has no public way to stop running work before 3.14)
    processes = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)
    for future in futures:
        future.cancel()
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        try:
            process.terminate()
        except (OSError, ValueError):
            pass
    deadline = time.monotonic() + 2.0
    for process in processes:
        process.join(max(0.0, deadline - time.monotonic()))
        if process.is_alive():
            process.kill()
    # Let the pool's manager thread see its dead workers and close its pipes now: left running, it
    # races the interpreter's exit hook of concurrent.futures (an "OSError: Bad file descriptor").
    if manager is not None:
        manager.join(2.0)


def run_experiment(experiment: Experiment, tasks: Sequence[Task], *,
                   on_results: Callable[[list[RunOutcome]], None], workers: int | None = None,
                   scheduler=None, progress: Callable[[int, int], None] | None = None,
                   no_worker_s: float | None = None) -> None:
    """Run `tasks` (each a list of (label, run index)) and hand each finished task's outcomes to
    on_results(list of RunOutcome), in finishing order, in this process.

    Args:
        workers: local worker processes (default os.cpu_count(); 1, or a single task: this process).
        scheduler: a distributed.Client or a scheduler address; the tasks go there instead.
        progress: progress(done, total) in runs, after each finished task.
        no_worker_s: on Dask, seconds without any worker (with work pending) before giving up with
            ClusterError (default beekin._cluster.NO_WORKER_S); what on_results got is kept.

    On KeyboardInterrupt or SIGTERM the work not yet started is cancelled, local workers are
    terminated (within ~2 s) and KeyboardInterrupt is raised; what on_results got is kept.
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer))
                                or workers < 1):
        raise InvalidInputError(f"workers must be an integer >= 1; got {workers!r}")
    for task in tasks:
        for label, _ in task:
            if label not in experiment.solvers:
                raise InvalidInputError(f"task names solver label {label!r}, not one of the experiment's")
    all_indices = [i for task in tasks for _, i in task]
    lo = min(all_indices, default=0)
    seeds = run_seeds(experiment.seed, np.arange(lo, max(all_indices, default=-1) + 1))
    seeded = [[(label, int(i), int(seeds[i - lo])) for label, i in task] for task in tasks if task]
    total = sum(len(task) for task in seeded)
    done = 0

    def finished(outcomes: list[RunOutcome]) -> None:
        nonlocal done
        on_results(outcomes)
        done += len(outcomes)
        if progress is not None:
            progress(done, total)

    if not seeded:
        return
    if scheduler is not None:
        _run_dask(experiment, seeded, scheduler, finished, no_worker_s)
        return
    n = min(int(workers or os.cpu_count() or 1), len(seeded))
    with _sigterm_as_interrupt():
        if n == 1:
            worker = _Worker(experiment)
            for task in seeded:
                finished(worker.run(task))
            return
        pool = ProcessPoolExecutor(n, mp_context=get_context("spawn"), initializer=_init_pool_worker,
                                   initargs=(os.getpid(), experiment))
        futures = []
        try:
            futures = [pool.submit(_pool_task, task) for task in seeded]
            for future in as_completed(futures):
                finished(future.result())
        except BaseException:
            _abort_pool(pool, futures)
            raise
        pool.shutdown(wait=True)


def _run_dask(experiment: Experiment, tasks, scheduler, finished, no_worker_s) -> None:
    client = connect_scheduler(scheduler) if isinstance(scheduler, str) else scheduler
    futures = []
    try:
        with _sigterm_as_interrupt():
            futures = [client.submit(_dask_task, experiment, task, pure=False) for task in tasks]
            for _, outcomes in _cluster.completed(client, futures, no_worker_s=no_worker_s):
                finished(outcomes)
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        if client is not scheduler:
            client.close()


def chunk_size(runs: int, workers: int, most: int = 50) -> int:
    """A task size: about four tasks per worker, between 1 and `most` runs."""
    return max(1, min(most, math.ceil(runs / (4 * max(1, workers)))))
