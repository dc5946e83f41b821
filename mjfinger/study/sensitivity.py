"""Generates docs/sensitivity.md (and docs/sensitivity.png) from a batch folder.

    python -m mjfinger.sensitivity BATCH_DIR [--out docs/sensitivity.md]

A `mode = "sobol"` or `"morris"` batch gets a global analysis with SALib (Sobol' S1 and
ST with confidence intervals, or Morris mu*/sigma), per parameter and per output (peak
tendon forces and the findings' margins). Other batches get the quick screen below.

Which parameter moves which result, and by how much: for every swept parameter and
every output of cases.csv (peak tendon forces, finding verdicts), the Spearman rank
correlation across the cases and, for the findings, the rate at which the finding
holds in the lower and upper half of the parameter's range. The honest answer to
"does the conclusion depend on the value we guessed?".
"""

from __future__ import annotations

import csv
import math
import re
import sys
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from mjfinger import TENDONS
from mjfinger.config.experiment import EXPERIMENTS_DIR
from mjfinger.core.errors import UserError
from mjfinger.core.params import load_defaults, plain_float, read_toml
from mjfinger.io.outdir import read_json
from mjfinger.output.plots import finish_figure, pyplot
from mjfinger.study import docgen


def load_cases(batch_dir: Path, *, only_ok: bool = True):
    """(batch.json, the cases.csv rows in case order): only the cases that finished ok,
    or every case (a Sobol or Morris analysis needs them all, in the sampled order; a
    failed one makes it refuse, never silently drop)."""
    batch_dir = Path(batch_dir)
    if not (batch_dir / "cases.csv").exists() or not (batch_dir / "batch.json").exists():
        raise UserError(f"{batch_dir}: no cases.csv/batch.json; expected a folder written by `mjfinger batch`")
    plan = read_json(batch_dir / "batch.json", "batch.json", writer="mjfinger batch")
    keys = plan.get("keys")
    if not isinstance(keys, list) or not all(isinstance(k, str) for k in keys) or not isinstance(plan.get("cases"), list):
        raise UserError(f"{batch_dir / 'batch.json'}: no list of swept keys and cases; expected the batch.json of "
                        "`mjfinger batch`")
    try:
        with open(batch_dir / "cases.csv", newline="") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            header = reader.fieldnames or []
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise UserError(f"{batch_dir / 'cases.csv'}: unreadable ({exc}); rerun the batch into the same folder") from None
    needed = ["case", "status", *keys, *(f"peak_F_{t}_N" for t in TENDONS)]
    missing = [c for c in needed if c not in header]
    if missing:
        raise UserError(f"{batch_dir / 'cases.csv'}: no column {missing[0]!r}; expected the cases.csv of `mjfinger batch`")
    short = next((i for i, r in enumerate(rows) if None in r.values() or None in r), None)
    if short is not None:
        raise UserError(f"{batch_dir / 'cases.csv'}: line {short + 2} has {'fewer' if None in rows[short].values() else 'more'} "
                        "cells than the header; the file is damaged - rerun the batch into the same folder")
    words = [k for k in keys if any(plain_float(str(c[k])) is None for c in plan["cases"] if isinstance(c, dict) and k in c)]
    if words:  # a batch over words or lists (load.direction, alpha_bounds): no damage, nothing to correlate
        raise UserError(f"{batch_dir}: the swept key {words[0]} takes values that are not numbers (batch.json cases); "
                        "a sensitivity analysis needs numeric swept keys - sweep a number, or read cases.csv by group")
    for i, r in enumerate(rows):  # the numbers an analysis reads, checked here (never a ValueError later)
        if r["status"] != "ok":
            continue
        for c in [*keys, *(f"peak_F_{t}_N" for t in TENDONS)]:
            v = plain_float(r[c])
            why = ("is not a number" if v is None else "is not finite" if not math.isfinite(v)
                   else "is a push (a tendon only pulls)" if c.startswith("peak_F_") and v < 0
                   else _outside_domain(c, v) if c in keys else None)
            if why:
                raise UserError(f"{batch_dir / 'cases.csv'}: line {i + 2}, column {c!r}: {r[c]!r} {why}; the "
                                "file is damaged - rerun the batch into the same folder")
    return plan, [r for r in rows if r["status"] == "ok"] if only_ok else rows


