"""Benchmark: collision-free IK through the public API (beekin.solve with a scene), against the
Robotics Toolbox's ik_LM and TRAC-IK (pytracik), each with random restarts until an answer is
collision-free (every answer checked with the same geometry), on the same targets, in the same run.

    python benchmarks/collision_ik.py --targets 100                      # every scenario
    python benchmarks/collision_ik.py --scenario puma-shelf --targets 100
    python benchmarks/collision_ik.py --pairs-only                       # [internal] clearance kernel
    python benchmarks/collision_ik.py --ablation --targets 100   # and [internal] the hybrid's collision measures
    python benchmarks/collision_ik.py --ablation-only --repeats 9 --targets 100   # [internal] those alone
    python benchmarks/collision_ik.py --overhead --repeats 5 --targets 100   # beekin.solve's time outside the search

Scenarios (margin 1 cm, self-collision on):
  puma-table   the PUMA 560 (capsules along its links, 5 cm) reaching under a table top;
  puma-shelf   the PUMA 560 reaching into a shelf between two boards (its back wall behind them);
  puma-pillar  the PUMA 560 reaching past a pillar, targets behind it;
  panda-base   the Panda of example-robot-data (panda_collision.urdf, its SRDF pairs) with a floor,
               targets within 0.3 m of its base axis (the hand folded back towards its own base).
Targets are full poses (--pose full, the default; TRAC-IK solves full poses only) or tool positions
(--pose position) of random collision-free configurations in the scenario's region, kept only where
the nearest unconstrained solution collides: beekin.solve without the scene (its descents start near
the middle of the limits) returns a colliding answer. Configurations are drawn uniformly, in blocks,
up to --max-draws per scenario; the run says how many were drawn and how many targets it found (a
scenario may give fewer than --targets: its figures are then over the targets found). A solution is counted when it is within tol
(and rot_tol) by beekin's FK and every checked pair clears the margin. Each peer restarts from fresh
uniform random configurations until it has one, up to --cap-ms per target; beekin.solve is called
once per target (the hybrid's own restarts and colony), and for arms with a closed form (the PUMA
560) also with solver="analytic" (every branch checked for clearance, the collision-free one nearest
the middle of the limits). Reported per method: the share solved within
each per-target budget, the median time, and the time by which 99% of the targets are solved.
Needs the `bench` extra (roboticstoolbox-python, pytracik, example-robot-data).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings

import numpy as np

import beekin
from beekin.problem import IKProblem  # the peers' answers re-checked with the same geometry; the --ablation figures (internal)

BUDGETS_MS = (0.5, 1.0, 2.0, 5.0, 20.0)


# --------------------------------------------------------------------------- scenarios

def _puma(scene):
    robot = beekin.load_robot("puma560")
    return robot, beekin.RobotGeometry.skeleton(robot, 0.05), scene


def puma_table():
    """A table top at z = -0.25 m in front of the arm; targets under it."""
    scene = beekin.Scene(margin=0.01).add_box([0.55, 0.0, -0.25], [0.5, 1.2, 0.05], name="table")
    region = lambda p: 0.35 < p[0] < 0.75 and abs(p[1]) < 0.5 and -0.6 < p[2] < -0.32  # noqa: E731
    return (*_puma(scene), region)


def puma_shelf():
    """A shelf: two boards 0.35 m apart, 0.35 m deep, its back wall; targets between the boards."""
    scene = (beekin.Scene(margin=0.01)
             .add_box([0.6, 0.0, -0.15], [0.35, 0.8, 0.03], name="lower board")
             .add_box([0.6, 0.0, 0.2], [0.35, 0.8, 0.03], name="upper board")
             .add_box([0.8, 0.0, 0.025], [0.03, 0.8, 0.4], name="back wall"))
    region = lambda p: 0.4 < p[0] < 0.78 and abs(p[1]) < 0.4 and -0.13 < p[2] < 0.18  # noqa: E731
    return (*_puma(scene), region)


def puma_pillar():
    """A pillar 0.45 m in front of the base, off to the side; targets behind it."""
    scene = beekin.Scene(margin=0.01).add_capsule([0.4, 0.2, -0.8], [0.4, 0.2, 0.8], 0.06, name="pillar")
    region = lambda p: p[0] > 0.45 and 0.2 < p[1] < 0.6 and abs(p[2]) < 0.4  # noqa: E731
    return (*_puma(scene), region)


def panda_base():
    from importlib import metadata
    from pathlib import Path

    from beekin.robot.collision import collision_from_urdf

    root = Path(metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots/panda_description"))
    robot = beekin.load_robot(f"{root / 'urdf' / 'panda_collision.urdf'}:panda_link0:panda_link8")
    geometry = collision_from_urdf(robot, srdf=root / "srdf" / "panda.srdf")
    # the floor 12 cm under the base plate: panda_link1's capsule reaches 9 cm below it
    scene = beekin.Scene(margin=0.01).add_halfspace([0, 0, 1], -0.12, name="floor")
    region = lambda p: np.hypot(p[0], p[1]) < 0.3  # noqa: E731
    return robot, geometry, scene, region


SCENARIOS = {"puma-table": puma_table, "puma-shelf": puma_shelf, "puma-pillar": puma_pillar, "panda-base": panda_base}


# --------------------------------------------------------------------------- peers

def ets_of(robot):
    """The Robotics Toolbox ETS of a beekin robot's chain, base @ pre[0] Rz(q0) pre[1] ... post @ tool
    (exact; revolute joints only), checked against beekin's FK."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    assert not robot.joint_types.any()
    ets = rtb.ETS()
    for k in range(robot.dof):
        fixed = robot.base @ robot.pre[0] if k == 0 else robot.pre[k]
        ets = ets * rtb.ET.SE3(SE3(fixed, check=False)) * rtb.ET.Rz()
    ets = ets * rtb.ET.SE3(SE3(robot.post @ robot.tool, check=False))
    ets.qlim = np.stack([robot.lower, robot.upper])
    q = robot.lower + np.random.default_rng(0).random((20, robot.dof)) * (robot.upper - robot.lower)
    assert max(np.abs(ets.eval(x) - beekin.fk(robot, x)).max() for x in q) < 1e-9
    return ets


