"""The paper's comparison (Table 4): several solvers on the same random targets, at equal budgets.

Run r of every solver is run r of the experiment runner's protocol (runner.py): its configuration
from default_rng(k_r), its solver from the kernel seed k_r = kernel_seeds(seed, r + 1)[r], so
the results do not depend on how the runs are spread over worker processes.
"""

from __future__ import annotations

import csv
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..exceptions import InvalidInputError
from ..problem import as_vector3
from ..robot import Robot, load_robot
from ..solvers.base import Solver, get_solver
from ..solvers.budget import mabc_budget
from ..solvers.modified_abc import ModifiedABC
from .runner import (Experiment, RunOutcome, SolverSpec, chunk_size, connect_scheduler, draw_targets, run_experiment,
                     run_seeds)

DEFAULT_SOLVERS = ("mabc", "abc", "pso", "hs", "ga")
SUCCESS_TOL = 1e-6  # [m] the success threshold of the summary

# Table 4 of the paper (mean position error [m], mean solution time [s], MATLAB); the PSO and HS
# figures are quoted by the paper from its reference 24, not rerun on its targets.
PAPER_TABLE4 = {
    "mabc": {"mean_error": 6.31059e-13, "mean_time_s": 0.028618442},
    "pso": {"mean_error": 3.32e-08, "mean_time_s": 0.0361},
    "hs": {"mean_error": 2.43e-04, "mean_time_s": 0.376},
}

SUMMARY_KEYS = ("mean_error", "median_error", "std_error", "max_error", "success_rate", "mean_time_s",
                "median_time_s", "mean_nfev")


def parse_solver_list(text: str | Sequence[str]) -> tuple[str, ...]:
    """'mabc,abc' or a sequence -> validated names (unknown names raise, listing the valid ones)."""
    names = [s.strip() for s in text.split(",")] if isinstance(text, str) else [str(s).strip() for s in text]
    names = [n for n in names if n]
    if not names:
        raise InvalidInputError("no solver given; pass a comma-separated list such as mabc,pso")
    for name in names:
        cls = get_solver(name)
        if cls().nominal_budget() is None:
            raise InvalidInputError(f"solver {name!r} has no evaluation budget (a closed form); the comparison "
                                    "measures searches by FK evaluations: leave it out")
    if len(set(names)) != len(names):
        raise InvalidInputError(f"solver list {','.join(names)!r} names a solver twice")
    return tuple(names)


def nominal_budget(solver: Solver) -> int:
    """The FK evaluations a solver is set to make (scouts of the bee colonies aside)."""
    return solver.nominal_budget()


def evaluation_axis(solver: Solver, nit: int, nfev: int) -> np.ndarray:
    """(nit,) evaluations made by the end of each cycle of a finished run."""
    return solver.evaluation_axis(nit, nfev)


def make_solvers(names: Sequence[str], budget: str = "same", mabc_params: dict | None = None) -> dict[str, Solver]:
    """Solver instances: with budget 'same' every solver other than mabc gets max_nfev = the
    modified ABC's nominal evaluations; with 'own' each uses its defaults."""
    if budget not in ("same", "own"):
        raise InvalidInputError(f"budget must be 'same' or 'own'; got {budget!r}")
    reference = ModifiedABC(mabc_params or {})
    solvers = {}
    for name in names:
        cls = get_solver(name)
        if name == "mabc":
            solvers[name] = reference
        elif budget == "same" and "max_nfev" in cls.Params.names():
            solvers[name] = cls(max_nfev=mabc_budget(reference.params))
        else:
            solvers[name] = cls()
    return solvers


def draw_runs(robot: Robot, runs: int, seed: int, tool=None):
    """Targets and seeds of runs 0 .. runs - 1 (runner.py's protocol): configs (runs, n) [rad]
    uniform within the limits, targets (runs, 3) [m] = the tool point (3,) [m] carried by FK of
    each, kernel seeds (runs,) uint64."""
    seeds = run_seeds(seed, np.arange(runs))
    configs, targets = draw_targets(robot, seeds, tool)
    return configs, targets, seeds


def _curve_on_grid(axis: np.ndarray, history: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Best-so-far (step function over evaluations) sampled at grid (G,); NaN before the first cycle."""
    idx = np.searchsorted(axis, grid, side="right") - 1
    out = np.where(idx >= 0, history[np.clip(idx, 0, len(history) - 1)], np.nan)
    return out


# --- the comparison ----------------------------------------------------------------------------


@dataclass
class SolverRuns:
    """Per-solver outcome: q (runs, n) [rad], position_error (runs,) [m], time_s (runs,) [s],
    nfev (runs,), curves (runs, G) best cost [m] at the grid's evaluation counts."""

    q: np.ndarray
    position_error: np.ndarray
    time_s: np.ndarray
    nfev: np.ndarray
    curves: np.ndarray


@dataclass
class Comparison:
    """The whole comparison: targets (runs, 3) [m], seeds (runs,), grid (G,) evaluation counts."""

    robot: str
    runs: int
    seed: int
    budget: str
    tool: list
    targets: np.ndarray
    seeds: np.ndarray
    grid: np.ndarray
    params: dict
    results: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """The summary.json object."""
        solvers = {}
        for name, res in self.results.items():
            solvers[name] = summarise(res.position_error, res.time_s, res.nfev)
        return {"robot": self.robot, "runs": self.runs, "seed": self.seed, "budget": self.budget,
                "tool": self.tool, "success_tol": SUCCESS_TOL, "solvers": solvers, "params": self.params,
                "paper_table4": PAPER_TABLE4}


def summarise(errors, times, nfevs) -> dict:
    """Mean / median / sample std (ddof 1) / max error [m], success rate at 1e-6 m, mean and median
    time [s], mean nfev of one solver's runs."""
    errors, times = np.asarray(errors, float), np.asarray(times, float)
    return {
        "mean_error": float(np.mean(errors)),
        "median_error": float(np.median(errors)),
        "std_error": float(np.std(errors, ddof=1)) if len(errors) > 1 else 0.0,
        "max_error": float(np.max(errors)),
        "success_rate": float(np.mean(errors <= SUCCESS_TOL)),
        "mean_time_s": float(np.mean(times)),
        "median_time_s": float(np.median(times)),
        "mean_nfev": float(np.mean(nfevs)),
    }


def check_output_dir(out) -> Path:
    """Create `out` if needed and prove it writable; raises InvalidInputError otherwise."""
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".beekin-write-test-"):
            pass
    except OSError as exc:
        raise InvalidInputError(f"output folder {str(path)!r} cannot be written ({exc.strerror or exc}); "
                                "choose a writable --out folder") from None
    return path


