"""The pipeline: trajectory -> inverse dynamics -> tendon forces -> joint reactions.

`iter_pipeline` runs an Experiment (mjfinger.config.experiment) in chunks of frames and
yields one RunResult per chunk (mjfinger.dynamics.run_result); mjfinger.output.results
writes them to a results folder. The fingertip load comes from mjfinger.model.contact,
the tendon-force solver from the table of mjfinger.dynamics.solvers, and the workers of
a run with --threads from mjfinger.dynamics.chunk_executors.
"""

from __future__ import annotations

import collections
import dataclasses
import hashlib
import threading
import time
from collections.abc import Callable, Iterator

import numpy as np

from mjfinger import JOINTS
from mjfinger.config.experiment import Experiment
from mjfinger.core.errors import UserError
from mjfinger.core.status import SOLVED, FrameStatus
from mjfinger.dynamics import chunk_executors
from mjfinger.dynamics.analysis_model import build_analysis_finger, install_load, model_binary
from mjfinger.dynamics.capability import CapabilityProblem
from mjfinger.dynamics.extensor import ALPHAS, ExtensorMechanism
from mjfinger.dynamics.inverse import MotionRecord, inverse_dynamics, load_mode, record_motion
from mjfinger.dynamics.muscles import MUSCLE_COLUMNS
from mjfinger.dynamics.reactions import ReactionSolver
from mjfinger.dynamics.run_result import RunResult, join_chunks
from mjfinger.dynamics.solvers import ForceSolver, emg_force_bounds
from mjfinger.io.frames import rows_text
from mjfinger.io.trajectory import Kinematics, euler_consistent_derivatives
from mjfinger.model.contact import make_load
from mjfinger.model.readings import band_epsilons, compose_moment_arms, moment_arm_function, relaxed_epsilons

CHUNK_FRAMES = 4096  # frames per pass through the pipeline: memory is one chunk, not the run
MOTION_CACHE_BYTES = 64 * 2**20  # load-free inverse-dynamics records kept for reuse in one process (_RunSetup.motion)
MOTION_RECORD_MAX_BYTES = 16 * 2**20  # ... each at most this (~2,000 frames): a long trial's chunks stream, not cached
_MOTION_CACHE: collections.OrderedDict[str, MotionRecord] = collections.OrderedDict()
_MOTION_LOCK = threading.Lock()
MAX_THREADS = 64  # `mjfinger run --threads`: each holds a model, its data and a chunk


