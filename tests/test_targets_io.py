import json
import re

import numpy as np
import pandas as pd
import pytest

import beekin
from beekin.cli import main
from beekin.targets_io import read_targets


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_csv_with_a_bad_row_reports_it_and_keeps_the_others(tmp_path):
    path = write(tmp_path, "t.csv", "x,y,z\n0.4,0.1,0.2\n0.3,abc,0.2\n0.45,0.15,0.35\n")
    table = read_targets(path)
    np.testing.assert_array_equal(table.positions, [[0.4, 0.1, 0.2], [0.45, 0.15, 0.35]])
    assert table.rows.tolist() == [0, 2] and table.quaternions is None
    assert table.skipped == ["row 1: column y: 'abc' is not a finite number"]


def test_parquet_with_quaternions(tmp_path):
    frame = pd.DataFrame({"x": [0.4], "y": [0.1], "z": [0.2], "qw": [1.0], "qx": [0.0], "qy": [0.0], "qz": [0.0]})
    frame.to_parquet(tmp_path / "t.parquet")
    table = read_targets(tmp_path / "t.parquet")
    np.testing.assert_array_equal(table.quaternions, [[1, 0, 0, 0]])


@pytest.mark.parametrize("text, match", [
    ("x,y\n1,2\n", "missing column"),
    ("", "empty"),
    ("x,y,z\n", "no data rows"),
    ("x,y,z,qw\n1,2,3,1\n", "qw, qx, qy, qz"),
    ("x,y,z\nq,1,1\n", "no valid rows"),
])
def test_bad_target_files_raise(tmp_path, text, match):
    with pytest.raises(beekin.InvalidInputError, match=match):
        read_targets(write(tmp_path, "t.csv", text))


def test_unknown_format_and_missing_file(tmp_path):
    with pytest.raises(beekin.InvalidInputError, match="unknown table format"):
        read_targets(tmp_path / "t.xlsx")
    with pytest.raises(beekin.InvalidInputError, match="no such file"):
        read_targets(tmp_path / "none.csv")


def test_solve_batch_cli_csv_and_parquet(tmp_path, capsys):
    src = write(tmp_path, "t.csv", "x,y,z\n0.4,0.1,0.2\n0.3,abc,0.2\n0.45,0.15,0.35\n")
    for out_name in ("r.csv", "r.parquet"):
        out = tmp_path / out_name
        assert main(["solve-batch", "puma560", "--targets", str(src), "--out", str(out), "--solver", "mabc",
                     "--param", "mcn=10", "--json"]) in (0, 1)  # 1: mcn=10 misses 1e-6
        captured = capsys.readouterr()
        summary = json.loads(captured.out)
        assert summary["count"] == 2 and summary["skipped_rows"] == 1
        assert "row 1" in captured.err
        frame = pd.read_csv(out) if out_name.endswith("csv") else pd.read_parquet(out)
        assert frame["row"].tolist() == [0, 2]
        q = frame[list(beekin.load_robot("puma560").joint_names)].to_numpy()
        reached = beekin.fk_batch(beekin.load_robot("puma560"), q)[:, :3, 3]
        np.testing.assert_allclose(frame["position_error"], np.linalg.norm(reached - [[0.4, 0.1, 0.2], [0.45, 0.15, 0.35]], axis=1), atol=1e-12)


@pytest.mark.parametrize("text, needle", [("x,y\n1,2\n", "missing column(s) z"), ("", "empty")])
def test_solve_batch_cli_bad_files_exit_2(tmp_path, capsys, text, needle):
    code = main(["solve-batch", "puma560", "--targets", str(write(tmp_path, "t.csv", text)), "--solver", "mabc"])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and "Traceback" not in err


# ------------------------------------------------------------------ result tables: quoting, columns, nesting

ODD_CELLS = ["a,b 0", '5"', "two\nlines", ' lead', "", 'say "hi", twice', "semi;colon"]


