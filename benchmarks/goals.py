"""Benchmark: goals (beekin.goals) through the public API against peers, on the same targets, in the
same run, the methods interleaved target by target. Every answer is checked here by FK (beekin.fk,
after checking the peers' own models give the same FK), never by a success flag; a peer is counted
only within the same tolerances (1e-6 m, 1e-6 rad) and the joint limits.

Rows:
  two hands + gaze   Talos (example-robot-data talos_reduced.urdf, base_link to arm_left_7_link,
                     arm_right_7_link and head_2_link: 18 joints). Targets: FK of random in-limit
                     configurations (all reachable): both hands' poses and a point 1.5 m along
                     head_2_link's x axis to look at. beekin: IK(tree, goals=[Pose, Pose, LookAt]).solve.
                     mink: FrameTask per hand + LookAtTask (head x axis), mink.solve_ik (daqp,
                     ConfigurationLimit) + integrate_inplace from the middle of the limits until
                     every goal is within tolerance or --mink-iterations. mink needs a MuJoCo model:
                     the URDF is cut to the links on the three chains, its <visual> / <collision>
                     dropped (so no mesh is needed) and read with mujoco.MjModel.from_xml_string.
                     pybullet: calculateInverseKinematics2 (DIRECT), which takes several end
                     effectors by POSITION only: the hands' positions are its whole problem (no
                     hand orientation, no gaze), counted on those alone; called again from its
                     last answer up to --bullet-rounds times until within tolerance.
  free axis          UR5 (ur_description ur5_robot.urdf, base_link to tool0) and Panda
                     (panda_description panda.urdf, panda_link0 to panda_link8): the tool at p with
                     its z axis along d, the rotation about z free. beekin: IK(arm, goals=[Axis]).
                     TRAC-IK (pytracik): its Python `ik` takes no twist bounds (`cart_to_jnt`, which
                     would, takes KDL types pytracik does not expose), so it solves the full pose of
                     the sampled configuration, an answer of the same Axis target with the rotation
                     about z fixed: a stricter problem, which is all pytracik offers for it.
  toleranced         the same arms: a Bounds goal (+-2 mm, +-2 deg about each axis of the target
                     frame) against the exact Pose goal, beekin both; inside the bounds checked by FK.
  solve_all          ik.solve_all(targets=...) of the Axis goal, where this beekin has it.

Times are wall times per target of the call as a user makes it (for mink the whole loop), the
whole interleaved run repeated --rounds times: a target's time is its median over the rounds, and
success, "no answer" and "out of limits" count every attempt. Peers
start from the middle of the joint limits; beekin from its own starts with seed=i for target i.
The peers' models are checked against beekin's FK first: MuJoCo's and TRAC-IK's to 1e-9 m,
pybullet's link frames to 1e-7 m (they agree to about 5e-8 m). "no answer": the peer returned none
(TRAC-IK at its time limit); "out of limits": an answer outside the joint limits (pybullet's
calculateInverseKinematics2 ignores them unless given lowerLimits / upperLimits / jointRanges /
restPoses, its null-space mode, which reached none of 30 Talos targets within 1e-6 m in a trial).

    python benchmarks/goals.py --targets 50 --rounds 3
    python benchmarks/goals.py --quick          # 5 targets per row, 1 round

Needs the `bench` extra (pytracik, example-robot-data, mink, pybullet, qpsolvers[daqp]).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
import xml.etree.ElementTree as ET
from importlib import metadata

import numpy as np

import beekin
from beekin.goals import Axis, Bounds, LookAt, Pose

TOL = 1e-6
ROT_TOL = 1e-6
TALOS_TIPS = ("arm_left_7_link", "arm_right_7_link", "head_2_link")
ARMS = {"ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
        "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_link8")}
BOUND_M = 2e-3
BOUND_RAD = math.radians(2.0)


def robots_dir():
    return metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots")


# --------------------------------------------------------------------------- checks by FK

def angle_of(R: np.ndarray) -> float:
    """The rotation angle of R [rad], accurate near 0."""
    s = 0.5 * math.sqrt((R[2, 1] - R[1, 2]) ** 2 + (R[0, 2] - R[2, 0]) ** 2 + (R[1, 0] - R[0, 1]) ** 2)
    return math.atan2(s, 0.5 * (np.trace(R) - 1.0))


def pose_errors(T: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    return float(np.linalg.norm(T[:3, 3] - target[:3, 3])), angle_of(target[:3, :3].T @ T[:3, :3])


def gaze_error(T: np.ndarray, point: np.ndarray, axis: int = 0) -> float:
    u = point - T[:3, 3]
    a = T[:3, axis]
    return math.atan2(float(np.linalg.norm(np.cross(a, u))), float(a @ u))


def axis_errors(T: np.ndarray, p: np.ndarray, d: np.ndarray) -> tuple[float, float]:
    z = T[:3, 2]
    return float(np.linalg.norm(T[:3, 3] - p)), math.atan2(float(np.linalg.norm(np.cross(z, d))), float(z @ d))


def rotvec(R: np.ndarray) -> np.ndarray:
    angle = angle_of(R)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    n = np.linalg.norm(v)
    return v * (angle / n) if n > 1e-300 else np.zeros(3)


def bounds_excess(T: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """How far outside +-BOUND_M / +-BOUND_RAD the frame is, in the target's frame: [m], [rad]."""
    dp = target[:3, :3].T @ (T[:3, 3] - target[:3, 3])
    dr = rotvec(target[:3, :3].T @ T[:3, :3])
    return float(max(0.0, np.abs(dp).max() - BOUND_M)), float(max(0.0, np.abs(dr).max() - BOUND_RAD))