class _RunSetup:
    """What a run sets up once and every chunk reuses: the analysis finger with its load,
    the optimisers (the active-set solver keeps its factorisations across chunks), the
    reaction solver, the moment-arm function and the readings."""

    def __init__(self, exp: Experiment, free_dofs: tuple[str, ...] = (), model_text: bool = True):
        params, traj = exp.params, exp.trajectory
        unknown = [d for d in free_dofs if d not in JOINTS]
        if unknown:
            raise ValueError(f"free_dofs: {unknown} are not joints {JOINTS}")
        self.free_columns = [JOINTS.index(d) for d in free_dofs]
        self.exp, self.params, self.traj = exp, params, traj
        self.finger = build_analysis_finger(params, traj.dt, "mujoco")
        self.load, self.fixture = make_load(params, self.finger, traj)
        # the compiled model before its load elements (which mj_inverse never reads): the
        # motion records of two runs with the same digest and kinematics are the same
        self.model_digest = hashlib.sha256(model_binary(self.finger.model)).hexdigest()
        install_load(self.finger, self.fixture, save_xml=model_text)
        self.mech = ExtensorMechanism.from_params(params)  # the muscles (lost ones, transfers: mjfinger.model.lesions)
        # the table's solver for (solver.method, solver.cost), reserves where the muscles cannot (solvers.ForceSolver),
        # on the problem in role space (with transfers: each donor in its recipient's place)
        self.forces = ForceSolver(params, self.mech.in_roles(), emg=exp.emg is not None)
        self.emg_bounds = (None if exp.emg is None else self.mech.to_roles(
            emg_force_bounds(self.mech, exp.emg, float(params.value("solver.emg_tolerance"))), axis=2))
        self.reaction_solver = ReactionSolver(self.finger)
        self.with_reactions = bool(params.value("output.reactions"))
        self.arms_of = moment_arm_function(params, self.finger)  # the analytic and fixed sources
        self.capability_problem = CapabilityProblem(params, traj.q[0]) if params.value("output.capability") else None
        self.lu_origin = params.value("model.lu_origin")
        self.reading = params.value("model.epsilon_reading")
        self.one_sided = params.value("model.band_elasticity") == "one_sided"
        self.xml, self.mjb = self.finger.model_xml, model_binary(self.finger.model)
        self.muscles = self.finger.muscles
        self.eps_first = None  # the run's first-frame band epsilons (the 'initial' reading), or the relaxed posture's
        if self.reading == "relaxed":
            self.eps_first = relaxed_epsilons(params, self.arms_of)

    def solve(self, a: int, b: int, seconds: dict[str, float]):
        """Frames a..b-1: kinematics, inverse dynamics, moment arms, epsilons, tendon forces."""
        params, finger = self.params, self.finger
        t0 = time.perf_counter()
        kc = euler_consistent_derivatives(self.traj, a, b)  # the same numbers as for the whole run
        motion, reused = self.motion(kc)
        inv = inverse_dynamics(finger, kc, self.load, first_frame=a, motion=motion)
        seconds["inverse_dynamics"] = seconds.get("inverse_dynamics", 0.0) + time.perf_counter() - t0
        bad = np.nonzero(~np.all(np.isfinite(inv.tau), axis=1))[0]
        if len(bad):
            raise UserError(f"{self.exp.origin}: inverse dynamics gave a non-finite joint moment at frame {a + bad[0]} "
                            f"(t = {kc.t[bad[0]]:.4f} s); check the trajectory for jumps")
        t1 = time.perf_counter()
        if params.value("model.moment_arm_source") == "mujoco":
            # the spatial tendons at the very states of the inverse dynamics (captured there)
            E, W = compose_moment_arms(-(inv.ten_length - finger.L0), -inv.ten_jacobian, lu_origin=self.lu_origin,
                                       network=params.value("model.force_transmission") == "network",
                                       roles=None if self.mech.roles is None else np.array(self.mech.roles))
        else:
            E, W = self.arms_of(kc.q)
        if self.eps_first is None:  # 'initial' is relative to the run's first frame, not the chunk's
            self.eps_first = band_epsilons(E[:1], "literal")[0]
        eps = band_epsilons(E, self.reading, first=self.eps_first, one_sided=self.one_sided)
        W_qp, tau_qp = W, inv.tau
        if self.free_columns:  # a study counterfactual: these joints' moment equations left out (the motion free there)
            W_qp, tau_qp = W.copy(), inv.tau.copy()
            W_qp[:, :, self.free_columns] = 0.0
            tau_qp[:, self.free_columns] = 0.0
        # the muscles alone first; reserves only for the frames they cannot do (ForceSolver)
        forces = self.forces.solve_frames(W_qp, tau_qp, eps, None if self.emg_bounds is None else self.emg_bounds[a:b])
        if self.mech.roles is not None:  # role space back to the muscles
            E, W, forces.F = (self.mech.to_roles(x) for x in (E, W, forces.F))
        seconds["tendon_forces"] = seconds.get("tendon_forces", 0.0) + time.perf_counter() - t1
        forces.info["motion_reused_frames"] = len(kc.t) if reused else 0
        return kc, inv, E, W, eps, forces, motion

    def first_frame_epsilons(self) -> None:
        """The run's first-frame band epsilons (the 'initial' reading), before any chunk."""
        if self.eps_first is None:
            self.solve(0, 1, {})

    def motion(self, kc: Kinematics) -> tuple[MotionRecord, bool]:
        """The load-free record of these frames (mjfinger.dynamics.inverse.record_motion,
        its `digest` set) and whether it was reused. A sweep's cases that differ only in the load
        or the solver options share the model and the kinematics, so their inverse-dynamics
        pass is the same: it is kept in memory (MOTION_CACHE_BYTES, records up to
        MOTION_RECORD_MAX_BYTES) under a digest of exactly what it depends on (the compiled
        model, the load's kind, the states)."""
        paths = self.reaction_solver if self.with_reactions else None
        h = hashlib.sha256(self.model_digest.encode())
        h.update(f"{load_mode(self.load)}|{paths is not None}|{kc.q.shape}".encode())
        for x in (kc.q, kc.v, kc.a):
            h.update(np.ascontiguousarray(x, dtype=float).tobytes())
        key = h.hexdigest()
        with _MOTION_LOCK:  # (the chunks of one run may be computed on several threads)
            hit = _MOTION_CACHE.get(key)
            if hit is not None:
                _MOTION_CACHE.move_to_end(key)
                return hit, True
        motion = record_motion(self.finger, kc, self.load, paths)
        motion.digest = key
        motion.cached_bytes = motion.nbytes()  # (counted once: a cached record is read only)
        if motion.cached_bytes <= MOTION_RECORD_MAX_BYTES:
            for x in (motion.qfrc_inverse, motion.passive, motion.ten_length, motion.ten_J, motion.point, motion.point_J,
                      motion.point_Jr):
                if x is not None:
                    x.setflags(write=False)  # shared between runs: read only
            with _MOTION_LOCK:
                _MOTION_CACHE[key] = motion
                while sum(m.cached_bytes for m in _MOTION_CACHE.values()) > MOTION_CACHE_BYTES:
                    _MOTION_CACHE.popitem(last=False)
        return motion, False

    def hill_activation(self, kc, inv, F: np.ndarray) -> np.ndarray:
        """The Hill activations (T, 7) giving F at the frames' tendon lengths and velocities."""
        L = inv.ten_length[:, MUSCLE_COLUMNS]
        Ldot = np.einsum("tij,tj->ti", inv.ten_jacobian[:, MUSCLE_COLUMNS], kc.v)
        return self.muscles.activation(F[:, MUSCLE_COLUMNS], L, Ldot)

    def reactions(self, kc, inv, F: np.ndarray, motion: MotionRecord) -> np.ndarray:
        """Joint reaction magnitudes [N] (T, 3) MP, PIP, DIP, from the paths recorded in the
        inverse-dynamics pass; nan with output.reactions = false."""
        if not self.with_reactions:  # not computed (nan), and not part of the finite check
            return np.full((len(kc.t), 3), np.nan)
        R = self.reaction_solver.reactions_from_record(motion.paths, F, inv.tip_force, lu_origin=self.lu_origin)
        return np.linalg.norm(R[:, ::-1], axis=2)  # DIP, PIP, MP -> MP, PIP, DIP

    def muscle_states(self, kc, inv, F: np.ndarray, b: int, seconds: dict[str, float]):
        """(activation (T, 7), excitation (T, 7) or None): F / F_max, or the Hill
        activations and the excitations that produce them (model.muscles = hill)."""
        if self.muscles is None:
            return self.mech.activations(F), None
        t4 = time.perf_counter()
        activation = self.hill_activation(kc, inv, F)
        # the excitation of the last frame needs the next frame's activation: solved
        # once more as the first frame of the next chunk (the same numbers)
        if b < len(self.traj):
            k1, i1, _, _, _, f1, _ = self.solve(b, b + 1, {})
            a_next = self.hill_activation(k1, i1, f1.F)
        else:
            a_next = activation[-1:]
        # an excitation outside 0..1 (an activation changing faster than its dynamics
        # allow) is reported in summary.json, not a failed frame: the forces are still the optimum
        excitation = self.muscles.excitation(np.vstack([activation, a_next]), self.traj.dt)[:-1]
        seconds["muscles"] = time.perf_counter() - t4
        return activation, excitation


