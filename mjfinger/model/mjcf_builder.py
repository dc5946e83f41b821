"""Writes the MJCF finger (models/index_finger.xml and its fixed-tendon variant).

The model is generated, not hand-edited: segment data come from the parameters
file, tendon routing from models/routing.json (written by `mjfinger fit-tendons`).
Frames: every body's origin is at its proximal joint centre; x distal along the
bone, y radial, z dorsal. The `hand` body (metacarpal) is fixed to the world and
pitched by the palm elevation; mjfinger.model.finger re-orients it per experiment.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from mjfinger import JOINTS, TENDONS
from mjfinger.core.params import ParameterSet
from mjfinger.model.routing import JOINT_AXES, MP_HINGE_ORDERS, Crossing, joint_bodies, mp_hinge_order, paths, plane_to_body
from mjfinger.model.scaling import hand_scale, segment_length

# One colour per tendon, used in the model, the plots and the video.
TENDON_RGBA = {
    "TE": (0.55, 0.35, 0.75), "ES": (0.85, 0.45, 0.85), "RB": (0.95, 0.55, 0.20), "UB": (0.75, 0.60, 0.10),
    "FDS": (0.20, 0.45, 0.90), "FDP": (0.05, 0.20, 0.55), "EC": (0.85, 0.15, 0.15), "EI": (0.55, 0.05, 0.10),
    "RI": (0.15, 0.65, 0.30), "UI": (0.05, 0.45, 0.45), "LU": (0.55, 0.80, 0.20),
}

# Massless link between the two MP hinges: MuJoCo needs moving bodies to have
# mass and inertia above mjMINVAL (1e-15), so give it a negligible one.
LINK_MASS_KG = 1e-7
LINK_INERTIA_KGM2 = 1e-13


# Bone capsule radii [m] (estimates: half the shaft thickness of an adult index finger's bones;
# no reachable source gave them). The fit keeps the routes outside them (mjfinger.fitting.fit).
BONE_RADII = {"metacarpal": 0.0055, "proximal": 0.0048, "middle": 0.0040, "distal": 0.0034}


def bone_extent(segment: str, length: float) -> tuple[float, float]:
    """The x range [m] of a segment's bone capsule axis in its body frame (origin at its
    proximal joint centre; the metacarpal's frame has the MP there), length [m]: short of
    each joint (4 mm, the metacarpal's head 6 mm) so that the capsules leave the joints
    free, the distal phalanx's one radius short of its tip (estimates, as the radii)."""
    if segment == "metacarpal":
        return -length, -0.006
    return 0.004, length - (BONE_RADII[segment] if segment == "distal" else 0.004)


def _fmt(values) -> str:
    return " ".join(f"{float(v):.7g}" for v in np.atleast_1d(values))


def pad_geometry(params) -> tuple[np.ndarray, float, np.ndarray]:
    """The fingertip pulp in the distal body's frame, from model.pad.*: the sphere's
    centre [m] (3,), its radius [m], and the `fingertip` site [m] (3,) at its palmar
    surface. The one definition: the builder writes it, runs set it (mjfinger.dynamics.pipeline)."""
    x = params.value("model.pad.position_fraction") * segment_length(params, "distal")
    # the pulp's size scales with the subject's hand (hand.length_mm), not with a segment's length
    s = hand_scale(params)
    off, r = params.si("model.pad.palmar_offset_mm") * s, params.si("model.pad.radius_mm") * s
    return np.array([x, 0.0, -off]), float(r), np.array([x, 0.0, -(off + r)])


def com_position(params, segment: str) -> np.ndarray:
    """A segment's centre of mass in its body frame [m] (3,): model.com_fraction of its length."""
    return np.array([params.value(f"model.com_fraction.{segment}") * segment_length(params, segment), 0.0, 0.0])


def hand_quat(palm_elevation_rad: float) -> np.ndarray:
    """Orientation of the hand frame in the world: the metacarpal axis (x) pitched up
    by the palm elevation gamma above the horizontal, in the world xz plane (a
    rotation about world y by -gamma). Flexion then turns the finger downward."""
    return np.array([math.cos(-palm_elevation_rad / 2), 0.0, math.sin(-palm_elevation_rad / 2), 0.0])


def joint_centre(joint: str, lengths: dict[str, float]) -> np.ndarray:
    """Position [m] of `joint` in the frame of the body proximal to it."""
    if joint == "pip":
        return np.array([lengths["proximal"], 0.0, 0.0])
    if joint == "dip":
        return np.array([lengths["middle"], 0.0, 0.0])
    return np.zeros(3)


def build_finger_xml(params: ParameterSet, routing: dict[str, Crossing], *,
                     tendon_kind: str = "spatial", fixed_coef: dict[str, dict[str, float]] | None = None,
                     palm_elevation_deg: float | None = None, model_name: str = "index_finger") -> str:
    """The MJCF text of the finger.

    tendon_kind: 'spatial' (routed through sites and wrapping cylinders) or 'fixed'
    (each tendon a linear joint coupling; `fixed_coef[tendon][joint]` is the
    coefficient of MuJoCo's tendon length, i.e. minus the constant moment arm [m/rad]).
    """
    lengths = {s: params.si(f"segment.{s}.length") for s in ("metacarpal", "proximal", "middle", "distal")}
    gamma = math.radians(params.value("hand.palm_elevation_deg") if palm_elevation_deg is None else palm_elevation_deg)
    root = ET.Element("mujoco", model=model_name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    ET.SubElement(root, "option", timestep="0.0005", integrator="RK4", gravity=_fmt([0, 0, -params.si("hand.gravity_mps2")]))
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "joint", damping="0", armature="0", limited="true")
    bone = ET.SubElement(default, "default", {"class": "bone"})
    ET.SubElement(bone, "geom", type="capsule", contype="0", conaffinity="0", group="1", rgba="0.93 0.88 0.78 1", density="0")
    wrapc = ET.SubElement(default, "default", {"class": "wrap"})
    ET.SubElement(wrapc, "geom", type="cylinder", contype="0", conaffinity="0", group="3", rgba="0.4 0.6 0.9 0.25", density="0")
    sitec = ET.SubElement(default, "default", {"class": "route"})
    ET.SubElement(sitec, "site", size="0.0006", group="4", rgba="0.9 0.9 0.9 0.6")

    world = ET.SubElement(root, "worldbody")
    hand = ET.SubElement(world, "body", name="hand", pos="0 0 0", quat=_fmt(hand_quat(gamma)))
    meta_x0, meta_x1 = bone_extent("metacarpal", lengths["metacarpal"])
    ET.SubElement(hand, "geom", {"class": "bone", "name": "metacarpal_bone", "fromto": _fmt([meta_x0, 0, 0, meta_x1, 0, 0]), "size": _fmt(BONE_RADII["metacarpal"])})
    bodies = {"metacarpal": hand}
    rom = {j: params.si(f"range_deg.{j}") for j in JOINTS}

    # the MP hinges in the order of the routes' moment-arm data (mjfinger.model.routing.MP_HINGE_ORDERS)
    order = mp_hinge_order(params.value("model.moment_arm_data"))
    link_joint, proximal_joint = MP_HINGE_ORDERS[order]
    link = ET.SubElement(hand, "body", name="mp_link", pos="0 0 0")
    ET.SubElement(link, "inertial", pos="0 0 0", mass=f"{LINK_MASS_KG:g}", diaginertia=_fmt([LINK_INERTIA_KGM2] * 3))
    ET.SubElement(link, "joint", name=link_joint, type="hinge", axis=_fmt(JOINT_AXES[link_joint]), range=_fmt(rom[link_joint]))
    bodies["mp_link"] = link

    parent, pos = link, np.zeros(3)
    segment_joint = {"proximal": proximal_joint, "middle": "pip", "distal": "dip"}
    radii = BONE_RADII
    for seg, joint in segment_joint.items():
        L = lengths[seg]
        body = ET.SubElement(parent, "body", name=seg, pos=_fmt(pos))
        inertia = params.value(f"segment.{seg}.inertia")
        # COM along the segment: model.com_fraction (AMMR gives inertias, not COM offsets)
        ET.SubElement(body, "inertial", pos=_fmt(com_position(params, seg)), mass=f"{params.value(f'segment.{seg}.mass'):.6g}", diaginertia=_fmt(inertia))
        ET.SubElement(body, "joint", name=joint, type="hinge", axis=_fmt(JOINT_AXES[joint]), range=_fmt(rom[joint]))
        x0, x1 = bone_extent(seg, L)
        ET.SubElement(body, "geom", {"class": "bone", "name": f"{seg}_bone", "fromto": _fmt([x0, 0, 0, x1, 0, 0]), "size": _fmt(radii[seg])})
        bodies[seg] = body
        parent, pos = body, np.array([L, 0, 0])

    distal = bodies["distal"]
    # Fingertip pulp: a sphere on the palmar side of the distal phalanx, where the
    # pinch contact is made. Contact parameters are set per experiment (fixture pair).
    # (model.pad.*; runs set them again from their parameters, mjfinger.dynamics.pipeline)
    pad_pos, pad_r, tip_pos = pad_geometry(params)
    ET.SubElement(distal, "geom", name="fingertip_pad", type="sphere", size=_fmt([pad_r]), pos=_fmt(pad_pos),
                  contype="0", conaffinity="0", group="1", rgba="0.95 0.75 0.70 1", density="0")
    ET.SubElement(distal, "site", name="fingertip", pos=_fmt(tip_pos), size="0.001", rgba="1 0 0 1")

    tendon_el = ET.SubElement(root, "tendon")
    if tendon_kind == "spatial":
        _add_routing(bodies, routing, lengths, order)
        for t in TENDONS:
            rgba = _fmt(list(TENDON_RGBA[t]) + [1.0])
            sp = ET.SubElement(tendon_el, "spatial", name=t, width="0.0005", rgba=rgba)
            for cname in paths(order)[t]:
                c = routing[cname]
                ET.SubElement(sp, "site", site=f"{cname}-P")
                if c.wrap is not None:
                    ET.SubElement(sp, "geom", geom=f"{cname}-wrap", sidesite=f"{cname}-side")
                ET.SubElement(sp, "site", site=f"{cname}-D")
    elif tendon_kind == "fixed":
        if fixed_coef is None:
            raise ValueError("fixed_coef is required for tendon_kind='fixed'")
        for t in TENDONS:
            fx = ET.SubElement(tendon_el, "fixed", name=t)
            for j in JOINTS:
                if fixed_coef[t][j] != 0.0:
                    ET.SubElement(fx, "joint", joint=j, coef=f"{fixed_coef[t][j]:.9g}")
    else:
        raise ValueError(f"tendon_kind must be 'spatial' or 'fixed', not {tendon_kind!r}")

    act = ET.SubElement(root, "actuator")
    for t in TENDONS:
        # gear -1: a positive control of F newtons is a tension (pull) of F newtons
        ET.SubElement(act, "motor", name=t, tendon=t, gear="-1")

    ET.indent(root, space="  ")
    header = (
        "<!-- mjfinger index finger (Brook et al. 1995). GENERATED by `mjfinger fit-tendons` from\n"
        "     mjfinger/data/parameters.toml and models/routing.json; do not edit by hand.\n"
        "     Units: m, kg, s, rad. See models/README.md for how every number was obtained. -->\n"
    )
    return header + ET.tostring(root, encoding="unicode") + "\n"


def _add_routing(bodies: dict[str, ET.Element], routing: dict[str, Crossing], lengths: dict[str, float],
                 order: str) -> None:
    for name, c in routing.items():
        prox_name, dist_name = joint_bodies(order)[c.joint]
        centre = joint_centre(c.joint, lengths)
        p = plane_to_body(c.joint, c.P, c.axial, centre)
        d = plane_to_body(c.joint, c.D, c.axial, np.zeros(3))
        ET.SubElement(bodies[prox_name], "site", {"class": "route", "name": f"{name}-P", "pos": _fmt(p)})
        ET.SubElement(bodies[dist_name], "site", {"class": "route", "name": f"{name}-D", "pos": _fmt(d)})
        if c.wrap is not None:
            w = c.wrap
            body = bodies[prox_name] if w.body == "proximal" else bodies[dist_name]
            ctr = centre if w.body == "proximal" else np.zeros(3)
            axis = JOINT_AXES[c.joint]
            ET.SubElement(body, "geom", {"class": "wrap", "name": f"{name}-wrap",
                                         "pos": _fmt(plane_to_body(c.joint, w.center, c.axial, ctr)),
                                         "size": _fmt([w.radius, 0.003]), "zaxis": _fmt(axis)})
            ET.SubElement(body, "site", {"class": "route", "name": f"{name}-side",
                                         "pos": _fmt(plane_to_body(c.joint, w.side, c.axial, ctr))})