def _origin(T) -> str:
    from beekin.orientation import matrix_to_rpy

    return (f'<origin xyz="{" ".join(f"{v:.17g}" for v in T[:3, 3])}" '
            f'rpy="{" ".join(f"{v:.17g}" for v in matrix_to_rpy(T[:3, :3]))}"/>')


def chain_urdf(robot) -> str:
    """A URDF of the chain: base_link, one revolute joint about z per joint placed by pre[k] (the
    first by base @ pre[0]), and a fixed tool_link at post @ tool (revolute joints only)."""
    links = ['<link name="base_link"/>'] + [f'<link name="l{k}"/>' for k in range(robot.dof)] + ['<link name="tool_link"/>']
    joints = []
    for k in range(robot.dof):
        fixed = robot.base @ robot.pre[0] if k == 0 else robot.pre[k]
        parent = "base_link" if k == 0 else f"l{k - 1}"
        joints.append(f'<joint name="j{k}" type="revolute"><parent link="{parent}"/><child link="l{k}"/>'
                      f'{_origin(fixed)}<axis xyz="0 0 1"/><limit lower="{robot.lower[k]:.17g}" '
                      f'upper="{robot.upper[k]:.17g}" effort="1" velocity="1"/></joint>')
    joints.append(f'<joint name="tool" type="fixed"><parent link="l{robot.dof - 1}"/><child link="tool_link"/>'
                  f'{_origin(robot.post @ robot.tool)}</joint>')
    return '<robot name="chain">' + "".join(links + joints) + "</robot>"


