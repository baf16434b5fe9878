"""Shared fixtures and helpers: the paper's PUMA 560, random configurations within a robot's limits,
Pinocchio frame poses, example-robot-data's folder, and the study database / process lookups of
the Ctrl-C tests."""

import os

import numpy as np
import pytest

import beekin

# The `beekin` command's notice before a first compile depends on what earlier tests left in numba's
# cache; tests of exact stderr would depend on the order. tests/test_startup.py tests the notice itself.
os.environ.setdefault("BEEKIN_NO_COMPILE_NOTICE", "1")


@pytest.fixture(scope="session")
def puma():
    return beekin.load_robot("puma560")


def random_configurations(robot, count: int, seed: int = 0) -> np.ndarray:
    """(count, n) joint vectors drawn uniformly within the robot's limits."""
    rng = np.random.default_rng(seed)
    return robot.lower + rng.random((count, robot.dof)) * (robot.upper - robot.lower)


def pinocchio_frame_pose(pin, model, data, robot, q, frame: str, base: str | None = None) -> np.ndarray:
    """(4, 4) pose [m] of Pinocchio's frame `frame` (in the world, or in frame `base` when given) with
    the Robot's joints set to q (n,) [rad or m] by name and every other joint neutral; Pinocchio
    (an independent reference, test-only) stores a continuous joint as (cos, sin)."""
    configuration = pin.neutral(model)
    for k, name in enumerate(robot.joint_names):
        joint = model.getJointId(name)
        at = model.idx_qs[joint]
        if model.nqs[joint] == 2:
            configuration[at:at + 2] = np.cos(q[k]), np.sin(q[k])
        else:
            configuration[at] = q[k]
    pin.framesForwardKinematics(model, data, configuration)
    pose = data.oMf[model.getFrameId(frame)].homogeneous
    return pose if base is None else np.linalg.solve(data.oMf[model.getFrameId(base)].homogeneous, pose)


def stored_runs(db) -> int:
    """How many runs a study database at path `db` holds, read-only (0 before it is created)."""
    import sqlite3

    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as conn:
            return conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    except sqlite3.OperationalError:  # not created yet
        return 0


def child_processes(pid: int) -> list[int]:
    """The process ids of pid's children (Linux /proc; empty where that is not available)."""
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as fh:
            return [int(x) for x in fh.read().split()]
    except OSError:
        return []


def example_robots_dir():
    """The folder of example-robot-data's robot files (a test-only reference); skips the test where
    the package is not installed."""
    from importlib import metadata
    from pathlib import Path

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (test extra)")
    return Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


def toolbox_robot_file(relative: str):
    """A robot file the Robotics Toolbox's data package (rtbdata, a test-only reference) ships, by its
    path under rtbdata/ (e.g. "armer_xarm/data/xacro/robots/xarm6/xarm6.xacro"); skips the test where
    the package is not installed."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.find_spec("rtbdata")
    if spec is None or spec.origin is None:
        pytest.skip("rtbdata (the Robotics Toolbox's robot files) is not installed (test extra)")
    return Path(spec.origin).parent / relative


def eaik_robot(robot):
    """EAIK's model (eaik.IK_Homogeneous.HomogeneousRobot, a test-only reference) of a 6-joint robot:
    for each joint a frame whose z is the joint axis, at a point on it, then the tool frame; skips
    the test where EAIK is not installed."""
    from beekin.kinematics.decompose import joint_frames

    eaik = pytest.importorskip("eaik.IK_Homogeneous")
    frames, tool = joint_frames(robot)  # (z along each joint's axis, origin on it: what EAIK reads)
    return eaik.HomogeneousRobot(np.concatenate([frames, tool[None]]))
