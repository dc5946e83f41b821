"""Reusing the inverse-dynamics pass across runs that differ only in the load or the
solver options (tau = tau_motion - J^T f): the reused run equals the full path, and the
moments it gives replay the motion in MuJoCo's forward dynamics with the load applied
by MuJoCo itself (mj_applyFT), an engine-level oracle of the superposition."""

import mujoco
import numpy as np
import pytest

from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics import pipeline
from mjfinger.dynamics.analysis_model import build_analysis_finger
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.model.contact import make_load

SHORT = {"trajectory.duration_s": "0.25"}  # the pinch's move and the first of its hold


def _run(target, overrides, *, cold):
    if cold:
        pipeline._MOTION_CACHE.clear()
    return run_pipeline(load_experiment(target, {**SHORT, **overrides} if target == "pinch" else overrides))


@pytest.mark.parametrize("target,first,second", [
    ("pinch", {}, {"load.force_scale": "2.5"}),  # the plate's law on a reused pass
    ("pinch", {}, {"solver.method": "osqp"}),
    ("pinch", {"output.reactions": "true"}, {"load.force_scale": "0.5", "output.reactions": "true"}),
    ("disc", {}, {"load.force_scale": "3"}),  # a force prescribed in the finger's frame
])
def test_a_reused_pass_equals_the_full_path(target, first, second):
    """Tolerance 1e-12 N m: the reused pass must give the full path's moments to rounding
    (it is the same arithmetic on the same numbers, so in fact exactly)."""
    _run(target, first, cold=True)
    warm = _run(target, second, cold=False)
    n = len(warm.kin.t)
    assert warm.solver_info["motion_reused_frames"] == n
    cold = _run(target, second, cold=True)
    assert cold.solver_info["motion_reused_frames"] == 0
    assert cold.motion_digest == warm.motion_digest
    assert np.max(np.abs(warm.inverse.tau - cold.inverse.tau)) <= 1e-12
    assert np.max(np.abs(warm.inverse.tip_force - cold.inverse.tip_force)) <= 1e-12
    np.testing.assert_allclose(warm.F, cold.F, rtol=0, atol=1e-9)
    np.testing.assert_allclose(warm.reactions, cold.reactions, rtol=0, atol=1e-9, equal_nan=True)


@pytest.mark.parametrize("change", [{"model.com_fraction.distal": "0.6"}, {"model.pad.radius_mm": "6"},
                                    {"hand.palm_elevation_deg": "30"}, {"trajectory.end_deg.pip": "60"}])
def test_a_change_of_model_or_motion_is_never_served_from_another_pass(change):
    base = _run("pinch", {}, cold=True)
    other = _run("pinch", change, cold=False)
    assert other.solver_info["motion_reused_frames"] == 0 and other.motion_digest != base.motion_digest


def test_the_reused_moments_replay_the_motion_under_the_load():
    """Oracle: MuJoCo's forward dynamics. With the tendons' moments tau (from a reused
    pass) as applied joint forces and the fingertip force applied by mj_applyFT at its
    point, mj_forward must give back the trajectory's accelerations (1e-6 relative: the
    inverse of an inverse, to rounding in M^-1)."""
    _run("pinch", {}, cold=True)
    res = _run("pinch", {"load.force_scale": "2.0"}, cold=False)
    assert res.solver_info["motion_reused_frames"] == len(res.kin.t)
    exp = load_experiment("pinch", {**SHORT, "load.force_scale": "2.0"})
    finger = build_analysis_finger(exp.params, exp.trajectory.dt)
    load, _ = make_load(exp.params, finger, exp.trajectory)
    m, d = finger.model, finger.data
    dof = finger.dofadr
    loaded = np.nonzero(np.linalg.norm(res.inverse.tip_force, axis=1) > 0.1)[0]
    assert len(loaded) > 10
    for k in list(range(0, len(res.kin.t), 37)) + list(loaded[::17]):
        d.qpos[finger.qadr], d.qvel[dof] = res.kin.q[k], res.kin.v[k]
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[dof] = res.inverse.tau[k]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_applyFT(m, d, res.inverse.tip_force[k], np.zeros(3), res.inverse.tip_point[k], load.distal_body,
                          d.qfrc_applied)
        mujoco.mj_forward(m, d)
        a = d.qacc[dof]
        scale = max(1.0, float(np.max(np.abs(res.kin.a[k]))))
        assert np.max(np.abs(a - res.kin.a[k])) <= 1e-6 * scale, (k, a, res.kin.a[k])
