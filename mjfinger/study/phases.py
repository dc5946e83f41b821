"""What a finding reads of a run's frames: the phases of the motion (computed once per
frames dict and shared), a tendon's force column, and the study's force thresholds."""

from __future__ import annotations

import numpy as np

from mjfinger.io.frames import column_block

SILENT_N = 0.05  # a tendon "silent" below this force [N] (~1% of the extensor forces at 1 N)
ACTIVE_N = 0.1  # a tendon "active" above this force [N]

_PHASES = "__phase_masks__"  # where phase_masks keeps its result in the frames dict


def phase_masks(fr: dict) -> dict[str, np.ndarray]:
    """free (moving, no load), decel (second half of free motion, after peak speed),
    loaded_motion, static (loaded, not moving), all (every frame). Computed once per
    frames dict and shared by every finding (kept in fr, tied to its time column)."""
    cached = fr.get(_PHASES)
    if cached is not None and cached[0] is fr["t_s"]:
        return cached[1]
    masks = _phase_masks(fr)
    for mask in masks.values():
        mask.setflags(write=False)  # shared: no finding may change another's phases
    fr[_PHASES] = (fr["t_s"], masks)
    return masks


def _phase_masks(fr: dict) -> dict[str, np.ndarray]:
    t = fr["t_s"]
    q = column_block(fr, "q_deg")
    speed = np.max(np.abs(np.gradient(q, t, axis=0)), axis=1)
    F = np.sqrt(fr["tip_fx_N"] ** 2 + fr["tip_fy_N"] ** 2 + fr["tip_fz_N"] ** 2)
    moving, loaded = speed > 1.0, F > 1e-3
    free = moving & ~loaded
    decel = np.zeros_like(free)
    if free.any():
        peak = int(np.argmax(np.where(free, speed, -1)))
        decel = free & (np.arange(len(t)) >= peak)
    onset = free & (np.arange(len(t)) <= (np.argmax(free) + 5))
    return {"free": free, "decel": decel, "onset": onset, "loaded_motion": moving & loaded,
            "static": loaded & ~moving, "all": np.ones(len(t), bool)}


def force(fr: dict, tendon: str) -> np.ndarray:
    """The tendon's force column [N] (frames,)."""
    return fr[f"F_{tendon}_N"]


def mean_over(x: np.ndarray, mask: np.ndarray) -> float:
    """The mean of x over the frames of mask, NaN over no frame (a finding then is untestable)."""
    return float(np.mean(x[mask])) if mask.any() else float("nan")