def _flag_frames(status: list[str], *, finite: np.ndarray, activation: np.ndarray, hill: bool) -> None:
    """Mark solved frames that are no solution after all: numbers not all finite, a
    passive force above the tendon force (Hill activation < 0), or muscles too weak
    (activation > 1). status is changed in place."""
    for k in np.nonzero(~finite)[0].tolist():
        if status[k] in SOLVED:
            status[k] = FrameStatus.NONFINITE
    if hill:
        for k in np.nonzero(np.nanmin(activation, axis=1, initial=0.0) < -1e-9)[0].tolist():
            if status[k] in SOLVED:
                status[k] = FrameStatus.PASSIVE
    for k in np.nonzero(np.nanmax(activation, axis=1, initial=0.0) > 1.0 + 1e-9)[0].tolist():
        if status[k] in SOLVED:
            status[k] = FrameStatus.OVERLOAD


def _residuals(mech: ExtensorMechanism, status, W, F, alpha, reserve, tau, eps) -> dict[str, float]:
    """The chunk's largest residuals of eq. (15) [N m] and eq. (14) [N] over its solved frames."""
    ok = np.array([s in SOLVED for s in status])
    torque_res, cons_res = 0.0, 0.0
    if ok.any():
        r = np.einsum("tij,ti->tj", W[ok], F[ok]) + reserve[ok] - tau[ok]
        torque_res = float(np.max(np.abs(r)))
        cons = mech.constraint_residuals(F[ok], dict(zip(ALPHAS, alpha[ok].T)), eps[ok, 0], eps[ok, 1])
        cons_res = float(np.max(np.abs(cons)))
    return {"torque_max_Nm": torque_res, "tau_max_Nm": float(np.max(np.abs(tau))), "constraint_max_N": cons_res}


