"""The run engine of the experiments: submit tasks, get each result as it finishes.

One interface serves Table I (:mod:`.runner`, JSON files) and campaigns
(:mod:`.campaign`, the SQLite store); the stores stay theirs, the executor is
shared:

- :class:`InlineExecutor`: in this process, one task after the other;
- :class:`LocalExecutor`: a :class:`concurrent.futures.ProcessPoolExecutor` of
  ``workers`` processes, about two tasks per worker queued at a time;
- :class:`DaskExecutor`: a Dask cluster (a scheduler address, or a
  ``LocalCluster`` of single-threaded worker processes).

``executor.map(fn, items)`` returns a :class:`Batch`, an iterator of
:class:`Finished` (the item, the value of ``fn(item)`` or the exception it
raised) in the order the tasks finish; :meth:`Executor.run` drives a batch with
a callback. ``fn`` must be a module-level function (it is pickled), and what it
returns should be small plain data.

Ctrl-C: the first interrupt (while waiting, or raised by the consumer, see
:meth:`Batch.interrupt`) stops submitting and cancels the queued tasks; a local
pool lets the tasks in flight finish and hands them out (its workers ignore
SIGINT), then the batch raises :class:`KeyboardInterrupt`. A second interrupt
abandons the tasks in flight (the local workers are terminated). Dask cancels
every unfinished task at the first interrupt.

A local worker ends by itself within half a second once its driver is gone (even
after a SIGKILL of the driver, which gives the pool no chance to stop it): a watchdog
thread sees that the worker was re-parented and exits.

A task reports progress with :func:`emit`; the executor's ``on_message`` gets it
in the driving process (in-process and local pool only; on Dask it is dropped).
"""

from __future__ import annotations

import multiprocessing
import os
import queue as queue_mod
import signal
import sys
import threading
import time
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sized
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Generic, TextIO, TypeVar

from ..des.errors import ModelError
from .dask_tls import check_address as _check_address
from .dask_tls import dask_security

__all__ = [
    "EXECUTORS",
    "Finished",
    "Batch",
    "Executor",
    "InlineExecutor",
    "LocalExecutor",
    "DaskExecutor",
    "make_executor",
    "dask_security",
    "emit",
]

#: The executors a campaign can be run on (the ``--executor`` choices).
EXECUTORS = ("local", "dask")

T = TypeVar("T")
R = TypeVar("R")

#: Tasks queued per local worker: little is lost in flight, the driver stores results
#: while the workers go on.
_QUEUED_PER_WORKER = 2
#: Seconds between looks at the progress channel while tasks run.
_POLL_S = 0.2
_END = object()
#: Seconds between a local worker's looks at whether its driver is still alive.
_WATCHDOG_S = 0.5
#: Exit status of a worker that ended because its driver was gone (EX_SOFTWARE).
_ORPHAN_EXIT = 70


@dataclass(frozen=True)
class Finished(Generic[T, R]):
    """One finished task: its item and either the value or the exception of ``fn(item)``."""

    item: T
    value: R | None = None
    error: BaseException | None = None

    def result(self) -> R:
        """The value; re-raises the task's exception."""
        if self.error is not None:
            raise self.error
        return self.value  # type: ignore[return-value]


# -- task side ------------------------------------------------------------------------------

_CHANNEL: Any = None  # the multiprocessing queue of a local pool worker
_SINK: Callable[[Any], None] | None = None  # on_message of an in-process batch


def emit(message: Any) -> None:
    """Send ``message`` from the running task to the executor's ``on_message`` (best effort)."""
    if _SINK is not None:
        _SINK(message)
    elif _CHANNEL is not None:
        try:
            _CHANNEL.put_nowait(("message", message))
        except queue_mod.Full:  # pragma: no cover - progress is best effort
            pass


def _watch_driver(parent: int) -> None:
    """End this worker the moment its driver is gone (it was re-parented).

    A SIGKILL of the driver gives the pool no chance to stop its workers; without this
    watchdog they would finish their task, write files for a driver that is gone and
    then block forever on the dead pool's pipe.
    """
    while True:
        time.sleep(_WATCHDOG_S)
        if os.getppid() != parent:
            os._exit(_ORPHAN_EXIT)


