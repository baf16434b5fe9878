"""Path planning: beekin.plan_path beside beekin.solve_path and the Robotics Toolbox's ik_LM
warm-started from the previous answer, on the same poses in the same run.

Beside them TRAC-IK (pytracik) in its Distance mode, seeded with the previous answer (the peers'
usual defence against branch flips), on the chain's URDF.

Paths (each built from a real motion, m poses, a per-step bound on every joint):

- UR5, a straight line (position linear, orientation geodesic) whose wrist angle (joint 5) crosses
  0, its wrist singularity;
- PUMA 560, a closed loop in joint space whose elbow angle crosses the stretched-arm value (the
  boundary between elbow up and elbow down), as poses;
- Panda, an arc with joints 4 and 6 within a few hundredths of a radian of their limits;
- smooth random joint paths on two example-robot-data URDF arms (a UR5, a 7-joint xArm 7).

Figures per method: steps above the bound, the plan's switches, total joint travel sum |dq| [rad],
and wall time per pose. The ground truth is the same lexicographic programme (fewest steps above the
bound, then least travel) over the same all-solution sets with every pair of nodes compared
explicitly (no shortcut), in plain numpy: plan_path's switches and travel are checked against it.
Then the time per pose of plan_path on long smooth UR5 paths.

    python benchmarks/path_planning.py            # the three paths, 200 poses each
    python benchmarks/path_planning.py --long 10000

Needs the `bench` extra (roboticstoolbox, pytracik; the toolbox models are matched to the zoo arms,
not to the URDF arms, which run without it). A pose TRAC-IK does not solve within its 5 ms keeps the
previous answer (its FK error column shows it). Distance mode searches its whole timeout (5 ms)
for the solution nearest the seed, with its default epsilon (1e-5).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

import beekin
from beekin.kinematics.decompose import turn_copies
from beekin.planning import solution_layers

sys.path.insert(0, str(Path(__file__).resolve().parent))
from collision_ik import trac_ik_of  # noqa: E402  (TRAC-IK on the chain's URDF, FK-checked against beekin's)
from hybrid_vs_rtb import rtb_ets  # noqa: E402  (the toolbox model, FK-checked against beekin's)


def ur5_wrist_line(m):
    robot = beekin.load_robot("ur5")
    qa = np.array([0.2, -1.2, 1.4, -0.3, 0.25, 0.4])
    qb = np.array([0.5, -1.0, 1.2, -0.1, -0.25, 0.6])
    Ta, Tb = beekin.fk(robot, qa), beekin.fk(robot, qb)
    s = np.linspace(0.0, 1.0, m)
    poses = np.repeat(np.eye(4)[None], m, axis=0)
    poses[:, :3, 3] = (1 - s)[:, None] * Ta[:3, 3] + s[:, None] * Tb[:3, 3]
    poses[:, :3, :3] = Slerp([0, 1], Rotation.from_matrix([Ta[:3, :3], Tb[:3, :3]]))(s).as_matrix()
    return robot, poses, qa


def puma_elbow_loop(m):
    robot = beekin.load_robot("puma560")
    # the elbow angle at which the forearm (a3, d4) lines up with the upper arm: the stretched arm
    stretched = float(np.arctan2(-0.0203, 0.4331))  # 0 = a3 along the upper arm in Craig's frames
    t = np.linspace(0.0, 2 * np.pi, m)
    q = np.stack([0.3 + 0.3 * np.sin(t), -0.8 + 0.2 * np.cos(t), stretched + 0.25 * np.sin(t),
                  0.2 + 0.4 * np.sin(t), 0.6 + 0.3 * np.cos(t), 0.1 + 0.5 * np.sin(t)], axis=1)
    return robot, beekin.fk_batch(robot, q), q[0]


def panda_arc_near_limits(m):
    robot = beekin.load_robot("panda")
    t = np.linspace(0.0, 1.0, m)
    lo, hi = robot.lower, robot.upper
    q = np.stack([0.2 + 0.6 * t, 0.3 + 0.2 * np.sin(np.pi * t), -0.2 + 0.3 * t, hi[3] - 0.03 - 0.02 * np.sin(np.pi * t),
                  0.1 + 0.4 * t, lo[5] + 0.04 + 0.03 * np.sin(np.pi * t), 0.5 - 0.8 * t], axis=1)
    return robot, beekin.fk_batch(robot, q), q[0]


def example_robots_dir():
    from importlib import metadata

    dist = metadata.distribution("example-robot-data")
    return Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


def urdf_random_path(spec, seed):
    """A smooth random joint path (three sines per joint, amplitudes up to 0.3 rad, inside the limits
    by 0.1 rad) on an example-robot-data arm, as poses; returns a builder of m poses."""
    def build(m):
        rel, *frames = spec
        robot = beekin.load_robot(":".join([str(example_robots_dir() / rel), *frames]))
        rng = np.random.default_rng(seed)
        lo, hi = robot.lower + 0.4, robot.upper - 0.4
        centre = lo + rng.random(robot.dof) * (hi - lo)
        t = np.linspace(0.0, 1.0, m)[:, None]
        amp = rng.uniform(0.0, 0.1, (3, robot.dof))
        freq = rng.uniform(0.5, 2.0, (3, robot.dof))
        phase = rng.uniform(0, 2 * np.pi, (3, robot.dof))
        q = centre + sum(amp[k] * np.sin(2 * np.pi * freq[k] * t + phase[k]) for k in range(3))
        return robot, beekin.fk_batch(robot, q), q[0]
    return build


def travel(q, q0):
    return float(np.abs(np.diff(np.vstack([q0, q]), axis=0)).sum())


def above(q, q0, bound):
    return int(np.count_nonzero(np.abs(np.diff(np.vstack([q0, q]), axis=0)).max(axis=1) > bound))


def reference(robot, layers, q0, bound):
    """The lexicographic programme (steps above `bound`, then travel) over every node pair, explicit."""
    nodes = [np.vstack([turn_copies(robot, b) for b in layer]) for layer in layers]
    d = np.abs(nodes[0] - q0)
    S, C = (d.max(axis=1) > bound).astype(float), d.sum(axis=1)
    for prev, cur in zip(nodes[:-1], nodes[1:]):
        d = np.abs(cur[:, None, :] - prev[None, :, :])
        s_c = S[None, :] + (d.max(axis=2) > bound)
        c_c = C[None, :] + d.sum(axis=2)
        best = s_c.min(axis=1)
        c_c = np.where(s_c == best[:, None], c_c, np.inf)
        S, C = best, c_c.min(axis=1)
    end = np.flatnonzero(S == S.min())
    return int(S.min()), float(C[end].min())


def run_path(label, robot, poses, q0, bound, samples, repeats, toolbox_model=True):
    m = len(poses)
    ets = rtb_ets(robot) if toolbox_model else None  # (a URDF arm: no toolbox model matched to its frames)

    def planned(depth):
        plan = beekin.plan_path(robot, poses=poses, q0=q0, max_step=bound, samples=samples, check_depth=depth)
        notes = f"switches {len(plan.switches)}" + (f", bisected {plan.checked}, rejected {plan.rejected}" if depth else "")
        return plan.q, notes

    def followed():
        return beekin.solve_path(robot, poses=poses, q0=q0, max_step=bound).q, ""

    def toolbox():
        out, prev = [], q0
        for T in poses:
            prev = np.asarray(ets.ik_LM(T, q0=prev, tol=1e-10, joint_limits=True, ilimit=30, slimit=100)[0], dtype=float)
            out.append(prev)
        return np.array(out), ""

    tracik = trac_ik_of(robot, 2e-5, solver_type="Distance")  # its default epsilon, 1e-5

    def trac_distance():
        out, prev, missed = [], q0, 0
        for T in poses:
            q = tracik.ik(T[:3, 3], T[:3, :3], prev)
            missed += q is None
            prev = prev if q is None else np.asarray(q, dtype=float)
            out.append(prev)
        return np.array(out), f"{missed} poses not solved" if missed else ""

    methods = {"plan_path": lambda: planned(2), "plan_path (no bisection)": lambda: planned(0),
               "solve_path": followed}
    if ets is not None:
        methods["rtb ik_LM(q0=prev)"] = toolbox
    methods["TRAC-IK Distance(q0=prev)"] = trac_distance
    # warm-up (compile / load every kernel) on the first poses
    beekin.solve_path(robot, poses=poses[:3], q0=q0, max_step=bound)
    beekin.plan_path(robot, poses=poses[:3], q0=q0, max_step=bound, samples=samples)
    walls = {name: [] for name in methods}
    answers = {}
    for _ in range(repeats):  # interleaved rounds, the best wall of each kept
        for name, method in methods.items():
            start = time.perf_counter()
            answers[name] = method()
            walls[name].append(time.perf_counter() - start)
    results = {}
    for name, (q, extra) in answers.items():
        err = np.abs(beekin.fk_batch(robot, np.nan_to_num(q)) - poses).max()
        results[name] = (above(q, q0, bound), travel(q, q0), min(walls[name]) / m * 1e6, err, extra)
    layers, where = solution_layers(beekin.IK(robot), np.ascontiguousarray(poses[:, :3, 3]),
                                    np.ascontiguousarray(poses[:, :3, :3]), samples=samples, q0=q0)
    truth = reference(robot, layers, q0, bound)
    print(f"\n{label}: {m} poses, bound {bound} rad per step per joint, best of {repeats}; solutions: {where}, "
          f"{np.mean([len(x) for x in layers]):.1f} per pose before 2 pi copies")
    print(f"  ground truth (explicit all-pairs programme over the same solutions): {truth[0]} steps above the bound, "
          f"travel {truth[1]:.4f} rad")
    print(f"  {'method':28s} {'steps > bound':>13s} {'travel [rad]':>13s} {'vs truth':>9s} {'us/pose':>9s} "
          f"{'max FK err':>10s}  notes")
    for name, (n_above, trav, per, err, extra) in results.items():
        print(f"  {name:28s} {n_above:13d} {trav:13.4f} {100 * (trav / truth[1] - 1):+8.2f}% {per:9.1f} {err:10.1e}  {extra}")


def run_long(m, repeats):
    robot = beekin.load_robot("ur5")
    t = np.linspace(0.0, 1.0, m)[:, None]
    a = np.array([0.3, -1.3, 1.5, -0.6, 1.0, 0.2])
    b = np.array([0.9, -1.0, 1.1, -0.2, 1.3, 1.4])
    q = (1 - t) * a + t * b + 0.2 * np.sin(6 * np.pi * t)
    poses = beekin.fk_batch(robot, q)
    bound = 3 * np.abs(np.diff(q, axis=0)).max()
    beekin.plan_path(robot, poses=poses[:3], q0=q[0], max_step=bound)
    walls = {2: [], 0: [], "solve_path": []}
    plans = {}
    for _ in range(repeats):  # interleaved rounds
        for depth in (2, 0):
            start = time.perf_counter()
            plans[depth] = beekin.plan_path(robot, poses=poses, q0=q[0], max_step=bound, check_depth=depth)
            walls[depth].append(time.perf_counter() - start)
        start = time.perf_counter()
        followed = beekin.solve_path(robot, poses=poses, q0=q[0], max_step=bound)
        walls["solve_path"].append(time.perf_counter() - start)
    sp = min(walls["solve_path"])
    print(f"UR5 smooth path, {m} poses, bound {bound:.4f} rad, best of {repeats}: solve_path {sp:.3f} s "
          f"({sp / m * 1e6:.0f} us/pose, ok {followed.ok})")
    for depth in (2, 0):
        plan, wall = plans[depth], min(walls[depth])
        print(f"  plan_path check_depth {depth}: {wall:.3f} s ({wall / m * 1e6:.0f} us/pose, "
              f"{plan.solutions.mean():.0f} nodes per pose, success {plan.success}, "
              f"max |q - q_true| {np.abs(plan.q - q).max():.1e})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--poses", type=int, default=200)
    parser.add_argument("--samples", type=int, default=32, help="self-motion samples of the 7-joint arm")
    parser.add_argument("--long", type=int, default=2000, help="poses of the long UR5 path (0: skip)")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved rounds; the best wall of each is kept")
    args = parser.parse_args()
    cases = [("UR5 line through the wrist singularity", ur5_wrist_line, 0.05, True),
             ("PUMA 560 loop across the elbow boundary", puma_elbow_loop, 0.1, True),
             ("Panda arc near its joint limits", panda_arc_near_limits, 0.05, True),
             ("UR5 URDF (example-robot-data), smooth random path",
              urdf_random_path(("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"), 1), 0.05, False),
             ("xArm 7 URDF (example-robot-data), smooth random path",
              urdf_random_path(("xarm_description/urdf/xarm7.urdf",), 2), 0.05, False)]
    for label, build, bound, toolbox_model in cases:
        robot, poses, q0 = build(args.poses)
        run_path(label, robot, poses, q0, bound, args.samples, args.repeats, toolbox_model)
    if args.long:
        print()
        run_long(args.long, args.repeats)


if __name__ == "__main__":
    main()
