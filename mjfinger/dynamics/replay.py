"""Forward replay: drive the model with the computed tendon forces, open loop.

The run's own model (DIR/model.xml: palm elevation, gravity, Euler integrator with
timestep = frame interval) starts from the trajectory's first state and is stepped
with the tendon forces of DIR/frames.csv:

- moment_arm_source = mujoco: through the tendon actuators (a control of F newtons
  is a pull of F newtons). The lumbrical origin rides on FDP (eq. 4i, lu_origin =
  fdp), so the FDP actuator pulls F_FDP - F_LU: the FDP tendon distal to the LU
  origin, which is the part the MJCF routes, carries that force.
- analytic / fixed: as the equivalent joint moments W(q)^T F, with W evaluated at the
  replayed posture each step (analytic eqs. 4a-4k, or the constant fixed arms).

The load is re-evaluated from the replayed state each step: the spring-dashpot
fixture from the current penetration, a prescribed force from its frame. Because the
inverse dynamics used Euler-consistent derivatives (mjfinger.io.trajectory), an exact
solve replays exactly; what remains is the solver residual and the 9 significant
digits of frames.csv, integrated open loop.

Open loop, the finger held by fixed tendon forces is unstable (the flexors' moment
arms grow with flexion: a negative stiffness), with growth rates of order 200/s
(`open_loop_growth` measures them): round-off alone is amplified by ~10^28 over a
pinch, so no open-loop replay can track it. An optional feedback mode adds a
critically damped tracking loop (see `replay`); its size is reported (RMS and max,
N m, and relative to the joint moments) - never hidden.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from mjfinger import BANDS, JOINTS, MUSCLES, TENDON_INDEX, TENDONS
from mjfinger.config.experiment import run_parameters
from mjfinger.core.errors import ReplayDiverged, UserError
from mjfinger.dynamics.muscles import as_force_motors, muscle_actuators
from mjfinger.dynamics.replay_errors import error_stats, judge
from mjfinger.io.frames import check_run_folder, column_block, read_run_frames
from mjfinger.io.outdir import read_json, refuse_foreign
from mjfinger.model.contact import FingertipLoad, PlateFixture, plate_actuator_force, plate_force, silence_load_elements, unpin_load_sites
from mjfinger.model.finger import Finger, dense_tendon_jacobians, has_element, load_run_model, mujoco_warnings
from mjfinger.model.readings import moment_arm_function

T = TENDON_INDEX  # short name for the many index expressions below


@dataclasses.dataclass
class ReplayResult:
    """A forward replay of a run: times t [s] (T,), replayed and prescribed postures and fingertip forces, the feedback
    moments, and `metrics` (summary.json "replay")."""

    t: np.ndarray
    q: np.ndarray  # replayed [rad] (T, 4)
    q_ref: np.ndarray  # prescribed [rad] (T, 4)
    tip_force: np.ndarray  # replayed [N] (T, 3)
    tip_force_ref: np.ndarray  # from the inverse run [N] (T, 3)
    feedback: np.ndarray  # feedback joint moments [N m] (T, 4) (zeros open loop)
    metrics: dict


def _source_arms(summary: dict, where: Path):
    try:
        params = summary["parameters"]
        source = params["model.moment_arm_source"]["value"]
        lu_origin = params["model.lu_origin"]["value"]
    except (KeyError, TypeError):
        raise UserError(f"{where}: lacks parameters.model.moment_arm_source / model.lu_origin; expected the summary "
                        "of `mjfinger run`") from None
    if source not in ("mujoco", "fixed", "analytic") or lu_origin not in ("fdp", "fixed"):
        raise UserError(f"{where}: moment_arm_source {source!r} / lu_origin {lu_origin!r} are not mjfinger's")
    return source, lu_origin


MAX_TENDON_FORCE_N = 5000.0  # [N] far above any finger tendon (FDP's strength ~144 N): beyond it a frames.csv is damaged
TENDON_FORCE_TOL_N = 1e-6  # [N] a tendon pulls; below -this a force is a push
DIVERGED_RAD = 2 * np.pi  # a replayed angle this far from any posture: the simulation has diverged


@dataclasses.dataclass
class _RunFrames:
    """What a replay reads from a run folder, checked: t [s] (T,), the prescribed angles
    q_ref [rad] (T, 4), the tendon forces F [N] (T, 11) and the fingertip force of the
    inverse run tip_ref [N] (T, 3), with the raw columns (frames) and summary.json."""

    summary: dict
    frames: dict
    t: np.ndarray
    q_ref: np.ndarray
    F: np.ndarray
    tip_ref: np.ndarray


def _read_run(run_dir: Path) -> _RunFrames:
    """The run's frames and summary, refused (UserError) unless fully solved, finite and physical."""
    check_run_folder(run_dir, "replay", ("frames.csv", "summary.json", "model.xml"))
    summary = read_json(run_dir / "summary.json", "summary.json")
    fr = read_run_frames(run_dir, "replay")
    if np.any(fr["status"] != "ok"):
        bad = int(np.argmax(fr["status"] != "ok"))
        raise UserError(f"replay: {run_dir / 'frames.csv'} line {bad + 2}: frame status '{fr['status'][bad]}'; "
                        "only fully solved runs can be replayed")
    t = fr["t_s"]
    q_ref = np.radians(column_block(fr, "q_deg"))
    F = column_block(fr, "F")
    tip_ref = column_block(fr, "tip")
    for name, arr in (("t_s", t[:, None]), ("joint angles", q_ref), ("tendon forces", F), ("tip forces", tip_ref)):
        bad = np.nonzero(~np.all(np.isfinite(arr), axis=1))[0]
        if len(bad):
            raise UserError(f"replay: {run_dir / 'frames.csv'} line {bad[0] + 2}: non-finite {name}; replay needs a "
                            "finite, fully solved run")
    if np.any(F < -TENDON_FORCE_TOL_N) or np.any(F > MAX_TENDON_FORCE_N):  # MuJoCo would zero a control > 1e10
        k, i = np.argwhere((F < -TENDON_FORCE_TOL_N) | (F > MAX_TENDON_FORCE_N))[0]
        raise UserError(f"replay: {run_dir / 'frames.csv'} line {k + 2}: F_{TENDONS[i]}_N = {F[k, i]:g} N; a tendon pulls "
                        f"with 0 to {MAX_TENDON_FORCE_N:g} N (a run's forces lie far inside), so this is not a run's output")
    return _RunFrames(summary, fr, t, q_ref, F, tip_ref)


