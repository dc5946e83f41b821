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

from mjfinger.core.repeats import repeat_runs
from mjfinger.dynamics import compiled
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


@dataclasses.dataclass
class MotionRecord:
    """What mj_inverse gives over T frames of one model and one motion, before any load
    is applied: everything the load-free motion determines. The load enters only
    afterwards and linearly, tau = qfrc_inverse - J_point^T f (superposition), so a
    record is reused exactly for every load and solver option on the same model and
    kinematics. Arrays in MuJoCo's DOF order: qfrc_inverse, passive [N m] (T, nv);
    ten_length [m] (T, ntendon); ten_J (T, nnz) the sparse tendon Jacobian's values;
    point [m] (T, 3) the load's point (the pad centre with a plate, else the fingertip
    site) and point_J (T, 3, nv) its Jacobian (None with no load), with a prescribed
    force also point_Jr (the rotational one: J^T f at another point of the phalanx); paths: the
    reactions' path record (mjfinger.dynamics.reactions.PathRecord) or None."""

    qfrc_inverse: np.ndarray
    passive: np.ndarray
    ten_length: np.ndarray
    ten_J: np.ndarray
    point: np.ndarray
    point_J: np.ndarray | None
    paths: object | None = None
    point_Jr: np.ndarray | None = None  # the distal phalanx's rotational Jacobian (T, 3, nv), with a prescribed load
    digest: str = ""  # what the record depends on (mjfinger.dynamics.pipeline._RunSetup.motion); "" if not computed
    cached_bytes: int = 0  # nbytes() when the record was kept for reuse (_RunSetup.motion)

    def nbytes(self) -> int:
        """Memory held by the record's arrays [bytes], the reactions' path record included."""
        arrays = [self.qfrc_inverse, self.passive, self.ten_length, self.ten_J, self.point, self.point_J, self.point_Jr]
        if self.paths is not None:
            arrays += [self.paths.obj, self.paths.pts, self.paths.num, self.paths.acc, self.paths.pulls]
        return sum(x.nbytes for x in arrays if x is not None)


def load_mode(load: FingertipLoad) -> str:
    """'plate' (a spring-dashpot at the pad centre), 'prescribed' (a force at the
    fingertip site) or 'none': what record_motion must capture for this load."""
    return "plate" if load.fixture is not None else "prescribed" if load.prescribed is not None else "none"


def distinct_states(kin: Kinematics) -> tuple[np.ndarray, np.ndarray] | None:
    """(first frame of each state (U,), the state of every frame (T,)) where some frames
    repeat the state (q, v, a) of the frame before them bit for bit (a rest, a hold: v = a
    = 0), else None (mjfinger.core.repeats). mj_inverse is a function of the state alone (no
    contact or limit constraint warm-starts in the analysis models), so a repeated frame's
    record is a copy of its first one's, bit for bit."""
    return repeat_runs(kin.q, kin.v, kin.a)


def record_motion(finger, kin: Kinematics, load: FingertipLoad, reaction_solver=None, *,
                  compiled_loop: bool = True, deduplicate: bool = True) -> MotionRecord:
    """One mj_inverse per frame and what it leaves in mjData (MotionRecord); with a
    reaction_solver (mjfinger.dynamics.reactions.ReactionSolver), the tendon paths and
    segment accelerations the joint reactions need, from the same pass. The frames run
    in C where the compiled loop is available (mjfinger.dynamics.compiled: the same calls,
    bit-identical arrays), else in Python; compiled_loop=False forces the Python loop.
    deduplicate: a run of frames that repeat one state is computed once and copied
    (distinct_states; the same arrays, bit for bit, as with deduplicate=False)."""
    if deduplicate and (found := distinct_states(kin)) is not None:
        first, index = found
        sub = Kinematics(kin.t[first], kin.q[first], kin.v[first], kin.a[first], kin.h)
        return _scattered(record_motion(finger, sub, load, reaction_solver, compiled_loop=compiled_loop,
                                        deduplicate=False), index)
    m, d = finger.model, finger.data
    n = len(kin.t)
    if not (m.nq == m.nv == 4):
        raise ValueError("inverse_dynamics expects the 4-DOF finger model")
    # MuJoCo's qpos/dof order (mp_add first) from our JOINTS order, once for all frames
    inv_perm = np.argsort(finger.dofadr)
    q = np.ascontiguousarray(kin.q[:, inv_perm], dtype=float)
    v = np.ascontiguousarray(kin.v[:, inv_perm], dtype=float)
    a = np.ascontiguousarray(kin.a[:, inv_perm], dtype=float)
    mode = load_mode(load)
    has_passive = bool(np.any(m.dof_damping) or np.any(m.jnt_stiffness) or np.any(m.tendon_stiffness)
                       or np.any(m.tendon_damping) or np.any(m.dof_frictionloss))
    # np.empty: either loop writes every element of these for every frame (no zeroing of
    # megabytes a case); the passive moments stay zeros where the model has none to record
    out = {"qfrc": np.empty((n, m.nv)), "passive": np.zeros((n, m.nv)), "len": np.empty((n, m.ntendon)),
           "tenJ": np.empty((n, len(d.ten_J))), "point": np.empty((n, 3)),
           "jacp": np.empty((n, 3, m.nv)) if mode != "none" else None,
           "jacr": np.empty((n, 3, m.nv)) if mode == "prescribed" else None}
    paths = reaction_solver.new_record(n) if reaction_solver is not None else None
    layout = {}
    if paths is not None:  # the C loop also reduces the paths to the reactions' unit pulls
        out |= {"acc": paths.acc, "wobj": paths.obj, "wxpos": paths.pts, "wnum": paths.num,
                "pulls": np.empty((n, m.ntendon, 3, 3))}
        sites, groups = reaction_solver.path_layout()
        layout = {"acc_bodies": reaction_solver.acc_bodies, "site_bodies": sites, "group_index": groups}
    point_id = load.pad_geom if mode == "plate" else load.tip_site
    done = compiled_loop and compiled.record(m, d, q, v, a, out if has_passive else {**out, "passive": None},
                                             point_is_geom=mode == "plate", point_id=point_id, body=load.distal_body,
                                             **layout)
    if done and paths is not None:
        paths.pulls = out["pulls"]
    if not done:
        _python_loop(finger, q, v, a, out, has_passive, mode, point_id, load.distal_body, reaction_solver, paths)
    return MotionRecord(out["qfrc"], out["passive"], out["len"], out["tenJ"], out["point"], out["jacp"], paths,
                        point_Jr=out["jacr"])


