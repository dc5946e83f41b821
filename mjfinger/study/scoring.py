"""The study's evaluation: every finding's experiments run under one setting (the pinch,
the six-fold pinch, the disc, the force sweep and the pinch's contrast runs), their
verdicts, the uncertainty samples, and the batch engine's pool that runs many settings.
mjfinger.study.scorecard builds the report from these."""

from __future__ import annotations

import re

import numpy as np

from mjfinger.config.effects import ineffective_reason
from mjfinger.config.experiment import load_experiment
from mjfinger.core.errors import UserError
from mjfinger.core.status import SOLVED
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.study.findings import FINDINGS, phase_masks, study_columns
from mjfinger.study.processes import map_processes
from mjfinger.study.stated_causes import CONTRASTS
from mjfinger.study.verdicts import Verdict

NEG_ZERO = re.compile(r"-(0\.0+)(?!\d)")
ANALYTIC = {"model.moment_arm_source": "analytic"}
EXPERIMENTS = ("pinch", "pinch-strong", "disc", "force-sweep", "pinch-contrast")
FORCE_STEPS = tuple(float(x) for x in np.arange(1.0, 6.01, 0.5))  # the six-fold pinch reached in 0.5x steps
PINCH_ONLY = ("trajectory.", "load.stiffness", "load.damping", "load.direction", "load.target")


_KEYS: dict[str, set[str]] = {}


def _for(experiment: str, overrides: dict[str, str]) -> dict[str, str]:
    """The overrides that apply to an experiment: the pinch's trajectory and plate do not
    exist in the disc rotation, nor the disc's load in the pinch."""
    if experiment not in _KEYS:
        _KEYS[experiment] = set(load_experiment(experiment).params.keys())
    keys = _KEYS[experiment]
    return {k: v for k, v in overrides.items() if k in keys and not (experiment == "disc" and k.startswith(PINCH_ONLY))}


def _solved(res) -> bool:
    return all(s in SOLVED for s in res.status)


def _unsolved(name: str, res) -> str:
    """Why an experiment's run is not solved: how many frames, from when, with which status."""
    status = np.asarray(res.status)
    bad = np.flatnonzero(~np.isin(status, list(SOLVED)))
    t = np.asarray(res.kin.t)
    kinds = ", ".join(sorted(set(status[bad].tolist())))
    gloss = "; 'overload': the muscles cannot meet the joint moments within their strength" if "overload" in kinds else ""
    return (f"{len(bad)} of {len(status)} frames of the {name} experiment could not be solved, the first at t = "
            f"{t[bad[0]]:.3f} s (status {kinds}{gloss})")


def run_experiments(overrides: dict[str, str], why: dict[str, str] | None = None) -> dict[str, dict | None]:
    """Frames of every experiment under `overrides` (None where a frame was not solved;
    why, when given: experiment -> the reason, for those)."""
    out: dict[str, dict | None] = {}
    for name in [n for n in ("pinch", "pinch-strong", "disc") if n in {f.experiment for f in FINDINGS}]:
        res = run_pipeline(load_experiment(name, _for(name, overrides)))
        out[name] = study_columns(res) if _solved(res) else None
        if out[name] is None and why is not None:
            why[name] = _unsolved(name, res)
    if "pinch-contrast" in {f.experiment for f in FINDINGS}:
        out["pinch-contrast"] = _contrasts(out["pinch"], overrides)
    fds, intr, ok = [], [], True
    for s in FORCE_STEPS:
        res = run_pipeline(load_experiment("pinch", {**_for("pinch", overrides), "load.force_scale": repr(s)}))
        if not _solved(res):
            ok = False
            break
        fr = study_columns(res)
        m = phase_masks(fr)["static"]
        fds.append(float(np.mean(fr["F_FDS_N"][m])))
        intr.append(max(float(np.mean(fr[f"F_{t}_N"][m])) for t in ("RI", "UI", "LU")))
    out["force-sweep"] = {"scale": np.array(FORCE_STEPS), "FDS": np.array(fds), "intrinsic": np.array(intr)} if ok else None
    return out


def _contrasts(base: dict | None, overrides: dict[str, str]) -> dict | None:
    """The pinch beside its contrast runs (stated_causes.CONTRASTS), None if one is not solved."""
    if base is None:
        return None
    out = {"base": base}
    for name, (_, extra, free_dofs) in CONTRASTS.items():
        res = run_pipeline(load_experiment("pinch", {**_for("pinch", overrides), **extra}), free_dofs=free_dofs)
        if not _solved(res):
            return None
        out[name] = study_columns(res)
    return out


