import json
import subprocess
import sys

import numpy as np
import pytest

import beekin
from beekin.cli import main


def run_cli(*args):
    """Run the real console entry point in a subprocess: (exit status, stdout, stderr)."""
    proc = subprocess.run([sys.executable, "-m", "beekin.cli", *args], capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def test_solve_json_has_the_documented_keys(capsys):
    target = beekin.fk("puma560" and beekin.load_robot("puma560"), [0.2, -0.4, 0.6, 0.1, 0.3, 0.0])[:3, 3]
    assert main(["solve", "puma560", "--position", *map(str, target), "--seed", "3", "--json", "--solver", "mabc", "--param", "mcn=80"]) in (0, 1)  # 1 when the small budget misses the tolerance
    out = json.loads(capsys.readouterr().out)
    for key in ("q", "position_error", "success", "status", "nfev", "nit", "time_s", "solver", "robot", "params"):
        assert key in out
    assert out["robot"] == "puma560" and out["solver"] == "mabc" and out["params"]["mcn"] == 80
    reached = beekin.fk(beekin.load_robot("puma560"), out["q"])[:3, 3]
    assert out["position_error"] == pytest.approx(np.linalg.norm(reached - target), abs=1e-15)
    assert out["success"] == (out["position_error"] <= 1e-6)


def test_solve_table_output(capsys):
    assert main(["solve", "puma560", "--position", "0.4", "0.1", "0.2", "--seed", "1", "--solver", "mabc", "--param", "mcn=20"]) in (0, 1)  # 1 when the small budget misses the tolerance
    text = capsys.readouterr().out
    assert "position error" in text and "mabc" in text


def test_fk_json_and_degrees(capsys):
    assert main(["fk", "puma560", "0", "0", "90", "0", "0", "0", "--deg", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "puma560"
    np.testing.assert_allclose(out["q"], [0, 0, np.pi / 2, 0, 0, 0])
    np.testing.assert_allclose(out["T"], beekin.fk(beekin.load_robot("puma560"), out["q"]), atol=1e-15)


def test_robots_lists_puma(capsys):
    assert main(["robots"]) == 0
    assert "puma560" in capsys.readouterr().out


def test_unreachable_target_reports_failure(capsys):
    assert main(["solve", "puma560", "--position", "5", "0", "0", "--json", "--solver", "mabc", "--param", "mcn=10"]) == 1  # ran, target not reached
    out = json.loads(capsys.readouterr().out)
    assert out["success"] is False and out["position_error"] > 4


@pytest.mark.parametrize("args, needle", [
    (["solve", "puma560", "--position", "1", "nan", "0"], "not a finite number"),
    (["solve", "puma560", "--position", "1", "0"], "--position"),
    (["solve", "puma561", "--position", "1", "0", "0"], "unknown robot 'puma561'"),
    (["solve", "puma560", "--position", "1", "0", "0", "--solver", "xyz"], "unknown solver 'xyz'"),
    (["solve", "puma560", "--position", "1", "0", "0", "--param", "mr=2"], "mr=2.0 is out of range"),
    (["solve", "puma560", "--position", "1", "0", "0", "--param", "sn=1"], "sn=1 is out of range"),
    (["solve", "puma560", "--position", "1", "0", "0", "--solver", "mabc", "--param", "mcn=0"], "mcn=0 is out of range"),
    (["solve", "puma560", "--position", "1", "0", "0", "--param", "zzz=1"], "unknown parameter 'zzz'"),
    (["solve", "puma560", "--position", "1", "0", "0", "--param", "mr"], "NAME=VALUE"),
    (["solve", "puma560", "--position", "1", "0", "0", "--param", "mr=abc"], "not a number"),
    (["fk", "puma560", "0", "0", "0"], "must have 6 values"),
    (["fk", "puma560", "0", "0", "0", "0", "0", "inf"], "not a finite number"),
    (["fk", "nobot", "0"], "unknown robot"),
])
def test_bad_input_exits_2_with_one_line_and_no_traceback(capsys, args, needle):
    with pytest.raises(SystemExit) as exc_info:
        code = main(args)
        raise SystemExit(code)
    assert exc_info.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_console_script_in_a_subprocess():
    code, out, err = run_cli("solve", "puma560", "--position", "0.4", "0.1", "nan")
    assert code == 2 and "Traceback" not in err and "not a finite number" in err
    code, out, err = run_cli("fk", "puma560", "0", "0", "0", "0", "0", "0", "--json")
    assert code == 0 and json.loads(out)["robot"] == "puma560"


def test_unwritable_output_file_is_one_line_exit_2(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    code = main(["plot", "puma560", "0", "0", "0", "0", "0", "0", "--out", str(blocker / "arm.png")])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_every_command_that_takes_a_robot_says_a_xacro_file_is_a_program():
    """A xacro file runs as a program when it is read: the --help of every command that takes a robot
    (each has --xacro-arg) says so, and so does docs/robots.md."""
    import argparse
    from pathlib import Path

    from beekin.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    takes_robot = set()
    for name, parser in sub.choices.items():
        if any("--xacro-arg" in action.option_strings for action in parser._actions):
            text = " ".join(parser.format_help().split())
            assert "a xacro file is a program" in text and "load only xacro files you trust" in text, name
            takes_robot.add(name)
    assert {"robots", "fk", "solve", "solve-batch", "solve-path", "plot", "compare", "study", "view"} <= takes_robot
    docs = " ".join((Path(__file__).parents[1] / "docs" / "robots.md").read_text().split())
    assert "A xacro file is a program: load only xacro files you trust." in docs