def in_limits(robot, q) -> bool:
    return q is not None and bool(np.all(q >= robot.lower - 1e-9) and np.all(q <= robot.upper + 1e-9))


# --------------------------------------------------------------------------- Talos and its peers' models

def pruned_urdf(path: str, base: str, tips) -> str:
    """The URDF cut to the links from `base` to `tips`, without <visual> / <collision> (no meshes):
    what MuJoCo and pybullet read. A <mujoco> element keeps every link a body."""
    root = ET.parse(path).getroot()
    parent_joint = {j.find("child").get("link"): j for j in root.findall("joint")}
    links, joints = {base}, set()
    for tip in tips:
        link = tip
        while link != base:
            joint = parent_joint[link]
            joints.add(joint.get("name"))
            links.add(link)
            link = joint.find("parent").get("link")
    out = ET.Element("robot", name=root.get("name"))
    ET.SubElement(ET.SubElement(out, "mujoco"), "compiler", discardvisual="true", fusestatic="false")
    for el in root:
        if (el.tag == "link" and el.get("name") in links) or (el.tag == "joint" and el.get("name") in joints):
            for sub in [s for s in el if s.tag in ("visual", "collision")]:
                el.remove(sub)
            out.append(el)
    return ET.tostring(out, encoding="unicode")


def talos_targets(tree, n: int, rng) -> list:
    out = []
    for _ in range(n):
        q = tree.lower + rng.random(tree.dof) * (tree.upper - tree.lower)
        TL, TR, TH = (beekin.fk(tree, q, link=t) for t in TALOS_TIPS)
        out.append((TL, TR, TH[:3, 3] + 1.5 * TH[:3, 0]))
    return out


def talos_check(tree, q, target) -> tuple[bool, float, float]:
    """(every goal within tolerance and q in limits, worst position error [m], worst angle error [rad])."""
    if q is None:
        return False, math.nan, math.nan, False
    TL, TR, point = target
    pl, al = pose_errors(beekin.fk(tree, q, link=TALOS_TIPS[0]), TL)
    pr, ar = pose_errors(beekin.fk(tree, q, link=TALOS_TIPS[1]), TR)
    ag = gaze_error(beekin.fk(tree, q, link=TALOS_TIPS[2]), point)
    pe, ae = max(pl, pr), max(al, ar, ag)
    return pe <= TOL and ae <= ROT_TOL and in_limits(tree, q), pe, ae, not in_limits(tree, q)


def talos_hands_check(tree, q, target) -> tuple[bool, float, float]:
    """pybullet's problem: the hands' positions only."""
    if q is None:
        return False, math.nan, math.nan, False
    pe = max(float(np.linalg.norm(beekin.fk(tree, q, link=t)[:3, 3] - T[:3, 3]))
             for t, T in zip(TALOS_TIPS[:2], target[:2]))
    return pe <= TOL and in_limits(tree, q), pe, math.nan, not in_limits(tree, q)