def run_comparison(robot="puma560", *, solvers: Sequence[str] | str = DEFAULT_SOLVERS, runs: int = 1000,
                   seed: int = 0, budget: str = "same", tool=None, workers: int | None = None,
                   grid_points: int = 100, progress: Callable[[int], None] | None = None,
                   scheduler: str | None = None) -> Comparison:
    """Run every solver on the same `runs` targets. `robot`: a built-in name, a robot file or a
    Robot; workers None = all cores; scheduler "tcp://HOST:PORT": the runs go to that Dask cluster
    instead (the same results); progress(k) is called as k more runs finish. Ctrl-C or SIGTERM
    stops the workers and raises KeyboardInterrupt, a cluster left without workers raises
    beekin.exceptions.ClusterError (nothing is kept either way)."""
    names = parse_solver_list(solvers)
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs <= 0:
        raise InvalidInputError(f"runs must be a positive integer; got {runs!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInputError(f"seed must be a non-negative integer; got {seed!r}")
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InvalidInputError(f"workers must be an integer >= 1; got {workers!r}")
    robot_obj = load_robot(robot)
    tool_list = [0.0, 0.0, 0.0] if tool is None else as_vector3(tool, "tool point").tolist()
    built = make_solvers(names, budget)
    specs = {name: s.params.to_dict() for name, s in built.items()}
    top = max(nominal_budget(s) for s in built.values())
    grid = np.unique(np.round(np.linspace(1, top, grid_points)).astype(np.int64)).astype(float)
    _, targets, seeds = draw_runs(robot_obj, runs, seed, tool_list)

    comp = Comparison(robot_obj.name, int(runs), int(seed), budget, tool_list, targets, seeds, grid, specs)
    buffers = {name: SolverRuns(np.empty((runs, robot_obj.dof)), np.empty(runs), np.empty(runs),
                                np.empty(runs, dtype=np.int64), np.empty((runs, len(grid)))) for name in names}
    experiment = Experiment(robot_obj, {name: SolverSpec(name, specs[name]) for name in names}, int(seed),
                            tuple(tool_list), SUCCESS_TOL)
    chunk = chunk_size(runs, int(workers))
    # chunk-major order: the solvers take turns, so machine load falls on all of them alike
    tasks = [[(name, i) for i in range(a, min(a + chunk, runs))] for a in range(0, runs, chunk) for name in names]

    def store(outcomes: list[RunOutcome]) -> None:
        for o in outcomes:
            b, res, r = buffers[o.label], o.result, o.index
            b.q[r], b.position_error[r], b.time_s[r], b.nfev[r] = res.q, res.position_error, res.time_s, res.nfev
            axis = evaluation_axis(built[o.label], res.nit, res.nfev)
            b.curves[r] = _curve_on_grid(axis, res.history, grid)
        if progress is not None:
            progress(len(outcomes))

    client = connect_scheduler(scheduler) if scheduler is not None else None  # before any work
    try:
        run_experiment(experiment, tasks, on_results=store, workers=int(workers), scheduler=client)
    finally:
        if client is not None:
            client.close()
    comp.results = buffers
    return comp


def write_results_csv(comp: Comparison, path) -> None:
    """results.csv: one row per (solver, run): solver, run, seed, target_x/y/z [m], q_1..q_n [rad],
    position_error [m], time_s [s], nfev. Floats are written with repr (round-trip exact)."""
    from .._files import atomic_path

    n = next(iter(comp.results.values())).q.shape[1]
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["solver", "run", "seed", "target_x", "target_y", "target_z",
                    *[f"q_{j + 1}" for j in range(n)], "position_error", "time_s", "nfev"])
        for name, res in comp.results.items():
            for r in range(comp.runs):
                w.writerow([name, r, int(comp.seeds[r]), *map(repr, map(float, comp.targets[r])),
                            *map(repr, map(float, res.q[r])), repr(float(res.position_error[r])),
                            repr(float(res.time_s[r])), int(res.nfev[r])])


def write_outputs(comp: Comparison, out) -> dict[str, Path]:
    """Write results.csv, summary.json, errors.png and convergence.png into `out`; returns the paths."""
    from ..plotting.comparison import plot_convergence, plot_errors

    out = check_output_dir(out)
    paths = {"results": out / "results.csv", "summary": out / "summary.json",
             "errors": out / "errors.png", "convergence": out / "convergence.png"}
    write_results_csv(comp, paths["results"])
    from .._files import atomic_path

    with atomic_path(paths["summary"]) as tmp, open(tmp, "w") as fh:
        json.dump(comp.summary(), fh, indent=2)
        fh.write("\n")
    plot_errors(comp, paths["errors"])
    plot_convergence(comp, paths["convergence"])
    return paths
