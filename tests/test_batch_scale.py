"""solve_batch past one call: chunks with seed offsets equal one call, a Dask LocalCluster equals a
local run for the same seed (also after a worker is killed), and an address where nothing listens
is a clear error within 10 s."""

from __future__ import annotations

import socket
import time

import numpy as np
import pytest

import beekin
from beekin.exceptions import InvalidInputError
from conftest import random_configurations


def _targets(robot, m, seed=3):
    return beekin.fk_batch(robot, random_configurations(robot, m, seed=seed))[:, :3, 3]


def _equal(a, b):
    assert np.array_equal(a.q, b.q) and np.array_equal(a.position_error, b.position_error)
    assert np.array_equal(a.success, b.success) and np.array_equal(a.nfev, b.nfev)


@pytest.mark.parametrize("solver, params", [("hybrid", {}), ("mabc", {"mcn": 15})])
def test_chunks_with_seed_offsets_equal_one_call(puma, solver, params):
    targets = _targets(puma, 23)
    whole = beekin.solve_batch(puma, targets, solver=solver, seed=11, **params)
    parts = [beekin.solve_batch(puma, targets[lo:lo + 7], solver=solver, seed=11, seed_offset=lo, **params)
             for lo in range(0, 23, 7)]
    assert np.array_equal(whole.q, np.concatenate([p.q for p in parts]))
    assert np.array_equal(whole.nfev, np.concatenate([p.nfev for p in parts]))
    with pytest.raises(InvalidInputError, match="seed_offset"):
        beekin.solve_batch(puma, targets, seed_offset=-1)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_nothing_listening_is_a_clear_error_within_10_s(puma):
    pytest.importorskip("distributed")  # imported before the clock starts: the bound is on the connection
    start = time.perf_counter()
    with pytest.raises(InvalidInputError, match="cannot reach the Dask scheduler"):
        beekin.solve_batch(puma, _targets(puma, 3), seed=0, scheduler=f"tcp://127.0.0.1:{_free_port()}")
    assert time.perf_counter() - start < 10.0


@pytest.mark.cluster
def test_local_cluster_equals_local_run(puma):
    distributed = pytest.importorskip("distributed")
    targets = _targets(puma, 40)
    local = beekin.solve_batch(puma, targets, seed=5)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        done = []
        remote = beekin.solve_batch(puma, targets, seed=5, scheduler=cluster.scheduler_address, chunk_size=6,
                                    progress=done.append)
    _equal(local, remote)
    assert sum(done) == 40
    assert np.all(np.linalg.norm(beekin.fk_batch(puma, remote.q)[:, :3, 3] - targets, axis=1)
                  == pytest.approx(remote.position_error, abs=1e-12))


@pytest.mark.cluster
def test_worker_killed_mid_run_costs_nothing(puma):
    distributed = pytest.importorskip("distributed")
    import os
    import signal

    targets = _targets(puma, 24, seed=8)
    params = {"solver": "mabc", "mcn": 400}  # chunks of ~0.1 s, so that work is in flight when a worker dies
    local = beekin.solve_batch(puma, targets, seed=2, **params)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        pids = [nanny.process.process.pid for nanny in cluster.workers.values()]
        killed = []

        def kill_one(_):
            if not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        remote = beekin.solve_batch(puma, targets, seed=2, scheduler=cluster.scheduler_address, chunk_size=2,
                                    progress=kill_one, **params)
    assert killed
    _equal(local, remote)


def test_cli_scheduler_nothing_listening_exit_2(tmp_path, capsys):
    from beekin.cli import main

    targets = tmp_path / "t.csv"
    targets.write_text("x,y,z\n0.3,0.2,0.4\n0.2,0.1,0.3\n")
    out = tmp_path / "r.csv"
    out.write_text("previous\n")
    start = time.perf_counter()
    code = main(["solve-batch", "puma560", "--targets", str(targets), "--out", str(out),
                 "--scheduler", f"tcp://127.0.0.1:{_free_port()}"])
    assert code == 2 and time.perf_counter() - start < 10.0
    err = capsys.readouterr().err
    assert "cannot reach the Dask scheduler" in err and "Traceback" not in err
    assert out.read_text() == "previous\n"


@pytest.mark.cluster
def test_cli_on_a_cluster_connects_once_per_run_and_equals_a_local_run(tmp_path, capsys, monkeypatch, puma):
    distributed = pytest.importorskip("distributed")
    import beekin.batch
    from beekin.cli import main

    targets = tmp_path / "t.csv"
    rows = _targets(puma, 7, seed=4)
    targets.write_text("x,y,z\n" + "".join(f"{x!r},{y!r},{z!r}\n" for x, y, z in rows.tolist()))
    assert main(["solve-batch", "puma560", "--targets", str(targets), "--out", str(tmp_path / "local.csv"),
                 "--chunk-rows", "2", "--seed", "3"]) == 0
    opened = []
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        # every connection (the command's, and any solve_batch would make per chunk) comes through here
        monkeypatch.setattr(beekin.batch, "connect_scheduler",
                            lambda address, **kw: (opened.append(address), distributed.Client(address))[1])
        assert main(["solve-batch", "puma560", "--targets", str(targets), "--out", str(tmp_path / "remote.csv"),
                     "--chunk-rows", "2", "--seed", "3", "--scheduler", cluster.scheduler_address]) == 0
    assert opened == [cluster.scheduler_address]  # 4 chunks, one connection
    assert (tmp_path / "remote.csv").read_text() == (tmp_path / "local.csv").read_text()
