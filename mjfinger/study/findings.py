"""The paper's findings, each a quotation from its Results and Discussion turned into
a measurable check on a run.

A finding's check is a function of the frames of a run (the columns that
mjfinger.io.frames.read_frames gives, or `study_columns(RunResult)`) returning a Verdict:
the value the model gives, one or more Conditions (value, comparison, threshold) and
so a signed margin to the threshold - how close the verdict was, not only which way
it went. `paper` is the paper's sentence verbatim; `criterion` and `reason` say how
its words became numbers; `mechanism` explains, with numbers, why it fails where it
does. Printed in docs/reproduction.md by mjfinger.study.scorecard.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from mjfinger import JOINTS, TENDON_INDEX, TENDONS
from mjfinger.core.params import load_defaults
from mjfinger.io.frames import frames_of as columns
from mjfinger.model.excursion import ExcursionModel
from mjfinger.model.finger import Finger
from mjfinger.study import stated_causes as causes
from mjfinger.study.phases import ACTIVE_N, SILENT_N, phase_masks
from mjfinger.study.phases import force as _f
from mjfinger.study.phases import mean_over as _mean
from mjfinger.study.verdicts import Finding, Verdict, _cond


def study_columns(res) -> dict[str, np.ndarray]:
    """The frames.csv columns of a RunResult, in memory (mjfinger.io.frames), plus what
    some findings need of the run's parameters: K [N/m] and alpha_LE's bounds, and its
    moment arms W_m [m] (frames, tendons, joints) and the long extensors' PCSAs [m^2]."""
    fr = columns(res)
    fr["W_m"] = res.W
    fr["pcsa_m2"] = {m: float(res.experiment.params.si(f"model.pcsa_m2.{m}")) for m in ("EC", "EI")}
    fr["K_N_per_m"] = float(res.experiment.params.si("model.K_N_per_m"))
    fr["alpha_bounds_LE"] = tuple(float(x) for x in res.experiment.params.si("model.alpha_bounds.LE"))
    return fr


# --- excursions ---------------------------------------------------------------
def _fdp_fds(fr):
    d = fr["E_FDP_mm"] - fr["E_FDS_mm"]
    rel = float(np.ptp(d) / max(np.ptp(fr["E_FDP_mm"]), 1e-12))
    return Verdict(f"range(E_FDP - E_FDS) = {np.ptp(d):.2f} mm, {100 * rel:.0f}% of FDP's travel ({np.ptp(fr['E_FDP_mm']):.2f} mm)",
                   (_cond("range(E_FDP - E_FDS) / range(E_FDP)", rel, "<=", 0.25),))


# --- long extensors -------------------------------------------------------------
def _ext(fr):
    return _f(fr, "EC") + _f(fr, "EI")


def _ext_rise(fr):
    m = phase_masks(fr)
    ext = _ext(fr)
    a = _mean(ext, m["onset"])
    b = float(np.max(ext[m["decel"]])) if m["decel"].any() else float("nan")
    ratio = b / a if a > 1e-9 else float("inf") if b > 0.05 else float("nan")
    return Verdict(f"EC+EI {a:.2f} N at movement onset, peak {b:.2f} N while decelerating ({ratio:.2f}x)",
                   (_cond("peak decelerating / onset", ratio, ">=", 1.5),))


def _ext_rise_mechanism(fr):
    m = phase_masks(fr)
    t = fr["t_s"][m["free"]]
    return (f"the free flexion lasts {1e3 * (t[-1] - t[0]):.0f} ms: the slower the movement, the smaller the "
            f"deceleration the extensors brake (movement time is the reading 'movement_90ms')")


def _ext_fall(fr):
    m = phase_masks(fr)
    ext = _ext(fr)
    peak = float(np.max(ext[m["free"]])) if m["free"].any() else float("nan")
    st = _mean(ext, m["static"])
    return Verdict(f"EC+EI peak {peak:.2f} N in free motion, {st:.2f} N under static load",
                   (_cond("static / free peak", st / peak if peak > 0 else float("nan"), "<=", 0.7),))


# --- silent muscles ---------------------------------------------------------------
def _silent(tendons, phase="all"):
    def check(fr):
        m = phase_masks(fr)[phase]
        peaks = {t: float(np.max(_f(fr, t)[m])) if m.any() else float("nan") for t in tendons}
        return Verdict(", ".join(f"{t} max {v:.2f} N" for t, v in peaks.items()),
                       tuple(_cond(f"{t} max", v, "<=", SILENT_N, "N") for t, v in peaks.items()))
    return check