def _outside_domain(key: str, value: float) -> str | None:
    """Why a swept value cannot be one a batch ran (outside the key's physical domain), or None."""
    defaults = load_defaults()
    domain = defaults.domain_of(key) if key in defaults else None
    if domain is None:
        return None
    lo, hi = domain
    return None if lo <= value <= hi else f"is outside {key}'s physical domain [{lo:g}, {hi:g}]"


def analyse(plan: dict, rows: list[dict]) -> dict:
    """The rank-correlation screen of a batch: Spearman's rho (keys, outputs) of every swept key against every output (peak
    tendon forces [N], finding verdicts), and each finding's hold rate in the lower and upper half of each key's range."""
    keys = plan["keys"]
    X = {k: np.array([float(r[k]) for r in rows]) for k in keys}
    outputs = {f"peak_F_{t}_N": np.array([float(r[f"peak_F_{t}_N"]) for r in rows]) for t in TENDONS}
    findings = sorted(c for c in (rows[0].keys() if rows else []) if c.startswith("finding_"))
    for f in findings:
        outputs[f] = np.array([float(r[f]) if r[f] != "" else np.nan for r in rows])
    rho = np.zeros((len(keys), len(outputs)))
    for i, k in enumerate(keys):
        for j, (_name, y) in enumerate(outputs.items()):
            ok = np.isfinite(y)
            if np.ptp(X[k][ok]) == 0 or np.ptp(y[ok]) == 0:
                rho[i, j] = 0.0
            else:
                rho[i, j] = spearmanr(X[k][ok], y[ok]).statistic
    halves = {}
    for k in keys:
        med = np.median(X[k])
        lo, hi = X[k] <= med, X[k] > med
        halves[k] = {f: (float(np.nanmean(outputs[f][lo])) if lo.any() else np.nan,
                         float(np.nanmean(outputs[f][hi])) if hi.any() else np.nan) for f in findings}
    return {"keys": keys, "outputs": list(outputs), "rho": rho, "halves": halves, "findings": findings, "n": len(rows),
            "X": X, "Y": outputs}


def outputs_of(rows: list[dict]) -> dict[str, np.ndarray]:
    """The analysed outputs: peak tendon forces and the findings' margins."""
    out = {f"peak_F_{t}_N": np.array([float(r[f"peak_F_{t}_N"]) for r in rows]) for t in TENDONS}
    for c in sorted(c for c in rows[0] if c.startswith("margin_")):
        out[c] = np.array([float(r[c]) if r[c] not in ("", "inf", "-inf") else np.nan for r in rows])
    return out


def salib_analyse(plan: dict, rows: list[dict], *, seed: int = 0) -> dict:
    """Sobol (S1, ST with bootstrap 95% confidence intervals) or Morris (mu*, sigma and
    mu*'s confidence interval) indices of every output, per parameter."""
    try:
        from SALib.analyze import morris as morris_analyze
        from SALib.analyze import sobol as sobol_analyze
    except ImportError:
        raise UserError("a sobol or morris batch is analysed with SALib: pip install 'mjfinger[sensitivity]' (bash "
                        "install.sh --all installs it)") from None

    keys = plan["keys"]
    bad = [r["case"] for r in rows if r["status"] != "ok"]
    if bad:
        raise UserError(f"{len(bad)} case(s) did not finish ok (first: {bad[0]}): a {plan['mode']} analysis needs every "
                        "sampled case; rerun the batch to resume, or narrow the ranges")
    problem = {"num_vars": len(keys), "names": keys, "bounds": [plan["ranges"][k] for k in keys]}
    boot_seed = seed + 1  # SALib seeds its bootstrap only `if seed:` - a seed of 0 would leave it unseeded
    X = np.array([[float(r[k]) for k in keys] for r in rows])
    res = {"keys": keys, "n": len(rows), "mode": plan["mode"], "samples": plan.get("samples"), "outputs": {}}
    for name, y in outputs_of(rows).items():
        if not np.all(np.isfinite(y)) or np.ptp(y) == 0:
            res["outputs"][name] = None  # constant (or undefined) over the sample: no index to give
            continue
        if plan["mode"] == "sobol":
            s = sobol_analyze.analyze(problem, y, calc_second_order=False, num_resamples=200, conf_level=0.95,
                                      seed=boot_seed)
            res["outputs"][name] = {k: {"S1": float(s["S1"][i]), "S1_conf": float(s["S1_conf"][i]),
                                        "ST": float(s["ST"][i]), "ST_conf": float(s["ST_conf"][i])}
                                    for i, k in enumerate(keys)}
        else:
            s = morris_analyze.analyze(problem, X, y, num_resamples=200, conf_level=0.95, num_levels=4, seed=boot_seed)
            res["outputs"][name] = {k: {"mu_star": float(s["mu_star"][i]), "mu_star_conf": float(s["mu_star_conf"][i]),
                                        "sigma": float(s["sigma"][i])} for i, k in enumerate(keys)}
    return res


