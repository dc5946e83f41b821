"""Tendon routing: which joint crossings each tendon is made of, and their geometry.

Every tendon of the MJCF model is a chain of *crossings*. A crossing spans one
joint: a site in the body proximal to the joint, a site in the body distal to it,
and optionally a wrapping cylinder (axis parallel to the joint axis) with a side
site. Consecutive crossings of a tendon are joined by straight segments that lie in
one body, so their length is constant. Because the two MP hinges sit in separate
bodies (a near-massless link between them), each crossing's length depends on
exactly one joint, and the excursion of the whole tendon is the sum of its
crossings' excursions - the additivity the paper's eqs. (4a)-(4k) assume.

The order of the two MP hinges (MP_HINGE_ORDERS) is a reading: the paper names the MP
"a saddle joint capable of both flexion - extension and abduction - adduction motions"
and assumes "the coupling of the excursions due to adduction-abduction and
flexion-extension motions ... negligible", but not which axis turns with the other.
The Table 2 and measured models put the ab/adduction hinge first (its axis held in the
metacarpal, the link turned by it); the evidence model puts MP flexion first, as
MyoHand does (its ab/adduction axis turns with the proximal phalanx), because its
ab/adduction arms are MyoHand's about that axis (mjfinger.model.moment_arm_data).

Crossing geometry is stored in the joint's own plane: coordinates (u, v) in metres,
u along the bone (distal positive) and v across it (dorsal positive for flexion
joints, radial positive for MP ab/adduction), plus an axial offset along the joint
axis that only places the tendon visually (it does not change lengths).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from mjfinger import TENDONS
from mjfinger.core.assets import MODELS_DIR
from mjfinger.io.outdir import write_file_atomic

ROUTING_FILE = MODELS_DIR / "routing.json"
ROUTING_MEASURED_FILE = MODELS_DIR / "routing_measured.json"  # fitted to model.moment_arm_data = measured
ROUTING_FILES = {"table2": ROUTING_FILE, "measured": ROUTING_MEASURED_FILE,
                 "evidence": MODELS_DIR / "routing_evidence.json"}  # per model.moment_arm_data

# The two MP hinges, proximal one first: the first sits in the MP link (metacarpal ->
# link), the second in the proximal phalanx (link -> proximal). Per model.moment_arm_data.
MP_HINGE_ORDERS = {"adduction_first": ("mp_add", "mp_flex"), "flexion_first": ("mp_flex", "mp_add")}
MP_HINGE_ORDER_OF = {"table2": "adduction_first", "measured": "adduction_first", "evidence": "flexion_first"}


def mp_hinge_order(moment_arm_data: str) -> str:
    """The MP hinge order (a MP_HINGE_ORDERS key) of the model fitted to a model.moment_arm_data choice."""
    return MP_HINGE_ORDER_OF[moment_arm_data]


def joint_bodies(order: str = "adduction_first") -> dict[str, tuple[str, str]]:
    """joint -> (body proximal to it, body distal to it) under an MP hinge order."""
    first, second = MP_HINGE_ORDERS[order]
    return {first: ("metacarpal", "mp_link"), second: ("mp_link", "proximal"),
            "pip": ("proximal", "middle"), "dip": ("middle", "distal")}


# joint -> hinge axis in the bodies' frames (x distal, y radial, z dorsal).
# Flexion about +y turns the distal segment palmar (x -> -z); adduction about -z
# turns it ulnar (x -> -y), toward the middle finger of a right hand.
JOINT_AXES = {
    "mp_add": (0.0, 0.0, -1.0),
    "mp_flex": (0.0, 1.0, 0.0),
    "pip": (0.0, 1.0, 0.0),
    "dip": (0.0, 1.0, 0.0),
}

# The tendon paths, proximal to distal. Shared crossings are how the extensor
# mechanism couples tendons (eqs. 4h, 4i, 4j, 4k): UI continues into the ulnar band,
# LU into the radial band, EC and EI into the hood (fitted to the min of 4j-4k).
PATHS: dict[str, tuple[str, ...]] = {
    "TE": ("TE.dip",),
    "ES": ("ES.pip",),
    "RB": ("RB.pip", "RB.dip"),
    "UB": ("UB.pip", "UB.dip"),
    "FDS": ("FDS.mp_add", "FDS.mp_flex", "FDS.pip"),
    "FDP": ("FDP.mp_add", "FDP.mp_flex", "FDP.pip", "FDP.dip"),
    "EC": ("EC.mp_add", "EC.mp_flex", "hood.pip", "hood.dip"),
    "EI": ("EI.mp_add", "EI.mp_flex", "hood.pip", "hood.dip"),
    "RI": ("RI.mp_add", "RI.mp_flex"),
    "UI": ("UI.mp_add", "UI.mp_flex", "UB.pip", "UB.dip"),
    "LU": ("LU.mp_add", "LU.mp_flex", "RB.pip", "RB.dip"),
}  # (adduction first; `paths` gives them under either MP hinge order)


def paths(order: str = "adduction_first") -> dict[str, tuple[str, ...]]:
    """The tendon paths, proximal to distal, under an MP hinge order: a tendon's two MP
    crossings in the order of the hinges they span."""
    first = MP_HINGE_ORDERS[order][0]
    mp_rank = lambda c: (0 if crossing_joint(c) == first else 1) if crossing_joint(c).startswith("mp") else 2
    return {t: tuple(sorted(p, key=mp_rank)) for t, p in PATHS.items()}  # sorted is stable: pip before dip

# Axial placement [m] of each crossing (along the joint axis): y (radial +) for the
# flexion joints, z (dorsal +) for MP ab/adduction. Chosen from the anatomy so the
# tendons are drawn where they run; lengths do not depend on it.
AXIAL = {
    "TE.dip": 0.0, "ES.pip": 0.0, "hood.pip": 0.0012, "hood.dip": 0.0012,
    "RB.pip": 0.0035, "RB.dip": 0.0025, "UB.pip": -0.0035, "UB.dip": -0.0025,
    "FDS.mp_add": -0.009, "FDS.mp_flex": 0.001, "FDS.pip": 0.001,
    "FDP.mp_add": -0.008, "FDP.mp_flex": -0.001, "FDP.pip": -0.001, "FDP.dip": 0.0,
    "EC.mp_add": 0.009, "EC.mp_flex": 0.0008, "EI.mp_add": 0.0095, "EI.mp_flex": -0.0012,
    "RI.mp_add": -0.002, "RI.mp_flex": 0.007, "UI.mp_add": -0.003, "UI.mp_flex": -0.007,
    "LU.mp_add": -0.006, "LU.mp_flex": 0.005,
}


def crossing_joint(name: str) -> str:
    """The joint of a crossing name 'TENDON.joint' ('FDP.mp_flex' -> 'mp_flex')."""
    return name.split(".", 1)[1]


def crossing_names() -> list[str]:
    """Every distinct crossing, in first-use order."""
    seen: dict[str, None] = {}
    for t in TENDONS:
        for c in PATHS[t]:
            seen.setdefault(c, None)
    return list(seen)


@dataclasses.dataclass
class Wrap:
    """A wrapping cylinder on the joint axis plane. Coordinates (u, v) [m] in the frame
    of `body` ('proximal' or 'distal' side of the joint), relative to the joint centre."""

    body: str
    center: tuple[float, float]
    radius: float
    side: tuple[float, float]

    def to_json(self) -> dict[str, Any]:
        """The wrap as routing.json holds it: body, center [m], radius [m], side [m]."""
        return {"body": self.body, "center": list(self.center), "radius": self.radius, "side": list(self.side)}


@dataclasses.dataclass
class Crossing:
    """Geometry of one crossing: P in the proximal body, D in the distal body, (u, v) [m]
    relative to the joint centre; `axial` [m] along the joint axis."""

    name: str
    P: tuple[float, float]
    D: tuple[float, float]
    axial: float
    wrap: Wrap | None = None
    note: str = ""

    @property
    def joint(self) -> str:
        """The joint the crossing spans (the second part of its name)."""
        return crossing_joint(self.name)

    def to_json(self) -> dict[str, Any]:
        """The crossing as routing.json holds it: joint, P, D [m], axial [m], wrap, note (the name is its key)."""
        return {
            "joint": self.joint, "P": list(self.P), "D": list(self.D), "axial": self.axial,
            "wrap": self.wrap.to_json() if self.wrap else None, "note": self.note,
        }

    @classmethod
    def from_json(cls, name: str, d: dict[str, Any]) -> Crossing:
        """The crossing `name` from its routing.json entry d (the form to_json writes)."""
        w = d.get("wrap")
        return cls(
            name=name, P=tuple(d["P"]), D=tuple(d["D"]), axial=float(d["axial"]),
            wrap=Wrap(w["body"], tuple(w["center"]), float(w["radius"]), tuple(w["side"])) if w else None,
            note=d.get("note", ""),
        )


def plane_to_body(joint: str, uv: tuple[float, float], axial: float, centre: np.ndarray) -> np.ndarray:
    """Body-frame position [m] of plane point (u, v) with axial offset, for `joint`."""
    u, v = uv
    if joint == "mp_add":
        return centre + np.array([u, v, axial])
    return centre + np.array([u, axial, v])


def save_routing(crossings: dict[str, Crossing], report: dict[str, Any], path: Path = ROUTING_FILE,
                 order: str = "adduction_first") -> None:
    """Write the routing file at `path` atomically: the crossings, the MP hinge order and the tendons' paths under it, and
    the fit report."""
    data = {
        "comment": "Tendon routing fitted by `mjfinger fit-tendons` (mjfinger/fitting/fit.py); metres, joint-plane coordinates (see mjfinger/model/routing.py).",
        "mp_hinge_order": order,
        "crossings": {n: c.to_json() for n, c in crossings.items()},
        "paths": {t: list(p) for t, p in paths(order).items()},
        "fit_report": report,
    }
    write_file_atomic(path, json.dumps(data, indent=1) + "\n")


def load_routing(path: Path = ROUTING_FILE) -> dict[str, Crossing]:
    """The crossings of a routing file (default models/routing.json): name -> Crossing."""
    data = json.loads(Path(path).read_text())
    return {n: Crossing.from_json(n, d) for n, d in data["crossings"].items()}