class MinkTalos:
    """mink on the Talos model: FrameTask per hand, LookAtTask on the head's x axis."""

    def __init__(self, tree, urdf: str, iterations: int, rng) -> None:
        import mink
        import mujoco

        self.mink, self.mujoco = mink, mujoco
        self.model = mujoco.MjModel.from_xml_string(urdf)
        self.adr = np.array([self.model.jnt_qposadr[self.model.joint(n).id] for n in tree.joint_names])
        self.bodies = [self.model.body(t).id for t in TALOS_TIPS]
        self.configuration = mink.Configuration(self.model)
        self.hands = [mink.FrameTask(t, "body", position_cost=1.0, orientation_cost=1.0) for t in TALOS_TIPS[:2]]
        self.gaze = mink.LookAtTask(TALOS_TIPS[2], "body", axis=(1.0, 0.0, 0.0), cost=1.0)
        self.tasks = [*self.hands, self.gaze]
        self.limits = [mink.ConfigurationLimit(self.model)]
        self.iterations = iterations
        self.q0 = np.zeros(self.model.nq)
        self.q0[self.adr] = 0.5 * (tree.lower + tree.upper)
        data = self.configuration.data
        for _ in range(5):  # the model's FK is beekin's
            q = tree.lower + rng.random(tree.dof) * (tree.upper - tree.lower)
            self.configuration.update(self._qpos(q))
            for t, b in zip(TALOS_TIPS, self.bodies):
                T = beekin.fk(tree, q, link=t)
                assert np.abs(data.xpos[b] - T[:3, 3]).max() < 1e-9
                assert np.abs(data.xmat[b].reshape(3, 3) - T[:3, :3]).max() < 1e-9

    def _qpos(self, q):
        out = np.zeros(self.model.nq)
        out[self.adr] = q
        return out

    def _done(self, target) -> bool:
        data = self.configuration.data
        for b, T in zip(self.bodies[:2], target[:2]):
            R = data.xmat[b].reshape(3, 3)
            if np.linalg.norm(data.xpos[b] - T[:3, 3]) > TOL or angle_of(T[:3, :3].T @ R) > ROT_TOL:
                return False
        b = self.bodies[2]
        H = np.eye(4)
        H[:3, :3], H[:3, 3] = data.xmat[b].reshape(3, 3), data.xpos[b]
        return gaze_error(H, target[2]) <= ROT_TOL

    def solve(self, target):
        """-> (q in beekin's joint order, iterations)."""
        mink, cfg = self.mink, self.configuration
        cfg.update(self.q0)
        for task, T in zip(self.hands, target[:2]):
            task.set_target(mink.SE3.from_matrix(T))
        self.gaze.set_target(target[2])
        for it in range(self.iterations):
            if self._done(target):
                return cfg.q[self.adr].copy(), it
            v = mink.solve_ik(cfg, self.tasks, 1.0, "daqp", limits=self.limits)
            cfg.integrate_inplace(v, 1.0)
        return cfg.q[self.adr].copy(), self.iterations


class BulletTalos:
    """pybullet (DIRECT) calculateInverseKinematics2 on both hands' positions."""

    def __init__(self, tree, urdf: str, rounds: int, rng) -> None:
        import pybullet as p

        self.p = p
        self.cid = p.connect(p.DIRECT)
        with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
            f.write(urdf)
        try:
            self.body = p.loadURDF(f.name, useFixedBase=True, physicsClientId=self.cid)
        finally:
            os.unlink(f.name)
        count = p.getNumJoints(self.body, physicsClientId=self.cid)
        info = [p.getJointInfo(self.body, i, physicsClientId=self.cid) for i in range(count)]
        joint_index = {i[1].decode(): i[0] for i in info}
        link_index = {i[12].decode(): i[0] for i in info}
        movable = [i[1].decode() for i in info if i[3] > -1]  # the order of IK's answer
        self.joints = [joint_index[n] for n in tree.joint_names]
        self.order = np.array([movable.index(n) for n in tree.joint_names])
        self.effectors = [link_index[t] for t in TALOS_TIPS[:2]]
        self.rounds = rounds
        self.q0 = 0.5 * (tree.lower + tree.upper)
        self.lower, self.upper = tree.lower, tree.upper
        for _ in range(5):  # the model's FK is beekin's, to 1e-7 m (pybullet's link frames agree to ~5e-8 m)
            q = tree.lower + rng.random(tree.dof) * (tree.upper - tree.lower)
            self._set(q)
            for t, x in zip(TALOS_TIPS[:2], self._positions()):
                assert np.abs(x - beekin.fk(tree, q, link=t)[:3, 3]).max() < 1e-7

    def _set(self, q) -> None:
        for j, x in zip(self.joints, q):
            self.p.resetJointState(self.body, j, float(x), physicsClientId=self.cid)

    def _positions(self):
        return [np.array(self.p.getLinkState(self.body, e, computeForwardKinematics=True, physicsClientId=self.cid)[4])
                for e in self.effectors]

    def solve(self, target):
        p = self.p
        self._set(self.q0)
        goal = [T[:3, 3].tolist() for T in target[:2]]
        q = None
        for _ in range(self.rounds):
            out = p.calculateInverseKinematics2(self.body, self.effectors, goal, maxNumIterations=1000,
                                                residualThreshold=1e-10, physicsClientId=self.cid)
            q = np.array(out)[self.order]
            self._set(q)
            if max(np.linalg.norm(x - g) for x, g in zip(self._positions(), goal)) <= TOL:
                break
        return q

    def close(self) -> None:
        self.p.disconnect(physicsClientId=self.cid)


