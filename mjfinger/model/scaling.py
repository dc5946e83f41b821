"""Subject scaling: a finger of another size without refitting the routes.

Two parameters set the size (both `--set`):
- `hand.length_mm`: the subject's hand length. The whole finger, and the fingertip
  pulp, scales by hand.length_mm / model.reference.hand_length_mm (the default finger
  keeps its proportions, those of An et al. 1983 via the AMMR; a published proportion
  model such as Buchholz et al. 1992 could not be read).
- `segment.<proximal|middle|distal>.length`: a phalanx's own length (times the hand
  scale): the phalanx grows along its axis and keeps its cross-section.

The compiled MJCF scales segment by segment: each body's sites, wrap cylinders, bones
and joint offsets stretch by the segment's axial scale along it and by the hand scale
across it. Moment arms are transverse distances, so they follow the hand scale: a
longer phalanx of the same thickness moves its joint, its centre of mass and the pulp,
and mostly keeps its tendons' leverage - a path whose next via point moves along the
bone changes direction, and with it its arm (UI at the MP: up to ~30% in strong
flexion and abduction for a 10% longer proximal phalanx; most arms change by under 3%). Mass scales by axial x transverse^2, inertias with it (uniformly: s^3
and s^5, geometric similarity). The analytic moment arms (Table 2) scale with the hand.
Scaling takes milliseconds, without a refit; the scaled model is the run's model.xml.
"""

from __future__ import annotations

import mujoco
import numpy as np

from mjfinger.core.errors import UserError
from mjfinger.core.params import load_defaults

SEGMENTS = ("proximal", "middle", "distal")  # the metacarpal only places the bone drawn: it scales with the hand
BODY_SEGMENT = {"mp_link": "proximal", "proximal": "proximal", "middle": "middle", "distal": "distal"}
# (mp_link carries the MP crossing's distal sites with the proximal phalanx; the hand body scales with the hand)


def hand_scale(params) -> float:
    """hand.length_mm / model.reference.hand_length_mm (1 when either is absent)."""
    if "hand.length_mm" not in params or "model.reference.hand_length_mm" not in params:
        return 1.0
    return float(params.si("hand.length_mm")) / float(params.si("model.reference.hand_length_mm"))


def segment_length(params, segment: str) -> float:
    """A segment's length [m] as simulated: its parameter times the hand scale."""
    return float(params.si(f"segment.{segment}.length")) * hand_scale(params)


def segment_scales(params) -> dict[str, tuple[float, float]]:
    """Per body segment (and 'hand'): (axial scale, transverse scale). Axial: its length
    as simulated over its length in the built model (the package defaults
    models/index_finger.xml was built from); transverse: the hand scale."""
    base, h = load_defaults(), hand_scale(params)
    out = {s: (segment_length(params, s) / float(base.si(f"segment.{s}.length")), h) for s in SEGMENTS}
    out["hand"] = (h, h)
    return out


def is_scaled(params) -> bool:
    """Whether any segment's or the hand's scale differs from 1: the finger of `params` is not the built model's."""
    return any(abs(a - 1.0) > 1e-12 or abs(t - 1.0) > 1e-12 for a, t in segment_scales(params).values())


def scale_model(model: mujoco.MjModel, scales: dict[str, tuple[float, float]]) -> None:
    """Scale the compiled finger in place, body by body (module doc). A body's own content
    (inertial frame, geoms, sites, joint positions) is stretched by its segment's axial
    scale along the segment (body x) and by the transverse scale across it; a child
    body's offset (along the parent's x) takes the parent's axial scale."""
    m = model
    ax, tr = np.ones(m.nbody), np.ones(m.nbody)
    for b in range(1, m.nbody):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)
        ax[b], tr[b] = scales[BODY_SEGMENT.get(name, "hand")]
    stretch = lambda b: np.array([ax[b], tr[b], tr[b]])  # body x along the segment
    for b in range(1, m.nbody):
        p = m.body_parentid[b]
        if p > 0:
            m.body_pos[b] *= stretch(p)
        m.body_ipos[b] *= stretch(b)
        mass_ratio = ax[b] * tr[b] ** 2
        m.body_mass[b] *= mass_ratio
        # principal inertias, long axis first (identity body_iquat in this model): the long
        # axis's with the cross-section, the others with the length (uniform: s^5)
        m.body_inertia[b] *= mass_ratio * np.array([tr[b] ** 2, ax[b] ** 2, ax[b] ** 2])
    R = np.zeros(9)
    for g in range(m.ngeom):
        b = m.geom_bodyid[g]
        m.geom_pos[g] *= stretch(b)
        mujoco.mju_quat2Mat(R, m.geom_quat[g])
        along_segment = abs(R[2]) > 0.99  # the geom's own axis (its z: the third column of R) along body x: a bone
        m.geom_size[g][0] *= tr[b]  # radius: across
        m.geom_size[g][1] *= ax[b] if along_segment else tr[b]
        m.geom_size[g][2] *= tr[b]
        m.geom_rbound[g] *= max(ax[b], tr[b])
    for i in range(m.nsite):
        m.site_pos[i] *= stretch(m.site_bodyid[i])
    for j in range(m.njnt):
        m.jnt_pos[j] *= stretch(m.jnt_bodyid[j])
    mujoco.mj_setConst(m, mujoco.MjData(m))


def scale_to_subject(model: mujoco.MjModel, params) -> None:
    """The compiled finger scaled in place to the subject of `params` (hand.length_mm,
    segment lengths), after check_scalable; nothing to do for the default size."""
    check_scalable(params)
    if is_scaled(params):
        scale_model(model, segment_scales(params))


def check_scalable(params) -> None:
    """The fixed-tendon source has constant moment arms that cannot follow a size."""
    if is_scaled(params) and params.value("model.moment_arm_source") == "fixed":
        raise UserError("hand.length_mm / segment lengths: the fixed-tendon source has constant moment arms "
                        "that do not scale; use model.moment_arm_source = mujoco or analytic")
