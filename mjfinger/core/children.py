"""Worker processes that never outlive their run.

A run's chunk workers, a batch's case workers and the figure workers are forked from the
command. Killed with SIGKILL (the OOM killer, a scheduler), a parent cannot stop them, and
they would sleep on, reparented, holding their memory. `worker_start`, called first in
every worker, asks Linux to SIGKILL the worker when its parent dies (prctl
PR_SET_PDEATHSIG) and leaves Ctrl-C to the parent, which stops its pool at once.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading

PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent() -> None:
    """SIGKILL this process when its parent dies (Linux; elsewhere nothing). A parent that
    died before the request was made has left this process to init: it exits now."""
    if not sys.platform.startswith("linux"):
        return
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # no prctl to call: the workers then rely on their parent's shutdown
        return
    if os.getppid() == 1:
        os._exit(1)


def worker_start() -> None:
    """First thing in a worker process: die with the parent, and leave Ctrl-C to it (a
    worker forked by submit_held inherits the signals held: SIGTERM is let through again)."""
    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, HELD_SIGNALS)


HELD_SIGNALS = {signal.SIGINT, signal.SIGTERM}


def submit_held(pool, fn, *args):
    """pool.submit(fn, *args) with SIGINT and SIGTERM held while it runs: a submit may fork
    the pool's workers, and an interrupt landing in the fork's hooks is dropped by Python
    with a printed traceback ("Exception ignored in: _releaseLock"). Held, the signal
    arrives once the submit has returned, in plain code, and ends the command as usual."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, HELD_SIGNALS)
    try:
        return pool.submit(fn, *args)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


_INTERRUPTED = threading.Event()  # a command's SIGINT or SIGTERM, remembered (interrupt_handler)


def interrupt_handler(signum, frame) -> None:
    """A command's SIGINT and SIGTERM: remembered, then KeyboardInterrupt. Python drops an
    exception raised inside an at-fork hook ("Exception ignored in: _releaseLock", where a
    signal can land while a pool forks its workers), so the loops that consume the workers'
    results call raise_if_interrupted, and the interrupt still ends the command."""
    _INTERRUPTED.set()
    raise KeyboardInterrupt


def raise_if_interrupted() -> None:
    """KeyboardInterrupt if the command was interrupted and the exception was dropped."""
    if _INTERRUPTED.is_set():
        raise KeyboardInterrupt


def clear_interrupt() -> None:
    """Forget an earlier interrupt (a command starting in the same process)."""
    _INTERRUPTED.clear()
