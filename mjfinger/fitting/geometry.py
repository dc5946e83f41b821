"""The geometry the fit and the anatomy checks share: the soft-tissue envelope about
each joint, the bone capsules and their depths, in metres (SI)."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from mjfinger.core.params import ParameterSet
from mjfinger.model.mjcf_builder import BONE_RADII, bone_extent
from mjfinger.model.routing import MP_HINGE_ORDERS

MIN_CLEARANCE_M = 1.0e-3  # sites at least this far outside a wrapping cylinder


# Soft-tissue envelope [m]: (u, v) boxes for the proximal site P and distal site D of a
# crossing at each joint, relative to the joint centre; also bounds the cylinder centre.
# Within 15 mm of the bone axis at the MP (UI's 18.8 mm arm needs most of it), 10 mm at
# the PIP and 7 mm at the DIP, and at least 2 mm away from the joint along the bone.
ENVELOPE = {
    "mp_add": {"P": ((-0.030, -0.004), (-0.015, 0.015)), "D": ((-0.010, 0.010), (-0.015, 0.015))},
    "mp_flex": {"P": ((-0.015, -0.002), (-0.015, 0.015)), "D": ((0.002, 0.025), (-0.015, 0.015))},
    "pip": {"P": ((-0.020, -0.002), (-0.010, 0.010)), "D": ((0.002, 0.018), (-0.010, 0.010))},
    "dip": {"P": ((-0.015, -0.002), (-0.007, 0.007)), "D": ((0.002, 0.012), (-0.007, 0.007))},
}


# Under MP flexion first (the evidence model, mjfinger.model.routing.MP_HINGE_ORDERS) the
# MP link turns with flexion: the flexion crossing runs from the metacarpal into the link
# and ends just distal of the joint (its site in the link does not turn with
# ab/adduction, so it stays within 12 mm of the joint), and the ab/adduction crossing
# runs from there, over the base of the proximal phalanx, into the proximal phalanx.
# (u, v) boxes [m], the fit's search bounds: estimates, as ENVELOPE's are, from the same
# soft-tissue extents (15 mm of the bone axis at the MP).
ENVELOPE_FLEXION_FIRST = {
    "mp_flex": {"P": ((-0.015, -0.002), (-0.015, 0.015)), "D": ((0.002, 0.012), (-0.015, 0.015))},
    "mp_add": {"P": ((-0.004, 0.012), (-0.015, 0.015)), "D": ((0.004, 0.030), (-0.015, 0.015))},
}


def envelope(order: str = "adduction_first") -> dict:
    """The (u, v) site boxes [m] of every joint's crossings under an MP hinge order."""
    return ENVELOPE if order == "adduction_first" else {**ENVELOPE, **ENVELOPE_FLEXION_FIRST}


CYL_CENTRE_BOX = ((-0.012, 0.012), (-0.014, 0.014))


CYL_RADIUS = (0.001, 0.015)


SEGMENT_SAMPLES = 4  # interior points per straight path segment the anatomical fit keeps out of the bones


BONE_CLEARANCE_M = 0.5e-3  # path points (other than a tendon's ends) at least this far outside a bone


# Crossings whose Table-2 target cannot be met inside the envelope: UI's MP arm is 18.8 mm
# at 0 deg (models/README.md); they keep the wide boxes of ENVELOPE.
ENVELOPE_EXEMPT = {"UI.mp_flex"}


@dataclasses.dataclass(frozen=True)
class JointAnatomy:
    """The bones and the soft-tissue envelope on each side of a joint, in joint-centred
    body coordinates (x along the bone): bone = (x0, x1, radius) [m], envelope radius [m].
    The two MP hinges sit in separate bodies, so the mp_link side of an MP crossing also
    meets a bone that turns with the other MP hinge: `*_moving` are that bone's capsules
    (end point, end point, radius) over the other hinge's range of motion.
    `*_envelope_caps`: the envelope capsule of each side, one per pose of the other MP
    hinge (one capsule where nothing else moves): the soft tissue is their union, as in
    mjfinger.fitting.anatomy's check."""

    prox_bone: tuple[float, float, float]
    dist_bone: tuple[float, float, float]
    prox_envelope: float
    dist_envelope: float
    prox_moving: tuple = ()
    dist_moving: tuple = ()
    prox_envelope_caps: tuple = ()
    dist_envelope_caps: tuple = ()


