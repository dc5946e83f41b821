"""Experiment file -> pipeline -> results folder.

trajectory -> inverse dynamics (tau) -> tendon forces (QP) -> joint reactions ->
frames.csv, summary.json, model.xml, figures (and video, mjfinger.render).

Results are written to a temporary folder beside DIR and moved into place only when
complete, so DIR is either a complete result or absent.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import tempfile
import time
import tomllib
from pathlib import Path
from typing import Any, Callable

import mujoco
import numpy as np

from mjfinger import JOINTS, TENDONS, __version__
from mjfinger.contact import FingertipLoad, PlateFixture
from mjfinger.errors import InputFileError, UserError
from mjfinger.excursion import ExcursionModel, range_of_motion
from mjfinger.inverse import InverseResult, disable_limits, inverse_dynamics
from mjfinger.model import Finger, configure, model_path
from mjfinger.params import Param, ParameterSet, STATUSES, load_defaults
from mjfinger.reactions import ReactionSolver
from mjfinger.tendon_qp import ALPHAS, ExtensorMechanism, TendonForceQP, TrajectoryQP
from mjfinger.trajectory import GENERATORS, Kinematics, Trajectory, euler_consistent_derivatives, read_csv

EXPERIMENTS_DIR = Path(__file__).resolve().parent.parent / "experiments"
BUILTIN = {"pinch": "pinch.toml", "pinch-strong": "pinch_strong.toml", "disc": "disc.toml"}
T = {t: i for i, t in enumerate(TENDONS)}


# ----------------------------------------------------------------------------
# Loading an experiment
# ----------------------------------------------------------------------------
@dataclasses.dataclass
class Experiment:
    name: str
    params: ParameterSet
    trajectory: Trajectory
    origin: str


def _flatten_file(tree: dict, prefix: str, origin: str, out: dict[str, Any]) -> None:
    for k, v in tree.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict) and "value" not in v:
            _flatten_file(v, key, origin, out)
        else:
            out[key] = v


def _experiment_entries(path: Path, seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    """Dotted key -> value or {value, unit, status, source} table, with `experiment.base` inheritance."""
    if path in seen:
        raise InputFileError(f"{path}: experiment.base forms a cycle")
    try:
        tree = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such experiment file") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputFileError(f"{path}: not valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise InputFileError(f"{path}: not a text file") from None
    for section in tree:
        if section not in ("experiment", "trajectory", "hand", "load", "model", "solver"):
            raise InputFileError(f"{path}: unknown section [{section}]; expected experiment, trajectory, hand, load, model, solver")
    entries: dict[str, Any] = {}
    _flatten_file(tree, "", str(path), entries)
    base = entries.pop("experiment.base", None)
    if base is not None:
        base_name = base["value"] if isinstance(base, dict) else base
        inherited = _experiment_entries((path.parent / base_name).resolve(), seen + (path,))
        inherited.update(entries)
        entries = inherited
    return entries


def _apply_entries(defaults: ParameterSet, entries: dict[str, Any], origin: str) -> ParameterSet:
    params = dict((k, defaults[k]) for k in defaults.keys())
    plain = {}
    for key, v in entries.items():
        if isinstance(v, dict):
            missing = [f for f in ("value", "unit", "status", "source") if f not in v]
            if missing:
                raise InputFileError(f"{origin}: '{key}' needs {', '.join(missing)} (a table {{value, unit, status, source}}) or a plain value")
            if v["status"] not in STATUSES:
                raise InputFileError(f"{origin}: '{key}' has status {v['status']!r}; expected one of {', '.join(STATUSES)}")
            if key in params and params[key].unit != v["unit"]:
                raise InputFileError(f"{origin}: '{key}' is in {v['unit']!r}; mjfinger expects {params[key].unit!r}")
            old = params.get(key)
            rng = v.get("range")
            params[key] = Param(key=key, value=v["value"], unit=v["unit"], status=v["status"], source=v["source"],
                                range=tuple(rng) if rng else (old.range if old else None),
                                choices=old.choices if old else None)
        elif key in params:
            plain[key] = v
        else:
            raise InputFileError(f"{origin}: '{key}' = {v!r} is not a known parameter; new keys need a table {{value, unit, status, source}}")
    out = ParameterSet(params)
    return out.with_overrides(plain, origin=origin) if plain else out


# Parameters that are compiled into models/index_finger.xml by `mjfinger fit-tendons`:
# changing them at run time would silently do nothing, so it is refused.
BAKED_PREFIXES = ("segment.", "range_deg.")
# Parameters that act only through the analytic excursion model (the MJCF routing is
# fitted to their defaults): refused unless model.moment_arm_source = analytic.
ANALYTIC_ONLY_PREFIXES = ("excursion.", "model.beta_RB", "model.beta_UB", "model.hood_excursion")


def ineffective_reason(key: str, moment_arm_source: str) -> str | None:
    """Why overriding `key` would have no effect for this source (None if it acts)."""
    if key.startswith(BAKED_PREFIXES):
        return ("is compiled into models/index_finger.xml; change mjfinger/data/parameters.toml and run "
                "`mjfinger fit-tendons` to rebuild the model")
    if key.startswith(ANALYTIC_ONLY_PREFIXES) and moment_arm_source != "analytic":
        return (f"acts only through the analytic excursion model, but model.moment_arm_source = {moment_arm_source} "
                "(whose routing is fitted to the defaults); add --set model.moment_arm_source=analytic")
    return None


def _check_effective(params: ParameterSet, keys, origin: str) -> None:
    source = params.value("model.moment_arm_source")
    for key in keys:
        why = ineffective_reason(key, source)
        if why:
            raise UserError(f"{origin}: {key} {why}")


def load_experiment(target: str, overrides: dict[str, str] | None = None) -> Experiment:
    """TARGET: a built-in name, an experiment file (.toml) or a trajectory file (.csv)."""
    defaults = load_defaults()
    overrides = overrides or {}
    if target in BUILTIN or target.endswith(".toml"):
        path = (EXPERIMENTS_DIR / BUILTIN[target]) if target in BUILTIN else Path(target)
        origin = str(path)
        entries = _experiment_entries(path.resolve())
        params = _apply_entries(defaults, entries, origin)
        params = params.with_overrides(overrides)
        _check_effective(params, [k for k in entries if k in defaults], origin)
        _check_effective(params, overrides, "--set")
        kind = params.value("trajectory.kind") if "trajectory.kind" in params else None
        if kind in GENERATORS:
            traj = GENERATORS[kind](params)
        elif kind == "csv":
            csv_path = Path(params.value("trajectory.file"))
            if not csv_path.is_absolute():
                csv_path = path.parent / csv_path
            traj = read_csv(csv_path, rom_rad=range_of_motion(params))
        else:
            raise InputFileError(f"{origin}: trajectory.kind = {kind!r}; expected one of {', '.join(list(GENERATORS) + ['csv'])}")
        name = params.value("experiment.name") if "experiment.name" in params else path.stem
    elif target.endswith(".csv"):
        params = defaults.with_overrides(overrides)
        _check_effective(params, overrides, "--set")
        traj = read_csv(target, rom_rad=range_of_motion(params))
        origin, name = target, Path(target).stem
    else:
        raise UserError(f"run: target {target!r} is not a built-in experiment ({', '.join(BUILTIN)}), a .toml experiment file or a .csv trajectory")
    from mjfinger.excursion import check_posture

    check_posture(traj.q, params, what=origin)
    return Experiment(name=name, params=params, trajectory=traj, origin=origin)


# ----------------------------------------------------------------------------
# The pipeline
# ----------------------------------------------------------------------------
@dataclasses.dataclass
class RunResult:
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


def build_analysis_finger(params: ParameterSet, h: float, source: str = "mujoco") -> Finger:
    """The finger as simulated: palm elevation and gravity from params, joint limits off,
    Euler integrator with timestep = frame interval h (so replay reproduces the
    Euler-consistent derivatives of mjfinger.trajectory)."""
    model = mujoco.MjModel.from_xml_path(str(model_path(source)))
    configure(model, palm_elevation_deg=params.value("hand.palm_elevation_deg"), gravity_mps2=params.si("hand.gravity_mps2"))
    disable_limits(model)
    # no MuJoCo contacts or constraints take part (the load is an explicit force)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    model.opt.timestep = h
    model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_EULER)
    finger = Finger(model)
    # the exact model simulated, saved now: mj_saveLastXML copies the compiled values
    # (palm elevation, timestep, flags) back into the last XML parsed, which must be this one
    finger.model_xml = saved_xml(model)
    return finger


def model_binary(model: mujoco.MjModel) -> bytes:
    fd, name = tempfile.mkstemp(suffix=".mjb")
    os.close(fd)
    path = Path(name)
    try:
        mujoco.mj_saveModel(model, str(path), None)
        return path.read_bytes()
    finally:
        path.unlink(missing_ok=True)


def saved_xml(model: mujoco.MjModel) -> str:
    fd, name = tempfile.mkstemp(suffix=".xml")
    os.close(fd)
    path = Path(name)
    try:
        mujoco.mj_saveLastXML(str(path), model)
        return path.read_text()
    finally:
        path.unlink(missing_ok=True)


def make_load(params: ParameterSet, finger: Finger, traj: Trajectory) -> tuple[FingertipLoad, PlateFixture | None]:
    """The fingertip load of the experiment: plate fixture, finger-frame force, CSV force or none."""
    scale = float(params.value("load.force_scale"))
    if traj.tip_force is not None:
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
        probe = FingertipLoad(finger)
        finger.set_posture(traj.q[-1])
        c = finger.data.geom_xpos[probe.pad_geom].copy()
        direction = params.value("load.direction") if "load.direction" in params else "vertical"
        if direction == "vertical":
            normal = np.array([0.0, 0.0, 1.0])
        elif direction == "pad_normal":  # plate square to the pulp: force along the distal dorsal axis
            dist = mujoco.mj_name2id(finger.model, mujoco.mjtObj.mjOBJ_BODY, "distal")
            normal = finger.data.xmat[dist].reshape(3, 3)[:, 2].copy()
        else:
            raise InputFileError(f"load.direction = {direction!r}; expected vertical or pad_normal")
        # surface point: the pad's lowest point at the final posture, moved into the pad by target/k
        point = c - (probe.pad_radius - target / k) * normal
        fixture = PlateFixture(point=point, normal=normal, stiffness=k, damping=b).scaled(scale)
        return FingertipLoad(finger, fixture=fixture), fixture
    if kind == "finger_frame":
        # force fixed in the distal phalanx frame: normal pushes the pad dorsally (+z),
        # tangential opposes the pad's ulnar travel (+y, radial)
        local = np.array([0.0, params.si("load.tangential_N"), params.si("load.normal_N")]) * scale
        dist = mujoco.mj_name2id(finger.model, mujoco.mjtObj.mjOBJ_BODY, "distal")
        forces = np.zeros((len(traj.t), 3))
        for i, q in enumerate(traj.q):
            finger.set_posture(q)
            forces[i] = finger.data.xmat[dist].reshape(3, 3) @ local
        return FingertipLoad(finger, prescribed=forces), None
    raise InputFileError(f"load.kind = {kind!r}; expected none, plate or finger_frame")


def band_epsilons(E: np.ndarray, reading: str) -> np.ndarray:
    """eps_RB, eps_UB of eq. (13b) [m], shape (T, 2), from excursions E (T, 11).

    literal: eps = E_band + E_TE - E_ES from the straight finger; initial: the same
    minus its value in the first frame; flipped: the literal value negated."""
    eps = np.stack([E[:, T["RB"]] + E[:, T["TE"]] - E[:, T["ES"]], E[:, T["UB"]] + E[:, T["TE"]] - E[:, T["ES"]]], axis=1)
    if reading == "initial":
        eps = eps - eps[0]
    elif reading == "flipped":
        eps = -eps
    return eps


# Joints each element acts on in the 'network' reading (MODEL-NOTES 5): the long
# extensors and the intrinsics act at the MP only, the bands distally; flexors and
# LU's FDP coupling keep their whole-path arms.
NETWORK_JOINTS = {
    "TE": ("dip",), "ES": ("pip",), "RB": ("pip", "dip"), "UB": ("pip", "dip"),
    "FDS": JOINTS, "FDP": JOINTS, "EC": ("mp_flex", "mp_add"), "EI": ("mp_flex", "mp_add"),
    "RI": ("mp_flex", "mp_add"), "UI": ("mp_flex", "mp_add"), "LU": ("mp_flex", "mp_add"),
}


def network_moment_arms(W_own: np.ndarray, lu_origin: str) -> np.ndarray:
    """Mask whole-path moment arms (T, 11, 4) to the network reading. W_own must hold
    LU's own path (no -FDP term); the FDP coupling is added back after masking."""
    W = np.zeros_like(W_own)
    for t, joints in NETWORK_JOINTS.items():
        for j in joints:
            W[:, T[t], JOINTS.index(j)] = W_own[:, T[t], JOINTS.index(j)]
    if lu_origin == "fdp":
        W[:, T["LU"]] -= W_own[:, T["FDP"]]
    return W


