"""docs/validation.md: every measurement has its provenance and a reproduced experiment."""

import numpy as np

from mjfinger import TENDON_INDEX as T
from mjfinger.core.params import load_defaults
from mjfinger.study.validation import SOURCES, build, measurements, static_tendon_forces


def test_every_measurement_has_a_source_and_what_was_read():
    for key, e in measurements().items():
        assert e["source"] and e["text"] and e["unit"], key
        assert e["text"].split(":")[0].split(" ")[0] in ("abstract", "full", "secondary", "not"), key


def test_static_pinch_is_an_equilibrium_and_scales_with_the_load():
    """W^T F = J^T f exactly; with K = 0 the problem is homogeneous in the load, so the
    tendon forces per newton do not depend on the newtons."""
    p = load_defaults().with_overrides({"model.K_N_per_m": "0"})
    f = np.array([0.0, 0.0, -1.0])
    F1, prob = static_tendon_forces(p, (45, 0, 50, 20), f)
    np.testing.assert_allclose(prob.W.T @ F1, prob.J.T @ f, atol=1e-9)
    F10, _ = static_tendon_forces(p, (45, 0, 50, 20), 10 * f)
    np.testing.assert_allclose(F10, 10 * F1, rtol=1e-6, atol=1e-8)
    assert F1[T["FDP"]] > 0


def test_report_is_generated_with_verdicts_and_mechanisms():
    text, comps = build(quick=True)
    assert len({c.group for c in comps}) >= 5
    for c in comps:
        assert set(c.model) == set(SOURCES)
        if any(v is False for v in c.holds.values()):
            assert c.mechanism, f"{c.id} disagrees without a mechanism"
    assert "not reproduced" in text and "Schuind" in text


def test_single_pull_reaches_the_static_balance_of_constant_arms():
    """With the fixed-tendon model (constant moment arms W) and linear springs K, a flexor
    pull F settles at rest + W^T F / K exactly (an analytic equilibrium): the forward
    simulation, polished by the root solve, lands there to 1e-9 rad; the simulation alone
    gets within 1e-4 rad (settling tolerance 1e-4 rad/s x the slowest time constant)."""
    from mjfinger.model.readings import moment_arm_function
    from mjfinger.study.validation import SinglePull, setup

    st = setup("single_pulls")
    pull = SinglePull("fixed", st)
    F = 10.0
    r = pull.equilibrium("FDS", F)
    _, W = moment_arm_function(pull.params)(pull.rest[None])
    expected = pull.rest + W[0, T["FDS"]] * F / pull.K
    np.testing.assert_allclose(r.q, expected, atol=1e-9)
    assert r.residual_Nm < 1e-12 and r.polish_rad < 1e-4


def test_implied_stiffness_returns_the_springs_of_the_models_own_equilibrium():
    """Fed the model's own equilibrium rotation, the implied stiffness is the spring that
    produced it (1e-6 relative: the root solve's tolerance), for the MJCF tendons."""
    from mjfinger.study.validation import SinglePull, setup

    pull = SinglePull("mujoco", setup("single_pulls"))
    r = pull.equilibrium("FDP", 14.37)
    k = pull.implied_stiffness("FDP", 14.37, r.rotation_deg)
    ok = np.isfinite(k)
    assert ok.sum() >= 3
    np.testing.assert_allclose(k[ok], pull.K[ok], rtol=1e-6)
