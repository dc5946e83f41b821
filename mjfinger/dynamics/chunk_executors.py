"""Where a run's chunks of frames are computed when it has more than one worker: on
processes forked from the run once it is set up (Linux: each inherits the model, its
data and the solvers; the pipeline's per-frame Python holds the GIL, so threads would
run it no faster than one, benchmarks/bench_threads.py), or elsewhere on a thread pool
of set-ups. Either way the chunks come back in order, a chunk ahead of the workers.

The work is a function of the chunk's bounds (a, b) that the pipeline hands in: this
module knows nothing of what a chunk computes, and never calls back into the pipeline.
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import itertools
import multiprocessing
import queue
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from mjfinger.core.children import raise_if_interrupted, submit_held, worker_start

Bounds = Sequence[tuple[int, int]]  # the chunks' frames a..b-1, in order


def can_fork() -> bool:
    """Whether the chunks go to forked processes (Linux with the fork start method)."""
    return "fork" in multiprocessing.get_all_start_methods() and sys.platform.startswith("linux")


def in_order(pool, fn: Callable, bounds: Bounds, workers: int, report: Callable[[int], None],
             finish: Callable[[Any], Any]) -> Iterator:
    """fn(a, b) of every chunk on the pool, a chunk ahead of the workers (none waits),
    yielded in order as finish(result) after report(b); pending chunks cancelled if the
    caller stops."""
    pending: collections.deque = collections.deque()
    todo = iter(bounds)
    try:
        for a, b in itertools.islice(todo, workers + 1):
            pending.append((b, submit_held(pool, fn, a, b)))
        while pending:
            b, fut = pending.popleft()
            res = fut.result()
            nxt = next(todo, None)
            if nxt is not None:
                pending.append((nxt[1], submit_held(pool, fn, *nxt)))
            report(b)
            yield finish(res)
    finally:
        for _, fut in pending:
            fut.cancel()


_FORKED: dict[str, Callable] = {}  # the work a forked worker inherits (on_forked_processes)


def _forked(a: int, b: int):
    """The inherited work on chunk a..b-1, in a forked worker."""
    return _FORKED["work"](a, b)


def on_forked_processes(work: Callable[[int, int], Any], bounds: Bounds, workers: int, report: Callable[[int], None],
                        finish: Callable[[Any], Any]) -> Iterator:
    """work(a, b) of every chunk on `workers` processes forked from this one (they inherit
    `work` and all it holds), yielded in order as finish(result)."""
    _FORKED["work"] = work
    ctx = multiprocessing.get_context("fork")
    try:
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=worker_start) as pool:
            for res in in_order(pool, _forked, bounds, workers, report, finish):
                raise_if_interrupted()  # an interrupt that landed in the fork's hooks was dropped there
                yield res
    finally:
        _FORKED.clear()


def on_threads(setups: list, work: Callable[[Any, int, int], Any], bounds: Bounds, report: Callable[[int], None]) -> Iterator:
    """work(setup, a, b) of every chunk on a thread pool, each chunk on a set-up no other
    chunk is using at the time (one per thread), yielded in order."""
    free: queue.SimpleQueue = queue.SimpleQueue()
    for s in setups:
        free.put(s)

    def on_a_free_setup(a: int, b: int):
        s = free.get()
        try:
            return work(s, a, b)
        finally:
            free.put(s)

    with cf.ThreadPoolExecutor(max_workers=len(setups), thread_name_prefix="mjfinger-chunk") as pool:
        yield from in_order(pool, on_a_free_setup, bounds, len(setups), report, lambda res: res)
