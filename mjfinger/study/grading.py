"""How the study grades its verdicts beyond holds/fails: robustness over the parameter
uncertainty, counterfactual changes that make a failing finding hold, the root causes
that group the failures, and the choices the literal reading makes where the paper
prints nothing.

- Robustness: `p_holds` of a finding is the share of the calibration search's samples
  (the `estimate` parameters drawn uniformly within their ranges, on the reference
  reading) in which it holds. A pass with p_holds >= ROBUST_P is robust, below it a
  knife edge.
- Counterfactuals: COUNTERFACTUALS names, for a finding, the changes (a `--set` of a
  parameter or reading, or a named pair) that test its mechanism; the study re-scores the
  finding under each in turn, on top of the reading where it fails, until one makes it
  hold. Its cause is then *shown* (`cause_shown`); when none does, it stays *suspected*,
  and the full study searches SEARCH_CHANGES, alone and in pairs, and says what was
  tried and what, if anything, made it hold. The mechanism text of a failing finding
  ends with that result, so the text says only what a run showed.
- Causes: CAUSES groups the findings whose failures one mechanism produces; the study
  reports how many distinct causes the failing findings have.
- literal_choices: what the literal reading fixes that the paper does not print, each
  with its value (from the parameters) and the reading that tries the alternative.
"""

from __future__ import annotations

import numpy as np

from mjfinger import TENDONS
from mjfinger.config.experiment import load_experiment
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.analysis_model import palm_elevation_from_horizontal
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.io.frames import column_block
from mjfinger.model.finger import Finger

ROBUST_P = 0.8  # a pass that holds in at least this share of the uncertainty samples is robust

K0 = ({"model.K_N_per_m": "0"}, "the band elasticity removed (K = 0)")
PAD_NORMAL = ({"load.direction": "pad_normal"}, "the pinch force square to the pulp instead of vertical")
UI_FIXED = ({"model.alpha_bounds.UI": "[0.333, 0.333]"}, "alpha_UI fixed at the paper's initial 0.333")
LE_015 = ({"model.alpha_bounds.LE": "[0.15, 0.5]"}, "alpha_LE held at or above the paper's 0.15")
LU_FIXED = ({"model.lu_origin": "fixed"}, "the LU origin fixed to the hand (no -E_FDP in eq. 4i)")


def _pair(a: tuple, b: tuple) -> tuple[dict[str, str], str]:
    """Two changes made together, named as a pair."""
    return {**a[0], **b[0]}, f"{a[1]}, with {b[1]}"


# finding: the changes that test its cause, tried in order until one makes it hold on the
# reading where it fails: first the single change that states the mechanism, then named
# pairs where the mechanism needs a second condition to show.
COUNTERFACTUALS: dict[str, list[tuple[dict[str, str], str]]] = {
    "es_about_8n": [K0],
    "es_large_elastic": [({"model.epsilon_reading": "flipped"}, "eps of eq. (13b) with its sign reversed"),
                         ({"model.epsilon_reading": "flipped", "model.K_N_per_m": "5000"},
                          "eps of eq. (13b) with its sign reversed, with K at the top of its range (5000 N/m)")],
    "rb_equals_ub": [K0, _pair(K0, ({"model.hood_excursion": "ideal"}, "the lateral bands moving with ES (no min in 4j-4k)"))],
    "extensors_differ": [K0],
    "alpha_ui_minor": [K0],
    "extensors_brake": [({"trajectory.move_end_s": "0.14"}, "the pinch in 90 ms (Cole & Abbs) instead of 150 ms")],
    "fds_silent": [PAD_NORMAL],
    "strong_fds_first": [PAD_NORMAL, _pair(PAD_NORMAL, K0)],
    "strong_fds_intrinsics": [PAD_NORMAL, _pair(PAD_NORMAL, K0)],
    "intrinsics_silent": [UI_FIXED, PAD_NORMAL, _pair(PAD_NORMAL, UI_FIXED)],
    "ui_practically_zero": [UI_FIXED, _pair(PAD_NORMAL, UI_FIXED)],
    "alpha_ui_free": [UI_FIXED],
    "alpha_ui_falls": [PAD_NORMAL],
    "alpha_le": [LE_015, _pair(LE_015, ({"model.hood_excursion": "ideal"}, "the lateral bands moving with ES, where the "
                                                                           "bound is feasible"))],
    "alpha_le_steady": [LE_015, _pair(LE_015, ({"model.hood_excursion": "ideal"}, "the lateral bands moving with ES, "
                                                                                  "where the bound is feasible"))],
    "bands_follow_extensor": [LE_015, _pair(LE_015, ({"model.hood_excursion": "ideal"}, "the lateral bands moving with "
                                                                                        "ES, where the bound is feasible"))],
    "alpha_lu": [PAD_NORMAL, _pair(PAD_NORMAL, K0)],
    "mp_pip_similar": [({"model.moment_arm_data": "evidence"}, "every moment arm from the best reachable source "
                                                               "(docs/moment_arms.md) instead of Table 2"), LU_FIXED],
    "dip_smallest": [LU_FIXED, ({"model.moment_arm_data": "evidence"}, "every moment arm from the best reachable source "
                                                                       "(docs/moment_arms.md) instead of Table 2")],
    "joint_forces_6_9n": [LU_FIXED],
    # (the reversed load with K = 5000 holds too, but so does K = 5000 with the routes or the measured arms: K, not
    # the disc's load, decides it there, so that pair would not show this cause)
    "disc_ec_large": [K0, ({"load.tangential_N": "-0.5"}, "the disc's tangential load reversed")],
}

