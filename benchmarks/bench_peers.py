"""mjfinger against its peers, on the same frames, in one process: OpenSim 4.6's inverse
dynamics (InverseDynamicsSolver per state, and InverseDynamicsTool on the exported
files) and its StaticOptimization (AnalyzeTool) against mjfinger's inverse-dynamics stage
and tendon-force solve; and MuJoCo's own floor, a compiled loop of mj_inverse (the
bench's C loop, built here with the system C compiler against the installed mujoco and
called in this process, interleaved with the stages it is compared with)
against the pipeline. Prints the figures with their ratios and saves them as
benchmarks/peers-<date>.json.

    python benchmarks/bench_peers.py [--duration S]

--duration S: the pinch's trial length [s] instead of the built-in's (a smoke run).

Without the opensim package the OpenSim rows are skipped with a message (pip install
'mjfinger[opensim]'); without a C compiler the compiled-loop row is.
"""

from mjfinger.core.blas import blas_threads_setting, hold_blas_to_one_thread

hold_blas_to_one_thread()  # as the mjfinger command does, before numpy loads

import ctypes
import datetime
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
from report import dated_json  # benchmarks/report.py: where each benchmark's JSON goes

from mjfinger import JOINTS, TENDONS
from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics.active_sets import ActiveSetTable
from mjfinger.dynamics.analysis_model import build_analysis_finger
from mjfinger.dynamics.compiled import build_library, loop_status, rounds_status
from mjfinger.dynamics.conic import plain_static_optimisation
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.dynamics.inverse import inverse_dynamics, record_motion
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.dynamics.reactions import ReactionSolver
from mjfinger.dynamics.tendon_qp import TrajectoryQP
from mjfinger.io.trajectory import euler_consistent_derivatives
from mjfinger.model.contact import make_load
from mjfinger.model.readings import band_epsilons, compose_moment_arms
from mjfinger.output.opensim_export import export_opensim, optimal_forces
from mjfinger.output.opensim_tools import path_moment_arms
from mjfinger.output.opensim_tools import read_sto as _read_sto
from mjfinger.output.results import write_results

HERE = Path(__file__).resolve().parent
REPEAT = 3  # best of
FLOOR_REPEAT = 15  # rounds of the rows set against the compiled loop, interleaved (interleaved_best)

C_LOOP = r"""
#include <mujoco/mujoco.h>
/* bare mj_inverse over n states (n x 3 x nv doubles: qpos, qvel, qacc), nothing recorded */
double mjb_inverse_loop(const mjModel* m, mjData* d, const double* s, int n) {
  int nv = m->nv; double sum = 0;
  for (int k = 0; k < n; k++) {
    mju_copy(d->qpos, s + (3 * k) * nv, nv); mju_copy(d->qvel, s + (3 * k + 1) * nv, nv);
    mju_copy(d->qacc, s + (3 * k + 2) * nv, nv);
    mj_inverse(m, d); sum += d->qfrc_inverse[0];
  }
  return sum;
}
"""


