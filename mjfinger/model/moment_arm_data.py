"""`model.moment_arm_data`: where the excursion coefficients come from.

- `table2`: the paper's Table 2 as printed (the reference, and the study's default).
- `measured`: the flexors' Landsmeer d set from Ketchum et al. (1978)
  (mjfinger.model.measured_arms); every other pair Table 2's.
- `evidence`: every tendon x joint pair takes the best reachable source, in this order:
  1. a measurement: Ketchum et al. (1978), FDS at MP and PIP, FDP at MP, PIP and DIP
     (the `measured` d, Table 2's y kept for the shape);
  2. a published model computed by this project: MyoHand (MyoHub/myo_sim, Apache-2.0;
     mjfinger/data/moment_arms.toml, `python models/myohand_arms.py`), status `model`:
     the MP flexion arms of EC, EI, RI, UI, LU and the MP ab/adduction arms of all seven
     muscles, each fitted (least squares) with Table 2's own form for that crossing;
  3. Table 2: TE, ES and the bands (no measurement or model separates the hood's elements:
     MyoHand's EDC2 is one path with no central slip or bands).
  MyoHand's RI MP flexion arm changes sign between 10 and 20 deg (-6.0 to +5.0 mm in 10
  deg: its RI2 path jumping across a wrap), so RI is fitted on 20-90 deg only.
  The MP ab/adduction arms are MyoHand's at the straight finger, held over flexion as
  Table 2 holds its own, about MyoHand's own abduction axis: the evidence model nests its
  MP hinges in MyoHand's order, flexion first, so that its ab/adduction axis turns with
  the proximal phalanx as MyoHand's does (mjfinger.model.routing.MP_HINGE_ORDERS). About
  that axis MyoHand's arms change little with flexion for UI, LU, FDP and EI
  (moment_arms.toml `mp_add_over_flexion`), where about an axis held in the metacarpal
  they change by up to 6.9 mm (`mp_add_flexed`). docs/moment_arms.md shows what holding
  them still leaves out (RI, FDS, EC).

`apply(params, explicit)` returns the parameters with the choice applied (its
coefficients as overrides, so summary.json records each value, its source and status);
`pair_sources(params)` says where every tendon x joint pair's arm came from.
"""

from __future__ import annotations

import functools
import tomllib
from importlib import resources

import numpy as np

from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet, load_defaults
from mjfinger.model import measured_arms

CHOICES = ("table2", "measured", "evidence")
MYOHAND_FLEXION = {"EC": "landsmeer1", "EI": "landsmeer1", "RI": "quadratic", "UI": "quadratic", "LU": "quadratic"}
# the sign each tendon's ab/adduction term enters its excursion with (eqs. 4a-4k: RI, LU
# and EC abduct, "- E_a"; FDS, FDP, EI and UI "+ E_a")
ADDUCTION_SIGN = {"FDS": 1.0, "FDP": 1.0, "EC": -1.0, "EI": 1.0, "RI": -1.0, "UI": 1.0, "LU": -1.0}
RI_FLEXION_FROM_DEG = 20.0  # MyoHand's RI MP flexion arm jumps across a wrap below this (module doc)
MYOHAND_SOURCE = ("MyoHand 0.1.7 (MyoHub/myo_sim, Apache-2.0, commit 2cef885), computed by mjfinger "
                  "(mjfinger/data/moment_arms.toml, models/myohand_arms.py)")


def _myohand() -> dict:
    data = tomllib.loads(resources.files("mjfinger.data").joinpath("moment_arms.toml").read_text())
    entry = data["myohand"]
    assert entry["unit"] == "mm"
    return entry


@functools.lru_cache(maxsize=1)
def myohand_coefficients() -> dict[str, tuple[float, str]]:
    """Parameter key -> (value in the parameter's unit: mm, mm/rad or mm/rad^2, how it was
    fitted) of every coefficient the evidence model takes from MyoHand (module doc)."""
    myo = _myohand()
    out: dict[str, tuple[float, str]] = {}
    flex = myo["mp_flex"]
    phi_deg = np.asarray(flex["angle_deg"], dtype=float)
    for tendon, form in MYOHAND_FLEXION.items():
        W = np.asarray(flex[tendon], dtype=float)
        keep = phi_deg >= (RI_FLEXION_FROM_DEG if tendon == "RI" else phi_deg.min())
        span = f"{phi_deg[keep].min():.0f}-{phi_deg[keep].max():.0f} deg"
        if form == "landsmeer1":  # E = -r phi: the least-squares constant arm is the mean
            out[f"excursion.{tendon}.mp_r"] = (float(-W[keep].mean()), f"-(mean MP flexion arm over {span})")
        else:  # E = (b + h phi) phi: W = b + 2 h phi
            A = np.stack([np.ones(keep.sum()), 2.0 * np.radians(phi_deg[keep])], axis=1)
            (b, h), *_ = np.linalg.lstsq(A, W[keep], rcond=None)
            how = f"least squares W = b + 2 h phi over {span}"
            out[f"excursion.{tendon}.mp_b"], out[f"excursion.{tendon}.mp_h"] = (float(b), how), (float(h), how)
    add = myo["mp_add"]
    theta = np.radians(np.asarray(add["angle_deg"], dtype=float))
    A = np.stack([np.ones(len(theta)), 2.0 * theta], axis=1)
    for tendon, sign in ADDUCTION_SIGN.items():
        (ba, ha), *_ = np.linalg.lstsq(A, sign * np.asarray(add[tendon], dtype=float), rcond=None)
        how = (f"least squares {'-' if sign < 0 else ''}(b_a + 2 h_a theta) over {add['angle_deg'][0]} to "
               f"{add['angle_deg'][-1]} deg at the straight finger")
        out[f"excursion.{tendon}.mp_ba"], out[f"excursion.{tendon}.mp_ha"] = (float(ba), how), (float(ha), how)
    return out