def test_result_tables_keep_cells_and_names_that_need_quoting(tmp_path):
    from beekin.targets_io import ChunkedTableWriter, write_table

    names = ["row", "id,extra", 'in"ch', "line\nbreak"]
    frame = pd.DataFrame({names[0]: range(len(ODD_CELLS)), names[1]: ODD_CELLS, names[2]: ODD_CELLS[::-1],
                          names[3]: np.linspace(0, 1e-9, len(ODD_CELLS))})
    chunked = tmp_path / "chunked.csv"
    with ChunkedTableWriter(chunked) as writer:  # in two chunks: the header once
        writer.write(frame.iloc[:3])
        writer.write(frame.iloc[3:])
    whole = tmp_path / "whole.csv"
    write_table(whole, frame)
    for path in (chunked, whole):
        back = pd.read_csv(path, keep_default_na=False, dtype={names[1]: str, names[2]: str})
        assert list(back.columns) == names
        assert back[names[1]].tolist() == ODD_CELLS and back[names[2]].tolist() == ODD_CELLS[::-1]
        np.testing.assert_array_equal(back[names[3]], frame[names[3]])
        import csv

        with open(path, newline="") as handle:
            rows = list(csv.reader(handle))
        assert rows[0] == names and all(len(r) == len(names) for r in rows)


def test_solve_batch_keeps_ids_and_header_names_that_need_quoting(tmp_path, capsys):
    import csv
    import io

    text = io.StringIO()
    writer = csv.writer(text)
    writer.writerow(["ID,extra", "x", "y", "z", "note\nhere"])
    writer.writerow(["a,b 0", 0.4, 0.1, 0.2, '5"'])
    writer.writerow(['5"', 0.45, 0.15, 0.35, "x,y"])
    src = write(tmp_path, "t.csv", text.getvalue())
    for name in ("r.csv", "p.csv"):
        out = tmp_path / name
        command = "solve-batch" if name == "r.csv" else "solve-path"
        assert main([command, "puma560", "--targets", str(src), "--out", str(out), "--json"]) in (0, 1)
        err = capsys.readouterr().err
        assert "Traceback" not in err
        back = pd.read_csv(out, dtype=str)
        assert back["id,extra"].tolist() == ["a,b 0", '5"'] and back["note\nhere"].tolist() == ['5"', "x,y"]
        assert back["row"].tolist() == ["0", "1"]


@pytest.mark.parametrize("header", ["x,X,y,z", "x,x,y,z", "x, x ,y,z", "x,y,z,id,ID"])
def test_repeated_csv_columns_are_refused_by_name(tmp_path, header):
    width = header.count(",") + 1
    path = write(tmp_path, "t.csv", header + "\n" + ",".join(["0.4"] * width) + "\n")
    name = "id" if "id" in header else "x"
    with pytest.raises(beekin.InvalidInputError, match=f"column '{name}' is given twice"):
        read_targets(path)
    with pytest.raises(beekin.InvalidInputError, match=f"column '{name}' is given twice"):
        list(beekin.targets_io.iter_targets(path, 1))


@pytest.mark.parametrize("names, name", [(["x", "x", "y", "z"], "x"), (["x", "X", "y", "z"], "x"),
                                         (["x", "y", "z", "Tag", "tag "], "tag")])
def test_repeated_parquet_columns_are_refused_by_name(tmp_path, capsys, names, name):
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = tmp_path / "t.parquet"
    pq.write_table(pa.table([pa.array([0.4, 0.45])] * len(names), names=names), path)
    for read in (read_targets, lambda p: list(beekin.targets_io.iter_targets(p, 1))):
        with pytest.raises(beekin.InvalidInputError, match=f"column '{name}' is given twice"):
            read(path)
    code = main(["solve-batch", "puma560", "--targets", str(path), "--out", str(tmp_path / "r.csv")])
    err = capsys.readouterr().err
    assert code == 2 and "given twice" in err and "Traceback" not in err and not (tmp_path / "r.csv").exists()


