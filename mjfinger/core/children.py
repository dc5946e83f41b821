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
    """First thing in a worker process: die with the parent, and leave Ctrl-C to it."""
    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
