"""The moment arms beside each other: Table 2 (analytic), the MJCF routes, published data.

    python -m mjfinger.study.moment_arms [--out docs/moment_arms.md]

For every tendon x joint: the moment arm over a single-joint flexion sweep (the other
joints at 0, MP ab/adduction swept from -20 to 20 deg) under eqs. (4a)-(4k) with Table 2
and under the MJCF routes (their own paths: LU without the eq. 4i minus-FDP term, and
with it); mean, range, RMS difference and sign; the published values of
mjfinger/data/moment_arms.toml beside them; and the flags: where a moment arm is
implausible, with the number that shows it. A figure, docs/moment_arms.png, plots the
curves. Generated; nothing typed in.
"""

from __future__ import annotations

import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from mjfinger import JOINTS, TENDON_INDEX, TENDONS
from mjfinger.core.params import load_defaults
from mjfinger.fitting.anatomy import anatomy_report, bone_demands_mm
from mjfinger.fitting.report import fit_report, verdict
from mjfinger.model import measured_arms, moment_arm_data
from mjfinger.model.excursion import ExcursionModel
from mjfinger.model.finger import Finger, load_model, spatial_key
from mjfinger.model.mjcf_builder import BONE_RADII
from mjfinger.model.readings import moment_arm_function
from mjfinger.model.routing import ROUTING_FILES, load_routing
from mjfinger.output.plots import _colour, finish_figure, pyplot
from mjfinger.study import docgen

T = TENDON_INDEX
SWEEP_DEG = {"mp_flex": (0.0, 90.0), "mp_add": (-20.0, 20.0), "pip": (0.0, 100.0), "dip": (0.0, 80.0)}
STEPS = 46


def published() -> dict:
    """mjfinger/data/moment_arms.toml, parsed: per source its moment arms [mm] and what was read (source, text, uncertainty)."""
    return tomllib.loads(resources.files("mjfinger.data").joinpath("moment_arms.toml").read_text())


def sweeps(lu_origin: str = "fdp", data: str = "table2") -> dict[str, dict[str, np.ndarray]]:
    """{joint: {"angle_deg": (S,), "analytic": (S, 11), "mujoco": (S, 11)}} moment arms [mm]
    under model.moment_arm_data = data (the MJCF routes fitted to it)."""
    p = load_defaults().with_overrides({"model.lu_origin": lu_origin, "model.moment_arm_source": "analytic",
                                        "model.moment_arm_data": data})
    an = moment_arm_function(moment_arm_data.apply(p))
    finger = Finger.load(spatial_key(data))
    out = {}
    for k, j in enumerate(JOINTS):
        ang = np.linspace(*SWEEP_DEG[j], STEPS)
        q = np.zeros((STEPS, 4))
        q[:, k] = np.radians(ang)
        _, Wa = an(q)
        _, Wm = finger.excursions_and_moment_arms(q, lu_origin=lu_origin)
        out[j] = {"angle_deg": ang, "analytic": Wa[:, :, k] * 1e3, "mujoco": Wm[:, :, k] * 1e3}
    return out


