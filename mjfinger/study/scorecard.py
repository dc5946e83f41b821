"""The reproduction study: the paper's findings against the model, reading by reading.

    python -m mjfinger.scorecard [--out docs/reproduction.md] [--quick] [--json] [--jobs N]

Runs the paper's experiments (pinch, six-fold pinch, disc rotation, the pinch at raised
forces, and the pinch with a cause the paper names taken away) under every named
reading of docs/model.md - `literal_analytic` (the
paper as printed, its own analytic moment arms: the reference), `literal_mujoco` (the
same with this project's MJCF tendons) and one alternative at a time - and evaluates
every finding of mjfinger.study.findings with its margin. Then it searches the `estimate`
parameters within their ranges for the findings that no setting satisfies together
(conflicts) and calibrates them with leave-one-finding-out cross-validation. Nothing
in the output is written by hand; `--json` prints the machine-readable form.
"""

from __future__ import annotations

import itertools
import json
import sys
import time
from pathlib import Path

import numpy as np

from mjfinger import __version__
from mjfinger.config.experiment import load_experiment
from mjfinger.core.errors import UserError
from mjfinger.core.params import load_defaults, parse_sets, plain_int, plain_seed
from mjfinger.output.plots import finish_figure, pyplot, wrap_title
from mjfinger.study import docgen, grading
from mjfinger.study.findings import FINDINGS, UNSCORED
from mjfinger.study.processes import check_jobs, usable_cores
from mjfinger.study.scoring import ANALYTIC, NEG_ZERO, count_held, evaluate, evaluate_all, held, margin_of, sample_settings, score_of

REFERENCE = "literal_analytic"
DEFAULT = "literal_mujoco"

# name: (overrides on top of the reference, what changes). Each is a reading of
# docs/model.md, where the paper's sentence is quoted and the alternatives argued.
READINGS: dict[str, tuple[dict[str, str], str]] = {
    "literal_analytic": (ANALYTIC, "the paper as printed: eqs. (4a)-(4k) moment arms, (13b), (14), (15); the reference"),
    "literal_mujoco": ({}, "the same with this project's MJCF spatial tendons (the defaults of `mjfinger run`)"),
    "gamma_vertical": ({**ANALYTIC, "hand.palm_elevation_reference": "vertical"},
                       "gamma as the nomenclature defines it, from the vertical plane (elevation 40 deg for 50)"),
    "abducted": ({**ANALYTIC, "trajectory.mp_add_deg": "-20"}, "'completely abducted' read as MP at -20 deg (pinch)"),
    "movement_90ms": ({**ANALYTIC, "trajectory.move_end_s": "0.14"}, "the rapid pinch in 90 ms (Cole & Abbs) instead of 150 ms"),
    "pad_palmar_2_5mm": ({**ANALYTIC, "model.pad.palmar_offset_mm": "2.5"}, "the pulp centre 2.5 mm palmar of the bone axis instead of 3.5 mm"),
    "pad_normal": ({**ANALYTIC, "load.direction": "pad_normal"}, "the pinch force square to the distal pulp instead of vertical"),
    "eps_initial": ({**ANALYTIC, "model.epsilon_reading": "initial"}, "eps of eq. (13b) from the trial's first posture"),
    "eps_flipped": ({**ANALYTIC, "model.epsilon_reading": "flipped"}, "eps of eq. (13b) with its sign reversed"),
    "eps_band_es": ({**ANALYTIC, "model.epsilon_reading": "band_es"}, "eps = E_band - E_ES (E_TE not added a second time)"),
    "hood_ideal": ({**ANALYTIC, "model.hood_excursion": "ideal"}, "lateral bands move with ES (no min in 4j-4k)"),
    "lu_fixed": ({**ANALYTIC, "model.lu_origin": "fixed"}, "no -E_FDP term in eq. (4i): the LU origin fixed to the hand"),
    "lu_tension": ({**ANALYTIC, "model.lu_fdp_tension": "true"}, "F_FDP >= F_LU imposed, under which eq. (4i) is physical"),
    "network": ({**ANALYTIC, "model.force_transmission": "network"}, "each element acts only at the joints it crosses"),
    "measured_analytic": ({**ANALYTIC, "model.moment_arm_data": "measured"},
                          "FDS/FDP moment arms on the measured means (Ketchum et al. 1978) where measured, Table 2 elsewhere"),
    "measured_mujoco": ({"model.moment_arm_data": "measured"},
                        "the same with the MJCF routes refitted to them (models/index_finger_measured.xml)"),
    "evidence_analytic": ({**ANALYTIC, "model.moment_arm_data": "evidence"},
                          "every tendon x joint pair from the best reachable source: a measurement (Ketchum et al. 1978), "
                          "then MyoHand (a model), then Table 2 (docs/moment_arms.md)"),
    "evidence_mujoco": ({"model.moment_arm_data": "evidence"},
                        "the same with the MJCF routes refitted to them (models/index_finger_evidence.xml)"),
    "disc_tangential_reversed": ({**ANALYTIC, "load.tangential_N": "-0.5"},
                                 "the disc's tangential force on the pad along the pad's travel (a disc that drives the "
                                 "finger, which restrains it) instead of against it"),
    "paper_solver": ({**ANALYTIC, "solver.method": "paper_slsqp"},
                     "the paper's own computation: the bilinear problem solved locally (SLSQP) frame after frame from the "
                     "initial alphas 0.67 / 0.333 / 0.33, each frame from the previous one's solution"),
}
def calibrate(settings: list[tuple[dict[str, str], dict]]) -> dict:
    """The best setting on all findings (in-sample) and leave-one-finding-out: for each
    finding, the best setting chosen on the others, tested on it (held-out)."""
    keys = [f.key for f in FINDINGS]
    best_ov, best = max(settings, key=lambda s: score_of(s[1]))
    held_out, per = 0, {}
    for k in keys:
        others = [x for x in keys if x != k]
        ov, r = max(settings, key=lambda s: score_of(s[1], others))
        ok = held(r[k])
        held_out += ok
        per[k] = ok
    return {"overrides": best_ov, "result": best, "in_sample": count_held(best), "held_out": held_out, "held_out_per_finding": per}


