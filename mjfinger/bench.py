"""`mjfinger bench`: the stages of the pipeline on the same frames, timed in one run.

Frames: the built-in pinch (801 frames at 2 kHz). Measured on one process:
- inverse dynamics: mj_inverse per frame plus the tendon moment arms (dense ten_J);
- tendon forces with OSQP (the shipped solver, warm-started, eps 1e-9 + polish);
- the same problem the paper's way (alphas as unknowns, bilinear constraints) with
  SLSQP, on every 8th frame (it is slow), reported per frame;
- the pipeline (inverse dynamics + moment arms + OSQP) end to end;
- replay (forward simulation with the tendon forces, tracking loop on), as a real-time factor.
The optimum is compared: the largest relative cost difference OSQP - SLSQP on the
SLSQP frames (negative = OSQP better; the QP optimum is global).
"""

from __future__ import annotations

import json
import sys
import time

import mujoco
import numpy as np

from mjfinger.experiment import band_epsilons, build_analysis_finger, load_experiment, make_load, moment_arm_function
from mjfinger.inverse import inverse_dynamics
from mjfinger.tendon_qp import ExtensorMechanism, PaperSLSQP, TendonForceQP
from mjfinger.trajectory import euler_consistent_derivatives


def _best_of(fn, repeat=3):
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def run_bench(*, slsqp_every: int = 8, log=lambda s: None) -> dict:
    exp = load_experiment("pinch")
    params = exp.params
    kin = euler_consistent_derivatives(exp.trajectory)
    n = len(kin.t)
    finger = build_analysis_finger(params, kin.h)
    load, _ = make_load(params, finger, exp.trajectory)
    arms = moment_arm_function(params, finger)
    mech = ExtensorMechanism.from_params(params)

    log("bench: inverse dynamics ...")
    t_id, inv = _best_of(lambda: inverse_dynamics(finger, kin, load))
    t_w, (E, W) = _best_of(lambda: arms(kin.q))
    eps = band_epsilons(E, params.value("model.epsilon_reading"))

    log("bench: OSQP ...")

    def osqp_all():
        qp = TendonForceQP(mech)
        return [qp.solve(W[k], inv.tau[k], eps[k, 0], eps[k, 1]) for k in range(n)]

    t_qp, sols = _best_of(osqp_all)

    log("bench: SLSQP (the paper's formulation) ...")
    sl = PaperSLSQP(mech)
    idx = np.arange(0, n, slsqp_every)
    t0 = time.perf_counter()
    sl_sols = [sl.solve(W[k], inv.tau[k], eps[k, 0], eps[k, 1]) for k in idx]
    t_sl = (time.perf_counter() - t0) / len(idx) * n
    rel = [(sols[k].cost - s.cost) / max(s.cost, 1e-12) for k, s in zip(idx, sl_sols) if s.status == "ok"]

    log("bench: pipeline ...")

    def pipeline():
        inv2 = inverse_dynamics(finger, kin, load)
        E2, W2 = arms(kin.q)
        e2 = band_epsilons(E2, params.value("model.epsilon_reading"))
        qp = TendonForceQP(mech)
        return [qp.solve(W2[k], inv2.tau[k], e2[k, 0], e2[k, 1]) for k in range(n)]

    t_pipe, _ = _best_of(pipeline, repeat=2)

    log("bench: replay ...")
    import tempfile
    from pathlib import Path

    from mjfinger.experiment import run_pipeline, write_results
    from mjfinger.replay import replay

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        write_results(run_pipeline(exp), out, video=False)
        t0 = time.perf_counter()
        replay(out, feedback_hz=60.0)
        t_rep = time.perf_counter() - t0
    duration = float(kin.t[-1] - kin.t[0])
    return {
        "frames": n,
        "id_frames_per_s": n / (t_id + t_w),
        "so_osqp_frames_per_s": n / t_qp,
        "so_slsqp_frames_per_s": n / t_sl,
        "pipeline_frames_per_s": n / t_pipe,
        "replay_realtime_factor": duration / t_rep,
        "ratio_osqp_vs_slsqp": t_sl / t_qp,
        "slsqp_frames": len(idx),
        "slsqp_failed": int(sum(s.status != "ok" for s in sl_sols)),
        "cost_osqp_minus_slsqp_relative_max": float(max(rel)) if rel else None,
        "osqp_failed": int(sum(s.status not in ("ok",) for s in sols)),
        "targets": {"pipeline_frames_per_s": 20000, "ratio_osqp_vs_slsqp": 30},
        "machine": {"python": sys.version.split()[0], "mujoco": mujoco.__version__, "cores_used": 1},
        "note": "replay_realtime_factor = simulated seconds per wall-clock second, including the stability analysis",
    }


def main_text(r: dict) -> str:
    lines = [f"mjfinger bench on {r['frames']} pinch frames (one process)"]
    lines.append(f"  inverse dynamics + moment arms  {r['id_frames_per_s']:10.0f} frames/s")
    lines.append(f"  tendon forces, OSQP             {r['so_osqp_frames_per_s']:10.0f} frames/s")
    lines.append(f"  tendon forces, paper's SLSQP    {r['so_slsqp_frames_per_s']:10.0f} frames/s   "
                 f"(OSQP is {r['ratio_osqp_vs_slsqp']:.1f}x faster; target 30x)")
    lines.append(f"  pipeline (ID + OSQP)            {r['pipeline_frames_per_s']:10.0f} frames/s   (target 20000)")
    lines.append(f"  replay                          {r['replay_realtime_factor']:10.2f} x real time")
    lines.append(f"  optimum: max (J_osqp - J_slsqp)/J_slsqp = {r['cost_osqp_minus_slsqp_relative_max']:.2e} "
                 f"over {r['slsqp_frames']} frames ({r['slsqp_failed']} SLSQP failures)")
    return "\n".join(lines)