def trac_ik_of(robot, tol, solver_type="Speed", timeout=0.005):
    """A TRAC-IK solver (pytracik, Speed mode unless told) on the chain's URDF, its FK checked
    against beekin's."""
    from trac_ik.trac_ik import TracIK

    assert not robot.joint_types.any()
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(chain_urdf(robot))
    try:
        solver = TracIK("base_link", "tool_link", f.name, timeout=timeout, epsilon=0.5 * tol, solver_type=solver_type)
    finally:
        os.unlink(f.name)
    q = robot.lower + np.random.default_rng(1).random((20, robot.dof)) * (robot.upper - robot.lower)
    for x in q:
        pos, rot = solver.fk(x)
        T = beekin.fk(robot, x)
        assert np.abs(pos - T[:3, 3]).max() < 1e-9 and np.abs(rot - T[:3, :3]).max() < 1e-9
    return solver


# --------------------------------------------------------------------------- the run

def _errors(robot, q, pose, full):
    T = beekin.fk(robot, q)
    pe = float(np.linalg.norm(T[:3, 3] - pose[:3, 3]))
    if not full:
        return pe, 0.0
    c = (np.trace(pose[:3, :3].T @ T[:3, :3]) - 1.0) / 2.0
    return pe, float(np.arccos(np.clip(c, -1.0, 1.0)))