CONFLICT_REASONS = {
    frozenset({"es_large_elastic", "rb_equals_ub"}):
        "ES from the elasticity needs a large K (eq. 14d), but RB = UB needs K (eps_RB - eps_UB) = 0, and Table 2 gives "
        "the bands different PIP coefficients, so eps_RB != eps_UB at every flexed posture",
    frozenset({"fds_silent", "joint_forces_6_9n"}):
        "a silent FDS leaves FDP as the only extrinsic flexor; the 6-9 N joint forces need several newtons of flexor tension",
    frozenset({"strong_fds_intrinsics", "strong_fds_first"}):
        "in the six-fold pinch FDS and the intrinsics are recruited by the same MP demand; no setting separates their onsets",
}


MIN_SUPPORT = 3  # a finding must hold in this many settings before its never-together is evidence


def conflicts(settings: list[tuple[str, dict]], *, min_support: int = MIN_SUPPORT) -> list[dict]:
    """Pairs of findings that each hold in at least `min_support` settings of the search
    but never together (a conflict found by search; rarer pairs say too little)."""
    keys = [f.key for f in FINDINGS]
    family = {f.key: "disc" if f.experiment == "disc" else "pinch" for f in FINDINGS}
    out = []
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            if family[a] != family[b]:
                continue  # the disc's load and the pinch's are set independently: never-together is chance there
            held_a = [n for n, r in settings if held(r[a])]
            held_b = [n for n, r in settings if held(r[b])]
            both = [n for n, r in settings if held(r[a]) and held(r[b])]
            if len(held_a) >= min_support and len(held_b) >= min_support and not both:
                reason = CONFLICT_REASONS.get(frozenset({a, b}),
                                              f"{a} holds in {len(held_a)} and {b} in {len(held_b)} of the "
                                              f"{len(settings)} settings searched (readings and calibration samples), never both")
                out.append({"findings": [a, b], "reason": reason, "evidence": "search", "settings": len(settings)})
    return out


# ----------------------------------------------------------------------------
# The report
# ----------------------------------------------------------------------------
def _md(text: str) -> str:
    """A table cell: '|' would end it."""
    return str(text).replace("|", "\\|")


def _status(reading: dict) -> str:
    """A reading's status as the doc prints it: a pinned quantity named as such."""
    return reading["status"] + (" (pinned at a bound)" if reading.get("pinned") else "")


def _cell(r) -> str:
    if r[0] is None:
        return "solve failed"
    v = r[0]
    if v.pinned:
        return "untestable (pinned)"
    return v.status if v.status == "untestable" else f"{v.status} ({100 * v.margin:+.0f}%)"


