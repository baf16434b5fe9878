"""`beekin robots --show NAME`: one robot's table, limits, named poses, base and tool."""

from __future__ import annotations

import numpy as np

from ..orientation import matrix_to_rpy
from ..robot.model import PRISMATIC, Robot


def _frame_text(matrix: np.ndarray) -> str:
    xyz = " ".join(f"{v:.6g}" for v in matrix[:3, 3])
    rpy = " ".join(f"{v + 0.0:.6g}" for v in np.rad2deg(matrix_to_rpy(matrix[:3, :3])))
    return f"xyz [m] {xyz}; rpy [deg] {rpy}"


def _joint_text(robot: Robot, i: int, value: float) -> str:
    return f"{value:.4g} m" if robot.dof_types[i] == PRISMATIC else f"{np.rad2deg(value):.4g}°"


def robot_title(asked: str, robot: Robot) -> str:
    """How a robot is titled: a built-in one by its name, one from a file by the file (and the name inside
    it), so that a file's robot called "panda" is never taken for the zoo's."""
    from ..robot.library import robot_names

    if isinstance(asked, str) and asked in robot_names() and asked == robot.name:
        return f"{robot.name} (built-in)"
    import os

    path = os.fspath(asked) if not isinstance(asked, str) else asked
    return f"{path} (robot {robot.name!r} of the file)"


def _tip_lines(asked: str, robot: Robot) -> list[str]:
    """The tip frame in words; for a zoo robot modelled on a community file, where that file's usual tip
    frames lie in it (measured by benchmarks/zoo_frames.py)."""
    from ..robot.library import robot_names
    from ..robot.zoo import COMMUNITY_FRAMES, TIP_FRAMES

    if not (isinstance(asked, str) and asked in robot_names()):
        tip = robot.source.rpartition(" -> ")[2] if " -> " in robot.source else None
        return [f"tip frame: link {tip!r} of the file" + (" with the tool" if not np.allclose(robot.tool, np.eye(4)) else "")] \
            if tip else []
    lines = [f"tip frame (what fk returns and solve places): {TIP_FRAMES[asked]}"] if asked in TIP_FRAMES else []
    entry = COMMUNITY_FRAMES.get(asked)
    if entry is not None:
        lines.append(f"{entry['label']}, joint values the same, its frames in this tip frame:")
        for frame, offset in entry["frames"].items():
            lines.append(f"  {frame}: {_frame_text(offset)}")
    return lines


def closed_form_text(robot: Robot) -> str | None:
    """How solver "analytic" and solve_all list a 6-joint robot's every solution, in words: its
    closed-form family (or 1-D search), its nominal family when a calibration moved it off one, or
    none; None for other robots."""
    if robot.dof != 6:
        return None
    from ..exceptions import RobotModelError
    from ..kinematics.decompose import decompose, near_decompose

    try:
        return f"closed form: {decompose(robot).name}"
    except RobotModelError:
        pass
    try:
        near = near_decompose(robot)
    except RobotModelError:
        return "closed form: none (solve_all lists the solutions by a spread search)"
    return (f"closed form: none exact; its nominal chain ({near.nominal.name}, within {1e3 * near.length_tol:g} mm "
            f"and {np.rad2deg(near.angle_tol):g} deg) solved and polished on the true chain")


def show_robot(robot: Robot, asked: str | None = None) -> int:
    from rich.table import Table

    from .output import console as make_console
    from .output import text

    asked = robot.name if asked is None else asked
    console = make_console()  # every name from a file goes in as text(): printed literally
    console.print(text(robot_title(asked, robot), "bold") + text(f": {robot.dof} joints, convention {robot.convention}"))
    if robot.source:
        console.print(text(f"source: {robot.source}"))
    for line in _tip_lines(asked, robot):
        console.print(text(line))
    family = closed_form_text(robot)
    if family is not None:
        console.print(text(family))
    table = Table(title="joints")
    table.add_column("#")
    table.add_column("name")
    table.add_column("type")
    if robot.dh is not None:
        prev = "_{i-1}" if robot.convention == "modified" else "_i"
        for column in (f"alpha{prev} [deg]", f"a{prev} [m]", "d [m]", "theta [deg]"):
            table.add_column(text(column))
    else:
        table.add_column("fixed transform before the joint (its z axis is the joint axis)")
    table.add_column("lower")
    table.add_column("upper")
    for i in range(robot.dof):
        kind = "prismatic" if robot.dof_types[i] == PRISMATIC else ("continuous" if robot.continuous[i] else "revolute")
        cells = [str(i + 1), text(robot.joint_names[i]), kind]  # names from files print literally
        if robot.dh is not None:
            alpha, a, d, theta = robot.dh[i]
            cells += [f"{np.rad2deg(alpha):.4g}", f"{a:.6g}", f"{d:.6g}", f"{np.rad2deg(theta):.4g}"]
        else:
            cells.append(text(_frame_text(robot.pre[i if robot.coupling is None else robot.coupling.independent[i]])))
        cells += [_joint_text(robot, i, robot.lower[i]), _joint_text(robot, i, robot.upper[i])]
        table.add_row(*cells)
    console.print(table)
    if robot.coupling is not None:
        c = robot.coupling
        for i, name in enumerate(c.names):
            if i not in c.independent:
                console.print(text(f"mimic joint {name}: {c.multiplier[i]:g} x {robot.joint_names[c.source[i]]} "
                                   f"+ {c.offset[i]:g}"))
    for label, matrix in (("base", robot.base), ("post (flange)", robot.post), ("tool", robot.tool)):
        if not np.allclose(matrix, np.eye(4)):
            console.print(text(f"{label}: {_frame_text(matrix)}"))
    if robot.named_poses:
        poses = Table(title="named poses")
        poses.add_column("name")
        poses.add_column("q")
        for name, q in robot.named_poses.items():
            poses.add_row(text(name), "  ".join(_joint_text(robot, i, v) for i, v in enumerate(q)))
        console.print(poses)
    return 0
