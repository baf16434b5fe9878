"""Start-up times of the `beekin` command, each in fresh processes (median of --runs, default 10), with
the floor `python -c "import numpy, numba"` beside them.

    .venv/bin/python benchmarks/startup.py [--runs 10]

"cli package alone" runs the same commands with beekin/__init__.py bypassed (a stand-in package
object): what `beekin --help` and `beekin robots` cost once importing beekin no longer imports the
solvers; it also reports whether numba was imported.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
BIN = Path(sys.executable).parent

CLI_ALONE = (
    "import sys, types; pkg = types.ModuleType('beekin'); pkg.__path__ = [{src!r} + '/beekin']; "
    "sys.modules['beekin'] = pkg; from beekin.cli import main; import contextlib, io; "
    "out = io.StringIO(); code = 0\n"
    "with contextlib.redirect_stdout(out):\n"
    "    try: code = main({argv!r})\n"
    "    except SystemExit as e: code = e.code\n"
    "print('numba' in sys.modules)"
)


def _time(cmd: list[str], runs: int) -> tuple[float, str]:
    times, out = [], ""
    for _ in range(runs):
        start = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        times.append(time.perf_counter() - start)
        out = done.stdout.strip().splitlines()[-1:] if done.stdout else [""]
        out = out[0] if out else ""
    return statistics.median(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    args = parser.parse_args()
    py = sys.executable
    rows = [
        ("python -c pass", [py, "-c", "pass"]),
        ("floor: python -c 'import numpy, numba'", [py, "-c", "import numpy, numba"]),
        ("import beekin", [py, "-c", "import beekin"]),
        ("beekin --help", [str(BIN / "beekin"), "--help"]),
        ("beekin robots", [str(BIN / "beekin"), "robots"]),
        ("cli package alone: --help", [py, "-c", CLI_ALONE.format(src=str(SRC), argv=["--help"])]),
        ("cli package alone: robots", [py, "-c", CLI_ALONE.format(src=str(SRC), argv=["robots"])]),
    ]
    print(f"median of {args.runs} fresh processes, {sys.version.split()[0]}")
    for label, cmd in rows:
        seconds, last = _time(cmd, args.runs)
        note = f"  (numba imported: {last})" if label.startswith("cli package") else ""
        print(f"{label:42s} {seconds:6.3f} s{note}")


if __name__ == "__main__":
    main()
