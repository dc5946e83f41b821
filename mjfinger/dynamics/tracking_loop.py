"""The tracking replay's step loop: MuJoCo stepping a run model under the computed
tendon forces with a tracking feedback whose damping is implicit, in C or in Python.

One step of length h from the state (q, v), with the controls of that step (tendon
forces or muscle excitations, the load actuators' own controls):

1. mj_forward: positions, tendons, the load, the actuators' forces, the open-loop
   acceleration; f = qfrc_smooth + qfrc_constraint, so that M qacc = f.
2. With the lumbrical's origin on FDP (`lu_actuator` >= 0): the FDP tendon distal to the
   origin carries F_FDP - F_LU, so -F_LU J_FDP is applied too (mjfinger.dynamics.replay),
   and the acceleration is evaluated again.
3. The feedback (w > 0): u = M(q) (w^2 (q_ref - q) + 2 w (v_ref - v')), v' the velocity
   at the end of the step - implicit in velocity, so that its damping cannot overshoot.
   MuJoCo's Euler step gives (M + h D) (v' - v) = h (f + u), D the joint damping it
   integrates implicitly; with c = M (w^2 e + 2 w v_ref) this is
       (M + h D + 2 w h M) v' = (M + h D) v + h f + h c,     u = c - 2 w M v',
   solved by Cholesky (M is symmetric positive definite). u is applied as qfrc_applied
   and the acceleration evaluated again (mj_forwardSkip past the velocity stage).
4. mj_Euler: MuJoCo's own integration of velocity, position and activations.

The loop is critically damped in every joint whatever its inertia, because its gains
follow M(q); with the stiffness explicit and the damping implicit it is stable for
w h < 2 + 2 sqrt(2) (WH_BOUND: the Jury test of the discrete error dynamics, derived
in docs/forward_validation.md), against w h < ~1 for an explicit loop.

The C loop (`track_compiled`) makes exactly the calls of the Python loop (`track_python`)
in the same order, and each uses MuJoCo's own routines for the arithmetic (mju_mulMatVec,
mju_cholFactor, mju_cholSolve), so the two agree to round-off (tests/test_tracking.py).
The C loop is built on first use against the installed mujoco wheel, as the inverse
dynamics' loop is (mjfinger.dynamics.compiled); without a compiler, or with
MJFINGER_COMPILED_LOOP=0, the Python loop runs and summary.json says so.
"""

from __future__ import annotations

import ctypes
import dataclasses
import functools

import mujoco
import numpy as np

from mjfinger.dynamics.compiled import load_library

WH_BOUND = 2.0 + 2.0 * np.sqrt(2.0)
"""The largest w h for which the implicit-damping loop is stable on its own (4.83)."""

