"""Passive joint structures (mjfinger.model.passive): the curve, the moment each stage
uses against the formula written out here, the energy, a posture held by passive moments
alone, replay and capability with them, and the keys' refusals."""

import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from mjfinger import JOINTS
from mjfinger.config.experiment import load_experiment
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.analysis_model import build_analysis_finger, static_finger
from mjfinger.model.passive import PassiveCurve, passive_curves, passive_tendon_ids

ON = {"model.joint.passive": "exponential"}


def _by_hand(q: float, lower: float, upper: float, k: float, b: float) -> float:
    """The exponential beyond the neutral zone, written from the definition (module doc)."""
    if q < lower:
        return k / b * (np.exp(b * (lower - q)) - 1.0)
    if q > upper:
        return -k / b * (np.exp(b * (q - upper)) - 1.0)
    return 0.0


def test_the_springs_meet_the_exponential_at_the_knots_and_stay_close_between():
    """The dead-band springs' sum equals the exponential at every knot (1e-12 N m), lies on
    the chord between knots (a convex curve: never below it in magnitude), and stays within
    the interpolation bound h^2 / 8 max|M''| (h the knot spacing, M'' = k b exp(b x));
    inside the zone, no moment."""
    c = PassiveCurve("pip", np.radians(10), np.radians(40), 0.02, 4.0, (0.0, np.radians(100)), 16)
    for sign, edge, limit in ((1, c.lower, c.range_rad[0]), (-1, c.upper, c.range_rad[1])):
        depth = sign * (edge - limit)
        knots = edge - sign * np.linspace(0, depth, c.knots + 1)
        np.testing.assert_allclose(c.model_moment(knots), [_by_hand(q, c.lower, c.upper, c.k, c.b) for q in knots],
                                   atol=1e-12)
        q = np.linspace(limit, edge, 801)
        exact = np.array([_by_hand(x, c.lower, c.upper, c.k, c.b) for x in q])
        assert np.all(np.abs(c.model_moment(q)) >= np.abs(exact) - 1e-12)
        h = depth / c.knots
        bound = h ** 2 / 8 * c.k * c.b * np.exp(c.b * depth)
        assert np.max(np.abs(c.model_moment(q) - exact)) <= bound
    assert np.all(c.model_moment(np.radians([10, 25, 40])) == 0.0)
    assert all(k > 0 for _, _, k in c.springs())  # a convex side: every change of slope a positive stiffness


def test_the_default_curves_keep_within_two_percent():
    """With the default 16 knots, every joint's springs keep within 2% of the exponential's
    largest moment over its range (the claim parameters.toml makes)."""
    params = load_experiment("pinch", ON).params
    for j, c in passive_curves(params).items():
        q = np.linspace(*c.range_rad, 2001)
        exact = c.moment(q)
        assert np.max(np.abs(c.model_moment(q) - exact)) <= 0.02 * np.max(np.abs(exact)), j


@pytest.fixture(scope="module")
def run_finger():
    params = load_experiment("pinch", ON).params
    return params, build_analysis_finger(params, 1e-3)


def test_mujocos_passive_moments_are_the_formula(run_finger):
    """The run model's qfrc_passive (MuJoCo's dead-band tendon springs) at 50 random
    postures within the ranges equals the springs' sum written out per joint (1e-12 N m),
    and MuJoCo's potential energy falls along it: -dE/dq = qfrc_passive (central
    difference, 1e-6 N m)."""
    params, finger = run_finger
    m, d = finger.model, finger.data
    curves = passive_curves(params)
    assert len(passive_tendon_ids(m)) == sum(len(c.springs()) for c in curves.values()) > 0
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    m.opt.gravity[:] = 0.0
    rng = np.random.default_rng(1)
    lo, hi = (np.array([curves[j].range_rad[i] for j in JOINTS]) for i in (0, 1))
    dof = finger.dofadr
    for q in rng.uniform(lo, hi, (50, 4)):
        finger.set_posture(q)
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        expect = [float(curves[j].model_moment(q[i])) for i, j in enumerate(JOINTS)]
        np.testing.assert_allclose(d.qfrc_passive[dof], expect, atol=1e-12)
        for i in range(4):
            e = []
            for h in (1e-6, -1e-6):
                finger.set_posture(q + h * np.eye(4)[i])
                mujoco.mj_forward(m, d)
                e.append(float(d.energy[0]))
            np.testing.assert_allclose(-(e[0] - e[1]) / 2e-6, expect[i], atol=1e-6)


