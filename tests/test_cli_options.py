"""Options the API takes, on every command that can use them: --xacro-arg on compare and study,
--q0 / --q-ref on solve-batch, one --seed; and robot files with bad content exit 2 with one line."""

import csv
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import beekin
from beekin.cli import main
from beekin.targets_io import read_targets

DATA = Path(__file__).parent / "data"
XACRO = DATA / "arm.urdf.xacro"


def _one_line_exit_2(capsys, args, needle):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err


def test_compare_takes_xacro_arguments(tmp_path, capsys):
    pytest.importorskip("xacro")
    out = tmp_path / "cmp"
    args = ["compare", str(XACRO), "--solvers", "mabc", "--runs", "2", "--workers", "1", "--out", str(out), "--json"]
    _one_line_exit_2(capsys, args, "xacro argument 'upper_length' is required")
    assert not out.exists()
    assert main([*args, "--xacro-arg", "upper_length:=0.5"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["robot"] == "xacro_arm" and summary["runs"] == 2


def test_study_takes_xacro_arguments(tmp_path, capsys):
    pytest.importorskip("xacro")
    grid = tmp_path / "g.json"
    grid.write_text(json.dumps({"factors": {"np": [10, 20]}, "fixed": {"mcn": 5}}))
    db = tmp_path / "s.db"
    args = ["study", str(XACRO), "--grid", str(grid), "--runs-per-set", "1", "--db", str(db), "--workers", "1",
            "--json", "--no-progress"]
    _one_line_exit_2(capsys, args, "xacro argument 'upper_length' is required")
    assert not db.exists()
    assert main([*args, "--xacro-arg", "upper_length:=0.5"]) == 0
    assert json.loads(capsys.readouterr().out)["runs_done"] == 2
    # another argument value is another robot: the study refuses to mix them
    _one_line_exit_2(capsys, [*args, "--xacro-arg", "upper_length:=0.6"], "refusing to mix")


def test_solve_batch_q0_and_q_ref_are_those_of_the_api(tmp_path, capsys):
    puma = beekin.load_robot("puma560")
    rng = np.random.default_rng(5)
    qs = puma.lower + rng.random((4, 6)) * (puma.upper - puma.lower)
    positions = beekin.fk_batch(puma, qs)[:, :3, 3]
    src, out = tmp_path / "t.csv", tmp_path / "r.csv"
    pd.DataFrame(positions, columns=["x", "y", "z"]).to_csv(src, index=False)
    q0 = qs[0] + 0.1
    q_ref = np.zeros(6)
    assert main(["solve-batch", "puma560", "--targets", str(src), "--out", str(out), "--seed", "7", "--json",
                 "--q0", *map(str, q0), "--q-ref", *map(str, q_ref), "--posture-weight", "0.01"]) == 0
    with open(out, newline="") as fh:  # Python's float() reads the written decimals back exactly
        table = np.array([[float(row[name]) for name in puma.joint_names] for row in csv.DictReader(fh)])
    positions = read_targets(str(src)).positions  # as the command read them (the CSV's decimals)
    api = beekin.solve_batch(puma, positions, seed=7, x0=q0, q_ref=q_ref, posture_weight=0.01)
    np.testing.assert_array_equal(table, api.q)
    # row 0 is beekin.solve with the same seed and start; the start changes the answer
    one = beekin.solve(puma, positions[0], seed=7, x0=q0, q_ref=q_ref, posture_weight=0.01)
    np.testing.assert_array_equal(api.q[0], one.q)
    assert not np.array_equal(api.q, beekin.solve_batch(puma, positions, seed=7, q_ref=q_ref, posture_weight=0.01).q)
    capsys.readouterr()
    _one_line_exit_2(capsys, ["solve-batch", "puma560", "--targets", str(src), "--q0", "0", "0"],
                     "x0 must have 6 values")
    _one_line_exit_2(capsys, ["solve-batch", "puma560", "--targets", str(src), "--all", "--q0", *map(str, q0)],
                     "--q0 does not apply with --all")


def test_one_seed_default_and_help_everywhere(capsys):
    for command in ("solve", "solve-batch", "solve-path", "compare", "study", "view"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        help_text = " ".join(capsys.readouterr().out.split())
        assert ("--seed SEED random seed, an integer >= 0 (default 0); the same seed gives the same answer"
                in help_text), command
        with pytest.raises(SystemExit) as exc_info:
            main([command, "puma560", "--seed", "-1"])
        assert exc_info.value.code == 2
        assert "'-1' must be an integer >= 0" in capsys.readouterr().err


MJCF_FREE = """<mujoco model="m"><worldbody>
  <body name="thing" pos="1 0 0"><freejoint name="loose"/><geom size="0.05"/>
    <body name="arm"><joint name="j" type="hinge" range="-1 1"/><geom size="0.02"/></body></body>
</worldbody></mujoco>"""


def test_robot_files_with_bad_content_exit_2_with_one_line(tmp_path, capsys):
    target = ["--position", "0.3", "0.1", "0.2"]
    _one_line_exit_2(capsys, ["solve", f"{DATA / 'mimic_arm.urdf'}:base:finger", *target],
                     "joint 'finger_joint' mimics joint 'j6', which is not a moving joint of the chain")
    _one_line_exit_2(capsys, ["solve", str(XACRO), *target], "xacro argument 'upper_length' is required")
    _one_line_exit_2(capsys, ["solve", "puma560", *target, "--quat", "0", "0", "0", "0", "--quat-order", "wxyz"], "has norm 0")
    if pytest.importorskip("mujoco"):
        path = tmp_path / "m.xml"
        path.write_text(MJCF_FREE)
        _one_line_exit_2(capsys, ["solve", f"{path}:world:arm", *target],
                         "m.xml: the chain passes through the free joint 'loose' of body 'thing'")


@pytest.mark.parametrize("command", [
    ["solve-batch", "puma560", "--targets", "t.csv"],
    ["solve-path", "puma560", "--targets", "t.csv"],
    ["plot", "puma560", "0", "0", "0", "0", "0", "0"],
    ["compare", "puma560", "--runs", "1"],
])
def test_an_empty_out_is_refused_naming_it(capsys, command):
    try:
        code = main([*command, "--out", ""])
    except SystemExit as exc:  # (argparse's own exit, as for any bad argument)
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and "--out: is empty" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err


def test_plot_makes_its_output_folder_as_every_command_that_writes(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "new" / "folder" / "arm.png"
    assert main(["plot", "puma560", "0", "0.3", "0.2", "0", "0.1", "0", "--out", str(out)]) == 0
    assert out.stat().st_size > 0
