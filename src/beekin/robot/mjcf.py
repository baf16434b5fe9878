"""Robots from MuJoCo MJCF models (through the ``mujoco`` package, the ``[mujoco]`` extra).

The model is compiled by MuJoCo itself, so defaults classes, includes, ``euler``/``axisangle``
orientations and the compiler's angle unit are resolved exactly as MuJoCo resolves them. The chain
is then read from the compiled body tree, following ``mj_kinematics``: a body's frame is
``Trans(body_pos) Rot(body_quat)`` in its parent's, then each of its joints in order moves it:

    hinge: Trans(p) Rot(a, q - ref) Trans(-p)     slide: Trans(a (q - ref))

with ``p`` the joint's ``pos``, ``a`` its unit ``axis`` and ``ref`` its reference position
(``qpos0``). Joint values are MuJoCo's ``qpos``; ``ref`` is folded into the fixed transforms.
"""

from __future__ import annotations

import threading
import warnings
import weakref
from pathlib import Path

import numpy as np

from ..exceptions import RobotModelError
from .model import MAX_ANGLE, MAX_LENGTH, Robot
from .trees import check_tree, children_of, default_tip, path_between, split_chain
from .urdf import ChainJoint, from_chain


def _mujoco(path):
    try:
        import mujoco
    except ImportError:
        raise RobotModelError(f"{path}: reading MuJoCo MJCF models needs the mujoco package: "
                              "pip install 'beekin[mujoco]'") from None
    return mujoco


def _pose(mujoco, pos, quat) -> np.ndarray:
    """(4, 4) = Trans(pos) Rot(quat), quat (w, x, y, z) as MuJoCo stores it."""
    out = np.eye(4)
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, np.asarray(quat, dtype=float))
    out[:3, :3] = rot.reshape(3, 3)
    out[:3, 3] = pos
    return out


def _axis_angle(mujoco, axis, angle: float) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_axisAngle2Quat(quat, np.asarray(axis, dtype=float), float(angle))
    return _pose(mujoco, np.zeros(3), quat)


def _translation(vector) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = vector
    return out


def _within(label: str, what: str, values, bound: float, unit: str) -> None:
    """The one bound of robot/model.py on a number of the compiled model, named by `what`."""
    values = np.asarray(values, dtype=float).ravel()
    if not np.all(np.isfinite(values)):
        raise RobotModelError(f"{label}: {what} {values.tolist()} is not finite")
    if np.any(np.abs(values) > bound):
        raise RobotModelError(f"{label}: {what} {values.tolist()} is beyond {bound:g} {unit}; refusing it")


def compile_mjcf(path):
    """(the compiled ``mujoco.MjModel`` of the MJCF file `path`, the warnings MuJoCo gave while
    compiling it (a tuple of str)); MuJoCo's errors as RobotModelError. MuJoCo prints its warnings
    itself (a NaN in the file, say); they are taken instead (its process-wide warning hook, set under
    a lock and put back), so that a file beekin refuses gets beekin's one-line error alone."""
    mujoco = _mujoco(path)
    path = Path(path)
    from .._files import check_input_file

    check_input_file(path, RobotModelError, "MJCF file")  # missing, a folder, a FIFO, a device: said so
    said: list[str] = []
    with _MUJOCO_WARNINGS:
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(said.append)
        try:
            return mujoco.MjModel.from_xml_path(str(path)), tuple(said)
        except Exception as exc:  # MuJoCo raises ValueError with a multi-line message
            raise RobotModelError(f"{path}: MuJoCo cannot compile the model: {' '.join(str(exc).split())}") from None
        finally:
            mujoco.set_mju_user_warning(previous)


_MUJOCO_WARNINGS = threading.Lock()  # MuJoCo's warning hook is process-wide


