"""SIGINT, SIGTERM and SIGHUP end every command the same way: the work stops, no partial output is
left (writers discard their temporary files as for any exception), one line says why and the exit
status is 128 + the signal's number (130, 143, 129).

A signal is turned into an exception (KeyboardInterrupt, or its subclass :class:`Terminated`) only in
plain Python code. Compiled kernels call back into Python now and then (numba unpickling a
constant, an object-mode clock read where the C library has no clock_gettime; the compiler its
ctypes callbacks): an exception raised there
comes out of the compiled call as numba's ``SystemError: ... returned a result with an exception
set``, or is lost. So while the signal arrives in
such a callback it is held and delivered again every few milliseconds, until it lands in Python code
(at the latest when the compiled call returns)."""

from __future__ import annotations

import contextlib
import functools
import importlib.util
import os
import signal
import threading

SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))
_RETRY_S = 0.005


@functools.lru_cache(maxsize=1)
def _callback_dirs() -> tuple[str, ...]:
    """The folders of the Python code that compiled code calls back into: numba's and llvmlite's
    (unpickling constants, the compiler's ctypes callbacks, whose exceptions are swallowed), and
    beekin's kernels (their object-mode blocks); found without importing numba."""
    folders = [os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "_kernels")]
    for package in ("numba", "llvmlite"):
        spec = importlib.util.find_spec(package)
        if spec is not None and spec.submodule_search_locations:
            folders += [os.path.abspath(f) for f in spec.submodule_search_locations]
    return tuple(folders)


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised like Ctrl-C's KeyboardInterrupt; `signum` is the signal's number."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"signal {signum}")
        self.signum = signum


def exit_status(exc: BaseException) -> int:
    """128 + the signal's number: 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP."""
    return 128 + (exc.signum if isinstance(exc, Terminated) else int(signal.SIGINT))


def describe(exc: BaseException) -> str:
    """'interrupted' for Ctrl-C, 'terminated (SIGTERM)' / 'hung up (SIGHUP)' for the others."""
    if not isinstance(exc, Terminated):
        return "interrupted"
    name = signal.Signals(exc.signum).name
    return f"hung up ({name})" if name == "SIGHUP" else f"terminated ({name})"


def interrupt_of(exc: BaseException | None) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt `exc` is or was caused by (numba's SystemError wraps one that was raised
    in a callback of compiled code), or None."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _in_callback(frame) -> bool:
    """True when `frame` is Python code that compiled code called back into (numba's own, or an
    object-mode block of beekin's kernels). A signal that arrives while the handler itself runs
    (starting its timer, on a busy machine) is judged by the frame the handler interrupted."""
    own = (os.path.abspath(__file__), os.path.abspath(threading.__file__))
    while frame is not None and os.path.abspath(frame.f_code.co_filename) in own:
        frame = frame.f_back
    filename = os.path.abspath(frame.f_code.co_filename) if frame is not None else ""
    return any(filename.startswith(folder + os.sep) for folder in _callback_dirs())


@contextlib.contextmanager
def signals_as_interrupts():
    """While inside (main thread only): SIGINT raises KeyboardInterrupt, SIGTERM and SIGHUP raise
    Terminated, never inside a callback of compiled code; the previous handlers are restored after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    main_id = threading.get_ident()

    def handler(signum, frame):
        if _in_callback(frame):  # deliver it again once the compiled code is back in Python
            timer = threading.Timer(_RETRY_S, signal.pthread_kill, (main_id, signum))
            timer.daemon = True
            timer.start()
            return
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(signum)

    previous = {}
    for signum in SIGNALS:
        current = signal.getsignal(signum)
        if current is signal.SIG_IGN:  # e.g. nohup's SIGHUP, a background job's SIGINT: left ignored
            continue
        previous[signum] = signal.signal(signum, handler)
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)