_SOURCE = r"""
#include <math.h>
#include <string.h>
#include <mujoco/mujoco.h>

/* One tracking replay (mjfinger.dynamics.tracking_loop): nstep steps, each with its
   controls ctrl (nstep + 1, nu) and its reference qref, vref (nstep + 1, nv) at the
   step's start, and qfrc (nstep + 1, nv) or NULL the generalized force applied besides; the state at every `sub`-th step (the frames) goes to q_frames
   (nstep / sub + 1, nv), the plate actuator's force (plate >= 0) to plate_frames,
   and the feedback of every step to u_steps (nstep, nv). scratch: 4 nv^2 + 6 nv.
   Returns -1 when every step was taken, else the step where the state stopped being
   a state (bad accelerations: *bad_acc = 1, a non-finite value, or an angle further
   than diverge_rad from the reference). */
int mjf_track(const mjModel* m, mjData* d, int nstep, int sub, const mjtNum* ctrl, const mjtNum* qfrc,
              const mjtNum* qref, const mjtNum* vref, mjtNum w, int lu, int fdp, int plate,
              mjtNum* q_frames, mjtNum* plate_frames, mjtNum* u_steps, mjtNum* scratch,
              mjtNum diverge_rad, int* bad_acc) {
  int nv = m->nv, nu = m->nu;
  mjtNum h = m->opt.timestep;
  mjtNum *M = scratch, *A = M + nv * nv, *B = A + nv * nv, *tmp = B + nv * nv;
  mjtNum *c = tmp + nv * nv, *rhs = c + nv, *vnew = rhs + nv, *x = vnew + nv, *f = x + nv, *y = f + nv;
  int damp = 0;
  if (!(m->opt.disableflags & mjDSBL_EULERDAMP))
    for (int i = 0; i < nv; i++) if (m->dof_damping[i] > 0) damp = 1;
  *bad_acc = 0;
  for (int s = 0; s <= nstep; s++) {
    const mjtNum *qr = qref + (size_t)s * nv, *vr = vref + (size_t)s * nv;
    for (int i = 0; i < nv; i++) {
      if (!isfinite(d->qpos[i]) || !isfinite(d->qvel[i]) || fabs(d->qpos[i] - qr[i]) > diverge_rad) return s;
    }
    mju_copy(d->ctrl, ctrl + (size_t)s * nu, nu);
    if (qfrc) mju_copy(d->qfrc_applied, qfrc + (size_t)s * nv, nv); else mju_zero(d->qfrc_applied, nv);
    mj_forward(m, d);
    if (d->warning[mjWARN_BADQACC].number > 0) { *bad_acc = 1; return s; }
    if (s % sub == 0) {
      mju_copy(q_frames + (size_t)(s / sub) * nv, d->qpos, nv);
      if (plate >= 0) plate_frames[s / sub] = d->actuator_force[plate];
    }
    if (s == nstep) break;
    if (lu >= 0) {
      mjtNum flu = d->actuator_force[lu];
      int adr = m->ten_J_rowadr[fdp];
      for (int j = 0; j < m->ten_J_rownnz[fdp]; j++) d->qfrc_applied[m->ten_J_colind[adr + j]] -= flu * d->ten_J[adr + j];
      mj_forwardSkip(m, d, mjSTAGE_VEL, 1);
    }
    mjtNum* u = u_steps + (size_t)s * nv;
    mju_zero(u, nv);
    if (w > 0) {
      mj_fullM(m, d, M);
      for (int i = 0; i < nv; i++) x[i] = w * w * (qr[i] - d->qpos[i]) + 2 * w * vr[i];
      mju_mulMatVec(c, M, x, nv, nv);
      mju_copy(B, M, nv * nv);
      if (damp) for (int i = 0; i < nv; i++) B[i * nv + i] += h * m->dof_damping[i];
      for (int i = 0; i < nv * nv; i++) A[i] = B[i] + 2 * w * h * M[i];
      mju_mulMatVec(rhs, B, d->qvel, nv, nv);
      mju_add(f, d->qfrc_smooth, d->qfrc_constraint, nv);
      for (int i = 0; i < nv; i++) rhs[i] += h * f[i] + h * c[i];
      mju_cholFactor(A, nv, 0);
      mju_cholSolve(vnew, A, rhs, nv);
      mju_mulMatVec(y, M, vnew, nv, nv);
      for (int i = 0; i < nv; i++) {
        u[i] = c[i] - 2 * w * y[i];
        d->qfrc_applied[i] += u[i];
      }
      mj_forwardSkip(m, d, mjSTAGE_VEL, 1);
    }
    mj_Euler(m, d);
  }
  return -1;
}
"""


@dataclasses.dataclass
class TrackInputs:
    """One tracking replay's inputs, per step: ctrl (S + 1, nu) the controls, q_ref and
    v_ref (S + 1, nv) [rad, rad/s] the reference at each step's start; sub steps make a
    frame (S a multiple of sub); qfrc (S + 1, nv) [N m] a generalized force applied besides, or None; w [rad/s] the loop's bandwidth (0: open loop); lu and
    fdp the LU actuator and FDP tendon ids (-1: the LU origin is not on FDP); plate the
    plate actuator's id (-1: none)."""

    ctrl: np.ndarray
    q_ref: np.ndarray
    v_ref: np.ndarray
    sub: int
    w: float
    lu: int = -1
    fdp: int = -1
    plate: int = -1
    qfrc: np.ndarray | None = None  # (S + 1, nv) [N m] applied besides (equivalent joint moments), or None


@dataclasses.dataclass
class TrackOutputs:
    """q (F, nv) [rad] the state at each frame, plate (F,) [N] the plate actuator's force
    there, u (S, nv) [N m] the feedback of each step; stopped: the step where the state
    stopped being one (None: it ran through), bad_acc: MuJoCo reported bad accelerations."""

    q: np.ndarray
    plate: np.ndarray
    u: np.ndarray
    stopped: int | None
    bad_acc: bool


def _outputs(n_frames: int, n_steps: int, nv: int) -> TrackOutputs:
    nan = np.full((n_frames, nv), np.nan)
    return TrackOutputs(nan, np.full(n_frames, np.nan), np.zeros((n_steps, nv)), None, False)


