"""`beekin solve --all` shows branches with their 2 pi copy counts; `beekin solve-batch --all` lists
every solution of every row, equal to solve_all row by row."""

import json

import numpy as np
import pandas as pd

import beekin
from beekin.cli import main
from beekin import solve_all
from scipy.spatial.transform import Rotation


def _pose(robot, seed):
    rng = np.random.default_rng(seed)
    q = robot.lower + rng.random(6) * (robot.upper - robot.lower)
    return beekin.fk(robot, q)


def test_solve_all_json_counts_copies(capsys):
    T = _pose(beekin.load_robot("ur5"), 2)
    quat = Rotation.from_matrix(T[:3, :3]).as_quat(scalar_first=True)
    rc = main(["solve", "ur5", "--position", *map(str, T[:3, 3]), "--quat", *map(str, quat), "--quat-order", "wxyz", "--solver", "analytic",
               "--all", "--json", "--tol", "1e-9", "--rot-tol", "1e-9"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert 1 <= len(out) <= 8 and all(item["copies"] == 64 for item in out) and all(item["success"] for item in out)


def test_solve_all_reports_a_reached_limit(capsys):
    T = _pose(beekin.load_robot("puma560"), 12)
    quat = Rotation.from_matrix(T[:3, :3]).as_quat(scalar_first=True)
    rc = main(["solve", "puma560", "--position", *map(str, T[:3, 3]), "--quat", *map(str, quat), "--quat-order", "wxyz", "--solver",
               "analytic", "--all", "--max-solutions", "1"])
    assert rc == 0
    assert "max_solutions=1 reached" in capsys.readouterr().err


def test_solve_batch_all_equals_solve_all_per_row(tmp_path):
    robot = beekin.load_robot("ur5")
    poses = [_pose(robot, s) for s in range(3)]
    quats = Rotation.from_matrix([T[:3, :3] for T in poses]).as_quat(scalar_first=True)
    frame = pd.DataFrame({"x": [T[0, 3] for T in poses], "y": [T[1, 3] for T in poses], "z": [T[2, 3] for T in poses],
                          "qw": quats[:, 0], "qx": quats[:, 1], "qy": quats[:, 2], "qz": quats[:, 3]})
    frame.to_csv(tmp_path / "t.csv", index=False)
    rc = main(["solve-batch", "ur5", "--targets", str(tmp_path / "t.csv"), "--out", str(tmp_path / "o.csv"),
               "--solver", "analytic", "--all"])
    assert rc == 0
    out = pd.read_csv(tmp_path / "o.csv")
    for i, T in enumerate(poses):
        ref = solve_all(robot, frame.loc[i, ["x", "y", "z"]].to_numpy(float), orientation=quats[i], quat_order="wxyz", solver="analytic")
        mine = out[out["row"] == i]
        assert len(mine) == len(ref)
        np.testing.assert_allclose(mine[list(beekin.load_robot("puma560").joint_names)].to_numpy(), [r.q for r in ref], atol=1e-9)
        assert (mine["copies"] == 64).all()
