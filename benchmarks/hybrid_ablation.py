"""Ablations behind the hybrid's design (docs/benchmarks.md, "What the time went to").

    python benchmarks/hybrid_ablation.py descents --robot puma560 --full --starts uniform central
    python benchmarks/hybrid_ablation.py cycles --robot panda --full --cycles 0 1 2 4
    python benchmarks/hybrid_ablation.py cycles --robot puma560 --full --cycles 2 --central-starts 0 2

`descents` (internal, a kernel-level design measurement): single LM descents (lm_descend, the
building block of the hybrid kernel) from 10 starts per target, drawn uniformly within the limits
(Eq. 9) or uniformly within the central 30% of each range; reports successes per descent,
evaluations per descent and evaluations per success (the figure of merit: what a restart loop pays
per solved target).
`cycles`: the public beekin.solve with `cycles` ABC cycles (the bee colony runs after
`central_starts` central descents; 0 = the colony first); wall time of the call.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import beekin
from beekin._kernels.lm import lm_descend, make_workspace  # internal: the `descents` measurement only
from beekin.solvers.hybrid import HybridParams  # the ablation's settings (internal figures)


def problems(args):
    robot = beekin.load_robot(args.robot)
    rng = np.random.default_rng(args.seed)
    qs = robot.lower + rng.random((args.runs, robot.dof)) * (robot.upper - robot.lower)
    tol = 1e-6 if args.full else 1e-12
    out = [beekin.IKProblem.create(robot, T[:3, 3], orientation=T[:3, :3] if args.full else None, tol=tol,
                                   rot_tol=tol) for T in beekin.fk_batch(robot, qs)]
    return robot, out, tol


def descents(args):
    robot, probs, tol = problems(args)
    p = HybridParams()
    lam0 = p.lam0 if args.lam0 is None else args.lam0
    step = p.max_step if args.max_step is None else args.max_step
    ws = make_workspace(robot.dof)
    lo, up = probs[0].lower, probs[0].upper
    mid, span = 0.5 * (lo + up), up - lo
    print(f"{robot.name}, {'full pose' if args.full else 'position only'}, {args.runs} targets x 10 descents, "
          f"lm_iters {p.lm_iters}, lam0 {lam0:g}, max_step {step:g}")
    for kind in args.starts:
        rng = np.random.default_rng(1)
        ok = evals = 0
        for problem in probs:
            for _ in range(10):
                u = rng.random(robot.dof)
                q = lo + u * span if kind == "uniform" else np.clip(mid + 0.3 * (u - 0.5) * span, lo, up)
                code, used, *_ = lm_descend(problem.record, q, args.full, tol, tol if args.full else np.inf,
                                            p.lm_iters, lam0, step, 10**9, ws)
                ok += code == 0
                evals += used
        n = 10 * len(probs)
        print(f"  {kind:<8} starts: success per descent {ok / n:.3f}   evaluations per descent {evals / n:5.1f}   "
              f"per success {evals / max(ok, 1):6.1f}")


def cycles(args):
    robot, probs, tol = problems(args)
    print(f"{robot.name}, {'full pose' if args.full else 'position only'}, {args.runs} targets, beekin.solve")
    for c, starts in [(c, s) for s in args.central_starts for c in args.cycles]:
        def call(pr, i, c=c, starts=starts):
            r = beekin.solve(robot, pr.position, orientation=pr.orientation, tol=tol, rot_tol=tol, seed=i, cycles=c,
                             central_starts=starts)
            return r.nfev, r.success
        call(probs[0], 0)
        times, nfev, ok = np.empty(len(probs)), np.empty(len(probs)), np.empty(len(probs), bool)
        for i, pr in enumerate(probs):
            t = time.perf_counter()
            nfev[i], ok[i] = call(pr, i)
            times[i] = time.perf_counter() - t
        print(f"  cycles {c}, central starts {starts}: success {100 * ok.mean():7.3f}%   mean {1e6 * times.mean():6.1f} us   "
              f"median {1e6 * np.median(times):6.1f} us   p99 {1e6 * np.quantile(times, 0.99):7.1f} us   "
              f"evaluations mean {nfev.mean():6.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("what", choices=["descents", "cycles"])
    parser.add_argument("--robot", default="puma560")
    parser.add_argument("--full", action="store_true")
    parser.add_argument("--runs", type=int, default=500)
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--starts", nargs="+", default=["uniform", "central"], choices=["uniform", "central"])
    parser.add_argument("--lam0", type=float, default=None, help="default: HybridParams().lam0 of the checkout")
    parser.add_argument("--max-step", type=float, default=None)
    parser.add_argument("--cycles", type=int, nargs="+", default=[0, 1, 2, 4])
    parser.add_argument("--central-starts", type=int, nargs="+", default=[HybridParams().central_starts])
    args = parser.parse_args()
    {"descents": descents, "cycles": cycles}[args.what](args)


if __name__ == "__main__":
    main()
