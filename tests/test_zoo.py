"""The model zoo against the Robotics Toolbox for Python (an independent implementation)."""

import warnings

import numpy as np
import pytest

import beekin
from beekin.robot.limits import within_limits

from conftest import random_configurations

ZOO = ["puma560", "puma560_corke", "stanford", "ur5", "panda", "iiwa14"]


@pytest.fixture(scope="module")
def rtb_models():
    rtb = pytest.importorskip("roboticstoolbox")
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    return {
        "puma560_corke": (rtb.models.DH.Puma560(), None),
        "stanford": (rtb.models.DH.Stanford(), None),
        "ur5": (rtb.models.DH.UR5(), None),
        "panda": (rtb.models.DH.Panda(), None),
        "iiwa14": (rtb.models.URDF.LBR(), "tool0"),
    }


@pytest.mark.parametrize("name", ["puma560_corke", "stanford", "ur5", "panda", "iiwa14"])
def test_fk_matches_the_robotics_toolbox(rtb_models, name):
    robot = beekin.load_robot(name)
    model, end = rtb_models[name]
    assert model.n == robot.dof
    for q in random_configurations(robot, 40, seed=7):
        expected = model.fkine(q).A if end is None else model.fkine(q, end=end).A
        np.testing.assert_allclose(beekin.fk(robot, q), expected, rtol=0, atol=1e-12)
    if name != "ur5":  # the toolbox's UR5 has no limits: see test_ur5_limits_are_the_data_sheets
        np.testing.assert_allclose(robot.limits, np.asarray(model.qlim).T, atol=1e-12)


def test_ur5_limits_are_the_data_sheets():
    # Universal Robots UR5 technical specifications: working range +-360 degrees on every joint.
    data_sheet_deg = np.array([[-360.0, 360.0]] * 6)
    np.testing.assert_allclose(np.rad2deg(beekin.load_robot("ur5").limits), data_sheet_deg, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["puma560_corke", "stanford", "ur5", "panda", "iiwa14"])
def test_named_poses_are_the_toolboxs(rtb_models, name):
    robot = beekin.load_robot(name)
    model, _ = rtb_models[name]
    for pose, q in robot.named_poses.items():
        if pose in model.configs:
            np.testing.assert_allclose(q, model.configs[pose], atol=1e-15)


def test_puma560_of_the_paper_agrees_with_corkes_puma_on_the_arm_geometry():
    # Both describe the same arm: a2 = 0.4318 m, the 0.4318 m forearm and the 0.0203 m elbow offset.
    paper, corke = beekin.load_robot("puma560"), beekin.load_robot("puma560_corke")
    assert paper.dh[2, 1] == corke.dh[1, 1] == 0.4318
    assert abs(paper.dh[3, 1]) == corke.dh[2, 1] == 0.0203


@pytest.mark.parametrize("name", ZOO)
def test_every_model_cites_a_source_and_its_poses_lie_within_limits(name):
    robot = beekin.load_robot(name)
    assert robot.source and name in beekin.robot_names()
    assert robot.named_poses
    for q in robot.named_poses.values():
        assert within_limits(robot, q)


def test_the_listing_catalogue_is_what_each_builder_makes():
    """`beekin robots` prints the catalogue without building the robots: every entry must be its robot's."""
    from beekin.robot.catalogue import ZOO as LISTED, zoo_names

    assert zoo_names() == beekin.robot_names() == sorted(ZOO)
    for name, entry in LISTED.items():
        robot = beekin.load_robot(name)
        assert (entry.dof, entry.convention, entry.source) == (robot.dof, robot.convention, robot.source), name


def test_stanford_has_its_prismatic_joint():
    robot = beekin.load_robot("stanford")
    assert robot.joint_types.tolist() == [0, 0, 1, 0, 0, 0]
    q = np.array([0.1, 0.2, 0.5, 0.3, 0.4, 0.5])
    dq = np.zeros(6)
    dq[2] = 0.1  # extending joint 3 moves the flange 0.1 m along the joint's z axis
    p0, p1 = beekin.fk(robot, q), beekin.fk(robot, q + dq)
    np.testing.assert_allclose(np.linalg.norm(p1[:3, 3] - p0[:3, 3]), 0.1, atol=1e-15)


def test_papers_puma560_matches_the_toolbox_built_from_table_1(rtb_models):
    rtb = pytest.importorskip("roboticstoolbox")
    robot = beekin.load_robot("puma560")
    links = [rtb.RevoluteMDH(alpha=alpha, a=a, d=d, offset=theta) for alpha, a, d, theta in robot.dh]
    model = rtb.DHRobot(links)
    for q in random_configurations(robot, 40, seed=8):
        np.testing.assert_allclose(beekin.fk(robot, q), model.fkine(q).A, rtol=0, atol=1e-12)