# The one changes a suspected cause is searched over, alone and in pairs (the full study):
# every named reading's change and the counterfactuals' own, each a single --set.
SEARCH_CHANGES: dict[str, dict[str, str]] = {
    "pad_normal": PAD_NORMAL[0], "alpha_UI 0.333": UI_FIXED[0], "alpha_LU 0.67": {"model.alpha_bounds.LU": "[0.67, 0.67]"},
    "alpha_LE >= 0.15": LE_015[0], "alpha_LE 0.33": {"model.alpha_bounds.LE": "[0.33, 0.33]"}, "K = 0": K0[0],
    "K = 5000": {"model.K_N_per_m": "5000"}, "eps flipped": {"model.epsilon_reading": "flipped"},
    "eps initial": {"model.epsilon_reading": "initial"}, "eps band_es": {"model.epsilon_reading": "band_es"},
    "network": {"model.force_transmission": "network"}, "MJCF arms": {"model.moment_arm_source": "mujoco"},
    "measured arms": {"model.moment_arm_data": "measured"}, "evidence arms": {"model.moment_arm_data": "evidence"},
    "LU origin fixed": LU_FIXED[0], "hood ideal": {"model.hood_excursion": "ideal"},
    "disc tangential reversed": {"load.tangential_N": "-0.5"}, "90 ms pinch": {"trajectory.move_end_s": "0.14"},
    "F_FDP >= F_LU": {"model.lu_fdp_tension": "true"},
}


CAUSES: list[dict] = [
    {"id": "vertical_load_demand", "findings": ["fds_silent", "strong_fds_first", "strong_fds_intrinsics", "intrinsics_silent",
                                                "alpha_lu"],
     "text": "the vertical pinch load asks an MP:PIP moment ratio FDP's arms cannot give, so the cheap MP flexors "
             "(FDS, RI, UI) join it"},
    {"id": "ui_recruitment", "findings": ["ui_practically_zero", "alpha_ui_free", "alpha_ui_falls", "alpha_ui_minor"],
     "text": "UI is recruited already in free motion with alpha_UI at a bound, where the paper's UI is silent at 0.333"},
    {"id": "alpha_le_bound", "findings": ["alpha_le", "alpha_le_steady", "bands_follow_extensor"],
     "text": "alpha_LE held at its bound 0: the long extensors pass nothing to the bands"},
    {"id": "band_elasticity", "findings": ["es_about_8n", "es_large_elastic", "rb_equals_ub", "extensors_differ"],
     "text": "the band elasticity K (eps_RB + eps_UB) of eq. (14) with eps measured from the straight finger"},
    {"id": "movement_time", "findings": ["extensors_brake"],
     "text": "the 150 ms movement decelerates too gently for the extensors' braking to show"},
    {"id": "route_placement", "findings": ["mp_pip_similar", "dip_smallest", "joint_forces_6_9n"],
     "text": "where the tendon routes cross the joints sets the joint reactions' balance"},
    {"id": "disc_load", "findings": ["disc_ec_large", "disc_fdp_grip", "disc_ui_adductor", "disc_ec_not_adductor",
                                     "disc_fdp_adduction"],
     "text": "the disc load is reconstructed (the paper's Fig. 4 was lost): its direction decides the disc findings"},
]


def robustness(samples: list[dict], keys: list[str], holds) -> dict[str, dict]:
    """{finding: {p_holds, samples}} over the search's results (holds(result_entry) -> bool)."""
    n = len(samples)
    return {k: {"p_holds": (float(np.mean([holds(r[k]) for r in samples])) if n else None), "samples": n}
            for k in keys}


def grade(holds: bool, status: str, p_holds: float | None) -> str:
    """One word a headline counts: robust | knife_edge | untestable | fails (a pinned quantity is
    untestable: it is the bound's)."""
    if status == "untestable":
        return "untestable"
    if not holds:
        return "fails"
    return "robust" if p_holds is not None and p_holds >= ROBUST_P else "knife_edge"


def causes_of(failing: set[str]) -> list[dict]:
    """The causes that account for the failing findings, each with those of its findings
    that fail; a failing finding in no group is its own cause."""
    out, seen = [], set()
    for c in CAUSES:
        hit = [f for f in c["findings"] if f in failing]
        if hit:
            out.append({"id": c["id"], "text": c["text"], "findings": hit})
            seen |= set(hit)
    out += [{"id": f, "text": "no shared cause identified", "findings": [f]} for f in sorted(failing - seen)]
    return out


