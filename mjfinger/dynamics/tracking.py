"""The tracking replay: a run's tendon forces drive the model at its own physics step,
with a tracking loop that holds the trial, in compiled code (`mjfinger replay DIR`).

Today's exact replay (mjfinger.dynamics.replay, `--exact`) steps at the trial's frame
interval, so the trial's sampling rate decides whether any feedback gain can hold a
finger that is unstable open loop (growth rates of several hundred per second). Here:

- The step h is the frame interval divided into the fewest equal steps no longer than
  the requested timestep (DEFAULT_TIMESTEP_S), with MuJoCo's Euler integrator.
- The computed tendon forces (or a Hill run's excitations), a prescribed fingertip
  force and the analytic sources' equivalent joint moments are interpolated linearly
  between frames (a first-order hold): the inverse dynamics computed each frame's
  forces for that frame's instant, not for the interval after it.
- The reference between frames is the not-a-knot cubic spline through the frames'
  angles, its derivative the reference velocity: smooth, through every frame, its
  acceleration linear between frames as the interpolated forces' is.
- The loop u = M(q) (w^2 e + 2 w de/dt), w = 2 pi feedback_hz, with implicit damping
  (mjfinger.dynamics.tracking_loop): stable on its own for w h < 4.83; it holds the
  finger when w exceeds the open-loop growth rate (DEFAULT_FEEDBACK_HZ, 200 Hz:
  w = 1257/s against at most ~610/s measured, the six-fold pinch's).
- The error is measured at the trial's frames; the feedback's share of the moments is
  what the computed forces alone leave unexplained. A replay past max_error_deg fails.

The analytic and fixed moment-arm sources act as joint moments W^T F; here W is taken at
the reference posture of each step (the analytic arms are not in compiled code), where
the exact replay evaluates it at the replayed posture: with the loop holding the angles
to the bound, the difference is second order in the error.
"""

from __future__ import annotations

import copy
import time
from pathlib import Path

import mujoco
import numpy as np

from mjfinger import JOINTS
from mjfinger.core.errors import UserError
from mjfinger.dynamics.muscles import as_force_motors, muscle_actuators
from mjfinger.dynamics.replay import (
    DIVERGED_RAD,
    ReplayResult,
    _equivalent_arms,
    _muscle_drive,
    actuation_of,
    open_run,
    range_of_motion,
    replay,
)
from mjfinger.dynamics.replay_errors import error_stats, judge
from mjfinger.dynamics.tracking_loop import WH_BOUND, TrackInputs, track
from mjfinger.model.contact import PlateFixture, unpin_load_sites
from mjfinger.model.finger import Finger, has_element, mujoco_warnings

DEFAULT_TIMESTEP_S = 0.0005
"""[s] The tracking replay's longest physics step: resolves the pulp's spring-dashpot
(800 N/m on a ~5 g fingertip: 400 rad/s, so omega h = 0.2) and the fastest open-loop
growth measured (~610/s, docs/forward_validation.md), and puts the default loop at
w h = 0.63, inside WH_BOUND."""
DEFAULT_FEEDBACK_HZ = 200.0
"""[Hz] The default loop bandwidth: w = 1257/s, about twice the fastest open-loop growth
rate measured on the trials of docs/forward_validation.md (~610/s; the loop holds a mode
of growth rate lambda when w > lambda)."""
DEFAULT_MAX_ERROR_DEG = 2.0
"""[deg] A tracking replay whose angle error at a frame passes this fails (exit 5)."""
GROWTH_SAMPLES = 24  # frames at which the continuous open-loop growth rate is evaluated
EXIT_PAST_BOUND = 5


def _steps(t: np.ndarray, timestep_s: float) -> tuple[int, float]:
    """(steps per frame, step [s]): the frame interval in the fewest equal steps <= timestep_s."""
    H = float(t[1] - t[0])
    sub = max(1, int(np.ceil(H / timestep_s - 1e-9)))
    return sub, H / sub


