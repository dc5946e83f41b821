"""The validation's columns and common ground: which model each column is (COLUMNS), the
experiments' files (experiments/validation/), the measurements (mjfinger/data/
measurements.toml), a Comparison, and the static solve the posture comparisons share."""

from __future__ import annotations

import dataclasses
import tomllib
from importlib import resources

import numpy as np

from mjfinger import JOINTS, TENDON_INDEX
from mjfinger.config.presets import apply_preset
from mjfinger.core.assets import EXPERIMENTS_DIR
from mjfinger.core.params import ParameterSet, load_defaults, read_toml
from mjfinger.dynamics.capability import CapabilityProblem
from mjfinger.dynamics.solvers import ForceSolver
from mjfinger.model import moment_arm_data

T = TENDON_INDEX
KGF_N = 9.80665
SOURCES = ("mujoco", "analytic", "evidence", "physiological")
# the models set beside each measurement: the MJCF tendons and the analytic arms of Table 2, the
# evidence model (model.moment_arm_data = evidence) on its MJCF routes, and the physiological preset
SOURCE_LABELS = {"mujoco": "Table 2, MJCF", "analytic": "Table 2, analytic", "evidence": "evidence, MJCF",
                 "physiological": "model.preset = physiological"}
COLUMNS: dict[str, dict[str, str]] = {
    "mujoco": {"model.moment_arm_source": "mujoco"},
    "analytic": {"model.moment_arm_source": "analytic"},
    "evidence": {"model.moment_arm_source": "mujoco", "model.moment_arm_data": "evidence"},
    "physiological": {"model.preset": "physiological"},
}


def _settings(source: str) -> dict[str, str]:
    """The parameter settings of a column (COLUMNS; the calibration adds its candidates), or
    of a moment-arm source named alone (mujoco, analytic, fixed)."""
    return COLUMNS.get(source, {"model.moment_arm_source": source})


VALIDATION_DIR = EXPERIMENTS_DIR / "validation"


def setup(name: str) -> dict:
    """experiments/validation/NAME.toml flattened: dotted key -> value (as written, in the
    unit it names). Each leaf is {value, unit, status, source}."""
    out = {}

    def walk(node, prefix):
        for k, v in node.items():
            key = f"{prefix}{k}"
            if isinstance(v, dict) and "value" in v and "source" in v:
                out[key] = v["value"]
            elif isinstance(v, dict):
                walk(v, key + ".")

    walk(read_toml(VALIDATION_DIR / f"{name}.toml", "validation experiment"), "")
    return out


def measurements() -> dict:
    """mjfinger/data/measurements.toml, parsed: measurement -> its values, source and the text it was read from."""
    return tomllib.loads(resources.files("mjfinger.data").joinpath("measurements.toml").read_text())


@dataclasses.dataclass
class Comparison:
    """One measured quantity beside the model: per moment-arm source, the model value and verdict."""

    id: str
    group: str
    quantity: str
    experiment: str
    measured: str
    source: str
    text: str
    criterion: str
    model: dict[str, str]  # source -> value text
    ratio: dict[str, float | None]
    holds: dict[str, bool | None]  # None: not reproduced
    mechanism: str = ""


def static_tendon_forces(params: ParameterSet, q_deg, f_world: np.ndarray) -> tuple[np.ndarray, object]:
    """Tendon forces [N] (11,) of the static optimisation (eqs. 14-17) holding the force
    f_world [N] (3,) of the finger on the environment at the fingertip, at posture q_deg;
    no gravity, no inertia (the measured ratios are per newton of tip force)."""
    prob = CapabilityProblem(params, np.radians(q_deg))
    return _static_forces(prob, f_world), prob


def _static_forces(prob, f_world: np.ndarray) -> np.ndarray:
    """static_tendon_forces on a CapabilityProblem already at its posture: the column's
    criterion (solver.cost) holding J^T f less the passive joint moments there."""
    tau = prob.J.T @ np.asarray(f_world, dtype=float) - prob.passive
    forces = ForceSolver(prob.params, prob.mech).solve_frames(prob.W[None], tau[None], np.asarray(prob.eps)[None])
    return forces.F[0]


def _palmar_static(source: str, q_deg, f_N: float):
    """(tendon forces [N], the problem, the load [N] (3,)): f_N newtons palmar to the
    distal phalanx at q_deg, under the moment-arm source."""
    prob = CapabilityProblem(_params(source), np.radians(q_deg))
    f_world = f_N * prob.anatomical_directions()["palmar"]
    return _static_forces(prob, f_world), prob, f_world


def _posture(st: dict) -> tuple[float, ...]:
    """The posture [deg] (4,) of a validation experiment's [posture_deg] table, JOINTS order."""
    return tuple(float(st[f"posture_deg.{j}"]) for j in JOINTS)


def _params(source: str) -> ParameterSet:
    """The parameters of a column (_settings applied, a preset expanded)."""
    settings = _settings(source)
    params = apply_preset(load_defaults().with_overrides(settings, origin="validation"), set(settings), "validation")
    return moment_arm_data.apply(params, set(settings))