def _flexor_arm_ratios(q_deg: np.ndarray) -> dict[str, float]:
    """MP/PIP moment-arm ratio of FDP and FDS at a posture [deg] (4,), eqs. (4a)-(4b)."""
    _, W = ExcursionModel.from_params(load_defaults()).evaluate(np.radians(q_deg)[None])
    return {t: float(W[0, TENDON_INDEX[t], 0] / W[0, TENDON_INDEX[t], 2]) for t in ("FDP", "FDS")}


def _load_demand_mechanism(fr):
    """Why flexors other than FDP are recruited: the joint-moment ratio the load demands
    against the ratio FDP's moment arms supply."""
    m = phase_masks(fr)["static"]
    if not m.any():
        return "no static phase"
    tau = np.array([_mean(fr[f"tau_{j}_Nm"], m) for j in ("mp_flex", "pip", "dip")])
    q = np.array([_mean(fr[f"{j}_deg"], m) for j in JOINTS])
    arms = _flexor_arm_ratios(q)
    return (f"in the static pinch the vertical load demands MP:PIP:DIP = {1e3 * tau[0]:.0f}:{1e3 * tau[1]:.0f}:{1e3 * tau[2]:.0f} "
            f"N mm (MP/PIP {tau[0] / tau[1]:.2f}) while FDP's moment arms give MP/PIP {arms['FDP']:.2f} and FDS's "
            f"{arms['FDS']:.2f}: FDP alone cannot meet the MP demand, so the optimum adds the cheapest MP flexors (FDS, RI, UI). "
            "The load direction decides it (reading 'pad_normal': the force square to the pulp)")


# --- extensor mechanism ---------------------------------------------------------------
def _bands_follow(fr):
    m = phase_masks(fr)["free"]
    bands = _f(fr, "RB") + _f(fr, "UB")
    ext = _ext(fr)
    if m.sum() < 3 or np.ptp(bands[m]) < 1e-9 or np.ptp(ext[m]) < 1e-9:
        r = float("nan")
    else:
        r = float(np.corrcoef(bands[m], ext[m])[0, 1])
    return Verdict(f"correlation of RB+UB with EC+EI in free motion r = {r:.2f}",
                   (_cond("r(RB+UB, EC+EI)", r, ">=", 0.7),))


def _es_peak(fr):
    k = int(np.argmax(_f(fr, "ES")))
    return k, float(_f(fr, "ES")[k])


def _es_elastic(fr):
    k, es = _es_peak(fr)
    elastic = fr["K_N_per_m"] * (fr["eps_RB_mm"][k] + fr["eps_UB_mm"][k]) * 1e-3
    share = elastic / es if es > 0 else float("nan")
    return Verdict(f"ES peak {es:.2f} N, of which K(eps_RB + eps_UB) = {elastic:.2f} N ({100 * share:.0f}%)",
                   (_cond("elastic share of peak ES", share, ">=", 0.5),))


def _es_elastic_mechanism(fr):
    k, _ = _es_peak(fr)
    return (f"eps_RB + eps_UB = {fr['eps_RB_mm'][k] + fr['eps_UB_mm'][k]:.2f} mm at the ES peak: with eq. (13b) as printed "
            "and measured from the straight finger, eps is negative in flexion, so K tensions the bands and subtracts "
            "from ES (eq. 14d); the reference of eps decides it (readings 'eps_initial', 'eps_flipped')")


def _bands_mechanism(fr):
    m = phase_masks(fr)["free"]
    a, n, _ = _alpha_over(fr, "alpha_LE", _ext(fr), m)
    elastic = -fr["K_N_per_m"] * (fr["eps_RB_mm"] + fr["eps_UB_mm"])[m] * 1e-3
    return (f"in free motion alpha_LE is {float(np.mean(a)) if n else float('nan'):.3f} at the optimum, so the long extensor passes "
            f"nothing to the bands (eqs. 14b-c); RB+UB carry the elastic term -K(eps_RB + eps_UB) "
            f"({float(np.min(elastic)):.2f}-{float(np.max(elastic)):.2f} N), which follows the posture, not the braking")


def _es_8n_mechanism(fr):
    k, es = _es_peak(fr)
    F = lambda t: float(_f(fr, t)[k])
    a_lu, a_ui, a_le = (float(fr[f"alpha_{x}"][k]) for x in ("LU", "UI", "LE"))
    parts = {"the long extensors (1 - 2 alpha_LE) F_LE": (1 - 2 * a_le) * float(_ext(fr)[k]),
             "the intrinsics (1 - alpha_LU) F_LU + (1 - alpha_UI) F_UI": (1 - a_lu) * F("LU") + (1 - a_ui) * F("UI"),
             "the band elasticity K (eps_RB + eps_UB)": fr["K_N_per_m"] * (fr["eps_RB_mm"][k] + fr["eps_UB_mm"][k]) * 1e-3}
    big = max(parts, key=lambda n: abs(parts[n]))
    return (f"eq. (14d) splits the ES peak ({es:.2f} N at t = {1e3 * fr['t_s'][k]:.0f} ms) into "
            + ", ".join(f"{n} {v:.2f} N" for n, v in parts.items()) + f"; the largest part is {big}")