def literal_choices() -> list[dict]:
    """What the literal reading fixes where the paper prints nothing, with the value it
    uses (from the parameters and the built-in pinch) and the reading that tries another."""

    exp = load_experiment("pinch")
    p, d = exp.params, load_defaults()
    tip_drop = _fingertip_drop_mm(exp)

    def val(key):
        return {"key": key, "value": p.value(key), "unit": p[key].unit, "source": p[key].source}

    return [
        {"choice": "'completely abducted' read as MP ab/adduction 0 deg", **val("trajectory.mp_add_deg"),
         "alternative": "abducted (-20 deg)"},
        {"choice": "the pinch movement lasts 150 ms (the paper's source, Cole & Abbs, reports about 90 ms)",
         "key": "trajectory.move_end_s", "value": [p.value("trajectory.move_start_s"), p.value("trajectory.move_end_s")],
         "unit": "s", "alternative": "movement_90ms"},
        {"choice": f"the end posture of the pinch: the fingertip site drops {tip_drop:.0f} mm from the start posture "
                   "(the source's description says about 3 cm)",
         "key": "trajectory.end_deg", "value": dict(zip(("mp_flex", "mp_add", "pip", "dip"),
                                                        np.round(np.degrees(exp.trajectory.q[-1]), 2).tolist())),
         "unit": "deg", "alternative": None},
        {"choice": "the band stiffness K of eq. (14)", **val("model.K_N_per_m"), "alternative": "a sweep of K (docs/sensitivity.md)"},
        {"choice": "the reference posture of eps in eq. (13b)", **val("model.epsilon_reading"),
         "alternative": "eps_initial, eps_flipped, eps_band_es"},
        {"choice": "the pulp centre's palmar offset, where the load acts", **val("model.pad.palmar_offset_mm"),
         "alternative": "pad_palmar_2_5mm"},
        {"choice": "the PCSAs of the seven muscles (the paper takes them from Chao & An)", "key": "model.pcsa_m2",
         "value": {m: d.value(f"model.pcsa_m2.{m}") for m in ("FDS", "FDP", "EC", "EI", "RI", "UI", "LU")},
         "unit": d["model.pcsa_m2.FDP"].unit, "source": d["model.pcsa_m2.FDP"].source, "alternative": None},
        {"choice": "joint reactions computed along the MJCF tendon paths even under the analytic moment-arm source "
                   "(the paper's reactions need a path's direction, which its excursion model does not give)",
         "key": "model.moment_arm_source", "value": "analytic (moment arms) / MJCF routes (reaction directions)",
         "unit": "-", "alternative": None},
    ]


def _fingertip_drop_mm(exp) -> float:
    """How far the fingertip site falls [mm] (world z) from the pinch's first to its last frame."""
    f = Finger.load("mujoco", palm_elevation_deg=palm_elevation_from_horizontal(exp.params))
    z = []
    for q in (exp.trajectory.q[0], exp.trajectory.q[-1]):
        f.set_posture(q)
        z.append(float(f.data.site_xpos[f.model.site("fingertip").id][2]))
    return 1e3 * (z[0] - z[1])


def solver_gap(glob: dict, local: dict) -> dict:
    """The paper's local, sequential solve beside the global optimum, frame by frame: the
    relative cost gap (J_local - J_global) / J_global of eq. (17) per experiment (largest,
    median), and the alphas of each where the muscle carries force."""
    mech = ExtensorMechanism.from_params(load_defaults())
    out = {}
    for name in ("pinch", "disc"):
        g, lo = glob.get(name), local.get(name)
        if g is None or lo is None:
            out[name] = None
            continue
        Jg, Jl = (mech.muscle_cost(column_block(fr, "F")) for fr in (g, lo))
        gap = (Jl - Jg) / np.maximum(Jg, 1e-12)
        out[name] = {"frames": len(gap), "cost_gap_relative_max": float(np.max(gap)),
                     "cost_gap_relative_median": float(np.median(gap)),
                     "alphas_median_where_carried": {
                         a: {"global": _median_carried(g, a), "paper_solver": _median_carried(lo, a)}
                         for a in ("LU", "UI", "LE")}}
    return {"experiments": out, "note": "J of eq. (17) frame by frame: the local solve from the paper's initial alphas "
            "against the global optimum of the same problem (TrajectoryQP); a gap near 0 means the local solver found "
            "the global optimum, so it cannot be what keeps the paper's alphas at their initial values"}


def _median_carried(fr: dict, a: str) -> float | None:
    force = column_block(fr, "F")[:, [TENDONS.index(t) for t in ({"LE": ("EC", "EI")}.get(a, (a,)))]].sum(axis=1)
    keep = force > 0.05
    return float(np.median(fr[f"alpha_{a}"][keep])) if keep.any() else None