def moment_arm_function(params: ParameterSet, finger: Finger | None = None) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """q [rad] (T, 4) -> (E [m] (T, 11), W [m/rad] (T, 11, 4)) of the source and reading
    in params: model.moment_arm_source, model.lu_origin, model.force_transmission.
    `finger` is the spatial model to use for the 'mujoco' source (loaded if None)."""
    source = params.value("model.moment_arm_source")
    lu_origin = params.value("model.lu_origin")
    network = params.value("model.force_transmission") == "network"
    if source == "analytic":
        em_own = ExcursionModel.from_params(params.with_overrides({"model.lu_origin": "fixed"}, origin="analysis"))
        own = em_own.evaluate
    else:
        f = finger if (source == "mujoco" and finger is not None) else Finger.load(source)
        own = lambda q: f.excursions_and_moment_arms(q, lu_origin="fixed")

    def fn(q):
        return compose_moment_arms(*own(np.atleast_2d(q)), lu_origin=lu_origin, network=network)

    return fn


def compose_moment_arms(E_own: np.ndarray, W_own: np.ndarray, *, lu_origin: str, network: bool) -> tuple[np.ndarray, np.ndarray]:
    """From the tendons' own paths (LU without -E_FDP) to the excursions and moment arms
    of the reading: the LU origin on FDP (eq. 4i) and the network transmission."""
    E = E_own.copy()
    if lu_origin == "fdp":
        E[:, T["LU"]] -= E[:, T["FDP"]]
    if network:
        return E, network_moment_arms(W_own, lu_origin)
    W = W_own.copy()
    if lu_origin == "fdp":
        W[:, T["LU"]] -= W[:, T["FDP"]]
    return E, W


