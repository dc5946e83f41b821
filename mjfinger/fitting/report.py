"""The fitted routes checked and written: fit-tendons --check grids, the fit report,
its verdict against the tolerances, and the writers of models/*.xml, the routing JSON
and the README tables."""

from __future__ import annotations

import math

import numpy as np

from mjfinger import JOINTS, TENDONS
from mjfinger.core.assets import MODELS_DIR
from mjfinger.core.params import ParameterSet
from mjfinger.fitting.targets import crossing_targets
from mjfinger.io.outdir import write_file_atomic
from mjfinger.model.excursion import ExcursionModel, range_of_motion
from mjfinger.model.finger import FINGERPRINT_FILE, MODEL_FILES, Finger, spatial_key, write_fingerprint
from mjfinger.model.mjcf_builder import build_finger_xml
from mjfinger.model.routing import ROUTING_FILE, ROUTING_FILES, Crossing, mp_hinge_order, save_routing

README_BEGIN, README_END = "<!-- fit-table:begin -->", "<!-- fit-table:end -->"
# Fit and check tolerances (mm): the excursion fit of every crossing must meet them.
W_RMS_TOL_MM, W_MAX_TOL_MM, E_RMS_TOL_MM = 0.5, 1.0, 0.3


# ----------------------------------------------------------------------------
# Fit report (`mjfinger fit-tendons --check`)
# ----------------------------------------------------------------------------
def check_grids(params: ParameterSet, *, sweep_step_deg: float = 0.25, grid_n: int = 7):
    """Postures [rad] of the check: single-joint sweeps (dict joint -> (T, 4)) and a
    grid_n^4 grid over the whole range of motion (T, 4)."""
    rom = range_of_motion(params)
    sweeps = {}
    for k, j in enumerate(JOINTS):
        lo, hi = rom[j]
        n = int(round(math.degrees(hi - lo) / sweep_step_deg)) + 1
        q = np.zeros((n, 4))
        q[:, k] = np.linspace(lo, hi, n)
        sweeps[j] = q
    axes = [np.linspace(*rom[j], grid_n) for j in JOINTS]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)
    return sweeps, grid


def _errors(dw: np.ndarray, de: np.ndarray) -> dict:
    """RMS / max of moment-arm errors dw [m/rad] and excursion errors de [m], in mm, and
    whether they are within the general tolerance."""
    dw, de = dw * 1e3, de * 1e3
    e = {"W_rms_mm": float(np.sqrt(np.mean(dw**2))), "W_max_mm": float(np.max(np.abs(dw))),
         "E_rms_mm": float(np.sqrt(np.mean(de**2))), "E_max_mm": float(np.max(np.abs(de)))}
    e["within_tolerance"] = bool(e["W_rms_mm"] <= W_RMS_TOL_MM and e["W_max_mm"] <= W_MAX_TOL_MM
                                 and e["E_rms_mm"] <= E_RMS_TOL_MM)
    return e


def _hood_additive(params: ParameterSet, sweeps: dict, grid: np.ndarray) -> dict:
    """The additive reading the hood crossings are fitted to (crossing_targets' hood
    targets), at the check's postures: per joint (pip, dip), E [m] and W [m/rad] on that
    joint's sweep (T,), and W on the grid (G,). E is the arm integrated from 0 by the
    trapezoid rule on the sweep's own 0.25 deg steps (error ~1e-8 m against the 0.3 mm
    tolerance; the targets' own quadrature is too slow for a 2 s check)."""
    targets = crossing_targets(params)
    out = {}
    for j in ("pip", "dip"):
        k = JOINTS.index(j)
        arm = targets[f"hood.{j}"].moment_arm
        phi = sweeps[j][:, k]
        mesh = np.union1d(phi, [0.0])  # from the straight finger, where E = 0
        Wm = arm(mesh)
        E_mesh = np.concatenate([[0.0], np.cumsum(0.5 * (Wm[1:] + Wm[:-1]) * np.diff(mesh))])
        E_mesh -= E_mesh[np.searchsorted(mesh, 0.0)]
        values, where = np.unique(grid[:, k], return_inverse=True)
        out[j] = (np.interp(phi, mesh, E_mesh), np.interp(phi, mesh, Wm), arm(values)[where])
    return out


