"""Where study cases run: in this process, or on a Dask cluster.

- :class:`SerialBackend`: one case after the other, in-process (``--serial``).
- :class:`DaskBackend` without an address: a local ``dask.distributed``
  cluster on this machine (one single-threaded worker process per core), made
  on first use and closed with the backend. This is the default.
- :class:`DaskBackend` with an address (``--scheduler tcp://HOST:PORT`` or the
  ``DASK_SCHEDULER_ADDRESS`` variable): an existing cluster, whose workers
  must have ``clampband`` installed. The connection times out after a few
  seconds with a one-line :class:`~clampband.errors.InputError`.

Dask is an optional extra (``pip install clampband[dask]``), imported only
here and only when a Dask backend is used. Every backend runs the same
function on the same inputs, so results do not depend on the backend; only
the order in which cases finish does.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence

from ..errors import InputError


class SerialBackend:
    """Run cases one after the other in this process."""

    name = "serial"

    def map_unordered(self, fn: Callable, items: Sequence, keys: Sequence[str] | None = None
                      ) -> Iterator[tuple[int, object]]:
        """Yield ``(index, fn(item))`` as each case finishes."""
        for i, item in enumerate(items):
            yield i, fn(item)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def describe(self) -> str:
        return "serial (in-process)"


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise InputError("Dask is not installed: pip install 'clampband[dask]' "
                         "(or run with --serial)") from None
    return distributed


#: open files a local worker process holds (its sockets, pipes, nanny, logs), with room
FILES_PER_WORKER = 32


def _open_file_limit() -> int:
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_NOFILE)
    return soft if soft != resource.RLIM_INFINITY else 1 << 20


def max_local_workers() -> int:
    """The most worker processes a local cluster may start here: four per CPU (more only
    queue for the cores), and no more than the open-file limit can serve (beyond it
    Dask fails with "Too many open files" and hangs)."""
    return max(1, min(4 * (os.cpu_count() or 1), _open_file_limit() // FILES_PER_WORKER))


class DaskBackend:
    """Run cases on a Dask cluster: a local one (``address=None``) or an existing one.

    Parameters
    ----------
    address : scheduler address ``tcp://HOST:PORT``; None: start a local cluster
    n_workers : workers of the local cluster (default: all cores)
    threads_per_worker : threads per local worker (default 1: the solvers are
        single-threaded compiled code, processes scale, threads do not)
    timeout_s : connection timeout for ``address``
    """

    def __init__(self, address: str | None = None, n_workers: int | None = None,
                 threads_per_worker: int = 1, timeout_s: float = 3.0):
        top = max_local_workers()
        if n_workers is not None and not 1 <= n_workers <= top:
            raise InputError(f"workers = {n_workers}; allowed: 1 to {top} on this machine "
                             f"({os.cpu_count() or 1} CPUs, open-file limit "
                             f"{_open_file_limit()})")
        self.address = address
        self.n_workers = n_workers or os.cpu_count() or 1
        self.threads_per_worker = threads_per_worker
        self.timeout_s = timeout_s
        self._client = None
        self._cluster = None

    @property
    def name(self) -> str:
        return f"dask {self.address}" if self.address else "dask-local"

    def describe(self) -> str:
        if self.address:
            return f"Dask cluster at {self.address}"
        return (f"local Dask cluster ({self.n_workers} worker processes x "
                f"{self.threads_per_worker} thread)")

    # -- lifecycle ----------------------------------------------------------
    def start(self):
        """Connect (or start the local cluster); returns the ``distributed.Client``."""
        if self._client is not None:
            return self._client
        distributed = _import_distributed()
        if self.address:
            self._client = connect(self.address, self.timeout_s)
        else:
            # the workers must not see a Ctrl-C (tracebacks); and a half-made cluster
            # cannot be closed (a traceback at exit). Worker logs below CRITICAL stay
            # quiet: a failed task reaches the client as its exception, and a worker's
            # heartbeat to a scheduler already shut down by Ctrl-C is no error of the run
            with _sigint_ignored():
                self._cluster = distributed.LocalCluster(
                    n_workers=self.n_workers, threads_per_worker=self.threads_per_worker,
                    processes=True, dashboard_address=None, silence_logs=logging.CRITICAL)
                self._client = distributed.Client(self._cluster)
        return self._client

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- work ---------------------------------------------------------------
    def map_unordered(self, fn: Callable, items: Sequence, keys: Sequence[str] | None = None
                      ) -> Iterator[tuple[int, object]]:
        """Submit every case, then yield ``(index, result)`` as each finishes."""
        distributed = _import_distributed()
        client = self.start()
        futures = {}
        for i, item in enumerate(items):
            key = f"clampband-case-{keys[i]}" if keys is not None else None
            fut = client.submit(fn, item, key=key, pure=False)
            futures[fut] = i
        try:
            for fut in distributed.as_completed(list(futures), loop=client.loop):
                yield futures[fut], fut.result()
        finally:
            for fut in futures:
                fut.cancel()


@contextlib.contextmanager
def _sigint_ignored():
    """Ignore SIGINT for the block: processes started inside inherit it.

    The local cluster's workers then never see the Ctrl-C meant for this process
    (which closes them), so none prints a traceback of its own. A Ctrl-C during
    the block itself (the few seconds the cluster starts) is lost.
    """
    previous = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread() or previous is None:
        yield  # only the main thread sets handlers; None: one not set from Python
        return
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _probe(address: str, timeout_s: float) -> None:
    """Open and close one Dask comm to ``address`` (handshake included), or raise."""
    import asyncio

    from distributed.comm import connect as comm_connect

    async def once():
        comm = await comm_connect(address, timeout=f"{timeout_s:g}s")
        await comm.close()

    asyncio.run(asyncio.wait_for(once(), timeout_s + 1.0))


def connect(address: str, timeout_s: float = 3.0):
    """A ``distributed.Client`` for ``address``, or a one-line :class:`InputError`.

    The address is probed first with a bare Dask comm (so a port that answers
    with something else than a Dask scheduler fails cleanly), then a client
    connects, each within ``timeout_s``.
    """
    distributed = _import_distributed()
    address = address.strip()
    if "://" not in address and ":" not in address:
        raise InputError(f"scheduler address '{address}' is not of the form tcp://HOST:PORT")
    try:
        _probe(address, timeout_s)
        return distributed.Client(address, timeout=f"{timeout_s:g}s", set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - any failure to connect is one message
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        what = "" if isinstance(exc, OSError | TimeoutError) else \
            "something answered, but not as a Dask scheduler: "
        raise InputError(f"cannot reach the Dask scheduler at {address} within "
                         f"{timeout_s:g} s ({what}{type(exc).__name__}: {msg[:120]})") from None


def make_backend(serial: bool = False, scheduler: str | None = None,
                 workers: int | None = None):
    """The backend the CLI options ask for (``DASK_SCHEDULER_ADDRESS`` when no address).

    ``serial`` wins; then an explicit or environment scheduler address; then a
    local cluster (falling back to serial, with a warning, if Dask is missing).
    """
    if serial:
        if scheduler:
            raise InputError("--serial and --scheduler exclude each other")
        return SerialBackend()
    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    if address:
        _import_distributed()
        return DaskBackend(address=address)
    try:
        _import_distributed()
    except InputError:
        import warnings

        warnings.warn("Dask is not installed; running the study serially", stacklevel=2)
        return SerialBackend()
    return DaskBackend(n_workers=workers)