def _run_finger(run_dir: Path, t: np.ndarray) -> Finger:
    """The run's own model, checked to be the Euler model at the frames' interval."""
    # model.mjb holds the simulated model with every double exact; model.xml (what people
    # read and reload) rounds to ~7 digits, enough to seed the drift of unstable phases
    mjb = run_dir / "model.mjb"
    model = load_run_model(run_dir)
    try:
        finger = Finger(model)
    except UserError as exc:
        raise UserError(f"replay: {mjb if mjb.exists() else run_dir / 'model.xml'}: {exc}") from None
    if finger.model.opt.integrator != int(mujoco.mjtIntegrator.mjINT_EULER):
        raise UserError(f"replay: the model in {run_dir} does not use the Euler integrator; frames.csv holds "
                        "Euler-consistent velocities for it (rerun `mjfinger run`)")
    if not np.allclose(np.diff(t), finger.model.opt.timestep, rtol=1e-6, atol=1e-12):
        raise UserError(f"replay: frame interval of frames.csv differs from the model timestep {finger.model.opt.timestep:g} s")
    return finger


def external_loads_of(summary: dict) -> str:
    """The ExternalLoads file a run's fingertip force came from (summary.json), '' if none."""
    entry = summary.get("parameters", {}).get("load.external_loads")
    return entry.get("value", "") if isinstance(entry, dict) else ""


def _run_load(finger: Finger, run: _RunFrames, where: Path) -> FingertipLoad:
    """The run's fingertip load, re-evaluated from the replayed state: its plate, or the
    prescribed force of each frame, or none."""
    fixture = PlateFixture.from_summary(run.summary.get("fixture"), str(where))
    if fixture is not None:
        return FingertipLoad(finger, fixture=fixture)
    if np.any(run.tip_ref):  # an ExternalLoads force was refused by open_run
        return FingertipLoad(finger, prescribed=run.tip_ref)
    return FingertipLoad(finger)


def open_run(run_dir: Path) -> tuple[_RunFrames, Finger]:
    """A run folder as every replay reads it: its frames (checked), the run's own model
    (checked, _run_finger) and its postures inside the joints' ranges; a run whose force
    came from an ExternalLoads file is refused. Nothing is written before these checks,
    and no user's file is ever overwritten (refuse_foreign)."""
    run = _read_run(run_dir)
    refuse_foreign([run_dir / "replay.csv", run_dir / "replay.png"], "replay")  # before any work: never a user's file
    finger = _run_finger(run_dir, run.t)
    rom = range_of_motion(finger.model, run.t, run.q_ref)  # a run's own postures lie in the ranges: else the file was edited
    if rom["left"]:
        raise UserError(f"{run_dir / 'frames.csv'}: t = {rom['t_s']:g} s: {rom['joint']}_deg = {rom['angle_deg']:.4g} is outside "
                        f"the joint's range ({rom['range_deg'][0]:g} to {rom['range_deg'][1]:g} deg); the run folder is "
                        "damaged (rerun mjfinger run)")
    external = external_loads_of(run.summary)
    if external and PlateFixture.from_summary(run.summary.get("fixture"), str(run_dir / "summary.json")) is None:
        raise UserError(f"{run_dir / 'summary.json'}: the run's fingertip force came from load.external_loads = {external}, "
                        "applied at its own point of the distal phalanx; the replay applies a prescribed force at the "
                        "fingertip site only, so it would not replay this run")
    return run, finger


