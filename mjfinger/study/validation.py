"""The model beside in-vivo and cadaver measurements: docs/validation.md.

    python -m mjfinger.study.validation [--out docs/validation.md]

Each measurement of mjfinger/data/measurements.toml (value, source, and what kind of
text it was read from) is reproduced as an experiment - a static posture and load, or
a run of the pipeline - under the default model (MJCF tendons) and the paper's analytic
moment arms, and set beside the measured value with a ratio, a verdict and its
criterion, and for a disagreement the input that drives it. Nothing is typed in: the
numbers are computed on every run.
"""

from __future__ import annotations

import sys

import numpy as np

from mjfinger.config.experiment import load_experiment
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.capability import CapabilityProblem
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.model.excursion import ExcursionModel
from mjfinger.model.readings import band_epsilons
from mjfinger.study import docgen
from mjfinger.study.calibration import calibrate, check_the_preset, report_lines
from mjfinger.study.validation_columns import (
    KGF_N,
    SOURCE_LABELS,
    SOURCES,
    Comparison,
    T,
    _palmar_static,
    _params,
    _posture,
    _settings,
    measurements,
    setup,
    static_tendon_forces,
)
from mjfinger.study.validation_pulls import SinglePull, extensor_pull_shares, single_pulls

__all__ = ["SOURCES", "SinglePull", "build", "comparisons", "measurements", "setup", "static_tendon_forces"]


def _dip_mechanism(F: np.ndarray, prob, f_world: np.ndarray) -> str:
    """Why FDP carries what it does: it is the only flexor that crosses the DIP, so it
    must hold the load's DIP moment (less what the bands' tension there leaves)."""
    tau = prob.J.T @ f_world
    r = prob.W[T["FDP"], 3]
    f = float(np.linalg.norm(f_world))
    return (f"the load's DIP moment is {1e3 * tau[3] / f:.1f} N mm per N and FDP, the only DIP flexor, has a DIP moment arm "
            f"of {1e3 * r:.2f} mm, so FDP needs at least {tau[3] / r / f:.2f} N per N (the model gives "
            f"{F[T['FDP']] / f:.2f}, the rest balancing TE); a contact point further proximal on the pulp or a longer "
            "FDP DIP arm lowers it (the pad position)")


def tip_pinch(m: dict, sources: tuple[str, ...] = SOURCES) -> Comparison:
    """Schuind et al. (1992)'s tip pinch as a Comparison: the larger flexor force per newton of pinch [N/N] of a static
    pinch, held to lie between the criterion's lower bound and the measured maximum."""
    e = m["schuind1992_tip_pinch"]
    st = setup("tip_pinch")
    pinch_N = st["load.pinch_force_kgf"] * KGF_N  # the mean applied pinch force of the measurement
    q, lower = _posture(st), st["criterion.lower_bound_N_per_N"]
    model, ratio, holds = {}, {}, {}
    runs = {s: _palmar_static(s, q, pinch_N) for s in sources}
    for s, (F, _, _) in runs.items():
        r = max(F[T["FDP"]], F[T["FDS"]]) / pinch_N
        model[s] = f"FDP {F[T['FDP']] / pinch_N:.2f}, FDS {F[T['FDS']] / pinch_N:.2f} N/N"
        ratio[s] = r / e["value"]
        holds[s] = bool(lower <= r <= e["value"])
    c = Comparison("tip_pinch_flexor_ratio", "in-vivo flexor force in tip pinch", e["quantity"],
                   f"static pinch at MP {q[0]:g} / PIP {q[2]:g} / DIP {q[3]:g} deg, {pinch_N:.1f} N palmar to the distal "
                   "phalanx (Schuind's mean pinch force), no gravity (experiments/validation/tip_pinch.toml)",
                   f"up to {e['value']} N/N ({e['derivation']})", e["source"], e["text"],
                   f"the model's larger flexor ratio lies within {lower:g} N/N and the measured maximum",
                   model, ratio, holds)
    if not all(holds.values()) and "mujoco" in runs:
        c.mechanism = "(mujoco) " + _dip_mechanism(*runs["mujoco"])
    if {"mujoco", "evidence"} <= set(runs):
        c.mechanism += ("; " if c.mechanism else "") + _evidence_flexors(runs)
    return c


