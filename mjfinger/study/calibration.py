"""The physiological preset calibrated on the validation's measurements, honestly: every
candidate of mjfinger.config.presets (the physical settings with each combination of the
choices) is scored on every comparison; the in-sample choice is the candidate that agrees
with the most measurements (ties: the smaller summed |log(model / measured)|, then the
candidates' order); and each measurement is also predicted by the candidate chosen
without it (leave one out), so its held-out verdict is one the choice never saw.

A comparison whose verdict and value are the same under every candidate is one no
ingredient of the preset can move; the report names those, with the comparison's own
mechanism text.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from mjfinger.config import presets
from mjfinger.study.validation_columns import COLUMNS, Comparison


@dataclasses.dataclass
class Calibration:
    """The calibration's outcome: the candidates' settings, the scored comparisons' verdicts
    per candidate, the in-sample choice (its index and agreements), and per comparison the
    candidate chosen without it and its verdict there (held out)."""

    candidates: list[dict[str, str]]
    verdicts: dict[str, list[bool]]  # comparison id -> per candidate
    distance: dict[str, list[float]]  # |log(model / measured)| per candidate (inf where no ratio)
    chosen: int
    held_out: dict[str, tuple[int, bool]]  # comparison id -> (candidate chosen without it, its verdict there)
    unmoved: list[str]  # comparisons no candidate changes

    @property
    def in_sample(self) -> int:
        """Comparisons the in-sample choice agrees with."""
        return sum(v[self.chosen] for v in self.verdicts.values())

    @property
    def held_out_agreeing(self) -> int:
        """Comparisons that agree with the candidate chosen without them."""
        return sum(ok for _, ok in self.held_out.values())

    def choices(self, k: int) -> dict[str, str]:
        """Candidate k's choices (the keys of CANDIDATE_CHOICES)."""
        return {key: self.candidates[k][key] for key in presets.CANDIDATE_CHOICES}


def _best(verdicts: dict[str, list[bool]], distance: dict[str, list[float]], ids: list[str], n: int) -> int:
    """The candidate agreeing with the most of `ids`; ties by the smaller summed distance, then order."""
    def key(k: int):
        return (sum(verdicts[i][k] for i in ids), -sum(min(distance[i][k], 1e6) for i in ids), -k)
    return max(range(n), key=key)


def calibrate(run: Callable[[tuple[str, ...]], list[Comparison]]) -> Calibration:
    """Score every candidate: run(column names) gives the comparisons under those columns
    (mjfinger.study.validation.comparisons), here the candidates registered as columns."""
    cands = presets.candidates()
    names = tuple(f"candidate{k}" for k in range(len(cands)))
    COLUMNS.update(zip(names, cands))
    try:
        comps = run(names)
    finally:
        for name in names:
            COLUMNS.pop(name, None)
    scored = [c for c in comps if any(c.holds[n] is not None for n in names)]
    verdicts = {c.id: [bool(c.holds[n]) for n in names] for c in scored}
    distance = {c.id: [abs(float(np.log(c.ratio[n]))) if c.ratio[n] else float("inf") for n in names] for c in scored}
    ids = list(verdicts)
    chosen = _best(verdicts, distance, ids, len(names))
    held = {}
    for i in ids:
        k = _best(verdicts, distance, [x for x in ids if x != i], len(names))
        held[i] = (k, verdicts[i][k])
    unmoved = [c.id for c in comps if len({c.model[n] for n in names}) == 1]
    return Calibration(cands, verdicts, distance, chosen, held, unmoved)


def check_the_preset(cal: Calibration) -> None:
    """Refuse (RuntimeError) a preset that is not the calibration's in-sample choice: the
    code's CHOSEN and the report must say the same."""
    got = cal.choices(cal.chosen)
    if got != presets.CHOSEN:
        raise RuntimeError(f"the calibration now chooses {got}, but mjfinger.config.presets.CHOSEN is {presets.CHOSEN}: "
                           "set CHOSEN to the calibration's choice and regenerate")


def report_lines(cal: Calibration, comps: list[Comparison]) -> list[str]:
    """docs/validation.md's section on the preset: the held-out headline, the in-sample count
    beside it, each comparison's held-out verdict and the candidate that predicted it, and
    the comparisons no ingredient moves."""
    by_id = {c.id: c for c in comps}
    n = len(cal.verdicts)
    fmt = lambda k: ", ".join(f"{key.split('.')[-1]} {v}" for key, v in cal.choices(k).items())
    L = ["## The physiological preset, held out", "",
         f"**Held out: {cal.held_out_agreeing} of {n} comparisons agree** when each is predicted by the preset chosen "
         f"without it; in sample (the preset chosen on all {n}, `model.preset = physiological`): {cal.in_sample} of {n}.",
         "",
         f"The preset is its physical settings, not fitted ("
         f"{', '.join(f'`{k} = {v}`' for k, v in presets.PHYSICAL.items())}), with the choice among "
         f"{len(cal.candidates)} candidates ({', '.join(f'{k}: ' + ' / '.join(v) for k, v in presets.CANDIDATE_CHOICES.items())}) "
         f"that agrees with the most measurements, ties broken by the summed |log(model / measured)| "
         f"(mjfinger/study/calibration.py). In sample it chose {fmt(cal.chosen)}. Its estimates (the curves' numbers) "
         "are not fitted: they keep their values and ranges (mjfinger/data/parameters.toml).", "",
         "| comparison | chosen without it | held-out verdict | in-sample verdict |", "|---|---|---|---|"]
    for i, (k, ok) in cal.held_out.items():
        L.append(f"| {i} | {fmt(k)} | {'**agrees**' if ok else 'disagrees'} | "
                 f"{'**agrees**' if cal.verdicts[i][cal.chosen] else 'disagrees'} |")
    if cal.unmoved:
        L += ["", "No ingredient of the preset moves these (the same value under every candidate):", ""]
        for i in cal.unmoved:
            why = by_id[i].mechanism.split(";")[0] if i in by_id and by_id[i].mechanism else "its value does not depend on them"
            L.append(f"- **{i}**: {why}")
    return L