def margin_figure(results: dict[str, dict], path: Path) -> None:
    """finding x reading, coloured by the relative margin (clipped to +-100%)."""
    plt = pyplot()

    names = list(results)
    M = np.array([[np.clip(margin_of(results[n][f.key]), -1, 1) for n in names] for f in FINDINGS])
    fig, ax = plt.subplots(figsize=(max(6.0, 2.5 + 0.55 * len(names)), 1.2 + 0.32 * len(FINDINGS)))
    im = ax.imshow(M, cmap="RdYlGn", vmin=-1, vmax=1, aspect="auto")
    for i in range(len(FINDINGS)):
        for j in range(len(names)):
            ok = held(results[names[j]][FINDINGS[i].key])
            ax.text(j, i, "✓" if ok else "·", ha="center", va="center", fontsize=8, color="k")
    ax.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=8)
    ax.set_yticks(range(len(FINDINGS)), [f.key for f in FINDINGS], fontsize=8)
    ax.set_title(wrap_title("findings x readings: relative margin to the criterion (green holds, red fails)", fig, 9),
                 fontsize=9)
    fig.colorbar(im, ax=ax, fraction=0.03, pad=0.02, label="margin (clipped to +-100%)")
    finish_figure(fig, Path(path))


FULL_SAMPLES, QUICK_SAMPLES = 64, 20  # uncertainty samples of the full and the quick study


def _rescored(ov: dict[str, str], cache: dict, log, label: str) -> dict:
    """Every finding under the overrides ov (cached by ov); a change the run refuses is
    every finding's (None, why)."""
    key = tuple(sorted(ov.items()))
    if key not in cache:
        log(f"scorecard: {label} ...")
        try:
            cache[key] = evaluate(ov)
        except UserError as exc:  # a change the run refuses: reported as such
            cache[key] = {k.key: (None, str(exc)) for k in FINDINGS}
    return cache[key]


def _counterfactual(f, reading: str, extra: dict[str, str], cache: dict, log) -> tuple[dict | None, list[dict]]:
    """(the counterfactual, every one tried): the finding re-scored under each of its
    changes (grading.COUNTERFACTUALS) in turn on top of the reading where it fails, up to
    the first that makes it hold; the counterfactual is that one, or the first tried when
    none holds (None when the finding has none)."""
    tried = []
    for change, what in grading.COUNTERFACTUALS.get(f.key, []):
        v, _ = _rescored({**READINGS[reading][0], **extra, **change}, cache, log,
                         f"counterfactual {change} on '{reading}'")[f.key]
        tried.append({"set": change, "what": what, "reading": reading, "holds": v is not None and v.holds,
                      "status": "solve failed (infeasible under the change)" if v is None else v.status,
                      "margin": None if v is None else float(v.margin),
                      "margin_text": "" if v is None else NEG_ZERO.sub(r"\1", v.margin_text())})
        if tried[-1]["holds"]:
            return tried[-1], tried
    return (tried[0] if tried else None), tried


def _search(f, reading: str, extra: dict[str, str], cache: dict, log) -> dict:
    """A suspected cause searched: the finding re-scored under each of
    grading.SEARCH_CHANGES alone and in every pair (those the run refuses skipped) on the
    reading where it fails; the names of those under which it holds."""
    names = list(grading.SEARCH_CHANGES)
    combos = [(n,) for n in names] + list(itertools.combinations(names, 2))
    holding, refused, tried = [], 0, 0
    for combo in combos:
        change = {k: v for n in combo for k, v in grading.SEARCH_CHANGES[n].items()}
        if len(combo) == 2 and len(change) < sum(len(grading.SEARCH_CHANGES[n]) for n in combo):
            continue  # two values of one key: not a pair
        tried += 1
        v, why = _rescored({**READINGS[reading][0], **extra, **change}, cache, log, f"search {' + '.join(combo)}")[f.key]
        refused += v is None and "--set" in why
        if v is not None and v.holds:
            holding.append(" + ".join(combo))
    return {"reading": reading, "changes": len(names), "combinations": tried, "refused": refused,
            "holds_under": holding}


