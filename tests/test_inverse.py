"""Inverse dynamics against independent hand computations."""

import math

import mujoco
import numpy as np

from mjfinger.core.params import load_defaults
from mjfinger.dynamics.analysis_model import build_analysis_finger
from mjfinger.dynamics.inverse import inverse_dynamics
from mjfinger.io.trajectory import Trajectory, euler_consistent_derivatives
from mjfinger.model.contact import FingertipLoad

PARAMS = load_defaults()
SEG = ("proximal", "middle", "distal")
L = [PARAMS.si(f"segment.{s}.length") for s in SEG]
M = [PARAMS.value(f"segment.{s}.mass") for s in SEG]
I_Y = [PARAMS.value(f"segment.{s}.inertia")[1] for s in SEG]


def planar_com_positions(q, gamma):
    """World (x, z) of each segment's centre of mass; q = (mp, pip, dip) flexion [rad].
    The hand is pitched up by gamma; flexion turns the bone direction downward."""
    p = np.zeros(2)
    out = []
    th = gamma
    for Li, qi in zip(L, q):
        th -= qi
        u = np.array([math.cos(th), math.sin(th)])
        out.append(p + 0.5 * Li * u)
        p = p + Li * u
    return out


def test_static_posture_needs_the_gravity_moment():
    gamma = math.radians(50)
    params = PARAMS.with_overrides({"hand.palm_elevation_deg": 50.0})
    q = np.radians([30.0, 0.0, 40.0, 20.0])
    traj = Trajectory(t=np.arange(3) * 1e-3, q=np.tile(q, (3, 1)))
    finger = build_analysis_finger(params, 1e-3)
    res = inverse_dynamics(finger, euler_consistent_derivatives(traj), FingertipLoad(finger))
    g = params.si("hand.gravity_mps2")
    coms = planar_com_positions(q[[0, 2, 3]], gamma)
    joints = [np.zeros(2)]
    th = gamma
    p = np.zeros(2)
    for Li, qi in zip(L[:2], q[[0, 2]]):
        th -= qi
        p = p + Li * np.array([math.cos(th), math.sin(th)])
        joints.append(p.copy())
    # moment of gravity about +y (flexion axis) at joint j from segments j..3:
    # r x F with F = (0, -m g): about +y (x-z plane, y into the page) it is -(r_z F_x - r_x F_z) = -r_x m g ... sign:
    # rotation about +y takes x to -z, so a downward force at +x flexes: moment = +m g r_x.
    expected = []
    for j in range(3):
        expected.append(sum(M[i] * g * (coms[i][0] - joints[j][0]) for i in range(j, 3)))
    # the tendons must cancel gravity: tau = -(gravity moment)
    np.testing.assert_allclose(res.tau[1, [0, 2, 3]], -np.array(expected), rtol=1e-5, atol=1e-9)
    assert abs(res.tau[1, 1]) < 1e-9  # nothing about the ab/adduction axis in the sagittal plane


def planar_inverse_dynamics(q, qd, qdd):
    """Lagrangian dynamics of the planar 3-link chain, no gravity: M(q) qdd + C(q, qd) qd,
    with dM/dq by central differences (an independent reference for mj_inverse)."""
    def mass_matrix(q):
        Mm = np.zeros((3, 3))
        th = np.cumsum(-np.asarray(q))
        for i in range(3):
            # Jacobian of COM i (x, z) and angular rate (about y) w.r.t. the three angles
            J = np.zeros((2, 3))
            for k in range(i + 1):
                # COM i position depends on joint k through all links k..i
                for l in range(k, i + 1):
                    arm = L[l] if l < i else 0.5 * L[i]
                    J[:, k] += arm * np.array([math.sin(th[l]), -math.cos(th[l])])  # d/dq_k of (cos th, sin th), dth/dq = -1
            Jw = np.array([1.0 if k <= i else 0.0 for k in range(3)])
            Mm += M[i] * J.T @ J + I_Y[i] * np.outer(Jw, Jw)
        return Mm

    h = 1e-6
    dM = [(mass_matrix(q + h * e) - mass_matrix(q - h * e)) / (2 * h) for e in np.eye(3)]
    Mdot = sum(dM[k] * qd[k] for k in range(3))
    grad = np.array([0.5 * qd @ dM[k] @ qd for k in range(3)])
    return mass_matrix(q) @ qdd + Mdot @ qd - grad