def _flags(sw: dict, sw_fixed: dict, pub: dict) -> list[str]:
    """The implausible moment arms, each with its number."""
    flags = []
    mp = sw["mp_flex"]
    ui0, fdp0 = mp["analytic"][0, T["UI"]], mp["analytic"][0, T["FDP"]]
    ui90 = mp["analytic"][-1, T["UI"]]
    flags.append(f"**UI at the MP** (Table 2 b = 18.76, h = -8.16): {ui0:.1f} mm of flexion arm at 0 deg, "
                 f"{ui0 / fdp0:.1f}x FDP's {fdp0:.1f} mm, changing sign and reaching {ui90:.1f} mm at 90 deg; a tendon "
                 "line 18.8 mm from the MP axis lies outside a finger 20-24 mm thick (models/README.md)")

    def span(d, j):
        w = d[j]["analytic"][:, T["LU"]]
        return f"{w.min():+.1f}..{w.max():+.1f}"

    flags.append("**LU under eq. (4i)** (the minus-FDP term, `model.lu_origin = fdp`; + = flexion): MP "
                 f"{span(sw, 'mp_flex')}, PIP {span(sw, 'pip')}, DIP {span(sw, 'dip')} mm over the sweeps; its own "
                 f"path (`lu_origin = fixed`): MP {span(sw_fixed, 'mp_flex')}, PIP {span(sw_fixed, 'pip')}, DIP "
                 f"{span(sw_fixed, 'dip')} mm. The minus-FDP term moves LU toward extension at every joint; the reading "
                 "is physical only while F_FDP >= F_LU (`model.lu_fdp_tension = true` imposes it; off by default, the "
                 "paper's problem)")
    for t in ("FDP", "EC"):
        means = {j: float(np.mean(np.abs(sw[j]["analytic"][:, T[t]]))) for j in ("mp_flex", "pip", "dip")}
        order_ok = means["mp_flex"] > means["pip"] > means["dip"]
        flags.append(f"**{t} across its joints** (cadaver: largest at the MCP, smallest at the DIP): Table 2 mean "
                     f"|arm| MCP {means['mp_flex']:.1f}, PIP {means['pip']:.1f}, DIP {means['dip']:.1f} mm - "
                     + ("the same order" if order_ok else "**not** that order"))
    k = pub["ketchum1978"]
    for t, joints in (("FDP", k["FDP"]), ("FDS", k["FDS"])):
        parts = []
        for j, v in joints.items():
            a = float(np.mean(sw[j]["analytic"][:, T[t]]))
            m = float(np.mean(sw[j]["mujoco"][:, T[t]]))
            parts.append(f"{j.replace('_flex', '')} {a:.1f} / {m:.1f} vs {v:.1f} mm ({100 * (a / v - 1):+.0f}%)")
        flags.append(f"**{t} against Ketchum et al. 1978** (Table 2 / MJCF vs published): " + "; ".join(parts))
    myo = pub.get("myohand")
    if myo:
        ui_m, lu_m, fdp_m = myo["mp_flex"]["UI"][0], myo["mp_flex"]["LU"][0], myo["mp_flex"]["FDP"][0]
        flags.append(f"**Against MyoHand** (a published MuJoCo hand; a model): its UI MP arm is {ui_m:.1f} mm at 0 deg "
                     f"(Table 2 {ui0:.1f}), its LU MP arm {lu_m:.1f} mm (Table 2's own path "
                     f"{sw_fixed['mp_flex']['analytic'][0, T['LU']]:.1f}), its FDP MP arm {fdp_m:.1f} mm (Table 2 "
                     f"{fdp0:.1f})")
        for t, j, r in _trends(sw, myo):
            if r < -0.5:
                flags.append(f"**{t} at the {j.replace('_flex', '')}**: Table 2's arm trends the opposite way to "
                             f"MyoHand's over flexion (correlation {r:+.2f})")
    for t in ("FDP", "FDS"):
        for j in ("mp_flex", "pip"):
            w = sw[j]["analytic"][:, T[t]]
            if np.ptp(w) > 0.3 * np.mean(np.abs(w)):
                flags.append(f"**{t} at the {j.replace('_flex', '')}** varies by {np.ptp(w):.1f} mm over the sweep "
                             f"({100 * np.ptp(w) / np.mean(np.abs(w)):.0f}% of its mean), where the cadaver study finds "
                             "the flexors' arms 'relatively constant'")
    return flags


def _trends(sw: dict, myo: dict) -> list[tuple[str, str, float]]:
    """(tendon, joint, correlation over flexion of Table 2's arm with MyoHand's) where both
    vary (standard deviation above 0.1 mm)."""
    out = []
    for j in ("mp_flex", "pip", "dip"):
        ang = np.array(myo[j]["angle_deg"], dtype=float)
        for t in ("FDS", "FDP", "EC", "EI", "RI", "UI", "LU"):
            a = np.interp(ang, sw[j]["angle_deg"], sw[j]["analytic"][:, T[t]])
            m = np.array(myo[j][t], dtype=float)
            if np.std(a) > 0.1 and np.std(m) > 0.1:
                out.append((t, j, float(np.corrcoef(a, m)[0, 1])))
    return out


def _myo_mean(myo: dict | None, t: str, j: str) -> str:
    if not myo or j not in myo or t not in myo[j]:
        return "-"
    v = np.array(myo[j][t], dtype=float)
    return "-" if np.all(np.abs(v) < 1e-6) else f"{v.mean():.2f} ({v.min():.2f}..{v.max():.2f})"