def build(*, quick: bool = False, samples: int | None = None, seed: int = 0, figure: Path | None = None,
          overrides: dict[str, str] | None = None, jobs: int = 1,
          log=lambda s: print(s, file=sys.stderr, flush=True)) -> tuple[str, dict]:
    """(docs/reproduction.md text, the JSON report). quick: the two literal readings, the
    paper's solver and QUICK_SAMPLES uncertainty samples (CI), no search for suspected
    causes; the full study runs every reading, FULL_SAMPLES and the search. overrides (`--set`): applied on top of every reading and sample. jobs:
    processes for the readings and samples (the report is the same for any number)."""
    t0 = time.perf_counter()
    extra = dict(overrides or {})
    names = [REFERENCE, DEFAULT, "paper_solver"] if quick else list(READINGS)
    search = not quick  # a suspected cause is searched for in the full study
    n_samples = samples if samples is not None else (QUICK_SAMPLES if quick else FULL_SAMPLES)
    ranges, drawn = sample_settings(n_samples, seed, extra)
    answers = evaluate_all([({**READINGS[n][0], **extra}, n in (REFERENCE, "paper_solver")) for n in names]
                           + [(ov, False) for ov in drawn],
                           [f"reading '{n}'" for n in names] + [f"uncertainty sample {i + 1}/{n_samples}" for i in range(n_samples)],
                           jobs, log)
    results: dict[str, dict] = {}
    kept: dict[str, dict] = {}  # the frames of the reference and of the paper's solver: the cost gap
    for name, (result, frames, error, refused) in zip(names, answers):
        if result is None:  # a reading that cannot run: the user's change (exit 2) or a bug (exit 1)
            raise (UserError if refused else RuntimeError)(f"scorecard: reading '{name}': {error}")
        results[name], kept[name] = result, frames or {}
    found = []
    for i, (ov, (result, _, error, _refused)) in enumerate(zip(drawn, answers[len(names):])):
        if result is None:  # an unsolvable corner of the ranges: recorded, not fatal
            log(f"scorecard: sample {i + 1} failed ({error})")
        else:
            found.append((ov, result))
    calib = calibrate([(ov, r) for ov, r in found]) if found else None
    settings = [(n, results[n]) for n in names] + [(f"sample{i}", r) for i, (_, r) in enumerate(found)]
    conf = conflicts(settings)
    if calib is not None:
        results["calibrated"] = calib["result"]
    report = {
        "default_reading": DEFAULT,
        "reference_reading": REFERENCE,
        "mjfinger_version": __version__,
        "readings": {n: READINGS[n][1] for n in names} | ({"calibrated": "the estimate parameters fitted to the findings "
                                                          "(below)"} if calib else {}),
        "findings": [],
        "unscored": [{"paper": q, "why": why} for q, why in UNSCORED],
        "calibration": None if calib is None else {
            "method": f"random search, {len(found)} settings of the {len(ranges)} estimate parameters uniformly within their "
                      f"ranges (seed {seed}) on the reference reading; score = findings held, ties by summed margins; "
                      "held-out = leave-one-finding-out (each finding tested at the setting chosen on the others)",
            "parameters": {k: float(calib["overrides"][k]) for k in ranges},
            "ranges": {k: list(v) for k, v in ranges.items()},
            "in_sample": calib["in_sample"], "held_out": calib["held_out"], "of": len(FINDINGS),
            "held_out_per_finding": calib["held_out_per_finding"],
        },
        "conflicts": conf,
        "seconds": None,
    }
    keys = [f.key for f in FINDINGS]
    robust = grading.robustness([r for _, r in found], keys, held)
    cf_cache: dict[tuple, dict] = {}
    failing: set[str] = set()
    for f in FINDINGS:
        entry = {"id": f.key, "experiment": f.experiment, "paper": f.paper, "criterion": f.criterion, "reason": f.reason,
                 "mechanism": "", "readings": {}, "robustness": {**robust[f.key], "reading": REFERENCE}, "grade": {}}
        for n, res in results.items():
            v, mech = res[f.key]
            status = "untestable" if v is None else v.status  # a failed solve tests nothing
            entry["readings"][n] = {"value": "solve failed" if v is None else NEG_ZERO.sub(r"\1", v.text),
                                    "margin": None if v is None else float(v.margin),
                                    "margin_text": "" if v is None else NEG_ZERO.sub(r"\1", v.margin_text()),
                                    "holds": held(res[f.key]), "status": status,
                                    **({"pinned": v.pinned} if v is not None and v.pinned else {})}
            if n in (REFERENCE, DEFAULT) and mech and not entry["mechanism"]:
                entry["mechanism"] = f"({n}) {mech}"  # the reference's when it fails there, else the default's
        for n in (REFERENCE, DEFAULT):
            e = entry["readings"][n]
            entry["grade"][n] = grading.grade(e["holds"], e["status"], robust[f.key]["p_holds"])
        fails_in = [n for n in (REFERENCE, DEFAULT) if not entry["readings"][n]["holds"]]
        if fails_in:
            failing.add(f.key)
            entry["cause"] = next((c["id"] for c in grading.CAUSES if f.key in c["findings"]), f.key)
            entry["counterfactual"], tried = _counterfactual(f, fails_in[0], extra, cf_cache, log)
            cf = entry["counterfactual"]
            entry["cause_shown"] = cf is not None and cf["holds"]
            entry["counterfactuals_tried"] = tried
            if not entry["cause_shown"] and search:
                entry["search"] = _search(f, fails_in[0], extra, cf_cache, log)
            first = entry["readings"][fails_in[0]]
            base = entry["mechanism"] or first.get("pinned") or (
                "tested on no frame: " + first["margin_text"] if first["status"] == "untestable" else first["margin_text"])
            if cf is not None:
                outcome = ("holds" if cf["holds"] else cf["status"] if cf["status"].startswith("solve failed")
                           else "still " + cf["status"])
                base = (base.rstrip(". ") + f". Counterfactual ({cf['what']}, `--set "
                        f"{' '.join(f'{k}={v}' for k, v in cf['set'].items())}` on {cf['reading']}): {outcome}"
                        + (f" ({cf['margin_text']})" if cf["margin_text"] else "") + ".")
            entry["mechanism"] = base
        report["findings"].append(entry)
    report["causes"] = grading.causes_of(failing)
    report["literal_choices"] = grading.literal_choices()
    report["headline"] = {n: {g: sum(e["grade"][n] == g for e in report["findings"])
                              for g in ("robust", "knife_edge", "untestable", "fails")} for n in (REFERENCE, DEFAULT)}
    report["overrides"] = extra
    if "paper_solver" in results:
        report["paper_solver"] = grading.solver_gap(kept[REFERENCE], kept["paper_solver"])
    report["seconds"] = round(time.perf_counter() - t0, 1)
    if figure is not None:
        margin_figure(results, figure)
    return markdown(report, results, figure), report