def _init_local_worker(channel: Any, parent: int | None = None) -> None:
    global _CHANNEL
    # Ctrl-C is the driver's business: it stops submitting and collects the tasks in flight.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid() if parent is None else parent
    if os.getppid() != parent:  # the driver died before this worker started
        os._exit(_ORPHAN_EXIT)
    threading.Thread(target=_watch_driver, args=(parent,), name="driver-watch", daemon=True).start()
    _CHANNEL = channel
    channel.cancel_join_thread()  # a worker never waits at exit to flush progress
    channel.put(("pid", os.getpid()))  # so that the driver can terminate it (second Ctrl-C)


# -- batches --------------------------------------------------------------------------------


class Batch(Iterator[Finished[T, R]], Generic[T, R]):
    """The tasks of one :meth:`Executor.map` call; iterate for each as it finishes."""

    def __init__(self, items: Iterable[T], stream: TextIO | None, queued: int = 1) -> None:
        self.interrupted = False
        self._stream = stream
        self._items = iter(items)
        self._queued = queued  # tasks in flight at most

    def _take(self, in_flight: int) -> Any:
        """The next item to start, or ``_END`` once interrupted, full or exhausted (an
        item is taken -- e.g. claimed in a shared store -- only when it can start)."""
        if self.interrupted or in_flight >= self._queued:
            return _END
        return next(self._items, _END)

    def __iter__(self) -> Batch[T, R]:
        return self

    def __next__(self) -> Finished[T, R]:
        while True:
            try:
                return self._next()
            except KeyboardInterrupt:
                self.interrupt()
            except StopIteration:
                if self.interrupted:
                    raise KeyboardInterrupt from None
                raise

    def interrupt(self) -> None:
        """Ctrl-C: the first call stops submitting, the second abandons the tasks in flight.

        Call it when the consumer itself catches a :class:`KeyboardInterrupt`; the
        batch then goes on handing out the tasks in flight and raises
        :class:`KeyboardInterrupt` at its end.
        """
        if self.interrupted:
            self._abandon()
            raise KeyboardInterrupt
        self.interrupted = True
        running = self._stop()
        if running:
            print(
                f"swarmdes: interrupted: waiting for {running} run(s) in flight "
                "(Ctrl-C again to abandon them)",
                file=self._stream if self._stream is not None else sys.stderr,
            )

    def __enter__(self) -> Batch[T, R]:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @abstractmethod
    def _next(self) -> Finished[T, R]:
        """The next finished task; StopIteration when none is left."""

    @abstractmethod
    def _stop(self) -> int:
        """Stop submitting, cancel what has not started; the number still in flight."""

    def _abandon(self) -> None:
        """Give up the tasks in flight."""

    def close(self) -> None:
        """Release the batch's resources (waits for tasks in flight unless abandoned)."""


class _InlineBatch(Batch[T, R]):
    def __init__(
        self,
        fn: Callable[[T], R],
        items: Iterable[T],
        on_message: Callable[[Any], None] | None,
        stream: TextIO | None,
    ) -> None:
        super().__init__(items, stream)
        self._fn = fn
        self._on_message = on_message

    def _next(self) -> Finished[T, R]:
        global _SINK
        item = self._take(0)
        if item is _END:
            raise StopIteration
        previous, _SINK = _SINK, self._on_message
        try:
            value = self._fn(item)
        except Exception as err:
            return Finished(item, None, err)
        finally:
            _SINK = previous
        return Finished(item, value)

    def _stop(self) -> int:
        return 0


