"""Printing text that users and files wrote (robot, joint, pose, obstacle and goal names, file names,
messages quoting them): always as literal text, never read as rich markup (``[bold]``,
``[link=...]``), emoji codes (``:x:``) or terminal control sequences (an escape byte, a carriage
return). Every command prints such text through this module: :func:`text` for rich tables and
lines, :func:`plain` for plain ``print`` lines, :func:`console` for a rich console that reads no
emoji codes and highlights nothing on its own."""

from __future__ import annotations

import re

_CONTROL = re.compile(r"[\x00-\x08\x0a-\x1f\x7f-\x9f]")  # C0 but the tab, DEL, C1


def plain(value) -> str:
    """str(value) with every control character (newline and escape included) shown as an escape
    (``\\x1b``, ``\\n``), so that no name can move the cursor, open a link, or split a one-line message."""
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], str(value))


def text(value, style: str = ""):
    """`value` as a rich Text: shown exactly as written (after :func:`plain`), whatever brackets,
    colons or escapes it holds."""
    from rich.text import Text

    return Text(plain(value), style=style)


def console(stderr: bool = False):
    """A rich Console that replaces no emoji codes and colours nothing by itself; markup in literal
    strings of beekin's own (``[bold]``) still works, user text goes in through :func:`text`."""
    from rich.console import Console

    return Console(stderr=stderr, emoji=False, highlight=False)
