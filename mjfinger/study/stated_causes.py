"""Findings about what the paper says causes a result, and about the anatomy it names:
checks that read the run's moment arms (`W_m` of study_columns, [m] per tendon and
joint, + in the joint's positive sense: flexion, adduction) or a contrast run - the same
pinch with the cause the paper names taken away - beside the frames.

A contrast finding's frames are {"base": the pinch, "free_mp_add": the pinch with the MP
ab/adduction moment equation left out (the adduction free), "alpha_ui_fixed": the pinch
with alpha_UI held at the paper's initial 0.333}; mjfinger.study.scorecard runs them
(CONTRASTS). A sweep's case has only its own run, so `mjfinger batch` does not score these.
"""

from __future__ import annotations

import numpy as np

from mjfinger import JOINTS, MUSCLES, TENDON_INDEX, TENDONS
from mjfinger.study.phases import force, mean_over, phase_masks
from mjfinger.study.verdicts import Verdict, _cond

# contrast name: (what changes, the overrides or pipeline option of the contrast run)
CONTRASTS: dict[str, tuple[str, dict[str, str], tuple[str, ...]]] = {
    "free_mp_add": ("the MP ab/adduction moment equation left out (the adduction free)", {}, ("mp_add",)),
    "alpha_ui_fixed": ("alpha_UI held at the paper's initial 0.333", {"model.alpha_bounds.UI": "[0.333, 0.333]"}, ()),
}
MINOR_SHARE = 0.10  # a change of a muscle force is "minor" below this share of the largest muscle force


def _arm(fr: dict, tendon: str, joint: str) -> np.ndarray:
    """The tendon's moment arm about the joint [m] (frames,), + in the joint's positive sense."""
    return fr["W_m"][:, TENDON_INDEX[tendon], JOINTS.index(joint)]


def _forces(fr: dict) -> np.ndarray:
    """Every tendon's force [N] (frames, 11), in TENDONS order."""
    return np.column_stack([force(fr, t) for t in TENDONS])


# --- anatomy the paper names -------------------------------------------------------------
def ec_not_adductor(fr):
    """disc_ec_not_adductor's check: EC's MP adduction moment arm [mm] <= 0 over the whole disc rotation."""
    arm = 1e3 * _arm(fr, "EC", "mp_add")
    return Verdict(f"EC's MP adduction moment arm {arm.min():.2f} to {arm.max():.2f} mm over the rotation (+ adducts)",
                   (_cond("largest EC adduction arm", float(arm.max()), "<=", 0.0, "mm", floor=1.0),))


def fdp_adduction(fr):
    """disc_fdp_adduction's check: FDP's mean MP adduction moment >= 10% of what the adducting tendons make."""
    m = phase_masks(fr)["all"]
    moment = fr["W_m"][:, :, JOINTS.index("mp_add")] * _forces(fr)  # [N m] (frames, 11)
    fdp = mean_over(moment[:, TENDON_INDEX["FDP"]], m)
    adducting = mean_over(np.clip(moment, 0.0, None).sum(axis=1), m)  # what the tendons that adduct make
    share = fdp / adducting if adducting > 0 else float("nan")
    arm = 1e3 * mean_over(_arm(fr, "FDP", "mp_add"), m)
    return Verdict(f"FDP's mean adduction moment {1e3 * fdp:.2f} N mm (arm {arm:.2f} mm), {100 * share:.0f}% of the "
                   f"{1e3 * adducting:.2f} N mm the adducting tendons make",
                   (_cond("FDP share of the adduction moment", share, ">=", 0.10),))


def fdp_adduction_mechanism(fr):
    """disc_fdp_adduction's mechanism: every muscle's mean MP adduction moment [N mm]."""
    m = phase_masks(fr)["all"]
    moment = fr["W_m"][:, :, JOINTS.index("mp_add")] * _forces(fr)
    parts = {t: 1e3 * mean_over(moment[:, TENDON_INDEX[t]], m) for t in MUSCLES}
    return ("mean MP adduction moments [N mm]: " + ", ".join(f"{t} {v:.2f}" for t, v in parts.items())
            + "; FDP's share is its small adduction arm times its grip force")


# --- the extensor slip's force -----------------------------------------------------------------
def es_largest(fr):
    """es_largest's check: the peak ES force [N] at least the peak of every other tendon."""
    peaks = {t: float(np.max(force(fr, t))) for t in TENDONS}
    other = max((t for t in TENDONS if t != "ES"), key=peaks.get)
    ratio = peaks["ES"] / peaks[other] if peaks[other] > 0 else float("inf")
    return Verdict(f"ES peak {peaks['ES']:.2f} N; the largest other, {other}, {peaks[other]:.2f} N",
                   (_cond("ES peak / largest other peak", ratio, ">=", 1.0),))


def es_largest_mechanism(fr):
    """es_largest's mechanism: when ES and the largest other tendon peak [ms], and the PIP moment [N mm] at each."""
    k = int(np.argmax(force(fr, "ES")))
    other = max((t for t in TENDONS if t != "ES"), key=lambda t: float(np.max(force(fr, t))))
    j = int(np.argmax(force(fr, other)))
    return (f"ES peaks at t = {1e3 * fr['t_s'][k]:.0f} ms (PIP moment {1e3 * fr['tau_pip_Nm'][k]:.1f} N mm), {other} at "
            f"t = {1e3 * fr['t_s'][j]:.0f} ms (PIP moment {1e3 * fr['tau_pip_Nm'][j]:.1f} N mm)")