def best_of(fn, repeat=REPEAT):
    out, best = None, float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def compiled_loop(finger, kin, tmp: Path):
    """A function running one pass of the C loop of bare mj_inverse over the run's states
    on the run's model, built here as a library and called in this process (ctypes), so it
    is timed interleaved with mjfinger's stages; or None (why printed)."""
    why = build_library(C_LOOP, tmp / "loop.so")  # as mjfinger builds its own loop: the same compiler and flags
    if why is not None:
        print(f"compiled loop: skipped ({why})")
        return None
    fn = ctypes.CDLL(str(tmp / "loop.so")).mjb_inverse_loop
    fn.restype, fn.argtypes = ctypes.c_double, [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
    perm = np.argsort(finger.dofadr)
    states = np.ascontiguousarray(np.stack([kin.q[:, perm], kin.v[:, perm], kin.a[:, perm]], axis=1))  # (n, 3, nv)
    data = mujoco.MjData(finger.model)
    return lambda: fn(finger.model._address, data._address, states.ctypes.data, len(kin.t))


def _paths_of(motion):
    """The recorded paths (obj, pts, num) of a motion record, for ReactionSolver._unit_pulls."""
    return motion.paths.obj, motion.paths.pts, motion.paths.num


def numpy_rounds(mech) -> TrajectoryQP:
    """A solver whose active-set rounds run in numpy (as where the C library is not built)."""
    qp = TrajectoryQP(mech)
    qp.compiled_rounds = False
    return qp


def interleaved_best(fns: dict, repeat: int) -> dict:
    """Best time of each function over `repeat` rounds, one call of each per round: the
    machine's speed drifts from second to second, and each round sees it alike."""
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(repeat):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best


def opensim_rows(run_dir: Path, finger, kin, tau_mj_noload: np.ndarray, f_max: dict[str, float]) -> dict | None:
    try:
        import opensim as osim
    except ImportError:
        print("OpenSim: skipped - the opensim package is not installed (pip install 'mjfinger[opensim]')")
        return None
    print("OpenSim: exporting the run ...", file=sys.stderr, flush=True)
    out, _ = export_opensim(run_dir)
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("warn")
    om = osim.Model(str(out / "index_finger.osim"))
    state = om.initSystem()
    cs = om.getCoordinateSet()
    names = [cs.get(i).getName() for i in range(cs.getSize())]
    joints = JOINTS
    order = [joints.index(nm) for nm in names]
    coords = [cs.get(j) for j in joints]
    solver = osim.InverseDynamicsSolver(om)
    n = len(kin.t)

    def solver_loop():
        tau = np.zeros((n, 4))
        udot = osim.Vector(4, 0.0)
        for k in range(n):
            for c, qj, vj in zip(coords, kin.q[k], kin.v[k]):
                c.setValue(state, float(qj), False)
                c.setSpeedValue(state, float(vj))
            om.realizeVelocity(state)
            for i, jj in enumerate(order):
                udot.set(i, float(kin.a[k, jj]))
            g = solver.solve(state, udot)
            for i, jj in enumerate(order):
                tau[k, jj] = g.get(i)
        return tau

    print("OpenSim: InverseDynamicsSolver ...", file=sys.stderr, flush=True)
    t_solver, tau_os = best_of(solver_loop)
    here = os.getcwd()
    saved = os.dup(1)

    def tool(name):
        def go():
            os.chdir(out)
            try:
                with open(os.devnull, "w") as null:
                    os.dup2(null.fileno(), 1)  # the tools print a model summary on stdout
                    (osim.InverseDynamicsTool if name == "id" else osim.AnalyzeTool)(f"setup_{name}.xml").run()
            finally:
                os.dup2(saved, 1)
                os.chdir(here)
        return go

    print("OpenSim: InverseDynamicsTool, StaticOptimization ...", file=sys.stderr, flush=True)
    t_tool, _ = best_of(tool("id"))
    t_so, _ = best_of(tool("so"), repeat=1)  # seconds a run: once is enough
    cols, rows = _read_sto(out / "so_results" / "mjfinger_so_StaticOptimization_force.sto")
    so_frames = len(rows)
    f_opt = np.array([f_max[t] for t in TENDONS])
    W = path_moment_arms(finger.model, kin.q[:so_frames])
    tau_so = np.einsum("tij,ti->tj", W, np.column_stack([rows[:, cols.index(t)] for t in TENDONS]))
    t_plain, _ = best_of(lambda: plain_static_optimisation(W, tau_so, f_opt), repeat=1)
    return {
        "opensim_version": osim.GetVersion(),
        "id_solver_frames_per_s": n / t_solver,
        "id_tool_frames_per_s": n / t_tool,
        "static_optimization_frames_per_s": so_frames / t_so,
        "plain_qp_osqp_frames_per_s": so_frames / t_plain,
        "moments_max_difference_Nm": float(np.max(np.abs(tau_os - tau_mj_noload))),
        "note": "the solver loop sets each state through the Python API (as a user's script would) and is given no "
                "load (mjfinger's row compared with it is the load-free pass); the tool reads the exported "
                "kinematics.mot and external_loads.xml (with the tip load) and writes its .sto; StaticOptimization "
                "solves the plain problem (sum of squared activations, no extensor mechanism) with its own "
                "optimiser, once over the whole motion",
    }


def main(duration: float | None = None) -> dict:
    exp = load_experiment("pinch", {} if duration is None else {"trajectory.duration_s": repr(duration)})
    kin = euler_consistent_derivatives(exp.trajectory)
    n = len(kin.t)
    finger = build_analysis_finger(exp.params, kin.h)
    load, _ = make_load(exp.params, finger, exp.trajectory)
    mech = ExtensorMechanism.from_params(exp.params)
    reading = dict(lu_origin=exp.params.value("model.lu_origin"),
                   network=exp.params.value("model.force_transmission") == "network")
    print(f"bench_peers: the built-in pinch, {n} frames at {kin.h * 1e3:g} ms, one process ({platform.processor() or platform.machine()})")

    def bare_loop():  # mj_inverse from Python with nothing else: the Python floor
        d = finger.data
        perm = np.argsort(finger.dofadr)
        q, v, a = kin.q[:, perm].copy(), kin.v[:, perm].copy(), kin.a[:, perm].copy()
        for k in range(n):
            d.qpos[:], d.qvel[:], d.qacc[:] = q[k], v[k], a[k]
            mujoco.mj_inverse(finger.model, d)

    t_bare, _ = best_of(bare_loop)
    free = type(load)(finger)  # no load: the pass OpenSim's solver loop is compared with
    inv_free = inverse_dynamics(finger, kin, free)
    inv = inverse_dynamics(finger, kin, load)

    def pipeline():
        i2 = inverse_dynamics(finger, kin, load)
        E, W = compose_moment_arms(-(i2.ten_length - finger.L0), -i2.ten_jacobian, **reading)
        return TrajectoryQP(mech).solve(W, i2.tau, band_epsilons(E, exp.params.value("model.epsilon_reading")))

    def cold(fn):  # as a run's first solve: no factorised active set in the process yet
        def run():
            ActiveSetTable.clear_shared()
            return fn()
        return run

    E, W = compose_moment_arms(-(inv.ten_length - finger.L0), -inv.ten_jacobian, **reading)
    eps = band_epsilons(E, exp.params.value("model.epsilon_reading"))
    paths = ReactionSolver(finger)  # the joint reactions' paths, recorded in the same pass: C loop and Python loop
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        c_loop = compiled_loop(finger, kin, tmp)
        stages = {"id": lambda: inverse_dynamics(finger, kin, load, motion=record_motion(finger, kin, load)),
                  "id_free": lambda: inverse_dynamics(finger, kin, free),
                  "id_python": lambda: inverse_dynamics(finger, kin, load, motion=record_motion(finger, kin, load,
                                                                                                compiled_loop=False)),
                  "record_paths": lambda: record_motion(finger, kin, load, paths),
                  "record_paths_python": lambda: paths._unit_pulls(*_paths_of(record_motion(finger, kin, load, paths,
                                                                                             compiled_loop=False))),
                  "pipeline": cold(pipeline), "pipeline_shared": pipeline,
                  "qp": cold(lambda: TrajectoryQP(mech).solve(W, inv.tau, eps)),
                  "qp_shared": lambda: TrajectoryQP(mech).solve(W, inv.tau, eps),
                  "qp_numpy": cold(lambda: numpy_rounds(mech).solve(W, inv.tau, eps))}
        if c_loop is not None:
            stages["c_loop"] = c_loop
        t = interleaved_best(stages, FLOOR_REPEAT)
        result = {"date": datetime.date.today().isoformat(), "machine": platform.platform(), "frames": n,
                  "mujoco_version": mujoco.__version__, "inverse_dynamics_loop": loop_status(),
                  "blas_threads": blas_threads_setting(), "python_mj_inverse_frames_per_s": n / t_bare,
                  "id_stage_frames_per_s": n / t["id"], "id_stage_no_load_frames_per_s": n / t["id_free"],
                  "tendon_forces_frames_per_s": n / t["qp"], "tendon_forces_shared_sets_frames_per_s": n / t["qp_shared"],
                  "tendon_forces_numpy_rounds_frames_per_s": n / t["qp_numpy"], "active_set_rounds": rounds_status(),
                  "pipeline_frames_per_s": n / t["pipeline"], "pipeline_shared_sets_frames_per_s": n / t["pipeline_shared"],
                  "id_stage_python_loop_frames_per_s": n / t["id_python"],
                  "record_with_reaction_paths_frames_per_s": n / t["record_paths"],
                  "record_with_reaction_paths_python_loop_frames_per_s": n / t["record_paths_python"]}
        if c_loop is not None:
            floor = n / t["c_loop"]
            result["compiled_mj_inverse_frames_per_s"] = floor
            result["ratio_pipeline_vs_compiled_loop"] = result["pipeline_frames_per_s"] / floor
            result["ratio_pipeline_shared_sets_vs_compiled_loop"] = result["pipeline_shared_sets_frames_per_s"] / floor
            result["ratio_id_stage_vs_compiled_loop"] = result["id_stage_frames_per_s"] / floor
        run_dir = tmp / "run"
        write_results(run_pipeline(exp), run_dir, video=False, figures=False)
        tau_noload = inv_free.tau
        os_rows = opensim_rows(run_dir, finger, kin, tau_noload, optimal_forces(exp.params))
    if os_rows is not None:
        result["opensim"] = os_rows
        result["ratio_id_stage_vs_opensim_solver"] = result["id_stage_no_load_frames_per_s"] / os_rows["id_solver_frames_per_s"]
        result["ratio_id_stage_vs_opensim_tool"] = result["id_stage_frames_per_s"] / os_rows["id_tool_frames_per_s"]
        result["ratio_tendon_forces_vs_static_optimization"] = (result["tendon_forces_frames_per_s"]
                                                                / os_rows["static_optimization_frames_per_s"])
        result["ratio_plain_qp_vs_static_optimization"] = (os_rows["plain_qp_osqp_frames_per_s"]
                                                           / os_rows["static_optimization_frames_per_s"])
    for k, v in result.items():
        if isinstance(v, float):
            print(f"  {k:48s} {v:,.6g}")
    if os_rows is not None:
        for k, v in os_rows.items():
            if isinstance(v, float):
                print(f"  opensim.{k:41s} {v:,.6g}")
    path = dated_json("peers")
    path.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {path}")
    return result


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=None, help="the pinch's trial length [s] (default: the built-in's)")
    main(ap.parse_args().duration)