# --------------------------------------------------------------------------- rows

def summary(task, robot, method, times, checks, ref=None, rounds: int = 1) -> dict:
    """One row: times and checks of every round (round-major); each target's time is its median
    over the rounds, success the share of all attempts."""
    ok = [c[0] for c in checks]
    t = np.median(np.array(times).reshape(rounds, -1), axis=0) * 1e3
    pe = max((c[1] for c in checks if not math.isnan(c[1])), default=math.nan)  # over the answers given
    ae = max((c[2] for c in checks if not math.isnan(c[2])), default=math.nan)
    return {"task": task, "robot": robot, "method": method, "targets": len(t), "rounds": rounds,
            "solved": 100.0 * np.mean(ok),
            "no_answer": sum(math.isnan(c[1]) for c in checks), "out_of_limits": sum(c[3] for c in checks),
            "median_ms": float(np.median(t)), "mean_ms": float(np.mean(t)), "worst_p": pe, "worst_a": ae, "ref": ref}


def row_talos(args, rng) -> list[dict]:
    path = str(robots_dir() / "talos_data/robots/talos_reduced.urdf")
    tree = beekin.load_robot(path, base="base_link", tips=list(TALOS_TIPS))
    urdf = pruned_urdf(path, "base_link", TALOS_TIPS)
    targets = talos_targets(tree, args.targets, rng)
    TL, TR, point = targets[0]
    goals = [Pose(TALOS_TIPS[0], TL), Pose(TALOS_TIPS[1], TR), LookAt(TALOS_TIPS[2], point, axis="x")]
    ik = beekin.IK(tree, goals=goals, tol=TOL, rot_tol=ROT_TOL)
    ik.solve(seed=0)  # compile / load
    peers = {}
    try:
        peers["mink"] = MinkTalos(tree, urdf, args.mink_iterations, rng)
    except ImportError as exc:
        print(f"   (mink not run: {exc})")
    try:
        peers["pybullet"] = BulletTalos(tree, urdf, args.bullet_rounds, rng)
    except ImportError as exc:
        print(f"   (pybullet not run: {exc})")
    times = {k: [] for k in ("beekin", *peers)}
    checks = {k: [] for k in times}
    iterations = []
    clock = time.perf_counter
    for _ in range(args.rounds):  # every round interleaved: each method on target i before i + 1
        for i, target in enumerate(targets):
            t0 = clock()
            r = ik.solve(targets=list(target), seed=i)
            times["beekin"].append(clock() - t0)
            checks["beekin"].append(talos_check(tree, r.q, target))
            if "mink" in peers:
                t0 = clock()
                q, its = peers["mink"].solve(target)
                times["mink"].append(clock() - t0)
                iterations.append(its)
                checks["mink"].append(talos_check(tree, q, target))
            if "pybullet" in peers:
                t0 = clock()
                q = peers["pybullet"].solve(target)
                times["pybullet"].append(clock() - t0)
                checks["pybullet"].append(talos_hands_check(tree, q, target))
    if "pybullet" in peers:
        peers["pybullet"].close()
    task = "two hands + gaze"
    rows = [summary(task, "talos", "beekin IK(goals=[Pose, Pose, LookAt]).solve", times["beekin"], checks["beekin"],
                    rounds=args.rounds)]
    if "mink" in peers:
        rows.append(summary(task, "talos", f"mink FrameTask x2 + LookAtTask (median {int(np.median(iterations))} "
                            f"iterations, cap {args.mink_iterations})", times["mink"], checks["mink"], ref=rows[0],
                            rounds=args.rounds))
    if "pybullet" in peers:
        rows.append(summary(task, "talos", "pybullet calculateInverseKinematics2 (hands' positions only)",
                            times["pybullet"], checks["pybullet"], ref=rows[0], rounds=args.rounds))
    return rows


