"""Side-by-side benchmark: beekin against the IK solvers people would use instead, on the same
targets in the same run (extra `beekin[bench]`).

Protocols (design.md):
  paper    PUMA-style position-only targets = FK of random configurations within limits;
           success = position error <= 1e-6 m.
  tracik   full pose, FK of random configurations within limits; success = every position
           component within 1e-5 m, every angle (rotation-vector component of the error) within
           1e-5 rad, and the answer within limits.

Peers: Robotics Toolbox for Python `ik_LM` (C++), ikpy, mealpy OriginalABC, pyswarms GlobalBestPSO,
scipy `least_squares` with random restarts; beekin `mabc`, `hybrid` and `analytic` where they apply.
Each peer gets a target count of its own (slow peers fewer), always a prefix of the same target list.

    python benchmarks/peers.py --robots puma560 ur5 panda --targets 1000 --slow-targets 24 --out docs/benchmarks.md
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import beekin
from beekin.kinematics import fk, fk_batch


def rotation_vector_error(target: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """(3,) rotation vector [rad] of target^T @ pose[:3, :3]."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(target[:3, :3].T @ pose[:3, :3]).as_rotvec()


@dataclass
class Tally:
    name: str
    errors: list = field(default_factory=list)
    angles: list = field(default_factory=list)
    times: list = field(default_factory=list)
    success: list = field(default_factory=list)

    def row(self) -> dict:
        e = np.array(self.errors)
        t = np.array(self.times)
        return {
            "solver": self.name, "targets": len(e), "success_rate": float(np.mean(self.success)) if len(e) else float("nan"),
            "error_p50": float(np.median(e)) if len(e) else float("nan"),
            "error_p90": float(np.quantile(e, 0.9)) if len(e) else float("nan"),
            "error_max": float(e.max()) if len(e) else float("nan"),
            "mean_time_ms": float(t.mean() * 1e3) if len(t) else float("nan"),
            "median_time_ms": float(np.median(t) * 1e3) if len(t) else float("nan"),
        }


def judge(robot, q, target: np.ndarray, protocol: str) -> tuple[float, float, bool]:
    """(position error [m], largest angle error [rad], success) of answer q for a target pose (4, 4)."""
    q = np.asarray(q, dtype=float)
    within = bool(np.all(q >= robot.lower - 1e-12) and np.all(q <= robot.upper + 1e-12))
    pose = fk(robot, q)
    diff = pose[:3, 3] - target[:3, 3]
    pos_err = float(np.linalg.norm(diff))
    if protocol == "paper":
        return pos_err, 0.0, bool(within and pos_err <= 1e-6)
    angle = float(np.abs(rotation_vector_error(target, pose)).max())
    ok = within and bool(np.all(np.abs(diff) <= 1e-5)) and angle <= 1e-5
    return pos_err, angle, ok


