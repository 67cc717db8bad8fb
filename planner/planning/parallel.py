"""Independent solves as tasks of an executor: the starts of a screening run in worker processes.

The interface is :class:`concurrent.futures.Executor` (``submit(fn, *args) -> Future``), which a
local process pool serves and so does a Dask cluster (``distributed.Client(...).get_executor()``):
pass one as ``plan(..., executor=...)``. A task carries the problem (a pydantic model, picklable
with its file path), the task's torque bound, the coarse mesh and a start as a plain vector; the
worker rebuilds the robot and the NLP from those (once per worker: they are cached) and returns
plain arrays. No CasADi object travels between processes.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..ocp.nlp import NLPResult
from ..ocp.solve import OCPSolver, Schedule, Step, uniform_fractions
from ..problem import Problem


@dataclass(frozen=True)
class CoarseJob:
    """One start of a screening: everything a worker needs, all picklable."""

    problem: Problem
    """The coarse problem (its transcription is the screening's)."""
    torque_bound: tuple[float, ...] | None
    """|u| <= bound of the task the guesses are solved in (None: the problem's own)."""
    schedule: Schedule
    w0: np.ndarray
    """The start as the NLP's decision vector."""


_SOLVERS: dict[tuple, OCPSolver] = {}


def coarse_solver(problem: Problem, torque_bound: tuple[float, ...] | None) -> OCPSolver:
    """The coarse problem's solver, built once per process (the last two problems are kept: the
    starts' and the hops' of a screening)."""
    from ..tasks import build_ocp, load_robot
    from .steps import ocp_solver

    key = (problem.model_dump_json(), str(problem.path), torque_bound)
    if key not in _SOLVERS:
        task = build_ocp(problem, load_robot(problem))
        if torque_bound is not None:
            task = task.with_torque_bound(np.asarray(torque_bound))
        if problem.transcription.scaling == "robot":  # as in this process: by the present bounds
            task = task.with_robot_scaling()
        while len(_SOLVERS) >= 2:  # a screening's starts and hops; nothing older
            del _SOLVERS[next(iter(_SOLVERS))]
        _SOLVERS[key] = ocp_solver(problem, task, label=f"{problem.name} (screening)", codegen=True)
    return _SOLVERS[key]


def solve_start(job: CoarseJob) -> tuple[NLPResult, list[Step]]:
    """Solve one start (in a worker): the last NLP result of the schedule and its steps."""
    solver = coarse_solver(job.problem, job.torque_bound)
    solution = solver.solve(job.w0, uniform_fractions(job.problem.transcription.intervals), job.schedule)
    return solution.result, solution.steps


def can_fork_workers() -> bool:
    """Whether this process may start worker processes: not in a daemonic process (a Dask worker,
    a pool's worker), which Python forbids to have children."""
    return not multiprocessing.current_process().daemon


WORKERS_ENV = "PLANNER_WORKERS"
"""Worker processes of ``auto`` (a search's local pool, an executor opened without ``workers``):
a whole number >= 1 in place of this process's cores. A machine shared with other jobs caps the
planner with it; the test suite sets 1, as pytest-xdist already runs one test per core. A plan
does not depend on it (``initial_guess.random.batch``)."""


def default_workers() -> int:
    """Worker processes of a local pool: ``$PLANNER_WORKERS`` (:data:`WORKERS_ENV`), else the cores
    this process may use (at most 8); 1 in a process that may not start any
    (:func:`can_fork_workers`)."""
    if not can_fork_workers():
        return 1
    text = os.environ.get(WORKERS_ENV, "").strip()
    if text:
        try:
            given = int(text)
        except ValueError:
            given = 0
        if given < 1:
            raise InputError(
                f"${WORKERS_ENV}: expected a whole number of worker processes >= 1, got {text!r}"
            )
        return given
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, min(8, cores))


@contextmanager
def local_pool(workers: int) -> Iterator[Executor]:
    """A pool of ``workers`` processes: forked where the platform forks (Linux; a caller's script
    is then not re-imported in the workers, as "spawn" does, which fails on scripts without an
    ``if __name__ == "__main__"`` guard), spawned elsewhere. Nothing of the caller's CasADi objects
    is used in a worker: each builds its own NLP from the job (:func:`coarse_solver`)."""
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


__all__ = [
    "WORKERS_ENV",
    "CoarseJob",
    "can_fork_workers",
    "coarse_solver",
    "default_workers",
    "local_pool",
    "solve_start",
]
