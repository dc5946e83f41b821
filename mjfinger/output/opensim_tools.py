"""The OpenSim export's agreement with MuJoCo, measured with OpenSim itself: moment arms and
lengths at a run's frames and over the range of motion, inverse dynamics, and OpenSim's own
tools (InverseDynamicsTool, StaticOptimization) run on the export as written
(mjfinger.output.opensim_export writes it; this module reads it back).

StaticOptimization solves the plain problem - min sum (F / F_opt)^p with the moments, no
extensor mechanism - because OpenSim has no eq. (14): it is compared with mjfinger's solve
of that same plain problem, and the frames where OpenSim's optimizer reports a failure
("OPTIMIZATION FAILED ... too weak") are counted.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import mujoco
import numpy as np

from mjfinger import JOINTS, TENDONS
from mjfinger.dynamics.conic import plain_static_optimisation
from mjfinger.io.frames import column_block
from mjfinger.io.outdir import record_written
from mjfinger.model.finger import Finger

ROM_GRID_POINTS = 7  # per joint: the moment-arm grid over the joint ranges has 7^4 = 2401 postures


def agreement(om, model: mujoco.MjModel, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> dict:
    """How the OpenSim model compares with the MuJoCo one at the states (q, v, a) [rad,
    rad/s, rad/s^2] (T, 4), JOINTS order: the largest differences of tendon length and
    moment arm [mm] per tendon, and of the inverse dynamics (OpenSim's
    InverseDynamicsSolver against mj_inverse, no external load) relative to the largest
    MuJoCo joint moment."""
    import opensim as osim


    finger = Finger(model)
    state = om.initSystem()
    cs = om.getCoordinateSet()
    coords = [cs.get(j) for j in JOINTS]
    order = [JOINTS.index(cs.get(i).getName()) for i in range(cs.getSize())]  # OpenSim's u order
    paths = {t: osim.PathActuator.safeDownCast(om.getForceSet().get(t)).getGeometryPath() for t in TENDONS}
    solver = osim.InverseDynamicsSolver(om)
    dL = {t: 0.0 for t in TENDONS}
    dW = {t: 0.0 for t in TENDONS}
    d = finger.data
    tau_mj, tau_os = np.zeros((len(q), 4)), np.zeros((len(q), 4))
    for k in range(len(q)):
        for c, qj, vj in zip(coords, q[k], v[k]):
            c.setValue(state, float(qj), False)
            c.setSpeedValue(state, float(vj))
        om.realizeVelocity(state)
        finger.set_posture(q[k])
        W = -finger.tendon_jacobian()
        L = d.ten_length[finger.tendon_ids]
        for i, t in enumerate(TENDONS):
            dL[t] = max(dL[t], abs(paths[t].getLength(state) - L[i]))
            for jj, c in enumerate(coords):
                dW[t] = max(dW[t], abs(paths[t].computeMomentArm(state, c) - W[i, jj]))
        udot = osim.Vector(4, 0.0)
        for i, jj in enumerate(order):
            udot.set(i, float(a[k, jj]))
        g = solver.solve(state, udot)
        for i, jj in enumerate(order):
            tau_os[k, jj] = g.get(i)
        d.qpos[finger.qadr], d.qvel[finger.dofadr], d.qacc[finger.dofadr] = q[k], v[k], a[k]
        mujoco.mj_inverse(model, d)
        tau_mj[k] = d.qfrc_inverse[finger.dofadr]
    scale = max(float(np.max(np.abs(tau_mj))), 1e-12)
    return {"frames_checked": len(q),
            "length_max_difference_mm": {t: 1e3 * v_ for t, v_ in dL.items()},
            "moment_arm_max_difference_mm": {t: 1e3 * v_ for t, v_ in dW.items()},
            "inverse_dynamics_max_difference_relative": float(np.max(np.abs(tau_os - tau_mj)) / scale),
            "note": "OpenSim (this folder's index_finger.osim) against MuJoCo (the run's model.mjb) at the run's frames; "
                    "inverse dynamics without the fingertip load (gravity and inertia: the skeleton). Where MuJoCo's "
                    "side site forces a wrap although the straight path misses the cylinder on the other side, "
                    "OpenSim's quadrant does not, and the two paths differ (seen for UI at strong MP abduction)"}


def path_moment_arms(model: mujoco.MjModel, q: np.ndarray) -> np.ndarray:
    """Moment arms W = -dL/dq [m/rad] (T, 11, 4) of the MJCF paths themselves (what a .osim
    path carries: no LU-on-FDP reading) at the postures q [rad] (T, 4)."""
    finger = Finger(model)
    W = np.zeros((len(q), len(TENDONS), 4))
    for k, qk in enumerate(q):
        finger.set_posture(qk)
        W[k] = -finger.tendon_jacobian()
    return W


def read_sto(path: Path) -> tuple[list[str], np.ndarray]:
    """Column names and rows of an OpenSim .sto/.mot table."""
    lines = path.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    names = lines[k + 1].split("\t")
    return names, np.array([[float(v) for v in line.split("\t")] for line in lines[k + 2:] if line.strip()])


def rom_agreement(om, model: mujoco.MjModel, grid: np.ndarray) -> dict:
    """The largest moment-arm difference [mm] per tendon between OpenSim and MuJoCo over
    the postures grid [rad] (N, 4), away from the run's frames, and where it is."""
    import opensim as osim

    finger = Finger(model)
    state = om.initSystem()
    cs = om.getCoordinateSet()
    coords = [cs.get(j) for j in JOINTS]
    paths = {t: osim.PathActuator.safeDownCast(om.getForceSet().get(t)).getGeometryPath() for t in TENDONS}
    worst = {t: (0.0, None) for t in TENDONS}
    for qk in grid:
        for c, qj in zip(coords, qk):
            c.setValue(state, float(qj), False)
        om.realizePosition(state)
        finger.set_posture(qk)
        W = -finger.tendon_jacobian()
        for i, t in enumerate(TENDONS):
            diff = max(abs(paths[t].computeMomentArm(state, c) - W[i, jj]) for jj, c in enumerate(coords))
            if diff > worst[t][0]:
                worst[t] = (diff, qk)
    return {"postures": len(grid), "points_per_joint": ROM_GRID_POINTS,
            "moment_arm_max_difference_mm": {t: 1e3 * w for t, (w, _) in worst.items()},
            "at_posture_deg": {t: None if qk is None else np.round(np.degrees(qk), 1).tolist() for t, (_, qk) in worst.items()},
            "note": "over a grid spanning every joint's range, not only the run's frames; each WrapCylinder's quadrant "
                    "faces the centre of the arc MuJoCo's path wraps on it over this grid"}