def fit_report(params: ParameterSet, source: str = "mujoco") -> dict:
    """Per tendon and joint: RMS/max excursion error (single-joint sweeps) and RMS/max
    moment-arm error (sweeps and the 4-D grid together), in mm, MJCF vs eqs. (4a)-(4k).
    Pairs where the analytic arm is zero everywhere and the model's too are omitted."""
    lu_origin = params.value("model.lu_origin")
    em = ExcursionModel.from_params(params)
    finger = Finger.load(source)
    sweeps, grid = check_grids(params)
    hood = _hood_additive(params, sweeps, grid)
    E_grid_mj, W_grid_mj = finger.excursions_and_moment_arms(grid, lu_origin=lu_origin)
    W_grid_an = em.moment_arms(grid)
    report: dict = {"source": source, "units": "mm (moment arms mm/rad)",
                    "tolerance": {"W_rms_mm": W_RMS_TOL_MM, "W_max_mm": W_MAX_TOL_MM, "E_rms_mm": E_RMS_TOL_MM},
                    "grid": {"sweep_step_deg": 0.25, "grid_points_per_joint": 7}, "pairs": {}}
    for k, j in enumerate(JOINTS):
        q = sweeps[j]
        E_mj, W_mj = finger.excursions_and_moment_arms(q, lu_origin=lu_origin)
        E_an, W_an = em.evaluate(q)
        for i, t in enumerate(TENDONS):
            w_an = np.concatenate([W_an[:, i, k], W_grid_an[:, i, k]])
            w_mj = np.concatenate([W_mj[:, i, k], W_grid_mj[:, i, k]])
            if np.all(w_an == 0) and np.all(np.abs(w_mj) < 1e-9):
                continue
            entry = _errors(w_mj - w_an, E_mj[:, i] - E_an[:, i])
            if f"{t}.{j}" in HOOD_PAIRS:
                # held to the general tolerance against the additive reading its path is
                # fitted to; that reading's own error against eqs. (4j)-(4k) is reported beside
                E_add, W_add, W_add_grid = hood[j]
                w_add = np.concatenate([W_add, W_add_grid])
                entry["vs_additive"] = _errors(w_mj - w_add, E_mj[:, i] - E_add)
                entry["additive_reading"] = _errors(w_add - w_an, E_add - E_an[:, i])
                entry["within_tolerance"] = entry["vs_additive"]["within_tolerance"]
            report["pairs"][f"{t}.{j}"] = entry
    report["all_within_tolerance"] = all(e["within_tolerance"] for e in report["pairs"].values())
    return report


# Tendon-joint pairs that no additive path can reproduce: the min of eqs. (4j)-(4k)
# couples PIP and DIP, and its DIP arm jumps between 0 and -r_TE = -1.88 mm, so no
# smooth path gets the max error below ~0.94 mm. Their paths are fitted to the additive
# reading (crossing_targets) and held to the general tolerance against it (`vs_additive`
# of their entry); their error against the min is reported, beside that reading's own
# (`additive_reading`: what a path that met it exactly would show).
HOOD_PAIRS = {"EC.pip", "EC.dip", "EI.pip", "EI.dip"}


def verdict(report: dict) -> dict:
    """Pass/fail of a fit report: every pair within the general tolerance (the hood pairs
    against the additive reading)."""
    failing = [pair for pair, e in report["pairs"].items() if not e["within_tolerance"]]
    return {"pass": not failing, "failing": failing, "hood_pairs": sorted(HOOD_PAIRS),
            "hood_tolerance": "the general tolerance against the additive reading (vs_additive); "
                              "additive_reading = that reading against eqs. (4j)-(4k)"}


def fixed_coefficients(params: ParameterSet, *, grid_n: int = 9) -> dict[str, dict[str, float]]:
    """Constant moment arms: for each tendon and joint, the constant w that fits the
    paper's moment arm W(q) best in the least-squares sense over a grid_n^4 grid of
    the range of motion, i.e. the mean of W over the grid (for Landsmeer I, exactly -r;
    compare eqs. 6-7, which average over 0-100 deg of one joint). Returns MuJoCo
    fixed-tendon coefficients, dL/dq = -w [m/rad]. LU's coefficients are its own
    path's (eq. 4i without -E_FDP), as for the spatial model."""
    em = ExcursionModel.from_params(params.with_overrides({"model.lu_origin": "fixed"}, origin="fixed fit"))
    rom = range_of_motion(params)
    axes = [np.linspace(*rom[j], grid_n) for j in JOINTS]
    q = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)
    w = em.moment_arms(q).mean(axis=0)  # (11, 4)
    return {t: {j: float(-w[i, k]) for k, j in enumerate(JOINTS)} for i, t in enumerate(TENDONS)}