def load_arm(name: str):
    rel, base, tip = ARMS[name]
    path = str(robots_dir() / rel)
    return beekin.load_robot(path, base_link=base, tip_link=tip), path, base, tip


def arm_targets(robot, n: int, rng) -> list[np.ndarray]:
    return [beekin.fk(robot, robot.lower + rng.random(robot.dof) * (robot.upper - robot.lower)) for _ in range(n)]


def trac_ik_of(robot, path, base, tip, rng, timeout):
    from trac_ik.trac_ik import TracIK

    solver = TracIK(base, tip, path, timeout=timeout, epsilon=5e-7, solver_type="Speed")
    assert solver.dof == robot.dof
    solver.joint_limits = (robot.lower.tolist(), robot.upper.tolist())  # its parser reads panda.urdf's as 0
    for _ in range(5):  # its chain's FK is beekin's
        q = robot.lower + rng.random(robot.dof) * (robot.upper - robot.lower)
        pos, rot = solver.fk(q)
        T = beekin.fk(robot, q)
        assert np.abs(pos - T[:3, 3]).max() < 1e-9 and np.abs(rot - T[:3, :3]).max() < 1e-9
    return solver


def row_axis(args, rng, name: str) -> tuple[list[dict], str]:
    robot, path, base, tip = load_arm(name)
    poses = arm_targets(robot, args.targets, rng)
    axis_of = [(T[:3, 3].copy(), T[:3, 2].copy()) for T in poses]
    ik = beekin.IK(robot, goals=[Axis(None, *axis_of[0], axis="z")], tol=TOL, rot_tol=ROT_TOL)
    ik.solve(seed=0)  # compile / load
    try:
        tracik = trac_ik_of(robot, path, base, tip, rng, args.tracik_timeout)
    except ImportError as exc:
        tracik = None
        print(f"   (TRAC-IK not run: {exc})")
    q0 = 0.5 * (robot.lower + robot.upper)
    times = {"beekin": [], "tracik": []}
    checks = {"beekin": [], "tracik": []}

    def check(q, target):
        if q is None:
            return False, math.nan, math.nan, False
        pe, ae = axis_errors(beekin.fk(robot, q), *target)
        return pe <= TOL and ae <= ROT_TOL and in_limits(robot, q), pe, ae, not in_limits(robot, q)

    clock = time.perf_counter
    for _ in range(args.rounds):  # every round interleaved: each method on target i before i + 1
        for i, (T, target) in enumerate(zip(poses, axis_of)):
            t0 = clock()
            r = ik.solve(targets=[target], seed=i)
            times["beekin"].append(clock() - t0)
            checks["beekin"].append(check(r.q, target))
            if tracik is not None:
                t0 = clock()
                q = tracik.ik(T[:3, 3], T[:3, :3], q0)
                times["tracik"].append(clock() - t0)
                checks["tracik"].append(check(q, target))
    rows = [summary("free axis", name, "beekin IK(goals=[Axis]).solve", times["beekin"], checks["beekin"],
                    rounds=args.rounds)]
    if tracik is not None:
        rows.append(summary("free axis", name, "TRAC-IK Speed (full pose: pytracik has no bounds)",
                            times["tracik"], checks["tracik"], ref=rows[0], rounds=args.rounds))
    solve_all_note = solve_all_row(args, ik, robot, axis_of, check, name)
    return rows, solve_all_note


