"""beekin solve / solve-batch / solve-path --goals FILE: goals files read, solved and checked by FK;
every kind of bad file or table one line and exit 2."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import beekin
from beekin.cli import main
from beekin.goals_file import read_goals_file
from beekin.orientation import matrix_to_quat

ARM = str(Path(__file__).parent / "data" / "two_link_arm.urdf")
Q_UR5 = np.array([0.3, -1.2, 1.4, -0.5, 1.1, 0.2])


def run(args):
    """main(args) -> exit status (argparse's SystemExit included)."""
    try:
        return main(args)
    except SystemExit as exc:
        return exc.code


def write(tmp_path, text, name="goals.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def ur5_pose_file(tmp_path, q=Q_UR5, extra=""):
    T = beekin.fk(beekin.load_robot("ur5"), q)
    return write(tmp_path, f"""
[[goal]]
type = "Pose"
name = "hand"
position = {T[:3, 3].tolist()}
quat = {matrix_to_quat(T[:3, :3]).tolist()}
quat_order = "wxyz"
{extra}"""), T


def test_solve_goals_json_is_checked_by_fk(tmp_path, capsys):
    path, T = ur5_pose_file(tmp_path)
    assert run(["solve", "ur5", "--goals", path, "--seed", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] is True and out["solver"] == "goals"
    assert [g["name"] for g in out["goals"]] == ["hand"] and out["goals"][0]["success"] is True
    reached = beekin.fk(beekin.load_robot("ur5"), out["q"])
    np.testing.assert_allclose(reached[:3, 3], T[:3, 3], atol=1e-5)
    np.testing.assert_allclose(reached[:3, :3], T[:3, :3], atol=1e-5)
    assert list(out["joints"]) == list(beekin.load_robot("ur5").joint_names)


def test_solve_goals_table_names_each_goal(tmp_path, capsys):
    path, _ = ur5_pose_file(tmp_path)
    assert run(["solve", "ur5", "--goals", path, "--seed", "2"]) == 0
    text = capsys.readouterr().out
    assert "hand" in text and "Pose" in text and "position error" in text and "joint q1" in text


def test_solve_goals_on_a_tree_with_a_frozen_joint(tmp_path, capsys):
    tree = beekin.load_robot(ARM, tips=["fore", "flange"])
    q = np.array([0.4, -0.5, 0.7])
    fore = beekin.fk(tree, q, link="fore")[:3, 3]
    flange = beekin.fk(tree, q, link="flange")[:3, 3]
    path = write(tmp_path, f"""tips = ["fore", "flange"]
frozen = {{ wrist = 0.7 }}
[[goal]]
type = "Position"
name = "elbow point"
link = "fore"
position = {fore.tolist()}
[[goal]]
type = "Position"
name = "hand"
link = "flange"
position = {flange.tolist()}
weight = 2.0
""")
    assert run(["solve", ARM, "--goals", path, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["joints"]["wrist"] == 0.7
    np.testing.assert_allclose(beekin.fk(tree, out["q"], link="fore")[:3, 3], fore, atol=1e-5)
    np.testing.assert_allclose(beekin.fk(tree, out["q"], link="flange")[:3, 3], flange, atol=1e-5)


def test_every_goal_type_reads(tmp_path):
    path = write(tmp_path, """
[[goal]]
type = "Pose"
position = [0.3, 0.2, 0.4]
rpy = [3.0, 0, 0]
[[goal]]
type = "Position"
link = "l1"
position = [0.1, 0, 0.2]
[[goal]]
type = "Orientation"
link = "l2"
matrix = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
[[goal]]
type = "Axis"
link = "l3"
position = [0, 0, 1]
direction = [0, 0, -2]
axis = "-x"
[[goal]]
type = "Direction"
link = "l4"
direction = [1, 0, 0]
axis = [0, 1, 0]
[[goal]]
type = "LookAt"
link = "l5"
point = [1, 0, 1.2]
[[goal]]
type = "Bounds"
link = "l6"
position = [0.3, 0, 0.5]
rotvec = [0, 0, 0.1]
lower = [-0.01, -0.01, -0.01, -inf, -inf, -0.1]
upper = [0.01, 0.01, 0.01, inf, inf, 0.1]
[[goal]]
type = "Joint"
joint = "q1"
value = 0.5
""")
    spec = read_goals_file(path)
    assert [type(g).__name__ for g in spec.goals] == ["Pose", "Position", "Orientation", "Axis", "Direction",
                                                       "LookAt", "Bounds", "Joint"]
    assert spec.frozen is None and spec.robot is None
    np.testing.assert_allclose(spec.goals[3].direction, [0, 0, -1])


def test_solve_batch_goals_rows_are_checked_by_fk(tmp_path, capsys):
    robot = beekin.load_robot("ur5")
    qs = Q_UR5 + np.array([[0.0], [0.05], [0.1]])
    poses = [beekin.fk(robot, q) for q in qs]
    path, _ = ur5_pose_file(tmp_path)
    table = tmp_path / "targets.csv"
    quats = np.array([matrix_to_quat(T[:3, :3]) for T in poses])
    pd.DataFrame({"id": ["a", "b", "c"], **{f"hand.{c}": [T[i, 3] for T in poses] for i, c in enumerate("xyz")},
                  **{f"hand.q{c}": quats[:, i] for i, c in enumerate("wxyz")}}).to_csv(table, index=False)
    out = tmp_path / "out.csv"
    assert run(["solve-batch", "ur5", "--goals", path, "--targets", str(table), "--out", str(out), "--json",
                "--workers", "1"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["count"] == 3 and summary["success_rate"] == 1.0
    frame = pd.read_csv(out)
    assert list(frame["id"]) == ["a", "b", "c"] and list(frame["row"]) == [0, 1, 2]
    assert {"hand.position_error", "hand.angle_error", "hand.success"} <= set(frame.columns)
    for k, T in enumerate(poses):
        q = frame.loc[k, list(robot.joint_names)].to_numpy(dtype=float)
        np.testing.assert_allclose(beekin.fk(robot, q), T, atol=1e-5)


def test_solve_path_goals_position_columns_keep_the_files_orientation(tmp_path, capsys):
    robot = beekin.load_robot("ur5")
    path, T = ur5_pose_file(tmp_path)
    table = tmp_path / "path.csv"
    xs = T[0, 3] + np.linspace(0.0, 0.02, 5)
    pd.DataFrame({"hand.x": xs, "hand.y": T[1, 3], "hand.z": T[2, 3]}).to_csv(table, index=False)
    out = tmp_path / "path_out.parquet"
    assert run(["solve-path", "ur5", "--goals", path, "--targets", str(table), "--out", str(out),
                "--q0", *map(str, Q_UR5)]) == 0
    assert "5 poses" in capsys.readouterr().out
    frame = pd.read_parquet(out)
    assert len(frame) == 5 and frame["success"].all() and frame["step"].max() < 0.1
    for k, x in enumerate(xs):
        reached = beekin.fk(robot, frame.loc[k, list(robot.joint_names)].to_numpy(dtype=float))
        np.testing.assert_allclose(reached[:3, 3], [x, T[1, 3], T[2, 3]], atol=1e-5)
        np.testing.assert_allclose(reached[:3, :3], T[:3, :3], atol=1e-5)


GOAL = '[[goal]]\ntype = "Position"\nposition = [0.3, 0.1, 0.4]\n'


@pytest.mark.parametrize("text, needle", [
    ("colour = 1\n" + GOAL, "unknown key 'colour'"),
    (GOAL + "size = 3\n", "goal 0 (Position): unknown key 'size'"),
    ('[[goal]]\ntype = "Position"\nname = "p"\n', "goal 0 ('p', Position) needs key 'position'"),
    ('[[goal]]\ntype = "Position"\nposition = "near"\n', "key 'position': must be 3 numbers"),
    ('[[goal]]\ntype = "Position"\nposition = [1, 2]\n', "key 'position': must be 3 numbers"),
    ('[[goal]]\ntype = "Spline"\n', "unknown goal type 'Spline'"),
    ('[[goal]]\nlink = "tool0"\n', "goal 0 needs key 'type'"),
    ('[[goal]]\ntype = "Pose"\nposition = [0, 0, 1]\nquat = [1, 0, 0, 0]\n', "needs quat_order"),
    ('[[goal]]\ntype = "Pose"\nposition = [0, 0, 1]\nrpy = [0, 0, 0]\nrotvec = [0, 0, 0]\n', "keep one"),
    ('[[goal]]\ntype = "Pose"\nposition = [0, 0, 1]\n', "needs an orientation"),
    ('[[goal]]\ntype = "Pose"\nposition = [0, 0, 1]\nquat = [2, 0, 0, 0]\nquat_order = "wxyz"\n', "key 'quat'"),
    (GOAL + "weight = -1\n", "key 'weight'"),
    (GOAL + "weight = true\n", "key 'weight'"),
    (GOAL + "name = 3\n", "key 'name'"),
    ('[[goal]]\ntype = "Joint"\nlink = "q1"\nvalue = 0\n', "unknown key 'link'"),
    ('[[goal]]\ntype = "Direction"\ndirection = [0, 0, 0]\n', "zero vector"),
    ('[[goal]]\ntype = "LookAt"\npoint = [1, 0, 0]\naxis = "w"\n', "key 'axis'"),
    ('[[goal]]\ntype = "Bounds"\nposition = [0, 0, 1]\nrpy = [0, 0, 0]\nlower = [1, 0, 0, 0, 0, 0]\n'
     'upper = [0, 0, 0, 0, 0, 0]\n', "lower must be <= upper"),
    (GOAL + GOAL, "goal names must differ"),
    ("frozen = 3\n" + GOAL, "key 'frozen'"),
    ("frozen = { q1 = \"a\" }\n" + GOAL, "key 'frozen'"),
    ("frozen = { elbow = 0.0 }\n" + GOAL, "unknown frozen joint 'elbow'"),
    ("tips = \"tool0\"\n" + GOAL, "key 'tips'"),
    ("tips = [\"a\", \"b\"]\n" + GOAL, "key 'tips'"),
    ('[[goal]]\ntype = "Position"\nlink = "no_such_link"\nposition = [0, 0, 1]\n', "no_such_link"),
    ("goal = 3\n", "'goal' must be a non-empty list"),
    ("", "no goals"),
    ("[[goal]\n", "not valid TOML"),
])
def test_bad_goals_files_exit_2_with_one_line(tmp_path, capsys, text, needle):
    path = write(tmp_path, text)
    assert run(["solve", "ur5", "--goals", path]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert needle in err and path in err and "Traceback" not in err, err
    assert len(err.splitlines()) == 1 and captured.out == ""


def test_errors_name_the_line(tmp_path, capsys):
    path = write(tmp_path, GOAL + '[[goal]]\ntype = "Position"\nname = "b"\nposition = [1, "x", 0]\n')
    assert run(["solve", "ur5", "--goals", path]) == 2
    assert f"{path}, line 7: goal 1 ('b', Position) key 'position'" in capsys.readouterr().err


def test_a_json_goals_file_reads_as_toml_does(tmp_path, capsys):
    path = write(tmp_path, json.dumps({"goal": [{"type": "Position", "position": [0.3, 0.1], "name": "p"}]}),
                 "goals.json")
    assert run(["solve", "ur5", "--goals", path]) == 2
    assert "goal 0 ('p', Position) key 'position'" in capsys.readouterr().err


@pytest.mark.parametrize("args, needle", [
    (["--solver", "mabc"], "--solver mabc does not apply with --goals"),
    (["--position", "1", "0", "0"], "--position does not apply"),
    (["--tool", "0", "0", "0.1"], "--tool does not apply"),
    (["--all"], "--all does not apply"),
    (["--param", "mcn=3"], "unknown parameter"),
    (["--q0", "0"], "6"),
])
def test_options_that_do_not_apply_with_goals_exit_2(tmp_path, capsys, args, needle):
    path = write(tmp_path, GOAL)
    assert run(["solve", "ur5", "--goals", path, *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("columns, needle", [
    ({"hand.x": [0.1], "hand.y": [0.2]}, "need hand.z too"),
    ({"hnd.x": [0.1]}, "no goal is named 'hnd'"),
    ({"hand.w": [0.1]}, "a Pose goal's fields are"),
    ({"x": [0.1]}, "names no goal"),
    ({"id": [1]}, "no column names a goal"),
    ({"hand.x": ["a"], "hand.y": [0.2], "hand.z": [0.3]}, "no valid rows; first problem: row 0: column hand.x"),
])
def test_bad_goal_target_tables_exit_2_and_leave_the_output_alone(tmp_path, capsys, columns, needle):
    path, _ = ur5_pose_file(tmp_path)
    table = tmp_path / "targets.csv"
    pd.DataFrame(columns).to_csv(table, index=False)
    out = tmp_path / "out.csv"
    out.write_text("kept\n")
    for command in ("solve-batch", "solve-path"):
        assert run([command, "ur5", "--goals", path, "--targets", str(table), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert needle in err and len(err.strip().splitlines()) == 1, err
        assert out.read_text() == "kept\n"


def test_a_bad_row_is_skipped_with_a_warning(tmp_path, capsys):
    path, T = ur5_pose_file(tmp_path)
    table = tmp_path / "targets.csv"
    table.write_text(f"hand.x,hand.y,hand.z\n{T[0, 3]},{T[1, 3]},{T[2, 3]}\nnan,0,0\n")
    out = tmp_path / "out.csv"
    assert run(["solve-batch", "ur5", "--goals", path, "--targets", str(table), "--out", str(out),
                "--workers", "1"]) == 0
    assert "row 1: column hand.x" in capsys.readouterr().err
    assert list(pd.read_csv(out)["row"]) == [0]
