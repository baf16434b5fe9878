"""D-H table files: TOML, YAML and JSON give the robot from_dh gives, and every error names its element."""

import json
import re

import numpy as np
import pytest

import beekin
from beekin.exceptions import RobotModelError
from beekin.robot.dh_file import load_dh_file

from conftest import random_configurations

PUMA_TOML = """
name = "puma_file"
convention = "modified"
angle_unit = "deg"
source = "Table 1 of the paper"

[[joints]]
alpha = 0
a = 0
d = 0
limits = [-160, 160]
[[joints]]
alpha = -90
a = 0
d = 0
limits = [-245, 45]
[[joints]]
alpha = 0
a = 0.4318
d = 0.1491
limits = [-45, 225]
[[joints]]
alpha = -90
a = -0.0203
d = 0.4331
limits = [-110, 170]
[[joints]]
alpha = 90
a = 0
d = 0
limits = [-100, 100]
[[joints]]
alpha = -90
a = 0
d = 0
limits = [-266, 266]

[poses]
zero = [0, 0, 0, 0, 0, 0]
"""

MIXED = {
    "convention": "standard",
    "joints": [
        {"alpha": 0.5, "a": 0.1, "d": 0.2, "theta": 0.1, "name": "waist"},
        {"alpha": -1.0, "a": 0.3, "d": 0.05, "theta": -0.4, "type": "prismatic", "limits": [0.1, 0.6]},
        {"alpha": 0.0, "a": 0.2, "d": 0.0, "type": "continuous"},
    ],
    "base": {"xyz": [0.1, 0.2, 0.3], "rpy": [0.0, 0.0, 1.0]},
    "tool": {"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]},
    "poses": {"home": [0.0, 0.3, 0.0]},
}


def test_toml_yaml_json_all_give_the_papers_puma(tmp_path, puma):
    yaml = pytest.importorskip("yaml")
    import tomllib

    data = tomllib.loads(PUMA_TOML)
    (tmp_path / "p.toml").write_text(PUMA_TOML)
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(data))
    (tmp_path / "p.json").write_text(json.dumps(data))
    qs = random_configurations(puma, 20)
    for suffix in ("toml", "yaml", "json"):
        robot = beekin.load_robot(str(tmp_path / f"p.{suffix}"))
        assert robot.name == "puma_file" and robot.source == "Table 1 of the paper"
        np.testing.assert_allclose(robot.limits, puma.limits, atol=1e-15)
        np.testing.assert_allclose(beekin.fk_batch(robot, qs), beekin.fk_batch(puma, qs), atol=1e-15)
        assert list(robot.named_poses) == ["zero"]


def test_prismatic_continuous_base_tool_and_radians(tmp_path):
    path = tmp_path / "mixed.json"
    path.write_text(json.dumps(MIXED))
    robot = load_dh_file(path)
    base = np.eye(4)
    base[:3, :3] = [[np.cos(1), -np.sin(1), 0], [np.sin(1), np.cos(1), 0], [0, 0, 1]]
    base[:3, 3] = [0.1, 0.2, 0.3]
    tool = np.eye(4)
    tool[2, 3] = 0.1
    rows = [(j["alpha"], j["a"], j["d"], j.get("theta", 0.0)) for j in MIXED["joints"]]
    expected = beekin.from_dh(rows, convention="standard", joint_types="rpr",
                              limits=[[-np.pi, np.pi], [0.1, 0.6], [-np.pi, np.pi]], base=base, tool=tool)
    assert robot.joint_names == ("waist", "q2", "q3") and robot.name == "mixed"
    assert robot.continuous.tolist() == [False, False, True]
    for q in random_configurations(robot, 10):
        np.testing.assert_allclose(beekin.fk(robot, q), beekin.fk(expected, q), atol=1e-15)


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


ONE = '[[joints]]\nalpha = 0\na = 0\nd = 0\n'


