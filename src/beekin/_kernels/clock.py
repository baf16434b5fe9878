"""Wall-clock time from compiled code (for time limits).

Where the C library has ``clock_gettime`` (Linux, macOS, the BSDs) the compiled code calls it
directly, with the clock ``time.perf_counter`` reads on Linux (``CLOCK_MONOTONIC``): a few tens of
nanoseconds a read, without the GIL, and nothing is compiled when a kernel is loaded from numba's
cache. Elsewhere (Windows) it is an object-mode block calling ``time.perf_counter`` (about a
microsecond a read; numba compiles that block in every process that loads a kernel calling it).
"""

from __future__ import annotations

import ctypes
import time

import numba as nb
from llvmlite import ir
from llvmlite import binding as ll
from numba.core import cgutils, types
from numba.extending import intrinsic

_SYMBOL = "beekin_clock_gettime"  # the name the compiled code calls, bound to the C library's function


def _clock_gettime_address() -> int:
    """The address of the C library's clock_gettime, or 0 where there is none (or no CLOCK_MONOTONIC)."""
    if not hasattr(time, "CLOCK_MONOTONIC") or ctypes.sizeof(ctypes.c_void_p) != 8:
        return 0
    try:
        function = ctypes.CDLL(None).clock_gettime
    except (AttributeError, OSError, TypeError):
        return 0
    return ctypes.cast(function, ctypes.c_void_p).value or 0


_ADDRESS = _clock_gettime_address()
NATIVE = _ADDRESS != 0
"""True when compiled code reads the clock through clock_gettime (no object mode)."""

if NATIVE:
    ll.add_symbol(_SYMBOL, _ADDRESS)


@intrinsic
def _monotonic_seconds(typingctx):
    """clock_gettime(CLOCK_MONOTONIC) as float64 seconds, converted as time.perf_counter converts it
    (whole nanoseconds, then divided by 1e9). `struct timespec` is two 64-bit integers on the 64-bit
    platforms this is used on (time_t and long)."""

    def codegen(context, builder, signature, args):
        i32, i64 = ir.IntType(32), ir.IntType(64)
        timespec = ir.LiteralStructType([i64, i64])
        function = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i32, [i32, timespec.as_pointer()]),
                                                  _SYMBOL)
        spec = cgutils.alloca_once(builder, timespec)
        builder.call(function, [ir.Constant(i32, time.CLOCK_MONOTONIC), spec])
        seconds = builder.load(cgutils.gep_inbounds(builder, spec, 0, 0))
        nanoseconds = builder.load(cgutils.gep_inbounds(builder, spec, 0, 1))
        total = builder.add(builder.mul(seconds, ir.Constant(i64, 1_000_000_000)), nanoseconds)
        return builder.fdiv(builder.sitofp(total, ir.DoubleType()), ir.Constant(ir.DoubleType(), 1e9))

    return types.float64(), codegen


if NATIVE:
    @nb.njit(cache=True, nogil=True)
    def now():
        """The monotonic clock [s] from compiled code (time.perf_counter's on Linux); a few tens of
        nanoseconds a call."""
        return _monotonic_seconds()
else:
    @nb.njit(cache=True)
    def now():
        """time.perf_counter() [s] from compiled code (object mode: about a microsecond a call, so
        kernels read it once per cycle or descent, and only when a time limit is set)."""
        with nb.objmode(t="float64"):
            t = time.perf_counter()
        return t


@nb.njit(cache=True, inline="always")
def out_of_time(t0, time_limit):
    """True when time_limit > 0 [s] and more than time_limit has passed since t0 [s]."""
    return time_limit > 0.0 and now() - t0 > time_limit
