"""Where independent tasks run: in this process, in a pool of local processes, or on Dask.

    with open_executor("dask") as executor:        # a LocalCluster sized to the machine
        future = executor.submit(fn, *args)        # a concurrent.futures.Future

Every kind yields a :class:`concurrent.futures.Executor` (:class:`Backend`), so a caller (a sweep,
the search's starts through ``plan(..., executor=...)``) does not know which one it has. A task is
a plain module-level function whose arguments are plain data (a problem file's text and path, a
dict of values): the worker rebuilds robots and NLPs itself; no CasADi object travels.

Dask: ``distributed.Client(address)`` when a scheduler address is given (argument or the
``PLANNER_SCHEDULER`` environment variable), else a ``LocalCluster`` of single-threaded worker
processes. A task whose worker process dies is rescheduled by the Dask scheduler on another worker
(up to its ``distributed.scheduler.allowed-failures`` times, 3 by default, then the future raises
``KilledWorker``); tasks are submitted with ``pure=False`` (two equal submissions are two tasks)
and without ``retries=``, which would re-run a task that raised: a solve that throws is
deterministic and recorded as failed by the caller, not repeated.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future
from contextlib import ExitStack, contextmanager

from .errors import InputError, PlannerError
from .planning.parallel import default_workers, local_pool

SCHEDULER_ENV = "PLANNER_SCHEDULER"
"""Environment variable naming a Dask scheduler (``tcp://HOST:PORT``) to use instead of a local cluster."""

KINDS = ("dask", "processes", "serial")


class SerialExecutor(Executor):
    """Runs each task in this process when it is submitted (a finished future comes back)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: B036 - handed to the caller through the future
            if isinstance(exc, KeyboardInterrupt | SystemExit):
                raise
            future.set_exception(exc)
        return future


class Backend(Executor):
    """An executor of one kind with what a caller may want to show about it."""

    def __init__(
        self, inner: Executor, kind: str, workers: int, client=None, dashboard: str | None = None
    ) -> None:
        self.inner, self.kind, self.workers = inner, kind, workers
        self.client = client
        """The ``distributed.Client`` of a Dask backend (None otherwise)."""
        self.dashboard = dashboard
        """The Dask dashboard's address, when one is served."""
        self.address = client.scheduler.address if client is not None else None
        """The Dask scheduler's address."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        return self.inner.submit(fn, *args, **kwargs)

    def workers_now(self) -> int:
        """The workers' threads at this moment: a Dask cluster's may grow or shrink while a study
        runs (a worker joins, an adaptive cluster scales); the other kinds keep theirs."""
        if self.client is None:
            return self.workers
        try:
            return max(1, sum(self.client.nthreads().values()))
        except (OSError, TimeoutError):  # the scheduler unreachable for now: what it had
            return self.workers

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if self.kind == "dask":  # ClientExecutor.shutdown(wait) cancels what is not done unless wait
            self.inner.shutdown(wait=wait and not cancel_futures)
        else:
            self.inner.shutdown(wait=wait, cancel_futures=cancel_futures)

    def describe(self) -> str:
        where = {"serial": "in this process", "processes": "local processes"}.get(self.kind, "Dask")
        if self.kind == "dask":
            where = f"Dask at {self.address}"
        return f"{self.workers} worker{'s' if self.workers != 1 else ''} ({where})"


def _dashboard() -> bool:
    """Whether a local cluster serves the dashboard's pages (they need bokeh; without it the
    scheduler's HTTP server still answers, on a free port, with health and metrics only)."""
    return importlib.util.find_spec("bokeh") is not None


@contextmanager
def open_executor(
    kind: str = "dask",
    scheduler: str | None = None,
    workers: int | None = None,
    log: Callable[[str], None] | None = None,
) -> Iterator[Backend]:
    """An executor of ``kind`` (``dask``, ``processes`` or ``serial``), shut down on exit.

    ``scheduler``: a Dask scheduler's address (default: ``$PLANNER_SCHEDULER``; only with
    ``dask``); without one, a ``LocalCluster`` of ``workers`` single-threaded processes (default:
    :func:`planner.planning.parallel.default_workers`) runs for the block. ``log(str)`` receives
    where the tasks run and the dashboard's address when there is one.

    Raises:
        InputError: an unknown kind, a scheduler with another kind, ``workers`` < 1, or a
            scheduler that cannot be reached.
    """
    say = log or (lambda _msg: None)
    if kind not in KINDS:
        raise InputError(f"executor: expected one of {list(KINDS)}, got {kind!r}")
    if workers is not None and workers < 1:
        raise InputError(f"executor: workers must be >= 1, got {workers}")
    if scheduler is None and kind == "dask":
        scheduler = os.environ.get(SCHEDULER_ENV) or None
    if scheduler is not None and kind != "dask":
        raise InputError(f"executor: a scheduler address ({scheduler}) needs the dask executor, not {kind}")
    with ExitStack() as stack:
        if kind == "serial":
            backend = Backend(SerialExecutor(), kind, 1)
        elif kind == "processes":
            n = workers or default_workers()
            backend = Backend(stack.enter_context(local_pool(n)), kind, n)
        else:
            backend = stack.enter_context(_dask(scheduler, workers))
            if backend.dashboard:
                say(f"Dask dashboard: {backend.dashboard}")
        say(f"running on {backend.describe()}")
        try:
            yield backend
        finally:
            backend.shutdown(wait=False, cancel_futures=True)


@contextmanager
def _dask(scheduler: str | None, workers: int | None) -> Iterator[Backend]:
    import distributed

    with ExitStack() as stack:
        if scheduler is not None:
            try:
                client = stack.enter_context(distributed.Client(scheduler, timeout="10s"))
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"scheduler {scheduler}: cannot connect ({exc})") from None
            n = max(1, sum(client.nthreads().values()))
        else:
            n = workers or default_workers()
            try:
                cluster = stack.enter_context(
                    distributed.LocalCluster(
                        n_workers=n,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=":0",  # a free port: never another cluster's 8787
                        silence_logs=40,  # errors only: a worker's restart is reported by the caller
                    )
                )
            except RuntimeError as exc:  # "Nanny failed to start." (the worker processes did not)
                raise PlannerError(_unstarted(exc)) from None
            client = stack.enter_context(distributed.Client(cluster))
        served = "dashboard" in client.scheduler_info().get("services", {})
        dashboard = client.dashboard_link if served and (scheduler is not None or _dashboard()) else None
        yield Backend(client.get_executor(pure=False), "dask", n, client=client, dashboard=dashboard)


def _unstarted(exc: RuntimeError) -> str:
    """Why a LocalCluster's workers did not start, and what to do (Dask spawns them: each imports
    the caller's ``__main__`` again, and a script without a main guard then starts a cluster of
    its own in the middle of that import, which Python refuses)."""
    import __main__

    script = getattr(__main__, "__file__", None)
    why = f"a local Dask cluster's worker processes did not start ({exc})"
    if script is not None:
        why += (
            f": if {script} opens the executor at its top level, put that code under "
            '`if __name__ == "__main__":` (Dask\'s workers import the script again), or use the '
            "'processes' executor, whose workers are forked"
        )
    return why


__all__ = ["KINDS", "SCHEDULER_ENV", "Backend", "SerialExecutor", "default_workers", "open_executor"]