def _measured_option_section() -> list[str]:
    """`model.moment_arm_data = measured` (mjfinger.model.measured_arms): the d it sets and the
    mean arm over range_deg that results, measured on the excursion model itself."""
    base = load_defaults().with_overrides({"model.moment_arm_source": "analytic"}, origin="moment_arms")
    meas = measured_arms.apply(base.with_overrides({"model.moment_arm_data": "measured"}, origin="moment_arms"))
    L = ["", "## The `measured` option", "",
         "`--set model.moment_arm_data=measured` (mjfinger/model/measured_arms.py) "
         "replaces Table 2's Landsmeer III d wherever a measurement exists (the flexors, Ketchum et al. 1978), keeping "
         "its y (the shape), so that the mean arm over the joint's range of motion (range_deg: MP -10..90, PIP 0..100, "
         "DIP 0..90 deg) is the measured one. Every other tendon and joint keeps Table 2: no reachable measurement "
         "covers the intrinsics or the extensors, so UI's 18.8 mm MP arm stays (MyoHand, a model, is not used as "
         "data). Under the MJCF source a run uses the routes refitted to these targets (models/index_finger_measured.xml, "
         "`mjfinger fit-tendons --moment-arm-data measured`, the five crossings refitted, every pair within tolerance); "
         "the fixed source has no measured variant. Means below from the excursion model itself, "
         "(E(hi) - E(lo)) / (hi - lo):", "",
         "| tendon | joint | Table 2 d | measured d | mean arm, Table 2 | mean arm, measured | Ketchum 1978 |",
         "|---|---|---|---|---|---|---|"]
    for (t, j), (W, _) in sorted(measured_arms.measured_values().items()):
        key = f"excursion.{t}.{measured_arms.JOINT_PREFIX[j]}_d"
        lo, hi = base.si(f"range_deg.{j}")
        k = JOINTS.index(j)
        means = []
        for params in (base, meas):
            q = np.zeros((2, 4))
            q[:, k] = (lo, hi)
            E, _ = ExcursionModel.from_params(params).evaluate(q)
            means.append((E[1, T[t]] - E[0, T[t]]) / (hi - lo) * 1e3)
        L.append(f"| {t} | {j} | {base.value(key):.2f} | {meas.value(key):.2f} | {means[0]:.2f} | {means[1]:.2f} | "
                 f"{W * 1e3:.1f} |")
    return L


def _source_fit(t: str, j: str, status: str, ev_sweep: np.ndarray, em_own: ExcursionModel, pub: dict) -> str:
    """The evidence arm against its source's own values: the measured mean, or the RMS
    difference from MyoHand's table at MyoHand's angles (the fit residual of Table 2's form;
    em_own: the evidence model with LU on its own path, as MyoHand's)."""
    if status == "derived":
        return f"mean {ev_sweep.mean():.2f} over the sweep; Ketchum 1978 {pub['ketchum1978'][t][j]:.1f} (mean over range_deg)"
    if status == "model":
        myo = pub["myohand"][j]
        ang = np.radians(np.asarray(myo["angle_deg"], dtype=float))
        k = JOINTS.index(j)
        q = np.zeros((len(ang), 4))
        q[:, k] = ang
        W = em_own.moment_arms(q)[:, T[t], k] * 1e3
        ref = np.asarray(myo[t], dtype=float)
        keep = ang >= np.radians(moment_arm_data.RI_FLEXION_FROM_DEG) if (t, j) == ("RI", "mp_flex") else np.ones(len(ang), bool)
        return (f"MyoHand {ref[keep].mean():.2f} ({ref[keep].min():.2f}..{ref[keep].max():.2f}); RMS residual "
                f"{np.sqrt(np.mean((W[keep] - ref[keep]) ** 2)):.2f}, largest {np.max(np.abs(W[keep] - ref[keep])):.2f}")
    return "-"


