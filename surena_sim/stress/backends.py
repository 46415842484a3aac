"""Where the runs of a stress sweep execute: in this process, a local process pool, or a Dask cluster.

A backend only submits picklable calls ``fn(arg)`` and waits for any of them to finish; which run to do next
is decided by the sweep in this process, so the results do not depend on the backend (see ``sweep``).

- ``serial``: runs each call when it is submitted.
- ``process``: :class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn`` start method (safe with
  MuJoCo / OpenGL state and on every OS); ``workers`` processes, default the machine's cores.
- ``dask``: a :class:`dask.distributed.Client` on ``scheduler`` (``tcp://host:8786``), a given client, or,
  with neither, a ``LocalCluster`` of ``workers`` single-threaded worker processes started here and closed
  with the backend. The workers need the package installed (same version).
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import multiprocessing
import os
from collections.abc import Callable, Iterable
from typing import Any, Protocol

from surena_sim.errors import SurenaError

_LOG = logging.getLogger(__name__)

BACKENDS = ("serial", "process", "dask")


class Backend(Protocol):
    """Submit calls and wait for them.

    Attributes:
        name: one of :data:`BACKENDS`.
        workers: how many calls can run at once (for logs and ETA only).

    """

    name: str
    workers: int

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> Any:
        """Start ``fn(arg)``; returns a future (``result()``, ``done()``)."""

    def wait_any(self, futures: Iterable[Any]) -> tuple[set[Any], set[Any]]:
        """Block until at least one future is done: ``(done, not_done)``."""

    def close(self) -> None:
        """Release the workers (cancelling what has not started)."""


class SerialBackend:
    """Runs every call at submission, in this process."""

    name = "serial"
    workers = 1

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> cf.Future:
        """Run ``fn(arg)`` now; the returned future holds its result or exception."""
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(arg))
        except BaseException as exc:
            if isinstance(exc, KeyboardInterrupt | SystemExit):
                raise
            future.set_exception(exc)
        return future

    def wait_any(self, futures: Iterable[cf.Future]) -> tuple[set[cf.Future], set[cf.Future]]:
        """Every future is already done."""
        futures = set(futures)
        return futures, set()

    def close(self) -> None:
        """Nothing to release."""


class ProcessBackend:
    """A spawn-context process pool of ``workers`` processes."""

    name = "process"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = max(1, int(workers or os.cpu_count() or 1))
        self._pool = cf.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=multiprocessing.get_context("spawn")
        )

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> cf.Future:
        """Queue ``fn(arg)`` on the pool."""
        return self._pool.submit(fn, arg)

    def wait_any(self, futures: Iterable[cf.Future]) -> tuple[set[cf.Future], set[cf.Future]]:
        """Wait for the first to finish."""
        done, not_done = cf.wait(set(futures), return_when=cf.FIRST_COMPLETED)
        return set(done), set(not_done)

    def close(self) -> None:
        """Shut the pool down, cancelling queued calls."""
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskBackend:
    """Runs calls on a Dask distributed cluster.

    Args:
        scheduler: scheduler address (``tcp://host:8786``); ignored when ``client`` is given. With neither,
            a local cluster of ``workers`` processes (one thread each) is started and closed by :meth:`close`.
        client: an existing :class:`dask.distributed.Client` (not closed by :meth:`close`).
        workers: processes of the local cluster (default: the machine's cores); unused otherwise.

    """

    name = "dask"

    def __init__(self, scheduler: str | None = None, client: Any = None, workers: int | None = None) -> None:
        try:
            from dask import distributed
        except ImportError as exc:  # pragma: no cover - dask is a dependency
            raise SurenaError("--backend dask needs dask[distributed] installed") from exc
        self._distributed = distributed
        self._own_client = client is None
        self._cluster: Any = None
        if client is None and not scheduler:
            n = max(1, int(workers or os.cpu_count() or 1))
            try:
                self._cluster = distributed.LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
                )
                client = distributed.Client(self._cluster)
            except Exception as exc:
                if self._cluster is not None:
                    self._cluster.close()
                raise SurenaError(f"--backend dask: cannot start a local cluster ({exc})") from exc
            _LOG.info("dask backend: local cluster of %d worker processes", n)
        elif client is None:
            try:
                client = distributed.Client(scheduler, timeout=30)
            except OSError as exc:
                raise SurenaError(f"--scheduler {scheduler}: cannot connect ({exc})") from exc
        self._client = client
        n_threads = sum(self._client.nthreads().values())
        self.workers = max(1, int(n_threads))
        _LOG.info("dask backend on %s with %d worker threads", self._client.scheduler.address, self.workers)

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> Any:
        """Submit ``fn(arg)`` (``pure=False``: each submission runs)."""
        return self._client.submit(fn, arg, pure=False)

    def wait_any(self, futures: Iterable[Any]) -> tuple[set[Any], set[Any]]:
        """Wait for the first to finish."""
        result = self._distributed.wait(list(futures), return_when="FIRST_COMPLETED")
        return set(result.done), set(result.not_done)

    def close(self) -> None:
        """Close the client (and the local cluster) if this backend opened it."""
        if self._own_client:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def make_backend(name: str, workers: int | None = None, scheduler: str | None = None) -> Backend:
    """Return the backend called ``name`` (one of :data:`BACKENDS`).

    Raises:
        SurenaError: unknown name, or a Dask scheduler that cannot be reached.

    """
    if name == "serial":
        return SerialBackend()
    if name == "process":
        return ProcessBackend(workers)
    if name == "dask":
        return DaskBackend(scheduler, workers=workers)
    raise SurenaError(f"--backend: unknown backend {name!r} (valid: {', '.join(BACKENDS)})")