def solve_all_row(args, ik, robot, axis_of, check, name):
    """ik.solve_all(targets=...) of the Axis goal (every entry read and checked by FK), and where the
    sweep runs in closed form, its coverage of a ground truth: at GROUND_TRUTH_ANGLES random spins
    about the tool axis, the spread search's every solution (beekin.solve_all, solver="hybrid",
    numerical: independent of the closed form) each matched to the nearest entry (modulo a turn)."""
    try:
        ik.solve_all(targets=[axis_of[0]], seed=0)
    except Exception as exc:  # noqa: BLE001 - any failure: the row is skipped with its reason
        return f"solve_all of an Axis goal on {name} not timed: it raised {type(exc).__name__}: {exc}"
    times, checks, counts, families, covered, truth = [], [], [], [], 0, 0
    rng = np.random.default_rng(args.seed)
    for i, target in enumerate(axis_of):
        t0 = time.perf_counter()
        sols = ik.solve_all(targets=[target], seed=i)
        qs = [np.asarray(s.q) for s in sols]
        times.append(time.perf_counter() - t0)
        entries = [check(q, target) for q in qs]
        counts.append(len(qs))
        checks.append((bool(entries) and all(e[0] for e in entries), max((e[1] for e in entries), default=math.nan),
                       max((e[2] for e in entries), default=math.nan), any(e[3] for e in entries)))
        if sols.sweep is None or i >= GROUND_TRUTH_TARGETS:
            continue
        families.append(len(sols.sweep.branches))
        table = np.array(qs)
        for angle in rng.uniform(0, 2 * math.pi, GROUND_TRUTH_ANGLES):
            pose = np.eye(4)
            pose[:3, 3] = target[0]
            pose[:3, :3] = spun(target[1], angle)
            for found in beekin.solve_all(robot, pose, solver="hybrid", tol=TOL, rot_tol=ROT_TOL, seed=0):
                if not found.success:
                    continue
                truth += 1
                apart = (table - found.q + math.pi) % (2 * math.pi) - math.pi
                covered += bool(np.abs(apart).max(axis=1).min() < COVERED_WITHIN)
    label = f"beekin ik.solve_all (median {int(np.median(counts))} answers, all checked"
    if truth:
        label += (f"; median {int(np.median(families))} families; {100 * covered / truth:.1f} % of {truth} "
                  f"ground-truth solutions within {COVERED_WITHIN} rad of an entry")
    return summary("solve_all (free axis)", name, label + ")", times, checks)


GROUND_TRUTH_TARGETS = 5  # targets whose solve_all is checked against the ground truth
GROUND_TRUTH_ANGLES = 12  # spins about the tool axis per target
COVERED_WITHIN = 0.35  # [rad] on every joint: the 64 samples are 5.6 degrees apart