def _evidence_section(sw: dict, sw_fixed: dict, pub: dict) -> list[str]:
    """`model.moment_arm_data = evidence` (mjfinger.model.moment_arm_data): per pair its source,
    the arm beside Table 2's, its residual against the source; what the held ab/adduction arms
    leave out; the MJCF routes fitted to it."""
    ev = sweeps("fdp", "evidence")
    ev_own = sweeps("fixed", "evidence")  # LU on its own path, as MyoHand's LU (origin on the metacarpal)
    params = moment_arm_data.apply(load_defaults().with_overrides({"model.moment_arm_data": "evidence"}))
    em_own = ExcursionModel.from_params(params.with_overrides({"model.lu_origin": "fixed"}, origin="moment_arms"))
    L = ["", "## The `evidence` model", "",
         "`--set model.moment_arm_data=evidence` (mjfinger/model/moment_arm_data.py) takes every tendon x joint pair from "
         "the best reachable source, in this order: a measurement (Ketchum et al. 1978: the flexors, as `measured`); "
         "then a published model computed by this project (MyoHand, status `model`: `python models/myohand_arms.py` "
         "recomputes mjfinger/data/moment_arms.toml's tables from MyoHand's own files), each fitted with Table 2's own form for "
         "that crossing; then Table 2 (TE, ES and the bands: MyoHand's EDC2 is one path, with no slip or bands). "
         "Means over the single-joint sweeps above; LU on its own path (no eq. 4i term) where it is set beside MyoHand.", "",
         "| pair | source (status) | Table 2 mean | evidence mean (analytic) | evidence against its source [mm] | "
         "evidence MJCF vs analytic, RMS [mm] |", "|---|---|---|---|---|---|"]
    flipped = []
    for pair, src in moment_arm_data.pair_sources(params).items():
        t, j = pair.split(".")
        table = (sw_fixed if t == "LU" else sw)[j]["analytic"][:, T[t]]
        a = (ev_own if t == "LU" else ev)[j]
        if table.mean() * a["analytic"][:, T[t]].mean() < 0:
            flipped.append(f"{pair} {table.mean():+.2f} -> {a['analytic'][:, T[t]].mean():+.2f} mm")
        kind = {"derived": "Ketchum 1978, a measurement", "model": "MyoHand, a model", "paper": "Table 2"}[src["status"]]
        L.append(f"| {pair} | {kind} ({src['status']}) | {table.mean():.2f} | {a['analytic'][:, T[t]].mean():.2f} | "
                 f"{_source_fit(t, j, src['status'], a['analytic'][:, T[t]], em_own, pub)} | "
                 f"{np.sqrt(np.mean((a['mujoco'][:, T[t]] - a['analytic'][:, T[t]]) ** 2)):.2f} |")
    lu, fdp = T["LU"], T["FDP"]
    own_t2, own_ev = sw_fixed["mp_flex"]["analytic"][:, lu].mean(), ev_own["mp_flex"]["analytic"][:, lu].mean()
    fdp_t2, fdp_ev = sw["mp_flex"]["analytic"][:, fdp].mean(), ev["mp_flex"]["analytic"][:, fdp].mean()
    L += ["", f"**LU under eq. (4i) as printed** (`model.lu_origin = fdp`, the default): LU's MP flexion arm is its own "
          f"less FDP's, mean over the sweep {own_ev:.2f} - {fdp_ev:.2f} = {own_ev - fdp_ev:.2f} mm under the evidence "
          f"model ({own_t2:.2f} - {fdp_t2:.2f} = {own_t2 - fdp_t2:.2f} mm under Table 2): with MyoHand's short own arm the "
          "lumbrical's net MP arm is an extensor's, and a longer one. MyoHand's lumbrical starts on the metacarpal; `--set model.lu_origin=fixed` "
          "(reading `lu_fixed`) keeps its own arm."]
    if flipped:
        L += ["", "**Sign changes against Table 2** (mean arm over the sweep, Table 2 -> evidence): " + "; ".join(flipped)
              + ". The paper states that EC is not an adductor, and the study scores it (reading `evidence_mujoco`, "
              "docs/reproduction.md)."]
    finger = Finger(load_model("mujoco_evidence"))  # its MJCF routes, for both parts below
    L += _over_flexion(pub["myohand"], finger)
    return L + _evidence_routes(params, ev_own, pub, finger)


def _adduction_arms(finger: Finger, flex: np.ndarray, add: np.ndarray) -> np.ndarray:
    """The MP ab/adduction arms -dL/d(mp_add) [mm] (N, 11) of a model's MJCF paths at MP
    flexion flex and adduction add [rad] (N,), the other joints straight: central
    differences of 1e-6 rad of its tendon lengths (LU on its own path, as MyoHand's)."""
    h = 1e-6
    return np.array([-(finger.tendon_lengths(np.array([f, a + h, 0, 0])) - finger.tendon_lengths(np.array([f, a - h, 0, 0])))
                     / (2 * h) * 1e3 for f, a in zip(flex, add)])


