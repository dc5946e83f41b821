"""The pipeline: trajectory -> inverse dynamics -> tendon forces -> joint reactions.

`iter_pipeline` runs an Experiment (mjfinger.config.experiment) in chunks of frames and
yields one RunResult per chunk; mjfinger.output.results writes them to a results folder.
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import dataclasses
import hashlib
import itertools
import multiprocessing
import queue
import sys
import threading
import time
from collections.abc import Callable, Iterator

import numpy as np

from mjfinger import JOINTS
from mjfinger.config.experiment import LOAD_DIRECTIONS, Experiment
from mjfinger.core.children import raise_if_interrupted, submit_held, worker_start
from mjfinger.core.errors import InputFileError, UserError
from mjfinger.core.params import ParameterSet
from mjfinger.core.status import SOLVED, FrameStatus
from mjfinger.dynamics.analysis_model import build_analysis_finger, install_load, model_binary
from mjfinger.dynamics.capability import CapabilityProblem
from mjfinger.dynamics.extensor import ALPHAS, ExtensorMechanism
from mjfinger.dynamics.inverse import InverseResult, MotionRecord, inverse_dynamics, load_mode, record_motion
from mjfinger.dynamics.muscles import MUSCLE_COLUMNS, MuscleArchitecture
from mjfinger.dynamics.reactions import ReactionSolver
from mjfinger.dynamics.solvers import ForceSolver, emg_force_bounds
from mjfinger.io.frames import rows_text
from mjfinger.io.trajectory import Kinematics, Trajectory, euler_consistent_derivatives, tip_force_max
from mjfinger.model.contact import FingertipLoad, PlateFixture, external_load_in_world
from mjfinger.model.finger import Finger
from mjfinger.model.readings import band_epsilons, compose_moment_arms, moment_arm_function, relaxed_epsilons


@dataclasses.dataclass
class RunResult:
    """One chunk of a run (iter_pipeline) or the whole of it: kinematics, inverse dynamics, moment arms, tendon forces,
    alphas, reserves and joint reactions of its T frames."""

    experiment: Experiment
    kin: Kinematics
    inverse: InverseResult
    E: np.ndarray  # excursions [m] (T, 11), of the moment-arm source in use
    W: np.ndarray  # moment arms used in the solve [m/rad] (T, 11, 4)
    F: np.ndarray  # tendon forces [N] (T, 11)
    alpha: np.ndarray  # (T, 3) LU, UI, LE
    reserve: np.ndarray  # (T, 4) [N m]
    status: list[str]
    reactions: np.ndarray  # (T, 3) magnitudes MP, PIP, DIP [N]
    eps: np.ndarray  # (T, 2) eps_RB, eps_UB [m]
    residuals: dict[str, float]
    seconds: dict[str, float]
    model_xml: str
    fixture: PlateFixture | None
    model_mjb: bytes = b""
    solver_info: dict = dataclasses.field(default_factory=dict)
    first_frame: int = 0  # index of kin.t[0] in the run (iter_pipeline's chunks)
    activation: np.ndarray | None = None  # (T, 7), MUSCLES order: F / F_max, or with model.muscles = hill the Hill activation
    excitation: np.ndarray | None = None  # (T, 7) the excitations that give `activation` (model.muscles = hill)
    muscles: MuscleArchitecture | None = None  # the Hill muscles of the run's model (model.muscles = hill)
    capability: np.ndarray | None = None  # (T, 2): largest force along the load [N], the task's share (output.capability)
    motion_digest: str = ""  # sha256 of what the inverse-dynamics pass depends on (_RunSetup.motion): equal = the same pass
    frames_text: str | None = None  # the chunk's frames.csv rows, formatted by a chunk worker (iter_pipeline), else None














def make_load(params: ParameterSet, finger: Finger, traj: Trajectory) -> tuple[FingertipLoad, PlateFixture | None]:
    """The fingertip load of the experiment: plate fixture, finger-frame force, CSV force or none."""
    scale = float(params.value("load.force_scale"))
    if traj.external is not None:  # an OpenSim ExternalForce: its own point on the distal phalanx
        force, point = external_load_in_world(finger, traj.q, traj.external)
        _check_tip_force(np.linalg.norm(force, axis=1).max() * scale, scale, "the ExternalForce")
        _check_on_distal(finger, traj.q, point)
        return FingertipLoad(finger, prescribed=force * scale, prescribed_point=point), None
    if traj.tip_force is not None:
        _check_tip_force(np.linalg.norm(traj.tip_force, axis=1).max() * scale, scale, "the trajectory's tip_f*_N columns")
        return FingertipLoad(finger, prescribed=traj.tip_force * scale), None
    kind = params.value("load.kind") if "load.kind" in params else "none"
    if kind == "none":
        return FingertipLoad(finger), None
    if kind == "plate":
        # place the plate (normal up, world z) so that the final posture compresses the
        # pulp by target/k: the static force is then the target (before force_scale)
        k, b = params.si("load.stiffness_N_per_m"), params.si("load.damping_Ns_per_m")
        target = params.si("load.target_force_N")
        if not k > 0:
            raise UserError(f"load.stiffness_N_per_m = {k:g}: expected a positive pulp stiffness in N/m")
        if b < 0 or target < 0:
            raise UserError("load.damping_Ns_per_m and load.target_force_N must be >= 0")
        _check_tip_force(target * scale, scale, "load.target_force_N")
        probe = FingertipLoad(finger)
        if target / k > probe.pad_radius:  # the plate would stand inside the distal phalanx
            raise UserError(f"load.target_force_N / load.stiffness_N_per_m = {target:g} N / {k:g} N/m: the pulp would be "
                            f"compressed {1e3 * target / k:.3g} mm, more than the pad's radius ({1e3 * probe.pad_radius:.3g} mm); "
                            "expected a stiffer pulp or a smaller force")
        finger.set_posture(traj.q[-1])
        c = finger.data.geom_xpos[probe.pad_geom].copy()
        direction = params.value("load.direction") if "load.direction" in params else "vertical"
        if direction == "vertical":
            normal = np.array([0.0, 0.0, 1.0])
        elif direction == "pad_normal":  # plate square to the pulp: force along the distal dorsal axis
            dist = finger.model.body("distal").id
            normal = finger.data.xmat[dist].reshape(3, 3)[:, 2].copy()
        else:
            raise InputFileError(f"load.direction = {direction!r}; expected one of {', '.join(LOAD_DIRECTIONS)}")
        # surface point: the pad's lowest point at the final posture, moved into the pad by target/k
        point = c - (probe.pad_radius - target / k) * normal
        fixture = PlateFixture(point=point, normal=normal, stiffness=k, damping=b).scaled(scale)
        return FingertipLoad(finger, fixture=fixture), fixture
    if kind == "finger_frame":
        # force fixed in the distal phalanx frame: normal pushes the pad dorsally (+z),
        # tangential opposes the pad's ulnar travel (+y, radial)
        local = np.array([0.0, params.si("load.tangential_N"), params.si("load.normal_N")]) * scale
        _check_tip_force(float(np.linalg.norm(local)), scale, "load.normal_N and load.tangential_N")
        dist = finger.model.body("distal").id
        forces = np.zeros((len(traj.t), 3))
        for i, q in enumerate(traj.q):
            finger.set_posture(q)
            forces[i] = finger.data.xmat[dist].reshape(3, 3) @ local
        return FingertipLoad(finger, prescribed=forces), None
    raise InputFileError(f"load.kind = {kind!r}; expected none, plate or finger_frame")


def _check_tip_force(largest_N: float, scale: float, what: str) -> None:
    """The fingertip force a run applies, after load.force_scale, within the domain of a
    human fingertip force (load.target_force_N's): the scale must not carry it past."""
    f_max = tip_force_max()
    if not largest_N <= f_max:
        raise UserError(f"load.force_scale = {scale:g}: {what} scaled reach {largest_N:.4g} N at the fingertip; expected at "
                        f"most {f_max:g} N (the domain of load.target_force_N, parameters.toml)")


def _check_on_distal(finger: Finger, q: np.ndarray, point: np.ndarray) -> None:
    """An ExternalForce's point (T, 3) [m] on the distal phalanx: within the phalanx's
    length (its origin to the fingertip) of the fingertip at every frame."""
    tip = finger.model.site("fingertip").id
    length = float(np.linalg.norm(finger.model.site_pos[tip]))  # the fingertip site in the distal frame
    for k, qk in enumerate(q):
        finger.set_posture(qk)
        d = float(np.linalg.norm(point[k] - finger.data.site_xpos[tip]))
        if not d <= length:
            raise UserError(f"the ExternalForce's point at frame {k} lies {1e3 * d:.4g} mm from the fingertip; expected a point "
                            f"on the distal phalanx, within its length ({1e3 * length:.3g} mm) of the tip")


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
        if motion.nbytes() <= MOTION_RECORD_MAX_BYTES:
            for x in (motion.qfrc_inverse, motion.passive, motion.ten_length, motion.ten_J, motion.point, motion.point_J,
                      motion.point_Jr):
                if x is not None:
                    x.setflags(write=False)  # shared between runs: read only
            with _MOTION_LOCK:
                _MOTION_CACHE[key] = motion
                while sum(m.nbytes() for m in _MOTION_CACHE.values()) > MOTION_CACHE_BYTES:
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
    return RunResult(run.exp, kc, inv, E, W, F, alpha, reserve, status, reactions, eps, residuals, seconds, run.xml,
                     run.fixture, run.mjb, forces.info, first_frame=a, activation=activation, capability=capability,
                     excitation=excitation, muscles=run.muscles, motion_digest=motion.digest)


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

    threads > 1: the chunks are computed by that many workers and yielded in order. On
    Linux they are processes forked from this one once the run is set up (each inherits
    the model, its data and the solvers): the per-frame and per-round Python of the
    pipeline holds the GIL, so threads run it no faster than one (benchmarks/bench_threads.py).
    format_frames: the workers also format each chunk's frames.csv rows (frames_text),
    half the time of a long run. Elsewhere (no fork) a thread pool. A chunk's numbers do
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
    if "fork" in multiprocessing.get_all_start_methods() and sys.platform.startswith("linux"):
        yield from _forked_chunks(run, bounds, threads, setup_s, report, format_frames)
        return
    runs = [run] + [_RunSetup(exp, free_dofs, model_text) for _ in range(threads - 1)]
    for other in runs[1:]:
        other.eps_first = run.eps_first
    free: queue.SimpleQueue[_RunSetup] = queue.SimpleQueue()
    for r in runs:
        free.put(r)

    def on_a_free_setup(a: int, b: int) -> RunResult:
        r = free.get()
        try:
            return _chunk(r, a, b, setup_s)
        finally:
            free.put(r)

    with cf.ThreadPoolExecutor(max_workers=threads, thread_name_prefix="mjfinger-chunk") as pool:
        yield from _in_order(pool, on_a_free_setup, (), bounds, threads, report, lambda res: res)


def _in_order(pool, fn, args: tuple, bounds, workers: int, report, finish) -> Iterator[RunResult]:
    """fn(a, b, *args) of every chunk on the pool, a chunk ahead of the workers (none
    waits), yielded in order as finish(result); pending chunks cancelled if the caller stops."""
    pending: collections.deque = collections.deque()
    todo = iter(bounds)
    try:
        for a, b in itertools.islice(todo, workers + 1):
            pending.append((b, submit_held(pool, fn, a, b, *args)))
        while pending:
            b, fut = pending.popleft()
            res = fut.result()
            nxt = next(todo, None)
            if nxt is not None:
                pending.append((nxt[1], submit_held(pool, fn, *nxt, *args)))
            report(b)
            yield finish(res)
    finally:
        for _, fut in pending:
            fut.cancel()


_FORKED: dict[str, _RunSetup] = {}  # the run a forked chunk worker inherits (_forked_chunks)




def _forked_chunk(a: int, b: int, setup_s: float, format_frames: bool) -> RunResult:
    """One chunk in a forked worker, sent back without what the parent holds already
    (the experiment, the model, the fixture) and, if asked, with its frames.csv rows."""
    res = _chunk(_FORKED["run"], a, b, setup_s)
    text = rows_text(res) if format_frames else None
    return dataclasses.replace(res, experiment=None, model_xml="", model_mjb=b"", fixture=None, frames_text=text)


def _forked_chunks(run: _RunSetup, bounds, workers: int, setup_s: float, report, format_frames: bool) -> Iterator[RunResult]:
    """The chunks on `workers` processes forked from this one after the set-up."""
    _FORKED["run"] = run
    ctx = multiprocessing.get_context("fork")
    try:
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=worker_start) as pool:
            for res in _in_order(pool, _forked_chunk, (setup_s, format_frames), bounds, workers, report,
                                 lambda res: dataclasses.replace(res, experiment=run.exp, model_xml=run.xml,
                                                                 model_mjb=run.mjb, fixture=run.fixture)):
                raise_if_interrupted()  # an interrupt that landed in the fork's hooks was dropped there
                yield res
    finally:
        _FORKED.clear()