def run_scenario(name, args, rng):
    robot, geometry, scene, region = SCENARIOS[name]()
    full = args.pose == "full"
    check = IKProblem.create(robot, [0.4, 0.0, 0.0], geometry=geometry, scene=scene, self_collision=True)
    margin = scene.margin
    span = robot.upper - robot.lower
    tol, rot_tol = args.tol, args.rot_tol

    def solved(q, pose):
        if np.any(q < robot.lower) or np.any(q > robot.upper):
            return False
        pe, ae = _errors(robot, q, pose, full)
        return pe <= tol and ae <= rot_tol and check.clearance(q)[0] >= margin

    def target_of(pose):
        return dict(pose=pose) if full else dict(position=pose[:3, 3])

    # targets whose nearest unconstrained solution collides: uniform configurations (drawn in
    # blocks, FK and clearance in one compiled call a block) whose tool lies in the region and
    # which are collision-free themselves, kept when beekin.solve without the scene answers in collision
    poses = []
    drawn = candidates = plain_solved = 0
    while len(poses) < args.targets and drawn < args.max_draws:
        qs = robot.lower + rng.random((min(20000, args.max_draws - drawn), robot.dof)) * span
        drawn += len(qs)
        frames = beekin.fk_batch(robot, qs)
        inside = np.array([region(p) for p in frames[:, :3, 3]], dtype=bool)
        free = np.zeros(len(qs), dtype=bool)
        free[inside] = check.min_clearances(qs[inside]) >= margin
        for pose in frames[free]:
            if len(poses) >= args.targets:
                break
            candidates += 1
            plain = beekin.solve(robot, **target_of(pose), seed=len(poses), tol=tol, rot_tol=rot_tol)
            plain_solved += plain.success
            if plain.success and check.clearance(plain.q)[0] < margin:
                poses.append(pose)
    print(f"\n== {name} ({robot.name}, {robot.dof} joints, {args.pose} targets): {len(poses)} targets "
          f"(of {args.targets} asked) whose nearest unconstrained solution collides: {drawn} configurations "
          f"drawn, {candidates} of them collision-free with the tool in the region tried, {plain_solved} of "
          f"those solved without the scene, {len(poses)} of these in collision")
    if len(poses) < args.targets:
        print(f"   fewer targets than asked: the figures below are over {len(poses)} targets "
              f"(raise --max-draws for more)")
    if not poses:
        return None
    if args.ablation_only:
        ablation(robot, poses, full, geometry, scene, tol, rot_tol, solved, args.repeats)
        return None
    if args.overhead:
        overhead(robot, poses, full, geometry, scene, tol, rot_tol, args.repeats)
        return None

    cap = args.cap_ms * 1e-3
    ets = ets_of(robot)
    mask = [1, 1, 1, 1, 1, 1] if full else [1, 1, 1, 0, 0, 0]

    def lm_once(pose, q0):
        sol = ets.ik_LM(pose, q0=q0, ilimit=30, slimit=1, tol=0.5 * min(tol, rot_tol) ** 2, mask=mask,
                        joint_limits=True)  # tol is on E = 0.5 e^T W e
        return np.asarray(sol.q, dtype=float)

    peers = {"rtb ik_LM + restarts": lm_once}
    if full:
        tracik = trac_ik_of(robot, min(tol, rot_tol))
        peers["TRAC-IK + restarts"] = lambda pose, q0: tracik.ik(pose[:3, 3], pose[:3, :3], q0)
    else:
        print("   (TRAC-IK solves full poses only: not run on position targets)")

    def restarts(once, pose):
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < cap:
            q = once(pose, robot.lower + rng.random(robot.dof) * span)
            if q is not None and solved(q, pose):
                return time.perf_counter() - t0
        return np.inf

    beekin.solve(robot, **target_of(poses[0]), geometry=geometry, scene=scene, self_collision=True, seed=0)  # compile
    closed_form = full and _has_closed_form(robot)
    if closed_form:  # every closed-form branch checked for clearance, the collision-free one nearest the middle
        beekin.solve(robot, **target_of(poses[0]), geometry=geometry, scene=scene, self_collision=True,
                     solver="analytic")
    labels = ["beekin.solve (wall)", "beekin.solve (time_s)", *(["beekin analytic (wall)"] if closed_form else []),
              *peers]
    first_peer = labels.index(next(iter(peers)))
    runs = np.empty((args.repeats, len(labels), len(poses)))
    for rep in range(args.repeats):  # interleaved: every method on target i before target i + 1
        for i, pose in enumerate(poses):
            t0 = time.perf_counter()
            res = beekin.solve(robot, **target_of(pose), geometry=geometry, scene=scene, self_collision=True, seed=i,
                               tol=tol, rot_tol=rot_tol)
            wall = time.perf_counter() - t0
            ok = res.success and solved(res.q, pose)
            runs[rep, 0, i] = wall if ok else np.inf
            runs[rep, 1, i] = res.time_s if ok else np.inf
            if closed_form:
                t0 = time.perf_counter()
                res = beekin.solve(robot, **target_of(pose), geometry=geometry, scene=scene, self_collision=True,
                                   solver="analytic", tol=tol, rot_tol=rot_tol)
                wall = time.perf_counter() - t0
                runs[rep, 2, i] = wall if (res.success and solved(res.q, pose)) else np.inf
            for k, once in enumerate(peers.values()):
                runs[rep, first_peer + k, i] = restarts(once, pose)
    # per target, the median over the repeats (beekin's answer is the same each time: only its time varies)
    times = dict(zip(labels, np.median(runs, axis=0)))
    print(f"   per-target times: median of {args.repeats} interleaved repeats")
    if args.ablation:
        ablation(robot, poses, full, geometry, scene, tol, rot_tol, solved, args.repeats)

    def at99(t):
        v = np.percentile(t, 99)
        return f"{v * 1e3:.3f} ms" if np.isfinite(v) else f"> {args.cap_ms:g} ms"

    header = "   method                   solved  median     99% by     " + "  ".join(f"<={b:g}ms" for b in BUDGETS_MS)
    print(header)
    for label, t in times.items():
        finite = t[np.isfinite(t)]
        med = f"{np.median(t) * 1e3:.3f} ms" if np.isfinite(np.median(t)) else "inf"
        print(f"   {label:24s} {len(finite) / len(t):6.1%}  {med:10s} {at99(t):10s} "
              + "  ".join(f"{np.mean(t <= b * 1e-3):7.1%}" for b in BUDGETS_MS))
    for mine in ("beekin.solve (wall)", "beekin analytic (wall)"):
        if mine not in times:
            continue
        b = labels.index(mine)
        for label in peers:
            p99, b99 = np.percentile(times[label], 99), np.percentile(times[mine], 99)
            ratio = b99 / p99 if np.isfinite(p99) else 0.0
            k = labels.index(label)
            each = []  # the same ratio within each repeat (the spread); "-" where the peer missed 99 %
            for r in range(args.repeats):
                mine_r, peer_r = np.percentile(runs[r, b], 99), np.percentile(runs[r, k], 99)
                each.append(mine_r / peer_r if np.isfinite(peer_r) else np.nan)
            print(f"   {mine} time to 99% / {label} time to 99%: "
                  + (f"{ratio:.3f}" if np.isfinite(b99) else "beekin did not reach 99%")
                  + ("" if np.isfinite(p99) else f" (the peer did not reach 99% within {args.cap_ms:g} ms)")
                  + f"; repeat by repeat: {' '.join('-' if np.isnan(v) else f'{v:.3f}' for v in each)}")
    return times


