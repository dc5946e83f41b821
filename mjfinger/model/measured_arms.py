"""`model.moment_arm_data = measured`: measured moment arms in place of Table 2's where a
measurement exists.

The measurements are the numeric entries of mjfinger/data/moment_arms.toml that are
measurements (not a model's values): Ketchum et al. (1978), one moment arm per flexor and
joint, posture not given (read as the mean over the joint's range). Only FDS and FDP are
measured there, and their excursions follow Landsmeer III (eq. 2),

    E(phi) = phi d + 2 y (1 - u cot u),  u = phi / 2,

whose mean moment arm over [lo, hi] is (E(hi) - E(lo)) / (hi - lo) = d + 2 y (g(hi/2) -
g(lo/2)) / (hi - lo), with g(u) = 1 - u cot u. Keeping Table 2's y (the shape: how the
arm grows with flexion) and solving for d puts the mean on the measured value. Every
other coefficient stays Table 2's. The new d are parameter overrides, so summary.json
records their values and where they came from. Under the MJCF source a run uses the
routes refitted to them (models/index_finger_measured.xml, `mjfinger fit-tendons
--moment-arm-data measured`); the fixed-tendon model has no measured variant.
"""

from __future__ import annotations

import functools
import tomllib
from importlib import resources

import numpy as np

from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet
from mjfinger.model.excursion import landsmeer3

MEASURED_SETS = ("ketchum1978",)  # the numeric sets of moment_arms.toml that are measurements
JOINT_PREFIX = {"mp_flex": "mp", "pip": "pip", "dip": "dip"}


@functools.lru_cache(maxsize=1)
def measured_values() -> dict[tuple[str, str], tuple[float, str]]:
    """(tendon, joint) -> (moment arm [m], source) of every measured value."""
    data = tomllib.loads(resources.files("mjfinger.data").joinpath("moment_arms.toml").read_text())
    out = {}
    for name in MEASURED_SETS:
        entry = data[name]
        assert entry["unit"] == "mm"
        for tendon in ("FDS", "FDP"):
            for joint, value in entry.get(tendon, {}).items():
                out[(tendon, joint)] = (float(value) * 1e-3, entry["source"])
    return out


def measured_d(y: float, W_mean: float, lo: float, hi: float) -> float:
    """The Landsmeer III d [m] whose mean moment arm over [lo, hi] rad is W_mean [m] at
    the given y [m] (module doc)."""
    E_lo, _ = landsmeer3(0.0, y, np.array([lo]))
    E_hi, _ = landsmeer3(0.0, y, np.array([hi]))
    return float(W_mean - (E_hi[0] - E_lo[0]) / (hi - lo))


def d_overrides(params: ParameterSet, explicit: set[str] | frozenset[str] = frozenset(),
                choice: str = "measured") -> dict[str, float]:
    """The measured d [mm, the parameter's unit] by parameter key (module doc). explicit:
    keys the user set (a measured coefficient set by hand as well is ambiguous: a
    UserError naming `choice`, the model.moment_arm_data that sets it)."""
    overrides = {}
    for (tendon, joint), (W, _) in measured_values().items():
        key = f"excursion.{tendon}.{JOINT_PREFIX[joint]}_d"
        if key in explicit:
            raise UserError(f"--set {key}: model.moment_arm_data={choice} sets it from the measured moment arm; "
                            "drop one of the two")
        lo, hi = params.si(f"range_deg.{joint}")
        d = measured_d(params.si(f"excursion.{tendon}.{JOINT_PREFIX[joint]}_y"), W, lo, hi)
        overrides[key] = d * 1e3  # the parameter's unit, mm
    return overrides


def source_names() -> str:
    """The sources of the measured values, for a provenance line."""
    return "; ".join(sorted({s for _, s in measured_values().values()}))


def apply(params: ParameterSet, explicit: set[str] | frozenset[str] = frozenset()) -> ParameterSet:
    """params with model.moment_arm_data = measured applied: the measured d as overrides
    (mjfinger.model.moment_arm_data.apply dispatches every choice and refuses the fixed source)."""
    return params.with_overrides(d_overrides(params, explicit),
                                 origin=f"model.moment_arm_data=measured: d for the measured mean arm ({source_names()})",
                                 status="derived")


def crossings() -> list[str]:
    """The routing crossings whose target the measured values change (refitted for
    models/index_finger_measured.xml)."""
    return sorted(f"{t}.{j}" for t, j in measured_values())