def es_small_arm(fr):
    """es_small_arm's check: at the ES peak, ES's PIP moment arm [mm] at most the smaller of FDS's and FDP's."""
    k = int(np.argmax(force(fr, "ES")))
    r = {t: 1e3 * abs(float(_arm(fr, t, "pip")[k])) for t in ("ES", "FDS", "FDP", "RB", "UB")}
    smaller = min(r["FDS"], r["FDP"])
    ratio = r["ES"] / smaller if smaller > 0 else np.inf  # a flexor with no PIP arm (moved by model.transfer): fails
    return Verdict(f"at the ES peak (t = {1e3 * fr['t_s'][k]:.0f} ms) the PIP moment arms are ES {r['ES']:.2f} mm, FDS "
                   f"{r['FDS']:.2f}, FDP {r['FDP']:.2f}, RB {r['RB']:.2f}, UB {r['UB']:.2f} mm",
                   (_cond("ES PIP arm / smaller flexor PIP arm", ratio, "<=", 1.0),))


# --- contrast runs: the cause taken away ------------------------------------------------------
def _largest_difference(fr) -> tuple[float, float]:
    """(max |EC - EI| [N], the larger of their peaks [N])."""
    ec, ei = force(fr, "EC"), force(fr, "EI")
    return float(np.max(np.abs(ec - ei))), max(float(np.max(ec)), float(np.max(ei)), 1e-9)


def extensors_differ(fr):
    """extensors_differ's check: max |EC - EI| >= 10% of the larger peak, and at most half of it left with the MP
    ab/adduction free (the contrast run)."""
    d, ref = _largest_difference(fr["base"])
    d_free, _ = _largest_difference(fr["free_mp_add"])
    left = d_free / d if d > 1e-9 else float("nan")
    return Verdict(f"max |EC - EI| = {d:.2f} N ({100 * d / ref:.0f}% of the larger peak); with the MP adduction free "
                   f"{d_free:.2f} N ({100 * left:.0f}% of it remains)",
                   (_cond("max |EC - EI| / larger peak", d / ref, ">=", 0.10),
                    _cond("difference left with the adduction free", left, "<=", 0.5)))


def extensors_differ_mechanism(fr):
    """extensors_differ's mechanism: what splits EC and EI with the adduction free (their PCSAs in the cost, their MP arms)."""
    d_free, _ = _largest_difference(fr["free_mp_add"])
    base = fr["base"]
    k = int(np.argmax(np.abs(force(base, "EC") - force(base, "EI"))))
    arms = {(t, j): 1e3 * float(_arm(base, t, j)[k]) for t in ("EC", "EI") for j in ("mp_flex", "mp_add")}
    pcsa = base["pcsa_m2"]
    return (f"without the adduction equation EC and EI still differ by {d_free:.2f} N: the cost weighs (F/PCSA)^2 with "
            f"PCSA EC {1e4 * pcsa['EC']:.2f} and EI {1e4 * pcsa['EI']:.2f} cm^2 and their MP flexion arms differ "
            f"(EC {arms[('EC', 'mp_flex')]:.2f}, EI {arms[('EI', 'mp_flex')]:.2f} mm at the largest difference): the cost "
            f"and the flexion balance split the long-extensor force unequally even with no adduction to balance "
            f"(adduction arms EC {arms[('EC', 'mp_add')]:.2f}, EI {arms[('EI', 'mp_add')]:.2f} mm)")


def _largest_change(fr) -> tuple[float, str, int, float]:
    """(largest |dF| of a muscle [N], that muscle, its frame, the base's largest muscle force [N])."""
    a, b = fr["base"], fr["alpha_ui_fixed"]
    dF = np.column_stack([np.abs(force(b, t) - force(a, t)) for t in MUSCLES])
    k, j = np.unravel_index(int(np.argmax(dF)), dF.shape)
    top = max(float(np.max(force(a, t))) for t in MUSCLES)
    return float(dF[k, j]), MUSCLES[j], int(k), top


def alpha_ui_minor(fr):
    """alpha_ui_minor's check: with alpha_UI held at 0.333, no muscle force changes by more than MINOR_SHARE of the largest."""
    d, muscle, k, top = _largest_change(fr)
    share = d / top if top > 0 else float("nan")
    return Verdict(f"with alpha_UI held at 0.333 the largest change of a muscle force is {d:.2f} N ({muscle} at t = "
                   f"{1e3 * fr['base']['t_s'][k]:.0f} ms), {100 * share:.0f}% of the largest muscle force {top:.2f} N",
                   (_cond("largest change / largest muscle force", share, "<=", MINOR_SHARE),))


def alpha_ui_minor_mechanism(fr):
    """alpha_ui_minor's mechanism: the UI force [N] at the largest change, with alpha_UI free and held."""
    d, muscle, k, _ = _largest_change(fr)
    ui, ui_fixed = float(force(fr["base"], "UI")[k]), float(force(fr["alpha_ui_fixed"], "UI")[k])
    return (f"UI carries {ui:.2f} N there at the optimum ({ui_fixed:.2f} N with alpha_UI fixed): UI is not practically "
            f"zero, so the share of it the ulnar band takes moves the other forces ({muscle} by {d:.2f} N)")
