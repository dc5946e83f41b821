"""Frames that repeat the frame before them, bit for bit: a rest or a hold repeats one
state (and one frame problem) for hundreds of frames. Each run of repeats is computed
once and copied, so the reuse is exact by construction: two frames share a row only if
every input bit is the same (-0.0 and 0.0 differ; a NaN is never merged with anything
but the same NaN bits)."""

from __future__ import annotations

import numpy as np


def repeat_runs(*arrays: np.ndarray | None) -> tuple[np.ndarray, np.ndarray] | None:
    """(the first frame of each run (U,), the run of every frame (T,)) over arrays each
    (T, ...) (None left out) where some frame repeats every input of the frame before it,
    else None (every frame its own)."""
    rows = np.hstack([np.ascontiguousarray(a, dtype=np.float64).reshape(len(a), -1) for a in arrays if a is not None])
    bits = rows.view(np.uint64)
    new = np.ones(len(rows), dtype=bool)
    new[1:] = np.any(bits[1:] != bits[:-1], axis=1)
    if new.all():
        return None
    return np.flatnonzero(new), np.cumsum(new) - 1
