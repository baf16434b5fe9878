"""Talking to a Dask cluster without hanging: connecting, and waiting for results.

Dask's own ``Client(address, timeout=...)`` bounds the TCP connection only: a port that accepts
but does not speak Dask (a web server, say) keeps its handshake waiting for minutes. And futures
whose every worker has died stay pending for ever, because the scheduler waits for a new worker.
So :func:`connect` first asks the address for its identity itself, under one deadline, and
:func:`completed` looks for finished results in short slices, asking the scheduler every second
how many workers it has; with none for `no_worker_s` seconds (or a scheduler that stops answering) it raises
:class:`ClusterError`, and the caller keeps what it stored so far.

(Written here rather than left to Dask because Dask has no option for either: its comm handshake
has no timeout, and a task without workers is simply "no-worker", never an error.)
"""

from __future__ import annotations

import concurrent.futures
import time
from typing import Iterable, Iterator

from ._optional import require
from .exceptions import ClusterError, InvalidInputError

__all__ = ["ClusterError", "connect", "completed", "NO_WORKER_S"]

NO_WORKER_S = 30.0
"""Seconds a cluster may have no worker at all while work is pending before the run is abandoned."""

_HANDSHAKE_S = 2.0  # what a peer that accepted the connection has to answer Dask's handshake [s]
_POLL_S = 0.05  # the pause between looks for finished results [s]
_CHECK_S = 1.0  # the pause between questions to the scheduler about its workers [s]


async def _exchange(address: str, timeout: float):
    from distributed.comm import connect as comm_connect

    comm = await comm_connect(address, timeout=timeout)  # the handshake inside has no timeout of its own
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


async def _identity(address: str, timeout: float):
    """The identity dict of what answers at `address`. A tcp:// address is first reached with a
    plain connection within `timeout` s (OSError when nothing accepts); what accepts then has
    _HANDSHAKE_S s to answer as Dask (asyncio.TimeoutError when it does not)."""
    import asyncio

    from distributed.comm import parse_address, parse_host_port

    scheme, location = parse_address(address)
    answer_within = timeout + _HANDSHAKE_S
    if scheme == "tcp":
        host, port = parse_host_port(location)
        try:
            _, writer = await asyncio.wait_for(asyncio.open_connection(host, port), timeout)
        except asyncio.TimeoutError:
            raise OSError(f"no connection to {host}:{port} within {timeout:g} s") from None
        writer.close()
        answer_within = _HANDSHAKE_S
    return await asyncio.wait_for(_exchange(address, timeout), answer_within)


def _ask_identity(address: str, timeout: float):
    """_identity, in a thread of its own (so this works inside a running event loop too)."""
    import asyncio  # (imported here: asyncio costs every start-up of beekin some 0.02 s)

    pool = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="beekin-dask-identity")
    try:
        return pool.submit(asyncio.run, _identity(address, timeout)).result(timeout + _HANDSHAKE_S + 1.0)
    finally:
        pool.shutdown(wait=False)  # a peer that never answers must not hold this caller


def connect(address, timeout: float = 5.0, *, what: str = "--scheduler"):
    """A distributed.Client of the Dask scheduler at `address` (tcp://HOST:PORT). InvalidInputError,
    within about `timeout` seconds, when distributed is missing, the address is malformed, nothing
    answers there, or what answers is not a Dask scheduler (within `timeout` + 2 s in all)."""
    if not isinstance(address, str):
        raise InvalidInputError(f"{what} must be an address tcp://HOST:PORT (a string); got {address!r}")
    require("distributed", f"{what}")
    import asyncio

    from distributed import Client

    advice = ("start one with `dask scheduler` (and `dask worker ADDRESS`), or leave the scheduler out "
              "to run on this machine")
    try:
        identity = _ask_identity(address, timeout)
    except (asyncio.TimeoutError, concurrent.futures.TimeoutError, TimeoutError):
        raise InvalidInputError(f"no Dask scheduler answered at {address!r} within {_HANDSHAKE_S:g} s "
                                f"(something accepts connections there but does not speak Dask?); {advice}") from None
    except OSError as exc:
        raise InvalidInputError(f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s "
                                f"({type(exc).__name__}: {exc}); {advice}") from None
    except (ValueError, TypeError) as exc:
        raise InvalidInputError(f"bad scheduler address {address!r}: {exc}; expected tcp://HOST:PORT") from None
    except Exception as exc:  # whatever a non-Dask peer's bytes make of Dask's decoder
        raise InvalidInputError(f"what answers at {address!r} is not a Dask scheduler "
                                f"({type(exc).__name__}); {advice}") from None
    if not isinstance(identity, dict) or identity.get("type") != "Scheduler":
        raise InvalidInputError(f"what answers at {address!r} is not a Dask scheduler; {advice}")
    try:
        return Client(address, timeout=f"{timeout}s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise InvalidInputError(f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s "
                                f"({type(exc).__name__}); {advice}") from None


def _worker_count(client, timeout: float) -> int:
    """How many workers the scheduler has now; ClusterError when it does not answer in `timeout` s."""
    try:
        return len(client.sync(client.scheduler.identity, callback_timeout=timeout).get("workers", {}))
    except Exception as exc:
        raise ClusterError(f"the Dask scheduler stopped answering ({type(exc).__name__})") from None


class _Watch:
    """Whether the cluster has had no worker for longer than `no_worker_s`, asked at most every _CHECK_S."""

    def __init__(self, client, no_worker_s: float):
        self.client, self.no_worker_s = client, no_worker_s
        self.since = None
        self.last = time.monotonic()

    def progress(self) -> None:
        self.since = None

    def check(self, pending: int) -> None:
        now = time.monotonic()
        if now - self.last < _CHECK_S:
            return
        self.last = now
        if _worker_count(self.client, 5.0):
            self.since = None
        elif self.since is None:
            self.since = now
        elif now - self.since > self.no_worker_s:
            raise ClusterError(f"the Dask cluster has had no worker for {self.no_worker_s:g} s with "
                               f"{pending} task(s) pending (did the last worker die?); "
                               "start a worker (`dask worker ADDRESS`) and run again")


def completed(client, futures: Iterable, *, no_worker_s: float | None = None) -> Iterator[tuple[object, object]]:
    """Yield (future, result) for each of `futures` as it finishes. Raises ClusterError when the
    cluster has had no worker for `no_worker_s` seconds (default NO_WORKER_S) while futures were
    pending, when the scheduler stops answering, or when a worker died running a task as often as
    Dask allows. An exception a task raised itself propagates as it is."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    watch = _Watch(client, NO_WORKER_S if no_worker_s is None else float(no_worker_s))
    futures = list(futures)
    pending = len(futures)
    # with_results: the results are gathered on Dask's own event loop, waiting as long as it takes
    # (one whose data died with its worker is computed again), never under a timeout of ours
    finishing = as_completed(futures, loop=client.loop, with_results=True)
    while pending:
        try:
            done = finishing.next_batch(block=False)
        except KilledWorker as exc:
            raise ClusterError(f"Dask workers died running the same task again and again ({exc})") from None
        except concurrent.futures.CancelledError:
            raise ClusterError("the Dask scheduler cancelled the work (was it restarted?)") from None
        for future, result in done:
            pending -= 1
            watch.progress()
            yield future, result
        if not done and pending:
            time.sleep(_POLL_S)
            watch.check(pending)