def _per_step(values: np.ndarray, sub: int) -> np.ndarray:
    """Frame values (T, n) linearly interpolated to every step start ((T - 1) sub + 1, n)."""
    n = len(values)
    s = np.arange((n - 1) * sub + 1)
    k, theta = np.minimum(s // sub, n - 1), (s % sub / sub)[:, None]
    k1 = np.minimum(k + 1, n - 1)
    return values[k] + theta * (values[k1] - values[k])


def _reference(t: np.ndarray, q_ref: np.ndarray, sub: int) -> tuple[np.ndarray, np.ndarray]:
    """The spline reference (angles [rad], velocities [rad/s]) at every step start."""
    from scipy.interpolate import CubicSpline

    ts = t[0] + (t[1] - t[0]) * np.arange((len(t) - 1) * sub + 1) / sub
    spline = CubicSpline(t, q_ref, axis=0)
    q = spline(ts)
    q[::sub] = q_ref  # through every frame, exactly
    return q, spline(ts, 1)


def continuous_growth(m: mujoco.MjModel, d: mujoco.MjData, q: np.ndarray, v: np.ndarray, ctrl: np.ndarray,
                      qfrc: np.ndarray | None, times: np.ndarray) -> dict:
    """The open-loop growth rate [1/s] of the continuous dynamics at a few frames: the
    largest real part of the eigenvalues of d(q, v)/dt linearised about each frame's
    state (central differences of mj_forward's acceleration; the actuation held, the
    activations too). It is the rate the loop must beat (w > rate); a step's own
    growth rate (mjfinger.dynamics.replay.open_loop_growth) depends on the step."""
    nv, rates = m.nv, []
    eps = 1e-6
    for k in range(len(q)):
        J = np.zeros((nv, 2 * nv))
        for i in range(2 * nv):
            acc = []
            for sign in (1.0, -1.0):
                d.qpos[:], d.qvel[:] = q[k], v[k]
                (d.qpos if i < nv else d.qvel)[i % nv] += sign * eps
                d.ctrl[:] = ctrl[k]
                d.qfrc_applied[:] = 0.0 if qfrc is None else qfrc[k]
                mujoco.mj_forward(m, d)
                acc.append(d.qacc.copy())
            J[:, i] = (acc[0] - acc[1]) / (2 * eps)
        A = np.block([[np.zeros((nv, nv)), np.eye(nv)], [J]])
        rates.append(float(np.max(np.linalg.eigvals(A).real)))
    rates = np.array(rates)
    return {"max_rate_per_s": float(rates.max()), "t_of_max_s": float(times[int(np.argmax(rates))]),
            "rates_per_s": rates.tolist(), "times_s": times.tolist(),
            "note": "largest real part of the eigenvalues of the continuous dynamics linearised about the "
                    "trial's frames, the actuation held: the loop holds the finger when 2 pi feedback_hz exceeds it"}


def check_settings(feedback_hz: float, h: float, where: str = "replay") -> None:
    """Refuse, before any work, a loop that is unstable on its own at this step."""
    wh = 2 * np.pi * feedback_hz * h
    if wh >= WH_BOUND:
        h_ok = 0.5 * WH_BOUND / (2 * np.pi * feedback_hz)
        raise UserError(f"{where}: --feedback {feedback_hz:g} at a step of {1e3 * h:.4g} ms gives w h = {wh:.3g}, past the "
                        f"loop's stability bound {WH_BOUND:.3g}; give --timestep {h_ok:.2g} or less")


def _advice(feedback_hz: float, h: float, growth: dict) -> str:
    """What to try after a replay past its bound: never the setting just tried."""
    lam, w = growth["max_rate_per_s"], 2 * np.pi * feedback_hz
    if w < 2 * lam:
        hz = float(np.ceil(2 * lam / (2 * np.pi) / 10) * 10)
        step = "" if 2 * np.pi * hz * h < 0.5 * WH_BOUND else f" --timestep {0.5 * WH_BOUND / (2 * np.pi * hz):.2g}"
        return (f"the open-loop growth rate reaches {lam:.3g}/s (t = {growth['t_of_max_s']:.3g} s), more than half the loop's "
                f"w = {w:.3g}/s; try --feedback {hz:g}{step}")
    return (f"the loop (w = {w:.3g}/s) beats the open-loop growth rate ({lam:.3g}/s), so the step is too long for the "
            f"model's own dynamics (the pulp's spring); try --timestep {h / 4:.2g}")


def _drive(finger: Finger, run, run_dir: Path, sub: int):
    """The per-step controls (S + 1, nu), the applied generalized force (S + 1, nv) or None,
    the muscles' drive (a Hill run) or None, and the actuation's description."""
    m = finger.model
    use_actuators, lu_origin, pulls = actuation_of(run, run_dir)
    muscle_ids = muscle_actuators(m)
    muscles = _muscle_drive(finger, run, run_dir, muscle_ids) if len(muscle_ids) and use_actuators else None
    if len(muscle_ids) and muscles is None:
        as_force_motors(m, muscle_ids)
    ctrl = np.zeros((len(run.t), m.nu))
    qfrc = None
    if use_actuators:
        ctrl[:, finger.actuator_ids] = pulls
        if muscles is not None:  # the muscles' columns are their excitations
            ctrl[:, muscles["ids"]] = muscles["clamped"]
        actuation = ("Hill muscles driven by the run's excitations (MuJoCo integrates activation and force), hood bands "
                     "by their forces" if muscles is not None else "tendon actuators")
    else:
        arms = _equivalent_arms(run.summary, finger)
        qfrc_frames = np.zeros((len(run.t), m.nv))
        qfrc_frames[:, finger.dofadr] = np.array([arms(q).T @ f for q, f in zip(run.q_ref, run.F)])
        actuation = "equivalent joint moments W(q_ref)^T F, the arms at the reference posture"
    if load_prescribed(run):
        ctrl[:, [m.actuator(f"tip_{ax}").id for ax in "xyz"]] = run.tip_ref
    ctrl_steps = _per_step(ctrl, sub)
    if muscles is not None:
        ctrl_steps[:, muscles["ids"]] = np.clip(ctrl_steps[:, muscles["ids"]], 0.0, 1.0)
    if not use_actuators:
        qfrc = _per_step(qfrc_frames, sub)
    return ctrl_steps, qfrc, muscles, lu_origin, actuation


def load_prescribed(run) -> bool:
    """Whether the run's fingertip force is prescribed (no plate, a nonzero tip force)."""
    return run.summary.get("fixture") is None and bool(np.any(run.tip_ref))


def tracking_replay(run_dir: Path, *, timestep_s: float = DEFAULT_TIMESTEP_S, feedback_hz: float = DEFAULT_FEEDBACK_HZ,
                    max_error_deg: float = DEFAULT_MAX_ERROR_DEG, engine: str = "auto",
                    keep: dict | None = None) -> ReplayResult:
    """Replay a run at its own physics step with the tracking loop (module doc). The
    result's metrics say whether it held (`passed`) and, if not, where it first left the
    bound and what to try; the caller decides the exit status. keep: a dict that receives
    the loop's model, inputs and initial state (model, inputs, q0, v0: what `mjfinger
    bench` times bare mujoco.rollout on, and what the tests replay by hand)."""
    run_dir = Path(run_dir)
    run, finger = open_run(run_dir)  # the run's own model: Euler, its step the frame interval (uniform)
    t, q_ref, m = run.t, run.q_ref, finger.model
    sub, h = _steps(t, timestep_s)
    check_settings(feedback_hz, h)
    m.opt.timestep = h
    fixture = PlateFixture.from_summary(run.summary.get("fixture"), str(run_dir / "summary.json"))
    if has_element(m, "actuator", "plate"):
        unpin_load_sites(m)
        if fixture is None:
            m.actuator_biasprm[m.actuator("plate").id, :3] = 0.0  # no plate in this run
    ctrl, qfrc, muscles, lu_origin, actuation = _drive(finger, run, run_dir, sub)
    qs, vs = _reference(t, q_ref, sub)
    nv = m.nv
    q_steps, v_steps = np.zeros((len(qs), nv)), np.zeros((len(qs), nv))
    q_steps[:, finger.dofadr], v_steps[:, finger.dofadr] = qs, vs
    hill = muscles is not None and lu_origin == "fdp"
    inp = TrackInputs(ctrl, q_steps, v_steps, sub, 2 * np.pi * feedback_hz,
                      lu=int(muscles["lu_id"]) if hill else -1, fdp=int(muscles["fdp_tendon"]) if hill else -1,
                      plate=m.actuator("plate").id if fixture is not None else -1, qfrc=qfrc)
    d = mujoco.MjData(m)
    with mujoco_warnings() as messages:
        pick = np.unique(np.linspace(0, len(t) - 1, GROWTH_SAMPLES).astype(int))
        growth = continuous_growth(copy.copy(m), mujoco.MjData(m), q_steps[pick * sub], v_steps[pick * sub],
                                   ctrl[pick * sub], None if qfrc is None else qfrc[pick * sub], t[pick])
        mujoco.mj_resetData(m, d)
        d.qpos[:], d.qvel[:] = q_steps[0], v_steps[0]
        if muscles is not None:
            d.act[muscles["act_adr"]] = muscles["activation"][0]
        if keep is not None:
            keep.update(model=m, inputs=inp, q0=d.qpos.copy(), v0=d.qvel.copy(), act0=d.act.copy())
        t0 = time.perf_counter()
        out, ran = track(m, d, inp, DIVERGED_RAD, engine=engine)
        sim_s = time.perf_counter() - t0
    warned = [name for name, w in mujoco.mjtWarning.__members__.items()
              if name not in ("mjNWARNING", "mjWARN_BADQACC") and d.warning[int(w)].number > 0]
    if warned and out.stopped is None:  # MuJoCo clamped or reset something: not a replay of the run's forces
        raise UserError(f"replay: MuJoCo warned ({', '.join(warned)}{': ' + messages[0] if messages else ''}) while "
                        f"replaying {run_dir}; its result would not be the motion of the run's forces")
    q_out = out.q[:, finger.dofadr]
    tip = np.zeros((len(t), 3))
    if fixture is not None:
        tip = out.plate[:, None] * np.asarray(fixture.normal)
    elif load_prescribed(run):
        tip = run.tip_ref.copy()
    metrics = _metrics(run, q_out, tip, out, sub=sub, h=h, feedback_hz=feedback_hz, max_error_deg=max_error_deg,
                       growth=growth, sim_s=sim_s, actuation=actuation, ran=ran)
    if muscles is not None:
        metrics["muscle_drive"] = {
            "excitation_clamped_fraction": float(np.mean(muscles["clamped"] != muscles["excitation"])),
            "note": "the run's excitations drive the Hill muscles (clamped to 0..1, MuJoCo's ctrlrange) and the loop "
                    "adds its moments on top; a clamped fraction > 0 leaves part of the run's forces to the loop"}
    if not metrics["passed"]:
        metrics["advice"] = _advice(feedback_hz, h, growth)
    metrics["range_of_motion"] = range_of_motion(m, t, np.where(np.isfinite(q_out), q_out, q_ref))
    return ReplayResult(t, q_out, q_ref, tip, run.tip_ref, out.u[::sub][:, finger.dofadr] if len(out.u) else
                        np.zeros((len(t), 4)), metrics)


def _metrics(run, q_out, tip, out, *, sub, h, feedback_hz, max_error_deg, growth, sim_s, actuation, ran) -> dict:
    """summary.json "replay" of a tracking replay (docs/interface.md)."""
    tau = np.stack([run.frames[f"tau_{j}_Nm"] for j in JOINTS], axis=1)
    tau_rms = max(float(np.sqrt(np.mean(tau**2))), 1e-12)
    metrics = {
        "mode": f"tracking: feedback u = M (w^2 e + 2 w de/dt), w = 2 pi {feedback_hz:g} Hz, damping implicit, "
                f"step {h * 1e3:.4g} ms ({sub} per frame)",
        "timestep_s": h, "steps_per_frame": sub, "feedback_hz": feedback_hz,
        "wh": 2 * np.pi * feedback_hz * h, "wh_bound": WH_BOUND,
        "interpolation": "forces, excitations and prescribed loads linear between frames; reference angles a "
                         "not-a-knot cubic spline through the frames; errors at the frames",
        **error_stats(run, q_out, tip, out.u),  # the feedback of every step
        "feedback_share_rms": float(np.sqrt(np.mean(out.u**2)) / tau_rms),
        "actuation": actuation,
        "open_loop_growth": growth,
        "seconds": {"simulation": sim_s},
        "realtime_factor": float((len(run.t) - 1) * sub * h / max(sim_s, 1e-12)),
        "engine": f"tracking loop, {ran}",
    }
    judge(metrics, np.degrees(q_out - run.q_ref), run.t, max_error_deg)
    if out.stopped is not None:
        k = out.stopped // sub
        metrics["diverged"] = {"frame": int(k), "t_s": float(run.t[0] + out.stopped * h), "bad_accelerations": out.bad_acc}
    return metrics


def replay_with_options(run_dir: Path, *, feedback_hz: float | None = None, timestep_s: float | None = None,
                        max_error_deg: float | None = None, exact: bool = False, open_loop: bool = False,
                        open_loop_muscles: bool = False, engine: str = "auto") -> ReplayResult:
    """`mjfinger replay`'s modes (docs/interface.md): with no option the tracking replay;
    `exact` the explicit loop of feedback_hz at the run's step; `open_loop` (or
    `open_loop_muscles`) the open-loop measurement, its divergence recorded, never raised.
    None: the option was not given. A combination that would leave an option idle is
    refused (UserError)."""
    measured = open_loop or open_loop_muscles
    if open_loop and open_loop_muscles:
        raise UserError("--open-loop and --open-loop-muscles: give one (the muscle replay is open loop too)")
    if measured and feedback_hz is not None:
        raise UserError(f"--{'open-loop' if open_loop else 'open-loop-muscles'} and --feedback: the open-loop "
                        "measurement has no feedback; give one of them")
    if measured or exact:
        what = "--open-loop" if open_loop else "--open-loop-muscles" if open_loop_muscles else "--exact"
        if timestep_s is not None:
            raise UserError(f"{what} and --timestep: that mode steps at the run's frame interval; leave one out")
        if measured and max_error_deg is not None:
            raise UserError(f"{what} and --max-error-deg: the open-loop measurement is judged by no bound (it reports "
                            "its divergence); leave one out")
        if exact and feedback_hz is None:
            raise UserError("--exact needs --feedback HZ (the explicit loop at the run's step, w h < 1); "
                            "the open-loop measurement is --open-loop")
        if engine == "compiled":
            raise UserError(f"{what} --engine compiled: that mode runs on rollout or python; the compiled tracking loop "
                            "is the default mode's")
        return replay(run_dir, feedback_hz=feedback_hz or 0.0, open_loop_muscles=open_loop_muscles, engine=engine,
                      record=True, max_error_deg=None if measured else (max_error_deg or DEFAULT_MAX_ERROR_DEG))
    if engine == "rollout":
        raise UserError("--engine rollout: serves the open-loop measurement (--open-loop); the tracking replay "
                        "runs on compiled or python")
    return tracking_replay(run_dir, timestep_s=timestep_s or DEFAULT_TIMESTEP_S,
                           feedback_hz=feedback_hz or DEFAULT_FEEDBACK_HZ,
                           max_error_deg=max_error_deg or DEFAULT_MAX_ERROR_DEG, engine=engine)