def spun(direction: np.ndarray, angle: float) -> np.ndarray:
    """A rotation (3, 3) whose z axis is `direction` (unit), spun by `angle` [rad] about it."""
    z = direction / np.linalg.norm(direction)
    x = np.cross([0.0, 0.0, 1.0] if abs(z[2]) < 0.9 else [1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    c, s = math.cos(angle), math.sin(angle)
    return np.column_stack([c * x + s * y, -s * x + c * y, z])


def row_bounds(args, rng, name: str) -> list[dict]:
    robot, *_ = load_arm(name)
    poses = arm_targets(robot, args.targets, rng)
    lower = [-BOUND_M] * 3 + [-BOUND_RAD] * 3
    upper = [BOUND_M] * 3 + [BOUND_RAD] * 3
    loose = beekin.IK(robot, goals=[Bounds(None, poses[0], lower=lower, upper=upper)], tol=TOL, rot_tol=ROT_TOL)
    exact = beekin.IK(robot, goals=[Pose(None, poses[0])], tol=TOL, rot_tol=ROT_TOL)
    loose.solve(seed=0)
    exact.solve(seed=0)
    times = {"loose": [], "exact": []}
    checks = {"loose": [], "exact": []}
    clock = time.perf_counter
    for _ in range(args.rounds):  # every round interleaved: each method on target i before i + 1
        for i, T in enumerate(poses):
            t0 = clock()
            r = loose.solve(targets=[T], seed=i)
            times["loose"].append(clock() - t0)
            pe, ae = bounds_excess(beekin.fk(robot, r.q), T)
            inside = in_limits(robot, r.q)
            checks["loose"].append((pe <= TOL and ae <= ROT_TOL and inside, pe, ae, not inside))
            t0 = clock()
            r = exact.solve(targets=[T], seed=i)
            times["exact"].append(clock() - t0)
            pe, ae = pose_errors(beekin.fk(robot, r.q), T)
            inside = in_limits(robot, r.q)
            checks["exact"].append((pe <= TOL and ae <= ROT_TOL and inside, pe, ae, not inside))
    ref = summary("toleranced", name, "beekin IK(goals=[Bounds +-2 mm, +-2 deg]).solve", times["loose"],
                  checks["loose"], rounds=args.rounds)
    return [ref, summary("toleranced", name, "beekin IK(goals=[Pose]).solve (exact)", times["exact"], checks["exact"],
                         ref=ref, rounds=args.rounds)]


# --------------------------------------------------------------------------- report

GOALS = {("two hands + gaze", "mink"): 0.5, ("free axis", "TRAC-IK"): 0.3, ("toleranced", "exact"): 1.0}


def table(rows: list[dict]) -> list[str]:
    lines = ["| task | robot | method | targets | solved (FK) | no answer / out of limits | median [ms] | mean [ms] | "
             "worst error [m / rad] | median / first row's |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = f"{r['median_ms'] / r['ref']['median_ms']:.1f}x" if r["ref"] else ""
        err = f"{r['worst_p']:.1e} / {'-' if math.isnan(r['worst_a']) else format(r['worst_a'], '.1e')}"
        if r["task"] == "toleranced" and not r["ref"]:
            err = f"outside by {r['worst_p']:.1e} / {r['worst_a']:.1e}"
        lines.append(f"| {r['task']} | {r['robot']} | {r['method']} | {r['targets']} x {r['rounds']} | "
                     f"{r['solved']:.0f}% | "
                     f"{r['no_answer']} / {r['out_of_limits']} | "
                     f"{r['median_ms']:.3f} | {r['mean_ms']:.3f} | {err} | {ratio} |")
    return lines


def verdicts(rows: list[dict]) -> list[str]:
    out = []
    for r in rows:
        if not r["ref"]:
            continue
        for (task, peer), limit in GOALS.items():
            if r["task"] == task and peer in r["method"]:
                b = r["ref"]
                share = b["median_ms"] / r["median_ms"]
                mean_share = b["mean_ms"] / r["mean_ms"]
                # faster than exact: strictly below it (a tie, 1.00x, is not faster)
                met = b["solved"] == 100.0 and (share < limit if task == "toleranced" else share <= limit)
                what = "faster than exact" if task == "toleranced" else f"<= {limit}x {peer}'s median"
                out.append(f"- {task}, {r['robot']}: beekin {b['solved']:.0f}% solved ({peer}: {r['solved']:.0f}%), "
                           f"{share:.2f}x {peer}'s median time, {mean_share:.2f}x its mean (goal: 100%, {what}): "
                           f"{'met' if met else 'MISSED'}")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--targets", type=int, default=20, help="targets per row (default 20)")
    parser.add_argument("--quick", action="store_true", help="5 targets per row, 1 round")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rows", nargs="+", default=["talos", "axis", "bounds"], choices=["talos", "axis", "bounds"])
    parser.add_argument("--arms", nargs="+", default=list(ARMS), choices=list(ARMS))
    parser.add_argument("--mink-iterations", type=int, default=500)
    parser.add_argument("--rounds", type=int, default=3, help="the whole interleaved run repeated; each target's "
                        "time is its median over the rounds (default 3)")
    parser.add_argument("--bullet-rounds", type=int, default=5)
    parser.add_argument("--tracik-timeout", type=float, default=0.02, help="TRAC-IK's time limit per call [s]")
    args = parser.parse_args()
    if args.quick:
        args.targets, args.rounds = 5, 1
    rng = np.random.default_rng(args.seed)
    rows, notes, solve_all_rows = [], [], []
    if "talos" in args.rows:
        print("talos: two hands + gaze ...", flush=True)
        rows += row_talos(args, rng)
    if "axis" in args.rows:
        for name in args.arms:
            print(f"{name}: free axis ...", flush=True)
            found, extra = row_axis(args, rng, name)
            rows += found
            (notes if isinstance(extra, str) else solve_all_rows).append(extra)
    if "bounds" in args.rows:
        for name in args.arms:
            print(f"{name}: toleranced ...", flush=True)
            rows += row_bounds(args, rng, name)
    rows += solve_all_rows
    print()
    print(f"beekin {beekin.__version__}, {args.targets} targets per row x {args.rounds} rounds, seed {args.seed}; "
          f"tolerances {TOL:g} m, {ROT_TOL:g} rad. Times: each target's median over the rounds; solved, no answer, "
          "out of limits: over every attempt")
    print()
    print("\n".join(table(rows)))
    print()
    print("\n".join(verdicts(rows) + [f"- {n}" for n in notes]))


if __name__ == "__main__":
    main()