@pytest.mark.parametrize("name, text, match", [
    ("a.toml", "joints = [", r"a.toml: not valid TOML: Invalid value"),
    ("a.yaml", "joints: [a, b", r"a.yaml: not valid YAML: .*line"),
    ("a.json", '{"joints": [}', r"a.json: not valid JSON: .*line 1"),
    ("a.json", "[1, 2]", r"a.json: the file must hold a table"),
    ("a.toml", "name = 'x'", r"a.toml: 'joints' must be a non-empty list"),
    ("a.toml", ONE + "colour = 1\n", r"a.toml: joints\[0\]: unknown key\(s\) colour"),
    ("a.toml", "[[joints]]\nalpha = 0\nd = 0\n", r"a.toml: joints\[0\]: missing key 'a'"),
    ("a.toml", ONE + "[[joints]]\nalpha = 0\na = 'x'\nd = 0\n", r"a.toml: joints\[1\].a must be a number; got 'x'"),
    ("a.toml", ONE + "type = 'spherical'\n", r"joints\[0\].type is 'spherical'; allowed: revolute, prismatic, continuous"),
    ("a.toml", ONE + "type = 'prismatic'\n", r"joints\[0\]: a prismatic joint needs limits"),
    ("a.toml", ONE + "limits = [1, -1]\n", r"joints\[0\].limits \[1, -1\]: lower must be < upper"),
    ("a.toml", ONE + "limits = [1]\n", r"joints\[0\].limits must be a list of 2 numbers"),
    ("a.toml", ONE + "type = 'continuous'\nlimits = [0, 1]\n", r"a continuous joint has no limits"),
    ("a.toml", "convention = 'craig'\n" + ONE, r"convention must be 'modified' or 'standard'; got 'craig'"),
    ("a.toml", "angle_unit = 'grad'\n" + ONE, r"angle_unit must be 'rad' or 'deg'; got 'grad'"),
    ("a.toml", "size = 3\n" + ONE, r"a.toml: unknown key\(s\) size"),
    ("a.toml", ONE + "[base]\nxyz = [0, 0]\n", r"a.toml: base.xyz must be a list of 3 numbers"),
    ("a.toml", ONE + "[tool]\nmatrix = [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\n", r"tool.matrix is not a rigid transform"),
    ("a.toml", ONE + "[tool]\nquat = [1, 0, 0, 0]\n", r"tool: unknown key\(s\) quat"),
    ("a.toml", ONE + "[poses]\nup = [1, 2]\n", r"poses.up must be a list of 1 numbers"),
    ("a.toml", ONE + "[poses]\nup = [4]\n", r"poses.up\[0\] = 4 is outside joints\[0\].limits"),
    ("a.json", '{"joints": [{"alpha": NaN, "a": 0, "d": 0}]}', r"joints\[0\].alpha must be finite"),
    ("a.txt", ONE, r"unknown robot 'a.txt'|unknown robot file type '.txt'"),
])
def test_malformed_dh_file_names_the_file_and_element(tmp_path, name, text, match):
    path = _write(tmp_path, name, text)
    with pytest.raises(beekin.BeekinError, match=match):
        beekin.load_robot(str(path))


def test_missing_dh_file():
    with pytest.raises(RobotModelError, match=r"no_such.toml: no such robot file"):
        beekin.load_robot("no_such.toml")


@pytest.mark.parametrize("name, text, line", [
    ("dup.json", '{"joints": [{"alpha": 0, "a": 0.3, "a": 0.4, "d": 0}]}', None),
    ("dup.json", '{"name": "a", "joints": [{"alpha": 0, "a": 0.3, "d": 0}], "name": "b"}', None),
    ("dup.yaml", "joints:\n  - alpha: 0\n    a: 0.3\n    d: 0\n    a: 0.4\n", 5),
    ("dup.yml", "convention: modified\njoints:\n  - {alpha: 0, a: 0.3, d: 0}\nconvention: standard\n", 4),
])
def test_a_key_given_twice_is_refused_in_json_and_yaml(tmp_path, name, text, line):
    path = tmp_path / name
    path.write_text(text)
    key = "a" if "0.4" in text else ("name" if '"b"' in text else "convention")
    where = f", line {line}" if line else ""
    with pytest.raises(RobotModelError, match=rf"{re.escape(name)}{where}: .*key '{key}' is given twice"):
        load_dh_file(path)


def test_yaml_merge_keys_may_still_be_overridden(tmp_path):
    path = tmp_path / "merge.yaml"
    path.write_text("base: &b {xyz: [0, 0, 1]}\njoints:\n  - {alpha: 0, a: 0.3, d: 0}\ntool:\n  <<: *b\n  xyz: [0, 0, 2]\n")
    robot = load_dh_file(path)
    np.testing.assert_allclose(robot.tool[:3, 3], [0, 0, 2]) and np.testing.assert_allclose(robot.base[:3, 3], [0, 0, 1])


def test_fifo_folder_link_loop_and_device_robot_files_are_named_for_what_they_are(tmp_path):
    from test_targets_io import _odd_paths

    for name, why in _odd_paths(tmp_path, ".toml"):
        why = "no such robot file" if why == "no such file" else why
        with pytest.raises(RobotModelError, match=re.escape(f"{name}: {why}")):
            load_dh_file(tmp_path / name)