def run_pipeline(exp: Experiment, *, progress: Callable[[str], None] | None = None,
                 chunk_frames: int = CHUNK_FRAMES, threads: int = 1, free_dofs: tuple[str, ...] = (),
                 model_text: bool = True) -> RunResult:
    """The whole run in memory (iter_pipeline's chunks joined): for analyses of a
    run's arrays. `mjfinger run` streams the chunks to disk instead."""
    return join_chunks(list(iter_pipeline(exp, chunk_frames=chunk_frames, progress=progress, threads=threads,
                                          free_dofs=free_dofs, model_text=model_text)))


def combined_digest(digests: list[str]) -> str:
    """One digest for a run's chunks (its own digest for a one-chunk run)."""
    return digests[0] if len(digests) == 1 else hashlib.sha256("|".join(digests).encode()).hexdigest()


def join_chunks(chunks: list[RunResult]) -> RunResult:
    """One RunResult from consecutive chunks of iter_pipeline."""
    c0 = chunks[0]
    if len(chunks) == 1:
        res = c0
    else:
        cat = lambda get: np.concatenate([get(c) for c in chunks])
        kin = Kinematics(cat(lambda c: c.kin.t), cat(lambda c: c.kin.q), cat(lambda c: c.kin.v), cat(lambda c: c.kin.a), c0.kin.h)
        fields = {f.name: cat(lambda c, f=f: getattr(c.inverse, f.name)) for f in dataclasses.fields(InverseResult)}
        seconds: dict[str, float] = {}
        info: dict[str, int] = {}
        for c in chunks:
            for k, v in c.seconds.items():
                seconds[k] = seconds.get(k, 0.0) + v
            for k, v in c.solver_info.items():
                info[k] = info.get(k, 0) + v if k != "active_sets" else v
        res = RunResult(c0.experiment, kin, InverseResult(**fields), cat(lambda c: c.E), cat(lambda c: c.W),
                        cat(lambda c: c.F), cat(lambda c: c.alpha), cat(lambda c: c.reserve),
                        [s for c in chunks for s in c.status], cat(lambda c: c.reactions), cat(lambda c: c.eps),
                        {k: max(c.residuals[k] for c in chunks) for k in c0.residuals}, seconds, c0.model_xml,
                        c0.fixture, c0.model_mjb, info, activation=cat(lambda c: c.activation),
                        capability=None if c0.capability is None else cat(lambda c: c.capability),
                        excitation=None if c0.excitation is None else cat(lambda c: c.excitation), muscles=c0.muscles,
                        motion_digest=combined_digest([c.motion_digest for c in chunks]))
    res.residuals = dict(res.residuals)
    res.residuals["torque_max_relative"] = res.residuals["torque_max_Nm"] / max(res.residuals["tau_max_Nm"], 1e-12)
    return res