FIGURE = "sensitivity.png"


def salib_report(a: dict, plan: dict, figure: Path | None) -> str:
    """docs/sensitivity.md's text from a Sobol or Morris batch, and (if `figure` is given)
    its figure of total-order (or mu*) indices, parameter x output."""
    plt = pyplot()

    outs = [o for o, v in a["outputs"].items() if v is not None]
    sobol = a["mode"] == "sobol"
    idx = "ST" if sobol else "mu_star"
    M = np.array([[a["outputs"][o][k][idx] for o in outs] for k in a["keys"]])
    if not sobol:
        M = M / np.maximum(M.max(axis=0, keepdims=True), 1e-12)  # mu* relative to the output's largest
    fig, ax = plt.subplots(figsize=(max(8, 0.45 * len(outs)), max(3, 0.42 * len(a["keys"]) + 1.5)))
    im = ax.imshow(np.clip(M, 0, 1), cmap="viridis", vmin=0, vmax=1, aspect="auto")
    ax.set_yticks(range(len(a["keys"])), a["keys"], fontsize=7)
    ax.set_xticks(range(len(outs)), [o.replace("peak_F_", "").replace("_N", "").replace("margin_", "m:") for o in outs],
                  rotation=70, fontsize=7)
    fig.colorbar(im, ax=ax, label="total-order Sobol index ST" if sobol else "Morris mu* / largest mu* of the output")
    ax.set_title(f"{a['mode']} sensitivity: {a['n']} cases of {plan['target']} (seed {plan.get('seed', 0)})", fontsize=9)
    if figure is not None:
        finish_figure(fig, Path(figure))
    else:
        plt.close(fig)
    D = len(a["keys"])
    L = ["# Sensitivity of the results to unsourced parameters", "",
         f"Generated by `python -m mjfinger.sensitivity BATCH --write` from a `mjfinger batch` run of "
         f"`{Path(plan['sweep']).name}`",
         f"({a['n']} cases of `{plan['target']}`, mode {a['mode']}, seed {plan.get('seed', 0)}, SALib); do not edit by hand.",
         "Every `estimate`/`calibrated` parameter with a documented range that acts on the run was sampled within it.", ""]
    if sobol:
        L += [f"**Method.** Sobol' indices from Saltelli's scheme: N = {a['samples']} base samples x (D + 2) = {a['n']} runs "
              f"for D = {D} parameters. S1 is the share of an output's variance a parameter explains alone, ST the share",
              "it takes part in (with interactions); the intervals are 95% bootstrap intervals (200 resamples).", "",
              f"**Sample size.** The intervals shrink as 1/sqrt(N): at N = {a['samples']} they are listed beside every index;",
              "an index whose interval reaches 0 is not resolved by this sample, and a parameter is called influential",
              "only where ST minus its interval exceeds 0.05. Doubling N halves the variance of the estimates at twice the",
              "cost; the sweep file states N so that the study can be rerun larger.", "",
              f"![total-order indices]({FIGURE})", "",
              "## Influential parameters (ST - interval > 0.05)", "",
              "| output | parameter | S1 (95% CI) | ST (95% CI) |", "|---|---|---|---|"]
        rows = []
        for o in outs:
            for k in a["keys"]:
                v = a["outputs"][o][k]
                if v["ST"] - v["ST_conf"] > 0.05:
                    rows.append((o, -v["ST"], k, v))
        for o, _, k, v in sorted(rows):
            L.append(f"| {o} | {k} | {v['S1']:.2f} +- {v['S1_conf']:.2f} | {v['ST']:.2f} +- {v['ST_conf']:.2f} |")
        if not rows:
            L.append("| (none resolved at this sample size) | | | |")
        used = {k for _, _, k, _ in rows}
        quiet = [k for k in a["keys"] if k not in used]
        if quiet:
            L += ["", "Parameters influential for no output at this sample size (their ranges can be left wide): "
                  + ", ".join(f"`{k}`" for k in quiet) + "."]
    else:
        L += [f"**Method.** Morris elementary effects: {a['samples']} trajectories x (D + 1) = {a['n']} runs for D = {D},",
              "4 levels. mu* (mean absolute effect) ranks influence, sigma flags interaction or non-linearity; 95%",
              "bootstrap intervals on mu*. A screening method: it ranks, it does not apportion variance.", "",
              f"![relative mu*]({FIGURE})", "", "## Ranking per output (top 3 by mu*)", "",
              "| output | parameter | mu* (95% CI) | sigma |", "|---|---|---|---|"]
        for o in outs:
            top = sorted(a["keys"], key=lambda k: -a["outputs"][o][k]["mu_star"])[:3]
            for k in top:
                v = a["outputs"][o][k]
                L.append(f"| {o} | {k} | {v['mu_star']:.3g} +- {v['mu_star_conf']:.2g} | {v['sigma']:.3g} |")
    const = [o for o, v in a["outputs"].items() if v is None]
    if const:
        L += ["", "Outputs constant over the whole sample (no parameter moves them): " + ", ".join(const) + "."]
    L += ["", "Swept parameters and ranges:", ""]
    for k in a["keys"]:
        lo, hi = plan["ranges"][k]
        L.append(f"- `{k}`: {lo:g} .. {hi:g}")
    return "\n".join(L) + "\n"


