"""Start-up: building the `beekin` parser and listing the robots import no solver and no numba (the
cli package on its own, and as installed); `import beekin` imports its public names on first use, and
every one resolves; `beekin compile` fills numba's cache, and a command prints one notice before its
first compile; the names written out for the help texts agree with the registries they stand for."""

from __future__ import annotations

import os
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
    # the --param help lists every parameter with the range the solver declares (the error's)
    import dataclasses

    from beekin.solvers import get_solver

    for name in beekin.solver_names():
        declared = [f for f in dataclasses.fields(get_solver(name).Params) if f.metadata and f.name != "time_limit"]
        listed = arguments.PARAMETER_RANGES[name]
        assert [part.split(" ")[0] for part in listed] == [f.name for f in declared]
        for field, part in zip(declared, listed):
            meta = field.metadata
            assert part.split(" ", 1)[1] in get_solver(name).Params.describe()[field.name], (name, part)
            assert meta["high"] is not None
    assert batch_commands.DEFAULT_CHUNK_ROWS == DEFAULT_CHUNK_ROWS
    assert tuple(compare_command.DEFAULT_SOLVERS) == tuple(DEFAULT_SOLVERS)


# ------------------------------------------------------------------ the package's lazy public names
FRESH = ("import sys\n{code}\n"
         "print(sorted(m for m in ('numba', 'numpy', 'scipy', 'beekin.solvers', 'beekin.api', 'pandas', 'rich') "
         "if m in sys.modules))")


def _fresh(code: str, env=None) -> str:
    done = subprocess.run([sys.executable, "-c", FRESH.format(code=code)], capture_output=True, text=True,
                          check=True, timeout=300, env=env)
    return done.stdout.strip().splitlines()[-1]


def test_every_public_name_resolves_and_star_import_gives_them_all():
    import importlib

    import beekin

    namespace: dict = {}
    exec("from beekin import *", namespace)  # noqa: S102
    assert set(beekin.__all__) <= set(namespace)
    assert set(beekin.__all__) <= set(dir(beekin))
    for name in beekin.__all__:
        value = getattr(beekin, name)
        assert namespace[name] is value
        module = beekin._EXPORTS.get(name)
        if module is not None:  # the very object its module defines
            assert getattr(importlib.import_module(f"beekin.{module}"), name) is value
    assert set(beekin._EXPORTS) | {"__version__"} == set(beekin.__all__)
    with pytest.raises(AttributeError, match="no_such_name"):
        beekin.no_such_name  # noqa: B018


def test_import_beekin_imports_no_solver_numba_or_scipy():
    assert _fresh("import beekin") == "[]"
    assert _fresh("from beekin import __version__, BeekinError") == "[]"


@pytest.mark.parametrize("argv", [["--help"], ["solve", "--help"], ["robots"], ["compile", "--list"]])
def test_the_installed_command_starts_without_numba(argv):
    code = ("from beekin.cli import main\nimport contextlib, io\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    try: main({argv!r})\n"
            "    except SystemExit: pass")
    imported = _fresh(code)
    for module in ("numba", "beekin.solvers", "scipy", "numpy"):  # (the robots listing builds no robot)
        assert module not in imported, imported


def test_every_built_in_solver_module_registers_the_name_listed_for_it():
    import importlib

    from beekin.solvers import base

    for name, module in base.BUILT_IN.items():
        importlib.import_module(f"beekin.solvers.{module}")
        assert base.REGISTRY[name].__module__ == f"beekin.solvers.{module}", name
    assert set(base.REGISTRY) == set(base.BUILT_IN)
    assert base.solver_names() == sorted(base.BUILT_IN)


def test_a_hybrid_solve_imports_no_other_solver_and_no_closed_form():
    code = ("import sys, beekin\nr = beekin.solve('puma560', [0.45, 0.15, 0.35], seed=1)\n"
            "print(r.success, sorted(m for m in sys.modules if m.startswith('beekin.solvers.') or m in "
            "('beekin._kernels.analytic', 'beekin._kernels.analytic_geo', 'beekin._kernels.swarm', 'asyncio')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=900)
    success, imported = done.stdout.strip().splitlines()[-1].split(" ", 1)
    assert success == "True"
    assert eval(imported) == ["beekin.solvers.base", "beekin.solvers.branches", "beekin.solvers.hybrid",  # noqa: S307
                              "beekin.solvers.parameters"], imported


# ------------------------------------------------------------------ beekin compile, the first-compile notice
def test_compile_fills_the_cache_and_the_notice_comes_once_before_a_compile(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("BEEKIN_NO_COMPILE_NOTICE", None)  # (tests/conftest.py sets it for every other test)
    beekin = [sys.executable, "-m", "beekin"]

    def run(*argv):
        return subprocess.run([*beekin, *argv], capture_output=True, text=True, timeout=600, env=env)

    first = run("fk", "puma560", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6")  # empty cache: compiles, says so once
    assert first.returncode == 0, first.stderr
    notices = [line for line in first.stderr.splitlines() if "compiling the numba kernels" in line]
    assert len(notices) == 1 and notices[0].startswith("beekin fk: "), first.stderr
    compiled = run("compile", "--only", "fk")  # fk_batch and the Jacobian are not in the cache yet
    assert compiled.returncode == 0, compiled.stderr
    assert int(compiled.stdout.strip().splitlines()[-1].split()[0]) > 0, compiled.stdout
    assert "compiling the numba kernels" not in compiled.stderr
    again = run("compile", "--only", "fk")  # all loaded from the cache now
    assert again.returncode == 0, again.stderr
    assert again.stdout.strip().splitlines()[-1].startswith("0 kernels compiled"), again.stdout
    warm = run("fk", "puma560", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6")
    assert warm.returncode == 0 and "compiling" not in warm.stderr, warm.stderr
    assert warm.stdout == first.stdout


def test_compile_lists_its_kinds_and_refuses_an_unknown_one():
    from beekin.cli import compile_command

    listed = subprocess.run([sys.executable, "-m", "beekin", "compile", "--list"], capture_output=True, text=True,
                            check=True, timeout=120)
    assert [line.split()[0] for line in listed.stdout.splitlines()] == list(compile_command.TASK_KEYS)
    bad = subprocess.run([sys.executable, "-m", "beekin", "compile", "--only", "nothing"], capture_output=True,
                         text=True, timeout=120)
    assert bad.returncode == 2 and "invalid choice" in bad.stderr


def test_a_solve_on_a_warm_cache_counts_no_compile():
    """A solve whose kernels are all in numba's cache compiles nothing (the object-mode clock, used only
    where the C library has no clock_gettime, is not counted), so a warm `beekin solve` prints no notice."""
    code = ("from beekin._kernels.compiling import CompileCounter\nimport beekin\n"
            "with CompileCounter() as counter:\n"
            "    beekin.IK('puma560').solve([0.45, 0.15, 0.35], seed=1)\n"
            "print(counter.compiled)")
    subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=900)  # fills
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300)
    assert done.stdout.strip().splitlines()[-1] == "0", done.stdout