class _Stepper:
    """One Euler step of the run's model under the replay's actuation, the load
    re-evaluated from the state, and the optional tracking feedback.

    Actuation: the muscles driven by the run's excitations (open_loop_muscles, the hood
    bands by their forces), else the tendon actuators pulled with ctrl [N] (T, 11), else
    (analytic and fixed sources, network transmission) the equivalent joint moments
    arms(q)^T F. Call: (k, q, v, act) -> (q', v', act', tip force [N] (3,), feedback [N m] (4,))."""

    def __init__(self, finger: Finger, load: FingertipLoad, run: _RunFrames, v_ref: np.ndarray, *, ctrl: np.ndarray,
                 use_actuators: bool, arms, lu_origin: str, feedback_hz: float, muscles: dict | None):
        self.finger, self.load, self.F, self.ctrl = finger, load, run.F, ctrl
        self.q_ref, self.v_ref = run.q_ref, v_ref
        self.use_actuators, self.arms, self.lu_origin = use_actuators, arms, lu_origin
        self.feedback_hz, self.omega = feedback_hz, 2 * np.pi * feedback_hz
        self.muscles = muscles  # {"ids", "clamped", "act_adr", "lu_id", "fdp_tendon"} open loop with muscles
        m = finger.model
        self.dof_block = np.ix_(finger.dofadr, finger.dofadr)
        self.band_ids = finger.actuator_ids[[T[b] for b in BANDS]]
        self.band_cols = [T[b] for b in BANDS]
        self.M_full = np.zeros((m.nv, m.nv))

    def __call__(self, k: int, q: np.ndarray, v: np.ndarray, act: np.ndarray | None = None, *, feedback: bool = True):
        """mj_step1 evaluates the state (kinematics, mass matrix, velocities), the load
        and the controls are set from it, mj_step2 integrates: the same numbers as
        mj_step with the kinematics computed once."""
        finger, m, d, mus = self.finger, self.finger.model, self.finger.data, self.muscles
        d.qpos[finger.qadr], d.qvel[finger.dofadr] = q, v
        if act is not None:
            d.act[mus["act_adr"]] = act
        mujoco.mj_step1(m, d)
        f, p, _ = self.load.evaluate(k)
        qfrc = np.zeros(m.nv)
        if f.any():
            qfrc += self.load.generalized(f, p)
        if act is not None:
            d.ctrl[self.band_ids] = self.ctrl[k, self.band_cols]
            d.ctrl[mus["ids"]] = mus["clamped"][k]
            if self.lu_origin == "fdp":
                # the LU origin rides on FDP: the FDP tendon distal to it carries F_FDP - F_LU,
                # F_LU being the lumbrical's own force at this state (MuJoCo's actuation, which
                # mj_step2 repeats with the same numbers)
                mujoco.mj_fwdActuation(m, d)
                qfrc += -d.actuator_force[mus["lu_id"]] * dense_tendon_jacobians(m, d.ten_J[None])[0, mus["fdp_tendon"]]
        elif self.use_actuators:
            d.ctrl[finger.actuator_ids] = self.ctrl[k]
        else:
            d.ctrl[:] = 0.0
            qfrc[finger.dofadr] += self.arms(q).T @ self.F[k]
        u = np.zeros(4)
        if feedback and self.feedback_hz > 0:
            mujoco.mj_fullM(m, d, self.M_full)
            w = self.omega
            u = self.M_full[self.dof_block] @ (w * w * (self.q_ref[k] - q) + 2 * w * (self.v_ref[k] - v))
            qfrc[finger.dofadr] += u
        d.qfrc_applied[:] = qfrc
        mujoco.mj_step2(m, d)
        act_next = None if act is None else d.act[mus["act_adr"]].copy()
        return d.qpos[finger.qadr].copy(), d.qvel[finger.dofadr].copy(), act_next, f, u


