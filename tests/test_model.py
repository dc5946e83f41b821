"""The MJCF finger: compiles, simulates cleanly, is fully named, and its tendons
reproduce the excursion model within the documented tolerances."""

import math
import re

import mujoco
import numpy as np
import pytest

from mjfinger import JOINTS, TENDONS
from mjfinger.core.params import load_defaults
from mjfinger.fitting.report import E_RMS_TOL_MM, HOOD_PAIRS, W_MAX_TOL_MM, W_RMS_TOL_MM, fit_report, verdict
from mjfinger.model.excursion import ExcursionModel, range_of_motion
from mjfinger.model.finger import Finger
from mjfinger.model.routing import MODELS_DIR, load_routing

PARAMS = load_defaults()


@pytest.fixture(scope="module", params=["mujoco", "fixed"])
def finger(request):
    return Finger.load(request.param)


def test_simulates_under_random_tensions_without_warnings(finger):
    m, d = finger.model, finger.data
    mujoco.mj_resetData(m, d)
    d.qpos[finger.qadr] = np.radians([30, 0, 40, 20])
    rng = np.random.default_rng(0)
    for step in range(int(1.0 / m.opt.timestep)):
        if step % 20 == 0:
            d.ctrl[finger.actuator_ids] = rng.uniform(0, 2.0, len(TENDONS))
        mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos))
    assert all(w.number == 0 for w in d.warning), [(i, w.number) for i, w in enumerate(d.warning) if w.number]


def test_everything_is_named(finger):
    m = finger.model
    for objtype, count in [(mujoco.mjtObj.mjOBJ_BODY, m.nbody), (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
                           (mujoco.mjtObj.mjOBJ_SITE, m.nsite), (mujoco.mjtObj.mjOBJ_TENDON, m.ntendon),
                           (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu)]:
        for i in range(1 if objtype == mujoco.mjtObj.mjOBJ_BODY else 0, count):  # body 0 is the world
            assert mujoco.mj_id2name(m, objtype, i), (objtype, i)
    assert [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_TENDON, i) for i in range(m.ntendon)] == list(TENDONS)
    assert [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(m.nu)] == list(TENDONS)


def test_moment_arms_are_minus_length_derivative(finger):
    """MuJoCo's tendon Jacobian against central differences of its tendon lengths."""
    rng = np.random.default_rng(1)
    rom = range_of_motion(PARAMS)
    lo = np.array([rom[j][0] for j in JOINTS]) + 0.01
    hi = np.array([rom[j][1] for j in JOINTS]) - 0.01
    h = 1e-6
    for q in lo + (hi - lo) * rng.random((40, 4)):
        _, W = finger.excursions_and_moment_arms(q, lu_origin="fixed")
        W_fd = np.zeros((len(TENDONS), 4))
        for k in range(4):
            dq = np.zeros(4)
            dq[k] = h
            W_fd[:, k] = -(finger.tendon_lengths(q + dq) - finger.tendon_lengths(q - dq)) / (2 * h)
        # FD rounding ~ eps * L / h = 2e-16 * 0.1 / 1e-6 = 2e-11 m/rad; 1e-8 m/rad = 1e-5 mm
        np.testing.assert_allclose(W[0], W_fd, rtol=0, atol=1e-8)


def test_actuator_control_is_tension():
    """A control of F newtons pulls with F newtons: qfrc_actuator = W^T F."""
    finger = Finger.load("mujoco")
    m, d = finger.model, finger.data
    q = np.radians([40, 5, 50, 20])
    d.qpos[finger.qadr] = q
    F = np.linspace(1, 3, len(TENDONS))
    d.ctrl[finger.actuator_ids] = F
    mujoco.mj_forward(m, d)
    _, W = finger.excursions_and_moment_arms(q, lu_origin="fixed")
    np.testing.assert_allclose(d.qfrc_actuator[finger.dofadr], W[0].T @ F, rtol=1e-10, atol=1e-12)