def _over_flexion(myo: dict, finger: Finger) -> list[str]:
    """The evidence model's MP ab/adduction arms as the MP flexes, against MyoHand's about
    the axis the model turns about (its own, flexion first) and about one held in the
    metacarpal (the Table 2 models' order); finger: the evidence MJCF, whose arms are
    differenced from its lengths."""
    own, held = myo["mp_add_over_flexion"], myo["mp_add_flexed"]
    flex = np.radians(np.asarray(own["mp_flex_deg"], dtype=float))
    W = _adduction_arms(finger, flex, np.zeros(len(flex)))
    L = ["", "**The ab/adduction arms over MP flexion.** The evidence model nests its MP hinges in MyoHand's order, "
         "flexion first (`mp_hinge_order = flexion_first`, docs/model.md): its ab/adduction axis turns with the "
         "proximal phalanx, as MyoHand's does, and its ab/adduction arms, MyoHand's at the straight finger, are held "
         "about that axis over flexion as Table 2 holds its own. MyoHand's arms at adduction 0 as the MP flexes "
         "(0-90 deg), about its own axis (moment_arms.toml `mp_add_over_flexion`) and about an axis held in the "
         "metacarpal, as the Table 2 models' (`mp_add_flexed`); the evidence MJCF's arm (central differences of "
         "its lengths; LU on its own path, as MyoHand's, without eq. 4i's -E_FDP) against the first:", "",
         "| tendon | MyoHand, own axis: 0 -> 90 deg (largest change) | MyoHand, metacarpal-held axis: 0 -> 90 deg "
         "(largest change) | evidence MJCF, largest difference from MyoHand's own-axis arm |", "|---|---|---|---|"]
    for t in moment_arm_data.ADDUCTION_SIGN:
        a, b = np.asarray(own[t], dtype=float), np.asarray(held[t], dtype=float)
        L.append(f"| {t} | {a[0]:.2f} -> {a[-1]:.2f} ({np.max(np.abs(a - a[0])):.2f}) | {b[0]:.2f} -> {b[-1]:.2f} "
                 f"({np.max(np.abs(b - b[0])):.2f}) | {np.max(np.abs(W[:, T[t]] - a)):.2f} |")
    largest = lambda v: float(np.max(np.abs(np.asarray(v, dtype=float) - v[0])))  # the table's "largest change"
    change = {t: (largest(own[t]), largest(held[t])) for t in moment_arm_data.ADDUCTION_SIGN}
    less = [t for t, (o, m) in change.items() if o < m]
    more = [f"{t} ({o:.2f} against {m:.2f} mm)" for t, (o, m) in change.items() if o >= m]
    off = [f"{t} {np.max(np.abs(W[:, T[t]] - np.asarray(own[t]))):.2f} mm" for t in moment_arm_data.ADDUCTION_SIGN
           if np.max(np.abs(W[:, T[t]] - np.asarray(own[t]))) > 1.0]
    L += ["", f"About the axis that turns with the phalanx MyoHand's arms change less over MP flexion than about a "
          f"metacarpal-held one for {', '.join(less)}, more for {', '.join(more)}. Held over flexion (Table 2's form: the "
          "paper assumes the coupling of the ab/adduction and flexion excursions \"negligible\"; and each route "
          "crosses one hinge), the evidence arms follow MyoHand's own-axis arms within 1 mm except " + ", ".join(off)
          + f": RI's arm about its own axis falls from {own['RI'][0]:.2f} to {own['RI'][-1]:.2f} mm as the MP flexes."]
    return L