def _muscle_drive(finger: Finger, run: _RunFrames, run_dir: Path, muscle_ids: np.ndarray) -> dict:
    """The run's excitations (clamped to 0..1 as MuJoCo clamps a control) and activations
    for an open-loop muscle replay, with the ids the step needs."""
    fr = run.frames
    excitation = column_block(fr, "u")
    activation = column_block(fr, "a")
    if not (np.all(np.isfinite(excitation)) and np.all(np.isfinite(activation))):
        raise UserError(f"replay --open-loop-muscles: {run_dir / 'frames.csv'} lacks finite u_/a_ columns; "
                        "rerun with --set model.muscles=hill")
    return {"ids": muscle_ids, "excitation": excitation, "activation": activation,
            "clamped": np.clip(excitation, 0.0, 1.0), "act_adr": finger.model.actuator_actadr[muscle_ids],
            "lu_id": muscle_ids[MUSCLES.index("LU")], "fdp_tendon": finger.tendon_ids[T["FDP"]]}


def actuation_of(run: _RunFrames, run_dir: Path) -> tuple[bool, str, np.ndarray]:
    """How a replay drives a run: (through the tendon actuators - the MJCF moment-arm source
    with the paper's transmission - or else as joint moments W^T F; the LU origin; the
    tendon actuators' pulls [N] (T, 11): F, with FDP carrying F_FDP - F_LU when the
    lumbrical's origin rides on it, the part of the tendon the MJCF routes)."""
    source, lu_origin = _source_arms(run.summary, run_dir / "summary.json")
    network = run.summary["parameters"].get("model.force_transmission", {}).get("value", "paper") == "network"
    use_actuators = source == "mujoco" and not network
    pulls = run.F.copy()
    if use_actuators and lu_origin == "fdp":
        pulls[:, T["FDP"]] -= pulls[:, T["LU"]]
    return use_actuators, lu_origin, pulls


def _equivalent_arms(summary: dict, finger: Finger):
    """q [rad] (4,) -> W (11, 4): the run's own moment-arm source and reading at the replayed posture."""
    fn = moment_arm_function(run_parameters(summary, "replay"), finger)
    return lambda q: fn(q[None])[1][0]


def exact_advice(feedback_hz: float, h: float, growth_per_s: float | None = None) -> str:
    """What to try after an exact-mode feedback replay failed, never the setting just tried:
    a bandwidth inside the explicit loop's bound (w h < 1) that beats the open-loop growth
    rate where one exists, and the tracking replay, whose step is its own."""
    w, wh = 2 * np.pi * feedback_hz, 2 * np.pi * feedback_hz * h
    track = "the tracking replay (`mjfinger replay DIR`, without --exact) steps at its own step and holds it"
    if wh > 1:
        return f"at the run's step of {1e3 * h:.3g} ms a {feedback_hz:g} Hz explicit loop has w h = {wh:.2g} > 1, unstable itself; {track}"
    if growth_per_s is not None and w < 2 * growth_per_s:
        hz = float(np.ceil(2 * growth_per_s / (2 * np.pi) / 10) * 10)
        if 2 * np.pi * hz * h < 0.8 and hz != feedback_hz:
            return (f"the open-loop growth rate reaches {growth_per_s:.3g}/s, more than half the loop's w = {w:.3g}/s; "
                    f"try --exact --feedback {hz:g}, or {track}")
    return track


def _diverged(k: int, t: np.ndarray, *, bad_acc: bool = False, open_loop: bool = True, feedback_hz: float = 0.0,
              h: float = 0.0) -> ReplayDiverged:
    return ReplayDiverged(f"replay: the simulation diverged at frame {k} (t = {t[k]:.4f} s)"
                          + (": MuJoCo reported bad accelerations" if bad_acc else "")
                          + (" - open loop this finger is unstable; the tracking replay (`mjfinger replay DIR`) holds it"
                             if open_loop else f" - {exact_advice(feedback_hz, h)}"), float(t[k]))


