"""The local process pool of the batch engine, with a quiet Ctrl-C: workers leave the
signal to the parent, which cancels what is pending and stops them at once. Used by
`mjfinger batch` (mjfinger.study.batch) and the reproduction study's samples."""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import signal
import sys

from mjfinger.core.children import raise_if_interrupted, submit_held, worker_start
from mjfinger.core.errors import UserError


def usable_cores() -> int:
    """The cores this process may run on (its affinity on Linux)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def max_local_jobs() -> int:
    """The most processes `--jobs` may start on this machine: 4 per usable core. More
    only queue for the same cores, and each holds a model and its data (~60 MB)."""
    return 4 * usable_cores()


def check_jobs(jobs: int) -> None:
    """`--jobs` for local processes: positive and at most max_local_jobs() (UserError):
    thousands of forked workers exhaust the memory before the first case is done."""
    if jobs < 1:
        raise UserError(f"--jobs {jobs}: expected a positive number of processes")
    if jobs > max_local_jobs():
        raise UserError(f"--jobs {jobs}: this machine runs {usable_cores()} processes at once; expected at most "
                        f"{max_local_jobs()} local processes (a cluster: --engine dask --scheduler ADDRESS)")


def map_processes(fn, items: list[tuple], jobs: int, on_result) -> None:
    """fn(*item) for every item on a local process pool of `jobs` (forked on Linux: the
    workers start with the parent's imports); on_result(index into items, result) as each
    finishes. Interrupted: pending items cancelled, the workers stopped at once. The batch
    engine's pool, also used by the reproduction study for its samples."""
    ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    # no more workers than items: each idle one would still be forked and hold memory
    pool = cf.ProcessPoolExecutor(max_workers=max(1, min(jobs, len(items))), mp_context=ctx, initializer=worker_init)
    try:
        futures = {submit_held(pool, fn, *item): k for k, item in enumerate(items)}
        for fut in cf.as_completed(futures):
            raise_if_interrupted()  # an interrupt that landed in the fork's hooks was dropped there
            on_result(futures[fut], fut.result())
    except BaseException:
        ignore_interrupts()  # first: a second Ctrl-C must not cut the clean-up short
        terminate(pool)
        raise
    pool.shutdown(wait=True)


def worker_init() -> None:
    """Workers die with the parent and leave Ctrl-C to it, which stops them (else each
    prints a traceback); SIGTERM ends them (mjfinger.core.children)."""
    worker_start()
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def sigterm_as_interrupt():
    """SIGTERM stops the batch the way Ctrl-C does; a second signal while stopping is ignored."""
    def handler(signum, frame):
        raise KeyboardInterrupt

    old_term = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old_term)


def ignore_interrupts() -> None:
    """From the first interrupt on, further Ctrl-C and SIGTERM are ignored until
    run_batch returns (it restores the handlers): a second one must not cut the clean-up
    - workers, the lock, cases.csv - short."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def terminate(pool: cf.ProcessPoolExecutor) -> None:
    """Cancel pending cases and kill the workers without waiting for them."""
    ignore_interrupts()
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(timeout=5)
            if p.is_alive():
                p.kill()