def run_tools(out: Path, fr: dict, model: mujoco.MjModel, f_opt: dict[str, float], loads: bool, exponent: float = 2.0,
              lost: frozenset[str] = frozenset()) -> dict:
    """OpenSim's own tools on the export as written (setup_id.xml, setup_so.xml), from the
    export folder: ID against the run's joint moments (frames.csv tau, relative to the
    largest), and StaticOptimization's forces against mjfinger's solution of the same
    plain problem (plain_static_optimisation on OpenSim's ID moments and MuJoCo's
    moment arms at the frames)."""
    import opensim as osim

    here = os.getcwd()
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.chdir(out)  # the setups' paths are relative to the export folder
        with tempfile.TemporaryFile("w+") as log:  # OpenSim's tools print a model summary, and SO its failures, on stdout
            os.dup2(log.fileno(), 1)
            osim.InverseDynamicsTool("setup_id.xml").run()
            osim.AnalyzeTool("setup_so.xml").run()
            os.dup2(saved, 1)
            log.seek(0)
            so_failed = log.read().count("OPTIMIZATION FAILED")  # SO's frames "too weak" for the plain problem
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.chdir(here)
    for f in sorted((out / "id_results").glob("*")) + sorted((out / "so_results").glob("*")):
        if f.is_file() and not f.is_symlink():
            record_written(f)  # OpenSim wrote them for mjfinger: part of the run folder's manifest
    names, rows = read_sto(out / "id_results" / "inverse_dynamics.sto")
    t = fr["t_s"]
    tau_os = np.column_stack([rows[:, names.index(f"{j}_moment")] for j in JOINTS])
    tau_run = column_block(fr, "tau")
    scale = max(float(np.max(np.abs(tau_run))), 1e-12)
    id_rel = float(np.max(np.abs(tau_os - tau_run[: len(tau_os)])) / scale)
    names, rows = read_sto(out / "so_results" / "mjfinger_so_StaticOptimization_force.sto")
    F_so = np.column_stack([rows[:, names.index(tn)] for tn in TENDONS])
    W = path_moment_arms(model, np.radians(column_block(fr, "q_deg"))[: len(F_so)])
    # the moments SO balanced (its accelerations come from its own spline of the motion)
    tau_so = np.einsum("tij,ti->tj", W, F_so)
    pull, F_qp = [i for i, tn in enumerate(TENDONS) if tn not in lost], np.zeros_like(F_so)  # the actuators SO may use
    F_qp[:, pull] = plain_static_optimisation(W[:, pull], tau_so, np.array([f_opt[TENDONS[i]] for i in pull]), exponent)
    return {"frames": len(F_so), "inverse_dynamics_vs_run_relative": id_rel, "external_loads": loads, "activation_exponent": exponent,
            "static_optimization_min_force_N": float(F_so.min()),
            "static_optimization_moments_vs_id_max_Nm": float(np.max(np.abs(tau_so - tau_os[: len(F_so)]))),
            "static_optimization_vs_plain_qp_max_N": float(np.max(np.abs(F_so - F_qp))),
            "static_optimization_failed_frames": so_failed,
            "time_span_s": [float(t[0]), float(t[-1])],
            "note": "OpenSim's InverseDynamicsTool (its spline derivatives of kinematics.mot, the exported load) "
                    "against frames.csv's moments (Euler-consistent derivatives); StaticOptimization (sum of activations to "
                    "activation_exponent, controls 0..1) against mjfinger's Clarabel solution of that plain problem for the moments "
                    "SO balanced (within static_optimization_moments_vs_id_max_Nm of the ID tool's) - not "
                    "mjfinger's own problem, which adds the extensor mechanism of eq. (14)"}