def moment_arms_for(params: ParameterSet, finger: Finger, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Excursions [m] (T, 11) and moment arms [m/rad] (T, 11, 4) used by the solve."""
    return moment_arm_function(params, finger)(q)


def run_pipeline(exp: Experiment, *, progress: Callable[[str], None] | None = None) -> RunResult:
    params, traj = exp.params, exp.trajectory
    seconds = {}
    t0 = time.perf_counter()
    kin = euler_consistent_derivatives(traj)
    finger = build_analysis_finger(params, kin.h, "mujoco")
    load, fixture = make_load(params, finger, traj)
    inv = inverse_dynamics(finger, kin, load)
    seconds["inverse_dynamics"] = time.perf_counter() - t0
    bad = np.nonzero(~np.all(np.isfinite(inv.tau), axis=1))[0]
    if len(bad):
        raise UserError(f"{exp.origin}: inverse dynamics gave a non-finite joint moment at frame {bad[0]} "
                        f"(t = {kin.t[bad[0]]:.4f} s); check the trajectory for jumps")

    t1 = time.perf_counter()
    if params.value("model.moment_arm_source") == "mujoco":
        # the spatial tendons at the very states of the inverse dynamics (captured there)
        E, W = compose_moment_arms(-(inv.ten_length - finger.L0), -inv.ten_jacobian,
                                   lu_origin=params.value("model.lu_origin"),
                                   network=params.value("model.force_transmission") == "network")
    else:
        E, W = moment_arms_for(params, finger, kin.q)
    eps = band_epsilons(E, params.value("model.epsilon_reading"))
    mech = ExtensorMechanism.from_params(params)
    n = len(kin.t)
    reserve = np.zeros((n, 4))
    if params.value("solver.reserves"):
        # reserve moments change the moment rows: per-frame OSQP
        qp = TendonForceQP(mech, reserves=True)
        F = np.zeros((n, len(TENDONS)))
        alpha = np.zeros((n, 3))
        status = []
        for k in range(n):
            sol = qp.solve(W[k], inv.tau[k], eps[k, 0], eps[k, 1])
            F[k], reserve[k] = sol.F, sol.reserve
            alpha[k] = [sol.alpha[a] for a in ALPHAS]
            status.append(sol.status)
            if progress and (k + 1) % 2000 == 0:
                progress(f"  tendon forces: frame {k + 1}/{n}")
        solver_info = {"osqp_frames": n, "rounds": 0}
    else:
        F, alpha, status, solver_info = TrajectoryQP(mech).solve(W, inv.tau, eps)
    seconds["tendon_forces"] = time.perf_counter() - t1

    t2 = time.perf_counter()
    rs = ReactionSolver(finger)
    reactions = np.zeros((n, 3))
    lu_origin = params.value("model.lu_origin")
    m, d = finger.model, finger.data
    for k in range(n):
        if not np.all(np.isfinite(F[k])):
            reactions[k] = np.nan
            continue
        d.qpos[finger.qadr], d.qvel[finger.dofadr], d.qacc[finger.dofadr] = kin.q[k], kin.v[k], kin.a[k]
        mujoco.mj_inverse(m, d)
        R = rs.reactions(F[k], inv.tip_force[k], lu_origin=lu_origin)
        reactions[k] = [np.linalg.norm(R[name]) for name in ("MP", "PIP", "DIP")]
    seconds["reactions"] = time.perf_counter() - t2

    ok = np.array([s in ("ok", "reserve") for s in status])
    torque_res, cons_res = 0.0, 0.0
    if ok.any():
        r = np.einsum("tij,ti->tj", W[ok], F[ok]) + reserve[ok] - inv.tau[ok]
        torque_res = float(np.max(np.abs(r)))
        cons = [mech.constraint_residuals(F[k], dict(zip(ALPHAS, alpha[k])), eps[k, 0], eps[k, 1]) for k in np.nonzero(ok)[0]]
        cons_res = float(np.max(np.abs(cons)))
    residuals = {"torque_max_Nm": torque_res, "torque_max_relative": torque_res / max(float(np.max(np.abs(inv.tau))), 1e-12),
                 "constraint_max_N": cons_res}
    return RunResult(exp, kin, inv, E, W, F, alpha, reserve, status, reactions, eps, residuals, seconds, finger.model_xml,
                     fixture, model_binary(finger.model), solver_info)


# ----------------------------------------------------------------------------
# Writing results
# ----------------------------------------------------------------------------
def frame_columns() -> list[str]:
    cols = ["t_s"] + [f"{j}_deg" for j in JOINTS] + [f"tau_{j}_Nm" for j in JOINTS]
    cols += [f"F_{t}_N" for t in TENDONS] + [f"alpha_{a}" for a in ALPHAS]
    cols += [f"reaction_{r}_N" for r in ("MP", "PIP", "DIP")] + ["tip_fx_N", "tip_fy_N", "tip_fz_N"]
    cols += ["reserve_max_Nm", "status"]
    cols += [f"E_{t}_mm" for t in TENDONS] + ["eps_RB_mm", "eps_UB_mm", "penetration_mm"]
    return cols


def _fmt(x: float) -> str:
    """Shortest text that reads back as the same double: the replay integrates these
    numbers open loop through unstable phases, where 9 digits would seed the drift."""
    x = float(x)
    if not np.isfinite(x):
        return "nan"
    return "0" if x == 0.0 else repr(x)


def write_frames_csv(res: RunResult, path: Path) -> None:
    k = res.kin
    with open(path, "w", newline="") as f:
        f.write(",".join(frame_columns()) + "\n")
        for i in range(len(k.t)):
            row = [k.t[i], *np.degrees(k.q[i]), *res.inverse.tau[i], *res.F[i], *res.alpha[i], *res.reactions[i],
                   *res.inverse.tip_force[i], float(np.max(np.abs(res.reserve[i]))) if np.all(np.isfinite(res.reserve[i])) else np.nan]
            tail = [*(res.E[i] * 1e3), *(res.eps[i] * 1e3), max(res.inverse.penetration[i], 0.0) * 1e3]
            f.write(",".join(_fmt(v) for v in row) + "," + res.status[i] + "," + ",".join(_fmt(v) for v in tail) + "\n")


def summary_dict(res: RunResult) -> dict:
    exp = res.experiment
    n = len(res.status)
    failed = sum(s not in ("ok", "reserve") for s in res.status)
    counts: dict[str, int] = {}
    for s in res.status:
        counts[s] = counts.get(s, 0) + 1
    return {
        "experiment": exp.name,
        "origin": exp.origin,
        "trajectory": {"frames": n, "dt_s": res.kin.h, "note": exp.trajectory.note,
                       "derivatives": "Euler-consistent finite differences (mjfinger.trajectory)"},
        "parameters": exp.params.summary(),
        "residuals": res.residuals,
        "solver": {"name": "osqp", "formulation": "convex QP in (F, P = alpha F), eqs. (14)-(17)",
                   "method": ("OSQP on every frame (reserves on)" if exp.params.value("solver.reserves") else
                              "OSQP on the first frame, batched active-set KKT solves of the reduced problem for the rest "
                              "(mjfinger.tendon_qp.TrajectoryQP; same optimum, OSQP fallback)"),
                   "osqp_frames": res.solver_info.get("osqp_frames"),
                   "frames": n, "failed_frames": failed, "status_counts": counts,
                   "reserve_frames": counts.get("reserve", 0), "seconds": round(sum(res.seconds.values()), 3),
                   "stage_seconds": {k: round(v, 4) for k, v in res.seconds.items()}},
        "fixture": None if res.fixture is None else {"type": "plate", "point_m": res.fixture.point.tolist(),
                                                     "normal": res.fixture.normal.tolist(),
                                                     "stiffness_N_per_m": res.fixture.stiffness, "damping_Ns_per_m": res.fixture.damping},
        "passive_moments_max_Nm": float(np.max(np.abs(res.inverse.passive))),
        "peak_forces_N": {t: float(np.nanmax(res.F[:, i])) for i, t in enumerate(TENDONS)},
        "mujoco_version": mujoco.__version__,
        "mjfinger_version": __version__,
    }


def check_out_dir(out: Path, force: bool) -> None:
    """Fail early (before any work) when the results folder cannot be used."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    if out.exists() and any(out.iterdir()) and not force:
        raise UserError(f"--out {out}: folder exists and is not empty; choose another or pass --force to replace it")


def prepare_out_dir(out: Path, force: bool) -> Path:
    """A fresh temporary folder beside `out` (moved into place by finish_out_dir)."""
    out = Path(out)
    check_out_dir(out, force)
    out.parent.mkdir(parents=True, exist_ok=True)
    return Path(tempfile.mkdtemp(prefix=f".{out.name}.incomplete-", dir=out.parent))


def finish_out_dir(tmp: Path, out: Path) -> None:
    out = Path(out)
    if out.exists():
        shutil.rmtree(out)
    os.replace(tmp, out)


def write_results(res: RunResult, out: Path, *, force: bool = False, video: bool = True,
                  progress: Callable[[str], None] | None = None) -> dict:
    """Write the results folder atomically; returns the summary."""
    from mjfinger import plots

    tmp = prepare_out_dir(out, force)
    try:
        write_frames_csv(res, tmp / "frames.csv")
        summary = summary_dict(res)
        (tmp / "model.xml").write_text(res.model_xml)
        (tmp / "model.mjb").write_bytes(res.model_mjb)  # the same model, every double exact (replay)
        t0 = time.perf_counter()
        plots.write_run_figures(tmp / "frames.csv", tmp, title=res.experiment.name)
        summary["solver"]["stage_seconds"]["figures"] = round(time.perf_counter() - t0, 4)
        if video:
            from mjfinger import render

            t0 = time.perf_counter()
            msg = render.render_run(tmp, tmp / "video.mp4", summary=summary)
            summary["video"] = msg
            summary["solver"]["stage_seconds"]["video"] = round(time.perf_counter() - t0, 4)
        (tmp / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
        finish_out_dir(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return summary
