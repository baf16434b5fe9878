"""The `beekin` command. Each sub-command lives in its own module with `add_parser(subparsers)`;
errors beekin raises on purpose become one line on stderr and exit status 2, never a traceback."""

from __future__ import annotations

import argparse
import os
import sys

from ..exceptions import BeekinError
from . import (batch_commands, compare_command, compile_command, core_commands, plot_command, study_commands,
               view_command)
from .output import plain
from .signals import SIGNALS, describe, exit_status, interrupt_of, signals_as_interrupts

# Sub-command modules, in the order `beekin --help` lists them.
COMMAND_MODULES = [core_commands, batch_commands, plot_command, compare_command, study_commands, view_command,
                   compile_command]
# Commands that run no compiled kernel (they start without numba); every other one prints a one-line
# notice on stderr before the first kernel it needs that is not in numba's cache is compiled.
NO_KERNELS = frozenset({"robots", "analyse", "analyze", "compile"})


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, as argparse does, without the usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from .._version import __version__

    parser = _Parser(prog="beekin", description="Inverse kinematics of robot arms with bio-inspired optimisers.")
    parser.add_argument("--version", action="version", version=f"beekin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in COMMAND_MODULES:
        module.add_parsers(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command not in NO_KERNELS:
        compile_command.announce_first_compile(args.command)
    try:
        with signals_as_interrupts():  # SIGINT, SIGTERM, SIGHUP: the work stops as for any exception
            return int(args.func(args) or 0)
    except BeekinError as exc:
        print(f"beekin {args.command}: error: {plain(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C, or Terminated (SIGTERM, SIGHUP)
        print(f"beekin {args.command}: {describe(exc)}", file=sys.stderr)
        return exit_status(exc)
    except SystemError as exc:  # numba's wrapping of an interrupt raised inside a compiled call
        interrupt = interrupt_of(exc)
        if interrupt is None:
            raise
        print(f"beekin {args.command}: {describe(interrupt)}", file=sys.stderr)
        return exit_status(interrupt)
    except BrokenPipeError:
        return 0
    except OSError as exc:  # a file that cannot be read or written: one line, like any bad input
        where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        print(plain(f"beekin {args.command}: error: cannot access{where}: {exc.strerror or exc}"), file=sys.stderr)
        return 2


INTERRUPTED = frozenset(128 + int(signum) for signum in SIGNALS)  # main's statuses after SIGINT, SIGTERM, SIGHUP


def run() -> None:
    """The `beekin` command (and `python -m beekin`): main(), then exit with its status. After a
    signal the process ends with os._exit, its output streams flushed first: where the signal
    interrupted code CPython was running for an import, CPython itself ends the process by SIGINT
    at exit, whatever status main returned; the status promised is 128 + the signal's number."""
    code = main()
    if code in INTERRUPTED:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):  # a closed pipe: nothing more to say
                pass
        os._exit(code)
    sys.exit(code)