def test_a_posture_held_by_passive_moments_alone_needs_no_muscle(tmp_path):
    """At the posture where the passive moments balance gravity (found here by a root
    search on MuJoCo's own gravity and passive moments), a held trial needs no tendon
    force: every force under 1e-6 N (K = 0: no band elasticity to balance)."""
    from scipy.optimize import fsolve

    from mjfinger.api import run

    sets = {**ON, "model.K_N_per_m": "0"}
    params = load_experiment("pinch", sets).params
    finger = build_analysis_finger(params, 1e-3)
    m, d = finger.model, finger.data

    def net(q):
        finger.set_posture(q)
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        return (d.qfrc_passive - d.qfrc_bias)[finger.dofadr]  # passive minus gravity: 0 when held

    q_held = fsolve(net, np.radians([20.0, 0.0, 30.0, 15.0]), xtol=1e-14)
    assert np.max(np.abs(net(q_held))) < 1e-12 and np.max(np.abs(q_held - np.radians([20, 0, 30, 15]))) > 1e-4
    trial = tmp_path / "held.csv"
    rows = "\n".join(f"{t:.3f}," + ",".join(f"{x:.12f}" for x in np.degrees(q_held)) for t in np.arange(0, 0.051, 0.001))
    trial.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n" + rows + "\n")
    r = run(str(trial), set=sets)
    assert max(float(np.max(np.abs(f))) for f in r.forces.values()) < 1e-6
    assert max(float(np.max(np.abs(tau))) for tau in r.moments.values()) < 1e-9  # the tendons carry nothing


def test_a_passive_run_replays_with_the_forces_doing_the_work(tmp_path):
    """Replay steps MuJoCo with the same passive springs the inverse dynamics subtracted:
    the pinch with the curves replays as the plain pinch does (tests/test_replay.py), the
    feedback below a millionth of the joint moments."""
    from mjfinger.dynamics.pipeline import run_pipeline
    from mjfinger.dynamics.replay import replay
    from mjfinger.output.results import write_results

    out = tmp_path / "p"
    summary = write_results(run_pipeline(load_experiment("pinch", ON)), out, video=False)
    assert summary["passive_moments_max_Nm"] > 0.01  # the pinch's end posture is past the relaxed one
    r = replay(out, feedback_hz=60.0)
    assert r.metrics["rms_deg"] < 0.1 and r.metrics["feedback_max_relative"] < 1e-6


def test_capability_counts_the_passive_moments(tmp_path):
    """The largest force along each direction with the curves: its tendon forces and the
    passive moments (from the formula, not from the LP) hold the fingertip force,
    W^T F + M_p = J^T f, to 1e-8 N m."""
    from mjfinger.dynamics.capability import CapabilityProblem

    params = load_experiment("pinch", ON).params
    q = np.radians([45.0, 5.0, 60.0, 10.0])
    prob = CapabilityProblem(params, q)
    curves = passive_curves(params)
    m_p = np.array([float(curves[j].model_moment(q[i])) for i, j in enumerate(JOINTS)])
    assert np.max(np.abs(m_p)) > 0.01
    for name, d in prob.anatomical_directions().items():
        r = prob.max_along(d)
        np.testing.assert_allclose(prob.W.T @ r.tendon_forces_N + m_p, prob.J.T @ r.force_N, atol=1e-8, err_msg=name)


