"""The parameter study: grid, seeds, SQLite store, resume after kill -9, local vs Dask, bad input."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

import beekin
from beekin.cli import main
from beekin.exceptions import InvalidInputError, InvalidParameterError
from beekin.experiments.study import Grid, load_grid, paper_grid, run_one, run_seed, run_study
from beekin.experiments.study_store import read_study
from conftest import child_processes, stored_runs

SMALL = Grid("mabc", (("np", (10, 20)), ("mr", (0.5, 0.9))), (("mcn", 20),))
COLS = ["set_index", "run_index", "seed", "target_x", "target_y", "target_z", "position_error", "nfev", "nit"]


def _rows(db):
    return read_study(db)[2][COLS]


def test_paper_grid_is_the_papers_560_sets():
    grid = paper_grid()
    assert len(grid) == 560 and len(grid.sets()) == 560
    assert dict(grid.factors) == {"np": (10, 16, 20, 26, 30), "mcn": (50, 100, 150, 200),
                                  "limit": (40, 60, 80, 100), "mr": (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)}
    assert grid.sets()[0] == {"np": 10, "mcn": 50, "limit": 40, "mr": 0.3}
    assert grid.sets()[-1] == {"np": 30, "mcn": 200, "limit": 100, "mr": 0.9}
    assert len({tuple(s.values()) for s in grid.sets()}) == 560


def test_run_seed_is_the_runners_seed_of_run_r_times_sets_plus_s():
    for s, r, n_sets in [(0, 0, 1), (3, 7, 560), (559, 9, 560)]:
        i = r * n_sets + s  # numpy's own SeedSequence as the reference of beekin._seeding
        child = np.random.SeedSequence(42).spawn(i + 1)[i]
        assert run_seed(42, s, r, n_sets) == int(child.generate_state(1, np.uint64)[0])
    seeds = {run_seed(1, s, r, 50) for s in range(50) for r in range(10)}
    assert len(seeds) == 500 and run_seed(1, 0, 0, 50) != run_seed(2, 0, 0, 50)


def test_run_one_target_is_fk_of_a_configuration_within_limits(puma):
    seed = run_seed(0, 2, 3, 4)
    row = run_one("puma560", "mabc", {"mcn": 10}, seed)
    rng = np.random.default_rng(seed)
    q = puma.lower + rng.random(6) * (puma.upper - puma.lower)
    assert np.all((q >= puma.lower) & (q <= puma.upper))
    np.testing.assert_allclose(row[1:4], beekin.fk(puma, q)[:3, 3], rtol=0, atol=1e-15)
    assert row[0] == seed and row[7] == 10  # nit = mcn cycles
    assert row[4] > 1e-15  # the solver is not seeded with the configuration's own stream
    again = run_one("puma560", "mabc", {"mcn": 10}, seed)
    assert again[:5] == row[:5] and again[6:] == row[6:]  # identical except the time


def test_results_do_not_depend_on_worker_count(tmp_path):
    one = run_study("puma560", SMALL, runs_per_set=3, seed=7, db=tmp_path / "a.db", workers=1)
    two = run_study("puma560", SMALL, runs_per_set=3, seed=7, db=tmp_path / "b.db", workers=2, chunk_size=2)
    assert one.runs_done == two.runs_done == 12
    a, b = _rows(tmp_path / "a.db"), _rows(tmp_path / "b.db")
    assert a.equals(b)


def test_rerun_skips_finished_runs_and_extends(tmp_path):
    db = tmp_path / "s.db"
    first = run_study("puma560", SMALL, runs_per_set=2, seed=3, db=db, workers=1)
    assert (first.runs_done, first.runs_skipped) == (8, 0)
    again = run_study("puma560", SMALL, runs_per_set=2, seed=3, db=db, workers=1)
    assert (again.runs_done, again.runs_skipped, again.runs_new) == (8, 8, 0)
    more = run_study("puma560", SMALL, runs_per_set=3, seed=3, db=db, workers=1)
    assert (more.runs_done, more.runs_skipped, more.runs_new) == (12, 8, 4)
    fresh = tmp_path / "f.db"
    run_study("puma560", SMALL, runs_per_set=3, seed=3, db=fresh, workers=1)
    assert _rows(db).equals(_rows(fresh))


def test_refuses_to_mix_another_seed_grid_or_robot(tmp_path):
    db = tmp_path / "s.db"
    run_study("puma560", SMALL, runs_per_set=1, seed=3, db=db, workers=1)
    with pytest.raises(InvalidInputError, match="seed.*refusing to mix.*another --db"):
        run_study("puma560", SMALL, runs_per_set=1, seed=4, db=db, workers=1)
    other = Grid("mabc", (("np", (10, 30)),))
    with pytest.raises(InvalidInputError, match="grid.*refusing to mix"):
        run_study("puma560", other, runs_per_set=1, seed=3, db=db, workers=1)
    assert len(_rows(db)) == 4


# ------------------------------------------------------------------------------------------
# kill -9 in the middle of a study, then resume
# ------------------------------------------------------------------------------------------

def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def test_resume_after_sigkill_loses_and_repeats_nothing(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text('solver = "mabc"\n[factors]\nmr = [0.3, 0.5, 0.7, 0.9]\n[fixed]\nmcn = 300\n')
    db = tmp_path / "kill.db"
    cmd = [sys.executable, "-m", "beekin.cli", "study", "--grid", str(grid), "--runs-per-set", "100",
           "--seed", "11", "--db", str(db), "--workers", "2", "--no-progress", "--json"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 120
    while stored_runs(db) < 20 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    workers = child_processes(proc.pid)
    assert workers or not os.path.exists(f"/proc/{proc.pid}/task/{proc.pid}/children"), "no pool workers seen"
    os.kill(proc.pid, signal.SIGKILL)  # kill -9 of the owner only
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the study finished before it could be killed"
    try:  # its orphaned pool workers notice and exit on their own
        deadline = time.monotonic() + 10
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(w) for w in workers)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # the test's own process group, in case of failure
        except ProcessLookupError:
            pass
    stored = stored_runs(db)
    assert 20 <= stored < 400

    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary == {"db": str(db), "sets": 4, "runs_total": 400, "runs_done": 400, "runs_skipped": stored}
    with sqlite3.connect(db) as conn:
        keys = conn.execute("SELECT set_index, run_index FROM runs").fetchall()
    assert len(keys) == 400 and set(keys) == {(s, r) for s in range(4) for r in range(100)}
    rows = read_study(db)[2].set_index(["set_index", "run_index"])
    for s, r in [(0, 0), (1, 57), (3, 99)]:  # stored values are the runs' own, before or after the kill
        ref = run_one("puma560", "mabc", {"mcn": 300, "mr": [0.3, 0.5, 0.7, 0.9][s]}, run_seed(11, s, r, 4))
        assert int(rows.loc[(s, r), "seed"]) == ref[0]
        assert rows.loc[(s, r), "position_error"] == ref[4] and int(rows.loc[(s, r), "nfev"]) == ref[6]


# ------------------------------------------------------------------------------------------
# Dask
# ------------------------------------------------------------------------------------------

@pytest.mark.cluster
def test_local_cluster_stores_the_same_results_as_local_processes(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        dask = run_study("puma560", SMALL, runs_per_set=3, seed=9, db=tmp_path / "dask.db",
                         scheduler=cluster.scheduler_address, chunk_size=2)
    local = run_study("puma560", SMALL, runs_per_set=3, seed=9, db=tmp_path / "local.db", workers=2)
    assert dask.runs_done == local.runs_done == 12
    assert _rows(tmp_path / "dask.db").equals(_rows(tmp_path / "local.db"))


def test_unreachable_scheduler_is_a_clear_error_and_leaves_no_database(tmp_path):
    db = tmp_path / "never.db"
    with pytest.raises(InvalidInputError, match="cannot reach the Dask scheduler.*not touched"):
        run_study("puma560", SMALL, runs_per_set=1, db=db, scheduler="tcp://127.0.0.1:1", connect_timeout=0.5)
    assert not db.exists()


# ------------------------------------------------------------------------------------------
# Grid files and bad input
# ------------------------------------------------------------------------------------------

def test_grid_files_toml_and_json(tmp_path):
    toml = tmp_path / "g.toml"
    toml.write_text('solver = "mabc"\n[factors]\nnp = [10, 20]\nmr = [0.5, 0.9]\n[fixed]\nmcn = 20\n')
    js = tmp_path / "g.json"
    js.write_text(json.dumps({"factors": {"np": [10, 20], "mr": [0.5, 0.9]}, "fixed": {"mcn": 20}}))
    assert load_grid(toml) == load_grid(js) == SMALL
    assert load_grid("paper") == paper_grid()


@pytest.mark.parametrize("name, text, pattern", [
    ("a.toml", '[factors]\nnp = [10, 20\n', r"a\.toml: malformed TOML"),
    ("b.toml", '[factors]\nnp = [10, 20]\nmr = [0.5, 1.5]\n', r"b\.toml, line 3, key 'mr'.*mr=1\.5 is out of range.*\[0, 1\]"),
    ("c.json", '{\n "factors": {\n  "np": [10],\n  "bogus": [1]\n }\n}\n', r"c\.json, line 4, key 'bogus'.*unknown parameter.*valid: sn, np"),
    ("d.json", '{\n "factors": {\n  "np": [10,]\n }\n}\n', r"d\.json, line 3: malformed JSON"),
    ("e.toml", 'solver = "nope"\n[factors]\nnp = [10]\n', r"e\.toml, line 1, key 'solver'.*unknown solver 'nope'"),
    ("f.toml", '[factors]\nnp = []\n', r"f\.toml, line 2, key 'np'.*non-empty list"),
    ("g.toml", '[factors]\nnp = [10, 10]\n', r"g\.toml, line 2, key 'np'.*distinct"),
    ("h.toml", '[factors]\nnp = [10]\n[fixed]\nnp = 3\n', r"h\.toml, line 2, key 'np'.*both a factor and fixed"),
    ("i.toml", 'runs = 3\n[factors]\nnp = [10]\n', r"i\.toml, line 1, key 'runs'.*unknown key"),
    ("j.toml", '[factors]\nnp = [2.5]\n', r"j\.toml, line 2, key 'np'.*np=2\.5 must be an integer"),
])
def test_grid_file_errors_name_file_line_and_key(tmp_path, name, text, pattern):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises((InvalidInputError, InvalidParameterError), match=pattern):
        load_grid(path)


def test_cli_bad_grid_exits_2_without_traceback(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('[factors]\nlimit = [-1, 60]\n')
    assert main(["study", "--grid", str(path), "--db", str(tmp_path / "x.db")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "line 2, key 'limit'" in err and "Traceback" not in err
    assert not (tmp_path / "x.db").exists()


def test_cli_study_json(tmp_path, capsys):
    path = tmp_path / "g.json"
    path.write_text(json.dumps({"factors": {"np": [10, 20]}, "fixed": {"mcn": 5}}))
    db = tmp_path / "c.db"
    args = ["study", "--grid", str(path), "--runs-per-set", "2", "--db", str(db), "--workers", "1", "--json",
            "--no-progress"]
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out) == {"db": str(db), "sets": 2, "runs_total": 4, "runs_done": 4,
                                                   "runs_skipped": 0}
    assert main([*args, "--seed", "1"]) == 2
    assert "refusing to mix" in capsys.readouterr().err
