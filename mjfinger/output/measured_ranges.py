"""A run's forces beside the measured ranges the project holds (mjfinger/data/
measurements.toml), phase by phase, so that a force no hand has been measured to carry
is flagged where it is written (summary.json `measured_ranges`, the run's printed line).

Each range belongs to a kind of task, and a run is set beside it only in frames of that
kind (the phases of mjfinger.output.plots: moving or not, loaded or not):
- free motion (moving, no fingertip load): the peak FDP and FDS against the in-vivo ranges
  of active unresisted flexion (Kursa et al. 2006) and the largest flexor force against
  the measured maximum of active unresisted motion (Schuind et al. 1992);
- force without motion (still, a fingertip load of at least MIN_LOAD_N): the largest
  flexor force per newton of tip force against the held tip pinch's measured maximum
  (Schuind et al. 1992).
A range the run has no frames for is reported as not applicable. A flag says the run is
outside what was measured in a comparable task, not that it is wrong.
"""

from __future__ import annotations

import functools
import tomllib
from importlib import resources

import numpy as np

from mjfinger import TENDON_INDEX as T

MIN_LOAD_N = 0.5  # below this a ratio per newton of tip force is not compared (it divides by a small number)
SPEED_TOL_DEG_S, FORCE_TOL_N = 1.0, 1e-3  # the phases of mjfinger.output.plots.phases


@functools.cache  # read once per process (every case of a sweep reports the same ranges); callers only read it
def _measurements() -> dict:
    return tomllib.loads(resources.files("mjfinger.data").joinpath("measurements.toml").read_text())


class MeasuredRanges:
    """Gathered chunk by chunk (RunTotals): the free-motion peaks of FDP and FDS [N] and the
    held loaded frames' largest flexor force per newton of tip force [N/N], with when."""

    def __init__(self):
        self.free_frames, self.loaded_frames = 0, 0
        self.free_peak = {"FDP": 0.0, "FDS": 0.0}
        self.ratio_max, self.ratio_t = 0.0, None

    def add(self, t: np.ndarray, v: np.ndarray, F: np.ndarray, tip: np.ndarray, solved: np.ndarray) -> None:
        """t [s] (T,), joint speeds v [rad/s] (T, 4), tendon forces F [N] (T, 11), the force on
        the fingertip [N] (T, 3), which frames were solved (T,) bool."""
        moving = np.max(np.abs(np.degrees(v)), axis=1) > SPEED_TOL_DEG_S
        load = np.linalg.norm(tip, axis=1)
        free = solved & moving & (load <= FORCE_TOL_N)
        if free.any():
            self.free_frames += int(free.sum())
            for m in self.free_peak:
                self.free_peak[m] = max(self.free_peak[m], float(np.max(F[free, T[m]])))
        loaded = solved & ~moving & (load >= MIN_LOAD_N)  # a held pinch, as measured
        if loaded.any():
            self.loaded_frames += int(loaded.sum())
            ratio = np.maximum(F[loaded, T["FDP"]], F[loaded, T["FDS"]]) / load[loaded]
            k = int(np.argmax(ratio))
            if ratio[k] > self.ratio_max:
                self.ratio_max, self.ratio_t = float(ratio[k]), float(t[loaded][k])

    def report(self) -> list[dict]:
        """summary.json `measured_ranges`: per range {measurement, quantity, phase, model, range,
        unit, inside (true, false, or null when the run has no such frames), source}."""
        m = _measurements()
        kursa, active, pinch = m["kursa_active_motion"], m["schuind1992_active_motion"], m["schuind1992_tip_pinch"]
        free = self.free_frames > 0
        rows = [{"measurement": "kursa_active_motion", "quantity": f"peak {mu} in free motion", "phase": "free motion",
                 "model": self.free_peak[mu] if free else None, "range": list(kursa[mu]), "unit": "N",
                 "inside": (kursa[mu][0] <= self.free_peak[mu] <= kursa[mu][1]) if free else None,
                 "source": kursa["source"]} for mu in ("FDP", "FDS")]
        peak = max(self.free_peak.values())
        rows.append({"measurement": "schuind1992_active_motion", "quantity": "largest flexor force in free motion",
                     "phase": "free motion", "model": peak if free else None, "range": [0.0, active["value"]], "unit": "N",
                     "inside": (peak <= active["value"]) if free else None, "source": active["source"]})
        loaded = self.loaded_frames > 0
        rows.append({"measurement": "schuind1992_tip_pinch", "quantity": "largest flexor force per N of tip force",
                     "phase": f"force without motion (>= {MIN_LOAD_N:g} N)", "model": self.ratio_max if loaded else None,
                     "range": [0.0, pinch["value"]], "unit": "N/N", "t_s": self.ratio_t,
                     "inside": (self.ratio_max <= pinch["value"]) if loaded else None, "source": pinch["source"]})
        return rows


def report_line(rows: list[dict]) -> str:
    """One line for the run's report: how many applicable ranges the run lies inside, and each one it leaves."""
    tested = [r for r in rows if r["inside"] is not None]
    out = [r for r in tested if not r["inside"]]
    text = f"measured ranges: {len(tested) - len(out)} of {len(tested)} inside"
    if out:
        text += "; outside: " + "; ".join(
            f"{r['quantity']} {r['model']:.2f} {r['unit']} (measured {r['range'][0]:g}-{r['range'][1]:g}, "
            f"{r['source'].split(' (')[0].split(',')[0]})" for r in out)
    return text