def outputs(moment_arm_data: str = "table2") -> list:
    """The files `fit-tendons --moment-arm-data X` writes: under table2 the routing, the
    spatial and the fixed model; under measured or evidence their routing and spatial model
    (no fixed variant); always the engine fingerprint."""
    if moment_arm_data == "table2":
        return [ROUTING_FILE, MODEL_FILES["mujoco"], MODEL_FILES["fixed"], FINGERPRINT_FILE]
    return [ROUTING_FILES[moment_arm_data], MODEL_FILES[spatial_key(moment_arm_data)], FINGERPRINT_FILE]


def write_models(params: ParameterSet, routing: dict[str, Crossing], report: dict | None = None, *,
                 moment_arm_data: str = "table2") -> list[str]:
    """Write models/routing.json, models/index_finger.xml and models/index_finger_fixed.xml;
    under measured or evidence their routing JSON and spatial model (outputs())."""
    if moment_arm_data != "table2":
        key = spatial_key(moment_arm_data)
        save_routing(routing, report or {}, ROUTING_FILES[moment_arm_data], mp_hinge_order(moment_arm_data))
        write_file_atomic(MODEL_FILES[key], build_finger_xml(params, routing, tendon_kind="spatial",
                                                             model_name=MODEL_FILES[key].stem))
    else:
        save_routing(routing, report or {})  # report: the fit error of the previous write (see cmd_fit_tendons)
        write_file_atomic(MODEL_FILES["mujoco"], build_finger_xml(params, routing, tendon_kind="spatial"))
        write_file_atomic(MODEL_FILES["fixed"], build_finger_xml(params, routing, tendon_kind="fixed",
                                                         fixed_coef=fixed_coefficients(params), model_name="index_finger_fixed"))

    write_fingerprint()  # the engine these routes were fitted under
    return [str(p) for p in MODEL_FILES.values()] + [str(FINGERPRINT_FILE)]


def report_markdown(spatial: dict, fixed: dict | None = None) -> str:
    """The fit-error table of models/README.md (mm)."""
    head = "| pair | W rms | W max | E rms | E max | within tolerance |" + (" fixed W rms | fixed W max |" if fixed else "")
    sep = "|---|---|---|---|---|---|" + ("---|---|" if fixed else "")
    rows = [head, sep]
    for pair, e in spatial["pairs"].items():
        ok = "yes" if e["within_tolerance"] else "NO"
        if pair in HOOD_PAIRS:  # held against the additive reading (HOOD_PAIRS)
            v, f = e["vs_additive"], e["additive_reading"]
            ok = (f"{ok}, vs additive: W rms {v['W_rms_mm']:.3f} / max {v['W_max_mm']:.3f}, E rms {v['E_rms_mm']:.3f} "
                  f"(the additive reading itself: W rms {f['W_rms_mm']:.3f} / max {f['W_max_mm']:.3f}, E rms {f['E_rms_mm']:.3f})")
        row = f"| {pair} | {e['W_rms_mm']:.3f} | {e['W_max_mm']:.3f} | {e['E_rms_mm']:.3f} | {e['E_max_mm']:.3f} | {ok} |"
        if fixed:
            f = fixed["pairs"].get(pair)
            row += f" {f['W_rms_mm']:.2f} | {f['W_max_mm']:.2f} |" if f else " - | - |"
        rows.append(row)
    return "\n".join(rows) + "\n"


def update_readme_table(spatial: dict, fixed: dict) -> None:
    """Replace the generated table in models/README.md."""
    path = MODELS_DIR / "README.md"
    text = path.read_text()
    a, b = text.index(README_BEGIN) + len(README_BEGIN), text.index(README_END)
    write_file_atomic(path, text[:a] + "\n" + report_markdown(spatial, fixed) + text[b:])