def test_nested_parquet_columns_pass_through_to_csv_and_parquet(tmp_path, capsys):
    import json as json_module

    import pyarrow as pa
    import pyarrow.parquet as pq

    path = tmp_path / "t.parquet"
    pq.write_table(pa.table({"x": [0.4, 0.45], "y": [0.1, 0.15], "z": [0.2, 0.35], "tags": [[1, 2], None],
                             "meta": [{"a": 1, "b": "q,\""}, {"a": 2, "b": None}],
                             "blob": pa.array([b"ab", None], type=pa.binary())}), path)
    for name in ("r.csv", "r.parquet"):
        out = tmp_path / name
        assert main(["solve-batch", "puma560", "--targets", str(path), "--out", str(out), "--json"]) in (0, 1)
        assert "Traceback" not in capsys.readouterr().err
    back = pd.read_csv(tmp_path / "r.csv")
    assert json_module.loads(back["tags"][0]) == [1, 2] and pd.isna(back["tags"][1])
    assert [json_module.loads(v) for v in back["meta"]] == [{"a": 1, "b": 'q,"'}, {"a": 2, "b": None}]
    assert json_module.loads(back["blob"][0]) == "ab"
    nested = pq.read_table(tmp_path / "r.parquet")
    assert nested.column("tags").to_pylist() == [[1, 2], None]
    assert nested.column("meta").to_pylist()[0] == {"a": 1, "b": 'q,"'}


# ------------------------------------------------------------------ bounded reading

def test_a_line_beyond_the_limit_is_an_error_naming_its_row(tmp_path, monkeypatch):
    from beekin import targets_io

    monkeypatch.setattr(targets_io, "MAX_LINE_BYTES", 4096)
    path = write(tmp_path, "t.csv", "id,x,y,z\na,0.4,0.1,0.2\nb,0.4,0.1,0.2\n" + "c" * 10_000 + ",1,1,1\nd,1,1,1\n")
    for read in (read_targets, lambda p: list(targets_io.iter_targets(p, 1))):
        with pytest.raises(beekin.InvalidInputError, match=r"row 2 \(line 4 of the file\) is longer than"):
            read(path)
    header = write(tmp_path, "h.csv", "x,y,z," + "h" * 10_000)  # no newline at all
    with pytest.raises(beekin.InvalidInputError, match="the header line is longer than"):
        read_targets(header)


@pytest.mark.parametrize("opening, block", [(b"", b"7" * (1 << 20)),  # no newline at all
                                            (b'0.4,0.1,0.2,"', b"7" * 1023 + b"\n")])  # a quoted cell never closed
def test_a_huge_line_without_newline_is_refused_without_reading_it_whole(tmp_path, capsys, opening, block):
    import resource
    import time

    from beekin import targets_io

    path = tmp_path / "t.csv"
    with open(path, "wb") as handle:  # 48 MiB in one row after the header
        handle.write(b"x,y,z,id\n" + opening)
        handle.writelines([block] * (48 << 20 >> (len(block) - 1).bit_length()))
    small = write(tmp_path, "small.csv", "x,y,z,id\n0.4,0.1,0.2,a\n")  # the command's own memory taken first
    assert main(["solve-batch", "puma560", "--targets", str(small), "--out", str(tmp_path / "r.csv")]) == 0
    capsys.readouterr()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = time.perf_counter()
    code = main(["solve-batch", "puma560", "--targets", str(path), "--out", str(tmp_path / "r.csv")])
    err = capsys.readouterr().err
    assert code == 2 and "row 0 (line 2 of the file) is longer than 1 MiB" in err and len(err) < 400
    assert time.perf_counter() - start < 5
    grown_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert grown_kib < 32 * 1024  # far less than the line
    assert targets_io.MAX_LINE_BYTES == 1 << 20