def _es_8n(fr):
    _, es = _es_peak(fr)
    return Verdict(f"ES peak {es:.2f} N", (_cond("ES peak", es, ">=", 4.0, "N"), _cond("ES peak", es, "<=", 12.0, "N")))


def _te_active(fr):
    v = _mean(_f(fr, "TE"), phase_masks(fr)["all"])
    return Verdict(f"TE mean {v:.2f} N", (_cond("TE mean", v, ">=", ACTIVE_N, "N"),))


def _rb_ub(fr):
    d = float(np.max(np.abs(_f(fr, "RB") - _f(fr, "UB"))))
    ref = max(float(np.max(_f(fr, "RB"))), float(np.max(_f(fr, "UB"))), 1e-9)
    return Verdict(f"max |RB - UB| = {d:.3f} N ({100 * d / ref:.0f}% of the larger)",
                   (_cond("max |RB - UB| / larger", d / ref, "<=", 0.05),))


def _rb_ub_mechanism(fr):
    k = int(np.argmax(np.abs(_f(fr, "RB") - _f(fr, "UB"))))
    intr = float(fr["alpha_LU"][k] * _f(fr, "LU")[k] - fr["alpha_UI"][k] * _f(fr, "UI")[k])
    elastic = -fr["K_N_per_m"] * float(fr["eps_RB_mm"][k] - fr["eps_UB_mm"][k]) * 1e-3
    return (f"eqs. (14b-c) give RB - UB = (alpha_LU F_LU - alpha_UI F_UI) - K (eps_RB - eps_UB); at the largest "
            f"difference (t = {1e3 * fr['t_s'][k]:.0f} ms) the intrinsics' part is {intr:.2f} N and the elastic part "
            f"{elastic:.2f} N (Table 2 gives RB and UB different PIP coefficients): the bands are equal only when both vanish")


# --- alphas ---------------------------------------------------------------------------
CARRIES_N = 0.05  # a muscle 'carries force' above this: its alpha is defined by the optimum there
PINNED_SHARE = 0.5  # a value at a bound in more than half its frames is the bound's, not the model's


def _alpha_over(fr, alpha, force, m):
    """alpha in the frames of m where the muscle(s) carry force (elsewhere it is the prior, reported, not solved)."""
    keep = m & (force > CARRIES_N)
    return fr[alpha][keep], int(keep.sum()), int(m.sum())


def _alpha_lu(fr):
    a, n, tot = _alpha_over(fr, "alpha_LU", _f(fr, "LU"), phase_masks(fr)["all"])
    dev = float(np.max(np.abs(a - 0.67))) if n else float("nan")  # no frame with LU force: untestable
    return Verdict(f"alpha_LU within {dev:.3f} of 0.67 over the {n} of {tot} frames where LU carries force" if n else
                   f"not tested: LU carries no force in any of the {tot} frames (alpha_LU is reported at its prior)",
                   (_cond("max |alpha_LU - 0.67|", dev, "<=", 0.05),))


def _alpha_ui_free(fr):
    a, n, tot = _alpha_over(fr, "alpha_UI", _f(fr, "UI"), phase_masks(fr)["free"])
    dev = float(np.max(np.abs(a - 0.333))) if n else float("nan")  # no free frame with UI force: untestable
    return Verdict(f"alpha_UI within {dev:.3f} of 0.333 in free motion ({n} of {tot} frames with UI force)" if n else
                   f"not tested: UI carries no force in any of the {tot} free-motion frames",
                   (_cond("max |alpha_UI - 0.333| (free)", dev, "<=", 0.02),))


def _alpha_at_bound_mechanism(alpha, tendon, prior):
    def mech(fr):
        a, n, tot = _alpha_over(fr, alpha, _f(fr, tendon), phase_masks(fr)["free"])
        at0 = float(np.mean(a <= 1e-6)) if n else float("nan")
        return (f"where {tendon} carries force ({n} of {tot} free-motion frames) the optimum puts {alpha} at its bound 0 in "
                f"{100 * at0:.0f}% of them, away from the paper's initial {prior}: the share of {tendon}'s force the "
                "band takes is chosen by the global optimum, not carried from a start value")
    return mech


def _alpha_ui_falls(fr):
    m = phase_masks(fr)
    free, load = _mean(fr["alpha_UI"], m["free"]), _mean(fr["alpha_UI"], m["static"])
    return Verdict(f"alpha_UI mean {free:.3f} in free motion, {load:.3f} under static load",
                   (_cond("free - static", free - load, ">=", 0.02),))