def _step_through(step: _Stepper, run: _RunFrames, v_ref: np.ndarray, run_dir: Path, *, activation, feedback_hz: float,
                  messages: list[str] = (), record: bool = False):
    """The Python engine: every frame stepped in turn from the first prescribed state.
    Returns the replayed angles [rad] (T, 4), tip forces [N] (T, 3), feedback [N m] (T, 4),
    activations (T, 7) or None, and the divergence {frame, t_s, bad_accelerations} or None.
    A divergence is an error (ReplayDiverged) unless `record`: then the frames from it on
    are nan. A MuJoCo warning in a replay that ran through is an error."""
    finger, t, q_ref = step.finger, run.t, run.q_ref
    m, d, n = finger.model, finger.data, len(t)
    mujoco.mj_resetData(m, d)
    q, v = q_ref[0].copy(), v_ref[0].copy()
    act = None if activation is None else activation[0].copy()
    q_out, tip_out, fb = np.zeros((n, 4)), np.zeros((n, 3)), np.zeros((n, 4))
    act_out = None if activation is None else np.zeros((n, len(MUSCLES)))
    for k in range(n):
        q_out[k] = q
        if act_out is not None:
            act_out[k] = act
        q, v, act, tip_out[k], fb[k] = step(k, q, v, act)
        # MuJoCo resets a state whose accelerations are bad (and warns): that, a
        # non-finite state or an angle a turn away is a divergence, never a result
        bad_acc = d.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)].number > 0
        if bad_acc or not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))) or np.max(np.abs(q - q_ref[k])) > DIVERGED_RAD:
            if not record:
                raise _diverged(k, t, bad_acc=bad_acc, open_loop=not feedback_hz, feedback_hz=feedback_hz,
                                h=m.opt.timestep)
            q_out[k + 1:], tip_out[k:], fb[k:] = np.nan, np.nan, np.nan  # no state from here on
            if act_out is not None:
                act_out[k + 1:] = np.nan
            return q_out, tip_out, fb, act_out, {"frame": k, "t_s": float(t[k]), "bad_accelerations": bool(bad_acc)}
    warned = [name for name, w in mujoco.mjtWarning.__members__.items() if name != "mjNWARNING"
              and d.warning[int(w)].number > 0]
    if warned:  # MuJoCo clamped or reset something: the replay is not of the run's forces
        said = f": {messages[0]}" if messages else ""
        raise UserError(f"replay: MuJoCo warned ({', '.join(warned)}{said}) while replaying {run_dir}; its result would "
                        "not be the motion of the run's forces")
    return q_out, tip_out, fb, act_out, None


def _simulate(step: _Stepper, run: _RunFrames, v_ref: np.ndarray, run_dir: Path, m_native, ctrl: np.ndarray,
              load: FingertipLoad, *, activation, feedback_hz: float, use_rollout: bool, stability: bool, messages: list, record: bool = False):
    """The replay itself, by the chosen engine, and the open-loop growth analysis: returns
    (q [rad] (T, 4), tip force [N] (T, 3), feedback [N m] (T, 4), activations (T, 7) or None,
    the load-law difference [N] or None, simulation seconds, growth, growth seconds, and
    the divergence {frame, t_s, bad_accelerations} or None). A divergence raises
    ReplayDiverged unless `record`: then the frames from it on are nan."""
    finger, t, q_ref, h = step.finger, run.t, run.q_ref, step.finger.model.opt.timestep
    m, n = finger.model, len(run.t)
    load_law_diff, act_out, diverged = None, None, None
    t_sim = time.perf_counter()
    if use_rollout:
        mujoco.mj_resetData(m, finger.data)
        q_out, tip_out, load_law_diff = _rollout_replay(m_native, finger, q_ref[0], v_ref[0], ctrl,
                                                        run.tip_ref if load.prescribed is not None else None, load.fixture)
        fb = np.zeros((n, 4))
        bad = np.nonzero(~np.all(np.isfinite(q_out), axis=1) | (np.max(np.abs(q_out - q_ref), axis=1) > DIVERGED_RAD))[0]
        if len(bad):
            if not record:
                raise _diverged(int(bad[0]), t)
            q_out[bad[0]:], tip_out[bad[0] - 1:] = np.nan, np.nan
            diverged = {"frame": int(bad[0]) - 1, "t_s": float(t[bad[0] - 1]), "bad_accelerations": False}
    else:
        q_out, tip_out, fb, act_out, diverged = _step_through(step, run, v_ref, run_dir, activation=activation,
                                                              feedback_hz=feedback_hz, messages=messages, record=record)
    sim_s = time.perf_counter() - t_sim
    t_growth = time.perf_counter()
    growth = open_loop_growth(step, q_ref, v_ref, h, act_ref=activation) if stability else None
    growth_s = time.perf_counter() - t_growth
    return q_out, tip_out, fb, act_out, load_law_diff, sim_s, growth, growth_s, diverged


