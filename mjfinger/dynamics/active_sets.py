"""The factorised active sets of mjfinger.dynamics.tendon_qp.TrajectoryQP, shared by
every solver with the same constant matrices in a process.

A solver factorises the KKT block of each distinct active set once (a 25 x 25 inverse):
about a third of a first solve of the pinch (benchmarks/peers-2026-12-18.json: tendon
forces at 32,679 frames/s on a first solve, 50,706 with the sets shared). The block depends only on the
solver's constant matrices (the mechanism's parameters), not on the frames, so a sweep's
cases that change the load or the motion, and a run's chunks, use one table.
"""

from __future__ import annotations

import collections
import threading

import numpy as np


class ActiveSetTable:
    """The factorised active sets of one set of constant QP matrices (TrajectoryQP):
    index {active-set bits: row}, and per row [P | Q] (nw, nw + m) and U0 (nw + m, 3).
    Shared by every solver with the same matrices in this process (TABLES most recent);
    rows are only ever appended, under the lock, so an index stays valid in a table."""

    TABLES = 8
    _shared: collections.OrderedDict[str, ActiveSetTable] = collections.OrderedDict()
    _shared_lock = threading.Lock()

    def __init__(self, nw: int, m: int):
        self.index: dict[int, int] = {}
        self.PQ = np.zeros((64, nw, nw + m))
        self.U0 = np.zeros((64, nw + m, 3))
        self.lock = threading.Lock()

    @classmethod
    def shared(cls, key: str, nw: int, m: int, *, fresh: bool = False) -> ActiveSetTable:
        """The process's table for the constant matrices `key`, made empty (sizes nw, m) if there is none or `fresh` is given;
        the TABLES most recently used are kept."""
        with cls._shared_lock:
            table = None if fresh else cls._shared.get(key)
            if table is None:
                table = cls._shared[key] = cls(nw, m)
            cls._shared.move_to_end(key)
            while len(cls._shared) > cls.TABLES:
                cls._shared.popitem(last=False)
            return table

    @classmethod
    def clear_shared(cls) -> None:
        """Forget every shared table (the next solver starts cold, as a run's first does)."""
        with cls._shared_lock:
            cls._shared.clear()

    def add(self, keys: list[int], PQ: np.ndarray, U0: np.ndarray) -> None:
        """Append factorised sets (under self.lock)."""
        start = len(self.index)
        while start + len(keys) > len(self.PQ):  # grow: a new array, so a gather in flight keeps its rows
            self.PQ = np.concatenate([self.PQ, np.zeros_like(self.PQ)])
            self.U0 = np.concatenate([self.U0, np.zeros_like(self.U0)])
        self.PQ[start : start + len(keys)] = PQ
        self.U0[start : start + len(keys)] = U0
        for j, k in enumerate(keys):
            self.index[k] = start + j