def _evidence_routes(params, ev_own: dict, pub: dict, finger: Finger) -> list[str]:
    """The MJCF routes fitted to the evidence arms (`fit-tendons --check --moment-arm-data
    evidence`): the fit per pair, the anatomy with no demand and no exemption, and why a
    target is missed, from the numbers of the arms and the bones. ev_own: the evidence
    sweeps with LU on its own path (sweeps("fixed", "evidence")); pub: moment_arms.toml;
    finger: the evidence MJCF."""
    rep = fit_report(params, source="mujoco_evidence")
    failing = verdict(rep)["failing"]
    an = anatomy_report(finger.model, params, demands=False)
    w, tg = an["worst"], an["targets"]
    L = ["", "### Its MJCF routes", "",
         "models/index_finger_evidence.xml: the Table 2 routes with every crossing whose target the evidence arms change "
         "refitted with the anatomy and without any exemption or bone demand (`mjfinger fit-tendons --moment-arm-data "
         f"evidence`). `mjfinger fit-tendons --check --moment-arm-data evidence`: {len(rep['pairs']) - len(failing)} of "
         f"{len(rep['pairs'])} tendon x joint pairs within the fit tolerance (W rms <= {rep['tolerance']['W_rms_mm']}, "
         f"max <= {rep['tolerance']['W_max_mm']}, E rms <= {rep['tolerance']['E_rms_mm']} mm)"
         + ("; outside it: " + ", ".join(f"{k} (W max {rep['pairs'][k]['W_max_mm']:.2f} mm)" for k in failing) if failing else "")
         + ". Anatomy over the 625-posture grid, every path point against the plain target: "
         f"{w['beyond_table2_demand_mm'][0]:.2f} mm outside the soft-tissue envelope ({w['beyond_table2_demand_mm'][1]}), "
         f"{w['inside_bone_beyond_table2_demand_mm'][0]:.2f} mm inside a bone ({w['inside_bone_beyond_table2_demand_mm'][1]}), "
         f"{w['backtrack_mm'][0]:.2f} mm back toward the wrist ({w['backtrack_mm'][1]}); target {tg['inside_bone_beyond_table2_demand_mm']} "
         f"mm each: {'met' if tg['pass'] else 'missed'}. The join of each tendon's two MP crossings, in the MP link, is "
         "left free as in the Table 2 routes (models/README.md): the flexion crossing ends distal of the joint (EC's and "
         f"EI's Landsmeer I trochleae need their sites outside cylinders of {1e3 * params.si('excursion.EC.mp_r'):.1f} and "
         f"{1e3 * params.si('excursion.EI.mp_r'):.1f} mm) and a nearly constant ab/adduction "
         "arm starts its crossing near the axis, so the path steps back there by up to "
         f"{w['backtrack_mp_join_mm'][0]:.1f} mm ({w['backtrack_mp_join_mm'][1]}).", "",
         "| tendon | inside a bone [mm] (posture, deg) | of it, at "
         "a Landsmeer I crossing [mm] | outside the envelope [mm] |", "|---|---|---|---|"]
    for t, v in an["per_tendon"].items():
        where = v["inside_bone_beyond_table2_demand_mm_posture_deg"]
        L.append(f"| {t} | {v['inside_bone_beyond_table2_demand_mm']:.2f} ({'-' if where is None else where}) | "
                 f"{v['inside_bone_landsmeer1_mm']:.2f} | {v['beyond_table2_demand_mm']:.2f} |")
    r = {c: params.si(k) * 1e3 for c, k in (("ES at the PIP", "excursion.ES.pip_r"), ("TE at the DIP", "excursion.TE.dip_r"))}
    r["RB/UB at the DIP"] = params.si("model.beta_RB") * r["TE at the DIP"]
    L += ["", "Why: the trochleae of the hood's elements, Table 2's in the evidence model too (no reachable source "
          "separates them), have radii " + ", ".join(f"{k} {v:.2f} mm" for k, v in r.items()) + ", under the model's round "
          "bone radii (" + ", ".join(f"{s} {1e3 * v:.1f} mm" for s, v in BONE_RADII.items()) + ", estimates): a tendon "
          "that wraps a trochlea of radius r on the joint axis from the straight finger on runs r from the axis beside "
          "the joint, inside a round bone of larger radius. The hood's fitted crossings (EC and EI beyond the MP), "
          "whose targets the evidence arms do not change, keep the Table 2 routes, fitted with the depth Table 2's "
          "arms demand (" + ", ".join(f"{c} {v:.2f} mm" for c, v in bone_demands_mm(load_defaults()).items()
                                      if c.startswith("hood.")) + "): the EC and EI depths above are theirs."]
    if "LU.mp_add" in failing:
        own = ev_own["mp_add"]
        rms = np.sqrt(np.mean((own["mujoco"][:, T["LU"]] - own["analytic"][:, T["LU"]]) ** 2))
        L.append(f"- LU.mp_add: FDP's miss, carried by eq. (4i)'s -E_FDP term (LU's own crossing: W rms "
                 f"{rms:.2f} mm against its own target).")
    routing = load_routing(ROUTING_FILES["evidence"])
    th = 0.1  # rad: the arms at adduction -th and +th (their slope) and at MyoHand's +15 deg
    W = _adduction_arms(finger, np.zeros(3), np.array([-th, th, np.radians(15.0)]))
    for t in ("FDS", "FDP"):
        key = f"{t}.mp_add"
        if key in failing:
            c = routing[key]
            u_p, u_d = 1e3 * c.P[0], 1e3 * c.D[0]
            slope = (W[1][T[t]] - W[0][T[t]]) / (2 * th)
            L.append(f"- {key}: MyoHand's arm changes with adduction at 2 h_a = "
                     f"{2 * params.si(f'excursion.{t}.mp_ha') * 1e3:.1f} mm/rad (Table 2: "
                     f"{2 * load_defaults().si(f'excursion.{t}.mp_ha') * 1e3:.1f}). The ab/adduction crossing runs from a "
                     "site in the MP link, which turns with flexion, to one in the proximal phalanx; a straight segment "
                     "whose ends lie u_P and u_D along the bone from the ab/adduction axis changes its arm at about "
                     "-u_P u_D / (u_D - u_P) per radian, so a slope of MyoHand's sign needs u_P < 0, a link site "
                     "behind the axis. A palmar link site u mm along the bone and z mm palmar of it turns at MP 90 deg "
                     "to |z| mm behind the joint and u mm palmar of the metacarpal's axis: inside the metacarpal "
                     f"({1e3 * BONE_RADII['metacarpal']:.1f} mm radius) unless u clears it. The fit's link site is at "
                     f"u_P = {u_p:.1f} mm, its phalanx site at u_D = {u_d:.1f} mm"
                     + (f" (a straight segment: -u_P u_D / (u_D - u_P) = {-u_p * u_d / (u_d - u_p):.1f} mm/rad)"
                        if c.wrap is None else " (with a wrap)")
                     + f"; its arm's slope, differenced at +-{np.degrees(th):.1f} deg, is {slope:.1f} mm/rad, and it "
                     f"misses the arm by up to {rep['pairs'][key]['W_max_mm']:.2f} mm. At 15 deg of adduction its arm "
                     f"is {W[2][T[t]]:+.2f} mm against MyoHand's {pub['myohand']['mp_add'][t][-1]:+.2f} (+ adducts).")
    if "FDS.mp_add" in failing:
        L.append(_myohand_slope(pub["myohand"], params))
    return L


