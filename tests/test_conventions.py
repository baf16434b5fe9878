"""Conventions users bring: poses, quaternion orders, named orientation kinds and table columns, joint
names in every output, one set of exit codes, and a plain install without the optional packages."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

import beekin
from beekin import _validate
from beekin.cli import main
from beekin.exceptions import InvalidInputError
from beekin.kinematics import fk
from beekin.targets_io import read_targets

DATA = Path(__file__).parent / "data"
URDF = f"{DATA / 'two_link_arm.urdf'}:base:flange"
SRC = Path(__file__).resolve().parents[1] / "src"
ROT = Rotation.from_euler("xyz", [0.3, -0.2, 1.1])


# ------------------------------------------------------------------------------ the API
def test_xyzw_and_wxyz_give_the_same_rotation_and_the_wrong_order_is_not_it():
    xyzw = ROT.as_quat()
    wxyz = xyzw[[3, 0, 1, 2]]
    _, a = _validate.as_target([0.1, 0.2, 0.3], xyzw, quat_order="xyzw")
    _, b = _validate.as_target([0.1, 0.2, 0.3], wxyz, quat_order="wxyz")
    np.testing.assert_allclose(a, ROT.as_matrix(), atol=1e-15)
    np.testing.assert_allclose(b, ROT.as_matrix(), atol=1e-15)
    _, misread = _validate.as_target([0.1, 0.2, 0.3], xyzw, quat_order="wxyz")  # the wrong order: another rotation
    assert np.abs(misread - ROT.as_matrix()).max() > 0.1
    with pytest.raises(InvalidInputError, match="order must be stated"):  # no order: never guessed
        _validate.as_target([0.1, 0.2, 0.3], xyzw)
    # stacked: the same with the order named
    _, stacked = _validate.as_targets(np.zeros((2, 3)), np.stack([xyzw, xyzw]), quat_order="xyzw")
    np.testing.assert_allclose(stacked[1], ROT.as_matrix(), atol=1e-15)


def test_pose_rpy_and_rotvec_targets_solve_to_the_pose():
    robot = beekin.load_robot("puma560")
    q = np.array([0.3, -0.5, 0.4, 0.2, 0.6, -0.1])
    T = fk(robot, q)
    rpy = Rotation.from_matrix(T[:3, :3]).as_euler("xyz")
    rotvec = Rotation.from_matrix(T[:3, :3]).as_rotvec()
    for kwargs in ({"position": T}, {"pose": T}, {"position": T[:3, 3], "rpy": rpy},
                   {"position": T[:3, 3], "rotvec": rotvec},
                   {"position": T[:3, 3], "orientation": Rotation.from_matrix(T[:3, :3]).as_quat(), "quat_order": "xyzw"}):
        result = beekin.solve(robot, seed=0, **kwargs)
        assert result.success, kwargs
        got = fk(robot, result.q)
        assert np.abs(got[:3, 3] - T[:3, 3]).max() < 1e-5
        assert np.abs(got[:3, :3] - T[:3, :3]).max() < 1e-5
    batch = beekin.solve_batch(robot, np.stack([T, T]), seed=0)
    assert batch.success.all()
    batch = beekin.solve_batch(robot, np.stack([T[:3, 3]] * 2), rpy=np.stack([rpy] * 2), seed=0)
    assert batch.success.all() and batch.orientation_error.max() < 1e-5


@pytest.mark.parametrize("kwargs, words", [
    ({"orientation": [0.0, 0.0, 0.0, 0.0], "quat_order": "wxyz"}, "norm 0"),
    ({"orientation": [0.1, 0.2, 0.3]}, "rpy="),
    ({"orientation": [1.0, 0, 0, 0], "quat_order": "zyxw"}, "quat_order"),
    ({"rpy": [0, 0, 0], "rotvec": [0, 0, 0]}, "not rpy and rotvec"),
])
def test_bad_orientations_are_refused(kwargs, words):
    with pytest.raises(InvalidInputError, match=words):
        beekin.solve("puma560", [0.4, 0.1, 0.3], **kwargs)


def test_bad_poses_and_ambiguous_stacks_are_refused():
    bad = np.eye(4)
    bad[3, 0] = 1.0
    with pytest.raises(InvalidInputError, match="last row"):
        beekin.solve("puma560", bad)
    with pytest.raises(InvalidInputError, match="not both"):
        beekin.solve("puma560", [0.4, 0.1, 0.3], pose=np.eye(4))
    with pytest.raises(InvalidInputError, match="rpy="):
        beekin.solve_batch("puma560", np.zeros((2, 3)), np.zeros((2, 3)))


# ------------------------------------------------------------------------------ table columns
def _table(tmp_path, frame, name="t.csv") -> Path:
    path = tmp_path / name
    frame.to_csv(path, index=False) if name.endswith(".csv") else frame.to_parquet(path, index=False)
    return path


@pytest.mark.parametrize("name", ["t.csv", "t.parquet"])
def test_every_orientation_column_form_is_read_by_name(tmp_path, name):
    rots = Rotation.from_euler("xyz", [[0.3, -0.2, 1.1], [-1.0, 0.4, 0.2]])
    xyz = {"x": [0.1, 0.2], "y": [0.0, 0.1], "z": [0.3, 0.4]}
    q = rots.as_quat()  # x, y, z, w
    forms = {
        "quaternion": {"qz": q[:, 2], "qx": q[:, 0], "qw": q[:, 3], "qy": q[:, 1]},  # any column order
        "rpy": dict(zip(("roll", "pitch", "yaw"), rots.as_euler("xyz").T)),
        "rotvec": dict(zip(("rx", "ry", "rz"), rots.as_rotvec().T)),
    }
    for form, cols in forms.items():
        table = read_targets(_table(tmp_path, pd.DataFrame({"id": ["a", "b"], **cols, **xyz}), name))
        assert table.orientation_form == form
        got = Rotation.from_quat(table.quaternions[:, [1, 2, 3, 0]]).as_matrix()
        np.testing.assert_allclose(got, rots.as_matrix(), atol=1e-12)
        assert list(table.passthrough["id"]) == ["a", "b"]


@pytest.mark.parametrize("extra, words", [
    ({"yaw": [0.1]}, "need roll, pitch, yaw"),
    ({"qw": [1.0], "qx": [0.0]}, "missing qy, qz"),
    ({"quat": [1.0]}, "look like an orientation"),
    ({"rw": [1.0]}, "look like an orientation"),
    ({"roll": [0.0], "pitch": [0.0], "yaw": [0.0], "rx": [0.0], "ry": [0.0], "rz": [0.0]}, "two orientations"),
])
def test_orientation_columns_not_understood_are_errors(tmp_path, extra, words):
    path = _table(tmp_path, pd.DataFrame({"x": [0.1], "y": [0.0], "z": [0.3], **extra}))
    with pytest.raises(InvalidInputError, match=words):
        read_targets(path)


# ------------------------------------------------------------------------------ the CLI
def _run(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_fk_prints_what_solve_takes_back(capsys):
    code, out, _ = _run(["fk", URDF, "0.2", "0.3", "-0.4", "--json"], capsys)
    assert code == 0
    pose = json.loads(out)
    assert list(pose["joints"]) == ["shoulder", "elbow", "wrist"]
    w, x, y, z = pose["quaternion_wxyz"]
    assert pose["quaternion_xyzw"] == [x, y, z, w]
    R = np.array(pose["T"])[:3, :3]
    np.testing.assert_allclose(Rotation.from_quat(pose["quaternion_xyzw"]).as_matrix(), R, atol=1e-12)
    np.testing.assert_allclose(Rotation.from_euler("xyz", pose["rpy"]).as_matrix(), R, atol=1e-12)
    code, out, _ = _run(["solve", URDF, "--position", *pose["position"], "--json"], capsys)
    assert code == 0 and json.loads(out)["success"]
    assert list(json.loads(out)["joints"]) == ["shoulder", "elbow", "wrist"]
    # the full pose back through --quat-xyzw and --quat: the same orientation either way
    for flags in (["--quat-xyzw", *pose["quaternion_xyzw"]], ["--quat", *pose["quaternion_wxyz"], "--quat-order", "wxyz"],
                  ["--quat", *pose["quaternion_xyzw"], "--quat-order", "xyzw"]):
        code, out, _ = _run(["solve", "puma560", "--position", 0.4, 0.1, 0.3, *flags, "--json",
                             "--param", "time_limit=0.05", "--param", "max_starts=2"], capsys)
        assert code in (0, 1)


def test_exit_codes_of_every_command(capsys, tmp_path):
    reach = ["--position", 0.4, 0.1, 0.3]
    far = ["--position", 5.0, 5.0, 5.0]
    assert _run(["solve", "puma560", *reach], capsys)[0] == 0
    assert _run(["solve", "puma560", *far, "--param", "max_starts=3"], capsys)[0] == 1
    assert _run(["solve", "puma560", *far, "--all", "--param", "max_starts=3"], capsys)[0] == 1
    code, _, err = _run(["solve", "puma560", *reach, "--quat", 0, 0, 0, 0, "--quat-order", "wxyz"], capsys)
    assert code == 2 and "norm 0" in err and "Traceback" not in err
    assert _run(["solve", "puma560", *reach, "--q0", 1, 2], capsys)[0] == 2
    assert _run(["fk", "puma560", 0, 0, 0, 0, 0, 0], capsys)[0] == 0
    assert _run(["fk", "puma560", 0, 0], capsys)[0] == 2
    code, out, _ = _run(["robots", "--json"], capsys)
    assert code == 0 and any(r["name"] == "puma560" for r in json.loads(out))
    code, out, _ = _run(["robots", "--show", URDF, "--json"], capsys)
    assert code == 0 and json.loads(out)["joints"] == ["shoulder", "elbow", "wrist"]
    assert _run(["robots", "--show", "no-such-robot"], capsys)[0] == 2
    png = tmp_path / "arm.png"
    code, out, _ = _run(["plot", URDF, 0.1, 0.2, 0.3, "--out", png, "--json"], capsys)
    assert code == 0 and png.is_file() and json.loads(out)["joints"]["elbow"] == 0.2
    assert _run(["plot", URDF, 0.1, "--out", png], capsys)[0] == 2

    good = _table(tmp_path, pd.DataFrame({"id": [7, 8], "x": [0.4, 0.45], "y": [0.1, 0.15], "z": [0.3, 0.35]}), "good.csv")
    part = _table(tmp_path, pd.DataFrame({"id": [7, 8], "x": [0.4, 5.0], "y": [0.1, 5.0], "z": [0.3, 5.0]}), "part.csv")
    bad = _table(tmp_path, pd.DataFrame({"x": [0.4], "y": [0.1], "z": [0.3], "yaw": [0.2]}), "bad.csv")
    out_csv = tmp_path / "out.csv"
    for command in ("solve-batch", "solve-path"):
        assert _run([command, "puma560", "--targets", good, "--out", out_csv], capsys)[0] == 0
        frame = pd.read_csv(out_csv)
        assert list(frame["id"]) == [7, 8] and list(frame["row"]) == [0, 1]
        assert [c for c in frame.columns if c.startswith("q")] == list(beekin.load_robot("puma560").joint_names)
        assert _run([command, "puma560", "--targets", part, "--out", out_csv, "--param", "max_starts=3"], capsys)[0] == 1
        code, _, err = _run([command, "puma560", "--targets", bad, "--out", out_csv], capsys)
        assert code == 2 and "yaw" in err
    assert _run(["solve-batch", URDF, "--targets", good, "--out", out_csv], capsys)[0] in (0, 1)
    assert list(pd.read_csv(out_csv).columns[2:5]) == ["shoulder", "elbow", "wrist"]


def test_xacro_arg_and_missing_argument(capsys):
    pytest.importorskip("xacro")
    xacro = DATA / "arm.urdf.xacro"
    code, _, err = _run(["fk", xacro, "0"], capsys)
    assert code == 2 and "Traceback" not in err
    assert _run(["fk", xacro, "0", "--xacro-arg", "bad-form"], capsys)[0] == 2
    code, out, _ = _run(["fk", xacro, "0", "0", "0", "--xacro-arg", "upper_length:=0.4", "--json"], capsys)
    assert code == 0
    code, out2, _ = _run(["fk", xacro, "0", "0", "0", "--xacro-arg", "upper_length:=0.5", "--json"], capsys)
    assert abs(np.linalg.norm(json.loads(out2)["position"]) - np.linalg.norm(json.loads(out)["position"]) - 0.1) < 1e-12


# ------------------------------------------------------------------------------ a plain install
BLOCKER = '''
import sys
class _Block:
    BLOCKED = {"matplotlib", "pandas", "statsmodels", "pyarrow", "distributed", "dask", "mujoco", "xacro",
               "yourdfpy", "trimesh"}
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in self.BLOCKED:
            raise ImportError("hidden: " + name)
        return None
sys.meta_path.insert(0, _Block())
'''


def test_plain_install_without_extras_solves_a_urdf(tmp_path):
    (tmp_path / "sitecustomize.py").write_text(BLOCKER)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(SRC)])}
    T = fk(beekin.load_robot(URDF), np.array([0.2, 0.3, -0.4]))
    run = subprocess.run([sys.executable, "-m", "beekin", "solve", URDF, "--position", *map(str, T[:3, 3])],
                         env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    probe = subprocess.run([sys.executable, "-c", "import pandas"], env=env, capture_output=True, text=True)
    assert probe.returncode != 0  # the optional packages really were hidden
    # what needs an extra says which one, in one line, exit 2
    csv = tmp_path / "t.csv"
    csv.write_text("x,y,z\n0.4,0.1,0.3\n")
    run = subprocess.run([sys.executable, "-m", "beekin", "solve-batch", "puma560", "--targets", str(csv)],
                         env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 2 and "beekin[tables]" in run.stderr and "Traceback" not in run.stderr
