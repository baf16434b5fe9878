"""Start-up times of beekin and the `beekin` command, each in fresh processes (median of --runs, default
10), with the floors of numba beside them.

    .venv/bin/python benchmarks/startup.py [--runs 10] [--cold]

Floors: `python -c "import numpy, numba"`, and the first call of a trivial `@njit(cache=True)` function
in a fresh process after that import (the function already in numba's cache): what numba itself costs.
"first beekin.solve" is the first call of `beekin.solve("puma560", [0.45, 0.15, 0.35], seed=1)` after
`from beekin import solve`, numba's cache warm, timed inside the process; the other rows time whole
processes. --cold also runs `beekin solve puma560 --position 0.45 0.15 0.35` once with an empty numba
cache (NUMBA_CACHE_DIR set to a new folder) and prints its wall time and its stderr.
Each figure is given as wall time and as CPU time (user + system): on a shared machine the CPU time
is the steadier of the two (other jobs' load stretches wall time far more).

The child processes run with Python's bytecode cache on (PYTHONDONTWRITEBYTECODE removed from their
environment, each command run once before it is timed), as an installed package has its .pyc files:
with it off, every process compiles each of beekin's modules from source again (about 0.2 s for the
kernels' modules alone).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

BIN = Path(sys.executable).parent
SOLVE_ARGS = ["solve", "puma560", "--position", "0.45", "0.15", "0.35", "--seed", "1"]

FLOOR_MODULE = textwrap.dedent("""
    import numba

    @numba.njit(cache=True)
    def trivial(x):
        return x + 1.0
""")
FLOOR_CALL = ("import sys, time; sys.path.insert(0, {folder!r}); import numpy, numba; from floor_kernel import trivial\n"
              "t, c = time.perf_counter(), time.process_time(); trivial(1.0)\n"
              "print(time.perf_counter() - t, time.process_time() - c)")
FIRST_SOLVE = ("import time; from beekin import solve\n"
               "t, c = time.perf_counter(), time.process_time(); solve('puma560', [0.45, 0.15, 0.35], seed=1)\n"
               "print(time.perf_counter() - t, time.process_time() - c)")
IMPORTS_NUMBA = ("import sys, contextlib, io; from beekin.cli import main\n"
                 "with contextlib.redirect_stdout(io.StringIO()):\n"
                 "    try: main({argv!r})\n"
                 "    except SystemExit: pass\n"
                 "print('numba' in sys.modules)")


ENV = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}


def _run(cmd: list[str], env=None) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, check=True, env=env or ENV)


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)  # the reaped children's, user + system
    return usage.ru_utime + usage.ru_stime


def _timed(cmd: list[str]) -> tuple[float, float]:
    """(wall seconds, CPU seconds user + system) of one run of `cmd` in a fresh process."""
    cpu, start = _children_cpu(), time.perf_counter()
    _run(cmd)
    return time.perf_counter() - start, _children_cpu() - cpu


def _wall(cmd: list[str], runs: int) -> tuple[float, float]:
    """Medians of (wall, CPU) seconds of `runs` fresh processes."""
    _run(cmd)  # writes the .pyc files it lacks
    times = [_timed(cmd) for _ in range(runs)]
    return statistics.median(t[0] for t in times), statistics.median(t[1] for t in times)


def _inside(cmd: list[str], runs: int) -> tuple[float, float]:
    """Medians of the (wall, CPU) seconds the command prints as its last line."""
    _run(cmd)
    times = [tuple(map(float, _run(cmd).stdout.strip().splitlines()[-1].split())) for _ in range(runs)]
    return statistics.median(t[0] for t in times), statistics.median(t[1] for t in times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--cold", action="store_true", help="also the first `beekin solve` with an empty numba cache")
    args = parser.parse_args()
    py, beekin, runs = sys.executable, str(BIN / "beekin"), args.runs
    load = os.getloadavg()
    print(f"median of {runs} fresh processes, Python {sys.version.split()[0]}, "
          f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    where = _run([py, "-c", "import beekin; print(beekin.__file__)"]).stdout.strip()
    print(f"beekin from {where} (the children inherit PYTHONPATH)")
    with tempfile.TemporaryDirectory() as folder:
        Path(folder, "floor_kernel.py").write_text(FLOOR_MODULE)
        floor_call = [py, "-c", FLOOR_CALL.format(folder=folder)]
        _run(floor_call)  # fills the floor kernel's cache
        rows = [
            ("python -c pass", _wall([py, "-c", "pass"], runs)),
            ("floor: python -c 'import numpy, numba'", _wall([py, "-c", "import numpy, numba"], runs)),
            ("floor: first call of a cached trivial kernel", _inside(floor_call, runs)),
            ("  the same, whole process", _wall(floor_call, runs)),
            ("import beekin", _wall([py, "-c", "import beekin"], runs)),
            ("beekin --help", _wall([beekin, "--help"], runs)),
            ("beekin robots", _wall([beekin, "robots"], runs)),
            ("first beekin.solve, after from beekin import solve", _inside([py, "-c", FIRST_SOLVE], runs)),
            ("  the same, whole process", _wall([py, "-c", FIRST_SOLVE], runs)),
            ("beekin solve puma560 --position 0.45 0.15 0.35", _wall([beekin, *SOLVE_ARGS], runs)),
        ]
    print(f"{'':54s} {'wall':>8s} {'CPU':>8s}")
    for label, (wall, cpu) in rows:
        print(f"{label:54s} {wall:6.3f} s {cpu:6.3f} s")
    print(f"load average at the end {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    for argv in (["--help"], ["robots"]):
        done = _run([py, "-c", IMPORTS_NUMBA.format(argv=argv)])
        print(f"beekin {' '.join(argv)} imports numba: {done.stdout.strip().splitlines()[-1]}")
    if args.cold:
        with tempfile.TemporaryDirectory() as cache:
            start = time.perf_counter()
            done = subprocess.run([beekin, *SOLVE_ARGS], capture_output=True, text=True,
                                  env={**ENV, "NUMBA_CACHE_DIR": cache})
            print(f"beekin solve, empty numba cache, wall: {time.perf_counter() - start:.1f} s "
                  f"(exit {done.returncode}); its stderr:")
            print(textwrap.indent(done.stderr.rstrip() or "(nothing)", "    "))


if __name__ == "__main__":
    main()