def test_masses_and_lengths_equal_the_parameter_file():
    finger = Finger.load("mujoco")
    m = finger.model
    bid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)
    for seg in ("proximal", "middle", "distal"):
        assert m.body_mass[bid(seg)] == pytest.approx(PARAMS.value(f"segment.{seg}.mass"), rel=1e-6)
        np.testing.assert_allclose(m.body_inertia[bid(seg)], PARAMS.value(f"segment.{seg}.inertia"), rtol=1e-6)
    assert m.body_pos[bid("middle")][0] == pytest.approx(PARAMS.si("segment.proximal.length"), rel=1e-6)
    assert m.body_pos[bid("distal")][0] == pytest.approx(PARAMS.si("segment.middle.length"), rel=1e-6)
    for j in JOINTS:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        np.testing.assert_allclose(m.jnt_range[jid], PARAMS.si(f"range_deg.{j}"), rtol=1e-6)


def test_palm_elevation_orients_the_hand():
    f0 = Finger.load("mujoco", palm_elevation_deg=0.0)
    f50 = Finger.load("mujoco", palm_elevation_deg=50.0)
    for f in (f0, f50):
        f.set_posture(np.zeros(4))
    pip = lambda f: f.data.xpos[mujoco.mj_name2id(f.model, mujoco.mjtObj.mjOBJ_BODY, "middle")]
    Lp = PARAMS.si("segment.proximal.length")
    np.testing.assert_allclose(pip(f0), [Lp, 0, 0], atol=1e-12)
    np.testing.assert_allclose(pip(f50), [Lp * math.cos(math.radians(50)), 0, Lp * math.sin(math.radians(50))], atol=1e-12)


@pytest.fixture(scope="module")
def report():
    return fit_report(PARAMS, source="mujoco")


def test_fit_targets_hold(report):
    """The numbers `mjfinger fit-tendons --check` prints, against the issue's targets."""
    tol = {"W_rms_mm": W_RMS_TOL_MM, "W_max_mm": W_MAX_TOL_MM, "E_rms_mm": E_RMS_TOL_MM}
    for pair, e in report["pairs"].items():
        held = e["vs_additive"] if pair in HOOD_PAIRS else e  # the hood: against the reading it is fitted to
        for k, v in tol.items():
            assert held[k] <= v, (pair, k, held[k])
    assert verdict(report)["pass"]
    # every tendon-joint pair the paper's model has is in the report
    W = ExcursionModel.from_params(PARAMS).moment_arms(np.radians([[30, 5, 40, 30]]))[0]
    expected = {f"{t}.{j}" for i, t in enumerate(TENDONS) for k, j in enumerate(JOINTS) if W[i, k] != 0}
    assert expected <= set(report["pairs"])


def test_committed_routing_matches_model():
    """models/routing.json is what the XML was generated from."""
    routing = load_routing()
    m = Finger.load("mujoco").model
    for name, c in routing.items():
        for end in ("P", "D"):
            assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{name}-{end}") >= 0
        if c.wrap is not None:
            gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{name}-wrap")
            assert m.geom_size[gid][0] == pytest.approx(c.wrap.radius)


def test_fixed_variant_has_constant_moment_arms():
    f = Finger.load("fixed")
    _, W1 = f.excursions_and_moment_arms(np.radians([10, 0, 10, 10]))
    _, W2 = f.excursions_and_moment_arms(np.radians([70, 10, 80, 60]))
    np.testing.assert_allclose(W1, W2, atol=1e-15)
    # the constant arm is the least-squares average of the paper's: ES exactly -r_ES
    assert W1[0, TENDONS.index("ES"), JOINTS.index("pip")] == pytest.approx(-2.92e-3, rel=1e-9)


def test_scene_includes_the_finger_and_names_its_cameras():
    m = mujoco.MjModel.from_xml_path(str(MODELS_DIR / "scene.xml"))
    for cam in ("side", "oblique", "top"):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, cam) >= 0
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, "FDP") >= 0


def test_engine_fingerprint_matches_the_running_mujoco():
    """models/fingerprint.json was written under the engine the routes were fitted under;
    the running MuJoCo must reproduce it to 1 um (4.0.x agree to round-off)."""
    import mujoco

    from mjfinger.model import finger as model_mod

    for source in model_mod.MODEL_FILES:
        m = mujoco.MjModel.from_xml_path(str(model_mod.model_path(source)))
        model_mod._checked.clear()
        model_mod.check_engine(m, source)  # raises on a mismatch