def _myohand_slope(myo: dict, params) -> str:
    """How MyoHand's own FDS carries its ab/adduction slope, from its sites (moment_arms.toml
    `mp_add_segment`), and why the evidence model's crossings cannot."""
    u_p, u_d, slope = myo["mp_add_segment"]["FDS"]
    theta = np.radians(np.asarray(myo["mp_add"]["angle_deg"], dtype=float))
    fitted = {t: np.polyfit(theta, np.asarray(myo["mp_add"][t], dtype=float), 1)[0]
              for t in myo["mp_add_segment"] if t != "quantity"}
    others = max(abs(v[2] - fitted[t]) for t, v in myo["mp_add_segment"].items() if t not in ("quantity", "FDS"))
    envelope = 1e3 * params.si("anatomy.envelope_radius_mm.metacarpal")
    return (f"- How MyoHand carries its slope: its FDS2 crosses both MP hinges with one straight segment, from a site "
            f"in the metacarpal at u_P = {u_p:.1f} mm to the proximal phalanx at u_D = {u_d:+.1f} mm "
            f"(moment_arms.toml `mp_add_segment`, `python models/myohand_arms.py`): the same formula gives "
            f"{slope:+.1f} mm/rad, its own arms {fitted['FDS']:+.1f} (least squares over +-15 deg; the other tendons "
            f"with such a segment agree within {others:.1f} mm/rad). FDP2 leaves the metacarpal from a wrap there. "
            "The end that carries the slope is fixed in the metacarpal and the segment spans the flexion hinge too. "
            "Eqs. (4a)-(4k) add a flexion and an ab/adduction excursion, so each crossing here spans one hinge, and "
            "under MP flexion first the ab/adduction crossing starts in the link, which turns with flexion: a link site "
            f"{abs(u_p):.1f} mm behind the axis turns at MP 90 deg to {abs(u_p):.1f} mm dorsal of the joint centre, "
            f"beyond the metacarpal's {envelope:.1f} mm envelope, on the back of the hand. Carrying MyoHand's slope "
            "needs a crossing over both hinges, whose excursion is not the sum eqs. (4a)-(4k) assume.")