def test_no_gravity_no_load_matches_independent_rigid_body_dynamics():
    params = PARAMS.with_overrides({"hand.gravity_mps2": 0.0})
    finger = build_analysis_finger(params, 1e-3)
    rng = np.random.default_rng(0)
    m, d = finger.model, finger.data
    for _ in range(20):
        q = np.radians(rng.uniform([0, 0, 0, 0], [80, 0, 90, 80]))
        qd = rng.normal(0, 5, 4)
        qdd = rng.normal(0, 200, 4)
        qd[1] = qdd[1] = 0.0  # planar motion: ab/adduction at rest
        d.qpos[finger.qadr], d.qvel[finger.dofadr], d.qacc[finger.dofadr] = q, qd, qdd
        mujoco.mj_inverse(m, d)
        tau = d.qfrc_inverse[finger.dofadr]
        ref = planar_inverse_dynamics(q[[0, 2, 3]], qd[[0, 2, 3]], qdd[[0, 2, 3]])
        # FD of M (h = 1e-6) is good to ~1e-9 relative; the massless MP link adds ~1e-5
        np.testing.assert_allclose(tau[[0, 2, 3]], ref, rtol=1e-4, atol=1e-9)
        assert abs(tau[1]) < 1e-7 * max(1e-3, np.max(np.abs(ref)))


def test_prescribed_tip_force_is_taken_off_the_tendons():
    params = PARAMS.with_overrides({"hand.gravity_mps2": 0.0})
    q = np.radians([30.0, 0.0, 40.0, 20.0])
    traj = Trajectory(t=np.arange(3) * 1e-3, q=np.tile(q, (3, 1)))
    finger = build_analysis_finger(params, 1e-3)
    f = np.tile([0.0, 0.0, 1.0], (3, 1))  # 1 N upward on the pad
    res = inverse_dynamics(finger, euler_consistent_derivatives(traj), FingertipLoad(finger, prescribed=f))
    # the tendons must oppose the load: an upward push on the tip extends every joint,
    # so the tendons must flex: tau = -J^T f
    finger.set_posture(q)
    tip = finger.data.site_xpos[mujoco.mj_name2id(finger.model, mujoco.mjtObj.mjOBJ_SITE, "fingertip")]
    pts = [np.zeros(3)]
    for b in ("middle", "distal"):
        pts.append(finger.data.xpos[mujoco.mj_name2id(finger.model, mujoco.mjtObj.mjOBJ_BODY, b)].copy())
    # moment of +z force about +y at joint p: -(r_x * f_z) with r = tip - p ... flexion axis +y: (r x f)_y = r_z f_x - r_x f_z
    expected = [-((tip - p)[0] * 1.0) for p in pts]
    np.testing.assert_allclose(res.tau[1, [0, 2, 3]], [-e for e in expected], rtol=1e-9, atol=1e-12)


def test_passive_joint_springs_are_subtracted_from_the_tendons_moments():
    """With model.joint.stiffness_Nm_per_rad set, the spring moment -k (q - q_rest) is
    passive: the tendons supply exactly k (q - q_rest) more (1e-12 N m: same states)."""
    import numpy as np

    from mjfinger import JOINTS
    from mjfinger.config.experiment import load_experiment
    from mjfinger.dynamics.pipeline import run_pipeline

    k = {"mp_flex": 0.2, "mp_add": 0.1, "pip": 0.1, "dip": 0.05}
    ov = {f"model.joint.stiffness_Nm_per_rad.{j}": v for j, v in k.items()}
    base = run_pipeline(load_experiment("pinch"))
    sprung = run_pipeline(load_experiment("pinch", ov))
    rest = np.radians([sprung.experiment.params.value(f"model.joint.rest_deg.{j}") for j in JOINTS])
    expected = base.inverse.tau + np.array([k[j] for j in JOINTS]) * (base.kin.q - rest)
    np.testing.assert_allclose(sprung.inverse.tau, expected, rtol=0, atol=1e-12)