def load_mjcf(path, base_body: str | None = None, tip: str | None = None, *, name: str | None = None,
              chain: str | None = None) -> Robot:
    """A Robot from the chain of a MuJoCo MJCF model between two bodies.

    Args:
        path: the .xml model; its includes, meshes and other assets must be where it names them
            (MuJoCo compiles the whole model).
        base_body: the body the chain starts from (default: ``world``); the Robot's poses are in its
            frame.
        tip: the body, or a site, the chain ends at (the flange or tool frame). A site's pose in its
            body becomes the last fixed transform. Default: follow the one branch of bodies with joints
            below base_body to its single leaf body; an error names the candidates where it branches.
        name: the Robot's name (default: the model's name, else the file's stem).
        chain: instead of base_body and tip, ``"TIP"`` or ``"BASE:TIP"`` (the text after the file name
            in ``arm.xml:BASE:TIP``); names may hold ':' (``robot0:base_link:robot0:grip``).

    Hinge joints become revolute joints (limited by their ``range``; an unlimited hinge is continuous
    with [-pi, pi], as URDF continuous joints) and slide joints prismatic ones (they need a range).
    A joint of the chain coupled to another one of the chain by a linear joint equality
    (``<equality><joint joint1=... joint2=... polycoef="a0 a1 0 0 0">``) is a mimic joint: it follows
    joint2 and is no independent joint. A free or ball joint in the chain, a non-linear coupling, or a
    coupling to a joint outside the chain, is refused. Joints outside the chain are ignored whatever their type.
    """
    mujoco = _mujoco(path)
    label = str(path)
    model, said = compile_mjcf(path)
    names = []
    for i in range(model.nbody):
        body_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, i)
        names.append(body_name if body_name else f"<unnamed body {i}>")
    parent = {names[i]: names[int(model.body_parentid[i])] for i in range(1, model.nbody)}
    check_tree(label, names, parent, what="body")
    children = children_of(names, parent)
    index = {body_name: i for i, body_name in enumerate(names)}
    valid = ", ".join(n for n in names if not n.startswith("<"))
    if chain is not None:
        if base_body is not None or tip is not None:
            raise RobotModelError(f"{label}: give the chain either as {chain!r} or as base body and tip, not both")
        base_body, tip = split_chain(label, chain, index.__contains__,
                                     lambda n: n in index or mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n) >= 0,
                                     what="body")
    base_body = names[0] if base_body is None else base_body
    if base_body not in index:
        raise RobotModelError(f"{label}: unknown base body {base_body!r}; bodies: {valid}")
    site_pose = None
    if tip is None:
        tip_body = default_tip(label, base_body, children, lambda b: model.body_jntnum[index[b]] > 0, what="body")
    elif tip in index:
        tip_body = tip
    else:
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, tip)
        if site < 0:
            raise RobotModelError(f"{label}: unknown tip {tip!r}: neither a body nor a site; bodies: {valid}")
        tip_body = names[int(model.site_bodyid[site])]
        _within(label, f"site {tip!r} pos", model.site_pos[site], MAX_LENGTH, "m")
        site_pose = _pose(mujoco, model.site_pos[site], model.site_quat[site])
    coupled = {}  # follower joint id -> (equality index, leader joint id, polycoef)
    for e in range(model.neq):
        if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT and model.eq_active0[e]:
            coupled[int(model.eq_obj1id[e])] = (e, int(model.eq_obj2id[e]), np.array(model.eq_data[e][:5], dtype=float))
    kinds = {int(mujoco.mjtJoint.mjJNT_HINGE): "hinge", int(mujoco.mjtJoint.mjJNT_SLIDE): "slide",
             int(mujoco.mjtJoint.mjJNT_BALL): "ball", int(mujoco.mjtJoint.mjJNT_FREE): "free"}
    chain: list[ChainJoint] = []
    for body_name in path_between(label, base_body, tip_body, parent, what="body"):
        b = index[body_name]
        _within(label, f"body {body_name!r} pos", model.body_pos[b], MAX_LENGTH, "m")
        chain.append(ChainJoint(body_name, "fixed", _pose(mujoco, model.body_pos[b], model.body_quat[b])))
        for j in range(int(model.body_jntadr[b]), int(model.body_jntadr[b] + model.body_jntnum[b])):
            jname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"<unnamed joint {j}>"
            kind = kinds[int(model.jnt_type[j])]
            if kind in ("free", "ball"):
                raise RobotModelError(f"{label}: the chain passes through the {kind} joint {jname!r} of body "
                                      f"{body_name!r}; a chain may only hold hinge and slide joints: choose a base "
                                      f"body at or below {body_name!r}")
            mimic = None
            if j in coupled:
                mimic = _equality_mimic(mujoco, model, label, jname, j, *coupled[j])
            axis = np.array(model.jnt_axis[j], dtype=float)
            ref = float(model.qpos0[model.jnt_qposadr[j]])
            limited = bool(model.jnt_limited[j])
            bound, unit = (MAX_ANGLE, "rad") if kind == "hinge" else (MAX_LENGTH, "m")
            _within(label, f"joint {jname!r} pos", model.jnt_pos[j], MAX_LENGTH, "m")
            _within(label, f"joint {jname!r} ref", ref, bound, unit)
            if limited:
                _within(label, f"joint {jname!r} range", model.jnt_range[j], bound, unit)
            lower, upper = (float(model.jnt_range[j][0]), float(model.jnt_range[j][1])) if limited else (-np.pi, np.pi)
            if limited and not lower < upper:
                raise RobotModelError(f"{label}: joint {jname!r} range [{lower:g}, {upper:g}] is empty; lower must be < upper")
            if kind == "hinge":
                anchor = np.array(model.jnt_pos[j], dtype=float)
                chain.append(ChainJoint(f"{jname} anchor", "fixed", _translation(anchor)))
                chain.append(ChainJoint(jname, "revolute" if limited else "continuous",
                                        _axis_angle(mujoco, axis, -ref), axis, lower, upper, mimic, label))
                chain.append(ChainJoint(f"{jname} anchor back", "fixed", _translation(-anchor)))
            else:
                if not limited:
                    raise RobotModelError(f"{label}: slide joint {jname!r} in the chain has no range; a prismatic "
                                          f"joint needs limits [m] (give it range=\"LOWER UPPER\")")
                chain.append(ChainJoint(jname, "prismatic", _translation(-ref * axis), axis, lower, upper, mimic, label))
    if site_pose is not None:
        chain.append(ChainJoint(tip, "fixed", site_pose))
    tip_name = tip if tip is not None else tip_body
    if not any(j.kind != "fixed" for j in chain):
        raise RobotModelError(f"{label}: the chain {base_body!r} -> {tip_name!r} has no joint")
    robot_name = name or _model_name(path) or Path(path).stem
    robot = from_chain(chain, name=robot_name, source=f"MJCF {Path(path).name}, chain {base_body} -> {tip_name}")
    # For the collision geometry (robot/collision.py): the compiled model and the chain's bodies.
    CHAIN_SOURCES[robot] = (label, model, tuple(chain), names, parent)
    for text in said:  # a model beekin takes: MuJoCo's warnings passed on
        warnings.warn(f"{label}: MuJoCo: {text}", RuntimeWarning, stacklevel=2)
    return robot


