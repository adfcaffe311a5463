"""Independent pieces of work run side by side in worker processes forked with their data: the
initializer's arguments are inherited through fork, not copied through a pipe, and only each
task's (small) result comes back. On Linux only (fork is not safe elsewhere); one BLAS thread per
worker, as the fits run here."""

from __future__ import annotations

import multiprocessing as mp
import sys
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any

from threadpoolctl import threadpool_limits

WORKERS = 2
"""Worker processes by default (this 2-core machine); each task is single-threaded Python."""
_DATA: tuple[Any, ...] | None = None


def _start(data: tuple[Any, ...]) -> None:
    global _DATA
    _DATA = data
    threadpool_limits(1, "blas")


def data() -> tuple[Any, ...]:
    """The data this worker process was started with."""
    if _DATA is None:
        raise RuntimeError("forked: the worker process was not started with its data")
    return _DATA


def pool(workers: int, tasks: int, *shared: Any) -> ProcessPoolExecutor | None:
    """A pool of up to ``workers`` processes forked with ``shared`` (read in a task with
    :func:`data`), or None when the ``tasks`` should run here: one worker, fewer than two tasks, or
    not on Linux."""
    if workers <= 1 or tasks < 2 or not sys.platform.startswith("linux"):
        return None
    return ProcessPoolExecutor(min(workers, tasks), mp_context=mp.get_context("fork"),
                               initializer=_start, initargs=(shared,))


@contextmanager
def running(pool: ProcessPoolExecutor) -> Iterator[ProcessPoolExecutor]:
    """``pool`` for the block, shut down after it; a task that fails (or an interruption) cancels
    the tasks not started yet instead of waiting for them."""
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