def test_rows_end_at_line_breaks_outside_quoted_cells_only(tmp_path, monkeypatch):
    from beekin import targets_io

    monkeypatch.setattr(targets_io, "MAX_LINE_BYTES", 4096)
    filler = "".join(f"f{i},0.4,0.1,0.2\n" for i in range(6000))  # ~100 KiB: rows across the 64 KiB blocks
    # a quoted cell whose line breaks make it longer than the limit: one row, named
    long_cell = write(tmp_path, "q.csv", 'id,x,y,z\na,0.4,0.1,0.2\n"' + "seven\n" * 1000 + '",0.4,0.1,0.2\n' + filler)
    with pytest.raises(beekin.InvalidInputError, match=r"row 1 \(line 3 of the file\) is longer than"):
        read_targets(long_cell)
    # a quote inside an unquoted cell is part of it and opens nothing; quoted cells with doubled
    # quotes and line breaks, one straddling a block boundary, are rows of their own
    lines = filler.splitlines(keepends=True)
    head = "id,x,y,z\n5\",0.4,0.1,0.2\n"
    j = 0
    while len(head) + len(lines[j]) < 65_536 - 8:  # the quoted cell below opens just before the boundary
        head += lines[j]
        j += 1
    cell = 'b "x"\n' + "y" * 3000 + "\nz"
    text = head + '"' + cell.replace('"', '""') + '",0.4,0.1,0.2\n' + filler + '  "c,\n",0.4,0.1,0.2\n'
    table = read_targets(write(tmp_path, "ok.csv", text))
    ids = table.passthrough["id"].tolist()
    assert len(ids) == len(table.rows) == 1 + j + 1 + 6000 + 1
    assert ids[0] == '5"' and ids[j + 1] == cell and ids[-1] == "c,\n"


def test_a_long_bad_cell_is_not_echoed_whole(tmp_path):
    path = write(tmp_path, "t.csv", "x,y,z\n" + "q" * 5000 + ",1,1\n0.4,0.1,0.2\n")
    table = read_targets(path)
    assert len(table.skipped) == 1 and len(table.skipped[0]) < 200 and "5000 characters" in table.skipped[0]


# ------------------------------------------------------------------ permissions

@pytest.mark.parametrize("name", ["r.csv", "r.parquet"])
def test_result_tables_get_the_umask_mode_or_keep_the_existing_one(tmp_path, capsys, name):
    import os
    import stat

    src = write(tmp_path, "t.csv", "x,y,z\n0.4,0.1,0.2\n")
    old = os.umask(0o027)
    try:
        for command in ("solve-batch", "solve-path"):
            out = tmp_path / command / name
            assert main([command, "puma560", "--targets", str(src), "--out", str(out), "--json"]) in (0, 1)
            assert stat.S_IMODE(out.stat().st_mode) == 0o640  # 0o666 & ~umask, not the temporary file's 0600
            os.chmod(out, 0o664)
            assert main([command, "puma560", "--targets", str(src), "--out", str(out), "--json"]) in (0, 1)
            assert stat.S_IMODE(out.stat().st_mode) == 0o664  # an existing file keeps its mode
        out = tmp_path / "all" / name
        assert main(["solve-batch", "puma560", "--targets", str(src), "--out", str(out), "--all", "--json"]) in (0, 1)
        assert stat.S_IMODE(out.stat().st_mode) == 0o640
    finally:
        os.umask(old)
    capsys.readouterr()


def _odd_paths(tmp_path, suffix):
    import os

    os.mkfifo(tmp_path / f"fifo{suffix}")
    (tmp_path / f"dir{suffix}").mkdir()
    os.symlink(tmp_path / f"loop_b{suffix}", tmp_path / f"loop_a{suffix}")
    os.symlink(tmp_path / f"loop_a{suffix}", tmp_path / f"loop_b{suffix}")
    os.symlink("/dev/zero", tmp_path / f"dev{suffix}")
    os.symlink(tmp_path / "gone", tmp_path / f"broken{suffix}")
    return [(f"fifo{suffix}", "a named pipe (FIFO), not a file"), (f"dir{suffix}", "a folder, not a file"),
            (f"loop_a{suffix}", "a symbolic link loop"), (f"dev{suffix}", "a device, not a file"),
            (f"broken{suffix}", "a broken symbolic link"), (f"none{suffix}", "no such file")]


def test_fifo_folder_link_loop_and_device_targets_are_named_for_what_they_are(tmp_path, capsys):
    for name, why in _odd_paths(tmp_path, ".csv"):
        with pytest.raises(beekin.InvalidInputError, match=re.escape(f"{name}: {why}")):
            read_targets(tmp_path / name)
        code = main(["solve-batch", "puma560", "--targets", str(tmp_path / name)])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and why in err