class _LocalBatch(Batch[T, R]):
    def __init__(
        self,
        fn: Callable[[T], R],
        items: Iterable[T],
        workers: int,
        on_message: Callable[[Any], None] | None,
        stream: TextIO | None,
    ) -> None:
        super().__init__(items, stream, _QUEUED_PER_WORKER * workers)
        self._fn = fn
        self._on_message = on_message
        self._pending: dict[Future[R], T] = {}  # submitted, not handed out yet
        self._ready: deque[Finished[T, R]] = deque()
        self._pids: set[int] = set()
        ctx = multiprocessing.get_context()
        self._channel = ctx.Queue()
        self._pool = ProcessPoolExecutor(
            max_workers=max(1, min(workers, len(items)) if isinstance(items, Sized) else workers),
            mp_context=ctx,
            initializer=_init_local_worker,
            initargs=(self._channel, os.getpid()),
        )
        self._fill()

    def _fill(self) -> None:
        while (item := self._take(len(self._pending))) is not _END:
            self._pending[self._pool.submit(self._fn, item)] = item

    def _next(self) -> Finished[T, R]:
        while not self._ready:
            if not self._pending:
                self._drain()
                raise StopIteration
            timeout = _POLL_S if self._on_message is not None else None
            done, _ = wait(self._pending, timeout=timeout, return_when=FIRST_COMPLETED)
            self._drain()
            for fut in [f for f in self._pending if f in done]:  # in submission order
                item = self._pending.pop(fut)
                if fut.cancelled():
                    continue
                err = fut.exception()
                self._ready.append(Finished(item, None if err else fut.result(), err))
            self._fill()
        return self._ready.popleft()

    def _drain(self) -> None:
        while True:
            try:
                kind, payload = self._channel.get_nowait()
            except queue_mod.Empty:
                return
            if kind == "pid":
                self._pids.add(payload)
            elif self._on_message is not None:
                self._on_message(payload)

    def _stop(self) -> int:
        for fut in self._pending:
            fut.cancel()
        return sum(1 for f in self._pending if not f.cancelled())

    def _abandon(self) -> None:
        self._drain()
        for pid in self._pids:
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        self._pending.clear()

    def close(self) -> None:
        try:
            self._pool.shutdown(wait=True, cancel_futures=True)
        finally:
            self._channel.close()
            self._channel.join_thread()


class _DaskBatch(Batch[T, R]):
    """Tasks submitted as the cluster has room (about two per worker thread), so an
    item is taken from ``items`` (e.g. claimed in a shared store) only when it can run."""

    def __init__(
        self, client: Any, fn: Callable[[T], R], items: Iterable[T], stream: TextIO | None
    ) -> None:
        from dask.distributed import as_completed

        try:
            threads = sum(client.nthreads().values())
        except Exception:  # pragma: no cover - a scheduler that cannot say
            threads = 1
        super().__init__(items, stream, max(2, _QUEUED_PER_WORKER * threads))
        self._client = client
        self._fn = fn
        self._by_key: dict[Any, T] = {}
        self._futures: list[Any] = []
        self._finished = as_completed()
        self._fill()

    def _fill(self) -> None:
        while (item := self._take(len(self._by_key))) is not _END:
            fut = self._client.submit(self._fn, item, pure=False)
            self._by_key[fut.key] = item
            self._futures.append(fut)
            self._finished.add(fut)

    def _next(self) -> Finished[T, R]:
        if self.interrupted or not self._by_key:
            raise StopIteration
        fut = next(self._finished)
        item = self._by_key.pop(fut.key)
        try:
            done: Finished[T, R] = Finished(item, fut.result())
        except Exception as err:
            done = Finished(item, None, err)
        self._fill()
        return done

    def _stop(self) -> int:
        self._client.cancel([f for f in self._futures if not f.done()])
        return 0


# -- executors ------------------------------------------------------------------------------


