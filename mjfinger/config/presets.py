"""Model presets (`model.preset`): named bundles of settings a user can take whole.

- `paper` (the default): the paper's model as printed; sets nothing.
- `physiological`: the passive structures a relaxed finger is held by, and the choices
  the measurements favour. Its first four settings are physical, not fitted: the passive
  joint curves (model.joint.passive = exponential), the MP collateral ligaments
  (model.joint.collateral = ligaments), a band element that pulls but does
  not push (model.band_elasticity = one_sided), and bands unstretched where the finger
  rests (model.epsilon_reading = relaxed: eps from the relaxed posture, where the passive
  curves are zero too). The rest (moment-arm data, force
  transmission, criterion) were chosen among CANDIDATE_CHOICES by the validation's
  calibration (mjfinger.study.calibration), which also reports how each measurement
  fares when it is predicted by the preset chosen without it (leave one out).

A preset is applied before the experiment's own checks, and a key it sets may not be set
beside it: `--set model.preset=physiological --set solver.cost=minmax` is an error, since
the preset decides that key (set model.preset=paper and the keys one by one instead).
"""

from __future__ import annotations

import itertools

from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet

PRESET_KEY = "model.preset"
PHYSICAL = {"model.joint.passive": "exponential", "model.joint.collateral": "ligaments",
            "model.band_elasticity": "one_sided", "model.epsilon_reading": "relaxed"}
# the choices the calibration searches (every combination, on top of PHYSICAL)
CANDIDATE_CHOICES: dict[str, tuple[str, ...]] = {
    "model.moment_arm_data": ("table2", "evidence"),
    "model.force_transmission": ("paper", "network"),
    "solver.cost": ("paper", "activation3", "minmax"),
}
# the calibration's in-sample choice (docs/validation.md; the study refuses to write the doc
# when its choice is not this one)
CHOSEN = {"model.moment_arm_data": "evidence", "model.force_transmission": "paper", "solver.cost": "minmax"}
PRESETS: dict[str, dict[str, str]] = {"paper": {}, "physiological": {**PHYSICAL, **CHOSEN}}


def candidates() -> list[dict[str, str]]:
    """Every setting the calibration tries: PHYSICAL with each combination of CANDIDATE_CHOICES."""
    keys = list(CANDIDATE_CHOICES)
    return [{**PHYSICAL, **dict(zip(keys, combo))} for combo in itertools.product(*CANDIDATE_CHOICES.values())]


def apply_preset(params: ParameterSet, explicit: set[str], origin: str = "--set") -> ParameterSet:
    """params with its model.preset's settings applied; a key the preset sets that is also
    among `explicit` (the keys the user or the experiment file set) is a UserError."""
    name = params.value(PRESET_KEY)
    settings = PRESETS[name]
    clash = sorted(k for k in settings if k in explicit)
    if clash:
        raise UserError(f"{origin}: model.preset = {name} sets {', '.join(clash)}; drop {'it' if len(clash) == 1 else 'them'} "
                        "or the preset (model.preset = paper and the keys one by one)")
    return params.with_overrides(settings, origin=f"model.preset = {name}") if settings else params
