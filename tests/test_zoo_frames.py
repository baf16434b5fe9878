"""The zoo robots' tip frames said plainly: where the community files' usual tip frames lie relative
to them (checked against the files at random configurations), and `beekin robots --show` titles."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import beekin
from beekin.cli import main
from beekin.robot.zoo import COMMUNITY_FRAMES, TIP_FRAMES

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


@pytest.mark.parametrize("name", sorted(COMMUNITY_FRAMES))
def test_stated_offsets_hold_at_random_configurations(name):
    zoo_frames = pytest.importorskip("zoo_frames")
    from importlib import metadata

    try:
        path, rows = zoo_frames.measure(name, count=40, seed=3)
    except metadata.PackageNotFoundError:  # the file's package is a test extra
        pytest.skip(f"{COMMUNITY_FRAMES[name]['file']} not installed")
    assert path.is_file()
    for frame, offset, spread, from_stated in rows:
        assert spread < 1e-12, (frame, spread)  # one fixed transform: the same joint values mean the same pose
        assert from_stated < 1e-12, (frame, from_stated)


def test_every_zoo_robot_states_its_tip_frame():
    assert set(TIP_FRAMES) == set(beekin.robot_names())


def test_robots_show_states_the_tip_frame_and_the_community_frames(capsys):
    assert main(["robots", "--show", "panda"]) == 0
    out = capsys.readouterr().out
    assert "panda (built-in)" in out
    assert "tip frame (what fk returns and solve places): the toolbox model's tool frame" in out
    assert "example-robot-data's panda.urdf, joint values the same" in out
    assert "panda_hand_tcp: xyz [m] 0 0 0.0004; rpy [deg] 0 0 0" in out
    assert "panda_hand: xyz [m] 0 0 -0.103; rpy [deg] 0 0 0" in out


def test_a_file_robot_is_titled_by_its_file(tmp_path, capsys):
    text = (Path(__file__).parent / "data" / "two_link_arm.urdf").read_text()
    import re

    text = re.sub(r'<robot name="[^"]*"', '<robot name="panda"', text, count=1)
    path = tmp_path / "my_panda.urdf"
    path.write_text(text)
    assert main(["robots", "--show", str(path)]) == 0
    out = capsys.readouterr().out
    assert "(built-in)" not in out and "tip frame (what fk" not in out
    assert f"{path} (robot 'panda' of the file)" in out.replace("\n", "")
    assert "tip frame: link" in out
