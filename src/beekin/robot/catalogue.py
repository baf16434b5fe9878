"""What `beekin robots` lists of each built-in robot: its joint count, convention and source, written
here without numpy so that the listing builds no robot (building the zoo's iiwa14 needs scipy, and
numpy alone costs more than the rest of the command). ``beekin.robot.zoo`` takes each robot's source
from here; tests/test_zoo.py checks every entry against the robot its builder makes."""

from __future__ import annotations

from typing import NamedTuple


class ZooEntry(NamedTuple):
    """One built-in robot as the listing shows it.

    Attributes:
        dof: the number of independent joints (the robot's ``dof``).
        convention: "standard", "modified" (D-H) or "chain" (built from a joint chain).
        source: where the robot's parameters come from (the robot's ``source``).
    """

    dof: int
    convention: str
    source: str


ZOO: dict[str, ZooEntry] = {
    "puma560": ZooEntry(6, "modified", (
        "T. Cavdar, M. M. R. Alavi Milani, 'A New Heuristic Approach for Inverse Kinematics of Robot "
        "Arms', Table 1 (after J. J. Craig, Introduction to Robotics, PUMA 560, modified D-H)"
    )),
    "puma560_corke": ZooEntry(6, "standard", (
        "P. Corke, Robotics Toolbox for Python 1.5.0, roboticstoolbox.models.DH.Puma560 (after "
        "P. Corke & B. Armstrong-Helouvry, 'A search for consensus among model parameters reported "
        "for the PUMA 560 robot', ICRA 1994); shoulder 26.45 in above the mounting surface"
    )),
    "stanford": ZooEntry(6, "standard", (
        "Robotics Toolbox for Python 1.5.0, roboticstoolbox.models.DH.Stanford (after R. Paul, "
        "'Modelling, trajectory calculation and servoing of a computer controlled arm', Stanford "
        "AIM-177, 1972, Fig. 2.3); prismatic joint 3 range 12-50 in"
    )),
    "ur5": ZooEntry(6, "standard", (
        "Robotics Toolbox for Python 1.5.0, roboticstoolbox.models.DH.UR5 (Universal Robots, "
        "'Parameters for calculations of kinematics and dynamics'); limits +-360 deg from the UR5 "
        "data sheet (the toolbox model has none)"
    )),
    "panda": ZooEntry(7, "modified", (
        "Robotics Toolbox for Python 1.5.0, roboticstoolbox.models.DH.Panda (Franka Emika, "
        "https://frankaemika.github.io/docs/control_parameters.html); tool = TransZ(0.103) RotZ(-pi/4)"
    )),
    "iiwa14": ZooEntry(7, "chain", (
        "ROS-Industrial kuka_experimental, kuka_lbr_iiwa_support/urdf/lbr_iiwa_14_r820_macro.xacro "
        "(as in rtb-data; roboticstoolbox.models.URDF.LBR, whose qr pose is used), chain base_link -> tool0"
    )),
}
"""Built-in robot name -> what the listing shows of it, one entry for each builder of the zoo."""


def zoo_names() -> list[str]:
    """Names of the built-in robots, sorted (the same as ``beekin.robot.robot_names()``)."""
    return sorted(ZOO)