def _chunk(run: _RunSetup, a: int, b: int, setup_s: float) -> RunResult:
    """Frames a..b-1 through every stage on one _RunSetup (its own MuJoCo data and solvers)."""
    seconds = {"setup": setup_s} if a == 0 else {}
    kc, inv, E, W, eps, forces, motion = run.solve(a, b, seconds)
    F, alpha, reserve, status = forces.F, forces.alpha, forces.reserve, forces.status
    t2 = time.perf_counter()
    reactions = run.reactions(kc, inv, F, motion)
    seconds["reactions"] = time.perf_counter() - t2
    # a frame whose numbers are not all finite is never a solution
    finite = (np.all(np.isfinite(F), axis=1) & np.all(np.isfinite(alpha), axis=1)
              & (np.all(np.isfinite(reactions), axis=1) if run.with_reactions else True)
              & np.all(np.isfinite(inv.tau), axis=1))
    activation, excitation = run.muscle_states(kc, inv, F, b, seconds)
    _flag_frames(status, finite=finite, activation=activation, hill=run.muscles is not None)
    residuals = _residuals(run.mech, status, W, F, alpha, reserve, inv.tau, eps)
    capability = None
    if run.capability_problem is not None:
        t3 = time.perf_counter()
        capability = np.column_stack(run.capability_problem.along_trajectory(kc.q, inv.tip_force))
        seconds["capability"] = time.perf_counter() - t3
    return RunResult(experiment=run.exp, kin=kc, inverse=inv, E=E, W=W, F=F, alpha=alpha, reserve=reserve, status=status,
                     reactions=reactions, eps=eps, residuals=residuals, seconds=seconds, model_xml=run.xml,
                     fixture=run.fixture, model_mjb=run.mjb, solver_info=forces.info, first_frame=a, activation=activation,
                     capability=capability, excitation=excitation, muscles=run.muscles, motion_digest=motion.digest)