def replay(run_dir: Path, *, feedback_hz: float = 0.0, open_loop_muscles: bool = False,
           stability: bool = True, engine: str = "auto", record: bool = False,
           max_error_deg: float | None = None) -> ReplayResult:
    """Replay a run. feedback_hz > 0 adds the feedback u = M(q) (w^2 e + 2 w de/dt),
    w = 2 pi feedback_hz, e = q_ref - q: a critically damped tracking loop of that
    bandwidth whatever the inertia of each joint (joint-space PD gains would need
    re-tuning per joint: the distal phalanx is ~50 times lighter than the chain).

    open_loop_muscles (a run with model.muscles = hill): the seven muscles are driven by
    the run's excitations u_<muscle> (clamped to 0..1, as MuJoCo clamps a control) from
    the activations of the first frame, and MuJoCo integrates their activations and
    forces; the hood bands keep their forces. Otherwise the muscles are switched to force
    motors and pulled with the frames' forces. stability=False skips the linearised
    growth-rate analysis (`open_loop_growth`), which is timed separately.

    engine: 'rollout' steps the run's model with mujoco.rollout, in compiled code, the
    load being the model's own load actuators (mjfinger.model.contact.LOAD_ACTUATORS); it
    serves open-loop replays through tendon actuators. 'python' steps frame by frame,
    with the load law of mjfinger.model.contact evaluated in Python (any mode). 'auto': rollout
    where it serves, else python.

    record: a divergence is recorded (metrics "diverged", nan frames from it on) instead of
    raised - the open-loop measurement of `mjfinger replay --open-loop`. max_error_deg: the
    bound a feedback replay is judged by (metrics "passed", "first_past_bound")."""
    if engine not in ("auto", "rollout", "python"):
        raise UserError(f"replay engine {engine!r}: expected auto, rollout or python")
    run_dir = Path(run_dir)
    run, finger = open_run(run_dir)
    m, h, t, q_ref = finger.model, finger.model.opt.timestep, run.t, run.q_ref
    use_actuators, lu_origin, ctrl = actuation_of(run, run_dir)
    muscle_ids = muscle_actuators(m)
    if open_loop_muscles and not len(muscle_ids):
        raise UserError(f"replay --open-loop-muscles: {run_dir} was run without Hill muscles; rerun it with "
                        "--set model.muscles=hill")
    if len(muscle_ids) and not open_loop_muscles:
        as_force_motors(m, muscle_ids)  # the tendon-force replay: each muscle a motor pulling its frame's force
    muscles = _muscle_drive(finger, run, run_dir, muscle_ids) if open_loop_muscles else None
    load = _run_load(finger, run, run_dir / "summary.json")
    arms = None if use_actuators else _equivalent_arms(run.summary, finger)
    has_load_elements = has_element(m, "actuator", "plate")
    compiled_ok = use_actuators and not feedback_hz and not open_loop_muscles and has_load_elements
    if engine == "rollout" and not compiled_ok:
        raise UserError("replay --engine rollout: serves open-loop replays through tendon actuators of a run model "
                        "with load actuators (rerun `mjfinger run`); use --engine python")
    use_rollout = compiled_ok and engine != "python"
    if has_load_elements:
        unpin_load_sites(m)  # a run model written before the fix carries the sites' stale flags
    m_native = copy.copy(m) if has_load_elements else None
    if has_load_elements:
        silence_load_elements(m)  # the Python step applies the load itself
    v_ref = np.vstack([(q_ref[1] - q_ref[0]) / h, np.diff(q_ref, axis=0) / h])
    step = _Stepper(finger, load, run, v_ref, ctrl=ctrl, use_actuators=use_actuators, arms=arms,
                    lu_origin=lu_origin, feedback_hz=feedback_hz, muscles=muscles)
    activation = muscles["activation"] if muscles else None
    with mujoco_warnings() as messages:  # judged by the warning counters, never written to MUJOCO_LOG.TXT
        q_out, tip_out, fb, act_out, load_law_diff, sim_s, growth, growth_s, diverged = _simulate(
            step, run, v_ref, run_dir, m_native, ctrl, load, activation=activation, feedback_hz=feedback_hz,
            use_rollout=use_rollout, stability=stability, messages=messages, record=record)
    metrics = _metrics(run, q_out, tip_out, fb, feedback_hz=feedback_hz, h=h, growth=growth,
                       seconds={"simulation": sim_s, "stability_analysis": growth_s},
                       actuation=("Hill muscles driven by the run's excitations (MuJoCo integrates activation and force), "
                                  "hood bands by their forces" if open_loop_muscles else
                                  "tendon actuators" if use_actuators else "equivalent joint moments W(q)^T F"),
                       engine=("mujoco.rollout (compiled), the load as the model's load actuators" if use_rollout else
                               "python, frame by frame, the load law of mjfinger.model.contact"))
    metrics["range_of_motion"] = range_of_motion(finger.model, t, q_out)
    if diverged is not None:
        metrics["diverged"] = diverged
    if max_error_deg is not None:
        judge(metrics, np.degrees(q_out - q_ref), t, max_error_deg)
        if not metrics["passed"]:
            metrics["advice"] = exact_advice(feedback_hz, h, growth["max_growth_rate_per_s"] if growth else None)
    if load_law_diff is not None:
        ref_diff, ref_frames = _native_law_on_reference(finger, load, q_ref, v_ref)
        metrics["load_law"] = {
            "difference_on_reference_max_N": ref_diff, "frames_differing_on_reference": ref_frames,
            "difference_on_replay_max_N": load_law_diff,
            "note": "the plate actuator pushes clamp(k pen + b dpen/dt, 0, inf) also just before contact, where the "
                    "explicit law of the inverse dynamics gives 0: the difference along the prescribed motion, and "
                    "along the replayed (open-loop, diverging) one",
        }
    if muscles:
        metrics["muscles"] = {
            "excitation_clamped_fraction": float(np.mean(muscles["clamped"] != muscles["excitation"])),
            "activation_error_max": float(np.nanmax(np.abs(act_out - activation))),
            "activation_error_rms": float(np.sqrt(np.nanmean((act_out - activation) ** 2))),
            "note": "activations replayed vs the run's a_<muscle>; excitations outside 0..1 are clamped (MuJoCo's "
                    "ctrlrange), so a clamped fraction > 0 means the replay cannot follow the run's activations",
        }
    return ReplayResult(t, q_out, q_ref, tip_out, run.tip_ref, fb, metrics)