def test_engine_that_moves_a_tendon_is_refused(tmp_path, monkeypatch, capsys):
    """A stored UI length 38 mm off (what MuJoCo 3.x does to this model) must stop a run
    with one clear error, exit 2, before any work."""
    import json

    from mjfinger.cli import main
    from mjfinger.model import finger as model_mod

    stored = json.loads(model_mod.FINGERPRINT_FILE.read_text())
    stored["lengths_m"]["mujoco"][2][TENDONS.index("UI")] += 0.038
    fake = tmp_path / "fingerprint.json"
    fake.write_text(json.dumps(stored))
    monkeypatch.setattr(model_mod, "FINGERPRINT_FILE", fake)
    model_mod._checked.clear()
    try:
        code = main(["run", "pinch", "--out", str(tmp_path / "out"), "--no-video"])
    finally:
        model_mod._checked.clear()
    err = capsys.readouterr().err
    assert code == 2
    assert "error:" in err and "UI" in err and "38.000 mm" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("damage,fragment", [
    (lambda s: s["lengths_m"]["mujoco"][1].__setitem__(3, None), "finite lengths"),  # NaN > tol is false
    (lambda s: s["lengths_m"]["mujoco"].pop(), "must be 7 x 11"),
    (lambda s: s.__setitem__("tolerance_m", 1), "may not be loosened"),  # would accept a tendon moved 5 mm
    (lambda s: s.__setitem__("tolerance_m", None), "tolerance_m = None"),
    (lambda s: s.__setitem__("tolerance_m", True), "tolerance_m = True"),
    (lambda s: s.pop("tolerance_m"), "unreadable engine fingerprint"),
    (lambda s: s["lengths_m"].__setitem__("mujoco", "garbage"), "unreadable engine fingerprint"),
])
def test_a_fingerprint_file_that_would_switch_the_check_off_is_refused(tmp_path, monkeypatch, damage, fragment):
    """The engine check cannot be disabled by its own file: a null length, a missing row, a
    loosened, null or boolean tolerance are clear errors, never a silent pass."""
    import json

    import mujoco

    from mjfinger.core.errors import UserError
    from mjfinger.model import finger as model_mod

    stored = json.loads(model_mod.FINGERPRINT_FILE.read_text())
    damage(stored)
    fake = tmp_path / "fingerprint.json"
    fake.write_text(json.dumps(stored))
    monkeypatch.setattr(model_mod, "FINGERPRINT_FILE", fake)
    model_mod._checked.clear()
    try:
        m = mujoco.MjModel.from_xml_path(str(model_mod.model_path("mujoco")))
        with pytest.raises(UserError, match=re.escape(fragment)):
            model_mod.check_engine(m, "mujoco")
    finally:
        model_mod._checked.clear()


def test_hood_check_integrates_the_additive_reading(report):
    """The check's additive hood reading (trapezoid on the 0.25 deg sweep) against the
    same integral on a 10x finer mesh (converged: 5x finer again moves it < 0.5 um) at
    five PIP and DIP angles: within 5 um (the excursion tolerance is 0.3 mm). The fit
    target's 24-node Gauss-Legendre rule is within 50 um of it (the mean arm of the min has
    kinks, which Gauss-Legendre integrates poorly: measured 30 um at PIP 100 deg). Its own
    error against the min of eqs. (4j)-(4k) has the DIP arm's max at about the 1.88 mm jump
    where the min switches branch."""
    from mjfinger.fitting.report import _hood_additive, check_grids
    from mjfinger.fitting.targets import crossing_targets

    sweeps, grid = check_grids(PARAMS)
    hood = _hood_additive(PARAMS, sweeps, grid)
    targets = crossing_targets(PARAMS)
    for j in ("pip", "dip"):
        k = JOINTS.index(j)
        phi = sweeps[j][:, k]
        idx = np.linspace(0, len(phi) - 1, 5).astype(int)
        fine = np.linspace(0.0, phi[-1], 10 * (len(phi) - 1) + 1)  # the sweeps start at 0 deg
        W = targets[f"hood.{j}"].moment_arm(fine)
        E_fine = np.concatenate([[0.0], np.cumsum(0.5 * (W[1:] + W[:-1]) * np.diff(fine))])
        np.testing.assert_allclose(hood[j][0][idx], np.interp(phi[idx], fine, E_fine), atol=5e-6)
        E_gl, W_ref = targets[f"hood.{j}"].fn(phi[idx])
        np.testing.assert_allclose(hood[j][0][idx], E_gl, atol=5e-5)
        np.testing.assert_allclose(hood[j][1][idx], W_ref, atol=1e-15)
    assert report["pairs"]["EC.dip"]["additive_reading"]["W_max_mm"] > 0.9