def overhead(robot, poses, full, geometry, scene, tol, rot_tol, repeats):
    """beekin.solve's time outside its compiled call: the wall time around beekin.solve less the
    result's time_s, target after target with nothing run between the calls (unlike the
    comparison, where the peers run between them), the target given as pose= and as position and
    orientation; medians over the targets and `repeats` repeats."""
    kw = dict(geometry=geometry, scene=scene, self_collision=True, tol=tol, rot_tol=rot_tol)
    forms = {"pose=": lambda p: dict(pose=p)} if full else {}
    forms["position, orientation"] = ((lambda p: dict(position=p[:3, 3].copy(), orientation=p[:3, :3].copy()))
                                      if full else (lambda p: dict(position=p[:3, 3].copy())))
    for form in forms.values():
        beekin.solve(robot, **form(poses[0]), seed=0, **kw)
    out = {label: ([], []) for label in forms}
    for _ in range(repeats):
        for i, pose in enumerate(poses):
            for label, form in forms.items():
                args = form(pose)
                t0 = time.perf_counter()
                res = beekin.solve(robot, **args, seed=i, **kw)
                wall = time.perf_counter() - t0
                out[label][0].append(wall)
                out[label][1].append(res.time_s)
    print("   beekin.solve back to back (nothing between the calls), medians over targets and repeats:")
    for label, (wall, inner) in out.items():
        wall, inner = np.array(wall), np.array(inner)
        print(f"      target as {label:22s} wall {np.median(wall) * 1e3:.3f} ms, time_s {np.median(inner) * 1e3:.3f} ms,"
              f" wall - time_s {np.median(wall - inner) * 1e6:.1f} us")


def _has_closed_form(robot) -> bool:
    """True when beekin's closed form solves the robot's chain (solver="analytic")."""
    from beekin.kinematics.decompose import decompose

    try:
        decompose(robot)
    except Exception:
        return False
    return True


def _variant(dispatcher, **replace):
    """A fresh compiled copy of a numba function with some of its globals replaced (the ablation)."""
    import types

    import numba as nb

    fn = dispatcher.py_func
    return nb.njit(nogil=True)(types.FunctionType(fn.__code__, {**fn.__globals__, **replace}, fn.__name__,
                                                  fn.__defaults__, fn.__closure__))


