"""`mjfinger bench`: the stages of the pipeline on the same frames, timed in one run.

Frames: the built-in pinch (801 frames at 2 kHz). Measured on one process:
- inverse dynamics: mj_inverse per frame plus the tendon moment arms (dense ten_J);
- tendon forces as `mjfinger run` solves them (mjfinger.dynamics.tendon_qp.TrajectoryQP: batched
  active-set solves of the reduced convex QP, one factorisation per distinct active
  set, OSQP for any frame it does not certify), and with OSQP on every frame
  (warm-started, eps 1e-9 + polish) for comparison;
- the same problem the paper's way (alphas as unknowns, bilinear constraints) with
  SLSQP, on every 8th frame (it is slow), reported per frame;
- the pipeline (inverse dynamics + moment arms + tendon forces) end to end;
- joint reactions along the tendon paths (the third stage of `mjfinger run`);
- replay (forward simulation with the tendon forces, tracking loop on), as a real-time factor.
The optimum is compared: the largest relative cost difference QP - SLSQP on the
SLSQP frames (negative = the QP better; its optimum is global), and the batched solver
against OSQP on every frame.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from mjfinger.config.experiment import load_experiment
from mjfinger.core.blas import blas_threads_setting
from mjfinger.core.errors import ReplayDiverged, UserError
from mjfinger.dynamics.active_sets import ActiveSetTable
from mjfinger.dynamics.analysis_model import build_analysis_finger
from mjfinger.dynamics.capability import CapabilityProblem
from mjfinger.dynamics.compiled import loop_status
from mjfinger.dynamics.criteria import CRITERIA, Cost
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.dynamics.inverse import inverse_dynamics
from mjfinger.dynamics.paper_slsqp import PaperSLSQP
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.dynamics.reactions import ReactionSolver
from mjfinger.dynamics.replay import replay
from mjfinger.dynamics.solvers import TABLE
from mjfinger.dynamics.tendon_qp import TendonForceQP, TrajectoryQP
from mjfinger.dynamics.tracking import tracking_replay
from mjfinger.dynamics.tracking_loop import loop_status as tracking_loop_status
from mjfinger.io.trajectory import euler_consistent_derivatives
from mjfinger.model.contact import make_load
from mjfinger.model.finger import load_run_model
from mjfinger.model.readings import band_epsilons, compose_moment_arms
from mjfinger.output.results import write_results

OPEN_LOOP_S = 0.2  # [s] the open-loop engines are timed on this much of the pinch, where they still hold


def _best_of(fn, repeat=3):
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _cold_solver(mech: ExtensorMechanism, cost: Cost | None = None) -> TrajectoryQP:
    """A solver as a run's first: no factorised active set shared from an earlier one
    (the figures are a single run's, comparable with earlier benchmark JSON)."""
    ActiveSetTable.clear_shared()
    return TrajectoryQP(mech, cost)


def _bench_criteria(mech: ExtensorMechanism, W, tau, eps) -> dict:
    """Each criterion (solver.cost) by the solver the table gives it under the default
    solver.method (mjfinger.dynamics.solvers.TABLE), on the same frames: figures
    so_cost_<name>_frames_per_s, so_cost_<name>_vs_paper_speed, and so_cost_solvers."""
    out, solvers = {}, {}
    for name in CRITERIA:
        entry = TABLE[("active_set", name)]
        cost = Cost.paper().with_criterion(name)
        if entry.name == "active_set":
            solve = lambda cost=cost: _cold_solver(mech, cost).solve_frames(W, tau, eps)
        else:
            solve = lambda cost=cost, entry=entry: entry.make(mech, cost, False).solve_frames(W, tau, eps)
        t, forces = _best_of(solve, repeat=2)
        out[f"so_cost_{name}_frames_per_s"] = len(W) / t
        out[f"so_cost_{name}_failed"] = int(sum(s_ != "ok" for s_ in forces.status))
        solvers[name] = entry.name
    for name in CRITERIA:
        out[f"so_cost_{name}_vs_paper_speed"] = out[f"so_cost_{name}_frames_per_s"] / out["so_cost_paper_frames_per_s"]
    return out | {"so_cost_solvers": solvers}


def _bench_capability(params) -> tuple[float, float, dict, float]:
    """(seconds per largest-force-along-a-direction LP, seconds per exact polytope, the polytope,
    seconds per polytope by scipy's linprog afresh for each LP, the method before the warm-started
    HiGHS model) at MP 45 / PIP 45 / DIP 10, 50 random directions; the polytopes timed alone."""
    cap = CapabilityProblem(params, np.radians([45.0, 0.0, 45.0, 10.0]))
    dirs = np.random.default_rng(0).normal(size=(50, 3))
    t0 = time.perf_counter()
    for d in dirs:
        cap.max_along(d)
    t_dir = (time.perf_counter() - t0) / len(dirs)
    problems = [CapabilityProblem(params, np.radians([45.0, 0.0, 45.0, 10.0])) for _ in range(4)]
    problems[2].warm = problems[3].warm = False
    warm, afresh = iter(problems[:2]), iter(problems[2:])  # each timed polytope on a problem of its own
    t_poly, poly = _best_of(lambda: next(warm).polytope(), repeat=2)
    t_linprog, _ = _best_of(lambda: next(afresh).polytope(), repeat=2)
    return t_dir, t_poly, poly, t_linprog


def _diverges_s(run_dir, **kw):
    """When an open-loop replay leaves every posture [s], or None if it holds to the end."""
    try:
        replay(run_dir, stability=False, **kw)
    except ReplayDiverged as exc:
        return exc.t_s
    return None


def _bench_replays(exp, whole_s: float, log) -> dict:
    """Replays of the pinch, timed [s]: tracked with 60 Hz feedback; open loop, when it
    diverges, and the engines on its first OPEN_LOOP_S beside bare mujoco.rollout; the
    Hill muscles open loop. whole_s: the pinch's simulated duration [s]."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        write_results(run_pipeline(exp), out, video=False)
        t0 = time.perf_counter()
        replay(out, feedback_hz=60.0)  # tracked: it holds over the whole pinch
        t_rep = time.perf_counter() - t0
        # open loop the finger is unstable (growth ~200/s) and leaves every posture within
        # the pinch: its divergence time is a figure; the engines are timed on the first
        # OPEN_LOOP_S of the motion, where every replay still holds
        log("bench: open-loop replays ...")
        t_diverge = _diverges_s(out, engine="python")  # the engine that also catches MuJoCo's bad-acceleration resets
        short = Path(tmp) / "short"
        exp_short = load_experiment("pinch", {"trajectory.duration_s": repr(OPEN_LOOP_S)})
        write_results(run_pipeline(exp_short), short, video=False)
        n_short = len(exp_short.trajectory.t)
        # open loop in compiled code, beside bare mujoco.rollout of the same model, controls
        # and initial state: the simulation alone is timed (the stability analysis is apart)
        t_open = min(replay(short, engine="rollout", stability=False).metrics["seconds"]["simulation"] for _ in range(3))
        t_py = min(replay(short, engine="python", stability=False).metrics["seconds"]["simulation"] for _ in range(3))
        t_stab = replay(short, engine="rollout").metrics["seconds"]["stability_analysis"]
        m = load_run_model(short)
        t_bare = _bare_rollout_s(m, mujoco.MjData(m), np.zeros((n_short, m.nu)))
        log("bench: tracking replay ...")
        t_track, t_track_bare, n_track = _bench_tracking(out)
        log("bench: Hill muscles open loop ...")
        hill = Path(tmp) / "hill"
        write_results(run_pipeline(load_experiment("pinch", {"model.muscles": "hill"})), hill, video=False)
        t0 = time.perf_counter()
        t_hill_diverge = _diverges_s(hill, open_loop_muscles=True, engine="python")  # timed to where it ends
        t_hill = time.perf_counter() - t0
    return {"feedback": t_rep, "diverges_s": t_diverge, "rollout": t_open, "python": t_py, "stability": t_stab,
            "bare_rollout": t_bare, "hill_diverges_s": t_hill_diverge, "hill": t_hill, "n_short": n_short,
            "hill_sim_s": t_hill_diverge if t_hill_diverge is not None else whole_s,
            "tracking": t_track, "tracking_bare": t_track_bare, "tracking_steps": n_track}


def _bench_tracking(run_dir: Path) -> tuple[float, float, int]:
    """The tracking replay's loop (the stability analysis apart) [s], bare mujoco.rollout of
    the same model, step, controls and initial state over the same number of steps [s], and
    that number: the loop's cost beyond MuJoCo's own step."""
    keep: dict = {}
    t_track = min(tracking_replay(run_dir, keep=keep).metrics["seconds"]["simulation"] for _ in range(3))
    m, inp = keep["model"], keep["inputs"]
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = keep["q0"], keep["v0"]
    n = len(inp.ctrl) - 1
    return t_track, _bare_rollout_s(m, d, inp.ctrl[:n]), n


def _bare_rollout_s(m: mujoco.MjModel, d: mujoco.MjData, controls: np.ndarray) -> float:
    """Best-of time [s] of bare mujoco.rollout of model m from d's state with controls
    (n, nu): the baseline each replay engine is timed against."""
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros((1, mujoco.mj_stateSize(m, spec)))
    mujoco.mj_getState(m, d, state0[0], spec)
    batch = np.ascontiguousarray(controls[None])
    t_bare, _ = _best_of(lambda: rollout.rollout(m, d, state0, batch))
    return t_bare


def run_bench(*, slsqp_every: int = 8, log=lambda s: None) -> dict:
    """Time every stage on the built-in pinch (module doc): the figures of `mjfinger bench --json` (rates [frames/s],
    real-time factors, times [s] and [ms], targets, the machine). SLSQP runs on every slsqp_every-th frame; log: progress."""
    exp = load_experiment("pinch")
    params = exp.params
    kin = euler_consistent_derivatives(exp.trajectory)
    n = len(kin.t)
    finger = build_analysis_finger(params, kin.h)
    load, _ = make_load(params, finger, exp.trajectory)
    mech = ExtensorMechanism.from_params(params)

    log("bench: inverse dynamics ...")
    reading = dict(lu_origin=params.value("model.lu_origin"), network=params.value("model.force_transmission") == "network")

    def id_and_arms():
        inv = inverse_dynamics(finger, kin, load)  # mj_inverse; tendon lengths and Jacobians captured
        return inv, compose_moment_arms(-(inv.ten_length - finger.L0), -inv.ten_jacobian, **reading)

    t_id, (inv, (E, W)) = _best_of(id_and_arms)
    eps = band_epsilons(E, params.value("model.epsilon_reading"))

    log("bench: OSQP ...")

    # what `--set solver.method=osqp` runs: OSQP per frame, each point polished onto its
    # active set in one batched solve; and OSQP alone, the baseline of the polish's cost
    t_qp_each, forces_each = _best_of(lambda: TendonForceQP(mech).solve_frames(W, inv.tau, eps))
    t_qp_raw, _ = _best_of(lambda: TendonForceQP(mech, certify=False).solve_frames(W, inv.tau, eps))
    sols = [forces_each.frame(k, mech) for k in range(n)]
    t_qp, (F_tr, _, st_tr, info) = _best_of(lambda: _cold_solver(mech).solve(W, inv.tau, eps))

    log("bench: SLSQP (the paper's formulation) ...")
    sl = PaperSLSQP(mech)
    idx = np.arange(0, n, slsqp_every)
    t0 = time.perf_counter()
    sl_sols = [sl.solve(W[k], inv.tau[k], eps[k, 0], eps[k, 1]) for k in idx]
    t_sl = (time.perf_counter() - t0) / len(idx) * n
    cost_tr = mech.muscle_cost(F_tr)
    rel = [(cost_tr[k] - s.cost) / max(s.cost, 1e-12) for k, s in zip(idx, sl_sols) if s.status == "ok"]
    rel_osqp = float(np.max(np.abs(cost_tr - np.array([s.cost for s in sols])) / np.maximum([s.cost for s in sols], 1e-12)))

    log("bench: criteria (solver.cost) ...")
    criteria = _bench_criteria(mech, W, inv.tau, eps)

    log("bench: pipeline ...")

    def pipeline():
        inv2, (E2, W2) = id_and_arms()
        e2 = band_epsilons(E2, params.value("model.epsilon_reading"))
        return _cold_solver(mech).solve(W2, inv2.tau, e2)

    t_pipe, _ = _best_of(pipeline, repeat=2)

    log("bench: joint reactions ...")

    rs = ReactionSolver(finger)
    t_react, _ = _best_of(lambda: rs.reactions_over_frames(kin.q, kin.v, kin.a, F_tr, inv.tip_force,
                                                           lu_origin=params.value("model.lu_origin")), repeat=2)

    log("bench: capability ...")
    t_dir, t_poly, poly, t_poly_linprog = _bench_capability(params)
    log("bench: replay ...")
    rep = _bench_replays(exp, n * kin.h, log)
    t_rep, t_diverge, t_open, t_py, t_stab, t_bare = (rep[k] for k in ("feedback", "diverges_s", "rollout", "python",
                                                                     "stability", "bare_rollout"))
    t_hill_diverge, t_hill, hill_sim_s, n_short = rep["hill_diverges_s"], rep["hill"], rep["hill_sim_s"], rep["n_short"]
    sim_short_s = n_short * kin.h  # simulated seconds of a short open-loop replay (n steps of h)
    duration = float(kin.t[-1] - kin.t[0])
    return {
        "frames": n,
        "id_frames_per_s": n / t_id,
        "so_osqp_frames_per_s": n / t_qp,
        "so_osqp_every_frame_frames_per_s": n / t_qp_each,
        "so_osqp_every_frame_unpolished_frames_per_s": n / t_qp_raw,
        "so_osqp_frames_solved_by_osqp": info["osqp_frames"],
        "so_slsqp_frames_per_s": n / t_sl,
        **criteria,
        "pipeline_frames_per_s": n / t_pipe,
        "reactions_frames_per_s": n / t_react,
        "replay_realtime_factor": duration / t_rep,
        "replay_open_loop_rollout_realtime_factor": sim_short_s / t_open,
        "replay_open_loop_python_realtime_factor": sim_short_s / t_py,
        "bare_rollout_realtime_factor": sim_short_s / t_bare,
        "open_loop_timed_s": OPEN_LOOP_S,
        "open_loop_diverges_s": t_diverge,
        "open_loop_muscles_diverges_s": t_hill_diverge,
        "replay_open_loop_muscles_realtime_factor": hill_sim_s / t_hill,
        "ratio_replay_vs_bare_rollout": t_open / t_bare,
        "replay_tracking_realtime_factor": duration / rep["tracking"],
        "replay_tracking_steps_per_s": rep["tracking_steps"] / rep["tracking"],
        "tracking_vs_bare_rollout_speed": rep["tracking_bare"] / rep["tracking"],
        "stability_analysis_s": t_stab,
        "capability_direction_ms": 1e3 * t_dir,
        "capability_polytope_s": t_poly,
        "capability_polytope_linprog_s": t_poly_linprog,
        "ratio_polytope_linprog_vs_warm": t_poly_linprog / t_poly,
        "capability_polytope_vertices": len(poly["vertices_N"]),
        "ratio_osqp_vs_slsqp": t_sl / t_qp,
        "slsqp_frames": len(idx),
        "slsqp_failed": int(sum(s.status != "ok" for s in sl_sols)),
        "cost_osqp_minus_slsqp_relative_max": float(max(rel)) if rel else None,
        "osqp_failed": int(sum(s.status not in ("ok",) for s in sols)) + int(sum(s != "ok" for s in st_tr)),
        "cost_batched_vs_osqp_every_frame_relative_max": rel_osqp,
        "targets": {"pipeline_frames_per_s": 20000, "ratio_osqp_vs_slsqp": 30, "capability_direction_ms": 5,
                    "capability_polytope_s": 0.05},
        "machine": {"python": sys.version.split()[0], "mujoco": mujoco.__version__, "cores_used": 1,
                    "blas_threads": blas_threads_setting(), "inverse_dynamics_loop": loop_status(),
                    "tracking_loop": tracking_loop_status()},
        "note": "replay_realtime_factor = simulated seconds per wall-clock second of the exact mode's 60 Hz feedback "
                "replay (Python steps), including the stability analysis; replay_tracking_* the default tracking replay's "
                "loop (200 Hz, 0.5 ms), the growth analysis apart, and tracking_vs_bare_rollout_speed its speed over bare "
                "mujoco.rollout of the same model, step, controls and initial state; the open-loop factors time the simulation alone on the first "
                "open_loop_timed_s of the pinch, beside bare mujoco.rollout of the same model, controls and initial state; "
                "open_loop_diverges_s: when the open-loop tendon-force replay of the whole pinch leaves every posture "
                "(null: it holds); open_loop_muscles_*: the Hill muscles driven open loop by the run's excitations",
    }


def main_text(r: dict) -> str:
    """The text `mjfinger bench` prints: a line per figure of run_bench's result r, with its target."""
    lines = [f"mjfinger bench on {r['frames']} pinch frames (one process)"]
    lines.append(f"  inverse dynamics + moment arms  {r['id_frames_per_s']:10.0f} frames/s")
    lines.append(f"  tendon forces, as run solves    {r['so_osqp_frames_per_s']:10.0f} frames/s   "
                 f"(batched active set; {r['so_osqp_frames_solved_by_osqp']} frame(s) left to OSQP)")
    lines.append(f"  tendon forces, OSQP every frame {r['so_osqp_every_frame_frames_per_s']:10.0f} frames/s   "
                 f"(polished onto the active set; OSQP alone {r['so_osqp_every_frame_unpolished_frames_per_s']:.0f} frames/s)")
    lines.append(f"  tendon forces, paper's SLSQP    {r['so_slsqp_frames_per_s']:10.0f} frames/s   "
                 f"(the convex QP as run is {r['ratio_osqp_vs_slsqp']:.1f}x faster; target 30x)")
    for name, solver in r["so_cost_solvers"].items():
        lines.append(f"  solver.cost = {name:<12}      {r[f'so_cost_{name}_frames_per_s']:10.0f} frames/s   "
                     f"({solver}; x{r[f'so_cost_{name}_vs_paper_speed']:.3g} the paper criterion's speed, same frames; "
                     f"{r[f'so_cost_{name}_failed']} frame(s) not ok)")
    lines.append(f"  pipeline (ID + tendon forces)   {r['pipeline_frames_per_s']:10.0f} frames/s   (target 20000)")
    lines.append(f"  joint reactions                 {r['reactions_frames_per_s']:10.0f} frames/s")
    lines.append(f"  replay, 60 Hz feedback (python) {r['replay_realtime_factor']:10.2f} x real time (with the stability analysis)")
    lines.append(f"  replay, tracking ({r['machine']['tracking_loop'][:8]})      {r['replay_tracking_realtime_factor']:10.2f} x real time   "
                 f"({r['tracking_vs_bare_rollout_speed']:.2f} of bare mujoco.rollout's speed over the same steps; target >= 0.67)")
    lines.append(f"  replay, open loop (rollout)     {r['replay_open_loop_rollout_realtime_factor']:10.2f} x real time   "
                 f"(bare mujoco.rollout {r['bare_rollout_realtime_factor']:.1f}x: ratio {r['ratio_replay_vs_bare_rollout']:.2f}, "
                 f"target <= 1.5; python steps {r['replay_open_loop_python_realtime_factor']:.1f}x)")
    lines.append(f"  (open-loop engines timed on the first {r['open_loop_timed_s']:g} s; open loop the whole pinch "
                 + (f"leaves every posture at t = {r['open_loop_diverges_s']:.4f} s)" if r["open_loop_diverges_s"] is not None
                    else "holds)"))
    lines.append(f"  replay, Hill muscles open loop  {r['replay_open_loop_muscles_realtime_factor']:10.2f} x real time   "
                 + (f"(leaves every posture at t = {r['open_loop_muscles_diverges_s']:.4f} s)"
                    if r["open_loop_muscles_diverges_s"] is not None else "(holds over the pinch)"))
    lines.append(f"  open-loop stability analysis    {r['stability_analysis_s']:10.3f} s")
    lines.append(f"  capability, one direction       {r['capability_direction_ms']:10.2f} ms        (target 5 ms)")
    lines.append(f"  capability, whole polytope      {r['capability_polytope_s']:10.3f} s         "
                 f"({r['capability_polytope_vertices']} vertices; target 0.05 s; scipy's linprog afresh for each LP, as "
                 f"before: {r['capability_polytope_linprog_s']:.3f} s, x{r['ratio_polytope_linprog_vs_warm']:.1f} slower)")
    lines.append(f"  optimum: max (J_osqp - J_slsqp)/J_slsqp = {r['cost_osqp_minus_slsqp_relative_max']:.2e} "
                 f"over {r['slsqp_frames']} frames ({r['slsqp_failed']} SLSQP failures)")
    return "\n".join(lines)


# figures whose larger value is faster (rates, real-time factors) and whose smaller is (times)
_FASTER_IF_LARGER = ("_frames_per_s", "_realtime_factor")
_FASTER_IF_SMALLER = ("_ms", "capability_polytope_s", "capability_polytope_linprog_s", "stability_analysis_s")


def check_timings(old: dict, origin: str) -> None:
    """An earlier run's timing figures (the keys compare reads) must be finite numbers
    >= 0 (or null): a rate of -1 or a string made a ratio of x-56006 'SLOWER' (UserError)."""
    if not any(k.endswith(_FASTER_IF_LARGER + _FASTER_IF_SMALLER) for k in old):  # refused before minutes of timing
        raise UserError(f"--compare {origin}: holds no timing figure; expected a JSON that `mjfinger bench --json` wrote")
    for k, v in old.items():
        if v is not None and k.endswith(_FASTER_IF_LARGER + _FASTER_IF_SMALLER) and (  # None: a figure not measured
                isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0):
            raise UserError(f"--compare {origin}: {k} = {v!r:.40}; expected a timing figure (a JSON number >= 0) "
                            "as `mjfinger bench --json` writes")


def compare(now: dict, old: dict) -> list[tuple[str, float, float, float]]:
    """[(figure, old, now, speed ratio now/old)] for every timing figure both runs have; a
    ratio below 1 is a slowdown (for a time, old / now)."""
    out = []
    for k, v in now.items():
        o = old.get(k)
        if not isinstance(v, (int, float)) or not isinstance(o, (int, float)) or isinstance(v, bool) or not o or not v:
            continue
        if k.endswith(_FASTER_IF_LARGER):
            out.append((k, float(o), float(v), float(v) / float(o)))
        elif k.endswith(_FASTER_IF_SMALLER):
            out.append((k, float(o), float(v), float(o) / float(v)))
    return out


def compare_text(rows: list[tuple[str, float, float, float]], old_name: str) -> str:
    """The --compare text: each figure's old -> new value and speed ratio (the rows of `compare`), SLOWER below 0.9."""
    lines = [f"against {old_name} (speed ratio: > 1 faster, < 1 slower):"]
    for k, o, v, r in rows:
        flag = "   SLOWER" if r < 0.9 else ""
        lines.append(f"  {k:<48} {o:12.4g} -> {v:12.4g}   x{r:.2f}{flag}")
    return "\n".join(lines)