def _alpha_ui_mechanism(fr):
    m = phase_masks(fr)
    free, st = _mean(fr["alpha_UI"], m["free"]), _mean(fr["alpha_UI"], m["static"])
    ui = _mean(_f(fr, "UI"), m["free"])
    return (f"UI is recruited already in free motion ({ui:.2f} N mean) with alpha_UI at its bound ({free:.3f}), so it "
            f"starts where the paper's ends and cannot fall ({st:.3f} under load)")


def _alpha_le(fr):
    a, n, tot = _alpha_over(fr, "alpha_LE", _ext(fr), phase_masks(fr)["all"])
    mean = float(np.mean(a)) if n else float("nan")
    return Verdict(f"alpha_LE mean {mean:.3f} over the {n} of {tot} frames where EC+EI carry force",
                   (_cond("mean alpha_LE", mean, ">=", 0.10), _cond("mean alpha_LE", mean, "<=", 0.20)))


def _alpha_le_mechanism(fr):
    a, n, _ = _alpha_over(fr, "alpha_LE", _ext(fr), phase_masks(fr)["all"])
    lo = float(np.mean(a <= 1e-6)) if n else float("nan")
    return (f"alpha_LE sits at its lower bound 0 in {100 * lo:.0f}% of the frames with long-extensor force: the optimum "
            "sends the whole long-extensor force to ES (1 - 2 alpha_LE = 1)")


def _alpha_le_steady(fr):
    a, n, _ = _alpha_over(fr, "alpha_LE", _ext(fr), phase_masks(fr)["all"])
    sd = float(np.std(a)) if n else float("nan")
    lo, hi = fr["alpha_bounds_LE"]
    at_bound = float(np.mean((a <= lo + 1e-6) | (a >= hi - 1e-6))) if n else 0.0
    pinned = (f"alpha_LE sits at a bound of eq. (14) in {100 * at_bound:.0f}% of those frames: constant because held there, "
              "not the paper's steady ~0.15") if at_bound > PINNED_SHARE else ""
    return Verdict(f"alpha_LE sd {sd:.3f} over the {n} frames with long-extensor force", (_cond("sd alpha_LE", sd, "<=", 0.05),),
                   pinned=pinned)


def _ui_zero_load(fr):
    m = phase_masks(fr)["static"]
    v = float(np.max(_f(fr, "UI")[m])) if m.any() else float("nan")
    return Verdict(f"UI max {v:.2f} N under static load", (_cond("UI max (static)", v, "<=", SILENT_N, "N"),))


# --- joint forces ---------------------------------------------------------------------------
def _phase_means(fr, r):
    m = phase_masks(fr)
    return {p: _mean(fr[f"reaction_{r}_N"], m[p]) for p in ("free", "loaded_motion", "static") if m[p].any()}


def _mp_pip_similar(fr):
    mp, pip = _phase_means(fr, "MP"), _phase_means(fr, "PIP")
    worst = max(abs(mp[p] - pip[p]) / max(mp[p], pip[p], 1e-9) for p in mp)
    return Verdict("MP/PIP means " + ", ".join(f"{p} {mp[p]:.2f}/{pip[p]:.2f} N" for p in mp),
                   (_cond("largest |MP - PIP| / larger over the phases", worst, "<=", 0.25),))


def _mp_pip_mechanism(fr):
    mp, pip = _phase_means(fr, "MP"), _phase_means(fr, "PIP")
    p = max(mp, key=lambda k: abs(mp[k] - pip[k]) / max(mp[k], pip[k], 1e-9))  # the phase that fails
    m = phase_masks(fr)[p]
    force = {t: _mean(_f(fr, t), m) for t in ("FDP", "FDS", "ES", "RI", "UI", "EC", "EI")}
    return (f"in the {p.replace('_', ' ')} phase the MP reaction ({mp[p]:.2f} N) is {100 * (1 - mp[p] / pip[p]):.0f}% under "
            f"the PIP's ({pip[p]:.2f} N): the PIP is pressed by FDP ({force['FDP']:.2f} N), FDS ({force['FDS']:.2f} N) and ES "
            f"({force['ES']:.2f} N) along the middle phalanx, while at the MP the same tendons pull along paths that turn "
            f"around it and the MP-only crossers carry little (RI {force['RI']:.2f}, UI {force['UI']:.2f}, EC+EI "
            f"{force['EC'] + force['EI']:.2f} N); the balance depends on where the routes run (models/README.md)")


def _dip_smallest(fr):
    mp, pip, dip = (_phase_means(fr, r) for r in ("MP", "PIP", "DIP"))
    gap = min((min(mp[p], pip[p]) - dip[p]) / max(min(mp[p], pip[p]), 1e-9) for p in mp)
    return Verdict("DIP means " + ", ".join(f"{p} {dip[p]:.2f} N" for p in dip) + f" (smallest gap to MP/PIP {100 * gap:.0f}%)",
                   (_cond("smallest (min(MP, PIP) - DIP) / min(MP, PIP)", gap, ">=", 0.05),))


