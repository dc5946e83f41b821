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

from mjfinger.contact import FingertipLoad
from mjfinger.trajectory import Kinematics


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


def inverse_dynamics(finger, kin: Kinematics, load: FingertipLoad) -> InverseResult:
    """Joint moments over all frames (see module doc). finger: mjfinger.model.Finger."""
    m, d = finger.model, finger.data
    n = len(kin.t)
    tau = np.zeros((n, 4))
    passive = np.zeros((n, 4))
    tip_f = np.zeros((n, 3))
    tip_p = np.zeros((n, 3))
    pen = np.zeros(n)
    dof = finger.dofadr
    for k in range(n):
        d.qpos[finger.qadr] = kin.q[k]
        d.qvel[dof] = kin.v[k]
        d.qacc[dof] = kin.a[k]
        mujoco.mj_inverse(m, d)
        f, p, pk = load.evaluate(k)
        tau[k] = d.qfrc_inverse[dof] - (load.generalized(f, p)[dof] if np.any(f) else 0.0)
        passive[k] = d.qfrc_passive[dof]
        tip_f[k], tip_p[k], pen[k] = f, p, pk
    return InverseResult(tau, passive, tip_f, tip_p, pen)


def disable_limits(model: mujoco.MjModel) -> mujoco.MjModel:
    """Turn joint-limit constraints off (see module doc)."""
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    return model