def headline_text(report: dict) -> str:
    """The graded counts of the two literal readings, and of the failing findings how many
    have their cause shown (a re-scored counterfactual holds) and how many only suspected."""
    n_f = len(report["findings"])
    parts = []
    for n in (REFERENCE, DEFAULT):
        h = report["headline"][n]
        parts.append(f"under `{n}`: **{h['robust']} robust passes**, {h['knife_edge']} knife-edge passes, "
                     f"{h['untestable']} untestable, {h['fails']} failures")
    failing = [e for e in report["findings"] if "cause_shown" in e]
    shown = [e["id"] for e in failing if e["cause_shown"]]
    return (f"Of {n_f} findings, " + "; ".join(parts) + f". Of the {len(failing)} findings that fail under either, "
            f"**{len(shown)} have their cause shown** (a counterfactual, re-scored, makes them hold: {', '.join(shown)}) "
            f"and {len(failing) - len(shown)} only suspected; they fall into {len(report['causes'])} causes (below).")


def _evidence_flips(results: dict) -> list[str]:
    """The findings whose verdict differs between Table 2 and the evidence model (MJCF
    routes both, `literal_mujoco` / `evidence_mujoco`), each with the mechanism the finding
    computes under the reading where it fails (its numbers)."""
    a, b = DEFAULT, "evidence_mujoco"
    if a not in results or b not in results:
        return []
    flips = [f for f in FINDINGS if held(results[a][f.key]) != held(results[b][f.key])]
    L = ["", "## The evidence model beside Table 2", "",
         f"`{b}` (every tendon x joint pair from a measurement, then MyoHand, then Table 2; docs/moment_arms.md) against "
         f"`{a}`: {count_held(results[b])} of {len(FINDINGS)} findings hold against {count_held(results[a])}; "
         f"{len(flips)} change verdict" + (":" if flips else "."), ""]
    for f in flips:
        fails_under = a if held(results[b][f.key]) else b
        said = "; ".join(f"`{n}`: {results[n][f.key][0].text}" for n in (a, b) if results[n][f.key][0] is not None)
        mech = results[fails_under][f.key][1]
        L.append(f"- **{f.key}**: {_cell(results[a][f.key])} -> {_cell(results[b][f.key])}. {said}"
                 + (f". Why it fails under `{fails_under}`: {mech}" if mech else ""))
    return L