def ablation(robot, poses, full, geometry, scene, tol, rot_tol, solved, repeats):
    """[internal] The hybrid kernel as beekin.solve runs it, against copies without one of its
    collision measures: fresh starts alternating central and uniform after a descent reached the
    target in collision (instead of uniform only), and (arms of 7 joints or more) the null-space
    clearing steered by central differences of the penalty (2 n evaluations a step) instead of the
    compiled gradient: same records, seeds and targets, interleaved; success re-checked as for
    every method."""
    from beekin import _seeding
    from beekin._kernels import hybrid as kernel
    from beekin.solvers.base import as_kernel_int
    from beekin.solvers.hybrid import HybridParams, hybrid_config

    config = hybrid_config(HybridParams())
    variants = {"as shipped": kernel.hybrid,
                "central fresh starts after a collision": _variant(kernel.hybrid, COLLIDED_UNIFORM=False)}
    if robot.dof >= kernel.CLEAR_MIN_JOINTS:  # the null-space clearing runs on these arms only
        variants["clearing by central differences"] = _variant(
            kernel.hybrid, clear_in_null_space=_variant(kernel.clear_in_null_space, CLEAR_GRADIENT=False))
    records = [IKProblem.create(robot, p[:3, 3], orientation=p[:3, :3] if full else None, geometry=geometry,
                                scene=scene, self_collision=True, tol=tol, rot_tol=rot_tol).record for p in poses]
    start = np.empty(0)
    for fn in variants.values():
        fn(records[0], full, tol, rot_tol, config, start, 0)  # compile
    out = {k: np.empty((repeats, len(poses))) for k in variants}
    for rep in range(repeats):
        for i, rec in enumerate(records):
            seed = as_kernel_int(int(_seeding.kernel_seed(i)))
            for label, fn in variants.items():
                t0 = time.perf_counter()
                q = fn(rec, full, tol, rot_tol, config, start, seed)[0]
                dt = time.perf_counter() - t0
                out[label][rep, i] = dt if solved(np.clip(q, robot.lower, robot.upper), poses[i]) else np.inf
    print("   [internal] ablation, the hybrid kernel alone (median of repeats):")
    for label, t in out.items():
        t = np.median(t, axis=0)
        print(f"      {label:40s} solved {np.mean(np.isfinite(t)):6.1%}, median {np.median(t) * 1e3:.3f} ms, "
              f"mean over solved {np.mean(t[np.isfinite(t)]) * 1e3:.3f} ms, 99% by "
              f"{np.percentile(t, 99) * 1e3:.3f} ms")


# --------------------------------------------------------------------------- [internal] pair throughput

