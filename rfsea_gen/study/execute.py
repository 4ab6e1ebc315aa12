"""Running a study's tasks: in this process, on local processes, or on a Dask cluster.

The draws are cut into tasks (:class:`~rfsea_gen.study.evaluate.Task`) of
``chunk`` draws of one observers' model and one combination of choices;
every task runs with one BLAS thread (its matrices are small, and threads
only contend). The rows come back in a fixed order (model, combination,
draw). Each draw's random numbers depend only on the study file and the
draw number, and the tasks only on the study and ``chunk`` (never on the
number of workers), so the table is the same, to the bit on one kind of
machine, whatever the number of workers. (Another ``chunk`` batches the
draws otherwise, which changes the table by rounding only.)

A task that raises (a worker lost, a bug) does not lose its draws: each of
them gets a row with status ``failed`` and the reason.
"""

from __future__ import annotations

import concurrent.futures as futures
import os
from dataclasses import dataclass

from ..errors import UsageError
from .evaluate import Task, evaluate, prepared
from .spec import Study

__all__ = ["CHUNK", "tasks", "run_study", "StudyRun"]

#: Draws per task: enough to batch the simulations, few enough to balance workers.
CHUNK = 32


@dataclass(frozen=True, eq=False)
class StudyRun:
    """A study's rows, in order, and how they were computed."""

    study: Study
    rows: list
    workers: int
    scheduler: str | None


def tasks(study: Study, chunk: int = CHUNK) -> list[Task]:
    """The study's tasks, in table order."""
    return [Task(study, d, c, start, min(start + chunk, study.draws))
            for d in range(len(study.designs))
            for c in range(len(study.combinations))
            for start in range(0, study.draws, chunk)]


def run_study(study: Study, workers: int = 1, scheduler: str | None = None, progress=None,
              chunk: int = CHUNK) -> StudyRun:
    """Every draw of ``study``: one row each (see :mod:`rfsea_gen.study.evaluate`).

    Parameters
    ----------
    workers : int
        Local processes (1: this process). Ignored with ``scheduler``.
    scheduler : str, optional
        The address of a ``dask.distributed`` scheduler (``tcp://host:8786``):
        the tasks run on its workers (``pip install 'rfsea-gen[dask]'``).
    progress : callable, optional
        ``progress(done, total, text)`` after each task, counting draws.

    Raises
    ------
    UsageError
        At ``--workers`` or ``--scheduler``: a bad count, no dask installed,
        or no scheduler at the address.
    """
    if workers < 1:
        raise UsageError("--workers", str(workers), "must be at least 1")
    todo = tasks(study, chunk)
    if scheduler:
        runner, workers = _on_dask(scheduler), 0
    elif workers == 1 or len(todo) == 1:
        runner, workers = _here, 1
    else:
        runner = _on_processes(workers)
    results = {}
    done = 0
    for index, rows in runner(study, todo):
        results[index] = rows
        done += todo[index].stop - todo[index].start
        if progress is not None:
            progress(done, study.runs, "draws")
    rows = [row for index in range(len(todo)) for row in results[index]]
    return StudyRun(study, rows, workers, scheduler)


def guarded(task: Task) -> list[dict]:
    """:func:`evaluate` with one BLAS thread, and its draws kept if it raises."""
    from threadpoolctl import threadpool_limits

    try:
        with threadpool_limits(limits=1):
            return evaluate(task)
    except Exception as err:   # noqa: BLE001 - a task's draws are never lost
        return lost(task, f"{type(err).__name__}: {err}")


def lost(task: Task, reason: str) -> list[dict]:
    """A ``failed`` row for each draw of a task that did not come back."""
    name = task.study.designs[task.design].name
    choice = task.study.combinations[task.combination]
    return [{"design": name, **choice, "draw": k, "status": "failed", "reason": reason}
            for k in range(task.start, task.stop)]


def _here(study, todo):
    prepared(study)
    for index, task in enumerate(todo):
        yield index, guarded(task)


def _on_processes(workers: int):
    def run(study, todo):
        import multiprocessing

        prepared(study)   # derived once here: forked workers inherit it
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else None)
        with futures.ProcessPoolExecutor(max_workers=min(workers, os.cpu_count() or workers),
                                         mp_context=context) as pool:
            pending = {pool.submit(guarded, task): index for index, task in enumerate(todo)}
            for future in futures.as_completed(pending):
                index = pending[future]
                yield index, _outcome(future, todo[index])
    return run


def _outcome(future, task: Task) -> list[dict]:
    try:
        return future.result()
    except Exception as err:   # noqa: BLE001 - a lost worker loses no draw
        return lost(task, f"{type(err).__name__}: {err}")


def _on_dask(address: str):
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise UsageError("--scheduler", address, "needs dask: pip install "
                         "'rfsea-gen[dask]'") from None

    def run(study, todo):
        try:
            client = Client(address, timeout="10s")
        except (OSError, TimeoutError) as err:
            raise UsageError("--scheduler", address, f"no Dask scheduler there "
                             f"({type(err).__name__})") from None
        with client:
            shared = client.scatter(study, broadcast=True)
            pending = {}
            for index, task in enumerate(todo):
                # the study travels once (scattered); a task names it by its future
                future = client.submit(_remote, shared, task.design, task.combination,
                                       task.start, task.stop, pure=False)
                pending[future] = index
            for future in as_completed(pending):
                index = pending[future]
                yield index, _outcome(future, todo[index])
    return run


def _remote(study: Study, design: int, combination: int, start: int, stop: int) -> list[dict]:
    return guarded(Task(study, design, combination, start, stop))