def joint_anatomy(params: ParameterSet, order: str = "adduction_first") -> dict[str, JointAnatomy]:
    """Per joint, from the segment lengths, the model's bone capsules (mjcf_builder) and
    anatomy.envelope_radius_mm, under an MP hinge order (mjfinger.model.routing)."""
    L = {s: params.si(f"segment.{s}.length") for s in ("metacarpal", "proximal", "middle", "distal")}
    env = {s: params.si(f"anatomy.envelope_radius_mm.{s}") for s in L}
    meta, prox, mid, dist = ((*bone_extent(s, L[s]), BONE_RADII[s]) for s in L)
    back = lambda b, length: (b[0] - length, b[1] - length, b[2])  # a distal-side bone seen from its far joint
    ends = lambda b, d: (b[0] * d, b[1] * d, b[2])
    o = np.zeros(3)
    cap = lambda direction, length, R: (o, direction * length, R)  # a segment's envelope from its joint
    x = np.array([1.0, 0.0, 0.0])
    flex = np.linspace(*params.si("range_deg.mp_flex"), 7)
    add = np.linspace(*params.si("range_deg.mp_add"), 7)
    # directions of the bone axis x turned by MP flexion about +y (x -> (cos, 0, -sin)) and by
    # MP adduction about -z (x -> (cos, -sin, 0)); a body seen from the link turns the other way
    flexed_dirs = [np.array([math.cos(a), 0.0, -math.sin(a)]) for a in flex]
    added_dirs = [np.array([math.cos(a), -math.sin(a), 0.0]) for a in add]
    unflexed_dirs = [np.array([math.cos(a), 0.0, math.sin(a)]) for a in flex]
    unadded_dirs = [np.array([math.cos(a), math.sin(a), 0.0]) for a in add]
    meta_env = cap(-x, L["metacarpal"], env["metacarpal"])
    prox_env = cap(x, L["proximal"], env["proximal"])
    # in the MP link, which the first MP hinge turns: the proximal phalanx turned by the
    # second hinge, and the metacarpal seen turned back by the first
    first, second = MP_HINGE_ORDERS[order]
    turned = {"mp_flex": flexed_dirs, "mp_add": added_dirs}[second]
    seen_back = {"mp_flex": unflexed_dirs, "mp_add": unadded_dirs}[first]
    mp = {first: JointAnatomy(meta, prox, env["metacarpal"], env["proximal"],
                              dist_moving=tuple(ends(prox, d) for d in turned), prox_envelope_caps=(meta_env,),
                              dist_envelope_caps=tuple(cap(d, L["proximal"], env["proximal"]) for d in turned)),
          second: JointAnatomy(meta, prox, env["metacarpal"], env["proximal"],
                               prox_moving=tuple(ends(meta, d) for d in seen_back),
                               prox_envelope_caps=tuple(cap(-d, L["metacarpal"], env["metacarpal"]) for d in seen_back),
                               dist_envelope_caps=(prox_env,))}
    return {
        **mp,
        "pip": JointAnatomy(back(prox, L["proximal"]), mid, env["proximal"], env["middle"],
                            prox_envelope_caps=(cap(-x, L["proximal"], env["proximal"]),),
                            dist_envelope_caps=(cap(x, L["middle"], env["middle"]),)),
        "dip": JointAnatomy(back(mid, L["middle"]), dist, env["middle"], env["distal"],
                            prox_envelope_caps=(cap(-x, L["middle"], env["middle"]),),
                            dist_envelope_caps=(cap(x, L["distal"], env["distal"]),)),
    }


def _envelope_excess(tp: np.ndarray, td: np.ndarray, anatomy: JointAnatomy) -> float:
    """How far [m] the worst of points tp (proximal frame) / td (the same points in the
    distal frame at their angle) lies outside the union of the two sides' envelope
    capsules, at the worst pose of the other MP hinge."""
    poses = itertools.product(anatomy.prox_envelope_caps, anatomy.dist_envelope_caps)  # one side moves, at most
    return float(max(np.max(np.minimum(capsule_distance(tp, *a), capsule_distance(td, *b))) for a, b in poses))


def _capsule_depth(points: np.ndarray, capsule) -> np.ndarray:
    """How far [m] (N,) points (N, 3) lie inside a capsule (end point (3,), end point (3,),
    radius), plus the clearance (<= 0: clear of it)."""
    return BONE_CLEARANCE_M - capsule_distance(points, *capsule)


def _bone_depth(points: np.ndarray, bone: tuple[float, float, float]) -> np.ndarray:
    """_capsule_depth of a bone x0..x1 along x, radius r, in joint-centred body coordinates."""
    x0, x1, r = bone
    return _capsule_depth(points, (np.array([x0, 0.0, 0.0]), np.array([x1, 0.0, 0.0]), r))


def _depth(points: np.ndarray, bone, moving) -> float:
    """The deepest of points inside the side's bone or any of its moving capsules [m]."""
    if not len(points):
        return 0.0
    return float(max([np.max(_bone_depth(points, bone))] + [np.max(_capsule_depth(points, c)) for c in moving]))


def _side_point(center, radius, psi):
    return (center[0] + (radius + 0.002) * math.cos(psi), center[1] + (radius + 0.002) * math.sin(psi))


def capsule_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, r: float) -> np.ndarray:
    """Signed distance [m] (N,) of points p (N, 3) from the capsule of axis a-b, radius r
    (negative inside)."""
    ab = b - a
    t = np.clip((p - a) @ ab / max(float(ab @ ab), 1e-18), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1) - r


def retreat(x: np.ndarray) -> float:
    """How far [same unit] a sequence of positions x (N,) steps back from the furthest
    point reached before (0 for a sequence that never decreases)."""
    return float(np.max(np.maximum.accumulate(x) - x)) if len(x) else 0.0