def _evidence_flexors(runs: dict) -> str:
    """Why the evidence model's flexor forces differ from Table 2's (MJCF both), in numbers:
    FDP's floor from the DIP, and what FDS carries at the PIP beyond FDP's share."""
    parts = []
    for s in ("mujoco", "evidence"):
        F, prob, f_world = runs[s]
        tau = prob.J.T @ f_world / np.linalg.norm(f_world)  # joint moments of the load per N [N m / N]
        W = prob.W
        f = float(np.linalg.norm(f_world))
        fdp, fds = F[T["FDP"]] / f, F[T["FDS"]] / f
        parts.append(f"{SOURCE_LABELS[s]}: FDP DIP arm {1e3 * W[T['FDP'], 3]:.2f} mm for a load DIP moment of "
                     f"{1e3 * tau[3]:.1f} N mm per N, so FDP >= {tau[3] / W[T['FDP'], 3]:.2f} N/N (gives {fdp:.2f}); at the "
                     f"PIP FDP's {fdp:.2f} N/N x {1e3 * W[T['FDP'], 2]:.2f} mm = {1e3 * fdp * W[T['FDP'], 2]:.1f} N mm against "
                     f"the load's {1e3 * tau[2]:.1f}, FDS ({1e3 * W[T['FDS'], 2]:.2f} mm) adding {fds:.2f} N/N")
    return "(evidence against Table 2) " + "; ".join(parts)


def tapping(m: dict, sources: tuple[str, ...] = SOURCES) -> Comparison:
    """Wu et al. (2008)'s modelled tapping as a Comparison: FDP and FDS force per newton of tip force [N/N] at a static
    posture, each held to lie within the tolerance of the published ratio."""
    e = m["wu2008_tapping"]
    st = setup("tapping")
    q, tol = _posture(st), st["criterion.tolerance_fraction"]
    model, ratio, holds = {}, {}, {}
    f_N = st["load.force_N"]
    runs = {s: _palmar_static(s, q, f_N) for s in sources}
    for s, (F, _, _) in runs.items():
        fdp, fds = F[T["FDP"]] / f_N, F[T["FDS"]] / f_N
        model[s] = f"FDP {fdp:.2f}, FDS {fds:.2f} N/N"
        ratio[s] = fdp / e["FDP"]
        holds[s] = bool(abs(fdp / e["FDP"] - 1) <= tol and abs(fds / e["FDS"] - 1) <= tol)
    c = Comparison("tapping_ratios", "modelled tapping", e["quantity"],
                   f"static, MP {q[0]:g} / PIP {q[2]:g} / DIP {q[3]:g} deg, {f_N:g} N palmar to the distal phalanx, no "
                   "gravity (experiments/validation/tapping.toml)", f"FDP {e['FDP']}, FDS {e['FDS']} N/N", e["source"],
                   e["text"], f"both ratios within {100 * tol:.0f}% of the published ones", model, ratio, holds)
    if not all(holds.values()) and "mujoco" in runs:
        c.mechanism = "(mujoco) " + _dip_mechanism(*runs["mujoco"])
    if {"mujoco", "evidence"} <= set(runs):
        c.mechanism += ("; " if c.mechanism else "") + _evidence_flexors(runs)
    return c


def _free_flexion(source: str):
    st = setup("active_motion")
    return run_pipeline(load_experiment(st["experiment.target"], {"load.kind": st["experiment.load_kind"],
                                                                   **_settings(source)}))


def active_motion(m: dict, sources: tuple[str, ...] = SOURCES) -> list[Comparison]:
    """Active unresisted motion, two Comparisons: the peak FDP and FDS forces [N] of free flexion against Schuind et al.'s
    measured maximum and Kursa et al.'s ranges."""
    e1, e2 = m["schuind1992_active_motion"], m["kursa_active_motion"]
    runs = {s: _free_flexion(s) for s in sources}
    peaks = {s: (float(np.max(r.F[:, T["FDP"]])), float(np.max(r.F[:, T["FDS"]]))) for s, r in runs.items()}
    exp = ("the built-in rapid pinch without a load (free flexion MP 20-45, PIP 20-50 deg in 150 ms, gravity on; "
           "experiments/validation/active_motion.toml)")
    c1 = Comparison("active_motion_upper", "active unresisted motion", e1["quantity"], exp, f"up to {e1['value']} N",
                    e1["source"], e1["text"], "the model's peak flexor force does not exceed the measured maximum",
                    {s: f"peak FDP {a:.2f}, FDS {b:.2f} N" for s, (a, b) in peaks.items()},
                    {s: max(a, b) / e1["value"] for s, (a, b) in peaks.items()},
                    {s: bool(max(a, b) <= e1["value"]) for s, (a, b) in peaks.items()})
    (lo1, hi1), (lo2, hi2) = e2["FDP"], e2["FDS"]
    c2 = Comparison("active_motion_ranges", "active unresisted motion", e2["quantity"], exp,
                    f"FDP {lo1}-{hi1} N, FDS {lo2}-{hi2} N", e2["source"], e2["text"],
                    "the model's peak FDP and FDS lie within the measured ranges",
                    {s: f"peak FDP {a:.2f}, FDS {b:.2f} N" for s, (a, b) in peaks.items()},
                    {s: a / hi1 for s, (a, b) in peaks.items()},
                    {s: bool(lo1 <= a <= hi1 and lo2 <= b <= hi2) for s, (a, b) in peaks.items()})
    failing = [s for s in sources if not c2.holds[s]]
    if failing:
        a, b = peaks[failing[0]]
        c2.mechanism = (f"({failing[0]}) in free flexion the optimum uses FDP ({a:.2f} N) and "
                        f"{'no' if b < 0.05 else f'{b:.2f} N of'} FDS: eq. (17) weights FDS and FDP alike (equal PCSA) "
                        "and FDP's longer moment arms make it the cheaper flexor, so FDS stays below the measured "
                        "1.3 N lower bound; the movement speed (150 ms, an estimate) sets the sizes")
    return [c1, c2]


