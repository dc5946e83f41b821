"""Passive joint structures: a nonlinear passive moment-angle curve at each joint
(`model.joint.passive = exponential`; the paper's model has none).

Each joint has a neutral zone [lower, upper] where its passive tissue exerts no moment
(closed at the relaxed posture by default: the curve then crosses zero there with
stiffness k), and beyond it a moment that stiffens exponentially, the form measured for finger joints
(Esteki & Mansour 1996; Kamper et al. 2002), written so that it starts from zero with a
finite stiffness k at the zone's edge:

    M(q) = + k / b (exp(b (lower - q)) - 1)   for q < lower  (pushes toward flexion / adduction)
    M(q) = - k / b (exp(b (q - upper)) - 1)   for q > upper
    M(q) = 0                                  in between

[N m], q [rad], k [N m/rad], b [1/rad] (the curvature; b -> 0 is a linear spring k).

MuJoCo's own passive forces carry it, so that inverse dynamics (mj_inverse subtracts
qfrc_passive: the tendons carry tau - M), replay (mj_step adds it) and every compiled
loop see the same moment: each side is a stack of fixed tendons on the joint, each a
spring with a dead band (springlength [lo, hi]: no force inside the band, stiffness
outside), whose sum is the piecewise-linear curve through the exponential at
`model.joint.passive_knots` knots per side, evenly spaced from the zone's edge to the
joint's range limit (exact at the knots; continued linearly beyond the last). This is
the reading `exponential`, realised as dead-band springs: the moment the model uses is
`PassiveCurve.model_moment`, and `PassiveCurve.moment` is the exponential it follows.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from mjfinger import JOINTS
from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet

PASSIVE_CURVES = ("none", "exponential")  # model.joint.passive
BAND_END_RAD = 100.0  # the open end of a dead band [rad]: far beyond any joint angle
TENDON_PREFIX = "passive."


@dataclasses.dataclass(frozen=True)
class PassiveCurve:
    """One joint's passive moment-angle curve (module docstring): the neutral zone's
    edges lower, upper [rad], the stiffness k at each edge [N m/rad], the curvature b
    [1/rad], the joint's range [rad] (where the knots end) and the knots per side."""

    joint: str
    lower: float
    upper: float
    k: float
    b: float
    range_rad: tuple[float, float]
    knots: int

    def moment(self, q: np.ndarray) -> np.ndarray:
        """The exponential curve M(q) [N m] at angles q [rad] (any shape)."""
        q = np.asarray(q, dtype=float)
        return self._side(self.lower - q) - self._side(q - self.upper)

    def _side(self, x: np.ndarray) -> np.ndarray:
        """k / b (exp(b x) - 1) for x > 0, else 0 (k x for b = 0)."""
        x = np.maximum(x, 0.0)
        return self.k * x if self.b == 0 else self.k / self.b * np.expm1(self.b * x)

    def springs(self) -> list[tuple[float, float, float]]:
        """The dead-band springs [(band_lo, band_hi, stiffness)] [rad, rad, N m/rad] whose
        sum is the piecewise-linear curve through moment() at the knots: on each side, a
        spring starting at each knot with the change of slope there."""
        out = []
        for sign, edge, limit in ((+1, self.lower, self.range_rad[0]), (-1, self.upper, self.range_rad[1])):
            depth = sign * (edge - limit)  # how far the range reaches beyond this edge [rad]
            if depth <= 0 or self.k <= 0:
                continue
            x = np.linspace(0.0, depth, self.knots + 1)  # distances beyond the edge
            slope = np.diff(self._side(x)) / np.diff(x)
            for xi, dk in zip(x[:-1], np.diff(np.concatenate([[0.0], slope]))):
                start = edge - sign * xi  # the knot: beyond it this spring pulls back
                band = (start, BAND_END_RAD) if sign > 0 else (-BAND_END_RAD, start)
                out.append((*band, float(dk)))
        return out

    def model_moment(self, q: np.ndarray) -> np.ndarray:
        """The moment the model's dead-band springs exert [N m] at angles q [rad]: their
        sum (each pulls the angle back into its band), the piecewise-linear curve."""
        q = np.asarray(q, dtype=float)
        total = np.zeros_like(q)
        for lo, hi, k in self.springs():
            total += np.where(q < lo, k * (lo - q), 0.0) - np.where(q > hi, k * (q - hi), 0.0)
        return total


def passive_curves(params: ParameterSet) -> dict[str, PassiveCurve]:
    """joint -> its passive curve under params; empty with model.joint.passive = none."""
    if params.value("model.joint.passive") == "none":
        return {}
    knots = int(params.value("model.joint.passive_knots"))
    for j in JOINTS:
        lo, hi = (params.value(f"model.joint.passive_{e}_deg.{j}") for e in ("lower", "upper"))
        if lo > hi:
            raise UserError(f"model.joint.passive_lower_deg.{j} = {lo:g} is above model.joint.passive_upper_deg.{j} = "
                            f"{hi:g}; expected lower <= upper (the neutral zone between them)")
    return {j: PassiveCurve(j, float(params.si(f"model.joint.passive_lower_deg.{j}")),
                            float(params.si(f"model.joint.passive_upper_deg.{j}")),
                            float(params.si(f"model.joint.passive_stiffness_Nm_per_rad.{j}")),
                            float(params.si(f"model.joint.passive_curvature_per_rad.{j}")),
                            tuple(params.si(f"range_deg.{j}")), knots) for j in JOINTS}


