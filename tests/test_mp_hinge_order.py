"""The order of the two MP hinges (mjfinger.model.routing.MP_HINGE_ORDERS): the Table 2
models put ab/adduction first (its axis held in the metacarpal), the evidence model puts
flexion first, as MyoHand does (its ab/adduction axis turns with the proximal phalanx).

Oracles: the axes and the fingertip Jacobian written from the rotation matrices by hand;
MuJoCo tendon lengths differenced at fixed steps (not its tendon Jacobian); MyoHand's own
arms about its own axis (mjfinger/data/moment_arms.toml, models/myohand_arms.py).
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjfinger import TENDON_INDEX
from mjfinger.core.params import load_defaults
from mjfinger.model import moment_arm_data
from mjfinger.model.finger import Finger, load_model
from mjfinger.model.mjcf_builder import build_finger_xml
from mjfinger.model.routing import MP_HINGE_ORDERS, ROUTING_FILES, load_routing, mp_hinge_order, paths

REPO = Path(__file__).resolve().parents[1]


def _rot_y(a: float) -> np.ndarray:
    """Rotation about +y by a (flexion: x -> (cos, 0, -sin))."""
    return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])


def _rot_z(a: float) -> np.ndarray:
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


@pytest.mark.parametrize("source,data", [("mujoco", "table2"), ("mujoco_measured", "measured"),
                                         ("mujoco_evidence", "evidence")])
def test_each_model_file_has_the_order_of_its_data(source, data):
    """The committed model files nest their MP hinges in the order of their moment-arm data,
    the routing JSON records it, and every tendon path crosses the two MP hinges in that
    order (proximal hinge first)."""
    m = load_model(source)
    body_of = {m.joint(j).name: m.body(m.jnt_bodyid[j]).name for j in range(m.njnt)}
    first, second = MP_HINGE_ORDERS[mp_hinge_order(data)]
    assert body_of[first] == "mp_link" and body_of[second] == "proximal"
    stored = json.loads(ROUTING_FILES[data].read_text())
    assert stored.get("mp_hinge_order", "adduction_first") == mp_hinge_order(data)
    for tendon, path in paths(mp_hinge_order(data)).items():
        mp = [c.split(".")[1] for c in path if c.split(".")[1].startswith("mp")]
        assert mp in ([], [first, second]), tendon


def test_the_builder_reproduces_the_committed_files():
    """build_finger_xml from the committed routing gives the committed MJCF of each data
    choice byte for byte: the order comes from the data, not from an edit of the file."""
    base = load_defaults()
    for data, name in (("table2", "index_finger"), ("evidence", "index_finger_evidence")):
        params = moment_arm_data.apply(base.with_overrides({"model.moment_arm_data": data}, origin="test"))
        text = build_finger_xml(params, load_routing(ROUTING_FILES[data]), tendon_kind="spatial", model_name=name)
        assert text == (REPO / "models" / f"{name}.xml").read_text(), data


@pytest.mark.parametrize("source", ["mujoco", "mujoco_evidence"])
def test_the_abduction_axis_and_the_tip_jacobian_follow_the_order(source):
    """At MP flexion phi and adduction theta: the ab/adduction axis in the hand frame is -z
    (held in the metacarpal) with ab/adduction first, R_y(phi) (-z) (turned with the
    phalanx) with flexion first; the flexion axis is y, or R_z(-theta) y. The fingertip's
    Jacobian column of each MP hinge is axis x (tip - MP centre), written from those
    rotations (1e-12 m/rad: round-off)."""
    finger = Finger(load_model(source))
    m, d = finger.model, finger.data
    flexion_first = m.body(m.joint("mp_flex").bodyid[0]).name == "mp_link"
    hand = d.xmat[m.body("hand").id].reshape(3, 3)
    for phi, theta in ((0.0, 0.0), (math.radians(90), 0.0), (math.radians(60), math.radians(15)),
                       (math.radians(30), math.radians(-20))):
        finger.set_posture(np.array([phi, theta, 0.4, 0.3]))
        z, y = np.array([0, 0, -1.0]), np.array([0, 1.0, 0])
        add_axis = _rot_y(phi) @ z if flexion_first else z
        flex_axis = y if flexion_first else _rot_z(-theta) @ y
        got = {j: hand.T @ d.xaxis[m.joint(j).id] for j in ("mp_add", "mp_flex")}
        assert np.allclose(got["mp_add"], add_axis, atol=1e-12) and np.allclose(got["mp_flex"], flex_axis, atol=1e-12)
        mujoco.mj_comPos(m, d)
        jacp = np.zeros((3, m.nv))
        tip = m.site("fingertip").id
        mujoco.mj_jacSite(m, d, jacp, None, tip)
        r = d.site_xpos[tip] - d.xanchor[m.joint("mp_flex").id]
        for j, axis in (("mp_add", add_axis), ("mp_flex", flex_axis)):
            expected = np.cross(hand @ axis, r)
            assert np.allclose(jacp[:, m.joint(j).dofadr[0]], expected, atol=1e-12), (source, j)


@pytest.mark.parametrize("source", ["mujoco", "mujoco_evidence"])
def test_each_mp_crossing_depends_on_its_own_hinge_only(source):
    """Under either order each tendon's arm about an MP hinge does not change with the other
    MP hinge (the excursions stay additive, as eqs. 4a-4k assume): central differences of
    MuJoCo's tendon lengths at MP flexion 0 and 80 deg, and at adduction -15 and 15 deg,
    agree to 1e-8 m/rad (the differences' round-off at a 1e-6 rad step)."""
    finger = Finger(load_model(source))
    h = 1e-6

    def arm(q, k):
        up, dn = q.copy(), q.copy()
        up[k] += h
        dn[k] -= h
        return -(finger.tendon_lengths(up) - finger.tendon_lengths(dn)) / (2 * h)

    for flex in (0.0, math.radians(80)):
        assert np.allclose(arm(np.array([0.0, 0.1, 0, 0]), 1), arm(np.array([flex, 0.1, 0, 0]), 1), atol=1e-8)
    for add in (math.radians(-15), math.radians(15)):
        assert np.allclose(arm(np.array([0.5, 0.0, 0, 0]), 0), arm(np.array([0.5, add, 0, 0]), 0), atol=1e-8)


def test_the_evidence_abduction_arms_follow_myohands_over_flexion():
    """The evidence model's MP ab/adduction arms against MyoHand's about the same axis, the
    one the model turns about (its order read from the model file): about MyoHand's own
    axis, which turns with the phalanx (moment_arms.toml mp_add_over_flexion), or about one
    held in the metacarpal (mp_add_flexed). For UI, LU, FDP and EI within 1.5 mm over MP
    0-90 deg: the fit tolerance (W max 1.0 mm) plus MyoHand's own change about its axis (at
    most 0.54 mm for these four; Table 2's form holds the arm over flexion). An evidence
    model with the ab/adduction hinge first fails this: about the metacarpal-held axis
    MyoHand's UI arm falls from 6.7 to 0.5 mm. Arms from differenced MuJoCo lengths."""
    myo = tomllib.loads((REPO / "mjfinger/data/moment_arms.toml").read_text())["myohand"]
    finger = Finger(load_model("mujoco_evidence"))
    m = finger.model
    flexion_first = m.body(m.joint("mp_flex").bodyid[0]).name == "mp_link"
    ref = myo["mp_add_over_flexion" if flexion_first else "mp_add_flexed"]
    h = 1e-6
    for i, deg in enumerate(ref["mp_flex_deg"]):
        q = np.array([math.radians(deg), 0.0, 0.0, 0.0])
        up, dn = q.copy(), q.copy()
        up[1] += h
        dn[1] -= h
        W = -(finger.tendon_lengths(up) - finger.tendon_lengths(dn)) / (2 * h) * 1e3  # mm, LU on its own path
        for t in ("UI", "LU", "FDP", "EI"):
            assert abs(W[TENDON_INDEX[t]] - ref[t][i]) < 1.5, (t, deg)