ROM_TOLERANCE_DEG = 1.0  # [deg] a replay that tracks stays within 1e-6 deg of the run's postures, which lie in the ranges


def range_of_motion(m: mujoco.MjModel, t: np.ndarray, q: np.ndarray) -> dict:
    """summary.json replay "range_of_motion": whether the replayed angles q [rad] (T, 4)
    leave a joint's range of motion (the model's jnt_range, which the run's postures
    respect) by more than ROM_TOLERANCE_DEG, and where first. Open loop an unstable trial
    flails to angles no finger reaches (DIP 250 deg): that is not a motion of the finger,
    and the report must say so rather than present its angles as a replay."""
    lo, hi = (np.degrees(m.jnt_range[[m.joint(j).id for j in JOINTS]]).T)
    deg = np.degrees(q)
    beyond = np.nan_to_num(np.maximum(lo - deg, deg - hi), nan=-np.inf)  # (T, 4) > 0 outside; no state (nan): not
    out = {"left": bool(np.max(beyond) > ROM_TOLERANCE_DEG), "beyond_max_deg": float(max(np.max(beyond), 0.0)),
           "tolerance_deg": ROM_TOLERANCE_DEG}
    if out["left"]:
        k, i = (int(x) for x in np.argwhere(beyond > ROM_TOLERANCE_DEG)[0])
        out.update(t_s=float(t[k]), joint=JOINTS[i], angle_deg=float(deg[k, i]), range_deg=[float(lo[i]), float(hi[i])])
    return out


def _metrics(run: _RunFrames, q_out, tip_out, fb, *, feedback_hz: float, h: float, growth, seconds: dict,
             actuation: str, engine: str) -> dict:
    """summary.json "replay": angle, tip-force and feedback errors against the run."""
    n = len(run.t)
    return {
        "mode": "open loop" if not feedback_hz else f"feedback u = M (w^2 e + 2 w de/dt), w = 2 pi {feedback_hz:g} Hz",
        **error_stats(run, q_out, tip_out, fb),
        "actuation": actuation,
        "open_loop_stability": growth,
        "seconds": seconds,
        "realtime_factor": float(n * h / max(seconds["simulation"], 1e-12)),
        "engine": engine,
    }


