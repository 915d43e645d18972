"""Process parallelism for the stages: one thread per process (these convolutions are tiny)."""

from __future__ import annotations

import ctypes
import logging
import signal
import sys
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from multiprocessing import get_context
from typing import Any, TypeVar

from kinodyn.pipeline.stage import setup_logging

T = TypeVar("T")
U = TypeVar("U")
PR_SET_PDEATHSIG = 1


def _init_worker() -> None:
    """Log like the parent, and die with it: a killed stage leaves no worker writing on."""
    setup_logging()
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        except OSError:  # no glibc: workers then outlive a killed parent
            logging.getLogger(__name__).warning("could not tie workers to the parent process")


def _spawned_pool(workers: int) -> ProcessPoolExecutor:
    """``workers`` spawned (not forked) processes that log like the parent and die with it."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                               initializer=_init_worker)


def parallel_map(function: Callable[..., T], jobs: list[tuple[Any, ...]], workers: int) -> list[T]:
    """``[function(*job) for job in jobs]`` in ``workers`` spawned processes, results in order.

    ``workers <= 1`` runs in this process. Spawned (not forked) workers start clean of the
    parent's torch thread pools.
    """
    if workers <= 1:
        return [function(*job) for job in jobs]
    with _spawned_pool(workers) as pool:
        futures = [pool.submit(function, *job) for job in jobs]
        return [future.result() for future in futures]


def parallel_then(first: Callable[..., T], then: Callable[..., U], jobs: list[tuple[Any, ...]],
                  workers: int) -> list[U]:
    """``[then(*job, first(*job)) for job in jobs]`` in ``workers`` spawned processes, results
    in order: each job's ``then`` is a task of its own, submitted when its ``first`` returns, so
    it queues behind the ``first`` halves not yet started and may run on another worker.

    A job of two long halves (a run that trains twice) thus need not hold one worker for
    both. ``workers <= 1`` runs in this process.
    """
    if workers <= 1:
        return [then(*job, first(*job)) for job in jobs]
    results: dict[int, U] = {}
    with _spawned_pool(workers) as pool:
        firsts: dict[Future[Any], int] = {pool.submit(first, *job): i
                                          for i, job in enumerate(jobs)}
        thens: dict[Future[Any], int] = {}
        while firsts or thens:
            done, _ = wait([*firsts, *thens], return_when=FIRST_COMPLETED)
            for future in done:
                if future in firsts:
                    index = firsts.pop(future)
                    thens[pool.submit(then, *jobs[index], future.result())] = index
                else:
                    results[thens.pop(future)] = future.result()
    return [results[i] for i in range(len(jobs))]