def _suspected_lines(report: dict) -> list[str]:
    """docs/reproduction.md's section on the suspected causes: for each failing finding
    whose counterfactuals do not make it hold, what was tried and what the search found."""
    suspected = [e for e in report["findings"] if "cause_shown" in e and not e["cause_shown"]]
    if not suspected:
        return []
    L = ["", "## Suspected causes: what was tried", "",
         "A cause is shown only where a counterfactual, re-scored, makes its finding hold. For each finding whose "
         "counterfactuals do not, the changes tried (mjfinger/study/grading.py COUNTERFACTUALS) and, in the full "
         "study, a search: the finding re-scored under each of the study's single changes and every pair of them "
         "(grading.SEARCH_CHANGES), with the combinations under which it holds. A combination that holds but "
         "does not test the stated cause points at another mechanism; it does not show this one.", ""]
    for e in suspected:
        tried = "; ".join(f"{t['what']} ({t['status']}{', ' + t['margin_text'] if t['margin_text'] else ''})"
                          for t in e["counterfactuals_tried"]) or "no counterfactual named"
        line = f"- **{e['id']}** (cause {e['cause']}): tried {tried}."
        sr = e.get("search")
        if sr is not None:
            hold = sr["holds_under"]
            line += (f" Search on {sr['reading']}: {sr['combinations']} combinations of {sr['changes']} changes"
                     + (f" ({sr['refused']} refused by the run)" if sr["refused"] else "") + "; "
                     + (f"it holds under {len(hold)}: {', '.join(hold[:8])}{' ...' if len(hold) > 8 else ''}."
                        if hold else "it holds under none."))
        L.append(line)
    return L