@functools.cache
def _distal_paths() -> tuple[str, ...]:
    """The tendons whose MJCF path ends on the distal phalanx (models/index_finger.xml)."""
    f = Finger.load("mujoco")
    m, out = f.model, []
    for t in TENDONS:
        tid = m.tendon(t).id
        sites = [w for w in range(m.tendon_adr[tid], m.tendon_adr[tid] + m.tendon_num[tid])
                 if m.wrap_type[w] == mujoco.mjtWrap.mjWRAP_SITE]
        if m.site_bodyid[m.wrap_objid[sites[-1]]] == m.body("distal").id:
            out.append(t)
    return tuple(out)


def _dip_mechanism(fr):
    m = phase_masks(fr)["static"]
    dip, pip = _mean(fr["reaction_DIP_N"], m), _mean(fr["reaction_PIP_N"], m)
    ends = {t: _mean(_f(fr, t), m) for t in _distal_paths()}
    load = _mean(np.sqrt(fr["tip_fx_N"] ** 2 + fr["tip_fy_N"] ** 2 + fr["tip_fz_N"] ** 2), m)
    return (f"in the static pinch the DIP reaction ({dip:.2f} N, PIP {pip:.2f} N) balances the load ({load:.2f} N) and "
            "every tendon path that ends on the distal phalanx in the model: " + ", ".join(f"{t} {v:.2f} N" for t, v in
                                                                                        ends.items())
            + ("; FDP, TE and the load alone do not account for it" if ends.get("FDP", 0) + ends.get("TE", 0) + load < 0.9 * dip
               else ""))


def _joint_magnitude(fr):
    m = phase_masks(fr)["static"]
    mp, pip = _mean(fr["reaction_MP_N"], m), _mean(fr["reaction_PIP_N"], m)
    return Verdict(f"static pinch MP {mp:.2f} N, PIP {pip:.2f} N",
                   (_cond("MP", mp, ">=", 6.0, "N"), _cond("MP", mp, "<=", 9.0, "N"),
                    _cond("PIP", pip, ">=", 6.0, "N"), _cond("PIP", pip, "<=", 9.0, "N")))


def _joint_magnitude_mechanism(fr):
    m = phase_masks(fr)["static"]
    flex = _mean(_f(fr, "FDP") + _f(fr, "FDS"), m)
    return (f"the static joint force is set by the flexor tension ({flex:.2f} N of FDP+FDS) that the 1 N load needs with "
            "these moment arms; it is small because FDP's arms (8-9 mm at MP) are long against the load's lever")


# --- six-fold pinch ---------------------------------------------------------------------------
def _strong(fr):
    """fr: the force sweep {'scale', 'FDS', 'intrinsic'}: the contrast the paper draws, the
    six-fold pinch recruiting what the 1 N pinch leaves silent."""
    s, fds, intr = fr["scale"], fr["FDS"], fr["intrinsic"]
    one, six = int(np.argmin(np.abs(s - 1.0))), int(np.argmin(np.abs(s - 6.0)))
    return Verdict(f"FDS {fds[one]:.2f} N at 1x, {fds[six]:.2f} N at 6x; largest intrinsic {intr[one]:.2f} N at 1x, "
                   f"{intr[six]:.2f} N at 6x (static means)",
                   (_cond("FDS at 1x", fds[one], "<=", SILENT_N, "N"), _cond("FDS at 6x", fds[six], ">=", ACTIVE_N, "N"),
                    _cond("largest of RI/UI/LU at 1x", intr[one], "<=", SILENT_N, "N"),
                    _cond("largest of RI/UI/LU at 6x", intr[six], ">=", ACTIVE_N, "N")))


def _fds_first(fr):
    """fr: the force sweep {'scale', 'FDS', 'intrinsic'} (static means at each load scale)."""
    s, fds, intr = fr["scale"], fr["FDS"], fr["intrinsic"]
    s_fds = float(s[np.argmax(fds > ACTIVE_N)]) if np.any(fds > ACTIVE_N) else float("inf")
    s_int = float(s[np.argmax(intr > ACTIVE_N)]) if np.any(intr > ACTIVE_N) else float("inf")
    return Verdict(f"FDS joins at {s_fds:g}x the pinch force, the intrinsics at {s_int:g}x",
                   (_cond("intrinsics' onset - FDS's onset [x load]", s_int - s_fds, ">=", 0.25),))