def extensor_mechanism(m: dict, sources: tuple[str, ...] = SOURCES) -> Comparison:
    """An extensor pull alone: eq. (14) with the paper's initial alphas (no optimisation:
    one tendon loaded, the hood shares are its constants) gives the slip forces."""
    e = m["lee2008_extensor"]
    st = setup("extensor_slips")
    F_LE, mcp, tol = st["pull.force_N"], st["pull.mcp_flexed_deg"], st["criterion.ratio_tolerance"]

    def slips(p, q_deg):
        E, _ = ExcursionModel.from_params(p).evaluate(np.radians(q_deg)[None])
        sh = extensor_pull_shares(ExtensorMechanism.from_params(p), F_LE, band_epsilons(E, "literal")[0])
        return sh["TE"], sh["ES"]

    ratios, drops = {}, {}
    for s in sources:  # eq. (14) and (13b) with each source's excursions (the hood's are Table 2's in all three)
        p = _params(s)
        (te0, es0), (te9, es9) = slips(p, (0, 0, 0, 0)), slips(p, (mcp, 0, 0, 0))
        ratios[s], drops[s] = te0 / es0, 1 - (te9 + es9) / (te0 + es0)
    mech = ExtensorMechanism.from_params(load_defaults())
    a_le, chi = mech.alpha_prior["LE"], (mech.chi_RB + mech.chi_UB) / 2
    ratio, drop = ratios[sources[0]], drops[sources[0]]
    c = Comparison("extensor_slips", "extensor mechanism, cadaver", e["quantity"],
                   f"an extensor pull of {F_LE:g} N shared by eq. (14) with the paper's initial alpha_LE {a_le}, "
                   f"finger extended, then MCP flexed {mcp:g} deg (experiments/validation/extensor_slips.toml)",
                   f"TE:ES {e['ratio']}:1; MCP flexion lowers both by > {100 * e['mcp_flexion_drop']:.0f}%", e["source"],
                   e["text"], f"TE:ES within {100 * tol:.0f}% of {e['ratio']}, and MCP flexion lowers the slip forces by "
                   f"{100 * e['mcp_flexion_drop']:.0f}% or more",
                   {s: f"TE:ES {ratios[s]:.2f}:1; MCP flexion changes them by {-100 * drops[s]:+.0f}%" for s in sources},
                   {s: ratios[s] / e["ratio"] for s in sources},
                   {s: bool(abs(ratios[s] / e["ratio"] - 1) <= tol and drops[s] >= e["mcp_flexion_drop"]) for s in sources})
    c.mechanism = (f"TE:ES = chi 2 alpha_LE / (1 - 2 alpha_LE) = {chi:.3f} x {2 * a_le:.2f} / {1 - 2 * a_le:.2f} = {ratio:.2f} "
                   "under every model (the evidence model keeps Table 2's hood: no reachable source separates its elements) "
                   "with the paper's initial alpha_LE; and in eqs. (4c)-(4f) the bands and slips do not cross the MP, so MP "
                   f"flexion leaves eps, and so the slip forces, unchanged ({-100 * drop:+.0f}%): the measured drop must come "
                   "from structures the model lacks (sagittal bands, the EDC's MP moment)")
    return c


def maximal_forces(m: dict, sources: tuple[str, ...] = SOURCES) -> Comparison:
    """Valero-Cuevas et al. (1998)'s maximal fingertip forces as a Comparison: the model's largest palmar, distal and
    dorsal forces [N]; the measured values were not read, so no verdict."""
    e = m["valero_cuevas1998_max"]
    q = _posture(setup("maximal_forces"))
    model = {}
    for s in sources:
        prob = CapabilityProblem(_params(s), np.radians(q))
        d = prob.anatomical_directions()
        model[s] = ", ".join(f"{k} {prob.max_along(d[k]).max_force_N:.1f}" for k in ("palmar", "distal", "dorsal")) + " N"
    return Comparison("maximal_fingertip_forces", "maximal fingertip forces", e["quantity"],
                      f"mjfinger capability at MP {q[0]:g} / PIP {q[2]:g} / DIP {q[3]:g} deg (docs/capability.md; "
                      "experiments/validation/maximal_forces.toml)", "not read",
                      e["source"], e["text"], "-", model, {s: None for s in sources}, {s: None for s in sources},
                      "the measured values could not be read from a reachable text; the model's are shown for when they can")