def markdown(report: dict, results: dict, figure: Path | None) -> str:
    """docs/reproduction.md's markdown from the study's report and per-reading results (build); `figure`: the margins
    figure to link, or None."""
    names = list(results)
    n_f = len(FINDINGS)
    L = [
        "# Reproduction study",
        "",
        "Generated by `python -m mjfinger.scorecard --write`; do not edit by hand. The JSON form:",
        "`python -m mjfinger.scorecard --json`.",
        "",
        f"Each of the paper's checkable statements ({n_f} findings, quoted verbatim from its Results and Discussion;",
        "reference numerals and italics dropped) is a criterion on a run (mjfinger/study/findings.py). Every verdict comes",
        "with its margin: the signed distance of the binding condition to its threshold, relative to the threshold",
        "(+ holds, - fails). `literal_analytic` is the paper as printed with its own analytic moment arms, the",
        "reference; `literal_mujoco` is the same with this project's MJCF tendons, the model `mjfinger run` uses by",
        "default. Every other reading changes one interpretation of the reference (docs/model.md quotes the paper",
        "and argues each).",
        "",
        "## The two literal readings",
        "",
        f"| finding | paper | criterion | {REFERENCE} | {DEFAULT} |",
        "|---|---|---|---|---|",
    ]
    for f, e in zip(FINDINGS, report["findings"]):
        a, b = e["readings"][REFERENCE], e["readings"][DEFAULT]
        L.append(f"| **{f.key}** ({f.experiment}) | \"{_md(f.paper)}\" | {_md(f.criterion)} | {_md(a['value'])}; "
                 f"**{_status(a)}** ({_md(a['margin_text'])}) | {_md(b['value'])}; "
                 f"**{_status(b)}** ({_md(b['margin_text'])}) |")
    L += ["", headline_text(report), "",
          "A pass is *robust* when the finding holds in at least "
          f"{100 * grading.ROBUST_P:.0f}% of the uncertainty samples (p_holds, the `estimate` parameters drawn within "
          f"their ranges on `{REFERENCE}`), else a *knife edge*; *untestable* counts the findings whose condition was "
          "tested on no frame or whose quantity sits at a bound of the optimisation (pinned).", "",
          "| finding | p_holds | grade under " + REFERENCE + " | grade under " + DEFAULT + " |", "|---|---|---|---|"]
    for e in report["findings"]:
        ph = e["robustness"]["p_holds"]
        L.append(f"| {e['id']} | {'-' if ph is None else f'{ph:.2f}'} ({e['robustness']['samples']}) | "
                 f"{e['grade'][REFERENCE]} | {e['grade'][DEFAULT]} |")
    L += ["", "## Why the failing findings fail", "",
          "One sentence per finding that fails under a literal reading, naming what decides it, with the number that shows "
          "it, and the counterfactual: one change that tests the mechanism, re-scored on the reading where it fails.", ""]
    for f, e in zip(FINDINGS, report["findings"]):
        fails = [n for n in (REFERENCE, DEFAULT) if not e["readings"][n]["holds"]]
        if fails:
            mech = e["mechanism"] or "the margin above is the whole story: " + e["readings"][fails[0]]["margin_text"]
            shown = "cause shown" if e.get("cause_shown") else "cause suspected"
            L.append(f"- **{f.key}** (does not hold under {', '.join(fails)}; {shown}): {mech}")
    L += _suspected_lines(report)
    L += ["", f"## Causes: {len(report['causes'])} behind the failing findings", "",
          "The failing findings grouped by what produces them (mjfinger/study/grading.py); a finding alone in its group "
          "has no shared cause identified.", ""]
    for c in report["causes"]:
        L.append(f"- **{c['id']}** ({len(c['findings'])}: {', '.join(c['findings'])}): {c['text']}")
    ps = report.get("paper_solver")
    if ps:
        L += ["", "## The paper's own solver beside the global optimum", "",
              "The reading `paper_solver` solves the paper's bilinear problem locally (SLSQP), frame after frame from the "
              "initial alphas, as the paper's text implies; its verdicts are in the table below. Its cost (eq. 17) beside "
              "the global optimum of the same problem, frame by frame:", "",
              "| experiment | frames | largest relative gap | median gap | alpha_UI / alpha_LE where carried (global, paper solver) |",
              "|---|---|---|---|---|"]
        for name, g in ps["experiments"].items():
            if g is None:
                L.append(f"| {name} | - | solve failed | | |")
                continue
            al = g["alphas_median_where_carried"]
            fmt = lambda v: "-" if v is None else f"{v:.3f}"
            L.append(f"| {name} | {g['frames']} | {g['cost_gap_relative_max']:.2g} | {g['cost_gap_relative_median']:.2g} | "
                     f"{fmt(al['UI']['global'])}, {fmt(al['UI']['paper_solver'])} / {fmt(al['LE']['global'])}, "
                     f"{fmt(al['LE']['paper_solver'])} |")
        L += ["", ps["note"] + "."]
    L += ["", "## Choices the literal reading makes where the paper prints nothing", ""]
    for c in report["literal_choices"]:
        alt = f"; alternative: {c['alternative']}" if c.get("alternative") else ""
        L.append(f"- {c['choice']}: `{c['key']}` = {_md(str(c['value']))} {c['unit']}{alt}")
    L += ["", "## Readings side by side", "", "Cells: verdict and relative margin of the binding condition.", ""]
    if figure is not None:
        L += [f"![finding x reading margins]({figure.name})", ""]
    L.append("| finding | " + " | ".join(names) + " |")
    L.append("|---|" + "---|" * len(names))
    for f in FINDINGS:
        L.append(f"| {f.key} | " + " | ".join(_cell(results[n][f.key]) for n in names) + " |")
    L.append("| **holds** | " + " | ".join(f"**{count_held(results[n])}/{n_f}**" for n in names) + " |")
    L += ["", "| reading | what changes |", "|---|---|"]
    for n, desc in report["readings"].items():
        L.append(f"| {n} | {desc} |")
    L += _evidence_flips(results)
    c = report["calibration"]
    if c:
        L += ["", "## Calibration, honestly counted", "", c["method"] + ".", "",
              f"- In-sample (all findings used to choose the setting): **{c['in_sample']} of {c['of']}**.",
              f"- Held out (leave one finding out): **{c['held_out']} of {c['of']}**. The held-out count is what the",
              "  calibrated model can be expected to predict; the in-sample count is optimistic.",
              "- The calibrated setting (reading `calibrated`, status `calibrated`, provenance: this fit):", "",
              "| parameter | calibrated | range |", "|---|---|---|"]
        for k, v in c["parameters"].items():
            L.append(f"| {k} | {v:.4g} | {c['ranges'][k][0]:g} - {c['ranges'][k][1]:g} |")
        L += ["", "Defaults are not changed by this fit (docs/model.md argues each default on its own)."]
    L += ["", "## Conflicts", "",
          f"Pairs of findings that each hold in at least {MIN_SUPPORT} settings of the search (the readings and the calibration",
          "samples) but never together. Found by search, not proved: a denser search could find a setting that satisfies",
          "both; a finding that holds in fewer settings is left out, its absence from a pair says too little. Pairs across",
          "the pinch and the disc are not searched: their loads are set independently. No pair was certified infeasible",
          "by the QP (adding findings as constraints): not done yet.", ""]
    if report["conflicts"]:
        for cf in report["conflicts"]:
            L.append(f"- **{cf['findings'][0]}** and **{cf['findings'][1]}**: {cf['reason']}")
    else:
        L.append("- none found")
    L += ["", "## Statements not scored", ""]
    for u in report["unscored"]:
        L.append(f"- \"{u['paper']}\" - {u['why']}.")
    L += [""]
    return "\n".join(L)