def _fds_first_mechanism(fr):
    s, fds, intr = fr["scale"], fr["FDS"], fr["intrinsic"]
    return ("static FDS / largest intrinsic [N] at load x" + ", x".join(f"{a:g}: {b:.2f}/{c:.2f}" for a, b, c in zip(s, fds, intr))
            + ": both are recruited together from the first load step, because the vertical load's MP demand is met by "
              "the intrinsics as cheaply as by FDS")


# --- disc ---------------------------------------------------------------------------------------
def _disc_means(fr):
    m = phase_masks(fr)["all"]
    return {t: _mean(_f(fr, t), m) for t in TENDONS}


def _disc_ec(fr):
    mean = _disc_means(fr)
    top = max(mean[t] for t in ("FDS", "FDP", "EC", "EI", "RI", "UI", "LU"))
    return Verdict(f"mean EC {mean['EC']:.2f} N against the largest muscle mean {top:.2f} N",
                   (_cond("EC / largest muscle mean", mean["EC"] / top if top > 0 else float("nan"), ">=", 0.3),))


def _disc_ec_mechanism(fr):
    mean = _disc_means(fr)
    m = phase_masks(fr)["all"]
    tp, td = _mean(fr["tau_pip_Nm"], m), _mean(fr["tau_dip_Nm"], m)
    return (f"with the reconstructed disc load (an estimate: Figure 4 was lost) the PIP and DIP need flexion moments "
            f"(mean {1e3 * tp:.0f} and {1e3 * td:.0f} N mm), met by FDP ({mean['FDP']:.2f} N); no extension is needed at "
            "PIP or DIP, so nothing calls on EC")


def _disc_fdp(fr):
    mean = _disc_means(fr)
    rest = max(mean[t] for t in ("FDS", "RI", "UI", "LU"))
    return Verdict(f"mean FDP {mean['FDP']:.2f} N, FDS {mean['FDS']:.2f} N, largest intrinsic {max(mean[t] for t in ('RI', 'UI', 'LU')):.2f} N",
                   (_cond("FDP - largest other flexor", mean["FDP"] - rest, ">=", 0.0, "N", floor=ACTIVE_N),))


def _disc_ui(fr):
    mean = _disc_means(fr)
    other = max(mean["RI"], mean["LU"])
    return Verdict(f"mean UI {mean['UI']:.2f} N, RI {mean['RI']:.2f} N, LU {mean['LU']:.2f} N",
                   (_cond("UI - max(RI, LU)", mean["UI"] - other, ">=", 0.0, "N", floor=ACTIVE_N),
                    _cond("UI mean", mean["UI"], ">=", ACTIVE_N, "N")))


Q = {  # the paper's sentences, verbatim (Results and Discussion)
    "fdp_fds": "Note that the difference between the excursions of the FDP and FDS remains more or less constant because the DIP is fixed at a constant angle and therefore does not contribute to FDP excursion.",
    "brake": "Note that during the deceleration in free flexion motion, the forces of the extensors increase considerably.",
    "fall": "Once the external force takes effect the extensor forces reduce.",
    "differ": "The constraint of no adduction motion can account for the difference between the forces of the two extensors.",
    "fds": "The FDS is seen to be silent during the pinch action.",
    "intr": "The three intrinsic muscles also remain silent during all phases of the motion.",
    "bands": "The bands of the extensor mechanism participate in a similar manner to the long extensor, in moderating the flexion action.",
    "es": "The ES bears particularly large forces originating mainly from the elasticity of the extensor mechanism itself (equation 14d).",
    "es8": "This large force (8N) is needed due to the relatively small moment arm of the ES (Table 2).",
    "te": "The TE is also active, supporting the distal phalanx.",
    "rbub": "The forces of the RB and UB are identical maintaining symmetry of the extensor mechanism.",
    "alu": "Note that the LU coefficient remains approximately at its initial value of 0.67 throughout the motion.",
    "aui": "The UI coefficient remains at its initial value of 0.333 during the free motion but decreases with the initiation of pinch.",
    "uizero": "This decrease, however, causes minor changes to the muscle forces since the force of the UI is practically zero.",
    "ale": "The coefficient of the LE does not originate from the assumed initial value of 0.33 but from a lower value of 0.15 thus transmitting more force than expected to the ES.",
    "ale_steady": "This value remains more or less constant during the motion and the initiation of pinch.",
    "joints": "The joint forces at the MP and PIP joints are almost equivalent during all phases of the motion and larger than that at the DIP joint (Figure 8).",
    "joints_mag": "The magnitude of the forces (6–9 N at the static pinch phase) are also within the range of forces reported in previous studies (2–9 N).",
    "strong": "The participation of the FDS and intrinsic muscles is evident (for a slightly smaller force, only the additional force of the FDS was obtained).",
    "disc_ec": "The EC, which is not an adductor, is shown to produce rather large forces which are probably needed for the extension of the PIP and DIP joints (see also forces in the bands).",
    "disc_fdp": "The FDP is the main producer of the grip force, and may contribute somewhat to the adduction motion.",
    "disc_ui": "The main adduction motion is most likely produced by the UI which would otherwise be silent.",
}