def screen_report(a: dict, plan: dict, figure: Path | None) -> str:
    """The rank-correlation screen's text from a random or uncertainty batch, and (if
    `figure` is given) its figure of rank correlations."""
    plt = pyplot()

    noise = 1.0 / np.sqrt(max(a["n"] - 1, 1))  # sd of Spearman's rho under independence
    threshold = max(0.4, 3.0 * noise)
    fig, ax = plt.subplots(figsize=(max(8, 0.45 * len(a["outputs"])), max(3, 0.42 * len(a["keys"]) + 1.5)))
    im = ax.imshow(a["rho"], cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    ax.set_yticks(range(len(a["keys"])), a["keys"], fontsize=7)
    ax.set_xticks(range(len(a["outputs"])), [o.replace("peak_F_", "").replace("_N", "").replace("finding_", "f:") for o in a["outputs"]],
                  rotation=70, fontsize=7)
    fig.colorbar(im, ax=ax, label="Spearman rank correlation")
    ax.set_title(f"sensitivity: {a['n']} cases of {plan['target']} ({plan['mode']}, seed {plan.get('seed', 0)})", fontsize=9)
    if figure is not None:
        finish_figure(fig, Path(figure))
    else:
        plt.close(fig)
    lines = ["# Sensitivity of the results to unsourced parameters", "",
             f"Generated by `python -m mjfinger.sensitivity BATCH --write` from a `mjfinger batch` run of "
             f"`{Path(plan['sweep']).name}`",
             f"({a['n']} successful cases of `{plan['target']}`, mode {plan['mode']}, seed {plan.get('seed', 0)}); do not edit by hand.",
             "Every `estimate`/`calibrated` parameter with a documented range was sampled uniformly within it.", "",
             f"Noise: between a parameter and an output it does not affect, the rank correlation of {a['n']} cases has a",
             f"standard deviation of about 1/sqrt(n - 1) = {noise:.2f}; the table lists |rho| >= {threshold:.2f}",
             "(0.4, or three standard deviations if that is more), so chance accounts for almost none of it.", "",
             f"![rank correlations]({FIGURE})", "",
             f"## Strongest dependencies (|Spearman rho| >= {threshold:.2f})", "", "| parameter | output | rho |", "|---|---|---|"]
    pairs = [(abs(a["rho"][i, j]), a["keys"][i], a["outputs"][j], a["rho"][i, j])
             for i in range(len(a["keys"])) for j in range(len(a["outputs"])) if abs(a["rho"][i, j]) >= threshold]
    for _, k, o, r in sorted(pairs, reverse=True):
        lines.append(f"| {k} | {o} | {r:+.2f} |")
    if not pairs:
        lines.append("| (none) | | |")
    lines += ["", "## Does a finding depend on a guess?", "",
              "Rate at which each finding holds in the cases with the parameter in the lower / upper half of its range",
              "(a large difference means the verdict depends on that parameter).", "",
              "| finding | holds overall | most influential parameter | lower half | upper half |", "|---|---|---|---|---|"]
    for f in a["findings"]:
        y = a["Y"][f]
        best = max(a["keys"], key=lambda k: abs(a["halves"][k][f][0] - a["halves"][k][f][1])
                   if np.all(np.isfinite(a["halves"][k][f])) else -1)
        lo, hi = a["halves"][best][f]
        if np.nanmin(y) == np.nanmax(y):  # the same verdict in every case: no parameter moves it
            lines.append(f"| {f.replace('finding_', '')} | {100 * np.nanmean(y):.0f}% | (none: the verdict never changes) | | |")
            continue
        lines.append(f"| {f.replace('finding_', '')} | {100 * np.nanmean(y):.0f}% | {best} | {100 * lo:.0f}% | {100 * hi:.0f}% |")
    lines += ["", "Swept parameters and ranges:", ""]
    for k in a["keys"]:
        lines.append(f"- `{k}`: {a['X'][k].min():.4g} .. {a['X'][k].max():.4g}")
    return "\n".join(lines) + "\n"


DOC_SWEEP = "sweep_sobol.toml"  # docs/sensitivity.md is the analysis of this sweep at its own size


def main(argv=None) -> int:
    """`python -m mjfinger.sensitivity BATCH_DIR [--write] [--out FILE.md]`: the report of
    a batch on stdout, or written (with its figure) to FILE.md; docs/sensitivity.md (the
    default of --write) only from the full experiments/sweep_sobol.toml batch, run by the
    current code and data (mjfinger.study.docgen)."""
    ap = docgen.parser("python -m mjfinger.sensitivity", __doc__.splitlines()[0])
    ap.add_argument("batch_dir", help="a folder written by `mjfinger batch`")

    def load(args):
        plan, rows = load_cases(Path(args.batch_dir), only_ok=False)
        return plan, rows

    def refuse(args):
        if args.out:
            return None
        plan, _ = load(args)
        full = plan.get("sweep") and Path(plan["sweep"]).name == DOC_SWEEP
        sweep_n = read_toml(EXPERIMENTS_DIR / DOC_SWEEP, "sweep file")["sweep"]["samples"]
        if not full or plan.get("samples") != sweep_n:
            return (f"--write: docs/sensitivity.md is the analysis of the full experiments/{DOC_SWEEP} sweep "
                    f"(samples = {sweep_n}); {args.batch_dir} is another batch - give --out FILE.md for its report")
        if plan.get("inputs_sha256") != docgen.inputs_hash():
            return (f"--write: {args.batch_dir} was computed by other code or data than the current "
                    f"(batch.json inputs_sha256 {str(plan.get('inputs_sha256'))[:12]}); rerun `{docgen.SENSITIVITY_BATCH}` "
                    "into a new folder")
        return None

    def build(args, figure_dir):
        text = _report(args, None if figure_dir is None else figure_dir / FIGURE)
        if figure_dir is None:  # printed, not written: no figure exists to link
            text = re.sub(rf"!\[[^\]]*\]\({re.escape(FIGURE)}\)", f"(the figure {FIGURE} is drawn with --write)", text)
        return text

    def _report(args, figure):
        plan, rows = load(args)
        if plan.get("mode") in ("sobol", "morris"):
            return salib_report(salib_analyse(plan, rows), plan, figure)
        rows = [r for r in rows if r["status"] == "ok"]
        if len(rows) < 4:
            raise UserError(f"{args.batch_dir}: {len(rows)} successful cases; need at least 4 for a sensitivity report")
        return screen_report(analyse(plan, rows), plan, figure)

    return docgen.run(argv, ap, "docs/sensitivity.md", "python -m mjfinger.sensitivity results/sobol --write", build,
                      refuse_write=refuse)


if __name__ == "__main__":
    sys.exit(main())
