"""Where candidates are scored: in this process, or on Dask workers.

A search hands an evaluator one generation at a time (a list of candidate
vectors) and gets their scores back in the same order, so the result does
not depend on how many workers there are or which one scored what.
:class:`DaskEvaluator` sends the scoring task (the design and its objective)
to every worker once (``Client.scatter(..., broadcast=True)``) and then only
the vectors, in one chunk per worker and generation: a local cluster of
worker processes (``distributed.LocalCluster``) by default, or the scheduler
at an address (``tcp://host:port``) with its own workers.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from topo.errors import UsageError

__all__ = ["Evaluator", "LocalEvaluator", "DaskEvaluator", "score_chunk", "evaluator_for"]

Scores = list[tuple[float, float | None]]


class Evaluator(Protocol):
    """Scores one generation, in order; a context manager that releases its workers."""

    workers: int

    def __call__(self, vectors: Sequence[np.ndarray]) -> Scores: ...

    def __enter__(self) -> Evaluator: ...

    def __exit__(self, *exc: object) -> None: ...


def score_chunk(vectors: Sequence[np.ndarray], task: Any) -> list[tuple[float, float | None]]:
    """Score each vector with ``task`` (a :class:`topo.optimize.search.Task`); runs on the workers."""
    return [task.score(np.asarray(x, dtype=float)) for x in vectors]


class LocalEvaluator:
    """Score candidates one after the other in this process."""

    workers = 0
    address = None

    def __init__(self, task: Any):
        self.task = task

    def __call__(self, vectors: Sequence[np.ndarray]) -> list[tuple[float, float | None]]:
        return score_chunk(vectors, self.task)

    def close(self) -> None:
        """Nothing to release."""

    def __enter__(self) -> LocalEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class DaskEvaluator:
    """Score candidates on Dask workers.

    Parameters
    ----------
    task : Task
        Sent to every worker once.
    workers : int
        Worker processes of the local cluster (ignored with ``scheduler``).
    scheduler : str, optional
        Address of a running Dask scheduler; it must have workers that can
        import topo.
    timeout : float
        Seconds to wait for the scheduler and its first worker.
    """

    def __init__(self, task: Any, *, workers: int = 1, scheduler: str | None = None, timeout: float = 30.0):
        import distributed

        dask: Any = distributed  # untyped: its calls are not checked
        self._cluster: Any = None
        self.client: Any = None
        try:
            if scheduler:
                self.client = dask.Client(scheduler, timeout=timeout, set_as_default=False)
            else:
                # the scheduler's HTTP server starts even without a dashboard, on 8787 unless given a
                # port: a free one, so that a second search on the machine neither warns nor collides
                self._cluster = dask.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                  host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                                  silence_logs=logging.ERROR)
                self.client = dask.Client(self._cluster, set_as_default=False)
            self.client.wait_for_workers(1, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            self.close()
            where = f"the Dask scheduler at {scheduler}" if scheduler else "a local Dask cluster"
            raise UsageError(f"cannot use {where}: {exc}") from None
        self.address: str = scheduler or self._cluster.scheduler_address
        self.workers: int = len(self.client.scheduler_info()["workers"])
        self._task = self.client.scatter(task, broadcast=True, hash=False)

    def __call__(self, vectors: Sequence[np.ndarray]) -> list[tuple[float, float | None]]:
        chunks = [list(c) for c in np.array_split(np.asarray(vectors), min(len(vectors), self.workers)) if len(c)]
        futures = self.client.map(score_chunk, chunks, task=self._task, pure=False)
        try:
            results = self.client.gather(futures)
        except BaseException:
            self.client.cancel(futures)
            raise
        return [score for chunk in results for score in chunk]

    def close(self) -> None:
        """Close the client and the local cluster (an external scheduler keeps running)."""
        client = getattr(self, "client", None)
        for closer in (client, self._cluster):
            if closer is not None:
                closer.close()

    def __enter__(self) -> DaskEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def evaluator_for(task: Any, *, workers: int, scheduler: str | None) -> Evaluator:
    """A :class:`DaskEvaluator` when ``workers`` or ``scheduler`` is given, else a :class:`LocalEvaluator`."""
    if scheduler or workers > 0:
        return DaskEvaluator(task, workers=max(workers, 1), scheduler=scheduler)
    return LocalEvaluator(task)