def evaluate(overrides: dict[str, str], frames_out: dict | None = None) -> dict[str, tuple[Verdict | None, str]]:
    """Every finding under `overrides`: (verdict or None if the solve failed, mechanism
    text). frames_out: filled with the experiments' frames (run_experiments)."""
    why: dict[str, str] = {}
    frames = run_experiments(overrides, why)
    if frames_out is not None:
        frames_out.update(frames)
    out = {}
    for f in FINDINGS:
        fr = frames[f.experiment]
        if fr is None:
            out[f.key] = (None, why.get(f.experiment, "some frames of the experiment could not be solved"))
            continue
        v = f.check(fr)
        mech = f.mechanism(fr) if (f.mechanism is not None and not v.holds) else ""
        out[f.key] = (v, NEG_ZERO.sub(r"\1", mech))
    return out


def held(r: tuple[Verdict | None, str]) -> bool:
    """Whether a finding's result (verdict or None, mechanism) holds: it has a verdict, and the verdict holds."""
    return r[0] is not None and r[0].holds


def margin_of(r) -> float:
    """The relative margin of a finding's result (verdict, mechanism); -inf where the solve failed (no verdict)."""
    return float("-inf") if r[0] is None else r[0].margin


def count_held(result: dict, keys=None) -> int:
    """How many findings hold in `result` (finding key -> (verdict, mechanism)), of `keys` or of all."""
    return sum(held(result[f.key]) for f in FINDINGS if keys is None or f.key in keys)


def score_of(result: dict, keys=None) -> tuple[int, float]:
    """(findings held, sum of margins clipped to [-1, 1]): the count decides, margins break ties."""
    keys = keys or [f.key for f in FINDINGS]
    return count_held(result, keys), float(sum(np.clip(margin_of(result[k]), -1, 1) for k in keys))


# ----------------------------------------------------------------------------
# Calibration and conflicts: a search over the estimate parameters
# ----------------------------------------------------------------------------
def estimate_ranges() -> dict[str, tuple[float, float]]:
    """The `estimate` parameters with a range that act on the reference reading."""
    out = {}
    for name in ("pinch", "disc"):
        params = load_experiment(name, ANALYTIC).params
        for k in params.keys():
            p = params[k]
            if (p.status == "estimate" and p.range is not None and isinstance(p.value, float)
                    and not k.startswith("solver.") and not k.endswith("dt_s") and p.sweep  # numerics and options: not physiology
                    and ineffective_reason(k, "analytic", params.value("model.muscles"), "mot", params) is None):
                if name == "disc" and k.startswith(PINCH_ONLY):
                    continue
                if name == "pinch" or k not in out:
                    out[k] = (float(p.range[0]), float(p.range[1]))
    return dict(sorted(out.items()))


def sample_settings(samples: int, seed: int, extra: dict[str, str] | None = None
                    ) -> tuple[dict[str, tuple[float, float]], list[dict[str, str]]]:
    """Random settings of the estimate parameters within their ranges (on the reference
    reading, with `extra` on top): (the ranges, [overrides])."""
    ranges = {k: v for k, v in estimate_ranges().items() if k not in (extra or {})}
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(samples):
        ov = {**ANALYTIC, **(extra or {})}
        for k, (lo, hi) in ranges.items():
            ov[k] = repr(float(lo + (hi - lo) * rng.random()))
        out.append(ov)
    return ranges, out


def _evaluate_one(overrides: dict[str, str], keep_frames: bool) -> tuple[dict | None, dict | None, str, bool]:
    """evaluate() where a pool worker can run it: (result, the frames if asked, '', False)
    or (None, None, what went wrong, whether it was a UserError - a change the run
    refuses - rather than a numerical or internal failure)."""
    frames: dict | None = {} if keep_frames else None
    try:
        return evaluate(overrides, frames), frames, "", False
    except UserError as exc:
        return None, None, str(exc), True
    except Exception as exc:  # an unsolvable corner of the ranges (a sample), or a bug (a reading: re-raised)
        return None, None, f"{type(exc).__name__}: {exc}", False


def evaluate_all(items: list[tuple[dict[str, str], bool]], labels: list[str], jobs: int, log) -> list[tuple]:
    """_evaluate_one(overrides, keep_frames) for every item, on `jobs` processes of the
    batch engine's pool (mjfinger.study.processes; in this process for 1), in the items'
    order whatever the order they finish in: the study is the same for any jobs."""
    out: list[tuple | None] = [None] * len(items)
    if jobs == 1:
        for k, item in enumerate(items):
            log(f"scorecard: {labels[k]} ...")
            out[k] = _evaluate_one(*item)
        return out

    def done(k: int, answer: tuple) -> None:
        out[k] = answer
        log(f"scorecard: {labels[k]} done ({sum(x is not None for x in out)}/{len(items)})")

    log(f"scorecard: {len(items)} settings on {jobs} processes ...")
    map_processes(_evaluate_one, items, jobs, done)
    return out
