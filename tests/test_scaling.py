"""Subject scaling (hand.length_mm, segment.<segment>.length): the compiled model scales
geometrically, without a refit; checked against geometric similarity."""

import mujoco
import numpy as np
import pytest

from mjfinger import TENDON_INDEX as T
from mjfinger.core.errors import UserError
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.analysis_model import build_analysis_finger, install_load
from mjfinger.model.finger import Finger
from mjfinger.model.readings import moment_arm_function

POSTURES = np.radians([[0, 0, 0, 0], [45, 10, 45, 10], [80, -15, 90, 60]])


def _finger(overrides):
    return build_analysis_finger(load_defaults().with_overrides(overrides), 0.0005)


def test_a_uniformly_scaled_hand_has_moment_arms_and_lengths_times_the_scale():
    """Geometric similarity: every tendon length and MJCF moment arm of a hand 210/190
    the size is the default's times 210/190 (1e-12 m: the same floating-point paths);
    masses scale by s^3, inertias by s^5."""
    s = 210.0 / 190.0
    base, big = _finger({}), _finger({"hand.length_mm": 210.0})
    for q in POSTURES:
        np.testing.assert_allclose(big.tendon_lengths(q), s * base.tendon_lengths(q), rtol=0, atol=1e-12)
        big.set_posture(q)
        base.set_posture(q)
        np.testing.assert_allclose(big.tendon_jacobian(), s * base.tendon_jacobian(), rtol=0, atol=1e-12)
    for name in ("proximal", "middle", "distal"):
        b = mujoco.mj_name2id(base.model, mujoco.mjtObj.mjOBJ_BODY, name)
        assert big.model.body_mass[b] == pytest.approx(s**3 * base.model.body_mass[b], rel=1e-12)
        np.testing.assert_allclose(big.model.body_inertia[b], s**5 * base.model.body_inertia[b], rtol=1e-12)


def test_a_longer_phalanx_moves_its_joint_not_its_tendons_leverage():
    """segment.proximal.length = 48 mm (43.6 by default) puts the PIP at 48 mm and the
    proximal phalanx's centre of mass 48/43.6 further out; it keeps its cross-section, so
    the DIP moment arms (middle and distal bodies) are unchanged to 1e-12 m, and most MP
    and PIP arms barely change (median under 3%): their sites move along the bone, not
    across it. A path whose next via point moves away changes direction, and with it its
    arm (UI at the MP, the largest, by up to ~30% in strong flexion and abduction)."""
    base, long_ = _finger({}), _finger({"segment.proximal.length": 48.0})
    mid = mujoco.mj_name2id(base.model, mujoco.mjtObj.mjOBJ_BODY, "middle")
    prox = mujoco.mj_name2id(base.model, mujoco.mjtObj.mjOBJ_BODY, "proximal")
    assert long_.model.body_pos[mid][0] == pytest.approx(0.048, abs=1e-12)
    assert long_.model.body_ipos[prox][0] == pytest.approx(base.model.body_ipos[prox][0] * 48 / 43.6, rel=1e-12)
    assert long_.model.body_mass[prox] == pytest.approx(base.model.body_mass[prox] * 48 / 43.6, rel=1e-12)
    for q in POSTURES:
        base.set_posture(q)
        long_.set_posture(q)
        Wb, Wl = -base.tendon_jacobian(), -long_.tendon_jacobian()
        np.testing.assert_allclose(Wl[:, 3], Wb[:, 3], atol=1e-12)  # DIP: middle and distal unchanged
        big = np.abs(Wb[:, :3]) > 2e-3  # arms of 2 mm or more
        assert np.median(np.abs(Wl[:, :3][big] / Wb[:, :3][big] - 1)) < 0.03


def test_analytic_arms_scale_with_the_hand_and_the_fixed_source_refuses_a_size():
    p = load_defaults().with_overrides({"model.moment_arm_source": "analytic"})
    E0, W0 = moment_arm_function(p)(POSTURES)
    E1, W1 = moment_arm_function(p.with_overrides({"hand.length_mm": 171.0}))(POSTURES)
    np.testing.assert_allclose(W1, 0.9 * W0, rtol=1e-12)
    np.testing.assert_allclose(E1, 0.9 * E0, rtol=1e-12)
    with pytest.raises(UserError, match="fixed-tendon source"):
        _finger({"model.moment_arm_source": "fixed", "hand.length_mm": 171.0})


def test_the_run_model_is_the_scaled_one():
    """No refit: the run's model.xml (what users reload) holds the scaled geometry."""
    f = _finger({"hand.length_mm": 171.0})
    install_load(f, None)  # as a run does: the model text is saved once its load is known
    m = mujoco.MjModel.from_xml_string(f.model_xml)
    mid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "middle")
    assert m.body_pos[mid][0] == pytest.approx(0.9 * 0.0436, rel=1e-6)  # model.xml keeps ~7 digits
    assert Finger(m).tendon_lengths(np.zeros(4))[T["FDP"]] == pytest.approx(f.L0[T["FDP"]], rel=1e-6)
