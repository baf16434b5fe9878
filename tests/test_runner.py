"""The experiment runner: the target protocol, worker-count independence, robot identity of a
study, and Ctrl-C / SIGTERM of `beekin study` (prompt stop, exit 130, stored runs kept, resume)."""

import json
import os
import pickle
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import beekin
from beekin.exceptions import InvalidInputError
from beekin.experiments.comparison import run_comparison
from beekin.experiments.grid import Grid
from beekin.experiments.runner import (Experiment, SolverSpec, draw_targets, make_tasks, robot_geometry_hash,
                                       run_experiment, run_seeds)
from beekin.experiments.study import run_study
from beekin.experiments.study_store import read_study

from test_dh_file import PUMA_TOML
from conftest import child_processes, stored_runs

SMALL = Grid("mabc", (("mr", (0.5, 0.9)),), (("mcn", 20),))


def test_run_seeds_are_numpys_spawned_children_whatever_the_indices():
    seeds = run_seeds(5, [0, 7, 3])
    for i, k in zip([0, 7, 3], seeds):
        assert k == np.random.SeedSequence(5).spawn(i + 1)[i].generate_state(1, np.uint64)[0]
    np.testing.assert_array_equal(run_seeds(5, np.arange(10))[[0, 7, 3]], seeds)


def test_targets_are_fk_of_the_runs_configurations(puma):
    seeds = run_seeds(2, np.arange(4))
    configs, targets = draw_targets(puma, seeds, tool=[0.0, 0.05, 0.1])
    for k, q, t in zip(seeds, configs, targets):
        expected = puma.lower + np.random.default_rng(int(k)).random(6) * (puma.upper - puma.lower)
        np.testing.assert_array_equal(q, expected)
        pose = beekin.fk(puma, q)
        np.testing.assert_allclose(t, pose[:3, :3] @ [0.0, 0.05, 0.1] + pose[:3, 3], rtol=0, atol=1e-15)


def test_run_experiment_in_process_reaches_its_targets_and_rejects_unknown_labels(puma):
    experiment = Experiment(puma, {"a": SolverSpec("mabc", {"mcn": 30}), "b": SolverSpec("pso", {})}, 3)
    got = []
    run_experiment(experiment, make_tasks([("a", 2), ("b", 2), ("a", 0)], 2), on_results=got.extend, workers=1)
    assert [(o.label, o.index) for o in got] == [("a", 2), ("b", 2), ("a", 0)]
    _, targets = draw_targets(puma, run_seeds(3, [2, 2, 0]))
    for o, t in zip(got, targets):
        np.testing.assert_array_equal(o.target, t)
        reached = beekin.fk(puma, o.result.q)[:3, 3]
        assert o.result.position_error == pytest.approx(np.linalg.norm(reached - t), abs=1e-15)
    with pytest.raises(InvalidInputError, match="label 'c'"):
        run_experiment(experiment, [[("c", 0)]], on_results=got.extend, workers=1)


def test_an_experiment_pickles_with_its_robot(puma):
    experiment = Experiment(puma, {"a": SolverSpec("mabc", {"mcn": 3})}, 1, (0, 0, 0.1), 1e-6)
    back = pickle.loads(pickle.dumps(experiment))
    assert back.key == experiment.key and robot_geometry_hash(back.robot) == robot_geometry_hash(puma)
    assert back.tool == (0.0, 0.0, 0.1) and back.tol == 1e-6 and back.solvers == experiment.solvers


