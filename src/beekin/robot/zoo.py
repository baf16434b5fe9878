"""The model zoo: the paper's PUMA 560 and well-known arms, each citing its source (SI units, rad).

``puma560_corke``, ``stanford``, ``ur5`` and ``panda`` carry exactly the parameters of the Robotics
Toolbox for Python's D-H models (``roboticstoolbox.models.DH``, version 1.5.0), so that their forward
kinematics agree (tests/test_zoo.py checks it to 1e-12). ``iiwa14`` is the ROS-Industrial URDF of
the KUKA LBR iiwa 14 R820 (as shipped in rtb-data and used by ``roboticstoolbox.models.URDF.LBR``),
packed through the chain reduction of ``beekin.robot.urdf``.
"""

from __future__ import annotations

import numpy as np

from .catalogue import ZOO
from .registry import register
from .model import Robot, from_dh
from .transforms import rot_z, trans
from .urdf import ChainJoint, from_chain, origin_transform

_PI = np.pi
_DEG = np.pi / 180.0
_INCH = 0.0254


@register("puma560")
def puma560() -> Robot:
    """PUMA 560 exactly as Table 1 of Cavdar & Alavi Milani (Craig's modified D-H)."""
    deg = _DEG
    rows = [  # alpha_{i-1} [rad], a_{i-1} [m], d_i [m], theta offset [rad]
        (0.0, 0.0, 0.0, 0.0),
        (-90 * deg, 0.0, 0.0, 0.0),
        (0.0, 0.4318, 0.1491, 0.0),
        (-90 * deg, -0.0203, 0.4331, 0.0),
        (90 * deg, 0.0, 0.0, 0.0),
        (-90 * deg, 0.0, 0.0, 0.0),
    ]
    limits = np.array([[-160, 160], [-245, 45], [-45, 225], [-110, 170], [-100, 100], [-266, 266]]) * deg
    return from_dh(
        rows,
        convention="modified",
        limits=limits,
        name="puma560",
        named_poses={"zero": np.zeros(6)},
        source=ZOO["puma560"].source,
    )


@register("puma560_corke")
def puma560_corke() -> Robot:
    """PUMA 560, standard D-H, as Corke's Robotics Toolbox (``models.DH.Puma560``)."""
    rows = [  # alpha_i, a_i, d_i, theta_i
        (_PI / 2, 0.0, 26.45 * _INCH, 0.0),
        (0.0, 0.4318, 0.0, 0.0),
        (-_PI / 2, 0.0203, 0.15005, 0.0),
        (_PI / 2, 0.0, 0.4318, 0.0),
        (-_PI / 2, 0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0, 0.0),
    ]
    limits = np.array([[-160, 160], [-45, 225], [-225, 45], [-110, 170], [-100, 100], [-266, 266]]) * _DEG
    return from_dh(
        rows, convention="standard", limits=limits, name="puma560_corke",
        named_poses={
            "qz": np.zeros(6),
            "qr": np.array([0, _PI / 2, -_PI / 2, 0, 0, 0]),
            "qs": np.array([0, 0, -_PI / 2, 0, 0, 0]),
            "qn": np.array([0, _PI / 4, -_PI, 0, _PI / 4, 0]),
        },
        source=ZOO["puma560_corke"].source,
    )


@register("stanford")
def stanford() -> Robot:
    """Stanford arm (joint 3 prismatic), standard D-H, as the Robotics Toolbox (``models.DH.Stanford``)."""
    rows = [  # alpha_i, a_i, d_i (offset of q for the prismatic joint), theta_i
        (-_PI / 2, 0.0, 0.412, 0.0),
        (_PI / 2, 0.0, 0.154, 0.0),
        (0.0, 0.0203, 0.0, -_PI / 2),
        (-_PI / 2, 0.0, 0.0, 0.0),
        (_PI / 2, 0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0, 0.0),
    ]
    limits = np.array([
        [-170 * _DEG, 170 * _DEG], [-170 * _DEG, 170 * _DEG], [12 * _INCH, (12 + 38) * _INCH],
        [-170 * _DEG, 170 * _DEG], [-90 * _DEG, 90 * _DEG], [-170 * _DEG, 170 * _DEG],
    ])
    return from_dh(
        rows, convention="standard", joint_types=["r", "r", "p", "r", "r", "r"], limits=limits,
        name="stanford",
        named_poses={"home": np.array([0, 0, 12 * _INCH, 0, 0, 0])},  # toolbox qz with joint 3 at its lower limit
        source=ZOO["stanford"].source,
    )


@register("ur5")
def ur5() -> Robot:
    """Universal Robots UR5, standard D-H, as the Robotics Toolbox (``models.DH.UR5``)."""
    a = [0.0, -0.42500, -0.39225, 0.0, 0.0, 0.0]
    d = [0.089459, 0.0, 0.0, 0.10915, 0.09465, 0.0823]
    alpha = [_PI / 2, 0.0, 0.0, _PI / 2, -_PI / 2, 0.0]
    rows = [(alpha[i], a[i], d[i], 0.0) for i in range(6)]
    limits = np.tile([-2 * _PI, 2 * _PI], (6, 1))  # UR5 data sheet: +-360 deg on every joint
    return from_dh(
        rows, convention="standard", limits=limits, name="ur5",
        named_poses={"qz": np.zeros(6), "qr": np.array([180, 0, 0, 0, 90, 0]) * _DEG},
        source=ZOO["ur5"].source,
    )


