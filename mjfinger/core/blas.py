"""BLAS held to one thread for a command's process, set before numpy loads.

A command's linear algebra is small (4 x 4 solves, 25 x 25 inverses): BLAS threads only
add overhead, and beside --jobs / --threads workers they oversubscribe the cores
(benchmarks/blas-2026-12-18.json: a 100,001-frame pipeline on one worker 10.0 s with
them, 7.8 s without; on two workers 1.45x and 1.78x faster than on one).
The `mjfinger` command (mjfinger/__main__.py) and the benchmarks that time in-process
call this first; a user's own setting of these variables wins. This module imports
nothing that loads numpy.
"""

import os

BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def hold_blas_to_one_thread() -> None:
    """Default every BLAS thread-count variable to 1 (effective only before numpy loads)."""
    for var in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(var, "1")


def blas_threads_setting() -> str:
    """What this process asked BLAS for, e.g. 'OPENBLAS_NUM_THREADS=1' (for benchmark JSON)."""
    return ", ".join(f"{v}={os.environ[v]}" for v in BLAS_THREAD_VARIABLES if v in os.environ) or "BLAS default"
