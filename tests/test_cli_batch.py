"""`beekin solve-batch` and `beekin solve-path` on CSV and Parquet, with every bad input."""

import json

import numpy as np
import pandas as pd
import pytest

import beekin
from beekin.cli import main

PUMA_START = np.array([0.3, -0.6, 0.9, 0.2, 0.5, 0.1])


def circle_frame(count=40, radius=0.05):
    puma = beekin.load_robot("puma560")
    p = beekin.fk(puma, PUMA_START)[:3, 3]
    t = np.linspace(0.0, 2.0 * np.pi, count)
    return pd.DataFrame({"x": np.full(count, p[0]), "y": p[1] - radius + radius * np.cos(t),
                         "z": p[2] + radius * np.sin(t)})


def read(path):
    return pd.read_csv(path) if str(path).endswith(".csv") else pd.read_parquet(path)


def save(frame, path):
    frame.to_csv(path, index=False) if str(path).endswith(".csv") else frame.to_parquet(path, index=False)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_solve_batch_hybrid_round_trips(tmp_path, capsys, suffix):
    puma = beekin.load_robot("puma560")
    qs = puma.lower + np.random.default_rng(3).random((25, 6)) * (puma.upper - puma.lower)
    poses = beekin.fk_batch(puma, qs)
    frame = pd.DataFrame(poses[:, :3, 3], columns=["x", "y", "z"])
    src, out = tmp_path / f"t{suffix}", tmp_path / f"r{suffix}"
    save(frame, src)
    code = main(["solve-batch", "puma560", "--targets", str(src), "--out", str(out), "--tol", "1e-10",
                 "--workers", "2", "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["count"] == 25 and summary["success_rate"] == 1.0
    assert summary["solver"] == "hybrid" and summary["solves_per_second"] > 0
    result = read(out)
    reached = beekin.fk_batch(puma, result[list(beekin.load_robot("puma560").joint_names)].to_numpy())[:, :3, 3]
    assert np.linalg.norm(reached - poses[:, :3, 3], axis=1).max() <= 1e-10
    assert result["row"].tolist() == list(range(25)) and result["success"].all()


def test_solve_batch_text_summary(tmp_path, capsys):
    src = tmp_path / "t.csv"
    save(circle_frame(5), src)
    assert main(["solve-batch", "puma560", "--targets", str(src)]) == 0
    out = capsys.readouterr().out
    assert "5 targets (0 rows skipped), solver hybrid: success 100.00%" in out and "solves/s" in out


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_solve_path_writes_a_continuous_path_and_a_plot(tmp_path, capsys, suffix):
    src, out, png = tmp_path / f"t{suffix}", tmp_path / f"p{suffix}", tmp_path / "path.png"
    save(circle_frame(), src)
    code = main(["solve-path", "puma560", "--targets", str(src), "--out", str(out), "--plot", str(png),
                 "--max-step", "0.5", "--tol", "1e-10", "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["ok"] and summary["poses"] == 40 and summary["failed_index"] is None
    path = read(out)
    q = path[list(beekin.load_robot("puma560").joint_names)].to_numpy()
    reached = beekin.fk_batch(beekin.load_robot("puma560"), q)[:, :3, 3]
    np.testing.assert_allclose(reached, circle_frame()[["x", "y", "z"]].to_numpy(), atol=1e-10)
    steps = np.abs(np.diff(q, axis=0)).max(axis=1)
    np.testing.assert_allclose(path["step"].to_numpy()[1:], steps, rtol=1e-12)
    assert summary["max_step"] == pytest.approx(steps.max()) and steps.max() < 0.5
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_solve_path_jump_is_reported_with_its_index(tmp_path, capsys):
    frame = circle_frame(20)
    frame.loc[10:, ["x", "y"]] *= -1.0  # the second half mirrored through the base axis
    src, out = tmp_path / "t.csv", tmp_path / "p.csv"
    save(frame, src)
    code = main(["solve-path", "puma560", "--targets", str(src), "--out", str(out), "--max-step", "0.5"])
    assert code == 1 and "first failure at pose 10" in capsys.readouterr().out
    assert read(out)["success"].tolist() == [True] * 10 + [False] + [True] * 9


BAD_FILES = [
    ("t.csv", "x,y\n1,2\n", "missing column(s) z; found: x, y"),
    ("t.csv", "a,b,c\n1,2,3\n", "missing column(s) x, y, z"),
    ("t.csv", "", "the file is empty"),
    ("t.csv", "x,y,z\n", "no data rows"),
    ("t.csv", "x,y,z\nabc,1,1\n", "row 0: column x: 'abc' is not a finite number"),
    ("t.csv", "x,y,z,qw,qx\n0.4,0.1,0.2,1,0\n", "missing qy, qz"),
    ("t.parquet", "", "cannot read as parquet"),
    ("t.txt", "x,y,z\n1,2,3\n", "unknown table format '.txt'"),
]


@pytest.mark.parametrize("command", ["solve-batch", "solve-path"])
@pytest.mark.parametrize("name, text, needle", BAD_FILES)
def test_bad_target_files_exit_2(tmp_path, capsys, command, name, text, needle):
    src = tmp_path / name
    src.write_text(text)
    code = main([command, "puma560", "--targets", str(src), "--out", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_empty_parquet_table_exits_2(tmp_path, capsys):
    src = tmp_path / "t.parquet"
    pd.DataFrame({"x": [], "y": [], "z": []}, dtype=float).to_parquet(src)
    assert main(["solve-batch", "puma560", "--targets", str(src)]) == 2
    assert "no data rows" in capsys.readouterr().err


def test_bad_rows_are_reported_and_skipped(tmp_path, capsys):
    src, out = tmp_path / "t.csv", tmp_path / "r.csv"
    src.write_text("x,y,z,qw,qx,qy,qz\n"
                   "0.40,0.10,0.20,1,0,0,0\n"
                   "0.40,abc,0.20,1,0,0,0\n"       # non-numeric cell
                   "0.40,0.10,0.20,1,,0,0\n"       # missing cell: orientation shorter than position
                   "0.40,0.10,0.20,2,0,0,0\n"      # not a unit quaternion
                   "0.45,0.15,0.35,1,0,0,0\n")
    assert main(["solve-batch", "puma560", "--targets", str(src), "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    assert "row 1: column y: 'abc' is not a finite number; row skipped" in captured.err
    assert "row 2: column qx: the cell is missing" in captured.err
    assert "row 3: quaternion norm 2 is not 1" in captured.err
    assert json.loads(captured.out)["skipped_rows"] == 3
    assert read(out)["row"].tolist() == [0, 4]


@pytest.mark.parametrize("args, needle", [
    (["--workers", "0"], "workers must be an integer >= 1"),
    (["--param", "sn=1"], "sn"),
])
def test_bad_options_exit_2(tmp_path, capsys, args, needle):
    src = tmp_path / "t.csv"
    save(circle_frame(3), src)
    assert main(["solve-batch", "puma560", "--targets", str(src), *args]) == 2
    assert needle in capsys.readouterr().err


def test_solve_path_plot_keeps_a_bounded_sample_of_the_path(tmp_path, capsys, monkeypatch):
    from beekin.cli import batch_commands
    from beekin.plotting import path as plotting_path

    src, out, png = tmp_path / "t.csv", tmp_path / "p.csv", tmp_path / "path.png"
    frame = circle_frame(40)
    frame.loc[31, "x"] = 5.0  # out of reach: pose 31 fails
    save(frame, src)
    drawn = {}
    monkeypatch.setattr(batch_commands, "PLOT_POSES", 8)
    monkeypatch.setattr(plotting_path, "plot_joint_path",
                        lambda robot, result, out_path, index=None: drawn.update(q=result.q, index=index,
                                                                                  success=result.success))
    assert main(["solve-path", "puma560", "--targets", str(src), "--out", str(out), "--plot", str(png),
                 "--chunk-rows", "7", "--tol", "1e-10"]) == 1
    capsys.readouterr()
    # 40 rows, 8 to keep: every 5th pose, and the failed one
    assert drawn["index"].tolist() == [0, 5, 10, 15, 20, 25, 30, 31, 35]
    written = read(out)
    q = written[list(beekin.load_robot("puma560").joint_names)].to_numpy()
    np.testing.assert_allclose(drawn["q"], q[drawn["index"]], rtol=1e-15, atol=1e-15)  # (as written)
    assert drawn["success"].tolist() == written["success"].to_numpy()[drawn["index"]].tolist()
    assert not drawn["success"][7] and drawn["success"].sum() == 8


# ------------------------------------------------------------------ signals

@pytest.mark.parametrize("command, signame, status, said", [
    ("solve-batch", "SIGTERM", 143, "terminated (SIGTERM)"),
    ("solve-path", "SIGHUP", 129, "hung up (SIGHUP)"),
    ("solve-path", "SIGINT", 130, "interrupted"),  # mabc: its kernels call back into Python
])
def test_a_signal_mid_run_leaves_no_partial_file_and_says_one_line(tmp_path, command, signame, status, said):
    import os
    import signal
    import subprocess
    import sys
    import time

    frame = circle_frame(400)
    targets = tmp_path / "t.csv"
    pd.concat([frame] * 100, ignore_index=True).to_csv(targets, index=False)  # far more than the test waits for
    out = tmp_path / "out" / "r.csv"
    out.parent.mkdir()
    out.write_text("previous\n")
    proc = subprocess.Popen([sys.executable, "-m", "beekin", command, "puma560", "--targets", str(targets), "--out",
                             str(out), "--solver", "mabc", "--chunk-rows", "200"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not any(name.endswith(".part") for name in os.listdir(out.parent)):  # the work has started
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)
    time.sleep(0.3)
    proc.send_signal(getattr(signal, signame))
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == status, stderr
    assert stderr == f"beekin {command}: {said}\n"
    assert os.listdir(out.parent) == ["r.csv"] and out.read_text() == "previous\n"


def test_a_signal_inside_a_compiled_call_waits_for_python_code():
    import signal
    import threading
    import time

    import numba

    from beekin._kernels.clock import now
    from beekin.cli.signals import Terminated, signals_as_interrupts

    @numba.njit
    def spin(seconds):  # Python is entered only through the clock's object-mode block
        start = now()
        count = 0
        while now() - start < seconds:
            count += 1
        return count

    spin(0.001)
    returned = []
    started = time.perf_counter()
    with pytest.raises(Terminated) as info, signals_as_interrupts():
        threading.Timer(0.1, signal.raise_signal, (signal.SIGTERM,)).start()  # (after the handlers are in place)
        returned.append(spin(0.6))  # the signal arrives inside now(): held until the call is back
        while time.perf_counter() - started < 5:  # Python code again: the signal is raised here
            pass
    assert returned and returned[0] > 0 and info.value.signum == signal.SIGTERM
    assert time.perf_counter() - started < 2
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
