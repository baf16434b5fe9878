"""Whether beekin's kernels are compiled in this process or loaded from numba's cache.

numba's ``numba:compile`` event starts only when a function is not in the cache, just before it is
compiled (a cached kernel is loaded without it; object-mode blocks, compiled whenever their kernel is
loaded, are left out: the clock's, where the C library has no clock_gettime). :func:`on_first_compile` calls a function once, at the
first such compile of one of beekin's kernels (the ``beekin`` command prints its one-line notice
then); :class:`CompileCounter` counts the kernels compiled while it is installed (``beekin compile``).
No kernel is compiled, loaded or changed here.
"""

from __future__ import annotations

from typing import Callable

from numba.core import event
from numba.core.dispatcher import LiftedCode

_PREFIX = "beekin._kernels"


def _is_ours(ev) -> bool:
    """A compile of one of beekin's kernels; not an object-mode block (`clock.now`'s where the C library
    has no clock_gettime), which numba compiles in every process that runs a kernel calling it (it is
    never cached)."""
    dispatcher = ev.data.get("dispatcher") if isinstance(ev.data, dict) else None
    if isinstance(dispatcher, LiftedCode):
        return False
    module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
    return module == _PREFIX or module.startswith(_PREFIX + ".")


def _name(ev) -> str:
    func = ev.data["dispatcher"].py_func
    return f"{func.__module__.rsplit('.', 1)[-1]}.{func.__qualname__}"


class _FirstCompile(event.Listener):
    def __init__(self, callback: Callable[[str], None]) -> None:
        self._callback: Callable[[str], None] | None = callback

    def on_start(self, ev) -> None:
        callback = self._callback
        if callback is not None and _is_ours(ev):
            self._callback = None  # stays registered: numba iterates over its listeners while it calls them
            callback(_name(ev))

    def on_end(self, ev) -> None:
        pass


def on_first_compile(callback: Callable[[str], None]) -> None:
    """Call ``callback(kernel name)`` once, when the first of beekin's kernels that is not in numba's
    cache starts compiling in this process (never, if every kernel used loads from the cache)."""
    event.register("numba:compile", _FirstCompile(callback))


class CompileCounter(event.Listener):
    """Counts (in ``compiled``) and names (in ``names``) beekin's kernels compiled, not loaded from the
    cache, while installed: ``with CompileCounter() as counter: ...``. Nested compiles (a kernel's
    callees compiled with it) count each."""

    def __init__(self) -> None:
        self.compiled = 0
        self.names: list[str] = []

    def on_start(self, ev) -> None:
        if _is_ours(ev):
            self.compiled += 1
            self.names.append(_name(ev))

    def on_end(self, ev) -> None:
        pass

    def __enter__(self) -> "CompileCounter":
        event.register("numba:compile", self)
        return self

    def __exit__(self, *exc) -> None:
        event.unregister("numba:compile", self)
