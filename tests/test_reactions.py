"""Joint reactions: the tendon path forces against MuJoCo's own tendon Jacobian, and the
batched computation against the frame-by-frame one."""

import mujoco
import numpy as np
import pytest

from mjfinger import JOINTS, TENDONS
from mjfinger.dynamics.reactions import ReactionSolver
from mjfinger.model.finger import Finger

FINGER = Finger.load("mujoco")
RS = ReactionSolver(FINGER)
rng = np.random.default_rng(7)
POSTURES = [np.radians([rng.uniform(0, 85), rng.uniform(-20, 20), rng.uniform(0, 100), rng.uniform(0, 80)])
            for _ in range(8)]


def _subtree(m, root):
    """Body ids in the subtree of `root`."""
    out = {root}
    for b in range(m.nbody):
        p = b
        while p > 0:
            if p == root:
                out.add(b)
                break
            p = m.body_parentid[p]
    return out


@pytest.mark.parametrize("k", range(len(POSTURES)))
def test_path_forces_give_the_moments_of_the_tendon_jacobian(k):
    """Virtual work, independently of how the path forces were assembled: a tension T
    along a path of length L(q) exerts on the bodies beyond joint j the moment
    -T dL/dq_j about the joint's axis (MuJoCo's ten_J, from its own wrapping code).
    Per tendon with 1 N, every joint, within 1e-9 N m (moment arms are ~1e-2 m)."""
    m, d = FINGER.model, FINGER.data
    FINGER.set_posture(POSTURES[k])
    J = FINGER.tendon_jacobian()  # (11, 4) dL/dq, TENDONS x JOINTS
    for t in range(len(TENDONS)):
        F = np.zeros(len(TENDONS))
        F[t] = 1.0
        pts, force, body = RS.path_point_forces(F, lu_origin="fixed")
        for j, name in enumerate(JOINTS):
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            beyond = _subtree(m, m.jnt_bodyid[jid])
            sel = np.array([b in beyond for b in body])
            arm = pts[sel] - d.xanchor[jid]
            moment = np.sum(np.cross(arm, force[sel]) @ d.xaxis[jid])
            assert moment == pytest.approx(-J[t, j], abs=1e-9), (TENDONS[t], name)


def test_net_forces_sum_the_path_forces():
    """The vectorised net force per segment equals the sum of the point forces."""
    FINGER.set_posture(POSTURES[0])
    F = rng.exponential(3.0, len(TENDONS))
    pts, force, body = RS.path_point_forces(F)
    net = RS.tendon_forces_on_segments(F)
    for seg, bodies in {"distal": {RS.body["distal"]}, "middle": {RS.body["middle"]},
                        "proximal": {RS.body["proximal"], RS.link}}.items():
        sel = np.array([b in bodies for b in body])
        np.testing.assert_allclose(net[seg], force[sel].sum(axis=0), rtol=0, atol=1e-12)


def test_batched_reactions_equal_frame_by_frame():
    """reactions_over_frames (paths recorded per frame, geometry for all at once)
    against reactions() at each state; a frame without forces gives NaN."""
    n = len(POSTURES)
    q = np.array(POSTURES)
    v = rng.normal(0, 2.0, (n, 4))
    a = rng.normal(0, 50.0, (n, 4))
    F = rng.exponential(3.0, (n, len(TENDONS)))
    F[3] = np.nan
    tip = rng.normal(0, 1.0, (n, 3))
    R = RS.reactions_over_frames(q, v, a, F, tip)
    m, d = FINGER.model, FINGER.data
    for k in range(n):
        if k == 3:
            assert np.all(np.isnan(R[k]))
            continue
        d.qpos[FINGER.qadr], d.qvel[FINGER.dofadr], d.qacc[FINGER.dofadr] = q[k], v[k], a[k]
        mujoco.mj_inverse(m, d)
        ref = RS.reactions(F[k], tip[k])
        for i, name in enumerate(("DIP", "PIP", "MP")):
            np.testing.assert_allclose(R[k, i], ref[name], rtol=1e-12, atol=1e-12)