def build(*, figure: Path | None = None) -> str:
    """docs/moment_arms.md's markdown: the flags and the moment arms [mm] of Table 2, the MJCF routes and the published data
    per tendon and joint; with `figure`, moment_arms.png drawn there."""
    sw, sw_fixed, pub = sweeps("fdp"), sweeps("fixed"), published()
    L = ["# Moment arms: Table 2, the MJCF routes and published data", "",
         "Generated by `python -m mjfinger.study.moment_arms --write`; do not edit by hand.", "",
         "Moment arms in mm (+ = flexion / adduction) over single-joint sweeps (the other joints at 0): MP flexion "
         "0-90, MP ab/adduction -20..20, PIP 0-100, DIP 0-80 deg. `analytic` = eqs. (4a)-(4k) with Table 2 (the "
         "paper), `mujoco` = the MJCF routes (models/index_finger.xml), both with eq. (4i)'s LU reading "
         "(`lu_origin = fdp`). Published values: mjfinger/data/moment_arms.toml, each with its source and what was "
         "read. An et al. 1983, behind Table 2, could not be read.", "",
         "## Implausible moment arms", ""]
    L += [f"- {f}" for f in _flags(sw, sw_fixed, pub)]
    L += ["", "## Per tendon and joint", "",
          "| tendon | joint | analytic mean (min..max) | MJCF mean (min..max) | RMS difference | sign (analytic / MJCF) | published | MyoHand mean (min..max) |",
          "|---|---|---|---|---|---|---|---|"]
    k = pub["ketchum1978"]
    for t in TENDONS:
        for j in JOINTS:
            a, m = sw[j]["analytic"][:, T[t]], sw[j]["mujoco"][:, T[t]]
            if np.all(np.abs(a) < 1e-9) and np.all(np.abs(m) < 1e-6):
                continue
            sign = lambda w: "+" if np.all(w > 1e-6) else "-" if np.all(w < -1e-6) else "+/-"
            pv = k.get(t, {}).get(j)
            L.append(f"| {t} | {j} | {a.mean():.2f} ({a.min():.2f}..{a.max():.2f}) | {m.mean():.2f} ({m.min():.2f}.."
                     f"{m.max():.2f}) | {np.sqrt(np.mean((a - m) ** 2)):.2f} | {sign(a)} / {sign(m)} | "
                     + (f"{pv:.1f} (Ketchum 1978)" if pv is not None else "-") + f" | {_myo_mean(pub.get('myohand'), t, j)} |")
    L += ["", "## Sources", ""]
    for e in pub.values():
        L.append(f"- {e['source']} - read: {e['text']}; {e['uncertainty']}.")
    L += _measured_option_section()
    L += _evidence_section(sw, sw_fixed, pub)
    trends = _trends(sw, pub["myohand"]) if "myohand" in pub else []
    if trends:
        L += ["", "## Trend over flexion, Table 2 against MyoHand", "",
              "Correlation of the two moment-arm curves over the joint's flexion (where both vary):", "",
              "| tendon | joint | correlation |", "|---|---|---|"]
        L += [f"| {t} | {j} | {r:+.2f} |" for t, j, r in trends]
        for s in e.get("statements", []):
            L.append(f"  - \"{s}\"")
    if figure is not None:
        _figure(sw, pub, figure)
        L += ["", "![moment arms](moment_arms.png)", "", "Figure: moment arm against angle per joint; solid Table 2, "
              "dashed the MJCF routes, dotted MyoHand, dots the published values (at mid-range)."]
    L += [""]
    return "\n".join(L)


def _figure(sw: dict, pub: dict, path: Path) -> None:
    plt = pyplot()


    k, myo_all = pub["ketchum1978"], pub.get("myohand", {})
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    for ax, j in zip(axes.flat, JOINTS):
        d = sw[j]
        for t in TENDONS:
            a, m = d["analytic"][:, T[t]], d["mujoco"][:, T[t]]
            if np.all(np.abs(a) < 1e-9) and np.all(np.abs(m) < 1e-6):
                continue
            ax.plot(d["angle_deg"], a, "-", color=_colour(t), label=t)
            ax.plot(d["angle_deg"], m, "--", color=_colour(t))
            if j in k.get(t, {}):
                ax.plot([np.mean(SWEEP_DEG[j])], [k[t][j]], "o", color=_colour(t), ms=6)
            myo = myo_all.get(j)
            if myo and t in myo and np.any(np.abs(myo[t]) > 1e-6):
                ax.plot(myo["angle_deg"], myo[t], ":", color=_colour(t), lw=1.5)
        ax.axhline(0, color="0.7", lw=0.8)
        ax.set_xlabel(f"{j} [deg]")
        ax.set_ylabel("moment arm [mm]")
        ax.set_title(j, fontsize=9)
    handles = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=11, fontsize=8)
    fig.suptitle("moment arms: Table 2 (solid), MJCF routes (dashed), MyoHand (dotted), Ketchum et al. 1978 (dots)",
                 fontsize=10)
    finish_figure(fig, Path(path), rect=(0, 0.04, 1, 1))


def main(argv=None) -> int:
    """`python -m mjfinger.study.moment_arms [--write] [--out FILE.md]`: docs/moment_arms.md (mjfinger.study.docgen)."""
    ap = docgen.parser("python -m mjfinger.study.moment_arms", __doc__.splitlines()[0])
    return docgen.run(argv, ap, "docs/moment_arms.md", "python -m mjfinger.study.moment_arms --write",
                      lambda args, figure_dir: build(figure=None if figure_dir is None else figure_dir / "moment_arms.png"))


if __name__ == "__main__":
    sys.exit(main())