def with_passive_tendons(xml: str, curves: dict[str, PassiveCurve]) -> str:
    """The MJCF text with each curve's dead-band springs as fixed tendons on its joint
    (named passive.JOINT.N); the text unchanged when there are none."""
    if not curves:
        return xml
    root = ET.fromstring(xml)
    tendon = root.find("tendon")
    if tendon is None:
        tendon = ET.SubElement(root, "tendon")
    for joint, curve in curves.items():
        for n, (lo, hi, k) in enumerate(curve.springs()):
            fixed = ET.SubElement(tendon, "fixed", name=f"{TENDON_PREFIX}{joint}.{n}", stiffness=f"{k:.17g}",
                                  springlength=f"{lo:.17g} {hi:.17g}")  # all digits: the model is the curve
            ET.SubElement(fixed, "joint", joint=joint, coef="1")
    return ET.tostring(root, encoding="unicode")


def passive_tendon_ids(model) -> list[int]:
    """The model's passive fixed tendons (with_passive_tendons), by id."""
    return [t for t in range(model.ntendon) if (model.tendon(t).name or "").startswith(TENDON_PREFIX)]


# --- the MP collateral ligaments (model.joint.collateral = ligaments) ------------------
#
# Each collateral ligament of the MP runs from a tubercle on the side of the metacarpal
# head, dorsal to the flexion axis, to the palmar side of the proximal phalanx's base.
# Because its origin lies dorsal to the axis, it lengthens as the MP flexes: slack in
# extension, taut in flexion, which is why a flexed MP resists ab/adduction and an
# extended one does not. Each is a passive spatial tendon, a spring that only pulls
# (springlength [0, slack]: tension k (L - slack) beyond its slack length), the slack
# length being its length at model.joint.ligament.taut_flexion_deg (no ab/adduction).
LIGAMENTS = {"RCL": +1.0, "UCL": -1.0}  # radial (+y) and ulnar collateral ligaments
LIGAMENT_PREFIX = "ligament."


def with_collateral_ligaments(xml: str, params: ParameterSet) -> str:
    """The MJCF text with the MP collateral ligaments (sites on the hand and the proximal
    phalanx, one spatial tendon each; stiffness model.joint.ligament.stiffness_N_per_m,
    slack length set by set_ligament_slack once compiled); unchanged with
    model.joint.collateral = none."""
    if params.value("model.joint.collateral") == "none":
        return xml
    c = lambda k: float(params.si(f"model.joint.ligament.{k}"))
    root = ET.fromstring(xml)
    bodies = {b.get("name"): b for b in root.iter("body")}
    tendon = root.find("tendon")
    if tendon is None:
        tendon = ET.SubElement(root, "tendon")
    for name, side in LIGAMENTS.items():
        origin = (-c("origin_proximal_mm"), side * c("lateral_mm"), c("origin_dorsal_mm"))
        insertion = (c("insertion_distal_mm"), side * c("lateral_mm"), -c("insertion_palmar_mm"))
        for body, site, pos in (("hand", "origin", origin), ("proximal", "insertion", insertion)):
            ET.SubElement(bodies[body], "site", name=f"{LIGAMENT_PREFIX}{name}-{site}", size="0.0008", group="4",
                          pos=" ".join(f"{v:.17g}" for v in pos))
        spatial = ET.SubElement(tendon, "spatial", name=f"{LIGAMENT_PREFIX}{name}", stiffness=f"{c('stiffness_N_per_m'):.17g}",
                                springlength="0 0", width="0.0004", rgba="0.6 0.6 0.55 0.5")
        for site in ("origin", "insertion"):
            ET.SubElement(spatial, "site", site=f"{LIGAMENT_PREFIX}{name}-{site}")
    return ET.tostring(root, encoding="unicode")


def ligament_ids(model) -> list[int]:
    """The model's collateral ligaments (with_collateral_ligaments), by id."""
    return [t for t in range(model.ntendon) if (model.tendon(t).name or "").startswith(LIGAMENT_PREFIX)]


def set_ligament_slack(model, params: ParameterSet) -> None:
    """Set each ligament's slack length (springlength [0, slack]) to its length at MP flexion
    model.joint.collateral.taut_flexion_deg, every other angle 0 (on the compiled model, so
    a subject's scaling is in it)."""
    ids = ligament_ids(model)
    if not ids:
        return
    d = mujoco.MjData(model)
    d.qpos[:] = model.qpos0
    d.qpos[model.jnt_qposadr[model.joint("mp_flex").id]] = float(params.si("model.joint.ligament.taut_flexion_deg"))
    mujoco.mj_kinematics(model, d)
    mujoco.mj_comPos(model, d)
    mujoco.mj_tendon(model, d)
    for t in ids:
        model.tendon_lengthspring[t] = (0.0, float(d.ten_length[t]))