def _rollout_replay(m: mujoco.MjModel, finger: Finger, q0: np.ndarray, v0: np.ndarray, ctrl: np.ndarray,
                    prescribed: np.ndarray | None, fixture: PlateFixture | None):
    """Open-loop replay in compiled code: mujoco.rollout of the run model m (its load
    actuators active) from (q0, v0) with the tendon forces ctrl (T, 11) and, for a
    prescribed load, the tip motors' forces (T, 3). Returns the angles at each frame
    [rad] (T, 4) (before its step, as the Python loop records them), the fingertip force
    [N] (T, 3), and the largest difference [N] between the plate actuator's force and
    the explicit law of mjfinger.model.contact along the replayed states (None without a plate)."""
    n = len(ctrl)
    controls = np.zeros((1, n, m.nu))
    controls[0][:, finger.actuator_ids] = ctrl
    if prescribed is not None:
        tips = [m.actuator(f"tip_{ax}").id for ax in "xyz"]
        controls[0][:, tips] = prescribed
    d = mujoco.MjData(m)
    d.qpos[finger.qadr], d.qvel[finger.dofadr] = q0, v0
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros((1, mujoco.mj_stateSize(m, spec)))
    mujoco.mj_getState(m, d, state0[0], spec)
    states, sensors = rollout.rollout(m, d, state0, controls)
    qpos = states[0][:, 1 : 1 + m.nq]  # FULLPHYSICS: time, qpos, qvel, act, ...
    q = np.vstack([q0, qpos[:-1][:, finger.qadr]])
    tip = np.zeros((n, 3)) if prescribed is None else prescribed.copy()
    diff = None
    if fixture is not None:
        adr = lambda s: m.sensor_adr[m.sensor(s).id]
        f_nat, s_h, s_rate = (sensors[0][:, adr(s)] for s in ("plate_force", "plate_height", "plate_rate"))
        r = float(m.geom_size[m.geom("fingertip_pad").id][0])
        explicit = plate_force(r - s_h, -s_rate, fixture.stiffness, fixture.damping)
        tip = f_nat[:, None] * np.asarray(fixture.normal)
        diff = float(np.max(np.abs(f_nat - explicit)))
    return q, tip, diff


def _native_law_on_reference(finger: Finger, load: FingertipLoad, q_ref: np.ndarray, v_ref: np.ndarray):
    """Largest difference [N] between the plate actuator's law and the explicit law of
    mjfinger.model.contact along the prescribed states, and the number of frames that differ."""
    fx, m, d = load.fixture, finger.model, finger.data
    jacp = np.zeros((3, m.nv))
    worst, count = 0.0, 0
    for q, v in zip(q_ref, v_ref):
        d.qpos[finger.qadr], d.qvel[finger.dofadr] = q, v
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        c = d.geom_xpos[load.pad_geom]
        mujoco.mj_jac(m, d, jacp, None, c, load.distal_body)
        pen = load.pad_radius - float(fx.normal @ (c - fx.point))
        rate = -float(fx.normal @ (jacp @ d.qvel))
        native = float(plate_actuator_force(pen, rate, fx.stiffness, fx.damping))
        explicit = float(plate_force(pen, rate, fx.stiffness, fx.damping))
        if native != explicit:
            count += 1
            worst = max(worst, abs(native - explicit))
    return worst, count


def open_loop_growth(step, q_ref: np.ndarray, v_ref: np.ndarray, h: float, *, every: int = 10,
                     act_ref: np.ndarray | None = None) -> dict:
    """How fast errors grow when the finger is driven open loop: by fixed tendon
    forces, or (act_ref, the run's activations (T, 7)) by fixed muscle excitations, the
    activations then part of the state.

    Linearises the Euler step about the prescribed state (central differences, load
    re-evaluated, feedback off) every `every` frames; log|lambda|/h of the largest
    eigenvalue of the step Jacobian (8x8, or 15x15 with the activations) is the local
    growth rate [1/s]. Its integral over the trial is the natural log of the worst-case
    amplification of any perturbation (round-off included) in open loop."""
    n = len(q_ref)
    rates, times = [], []
    eps = 1e-7
    na = 0 if act_ref is None else act_ref.shape[1]
    dim = 8 + na

    def advance(k, x):
        qn, vn, an, _, _ = step(k, x[:4], x[4:8], x[8:] if na else None, feedback=False)
        return np.concatenate([qn, vn] + ([an] if na else []))

    for k in range(0, n - 1, every):
        x0 = np.concatenate([q_ref[k], v_ref[k]] + ([act_ref[k]] if na else []))
        A = np.zeros((dim, dim))
        for i in range(dim):
            dx = np.zeros(dim)
            dx[i] = eps * (1.0 / h if 4 <= i < 8 else 1.0)
            A[:, i] = (advance(k, x0 + dx) - advance(k, x0 - dx)) / (2 * dx[i])
        rho = float(np.max(np.abs(np.linalg.eigvals(A))))
        rates.append(np.log(max(rho, 1e-300)) / h)
        times.append(k * h)
    rates = np.array(rates)
    log_amp = float(np.sum(np.clip(rates, 0, None)) * every * h)
    return {
        "max_growth_rate_per_s": float(rates.max()), "t_of_max_s": float(times[int(np.argmax(rates))]),
        "unstable_fraction": float(np.mean(rates > 0)),
        "rates_per_s": rates.tolist(), "times_s": times,
        "log10_amplification": log_amp / np.log(10.0),
        "note": ("largest eigenvalue of the linearised Euler step with the "
                 + ("muscle excitations held (state: angles, velocities, activations); " if na else "tendon forces held; ")
                 + "10^log10_amplification is how much a round-off error can grow over the trial open loop"),
    }