class Executor(ABC):
    """Where tasks run. Use as a context manager (or call :meth:`close`)."""

    name: str = ""

    def __init__(
        self,
        workers: int = 1,
        *,
        on_message: Callable[[Any], None] | None = None,
        stream: TextIO | None = None,
    ) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ModelError(f"workers={workers!r} must be a positive integer")
        self.workers = workers
        self.on_message = on_message
        self.stream = stream

    @abstractmethod
    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Batch[T, R]:
        """Submit ``fn(item)`` for every item; iterate the batch for the finished tasks."""

    def run(
        self,
        fn: Callable[[T], R],
        items: Iterable[T],
        on_done: Callable[[Finished[T, R]], None],
    ) -> None:
        """Call ``on_done`` with every finished task; see the module docstring for Ctrl-C.

        A :class:`KeyboardInterrupt` raised by ``on_done`` counts as a Ctrl-C; any
        other exception stops the run (the tasks in flight finish first, unhanded).
        """
        with self.map(fn, items) as batch:
            for done in batch:
                try:
                    on_done(done)
                except KeyboardInterrupt:
                    batch.interrupt()

    def close(self) -> None:  # noqa: B027 - most executors hold nothing
        """Release the executor's resources."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


class InlineExecutor(Executor):
    """Every task in this process, one after the other (``emit`` calls ``on_message``)."""

    name = "inline"

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Batch[T, R]:
        return _InlineBatch(fn, items, self.on_message, self.stream)


class LocalExecutor(Executor):
    """A local process pool of ``workers`` processes (one per :meth:`map` call)."""

    name = "local"

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Batch[T, R]:
        return _LocalBatch(fn, items, self.workers, self.on_message, self.stream)


class DaskExecutor(Executor):
    """A Dask cluster: the scheduler at ``scheduler``, or a ``LocalCluster`` of
    ``workers`` single-threaded worker processes when it is ``None``.

    The local cluster listens on 127.0.0.1 only and opens no dashboard unless
    ``dashboard`` (then on 127.0.0.1, port 8787 or a free one). A remote scheduler is
    reached with ``security`` (:func:`dask_security`; by default Dask's own settings,
    ``distributed.comm.tls.*`` and ``distributed.comm.require-encryption``); a plain
    ``tcp://`` address of another machine is refused unless ``allow_insecure``.
    Connects when built; a cluster that cannot be reached is a ModelError.
    """

    name = "dask"

    def __init__(
        self,
        workers: int = 1,
        scheduler: str | None = None,
        *,
        security: Any = None,
        dashboard: bool = False,
        allow_insecure: bool = False,
        on_message: Callable[[Any], None] | None = None,
        stream: TextIO | None = None,
    ) -> None:
        super().__init__(workers, on_message=on_message, stream=stream)
        try:
            import distributed
            from distributed.security import Security
        except ImportError as exc:
            from ..foundation.extras import missing_extra

            raise missing_extra("dask.distributed", "dist") from exc
        if scheduler is not None:
            _check_address(
                scheduler, security if security is not None else Security(), allow_insecure
            )
        self._cluster: Any = None
        self._dashboard = dashboard or scheduler is not None
        try:
            if scheduler is None:
                self._cluster = distributed.LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address="127.0.0.1:8787" if dashboard else None,
                    security=security,
                    protocol="tls://" if security is not None else None,
                )
                self._client: Any = distributed.Client(self._cluster, security=security)
            else:
                self._client = distributed.Client(scheduler, timeout="15s", security=security)
        except Exception as err:  # OSError, TimeoutError, ssl errors, TLS not configured
            if self._cluster is not None:
                self._cluster.close()
            where = f"scheduler {scheduler}" if scheduler else "a local Dask cluster"
            raise ModelError(f"cannot connect to {where}: {type(err).__name__}: {err}") from None

    @property
    def dashboard_link(self) -> str | None:
        """The dashboard's address, or ``None`` when it was not asked for."""
        if not self._dashboard:
            return None
        link: str = self._client.dashboard_link
        return link

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Batch[T, R]:
        return _DaskBatch(self._client, fn, items, self.stream)

    def close(self) -> None:
        try:
            self._client.close()
        finally:
            if self._cluster is not None:
                self._cluster.close()


def make_executor(
    name: str,
    workers: int = 1,
    scheduler: str | None = None,
    *,
    on_message: Callable[[Any], None] | None = None,
    stream: TextIO | None = None,
    dask_options: dict[str, Any] | None = None,
) -> Executor:
    """The executor called ``name`` (``inline``, or one of :data:`EXECUTORS`);
    ``dask_options`` are :class:`DaskExecutor`'s ``security``, ``dashboard`` and
    ``allow_insecure``."""
    if name not in (*EXECUTORS, "inline"):
        raise ModelError(f"executor {name!r} is not one of {', '.join(EXECUTORS)}")
    if scheduler is not None and name != "dask":
        raise ModelError("a scheduler address needs executor 'dask'")
    if name == "dask":
        return DaskExecutor(
            workers, scheduler, on_message=on_message, stream=stream, **(dask_options or {})
        )
    if name == "local":
        return LocalExecutor(workers, on_message=on_message, stream=stream)
    return InlineExecutor(workers, on_message=on_message, stream=stream)
