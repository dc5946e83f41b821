"""Inverse dynamics over frames: the joint moments the tendons must supply.

MuJoCo's `mj_inverse` returns qfrc_inverse = M a + c(q, v) - qfrc_passive - J_c^T f_c,
the generalized force that actuators *and applied forces* must provide. The fingertip
load is an external (applied) force, so the tendons supply

    tau = qfrc_inverse - J_tip^T f_tip,

which includes gravity for the palm elevation of the model. Joint range limits are
disabled as constraints in the analysis models (postures are checked against the
range of motion on input instead), so no limit force can absorb part of tau.
Passive joint forces (damping/springs, none in the shipped model) are reported
separately: they are already subtracted by mj_inverse.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from mjfinger.io.trajectory import Kinematics
from mjfinger.model.contact import FingertipLoad
from mjfinger.model.finger import dense_tendon_jacobians


@dataclasses.dataclass
class InverseResult:
    """tau: joint moments the tendons must produce [N m] (T, 4), ``JOINTS`` order;
    passive: passive joint moments [N m] (T, 4); tip_force [N] (T, 3) and tip_point
    [m] (T, 3), world frame; penetration [m] (T,) (0 without a fixture)."""

    tau: np.ndarray
    passive: np.ndarray
    tip_force: np.ndarray
    tip_point: np.ndarray
    penetration: np.ndarray
    ten_length: np.ndarray | None = None  # MuJoCo tendon lengths [m] (T, 11), TENDONS order
    ten_jacobian: np.ndarray | None = None  # dL/dq [m/rad] (T, 11, 4), JOINTS order


def inverse_dynamics(finger, kin: Kinematics, load: FingertipLoad, *, first_frame: int = 0) -> InverseResult:
    """Joint moments over all frames (see module doc). finger: mjfinger.model.finger.Finger;
    first_frame: index of kin's first frame in the load's prescribed forces (chunks).

    The tendon lengths and Jacobians MuJoCo computes inside mj_inverse are kept too
    (they are the moment arms of the 'mujoco' source at the same postures). The loop
    does only what must be per frame: whole-array copies in MuJoCo's own DOF order;
    the sparse tendon Jacobian is densified for all frames at once afterwards."""
    m, d = finger.model, finger.data
    n = len(kin.t)
    if not (m.nq == m.nv == 4):
        raise ValueError("inverse_dynamics expects the 4-DOF finger model")
    # MuJoCo's qpos/dof order (mp_add first) from our JOINTS order, once for all frames
    inv_perm = np.argsort(finger.dofadr)
    q = np.ascontiguousarray(kin.q[:, inv_perm])
    v = np.ascontiguousarray(kin.v[:, inv_perm])
    a = np.ascontiguousarray(kin.a[:, inv_perm])
    qfrc = np.zeros((n, m.nv))
    passive = np.zeros((n, m.nv))
    lengths = np.zeros((n, m.ntendon))
    jdata = np.zeros((n, len(d.ten_J)))
    tip_f = np.zeros((n, 3))
    tip_p = np.zeros((n, 3))
    pen = np.zeros(n)
    plate = load.fixture is not None
    prescribed = load.prescribed is not None
    pad_c = np.zeros((n, 3))
    pad_J = np.zeros((n, 3, m.nv))
    jacr = np.zeros((3, m.nv))
    # views into mjData bound once: attribute access builds a new array view each time
    d_qpos, d_qvel, d_qacc = d.qpos, d.qvel, d.qacc
    d_qfrc, d_passive, d_len, d_J = d.qfrc_inverse, d.qfrc_passive, d.ten_length, d.ten_J
    d_pad = d.geom_xpos[load.pad_geom]
    d_tip = d.site_xpos[load.tip_site]
    has_passive = bool(np.any(m.dof_damping) or np.any(m.jnt_stiffness) or np.any(m.tendon_stiffness)
                       or np.any(m.tendon_damping) or np.any(m.dof_frictionloss))
    mj_inverse, mj_jac, body = mujoco.mj_inverse, mujoco.mj_jac, load.distal_body
    for k in range(n):
        d_qpos[:] = q[k]
        d_qvel[:] = v[k]
        d_qacc[:] = a[k]
        mj_inverse(m, d)
        qfrc[k] = d_qfrc
        if has_passive:
            passive[k] = d_passive
        lengths[k] = d_len
        jdata[k] = d_J
        if plate:  # the spring-dashpot needs the pad centre and its Jacobian; the law is applied below
            pad_c[k] = d_pad
            mj_jac(m, d, pad_J[k], jacr, d_pad, body)
        elif prescribed:  # the force's point and its Jacobian; J^T f below
            tip_p[k] = d_tip
            mj_jac(m, d, pad_J[k], jacr, d_tip, body)
        else:
            tip_p[k] = d_tip
    if plate:
        tip_f, tip_p, pen, gen = load.plate_forces(pad_c, pad_J, v)
        qfrc -= gen
    elif prescribed:
        tip_f = np.array(load.prescribed[first_frame : first_frame + n], dtype=float)
        qfrc -= np.einsum("tij,ti->tj", pad_J, tip_f)
    dof = finger.dofadr
    J = dense_tendon_jacobians(m, jdata)[:, finger.tendon_ids][:, :, dof]
    return InverseResult(qfrc[:, dof], passive[:, dof], tip_f, tip_p, pen, lengths[:, finger.tendon_ids], J)


def disable_limits(model: mujoco.MjModel) -> mujoco.MjModel:
    """Turn joint-limit constraints off (see module doc)."""
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    return model