FINDINGS = [
    Finding("fdp_fds_constant", "pinch", Q["fdp_fds"], "FDP-FDS excursion difference more or less constant",
            "range of E_FDP - E_FDS <= 25% of FDP's own travel",
            "'more or less constant' read as varying by at most a quarter of what each tendon travels", _fdp_fds),
    Finding("extensors_brake", "pinch", Q["brake"], "extensors rise while free flexion decelerates",
            "peak EC+EI while decelerating >= 1.5 x its value at movement onset",
            "'increase considerably' read as a rise of half or more (was 1.2x: a 20% rise is not considerable)",
            _ext_rise, _ext_rise_mechanism),
    Finding("extensors_fall", "pinch", Q["fall"], "extensors fall under the external force",
            "mean EC+EI under static load <= 0.7 x its free-motion peak", "'reduce' read as a fall of 30% or more", _ext_fall),
    Finding("extensors_differ", "pinch-contrast", Q["differ"], "the no-adduction constraint makes EC and EI differ",
            "max |EC - EI| >= 10% of the larger peak, and with the MP ab/adduction equation left out (the adduction free) "
            "at most half of that difference remains",
            "the paper names the cause, so the test removes it: 'can account for' read as the constraint accounting for "
            "most of the difference", causes.extensors_differ, causes.extensors_differ_mechanism),
    Finding("fds_silent", "pinch", Q["fds"], "FDS silent in the 1 N pinch", f"FDS <= {SILENT_N} N in every frame",
            f"'silent' read as below {SILENT_N} N, ~1% of the extensor forces at 1 N", _silent(["FDS"]), _load_demand_mechanism),
    Finding("intrinsics_silent", "pinch", Q["intr"], "RI, UI and LU silent in all phases",
            f"RI, UI, LU <= {SILENT_N} N in every frame", "as fds_silent", _silent(["RI", "UI", "LU"]), _load_demand_mechanism),
    Finding("bands_follow_extensor", "pinch", Q["bands"], "bands follow the long extensor in free flexion",
            "correlation of RB+UB with EC+EI over free motion >= 0.7", "'in a similar manner' read as moving together",
            _bands_follow, _bands_mechanism),
    Finding("es_large_elastic", "pinch", Q["es"], "ES force mainly from the elasticity",
            "K(eps_RB + eps_UB) >= 50% of the peak ES force", "'mainly' read as more than half", _es_elastic, _es_elastic_mechanism),
    Finding("es_largest", "pinch", Q["es"], "ES bears the largest force", "peak ES >= the peak of every other tendon",
            "'particularly large forces' read against the other tendons of the pinch", causes.es_largest,
            causes.es_largest_mechanism),
    Finding("es_small_arm", "pinch", Q["es8"], "ES's PIP moment arm relatively small",
            "at the ES peak, ES's PIP arm below the PIP arms of FDS and FDP",
            "'relatively small' read against the flexors whose PIP moment the slip balances", causes.es_small_arm),
    Finding("es_about_8n", "pinch", Q["es8"], "ES peak about 8 N", "peak ES within 4-12 N",
            "a figure read off a plot: within a factor of 2 below and 1.5 above", _es_8n, _es_8n_mechanism),
    Finding("te_active", "pinch", Q["te"], "TE active", f"mean TE >= {ACTIVE_N} N", f"'active' read as above {ACTIVE_N} N", _te_active),
    Finding("rb_equals_ub", "pinch", Q["rbub"], "RB and UB identical", "max |RB - UB| <= 5% of the larger",
            "'identical' read as within 5%", _rb_ub, _rb_ub_mechanism),
    Finding("alpha_lu", "pinch", Q["alu"], "alpha_LU about 0.67 throughout",
            "|alpha_LU - 0.67| <= 0.05 in every frame where LU carries force (> 0.05 N)",
            "where a muscle carries no force its alpha is undetermined and the prior is reported, so those frames say nothing",
            _alpha_lu),
    Finding("alpha_ui_free", "pinch", Q["aui"], "alpha_UI 0.333 in free motion",
            "|alpha_UI - 0.333| <= 0.02 in free-motion frames where UI carries force", "as alpha_lu", _alpha_ui_free,
            _alpha_at_bound_mechanism("alpha_UI", "UI", 0.333)),
    Finding("alpha_ui_falls", "pinch", Q["aui"], "alpha_UI falls with the pinch",
            "mean alpha_UI in free motion exceeds its static-pinch mean by >= 0.02", "'decreases' read as a fall of 0.02 or more",
            _alpha_ui_falls, _alpha_ui_mechanism),
    Finding("ui_practically_zero", "pinch", Q["uizero"], "UI force practically zero under load",
            f"UI <= {SILENT_N} N in the static pinch", "as fds_silent", _ui_zero_load, _load_demand_mechanism),
    Finding("alpha_ui_minor", "pinch-contrast", Q["uizero"], "alpha_UI's decrease changes the muscle forces little",
            f"with alpha_UI held at 0.333 no muscle force changes by more than {100 * causes.MINOR_SHARE:.0f}% of the "
            "largest muscle force", "the counterfactual the sentence states: 'minor changes' read as under a tenth",
            causes.alpha_ui_minor, causes.alpha_ui_minor_mechanism),
    Finding("alpha_le", "pinch", Q["ale"], "alpha_LE about 0.15",
            "mean alpha_LE within 0.10-0.20 over the frames where EC+EI carry force (> 0.05 N)",
            "the frames with a silent long extensor report the prior 0.33, which the paper's curve does not show; "
            "earlier versions averaged them in", _alpha_le, _alpha_le_mechanism),
    Finding("alpha_le_steady", "pinch", Q["ale_steady"], "alpha_LE steady",
            "sd of alpha_LE <= 0.05 over the frames where EC+EI carry force", "'more or less constant'", _alpha_le_steady),
    Finding("mp_pip_similar", "pinch", Q["joints"], "MP and PIP joint forces almost equal in all phases",
            "|MP - PIP| <= 25% of the larger, phase by phase (free, loaded motion, static)",
            "'almost equivalent during all phases': every phase, by its mean", _mp_pip_similar, _mp_pip_mechanism),
    Finding("dip_smallest", "pinch", Q["joints"], "DIP joint force smallest", "DIP mean >= 5% below min(MP, PIP) in every phase",
            "'larger than that at the DIP' with a margin beyond round-off", _dip_smallest, _dip_mechanism),
    Finding("joint_forces_6_9n", "pinch", Q["joints_mag"], "MP and PIP 6-9 N in the static pinch",
            "static means of MP and PIP within 6-9 N", "the paper's own numbers", _joint_magnitude, _joint_magnitude_mechanism),
    Finding("strong_fds_intrinsics", "force-sweep", Q["strong"], "six-fold pinch recruits FDS and the intrinsics",
            f"static FDS and the largest of RI/UI/LU <= {SILENT_N} N at 1x and >= {ACTIVE_N} N at 6x the pinch force",
            "'participation is evident' in the six-fold pinch, against their silence in the 1 N pinch: the contrast",
            _strong, _fds_first_mechanism),
    Finding("strong_fds_first", "force-sweep", Q["strong"], "FDS joins at a smaller force than the intrinsics",
            "with the pinch force raised in steps of 0.5x, FDS exceeds 0.1 N at least one step before the intrinsics",
            "'for a slightly smaller force, only the additional force of the FDS was obtained'", _fds_first, _fds_first_mechanism),
    Finding("disc_ec_large", "disc", Q["disc_ec"], "EC rather large in the disc rotation",
            "mean EC >= 0.3 x the largest mean muscle force", "'rather large' read against the other muscles",
            _disc_ec, _disc_ec_mechanism),
    Finding("disc_ec_not_adductor", "disc", Q["disc_ec"], "EC is not an adductor",
            "EC's MP adduction moment arm <= 0 in every frame of the rotation", "the anatomy the sentence states",
            causes.ec_not_adductor),
    Finding("disc_fdp_grip", "disc", Q["disc_fdp"], "FDP the main grip flexor",
            "mean FDP above FDS and every intrinsic", "'the main producer of the grip force'", _disc_fdp),
    Finding("disc_fdp_adduction", "disc", Q["disc_fdp"], "FDP contributes somewhat to the adduction",
            "FDP's mean MP adduction moment >= 10% of what the adducting tendons make",
            "'may contribute somewhat' read as a tenth or more", causes.fdp_adduction, causes.fdp_adduction_mechanism),
    Finding("disc_ui_adductor", "disc", Q["disc_ui"], "UI the main adductor (most active intrinsic)",
            f"mean UI above RI and LU and >= {ACTIVE_N} N", "'most likely produced by the UI'; Long et al.'s EMG: UI most active",
            _disc_ui),
]

UNSCORED = [
    ("These are, of course within the range of excursions reported by An et al.",
     "An et al.'s (1983) excursion data are not reachable to this project (docs/sources.md)"),
    ("The final, maximal, excursions are about half the magnitude of those obtained, for the same position, using the coefficients presented by Buchner et al.",
     "Buchner et al.'s (1988) coefficients are not reachable"),
    ("Note the relative contributions of the RI, UI and LU, which are in full accordance with EMG data of Long et al.",
     "no numbers are given, and Figure 9 was lost"),
]