def readings_text() -> str:
    """docs/readings.md: every named reading of the study, with the parameters it sets
    (the one list: READINGS above), the model parameters that choose among readings, and
    where docs/model.md quotes the paper and argues each."""
    p = load_defaults()
    L = ["# Readings", "", "Generated by `python -m mjfinger.scorecard --readings --write` from the study's own list "
         "(mjfinger/study/scorecard.py); do not edit by hand.", "",
         "The paper as printed is the reference reading (`literal_analytic`). Every other reading changes one",
         "interpretation of it; docs/model.md (\"Readings the paper leaves open\") quotes the paper's words and argues",
         "each, and docs/reproduction.md scores the paper's findings under every reading.", "",
         "| reading | what it changes | parameters set (`--set`) |", "|---|---|---|"]
    for name, (ov, what) in READINGS.items():
        sets = ", ".join(f"`{k}={v}`" for k, v in ov.items()) or "(the defaults)"
        L.append(f"| `{name}` | {what} | {sets} |")
    L += ["", "## The parameters that choose a reading", "", "| parameter | choices | default | source |", "|---|---|---|---|"]
    for key in ("model.moment_arm_source", "model.moment_arm_data", "model.hood_excursion", "model.lu_origin", "model.epsilon_reading",
                "model.force_transmission", "model.lu_fdp_tension", "hand.palm_elevation_reference", "load.direction"):
        if key not in p:
            continue
        prm = p[key]
        choices = ", ".join(prm.choices) if prm.choices else "true, false"
        src = prm.source.replace("|", "/")
        L.append(f"| `{key}` | {choices} | `{p.value(key)}` | {src} |")
    return "\n".join(L) + "\n"


def main(argv=None) -> int:
    """`python -m mjfinger.scorecard [--write] [--json] [--quick] [--readings]`: the study
    on stdout (markdown, or --json), or written to docs/reproduction.md and its figure
    (--write: the full study only; a --quick or resized study never overwrites the doc);
    --readings: docs/readings.md (mjfinger.study.docgen)."""
    ap = docgen.parser("python -m mjfinger.scorecard", __doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help=f"the two literal readings, paper_solver and {QUICK_SAMPLES} uncertainty samples "
                    "(a few minutes); printed, never written over the doc")
    ap.add_argument("--samples", type=plain_int, help=f"uncertainty (and calibration) samples (default {FULL_SAMPLES}; "
                    f"{QUICK_SAMPLES} with --quick)")
    ap.add_argument("--set", action="append", metavar="KEY=VALUE", help="re-score with this parameter or reading set on "
                    "top of every reading and sample (repeatable); printed, never written over the doc")
    ap.add_argument("--seed", type=plain_seed, default=0, help="seed of the calibration search (default 0)")
    ap.add_argument("--jobs", type=plain_int, default=None, help="processes for the readings and the uncertainty samples "
                    "(default: the usable cores; the report is the same for any number)")
    ap.add_argument("--json", action="store_true", help="print the JSON report on stdout instead of the markdown")
    ap.add_argument("--readings", action="store_true", help="docs/readings.md (the list of readings) instead of the study")
    probe = _peek(ap, argv)
    if probe is not None and probe.readings:
        return docgen.run(argv, ap, "docs/readings.md", "python -m mjfinger.scorecard --readings --write",
                          lambda args, figure_dir: readings_text())

    def refuse(args):
        if args.quick or (args.samples is not None and args.samples != FULL_SAMPLES) or args.seed != 0 or args.json or args.set:
            return (f"--write: docs/reproduction.md is the full study (every reading, {FULL_SAMPLES} uncertainty samples, "
                    "seed 0, no --set); --quick, --samples, --seed, --set and --json print instead")
        return None

    def build_doc(args, figure_dir):
        if args.jobs is None:
            args.jobs = usable_cores()
        check_jobs(args.jobs)
        if args.samples is not None and args.samples < 1:
            raise UserError(f"--samples {args.samples}: expected a positive number of uncertainty samples (the "
                            "robustness and the calibration need at least one)")
        figure = None if figure_dir is None else figure_dir / "reproduction.png"
        overrides = parse_sets(args.set)
        if overrides:
            load_experiment("pinch", overrides)  # a key or value the run refuses: one error line, before the study
        text, report = build(quick=args.quick, samples=args.samples, seed=args.seed, figure=figure, overrides=overrides,
                             jobs=args.jobs)
        return json.dumps(report, indent=1, default=float) if args.json else text

    return docgen.run(argv, ap, "docs/reproduction.md", "python -m mjfinger.scorecard --write", build_doc,
                      refuse_write=refuse)


def _peek(ap, argv):
    """The parsed arguments, or None when they do not parse (docgen.run then says why)."""
    try:
        return ap.parse_args(argv)
    except Exception:  # a UserError from the parser: reported by docgen.run
        return None


if __name__ == "__main__":
    sys.exit(main())