def test_a_passive_key_without_the_curves_is_refused(tmp_path):
    p = subprocess.run([sys.executable, "-m", "mjfinger", "run", "pinch", "--out", str(tmp_path / "o"), "--no-video",
                        "--set", "model.joint.passive_stiffness_Nm_per_rad.pip=0.05"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 2 and "model.joint.passive = none" in p.stderr.strip().splitlines()[-1], p.stderr
    assert not (tmp_path / "o" / "frames.csv").exists()


def test_a_neutral_zone_upside_down_is_refused(tmp_path):
    p = subprocess.run([sys.executable, "-m", "mjfinger", "run", "pinch", "--out", str(tmp_path / "o"), "--no-video",
                        "--set", "model.joint.passive=exponential", "--set", "model.joint.passive_lower_deg.pip=50"],
                       capture_output=True, text=True, timeout=300)
    last = p.stderr.strip().splitlines()[-1]
    assert p.returncode == 2 and last.startswith("error:") and "expected lower <= upper" in last, p.stderr
    assert not (tmp_path / "o" / "frames.csv").exists()


def test_the_paper_reading_has_no_passive_structures():
    """The default (the paper's model) adds nothing: no passive tendons in either model."""
    params = load_defaults()
    assert params.value("model.joint.passive") == "none" and passive_curves(params) == {}
    assert passive_tendon_ids(static_finger(params).model) == []


def test_a_summary_of_a_passive_run_says_so(tmp_path):
    from mjfinger.api import run

    run("pinch", set={**ON, "trajectory.duration_s": "0.3"}, out=tmp_path / "r")
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["parameters"]["model.joint.passive"]["value"] == "exponential"
    assert s["passive_moments_max_Nm"] > 0


def test_a_one_sided_band_element_does_not_push():
    """model.band_elasticity = one_sided: eps replaced by min(eps, 0) (by hand here), and a
    run where every eps is slack (the flipped reading: the pinch's literal eps are all < 0)
    is the run without the elasticity (K = 0), force for force (1e-9 N); where every eps is
    stretched (the literal reading) it is the two-sided run, bitwise."""
    from mjfinger.dynamics.pipeline import run_pipeline
    from mjfinger.model.readings import band_epsilons

    E = np.random.default_rng(2).normal(0, 1e-3, (20, 11))
    np.testing.assert_array_equal(band_epsilons(E, "literal", one_sided=True), np.minimum(band_epsilons(E, "literal"), 0))

    def forces(sets):
        return run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.3", **sets})).F

    literal = forces({})
    assert np.all(run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.3"})).eps < 0)
    np.testing.assert_array_equal(forces({"model.band_elasticity": "one_sided"}), literal)
    slack = forces({"model.band_elasticity": "one_sided", "model.epsilon_reading": "flipped"})
    np.testing.assert_allclose(slack, forces({"model.epsilon_reading": "flipped", "model.K_N_per_m": "0"}), atol=1e-9)
    assert np.max(np.abs(slack - forces({"model.epsilon_reading": "flipped"}))) > 0.1  # and it did something


LIG = {"model.joint.collateral": "ligaments"}


@pytest.fixture(scope="module")
def ligament_finger():
    from mjfinger.model.passive import ligament_ids

    params = load_experiment("pinch", LIG).params
    finger = build_analysis_finger(params, 1e-3)
    finger.model.opt.gravity[:] = 0.0
    return params, finger, ligament_ids(finger.model)


def _passive(finger, q):
    finger.set_posture(q)
    finger.data.qvel[:] = 0.0
    mujoco.mj_forward(finger.model, finger.data)
    return finger.data.qfrc_passive[finger.dofadr].copy()


def test_the_collateral_ligaments_stiffen_ab_adduction_as_the_mp_flexes(ligament_finger):
    """Slack in extension, taut in flexion: the MP ab/adduction stiffness (a central
    difference of MuJoCo's passive moment, +-2 deg) is 0 up to 30 deg of MP flexion (slack below
    the taut flexion, 40 deg) and grows from 40 to 50 deg, where it is over 0.1 N m/rad; the
    ligament lengthens over 0-90 deg."""
    params, finger, ids = ligament_finger
    assert len(ids) == 2
    h = np.radians(2.0)

    def k_add(flex_deg):
        q = np.radians([flex_deg, 0.0, 0.0, 0.0])
        return -(_passive(finger, q + [0, h, 0, 0])[1] - _passive(finger, q - [0, h, 0, 0])[1]) / (2 * h)

    k = {f: k_add(f) for f in (0, 10, 20, 30, 40, 50)}
    assert k[0] == k[10] == k[20] == k[30] == 0.0
    assert 0.0 < k[40] < k[50] and k[50] > 0.1
    lengths = []
    for f in np.arange(0, 91, 10):
        _passive(finger, np.radians([f, 0, 0, 0]))
        lengths.append(finger.data.ten_length[ids[0]])
    assert np.all(np.diff(lengths) > 0)


def test_the_ligament_moments_are_the_springs_pull_along_their_own_length(ligament_finger):
    """At 30 random postures: MuJoCo's passive moments equal -T dL/dq with L the distance
    between each ligament's two sites (from their world positions), T = k max(L - slack, 0)
    and dL/dq by central differences (1e-7 N m: the difference's error)."""
    params, finger, ids = ligament_finger
    m, d = finger.model, finger.data
    k = float(params.si("model.joint.ligament.stiffness_N_per_m"))
    rng = np.random.default_rng(5)
    sites = [[m.site(f"{m.tendon(t).name}-{e}").id for e in ("origin", "insertion")] for t in ids]

    def lengths(q):
        finger.set_posture(q)
        return np.array([np.linalg.norm(d.site_xpos[a] - d.site_xpos[b]) for a, b in sites])

    slack = m.tendon_lengthspring[ids, 1]
    taut = 0
    for q in rng.uniform(np.radians([0, -20, 0, 0]), np.radians([90, 20, 100, 90]), (30, 4)):
        L = lengths(q)
        T = k * np.maximum(L - slack, 0.0)
        dL = np.array([(lengths(q + 1e-6 * e) - lengths(q - 1e-6 * e)) / 2e-6 for e in np.eye(4)])  # (4, 2)
        np.testing.assert_allclose(_passive(finger, q), -dL @ T, atol=1e-7)
        taut += int(np.any(T > 0))
    assert taut >= 10  # the check meets taut ligaments


def test_a_ligament_key_without_the_ligaments_is_refused(tmp_path):
    p = subprocess.run([sys.executable, "-m", "mjfinger", "run", "pinch", "--out", str(tmp_path / "o"), "--no-video",
                        "--set", "model.joint.ligament.stiffness_N_per_m=30000"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 2 and "model.joint.collateral = none" in p.stderr.strip().splitlines()[-1], p.stderr