CHAIN_SOURCES: "weakref.WeakKeyDictionary[Robot, tuple]" = weakref.WeakKeyDictionary()


def _equality_mimic(mujoco, model, label: str, jname: str, j: int, e: int, leader: int, poly: np.ndarray) -> tuple:
    """The (leader name, multiplier, offset) of chain joint `j` (named `jname`) from the joint
    equality `e`: MuJoCo's y - y0 = a0 + a1 (x - x0) + a2 (x - x0)^2 + ..., y0 and x0 the joints'
    qpos0 (the chain's q is qpos), so q_j = a1 q_leader + a0 + y0 - a1 x0. Only a linear coupling to
    another joint is a mimic joint; anything else is refused."""
    ename = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_EQUALITY, e) or f"<unnamed equality {e}>"
    if leader < 0:
        raise RobotModelError(f"{label}: joint {jname!r} in the chain is held fixed by the joint equality {ename!r} "
                              f"(no joint2); only a coupling to another joint (a mimic joint) is supported")
    if np.any(poly[2:] != 0.0):
        raise RobotModelError(f"{label}: joint {jname!r} in the chain is coupled by the joint equality {ename!r} with "
                              f"polycoef {poly.tolist()}: only linear couplings (a2 = a3 = a4 = 0) are supported")
    lname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, leader) or f"<unnamed joint {leader}>"
    y0 = float(model.qpos0[model.jnt_qposadr[j]])
    x0 = float(model.qpos0[model.jnt_qposadr[leader]])
    return lname, float(poly[1]), float(poly[0] + y0 - poly[1] * x0)


def _model_name(path) -> str | None:
    from lxml import etree

    try:
        return etree.parse(str(path)).getroot().get("model")
    except (OSError, etree.XMLSyntaxError):
        return None