def apply(params: ParameterSet, explicit: set[str] | frozenset[str] = frozenset()) -> ParameterSet:
    """params with model.moment_arm_data applied (module doc). explicit: the keys the user
    set; setting by hand a coefficient the choice sets is ambiguous (a UserError)."""
    choice = params.value("model.moment_arm_data")
    if choice == "table2":
        return params
    if params.value("model.moment_arm_source") == "fixed":
        raise UserError(f"model.moment_arm_data={choice}: the fixed-tendon model is fitted to Table 2; use "
                        f"--set model.moment_arm_source=mujoco (the routes refitted to the {choice} arms, "
                        f"models/index_finger_{choice}.xml) or analytic")
    if choice == "measured":
        return measured_arms.apply(params, explicit)
    myo = myohand_coefficients()
    clash = sorted(set(myo) & set(explicit))
    if clash:
        raise UserError(f"--set {clash[0]}: model.moment_arm_data=evidence sets it from MyoHand's moment arms; "
                        "drop one of the two")
    out = params.with_overrides(measured_arms.d_overrides(params, explicit, "evidence"),
                                origin="model.moment_arm_data=evidence: a measurement, d for the measured mean arm "
                                       f"({measured_arms.source_names()})", status="derived")
    for key, (value, how) in sorted(myo.items()):
        out = out.with_overrides({key: value}, origin=f"model.moment_arm_data=evidence: {MYOHAND_SOURCE}; {how}",
                                 status="model")
    return out


@functools.lru_cache(maxsize=1)
def _table2_coefficients() -> dict[str, float]:
    """Every excursion coefficient's Table 2 value (parameter key -> value, its unit)."""
    params = load_defaults()
    return {k: params.value(k) for k in params.keys() if k.startswith("excursion.")}


def pair_of(key: str) -> str:
    """The tendon x joint pair an excursion coefficient belongs to: excursion.UI.mp_b ->
    "UI.mp_flex", excursion.UI.mp_ba -> "UI.mp_add", excursion.TE.dip_r -> "TE.dip"."""
    _, tendon, name = key.split(".")
    prefix, coef = name.split("_", 1)
    joint = ("mp_add" if coef in ("ba", "ha") else "mp_flex") if prefix == "mp" else prefix
    return f"{tendon}.{joint}"


def pair_sources(params: ParameterSet) -> dict[str, dict[str, str]]:
    """Per tendon x joint pair with coefficients ("FDS.mp_flex", ..., "TE.dip"), where its
    arm came from under the run's model.moment_arm_data: {"source", "status"}. A pair with a
    coefficient the run set itself (--set, an experiment file) says so, with that
    coefficient's source."""
    choice = params.value("model.moment_arm_data")
    defaults = _table2_coefficients()
    measured = {f"{t}.{j}" for t, j in measured_arms.measured_values()} if choice != "table2" else set()
    from_model = {pair_of(k) for k in myohand_coefficients()} if choice == "evidence" else set()
    keys_of: dict[str, list[str]] = {}
    for key in defaults:
        keys_of.setdefault(pair_of(key), []).append(key)
    out = {}
    for pair in sorted(keys_of):
        own = [k for k in keys_of[pair] if params.value(k) != defaults[k]
               and not params[k].source.startswith("model.moment_arm_data=")]
        if own:
            out[pair] = {"source": f"set by the run: {own[0]} = {params.value(own[0])} ({params[own[0]].source})",
                         "status": "set by the run"}
        elif pair in measured:
            out[pair] = {"source": "measurement: Ketchum et al. (1978), mean moment arm over the joint's range",
                         "status": "derived"}
        elif pair in from_model:
            out[pair] = {"source": f"model: {MYOHAND_SOURCE}", "status": "model"}
        else:
            out[pair] = {"source": "Table 2 (Brook et al. 1995)", "status": "paper"}
    return out