def _scattered(rec: MotionRecord, index: np.ndarray) -> MotionRecord:
    """The record of every frame from that of the states computed: frame k is state index[k]."""
    take = lambda x: None if x is None else x[index]
    # the paths stay one row per state (most of a record's bytes), with the frames' rows
    paths = None if rec.paths is None else dataclasses.replace(rec.paths, index=index)
    return MotionRecord(rec.qfrc_inverse[index], rec.passive[index], rec.ten_length[index], rec.ten_J[index],
                        rec.point[index], take(rec.point_J), paths, point_Jr=take(rec.point_Jr))


def _python_loop(finger, q, v, a, out: dict, has_passive: bool, mode: str, point_id: int, body: int,
                 reaction_solver, paths) -> None:
    """record_motion's frames in Python, into out (the arrays compiled.record fills). The
    loop does only what must be per frame: whole-array copies in MuJoCo's own DOF order."""
    m, d = finger.model, finger.data
    qfrc, passive, lengths, jdata, point = out["qfrc"], out["passive"], out["len"], out["tenJ"], out["point"]
    point_J, point_Jr = out["jacp"], out["jacr"]
    # views into mjData bound once: attribute access builds a new array view each time
    d_qpos, d_qvel, d_qacc = d.qpos, d.qvel, d.qacc
    d_qfrc, d_passive, d_len, d_J = d.qfrc_inverse, d.qfrc_passive, d.ten_length, d.ten_J
    d_point = d.geom_xpos[point_id] if mode == "plate" else d.site_xpos[point_id]
    mj_inverse, mj_jac = mujoco.mj_inverse, mujoco.mj_jac
    jacr = np.zeros((3, m.nv))
    for k in range(len(q)):
        d_qpos[:] = q[k]
        d_qvel[:] = v[k]
        d_qacc[:] = a[k]
        mj_inverse(m, d)
        qfrc[k] = d_qfrc
        if has_passive:
            passive[k] = d_passive
        lengths[k] = d_len
        jdata[k] = d_J
        point[k] = d_point
        if point_J is not None:  # the load's point and its Jacobian: J^T f once the load is known
            mj_jac(m, d, point_J[k], point_Jr[k] if point_Jr is not None else jacr, d_point, body)
        if paths is not None:
            reaction_solver.record_frame(paths, k)


def inverse_dynamics(finger, kin: Kinematics, load: FingertipLoad, *, first_frame: int = 0,
                     motion: MotionRecord | None = None) -> InverseResult:
    """Joint moments over all frames (see module doc). finger: mjfinger.model.finger.Finger;
    first_frame: index of kin's first frame in the load's prescribed forces (chunks);
    motion: the load-free record of these very frames (record_motion), reused as it is.

    The tendon lengths and Jacobians MuJoCo computes inside mj_inverse are kept too
    (they are the moment arms of the 'mujoco' source at the same postures); the sparse
    tendon Jacobian is densified for all frames at once."""
    m = finger.model
    if motion is None:
        motion = record_motion(finger, kin, load)
    n = len(kin.t)
    qfrc = motion.qfrc_inverse.copy()
    tip_p = motion.point.copy()
    tip_f = np.zeros((n, 3))
    pen = np.zeros(n)
    mode = load_mode(load)
    if mode == "plate":  # the spring-dashpot law at the pad centre
        tip_f, tip_p, pen, gen = load.plate_forces(motion.point, motion.point_J, kin.v[:, np.argsort(finger.dofadr)])
        qfrc -= gen
    elif mode == "prescribed":
        tip_f = np.array(load.prescribed[first_frame : first_frame + n], dtype=float)
        qfrc -= np.einsum("tij,ti->tj", motion.point_J, tip_f)
        if load.prescribed_point is not None:  # at another point p of the phalanx: f at the site plus (p - site) x f
            tip_p = np.array(load.prescribed_point[first_frame : first_frame + n], dtype=float)
            qfrc -= np.einsum("tij,ti->tj", motion.point_Jr, np.cross(tip_p - motion.point, tip_f))
    dof = finger.dofadr
    J = dense_tendon_jacobians(m, motion.ten_J)[:, finger.tendon_ids][:, :, dof]
    return InverseResult(qfrc[:, dof], motion.passive[:, dof], tip_f, tip_p, pen, motion.ten_length[:, finger.tendon_ids], J)


def disable_limits(model: mujoco.MjModel) -> mujoco.MjModel:
    """Turn joint-limit constraints off (see module doc)."""
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    return model
