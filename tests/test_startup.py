"""Start-up: building the `beekin` parser and listing the robots import no solver and no numba (the
cli package on its own, beekin/__init__.py bypassed), and the names written out for the help texts
agree with the registries they stand for."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
ALONE = ("import sys, types; pkg = types.ModuleType('beekin'); pkg.__path__ = [{src!r} + '/beekin']; "
         "sys.modules['beekin'] = pkg; from beekin.cli import main; import contextlib, io\n"
         "with contextlib.redirect_stdout(io.StringIO()):\n"
         "    try: main({argv!r})\n"
         "    except SystemExit: pass\n"
         "print(sorted(m for m in ('numba', 'beekin.solvers', 'beekin.api', 'pandas') if m in sys.modules))")


@pytest.mark.parametrize("argv", [["--help"], ["robots"], ["robots", "--show", "panda"], ["solve", "--help"]])
def test_cli_builds_its_parser_without_numba(argv):
    done = subprocess.run([sys.executable, "-c", ALONE.format(src=str(SRC), argv=argv)], capture_output=True,
                          text=True, check=True, timeout=120)
    assert done.stdout.strip().splitlines()[-1] == "[]", done.stdout + done.stderr


def test_names_written_out_for_the_help_agree_with_their_registries():
    import beekin
    from beekin.cli import arguments, batch_commands, compare_command
    from beekin.experiments.comparison import DEFAULT_SOLVERS
    from beekin.targets_io import DEFAULT_CHUNK_ROWS

    assert tuple(arguments.SOLVER_NAMES) == tuple(beekin.solver_names())
    assert batch_commands.DEFAULT_CHUNK_ROWS == DEFAULT_CHUNK_ROWS
    assert tuple(compare_command.DEFAULT_SOLVERS) == tuple(DEFAULT_SOLVERS)