# ----------------------------------------------------------------------------------------- peers
def make_rtb(robot):
    """A Robotics Toolbox DHRobot with exactly the same kinematics as `robot` (checked by the caller)."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    if robot.dh is None:
        return None
    links = []
    for i, (alpha, a, d, theta) in enumerate(robot.dh):
        lim = [robot.lower[i], robot.upper[i]]
        revolute = robot.joint_types[i] == 0
        if robot.convention == "modified":
            cls = rtb.RevoluteMDH if revolute else rtb.PrismaticMDH
        else:
            cls = rtb.RevoluteDH if revolute else rtb.PrismaticDH
        links.append(cls(d=d, a=a, alpha=alpha, offset=theta, qlim=lim) if revolute
                     else cls(theta=theta, a=a, alpha=alpha, offset=d, qlim=lim))
    return rtb.DHRobot(links, name=robot.name, base=SE3(robot.base, check=False), tool=SE3(robot.tool, check=False))


def peer_rtb(robot, protocol):
    model = make_rtb(robot)
    if model is None:
        return None
    q = robot.lower + 0.37 * (robot.upper - robot.lower)
    assert np.allclose(model.fkine(q).A, fk(robot, q), atol=1e-9), "RTB model differs from beekin's"
    mask = np.array([1, 1, 1, 0, 0, 0.0]) if protocol == "paper" else None
    tol = 1e-14 if protocol == "paper" else 1e-12

    ets = model.ets()  # ETS.ik_LM goes straight to C++; DHRobot.ik_LM adds Python overhead

    def solve(target, rng):
        sol = ets.ik_LM(target, mask=mask, tol=tol, joint_limits=True, ilimit=30, slimit=100)
        return sol[0]
    return solve


def peer_ikpy(robot, protocol):
    from ikpy.chain import Chain
    from ikpy.link import OriginLink, URDFLink
    from scipy.spatial.transform import Rotation

    links = [OriginLink()]
    pre = robot.pre.copy()
    pre[0] = robot.base @ pre[0]
    for i in range(robot.dof):
        rpy = Rotation.from_matrix(pre[i][:3, :3]).as_euler("xyz")
        kind = "revolute" if robot.joint_types[i] == 0 else "prismatic"
        links.append(URDFLink(name=f"j{i}", origin_translation=pre[i][:3, 3], origin_orientation=rpy,
                              rotation=[0, 0, 1] if kind == "revolute" else None,
                              translation=[0, 0, 1] if kind == "prismatic" else None,
                              bounds=(robot.lower[i], robot.upper[i]), joint_type=kind))
    tip = robot.post @ robot.tool
    links.append(URDFLink(name="tip", origin_translation=tip[:3, 3], origin_orientation=Rotation.from_matrix(tip[:3, :3]).as_euler("xyz"),
                          joint_type="fixed"))
    chain = Chain(links, active_links_mask=[False] + [True] * robot.dof + [False])
    q = robot.lower + 0.37 * (robot.upper - robot.lower)
    assert np.allclose(chain.forward_kinematics(np.r_[0, q, 0]), fk(robot, q), atol=1e-9), "ikpy chain differs"

    def solve(target, rng):
        start = np.r_[0, robot.lower + rng.random(robot.dof) * (robot.upper - robot.lower), 0]
        if protocol == "paper":
            full = chain.inverse_kinematics(target[:3, 3], initial_position=start)
        else:
            full = chain.inverse_kinematics(target[:3, 3], target[:3, :3], orientation_mode="all", initial_position=start)
        return np.clip(full[1:-1], robot.lower, robot.upper)
    return solve


def _objective(robot, protocol, target):
    problem = beekin.IKProblem.create(robot, target[:3, 3], orientation=None if protocol == "paper" else target[:3, :3])
    return problem


def peer_mealpy(robot, protocol, nfev=4350):
    from mealpy import ABC, FloatVar

    def solve(target, rng):
        problem = _objective(robot, protocol, target)
        spec = {"obj_func": problem.cost, "bounds": FloatVar(lb=robot.lower.tolist(), ub=robot.upper.tolist()),
                "minmax": "min", "log_to": None}
        model = ABC.OriginalABC(epoch=nfev // 29, pop_size=29)
        best = model.solve(spec, seed=int(rng.integers(1 << 31)))
        return best.solution
    return solve


def peer_pyswarms(robot, protocol, nfev=4350):
    import logging

    import pyswarms as ps

    logging.getLogger("pyswarms").setLevel(logging.ERROR)

    def solve(target, rng):
        problem = _objective(robot, protocol, target)

        def batch_cost(X):
            return np.array([problem.cost(x) for x in X])
        np.random.seed(int(rng.integers(1 << 31)))
        opt = ps.single.GlobalBestPSO(n_particles=29, dimensions=robot.dof,
                                      options={"c1": 1.49445, "c2": 1.49445, "w": 0.729},
                                      bounds=(robot.lower, robot.upper))
        _, pos = opt.optimize(batch_cost, iters=nfev // 29, verbose=False)
        return pos
    return solve


def peer_least_squares(robot, protocol, restarts=20):
    from scipy.optimize import least_squares

    def solve(target, rng):
        def residual(q):
            pose = fk(robot, q)
            r = pose[:3, 3] - target[:3, 3]
            if protocol == "paper":
                return r
            return np.r_[r, rotation_vector_error(target, pose)]
        best, best_norm = None, np.inf
        for _ in range(restarts):
            start = robot.lower + rng.random(robot.dof) * (robot.upper - robot.lower)
            sol = least_squares(residual, start, bounds=(robot.lower, robot.upper), xtol=1e-15, ftol=1e-15, gtol=1e-15)
            if sol.cost < best_norm:
                best, best_norm = sol.x, sol.cost
            if judge(robot, sol.x, target, protocol)[2]:
                break
        return best
    return solve


def peer_beekin(robot, protocol, solver):
    if solver not in beekin.solver_names():
        return None
    def solve(target, rng):
        return beekin.solve(robot, target[:3, 3], orientation=None if protocol == "paper" else target[:3, :3],
                            tol=1e-12 if protocol == "paper" else 1e-6, rot_tol=1e-6, solver=solver, seed=rng).q
    return solve


FAST = {"beekin hybrid": lambda r, p: peer_beekin(r, p, "hybrid"),
        "beekin analytic": lambda r, p: (peer_beekin(r, p, "analytic") if r.name.startswith("puma560") and p == "tracik" else None),  # needs a full pose
        "rtb ik_LM (C++)": peer_rtb}
SLOW = {"beekin mabc": lambda r, p: peer_beekin(r, p, "mabc"),
        "scipy least_squares + restarts": peer_least_squares,  # 10-400 ms per target: Python FK
        "ikpy": peer_ikpy,
        "pyswarms GlobalBestPSO": peer_pyswarms,
        "mealpy OriginalABC": peer_mealpy}


def run(robot_name: str, protocol: str, count: int, slow_count: int, seed: int) -> list[dict]:
    robot = beekin.load_robot(robot_name)
    rng = np.random.default_rng(seed)
    configs = robot.lower + rng.random((count, robot.dof)) * (robot.upper - robot.lower)
    targets = fk_batch(robot, configs)
    rows = []
    for group, n_targets in ((FAST, count), (SLOW, slow_count)):
        for name, factory in group.items():
            try:
                solve = factory(robot, protocol)
            except ImportError as exc:
                print(f"  {name}: not installed ({exc})")
                continue
            if solve is None:
                continue
            tally = Tally(name)
            solver_rng = np.random.default_rng(seed + 1)
            solve(targets[0], solver_rng)  # warm-up (JIT, caches)
            for target in targets[:n_targets]:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    start = time.perf_counter()
                    q = solve(target, solver_rng)
                    elapsed = time.perf_counter() - start
                pos_err, angle, ok = judge(robot, q, target, protocol)
                tally.errors.append(pos_err)
                tally.angles.append(angle)
                tally.times.append(elapsed)
                tally.success.append(ok)
            row = tally.row()
            rows.append(row)
            print(f"  {name:32s} n={row['targets']:5d} success {row['success_rate']:7.2%}  "
                  f"median {row['median_time_ms']:9.3f} ms  mean {row['mean_time_ms']:9.3f} ms  p50 err {row['error_p50']:.1e}")
    return rows


def markdown(results: dict, command: str) -> str:
    lines = ["## beekin against its peers", "",
             "Measured in one run, on the same targets, on the project's 2-core machine; reproduce with", "",
             f"    {command}", "",
             "Success: `paper` protocol, position error <= 1e-6 m; `tracik` protocol, every position component "
             "within 1e-5 m, every rotation-vector component of the error within 1e-5 rad, and within limits. "
             "Times include each peer's own Python overhead; ratios are against `beekin hybrid`. "
             "Fast peers (beekin hybrid and analytic, ik_LM) solve every target; the slow ones (beekin mabc, "
             "scipy, ikpy, pyswarms, mealpy) the first `--slow-targets` of the same list (the targets column).", ""]
    for key, rows in results.items():
        lines += [f"### {key}", "", "| solver | targets | success | error p50 [m] | error p90 [m] | median time [ms] | mean time [ms] | mean time / hybrid |",
                  "|---|---|---|---|---|---|---|---|"]
        ref = next((r["mean_time_ms"] for r in rows if r["solver"] == "beekin hybrid"), None)
        for r in rows:
            ratio = f"{r['mean_time_ms'] / ref:.2f}" if ref else "—"
            lines.append(f"| {r['solver']} | {r['targets']} | {r['success_rate']:.2%} | {r['error_p50']:.1e} | "
                         f"{r['error_p90']:.1e} | {r['median_time_ms']:.3f} | {r['mean_time_ms']:.3f} | {ratio} |")
        lines.append("")
    return "\n".join(lines)


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    for key, rows in results.items():
        for r in rows:
            ax.scatter(r["mean_time_ms"], 100 * r["success_rate"], label=f"{key}: {r['solver']}", s=30)
    ax.set_xscale("log")
    ax.set_xlabel("mean time per solve [ms] (log)")
    ax.set_ylabel("success rate [%]")
    ax.set_title("beekin and peers: time against success")
    ax.legend(fontsize=6, loc="lower left", ncol=2)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", nargs="+", default=["puma560", "ur5", "panda"])
    parser.add_argument("--protocols", nargs="+", default=["paper", "tracik"], choices=["paper", "tracik"])
    parser.add_argument("--targets", type=int, default=200)
    parser.add_argument("--slow-targets", type=int, default=10)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--out", type=Path, help="write a Markdown report here (and a PNG beside it)")
    args = parser.parse_args()
    results = {}
    for robot_name in args.robots:
        for protocol in args.protocols:
            print(f"{robot_name}, {protocol} protocol")
            results[f"{robot_name}, {protocol} protocol"] = run(robot_name, protocol, args.targets, args.slow_targets, args.seed)
    if args.out:
        from doc_section import replace_region

        command = ("python benchmarks/peers.py --robots " + " ".join(args.robots) + " --protocols " + " ".join(args.protocols)
                   + f" --targets {args.targets} --slow-targets {args.slow_targets} --seed {args.seed} --out {args.out}")
        args.out.parent.mkdir(parents=True, exist_ok=True)
        png = args.out.with_name("peers.png")
        from beekin.plotting.peers import plot_peers

        plot_peers(results, png)  # redraw alone from peers.json: python benchmarks/plot_peers.py
        replace_region(args.out, "peers-table", markdown(results, command) + f"\n![time per target and success rate, per robot and protocol]({png.name})\n")
        args.out.with_name("peers.json").write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
