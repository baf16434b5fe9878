"""CLI for any arm: orientation flags, robots --show, beekin plot, robot files as ROBOT."""

import json
from importlib import resources

import numpy as np
import pytest

import beekin
from beekin.cli import main
from beekin.orientation import geodesic_angle, matrix_to_quat, matrix_to_rpy

URDF = str(resources.files("beekin") / "data" / "ur5.urdf")


def _target(name, q):
    pose = beekin.fk(beekin.load_robot(name), q)
    return pose, [str(v) for v in pose[:3, 3]]


@pytest.mark.parametrize("flag", ["--quat", "--rpy", "--matrix"])
def test_solve_full_pose_json(capsys, flag):
    pose, position = _target("panda", [0.1, -0.3, 0.2, -2.0, 0.1, 1.8, 0.5])
    values = {"--quat": matrix_to_quat(pose[:3, :3]), "--rpy": matrix_to_rpy(pose[:3, :3]),
              "--matrix": pose[:3, :3].ravel()}[flag]
    order = ["--quat-order", "wxyz"] if flag == "--quat" else []
    argv = ["solve", "panda", "--position", *position, flag, *(repr(float(v)) for v in values), *order, "--rot-tol", "0.01",
            "--seed", "2", "--solver", "mabc", "--param", "mcn=40", "--json"]
    assert main(argv) in (0, 1)  # 1 when the budget misses the tolerance
    out = json.loads(capsys.readouterr().out)
    reached = beekin.fk(beekin.load_robot("panda"), out["q"])
    assert out["orientation_error"] == pytest.approx(geodesic_angle(pose[:3, :3], reached[:3, :3]), abs=1e-9)
    assert out["position_error"] == pytest.approx(np.linalg.norm(reached[:3, 3] - pose[:3, 3]), abs=1e-12)
    assert out["success"] == (out["position_error"] <= 1e-6 and out["orientation_error"] <= 0.01)


def test_solve_position_only_json_has_no_orientation_error(capsys):
    assert main(["solve", "ur5", "--position", "0.3", "0.2", "0.4", "--json", "--solver", "mabc", "--param", "mcn=10"]) in (0, 1)  # 1 when the budget misses the tolerance
    assert "orientation_error" not in json.loads(capsys.readouterr().out)


def test_solve_table_shows_orientation_error(capsys):
    assert main(["solve", "ur5", "--position", "0.3", "0.2", "0.4", "--rpy", "0", "3.14159", "0",
                 "--solver", "mabc", "--param", "mcn=10"]) in (0, 1)  # 1 when the budget misses the tolerance
    text = capsys.readouterr().out
    assert "orientation error (rad)" in text and "rot_tol" in text


def test_solve_and_fk_take_robot_files(capsys, tmp_path):
    assert main(["fk", URDF, "0", "0", "0", "0", "0", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "ur5_urdf"
    path = tmp_path / "arm.toml"
    path.write_text("[[joints]]\nalpha = 0\na = 0.5\nd = 0\n[[joints]]\nalpha = 0\na = 0.3\nd = 0\n")
    assert main(["solve", str(path), "--position", "0.6", "0.2", "0", "--json", "--seed", "1"]) in (0, 1)  # 1 when the budget misses the tolerance
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "arm" and len(out["q"]) == 2


def test_robots_show(capsys):
    assert main(["robots", "--show", "stanford"]) == 0
    text = capsys.readouterr().out
    assert "prismatic" in text and "0.3048 m" in text and "home" in text and "Robotics Toolbox" in text
    assert main(["robots", "--show", URDF]) == 0
    text = capsys.readouterr().out
    assert "shoulder_pan_joint" in text and "chain" in text
    assert "closed form: axes 2, 3, 4 parallel, axes 5 and 6 intersecting" in text  # how solve_all lists it


def test_plot_writes_a_png(capsys, tmp_path):
    out = tmp_path / "arm.png"
    assert main(["plot", "puma560_corke", "0", "45", "-180", "0", "45", "0", "--deg",
                 "--target", "0.5", "0.1", "0.6", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("args, needle", [
    (["solve", "panda", "--position", "0.3", "0", "0.5", "--quat", "1", "1", "0", "0", "--quat-order", "wxyz"], "norm 1.41421"),
    (["solve", "panda", "--position", "0.3", "0", "0.5", "--matrix", "1", "0", "0", "0", "1", "0", "0", "0", "2"],
     "not a rotation matrix"),
    (["solve", "panda", "--position", "0.3", "0", "0.5", "--rpy", "0", "nan", "0"], "not a finite number"),
    (["solve", "panda", "--position", "0.3", "0", "0.5", "--rpy", "0", "0", "0", "--quat", "1", "0", "0", "0", "--quat-order", "wxyz"],
     "not allowed with argument"),
    (["solve", "panda", "--position", "0.3", "0", "0.5", "--rot-tol", "-1"], "rot_tol must be a finite number >= 0"),
    (["robots", "--show", "pandaa"], "unknown robot 'pandaa'"),
    (["plot", "panda", "0", "0", "--out", "x.png"], "q must have 7 values"),
    (["plot", "ur5", "0", "0", "0", "0", "0", "0", "--out", "x.jpg"], "use a .png, .pdf or .svg"),
    (["plot", "ur5", "0", "0", "0", "0", "0", "0", "--out", "/dev/null/x.png"], "'/dev/null' is a file, not a folder"),
    (["fk", "missing.urdf", "0"], "missing.urdf: no such URDF file"),
])
def test_bad_input_exits_2_with_one_line(capsys, args, needle):
    with pytest.raises(SystemExit) as exc_info:
        raise SystemExit(main(args))
    assert exc_info.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