@register("panda")
def panda() -> Robot:
    """Franka Emika Panda (7 DOF), modified D-H with the hand offset, as the Robotics Toolbox
    (``models.DH.Panda``)."""
    rows = [  # alpha_{i-1}, a_{i-1}, d_i, theta_i
        (0.0, 0.0, 0.333, 0.0),
        (-_PI / 2, 0.0, 0.0, 0.0),
        (_PI / 2, 0.0, 0.316, 0.0),
        (_PI / 2, 0.0825, 0.0, 0.0),
        (-_PI / 2, -0.0825, 0.384, 0.0),
        (_PI / 2, 0.0, 0.0, 0.0),
        (_PI / 2, 0.088, 0.107, 0.0),
    ]
    limits = np.array([
        [-2.8973, 2.8973], [-1.7628, 1.7628], [-2.8973, 2.8973], [-3.0718, -0.0698],
        [-2.8973, 2.8973], [-0.0175, 3.7525], [-2.8973, 2.8973],
    ])
    tool = trans(z=0.103) @ rot_z(-_PI / 4)
    return from_dh(
        rows, convention="modified", limits=limits, tool=tool, name="panda",
        named_poses={"qr": np.array([0, -0.3, 0, -2.2, 0, 2.0, _PI / 4])},  # the toolbox qz violates joints 4, 6 limits
        source=ZOO["panda"].source,
    )


@register("iiwa14")
def iiwa14() -> Robot:
    """KUKA LBR iiwa 14 R820 (7 DOF), the ROS-Industrial URDF chain base_link -> tool0."""
    joints = [  # name, xyz of the origin [m], axis, limit [rad]
        ("joint_a1", (0.0, 0.0, 0.0), (0, 0, 1), 2.9668),
        ("joint_a2", (-0.00043624, 0.0, 0.36), (0, 1, 0), 2.0942),
        ("joint_a3", (0.0, 0.0, 0.0), (0, 0, 1), 2.9668),
        ("joint_a4", (0.00043624, 0.0, 0.42), (0, -1, 0), 2.0942),
        ("joint_a5", (0.0, 0.0, 0.0), (0, 0, 1), 2.9668),
        ("joint_a6", (0.0, 0.0, 0.4), (0, 1, 0), 2.0942),
        ("joint_a7", (0.0, 0.0, 0.0), (0, 0, 1), 3.0541),
    ]
    chain = [ChainJoint(n, "revolute", origin_transform(xyz), np.array(axis, dtype=float), -lim, lim)
             for n, xyz, axis, lim in joints]
    chain.append(ChainJoint("joint_a7-tool0", "fixed", origin_transform((0.0, 0.0, 0.126))))
    return from_chain(
        chain, name="iiwa14",
        named_poses={"qz": np.zeros(7), "qr": np.array([0, -0.3, 0, -1.9, 0, 1.5, _PI / 4])},
        source=ZOO["iiwa14"].source,
    )


# --------------------------------------------------------------------------- tip frames, in words

# The tip frame of each zoo robot (what beekin.fk returns), for `beekin robots --show NAME`.
TIP_FRAMES = {
    "puma560": "frame {6} of the paper's Table 1 (Craig's modified D-H): at the wrist centre, where joints "
               "4, 5 and 6 meet; no tool offset",
    "puma560_corke": "standard D-H frame 6 of the toolbox model: at the wrist centre; no tool offset",
    "stanford": "standard D-H frame 6 of the toolbox model: at the wrist centre; no tool offset",
    "ur5": "standard D-H frame 6 of the toolbox model: the tool flange, on the last joint's axis",
    "panda": "the toolbox model's tool frame: D-H frame 7 (the flange) then TransZ(0.103) RotZ(-pi/4), the "
             "centre between the fingers of Franka's hand",
    "iiwa14": "tool0 of the ROS-Industrial file: link_7 then TransZ(0.126), the flange",
}

# Zoo robots modelled on a community file: where that file's usual tip frames lie relative to the zoo
# robot's tip frame, as (4, 4) [m] in the tip frame, measured by benchmarks/zoo_frames.py (fk_zoo(q)^-1
# @ base_in_zoo^-1 @ T_file(q), the same at 200 random configurations) and checked by tests/test_zoo.py.
COMMUNITY_FRAMES = {
    "panda": {
        "label": "example-robot-data's panda.urdf",
        "file": "example-robot-data:cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf",
        "base": "panda_link0", "base_in_zoo": np.eye(4),
        "frames": {"panda_link8": trans(z=-0.103) @ rot_z(_PI / 4), "panda_hand": trans(z=-0.103),
                   "panda_hand_tcp": trans(z=0.0004)},
    },
    "iiwa14": {
        "label": "the ROS-Industrial lbr_iiwa_14_r820.urdf (as in rtb-data)",
        "file": "rtb-data:rtbdata/xacro/kuka_description/kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf",
        "base": "base_link", "base_in_zoo": np.eye(4),
        "frames": {"link_7": trans(z=-0.126), "tool0": np.eye(4)},
    },
}