def comparisons(m: dict, sources: tuple[str, ...], *, quick: bool = False) -> list[Comparison]:
    """Every comparison, each under the columns `sources` (names of COLUMNS)."""
    return [tip_pinch(m, sources), tapping(m, sources), *active_motion(m, sources), extensor_mechanism(m, sources),
            single_pulls(m, quick=quick, sources=sources), maximal_forces(m, sources)]


def build(*, quick: bool = False) -> tuple[str, list[Comparison]]:
    """The report's text and its comparisons; quick: the single pulls at the nominal springs only."""
    m = measurements()
    comps = comparisons(m, SOURCES, quick=quick)
    for c in comps:  # a generic mechanism where none is computed: the ratio says how far
        if not c.mechanism and any(v is False for v in c.holds.values()):
            c.mechanism = "model / measured = " + ", ".join(f"{s} {c.ratio[s]:.2f}" for s in SOURCES if c.ratio[s] is not None)
    L = ["# Validation: the model beside measurements", "",
         "Generated by `python -m mjfinger.study.validation --write`; do not edit by hand.", "",
         "Each measurement (mjfinger/data/measurements.toml: value, source, and what was read - an abstract, a full",
         "text, or a secondary quotation not yet checked against the original) is reproduced by the experiment named,",
         "under the default model (`mujoco`: the MJCF tendons fitted to Table 2), the paper's analytic moment arms",
         "(`analytic`), and the evidence model (`evidence`: `model.moment_arm_data = evidence`, every tendon x joint pair",
         "from a measurement, then MyoHand, then Table 2 - docs/moment_arms.md - on its MJCF routes).",
         "Verdicts on secondary quotations are provisional. Each experiment's numbers (posture, load, passive springs,",
         "criterion), each with its source and status, are in its file in experiments/validation/. The `measured`",
         "moment-arm option (`model.moment_arm_data = measured`) is not compared here; docs/reproduction.md",
         "scores it against the paper's findings.", "",
         "| group | quantity | measured (source; text read) | experiment | criterion | "
         + " | ".join(f"{s} ({SOURCE_LABELS[s]})" for s in SOURCES) + " |",
         "|---|---|---|---|---|" + "---|" * len(SOURCES)]
    for c in comps:
        cells = []
        for s in SOURCES:
            h = c.holds[s]
            verdict = "not reproduced" if h is None else ("**agrees**" if h else "**disagrees**")
            r = f", ratio {c.ratio[s]:.2f}" if c.ratio[s] is not None else ""
            cells.append(f"{c.model[s]}{r}; {verdict}")
        L.append(f"| {c.group} | {c.quantity} | {c.measured} ({c.source.split('(')[0].strip()}; {c.text}) | {c.experiment} | "
                 f"{c.criterion} | " + " | ".join(cells) + " |")
    agree = {s: sum(1 for c in comps if c.holds[s]) for s in SOURCES}
    scored = sum(1 for c in comps if c.holds[SOURCES[0]] is not None)
    cal = calibrate(lambda names: comparisons(m, names, quick=True))
    check_the_preset(cal)
    L += ["", f"Scored: {scored} comparisons; agreeing: " + ", ".join(f"{agree[s]} ({SOURCE_LABELS[s]})" for s in SOURCES)
          + f"; held out, the preset: {cal.held_out_agreeing}.", ""]
    L += report_lines(cal, comps)
    L += ["", "## Disagreements and what drives them", ""]
    for c in comps:
        if c.mechanism:
            L.append(f"- **{c.id}**: {c.mechanism}")
    L += ["", "## Sources", ""]
    for c in comps:
        L.append(f"- {c.source} - read: {c.text}.")
    L += [""]
    return "\n".join(L), comps


def main(argv=None) -> int:
    """`python -m mjfinger.study.validation [--write] [--out FILE.md]`: docs/validation.md (mjfinger.study.docgen)."""
    ap = docgen.parser("python -m mjfinger.study.validation", __doc__.splitlines()[0])
    return docgen.run(argv, ap, "docs/validation.md", "python -m mjfinger.study.validation --write",
                      lambda args, figure_dir: build()[0])


if __name__ == "__main__":
    sys.exit(main())