def iter_pipeline(exp: Experiment, *, chunk_frames: int = CHUNK_FRAMES,
                  progress: Callable[[str], None] | None = None,
                  tick: Callable[[int, int], None] | None = None, threads: int = 1,
                  free_dofs: tuple[str, ...] = (), format_frames: bool = False,
                  model_text: bool = True) -> Iterator[RunResult]:
    """The pipeline in consecutive chunks of at most `chunk_frames` frames, each a
    RunResult over its frames (`first_frame` says where it starts; residuals, seconds
    and solver_info are the chunk's). Memory is the trajectory (t, q) plus a chunk per
    worker, whatever the number of frames; write_results streams the chunks to disk.
    tick(done, total) is called after each chunk (a progress bar's update).

    threads > 1: the chunks are computed by that many workers and yielded in order
    (mjfinger.dynamics.chunk_executors: processes forked once the run is set up, or a
    thread pool where there is no fork). format_frames: the workers also format each
    chunk's frames.csv rows (frames_text), half the time of a long run. A chunk's numbers do
    not depend on which worker computed it or on the chunks before it (the run's
    first-frame band epsilons are computed first), so the frames are the same, byte for
    byte, as with one worker.

    free_dofs: joints (names of JOINTS) whose moment equations the tendon forces need not
    meet - the study's test of a cause the paper names ("the constraint of no adduction
    motion"); the residuals then report the unbalanced moment. Not a user setting.

    model_text=False: the run's model.xml text is not made (RunResult.model_xml is ''), for a
    run whose folder holds no model files (a lean sweep case): mj_saveLastXML writes the
    model to a file and reads it back, a few ms a run."""
    if chunk_frames < 1:
        raise ValueError("chunk_frames must be >= 1")
    if threads < 1:
        raise ValueError("threads must be >= 1")
    t0 = time.perf_counter()
    run = _RunSetup(exp, free_dofs, model_text)
    setup_s = time.perf_counter() - t0
    n = len(exp.trajectory)
    bounds = [(a, min(a + chunk_frames, n)) for a in range(0, n, chunk_frames)]

    def report(b: int) -> None:
        if tick is not None:
            tick(b, n)
        elif progress and n > chunk_frames:
            progress(f"  frames {b}/{n}")

    threads = min(threads, len(bounds))
    if threads == 1:
        for a, b in bounds:
            res = _chunk(run, a, b, setup_s)
            report(b)
            yield res
        return
    run.first_frame_epsilons()
    if chunk_executors.can_fork():
        def work(a: int, b: int) -> RunResult:
            # one chunk in a forked worker, sent back without what the parent holds already
            # (the experiment, the model, the fixture) and, if asked, with its frames.csv rows
            res = _chunk(run, a, b, setup_s)
            text = rows_text(res) if format_frames else None
            return dataclasses.replace(res, experiment=None, model_xml="", model_mjb=b"", fixture=None, frames_text=text)

        yield from chunk_executors.on_forked_processes(
            work, bounds, threads, report,
            lambda res: dataclasses.replace(res, experiment=run.exp, model_xml=run.xml, model_mjb=run.mjb, fixture=run.fixture))
        return
    runs = [run] + [_RunSetup(exp, free_dofs, model_text) for _ in range(threads - 1)]
    for other in runs[1:]:
        other.eps_first = run.eps_first
    yield from chunk_executors.on_threads(runs, lambda r, a, b: _chunk(r, a, b, setup_s), bounds, report)


def run_pipeline(exp: Experiment, *, progress: Callable[[str], None] | None = None,
                 chunk_frames: int = CHUNK_FRAMES, threads: int = 1, free_dofs: tuple[str, ...] = (),
                 model_text: bool = True) -> RunResult:
    """The whole run in memory (iter_pipeline's chunks joined): for analyses of a
    run's arrays. `mjfinger run` streams the chunks to disk instead."""
    return join_chunks(list(iter_pipeline(exp, chunk_frames=chunk_frames, progress=progress, threads=threads,
                                          free_dofs=free_dofs, model_text=model_text)))
