"""The Python front door: `mjfinger.run`, `mjfinger.capability`, `mjfinger.moment_arms`.

A facade at the top of the layers (beside mjfinger.cli, which uses the same functions):
`import mjfinger` re-exports these names lazily (mjfinger.__getattr__), so importing the
package stays light. Signs and frames are those of docs/interface.md: joint angles in
degrees at this boundary, SI inside the results; a run's `tip_force` is the external
force ON the fingertip, a capability's forces are the force OF the finger on the
environment, both in the model's world frame (z up, y radial, x horizontal the way the
hand points).

>>> import mjfinger
>>> arms = mjfinger.moment_arms([45, 0, 45, 10])
>>> round(arms["moment_arm_mm"]["FDP"]["pip"], 1)  # FDP flexes the PIP (W > 0 flexes)
7.9
>>> r = mjfinger.run("pinch", set={"trajectory.duration_s": 0.2})
>>> len(r.t), r.forces["FDP"].shape, sorted(r.moments) == sorted(mjfinger.JOINTS)
(401, (401,), True)
>>> cap = mjfinger.capability([45, 0, 45, 10], direction="palmar")
>>> cap["max_force_N"] == mjfinger.capability([45, 0, 45, 10])["directions"]["palmar"]["max_force_N"]
True
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from mjfinger import JOINTS, MUSCLES, TENDONS
from mjfinger.config.effects import capability_reason
from mjfinger.config.experiment import load_experiment
from mjfinger.config.presets import apply_preset
from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet, load_defaults
from mjfinger.dynamics import capability as capability_mod
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.dynamics.run_result import RunResult
from mjfinger.io.frames import significant
from mjfinger.model import moment_arm_data
from mjfinger.model.excursion import ExcursionModel, check_posture
from mjfinger.model.finger import spatial_key, tendon_excursions_and_moment_arms
from mjfinger.model.lesions import lesion_of
from mjfinger.output.results import summary_dict, write_results
from mjfinger.study import lesions

M_TO_MM = 1e3
DIRECTION_NAMES = ("palmar", "dorsal", "radial", "ulnar", "distal", "proximal", "pad_normal")  # capability's table rows
REACTION_JOINTS = ("MP", "PIP", "DIP")


@dataclasses.dataclass
class Run:
    """A run's results in memory (SI): t [s] (T,); q joint -> angle [rad] (T,); forces
    tendon -> tension [N] (T,); moments joint -> net joint moment [N m] (T,) (the
    muscles' share, eq. 15); alphas LU/UI/LE -> (T,); reactions MP/PIP/DIP -> joint
    reaction magnitude [N] (T,); activations muscle -> F / F_max (T,); tip_force [N]
    (T, 3), the external force on the fingertip, world frame; status per frame;
    summary: summary.json's dict. `write(out)` writes the results folder."""

    t: np.ndarray
    q: dict[str, np.ndarray]
    forces: dict[str, np.ndarray]
    moments: dict[str, np.ndarray]
    alphas: dict[str, np.ndarray]
    reactions: dict[str, np.ndarray]
    activations: dict[str, np.ndarray]
    tip_force: np.ndarray
    status: list[str]
    summary: dict
    result: RunResult = dataclasses.field(repr=False)

    def write(self, out: str | Path, *, video: bool = False, force: bool = False) -> Path:
        """Write the results folder `out` (frames.csv, summary.json, model.xml, figures;
        the video with video=True), as `mjfinger run` does; returns its path."""
        write_results(self.result, Path(out), video=video, force=force)
        return Path(out)


def run(target: str, set: dict[str, Any] | None = None, out: str | Path | None = None) -> Run:  # noqa: A002 (the CLI's word)
    """Run an experiment: a built-in name (pinch, pinch-strong, disc), an experiment .toml
    or a trajectory .csv/.mot, with parameter overrides `set` ({key: value}, as --set).
    Writes nothing unless `out` is given (then the results folder, without a video)."""
    overrides = {k: v if isinstance(v, str) else repr(v) if isinstance(v, float) else str(v).lower()
                 if isinstance(v, bool) else str(v) for k, v in (set or {}).items()}
    res = run_pipeline(load_experiment(target, overrides))
    act = res.activation if res.activation is not None else np.full((len(res.kin.t), len(MUSCLES)), np.nan)
    r = Run(t=res.kin.t.copy(), q={j: res.kin.q[:, k].copy() for k, j in enumerate(JOINTS)},
            forces={tn: res.F[:, i].copy() for i, tn in enumerate(TENDONS)},
            moments={j: res.inverse.tau[:, k].copy() for k, j in enumerate(JOINTS)},
            alphas={a: res.alpha[:, k].copy() for k, a in enumerate(("LU", "UI", "LE"))},
            reactions={j: res.reactions[:, k].copy() for k, j in enumerate(REACTION_JOINTS)},
            activations={m: act[:, i].copy() for i, m in enumerate(MUSCLES)}, tip_force=res.inverse.tip_force.copy(),
            status=[str(s) for s in res.status], summary=summary_dict(res), result=res)
    if out is not None:
        r.write(out)
    return r


def _posture(posture_deg, option: str = "posture_deg") -> np.ndarray:
    q = np.asarray(posture_deg, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise UserError(f"{option}: expected 4 finite angles in degrees (mp_flex, mp_add, pip, dip), got {posture_deg!r}")
    return np.radians(q)


def capability_params(sets: dict[str, str], source: str | None = None) -> ParameterSet:
    """The parameters of a capability question: the defaults with `sets` ({key: text}),
    each checked, and refused where it would do nothing there (mjfinger.config.effects)."""
    params = apply_preset(load_defaults().with_overrides(sets), set(sets))
    params.check_all("--set")
    if source:
        params = params.with_overrides({"model.moment_arm_source": source}, origin="--source")
    params = moment_arm_data.apply(params, set(sets))  # model.moment_arm_data = measured / evidence
    for key in sets:
        if why := capability_reason(key, params.value("model.moment_arm_source"), params.value("model.muscles")):
            raise UserError(f"--set {key} {why}")
    return params


def capability_report(params: ParameterSet, posture: np.ndarray, direction: str | np.ndarray | None = None,
                      source: str | None = None, *, robustness: bool = False) -> dict:
    """What `mjfinger capability` reports at posture [rad] (4,): the largest force along a
    direction (world x,y,z, or a name of DIRECTION_NAMES, the same vector as that row of the
    anatomical table), or the feasible set (a lesion beside the intact finger), with the
    muscles lost in turn if `robustness`. Unrounded (the CLI prints it to significant digits)."""
    check_posture(posture, params, what="--posture")
    if robustness and direction is not None:
        raise UserError("--robustness: each muscle lost in turn is a table of whole polytopes; drop --direction")
    if direction is None and not lesion_of(params).intact:
        rep = lesions.compare(params, posture, source)
    else:
        problem = capability_mod.CapabilityProblem(params, posture, source=source)
        if isinstance(direction, str):
            if direction not in DIRECTION_NAMES:
                raise UserError(f"--direction {direction!r}: expected x,y,z (world frame) or one of {', '.join(DIRECTION_NAMES)}")
            name, direction = direction, problem.anatomical_directions()[direction]
            rep = {**capability_mod.report(problem, direction=direction), "direction_name": name}
        else:
            rep = capability_mod.report(problem, direction=direction)
    if robustness:
        rep = lesions.with_robustness(rep, params, posture, source)
    return rep


def capability(posture_deg, direction: str | np.ndarray | None = None, set: dict[str, Any] | None = None,  # noqa: A002
               source: str | None = None) -> dict:
    """`mjfinger capability --json` as a dict: at posture_deg [deg] (4,), the largest
    fingertip force OF the finger along `direction` (world x,y,z, or palmar, dorsal, radial,
    ulnar, distal, proximal, pad_normal), or the whole feasible force set without it."""
    sets = {k: str(v) for k, v in (set or {}).items()}
    d = None if direction is None else direction if isinstance(direction, str) else np.asarray(direction, dtype=float)
    return significant(capability_report(capability_params(sets, source), _posture(posture_deg), d, source))


def moment_arm_report(posture: np.ndarray, source: str, data: str = "table2") -> dict:
    """`mjfinger moment-arms --json`: excursions [mm] (+ = shortening) and moment arms [mm]
    (+ = flexes / adducts) of every tendon at posture [rad] (4,), for a source and data."""
    if source == "fixed" and data != "table2":
        raise UserError(f"--source fixed --moment-arm-data {data}: the fixed-tendon model is fitted to Table 2 only; "
                        "use --source mujoco (its routes fitted to these arms) or analytic")
    params = load_defaults()
    check_posture(posture, params, what="--posture")
    params = moment_arm_data.apply(params.with_overrides({"model.moment_arm_data": data,
                                                         "model.moment_arm_source": source}, origin="--moment-arm-data"))
    excursion_model = ExcursionModel.from_params(params)
    if source == "analytic":
        E, W = excursion_model.evaluate(posture)
    else:
        E, W = tendon_excursions_and_moment_arms(posture, source=spatial_key(data) if source == "mujoco" else source)
    return {
        "posture_deg": {j: float(np.degrees(a)) for j, a in zip(JOINTS, posture)},
        "source": source, "moment_arm_data": data,
        "pair_sources": moment_arm_data.pair_sources(params),
        "excursion_mm": {t: float(E[i] * M_TO_MM) for i, t in enumerate(TENDONS)},
        "moment_arm_mm": {t: {j: float(W[i, k] * M_TO_MM) for k, j in enumerate(JOINTS)} for i, t in enumerate(TENDONS)},
        "beta": {"RB": excursion_model.beta_RB, "UB": excursion_model.beta_UB},
    }


def moment_arms(posture_deg, source: str = "mujoco", data: str = "table2") -> dict:
    """`mjfinger moment-arms --json` as a dict at posture_deg [deg] (4,): source mujoco,
    analytic or fixed; data (model.moment_arm_data) table2, measured or evidence."""
    return moment_arm_report(_posture(posture_deg), source, data)