def pair_throughput(reps: int = 3) -> None:
    """[internal] M signed distances per second, one thread, per shape pair: a robot of 8 capsules
    (or 8 spheres) on one link against 64 obstacles of one kind, link frames included (amortised over
    512 pairs), random configurations; min / median / max of `reps` runs."""
    from beekin._kernels.collision import Collision, min_clearances_into, pair_count, penetrations_into
    from beekin._kernels.threads import set_threads

    robot = beekin.load_robot("puma560")
    prob = IKProblem.create(robot, [0.4, 0.0, 0.0])
    pre, jt = prob.record.pre, prob.record.joint_types
    rng = np.random.default_rng(0)
    m, k = 8, 64
    a = rng.normal(size=(m, 3)) * 0.2
    caps = np.hstack([a, a + rng.normal(size=(m, 3)) * 0.15, np.full((m, 1), 0.05)])
    spheres = np.hstack([a, a, np.full((m, 1), 0.05)])
    link = np.full(m, 2, dtype=np.int64)  # all on the frame after joint 2
    start = np.searchsorted(link, np.arange(-1, robot.dof + 1)).astype(np.int64)
    c = rng.normal(size=(k, 3)) * 0.4
    obst_caps = np.hstack([c, c + rng.normal(size=(k, 3)) * 0.2, np.full((k, 1), 0.04)])
    obst_spheres = np.hstack([c, c, np.full((k, 1), 0.04)])
    from beekin.orientation import rpy_to_matrix

    boxes = np.array([[*c[i], *rpy_to_matrix(rng.normal(size=3)).reshape(9), *(0.03 + 0.1 * rng.random(3))]
                      for i in range(k)])
    normals = rng.normal(size=(k, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    planes = np.hstack([normals, rng.normal(size=(k, 1)) * 0.3 - 0.5])
    none7, none15, none4 = np.zeros((0, 7)), np.zeros((0, 15)), np.zeros((0, 4))
    no_pairs = np.zeros((0, 2), dtype=np.int64)
    kinds = {
        "sphere-sphere": Collision(link, start, spheres, no_pairs, obst_spheres, none15, none4, 0.01, 1.0),
        "capsule-capsule": Collision(link, start, caps, no_pairs, obst_caps, none15, none4, 0.01, 1.0),
        "capsule-box": Collision(link, start, caps, no_pairs, none7, boxes, none4, 0.01, 1.0),
        "capsule-halfspace": Collision(link, start, caps, no_pairs, none7, none15, planes, 0.01, 1.0),
    }
    qs = robot.lower + rng.random((20000, robot.dof)) * (robot.upper - robot.lower)
    out = np.empty(len(qs))
    kernels = {"exact distances (min_clearances_into)": min_clearances_into,
               "penalty (penetrations_into, bounding-sphere skips)": penetrations_into}
    previous = set_threads(1)
    try:
        print("\n[internal] clearance kernels, one thread, M pair distances / s (link frames included; "
              f"min / median / max of {reps} runs):")
        for kernel_label, kernel in kernels.items():
            print(f"   {kernel_label}:")
            for label, col in kinds.items():
                pairs = int(pair_count(col))
                kernel(qs[:2], col, pre, jt, out[:2])
                rates = []
                for _ in range(reps):
                    t0 = time.perf_counter()
                    kernel(qs, col, pre, jt, out)
                    rates.append(pairs * len(qs) / (time.perf_counter() - t0) / 1e6)
                rates.sort()
                print(f"      {label:18s} {rates[0]:7.1f} / {rates[len(rates) // 2]:7.1f} / {rates[-1]:7.1f}")
    finally:
        set_threads(previous)
    box_methods(boxes, rng)


def box_methods(boxes, rng, reps: int = 3) -> None:
    """[internal] The exact segment-box distance against the golden-section search it replaced
    (60 steps), same segments and boxes, same run: M distances / s, best of `reps`."""
    import numba as nb

    from beekin._kernels.collision import segment_box_distance, segment_box_distance_sampled

    @nb.njit
    def run(segs, boxes, exact):
        total = 0.0
        for i in range(segs.shape[0]):
            for o in range(boxes.shape[0]):
                s = segs[i]
                if exact:
                    total += segment_box_distance(s[0], s[1], s[2], s[3], s[4], s[5], boxes[o])
                else:
                    total += segment_box_distance_sampled(s[0], s[1], s[2], s[3], s[4], s[5], boxes[o], 60)
        return total

    a = rng.normal(size=(4000, 3)) * 0.3
    segs = np.hstack([a, a + rng.normal(size=(4000, 3)) * 0.15])
    rates = {}
    for exact in (True, False):
        run(segs[:2], boxes, exact)
        best = min(_timed(run, segs, boxes, exact) for _ in range(reps))
        rates[exact] = len(segs) * len(boxes) / best / 1e6
    print(f"   capsule-box distance alone: exact {rates[True]:.1f} M/s, golden-section (60 steps) "
          f"{rates[False]:.1f} M/s, ratio {rates[True] / rates[False]:.1f}")


def _timed(fn, *args) -> float:
    t0 = time.perf_counter()
    fn(*args)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--targets", type=int, default=100)
    parser.add_argument("--tol", type=float, default=1e-6, help="position tolerance [m]")
    parser.add_argument("--rot-tol", type=float, default=1e-6, help="orientation tolerance [rad] (full poses)")
    parser.add_argument("--cap-ms", type=float, default=50.0, help="a peer's restarts stop after this long per target")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-draws", type=int, default=3_000_000,
                        help="random configurations drawn per scenario at most, looking for targets")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved repeats; each target's median time is used")
    parser.add_argument("--scenario", choices=("all", *SCENARIOS), default="all")
    parser.add_argument("--pose", choices=("full", "position"), default="full")
    parser.add_argument("--pairs-only", action="store_true", help="only the [internal] pair throughput")
    parser.add_argument("--ablation", action="store_true",
                        help="[internal] also run the hybrid kernel with its null-space clearing steered by central "
                             "differences of the penalty instead of the compiled gradient, interleaved, same targets")
    parser.add_argument("--overhead", action="store_true",
                        help="only beekin.solve's time outside its compiled call, calls back to back")
    parser.add_argument("--ablation-only", action="store_true",
                        help="[internal] the ablation alone (no peers, no beekin.solve timing)")
    args = parser.parse_args()
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    if not args.pairs_only:
        rng = np.random.default_rng(args.seed)
        for name in (SCENARIOS if args.scenario == "all" else [args.scenario]):
            run_scenario(name, args, rng)
    if args.pairs_only or not (args.overhead or args.ablation_only):
        pair_throughput()


if __name__ == "__main__":
    main()
