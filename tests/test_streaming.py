"""Target tables read in chunks equal the one-shot read; solve-batch in chunks writes the table one
call writes; a failed run leaves an existing output untouched."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import beekin
from beekin.cli import main
from beekin.exceptions import InvalidInputError
from beekin.targets_io import count_rows, iter_targets, read_targets
from conftest import random_configurations


def _csv(tmp_path, puma, m=17, bad=(4, 16), quaternions=True):
    poses = beekin.fk_batch(puma, random_configurations(puma, m, seed=4))
    frame = pd.DataFrame(poses[:, :3, 3], columns=["x", "y", "z"])
    if quaternions:
        from scipy.spatial.transform import Rotation

        xyzw = Rotation.from_matrix(poses[:, :3, :3]).as_quat()
        frame[["qw", "qx", "qy", "qz"]] = xyzw[:, [3, 0, 1, 2]]
    frame = frame.astype(object)
    for r in bad:
        frame.iloc[r, 1] = "oops"
    path = tmp_path / "targets.csv"
    frame.to_csv(path, index=False)
    return path, poses


def _joined(path, chunk_rows):
    parts = list(iter_targets(path, chunk_rows))
    quats = [p.quaternions for p in parts if p.quaternions is not None]
    return (np.concatenate([p.positions for p in parts]), np.concatenate(quats) if quats else None,
            np.concatenate([p.rows for p in parts]), sum((p.skipped for p in parts), []))


@pytest.mark.parametrize("chunk_rows", [1, 3, 16, 1000])
def test_chunks_equal_one_shot_csv_and_parquet(tmp_path, puma, chunk_rows):
    path, _ = _csv(tmp_path, puma)
    whole = read_targets(path)
    for source in (path, tmp_path / "targets.parquet"):
        if source.suffix == ".parquet":
            pd.read_csv(path, dtype=str).to_parquet(source)  # string columns: parsed like the CSV's cells
        positions, quaternions, rows, skipped = _joined(source, chunk_rows)
        assert np.array_equal(positions, whole.positions) and np.array_equal(quaternions, whole.quaternions)
        assert np.array_equal(rows, whole.rows) and skipped == whole.skipped
    assert [m.split(":")[0] for m in whole.skipped] == ["row 4", "row 16"]  # the last row too, by number
    assert count_rows(path) == 17 and count_rows(tmp_path / "targets.parquet") == 17


def test_short_rows_and_errors_as_one_shot(tmp_path):
    short = tmp_path / "short.csv"
    short.write_text("x,y,z\n0.1,0.2\n0.3,0.1,0.2\n0.2,0.2,0.2\n")
    whole = read_targets(short)
    positions, _, rows, skipped = _joined(short, 2)
    assert np.array_equal(positions, whole.positions) and np.array_equal(rows, whole.rows) and skipped == whole.skipped
    long = tmp_path / "long.csv"
    long.write_text("x,y,z\n" + "0.1,0.2,0.3\n" * 5 + "0.1,0.2,0.3,9\n")
    with pytest.raises(InvalidInputError, match="row 5 has 4 fields"):
        list(iter_targets(long, 2))
    png = tmp_path / "image.csv"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
    with pytest.raises(InvalidInputError):
        list(iter_targets(png, 2))
    allbad = tmp_path / "bad.csv"
    allbad.write_text("x,y,z\na,1,1\nb,2,2\n")
    with pytest.raises(InvalidInputError, match="no valid rows"):
        list(iter_targets(allbad, 1))


@pytest.mark.parametrize("suffix", ["csv", "parquet"])
def test_solve_batch_in_chunks_writes_the_one_call_table(tmp_path, capsys, puma, suffix):
    path, poses = _csv(tmp_path, puma)
    outs = []
    for chunk in ("4", "1000"):
        out = tmp_path / f"r{chunk}.{suffix}"
        assert main(["solve-batch", "puma560", "--targets", str(path), "--out", str(out), "--chunk-rows", chunk,
                     "--seed", "3", "--json"]) == 0
        capsys.readouterr()
        outs.append(pd.read_csv(out) if suffix == "csv" else pd.read_parquet(out))
    pd.testing.assert_frame_equal(outs[0], outs[1])
    table = outs[0]
    assert list(table["row"]) == [r for r in range(17) if r not in (4, 16)]
    q = table[list(beekin.load_robot("puma560").joint_names)].to_numpy()
    reached = beekin.fk_batch(puma, q)[:, :3, 3]
    assert np.allclose(np.linalg.norm(reached - poses[table["row"], :3, 3], axis=1), table["position_error"],
                       atol=1e-12)
    # the same answers as solve_batch on the valid rows in one call
    whole = read_targets(path)
    direct = beekin.solve_batch(puma, whole.positions, whole.quaternions, quat_order="wxyz", seed=3)
    assert np.allclose(q, direct.q, rtol=0, atol=1e-15)


def test_failed_run_leaves_existing_output_untouched(tmp_path, capsys):
    targets = tmp_path / "t.csv"
    targets.write_text("x,y,z\n" + "0.3,0.2,0.4\n" * 6 + "0.1,0.2,0.3,9\n")
    out = tmp_path / "r.csv"
    out.write_text("previous results\n")
    assert main(["solve-batch", "puma560", "--targets", str(targets), "--out", str(out), "--chunk-rows", "2"]) == 2
    assert "row 6 has 4 fields" in capsys.readouterr().err
    assert out.read_text() == "previous results\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "t.csv"]  # no partial file left


@pytest.mark.parametrize("solver, params", [("hybrid", {}), ("mabc", {"mcn": 30})])
def test_path_in_pieces_equals_one_call(puma, solver, params):
    t = np.linspace(0, 1, 13)
    positions = np.column_stack([0.35 + 0.05 * np.cos(2 * np.pi * t), 0.1 + 0.05 * np.sin(2 * np.pi * t),
                                 np.full_like(t, 0.2)])
    whole = beekin.solve_path(puma, positions, solver=solver, seed=4, **params)
    q0, qs, steps = None, [], []
    for lo in range(0, 13, 5):
        part = beekin.solve_path(puma, positions[lo:lo + 5], q0=q0, seed=4, seed_offset=lo, solver=solver, **params)
        qs.append(part.q)
        steps.append(part.steps)
        q0 = part.q[-1]
    assert np.array_equal(np.concatenate(qs), whole.q)
    assert np.array_equal(np.concatenate(steps), whole.steps)


def test_solve_path_cli_in_chunks_writes_the_one_call_table(tmp_path, capsys):
    t = np.linspace(0, 1, 11)
    frame = pd.DataFrame({"x": 0.35 + 0.05 * np.cos(2 * np.pi * t), "y": 0.1 + 0.05 * np.sin(2 * np.pi * t),
                          "z": np.full_like(t, 0.2)})
    targets = tmp_path / "path.csv"
    frame.to_csv(targets, index=False)
    tables = []
    for chunk in ("3", "1000"):
        out = tmp_path / f"p{chunk}.csv"
        assert main(["solve-path", "puma560", "--targets", str(targets), "--out", str(out), "--chunk-rows", chunk,
                     "--json"]) == 0
        capsys.readouterr()
        tables.append(pd.read_csv(out))
    pd.testing.assert_frame_equal(tables[0], tables[1])
    assert list(tables[0]["row"]) == list(range(11))