# ------------------------------------------------------------------ rotations that double precision cannot make

@pytest.mark.parametrize("header, bad", [
    ("rx,ry,rz", ["1e300,0,0", "0,-1e200,0", "1e155,1e155,1e155"]),  # rotation vectors whose norm overflows
    ("rx,ry,rz", ["-1.7e308,1.7e308,0"]),
])
def test_a_row_whose_angles_give_no_rotation_is_skipped_like_other_bad_rows(tmp_path, capsys, header, bad):
    good = ["0.3,0.2,0.1", "0,0,1.5"]
    lines = [f"0.4,0.1,0.3,{good[0]}", *[f"0.4,0.1,0.3,{b}" for b in bad], "0.45,q,0.35,0,0,0", f"0.45,0.15,0.35,{good[1]}"]
    path = write(tmp_path, "t.csv", f"x,y,z,{header}\n" + "\n".join(lines) + "\n")
    table = read_targets(path)
    last = len(lines) - 1
    assert table.rows.tolist() == [0, last]  # the bad-angle rows and the bad cell skipped, in row order
    assert [m.split(":")[0] for m in table.skipped] == [f"row {r}" for r in range(1, last)]
    assert all("give no finite rotation" in m for m in table.skipped[:len(bad)])
    assert table.skipped[0].startswith(f"row 1: columns rx, ry, rz: {[float(v) for v in bad[0].split(',')]} [rad]")
    assert np.isfinite(table.quaternions).all() and np.isfinite(table.positions).all()
    from scipy.spatial.transform import Rotation

    for row, rotvec in ((0, good[0]), (1, good[1])):  # the kept rows' orientation is their own
        expected = Rotation.from_rotvec([float(v) for v in rotvec.split(",")]).as_quat()[[3, 0, 1, 2]]
        assert abs(abs(float(np.dot(table.quaternions[row], expected))) - 1) < 1e-12
    # solve-batch: the file is solved, the rows skipped with a warning each (not the whole file refused)
    out = tmp_path / "r.csv"
    code = main(["solve-batch", "puma560", "--targets", str(path), "--out", str(out), "--solver", "mabc",
                 "--param", "mcn=2", "--json"])
    captured = capsys.readouterr()
    assert code in (0, 1) and "Traceback" not in captured.err
    assert json.loads(captured.out)["skipped_rows"] == last - 1
    assert pd.read_csv(out)["row"].tolist() == [0, last]
    for r in range(1, len(bad) + 1):
        assert f"row {r}" in captured.err


def test_a_file_whose_every_row_gives_no_rotation_has_no_valid_rows(tmp_path):
    path = write(tmp_path, "t.csv", "x,y,z,rx,ry,rz\n0.4,0.1,0.3,1e300,0,0\n0.4,0.1,0.3,0,0,-1e300\n")
    with pytest.raises(beekin.InvalidInputError, match=r"no valid rows; first problem: row 0: columns rx, ry, rz: "
                                                       r"\[1e\+300, 0.0, 0.0\] \[rad\] give no finite rotation"):
        read_targets(path)


def test_column_names_in_errors_stay_on_one_line(tmp_path):
    """A quoted header name holding a newline or a comma is named quoted, with its escapes: the error
    is one line and says where each name ends."""
    path = write(tmp_path, "t.csv", 'x,"two\nlines","a, b"\n1,2,3\n')
    with pytest.raises(beekin.InvalidInputError) as info:
        read_targets(path)
    assert "\n" not in str(info.value)
    assert str(info.value).endswith("missing column(s) y, z; found: x, 'two\\nlines', 'a, b'")
    path = write(tmp_path, "u.csv", 'x,y,z,"rx_\tb"\n1,2,3,4\n')
    with pytest.raises(beekin.InvalidInputError, match=r"column\(s\) 'rx_\\tb' look like an orientation"):
        read_targets(path)