def test_a_robot_file_compares_alike_on_one_and_two_workers(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text(PUMA_TOML)
    robot = beekin.load_robot(str(path))
    one = run_comparison(robot, solvers="mabc,hs", runs=4, seed=2, workers=1)
    two = run_comparison(str(path), solvers="mabc,hs", runs=4, seed=2, workers=2)
    for name in ("mabc", "hs"):
        np.testing.assert_array_equal(one.results[name].q, two.results[name].q)
        np.testing.assert_array_equal(one.results[name].nfev, two.results[name].nfev)
    # the solvers are not started from the target's own configuration (a seeding collision)
    assert np.all(one.results["hs"].position_error > 1e-12)


# ------------------------------------------------------------------------------------------
# Study identity: the robot's geometry, not only its name
# ------------------------------------------------------------------------------------------

def test_a_study_refuses_a_robot_of_the_same_name_with_other_geometry(tmp_path, capsys):
    from beekin.cli import main

    db = tmp_path / "s.db"
    run_study("puma560", SMALL, runs_per_set=1, seed=0, db=db, workers=1)
    other = tmp_path / "puma560.toml"  # named puma560, but joint 1 has other limits
    other.write_text(PUMA_TOML.replace('name = "puma_file"', 'name = "puma560"')
                     .replace("limits = [-160, 160]", "limits = [-90, 90]", 1))
    assert beekin.load_robot(str(other)).name == "puma560"
    with pytest.raises(InvalidInputError, match="named 'puma560' with another geometry.*refusing to mix"):
        run_study(str(other), SMALL, runs_per_set=2, seed=0, db=db, workers=1)
    grid = tmp_path / "g.toml"
    grid.write_text('[factors]\nmr = [0.5, 0.9]\n[fixed]\nmcn = 20\n')
    assert main(["study", str(other), "--grid", str(grid), "--db", str(db), "--workers", "1", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "another geometry" in err and err.count("\n") == 1
    assert len(read_study(db)[2]) == 2  # untouched
    # the same file, the same geometry: resumes its own study
    own = tmp_path / "own.db"
    run_study(str(other), SMALL, runs_per_set=1, seed=0, db=own, workers=1)
    again = run_study(str(other), SMALL, runs_per_set=2, seed=0, db=own, workers=1)
    assert (again.runs_skipped, again.runs_new) == (2, 2)


# ------------------------------------------------------------------------------------------
# Ctrl-C and SIGTERM of `beekin study` with two local workers
# ------------------------------------------------------------------------------------------

def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_interrupted_study_stops_at_once_keeps_its_runs_and_resumes(tmp_path, how):
    grid = tmp_path / "grid.toml"
    grid.write_text('solver = "mabc"\n[factors]\nmr = [0.3, 0.9]\n[fixed]\nmcn = 2000\n')
    db = tmp_path / "int.db"
    # 1000 runs of ~50 ms: some 25 s on two workers, far longer than the test waits
    base = [sys.executable, "-m", "beekin.cli", "study", "--grid", str(grid), "--seed", "4", "--db", str(db),
            "--workers", "2", "--no-progress", "--json"]
    proc = subprocess.Popen([*base, "--runs-per-set", "500"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while stored_runs(db) < 1 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, proc.communicate()[1]
        workers = child_processes(proc.pid)
        sent = time.monotonic()
        if how == "ctrl-c":
            os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
        else:
            os.kill(proc.pid, signal.SIGTERM)  # the owner only
        out, err = proc.communicate(timeout=30)
        elapsed = time.monotonic() - sent
        deadline = time.monotonic() + 5
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(w) for w in workers), "pool workers outlived the study"
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert proc.returncode == 130, err
    assert elapsed < 5, f"took {elapsed:.1f} s to stop"
    assert "interrupted" in err and "To resume: beekin study" in err and "Traceback" not in err
    assert out == ""
    stored = stored_runs(db)
    assert 1 <= stored < 1000
    before = read_study(db)[2].set_index(["set_index", "run_index"]).sort_index()

    # Resume (over the first 10 runs of each set, to keep the test short): only what is missing runs.
    within = int(((before.index.get_level_values("run_index")) < 10).sum())
    done = subprocess.run([*base, "--runs-per-set", "10"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == {"db": str(db), "sets": 2, "runs_total": 20, "runs_done": 20,
                                       "runs_skipped": within}
    after = read_study(db)[2].set_index(["set_index", "run_index"]).sort_index()
    assert len(after) == stored + 20 - within
    kept = after.loc[before.index]
    assert kept["finished_at"].equals(before["finished_at"]) and kept["time_s"].equals(before["time_s"])