def track_python(m: mujoco.MjModel, d: mujoco.MjData, inp: TrackInputs, diverge_rad: float) -> TrackOutputs:
    """The tracking loop in Python: the calls and arithmetic of the C loop, one by one."""
    n_steps, nv, h, w = len(inp.ctrl) - 1, m.nv, m.opt.timestep, inp.w
    out = _outputs(n_steps // inp.sub + 1, n_steps, nv)
    damp = not (m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_EULERDAMP) and bool(np.any(m.dof_damping > 0))
    M, c, rhs, vnew, y = np.zeros((nv, nv)), np.zeros(nv), np.zeros(nv), np.zeros(nv), np.zeros(nv)
    bad = int(mujoco.mjtWarning.mjWARN_BADQACC)
    if inp.lu >= 0:
        adr, nnz = m.ten_J_rowadr[inp.fdp], m.ten_J_rownnz[inp.fdp]
        cols = m.ten_J_colind[adr: adr + nnz]
    for s in range(n_steps + 1):
        qr, vr = inp.q_ref[s], inp.v_ref[s]
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))) or np.any(np.abs(d.qpos - qr) > diverge_rad):
            out.stopped = s
            return out
        d.ctrl[:] = inp.ctrl[s]
        d.qfrc_applied[:] = 0.0 if inp.qfrc is None else inp.qfrc[s]
        mujoco.mj_forward(m, d)
        if d.warning[bad].number > 0:
            out.stopped, out.bad_acc = s, True
            return out
        if s % inp.sub == 0:
            out.q[s // inp.sub] = d.qpos
            if inp.plate >= 0:
                out.plate[s // inp.sub] = d.actuator_force[inp.plate]
        if s == n_steps:
            break
        if inp.lu >= 0:
            flu = d.actuator_force[inp.lu]
            for j, col in enumerate(cols):
                d.qfrc_applied[col] -= flu * d.ten_J[adr + j]
            mujoco.mj_forwardSkip(m, d, mujoco.mjtStage.mjSTAGE_VEL, 1)
        if w > 0:
            mujoco.mj_fullM(m, d, M)
            x = w * w * (qr - d.qpos) + 2 * w * vr
            mujoco.mju_mulMatVec(c, M, x)
            B = M.copy()
            if damp:
                B[np.diag_indices(nv)] += h * m.dof_damping
            A = B + 2 * w * h * M
            mujoco.mju_mulMatVec(rhs, B, d.qvel)
            f = d.qfrc_smooth + d.qfrc_constraint
            rhs = rhs + h * f + h * c
            mujoco.mju_cholFactor(A, 0.0)
            mujoco.mju_cholSolve(vnew, A, rhs)
            mujoco.mju_mulMatVec(y, M, vnew)
            out.u[s] = c - 2 * w * y
            d.qfrc_applied[:] += out.u[s]
            mujoco.mj_forwardSkip(m, d, mujoco.mjtStage.mjSTAGE_VEL, 1)
        mujoco.mj_Euler(m, d)
    return out


_status: dict[str, str] = {}


def _declare(loaded: ctypes.CDLL) -> None:
    fn = loaded.mjf_track
    P, I, D = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
    fn.restype = I
    fn.argtypes = [P, P, I, I, P, P, P, P, D, I, I, I, P, P, P, P, D, P]


@functools.cache
def _library() -> ctypes.CDLL | None:
    lib, _status["why"] = load_library(_SOURCE, "tracking-loop", _declare)
    return lib


def loop_status() -> str:
    """'compiled', or 'python (why)': which tracking loop `track` runs."""
    _library()
    return _status["why"]


def track_compiled(m: mujoco.MjModel, d: mujoco.MjData, inp: TrackInputs, diverge_rad: float) -> TrackOutputs | None:
    """The tracking loop in C; None when the library is unavailable."""
    lib = _library()
    if lib is None:
        return None
    n_steps, nv = len(inp.ctrl) - 1, m.nv
    out = _outputs(n_steps // inp.sub + 1, n_steps, nv)
    ctrl, q_ref, v_ref = (np.ascontiguousarray(x, dtype=np.float64) for x in (inp.ctrl, inp.q_ref, inp.v_ref))
    qfrc = None if inp.qfrc is None else np.ascontiguousarray(inp.qfrc, dtype=np.float64)
    scratch = np.zeros(4 * nv * nv + 6 * nv)
    bad = ctypes.c_int(0)
    ptr = lambda x: x.ctypes.data  # noqa: E731
    stopped = lib.mjf_track(m._address, d._address, n_steps, inp.sub, ptr(ctrl), None if qfrc is None else ptr(qfrc),
                            ptr(q_ref), ptr(v_ref), float(inp.w), inp.lu,
                            inp.fdp, inp.plate, ptr(out.q), ptr(out.plate), ptr(out.u), ptr(scratch), float(diverge_rad),
                            ctypes.byref(bad))
    out.stopped = None if stopped < 0 else int(stopped)
    out.bad_acc = bool(bad.value)
    return out


def track(m: mujoco.MjModel, d: mujoco.MjData, inp: TrackInputs, diverge_rad: float, *,
          engine: str = "auto") -> tuple[TrackOutputs, str]:
    """Run the loop from d's state; engine 'compiled' (an error when unavailable),
    'python' or 'auto'. Returns the outputs and which loop ran."""
    if engine != "python":
        out = track_compiled(m, d, inp, diverge_rad)
        if out is not None:
            return out, "compiled"
        if engine == "compiled":
            raise RuntimeError(f"the compiled tracking loop is unavailable: {loop_status()}")
    return track_python(m, d, inp, diverge_rad), loop_status() if engine == "auto" else "python"
