"""Sweep throughput, measured the way users run sweeps: `mjfinger batch` as a command,
lean outputs, N cases on 1 and 2 processes, so that start-up, the process pool and
scheduling are counted; a sweep of loads (one model and motion: the inverse-dynamics
pass shared) and an uncertainty sweep (every case its own model); the marginal case and
the start-up. Prints cases per second and per core, and the ratio to one
process in the same run, and saves them as benchmarks/sweep-<date>.json.

    python benchmarks/bench_sweep.py [--cases 200] [--repeat 2] [--in-process-only]

It measures first a lean uncertainty case inside this process (as a batch worker runs it),
in passes of bare mj_inverse over the same frames timed after each case.
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from report import dated_json  # benchmarks/report.py: where each benchmark's JSON goes


def sweep_file(tmp: Path, kind: str, cases: int, outputs: str, reactions: bool) -> Path:
    """A sweep of `cases` pinch cases of 801 frames: 'load' (a grid of load scales: one model
    and motion, the inverse-dynamics pass shared) or 'uncertainty' (every estimate sampled
    but the frame interval: every case its own model)."""
    path = tmp / f"s_{kind}_{cases}_{outputs}_{reactions}.toml"
    head = f'[sweep]\ntarget = "pinch"\nfigures = false\noutputs = "{outputs}"\n'
    if kind == "load":
        scales = ", ".join(f"{1 + 0.01 * k:.2f}" for k in range(cases))
        body = f'mode = "grid"\n[grid]\n"load.force_scale" = [{scales}]\n'
    else:
        body = f'mode = "uncertainty"\nsamples = {cases}\nseed = 1\n'
    # the frame interval held at the pinch's 0.5 ms (uncertainty would sample it): 801 frames a case
    fixed = '"trajectory.dt_s" = 0.0005\n' if kind == "uncertainty" else ""
    path.write_text(head + body + f'[set]\n"output.reactions" = {str(reactions).lower()}\n' + fixed)
    return path


def run(tmp: Path, kind: str, cases: int, jobs: int, outputs: str, reactions: bool) -> float:
    sweep = sweep_file(tmp, kind, cases, outputs, reactions)
    out = Path(tempfile.mkdtemp(dir=tmp)) / f"b_{sweep.stem}_{jobs}"  # a fresh folder: a batch resumes into an old one
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "mjfinger", "batch", str(sweep), "--out", str(out), "--jobs", str(jobs)],
                   check=True, capture_output=True)
    return time.perf_counter() - t0


def time_to_first_case(tmp: Path) -> float:
    """Seconds from launching `mjfinger batch` to its line announcing the cases (imports,
    sweep plan, checks and the batch folder done; the first case starts next)."""
    sweep = sweep_file(tmp, "load", 1, "summary", False)
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "mjfinger", "batch", str(sweep), "--out", str(tmp / "b_first"), "--jobs", "1"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    seen = None
    for line in p.stderr:
        if seen is None and line.startswith("batch: ") and "to run" in line:
            seen = time.perf_counter() - t0
    if p.wait() != 0 or seen is None:
        raise SystemExit("bench_sweep: the one-case batch failed")
    return seen


def engine_pass(tmp: Path):
    """One pass of a C loop of bare mj_inverse over the pinch's 801 frames on its model, in
    this process (bench_peers.compiled_loop), or None without a compiler."""
    from bench_peers import compiled_loop

    from mjfinger.config.experiment import load_experiment
    from mjfinger.dynamics.analysis_model import build_analysis_finger
    from mjfinger.io.trajectory import euler_consistent_derivatives

    exp = load_experiment("pinch")
    kin = euler_consistent_derivatives(exp.trajectory)
    return compiled_loop(build_analysis_finger(exp.params, kin.h), kin, tmp)


def engine_floor(tmp: Path):
    """A function giving the ms of one pass of bare mj_inverse (engine_pass), best of 5: the
    machine's speed at that moment, so that a case's time reads in passes of the engine
    itself, measured beside it (this machine's speed drifts up to 2x within minutes). None
    without a compiler."""
    loop = engine_pass(tmp)
    if loop is None:
        return None

    def timed() -> float:
        best = float("inf")
        for _ in range(5):
            t0 = time.perf_counter()
            loop()
            best = min(best, time.perf_counter() - t0)
        return 1e3 * best

    return timed


def in_process(tmp: Path, cases: int, reactions: bool) -> dict | None:
    """A lean uncertainty case in this process (mjfinger.study.batch.run_case, as a batch's
    worker runs it: the model built, the motion, the forces, the findings, summary.json and
    findings.json written), each case followed by one pass of bare mj_inverse over the same
    801 frames (engine_pass): the medians of both and their ratio, the passes a case costs.
    None without a compiler."""
    import statistics
    import tomllib

    from mjfinger.study.batch import plan_cases, run_case

    loop = engine_pass(tmp)
    if loop is None:
        return None
    _, plan = plan_cases(tomllib.loads(sweep_file(tmp, "uncertainty", cases + 1, "summary", reactions).read_text()), "bench")
    run_case("pinch", plan[0], str(tmp / "warm"), False, False, "summary")  # the libraries built, the template compiled
    case_s, pass_s, engine_s, stage_s = [], [], [], []
    for i, overrides in enumerate(plan[1:]):
        t0 = time.perf_counter()
        rec = run_case("pinch", overrides, str(tmp / f"in_process_{reactions}_{i}"), False, False, "summary")
        t1 = time.perf_counter()
        loop()
        t2 = time.perf_counter()
        if rec["status"] != "ok":
            raise SystemExit(f"bench_sweep: case {i} in process: {rec['status']} {rec['error']}")
        case_s.append(t1 - t0)
        pass_s.append(t2 - t1)
        if i < 20:
            engine_s.append(engine_part(overrides))
            stage_s.append(case_stages(overrides, tmp / f"stages_{reactions}_{i}"))
    case_ms, pass_ms = 1e3 * statistics.median(case_s), 1e3 * statistics.median(pass_s)
    engine_ms = 1e3 * statistics.median(engine_s)
    stages_ms = {k: 1e3 * statistics.median(st[k] for st in stage_s) for k in stage_s[0]}
    return {"cases": cases, "ms_per_case": case_ms, "mean_ms_per_case": 1e3 * statistics.fmean(case_s),
            "cases_per_s_per_core": 1e3 / case_ms, "engine_pass_ms": pass_ms,
            "engine_passes_per_case": case_ms / pass_ms,
            "engine_passes_per_case_mean": statistics.fmean(case_s) / statistics.fmean(pass_s),
            "engine_passes_per_case_q1_q3": [float(x) for x in np.quantile(np.array(case_s) / np.array(pass_s), [0.25, 0.75])],
            "engine_part_ms": engine_ms, "engine_part_passes": engine_ms / pass_ms, "stages_ms": stages_ms,
            "stage_cases": len(stage_s)}


def case_stages(overrides: dict, out: Path) -> dict[str, float]:
    """Seconds of each stage of one lean case, run as run_case runs it but stage by stage:
    its parameters, its set-up (model, load, solvers), the motion (inverse dynamics and
    moment arms), the tendon forces, the rest of the chunk (reactions, muscle states,
    checks), the findings, and summary.json with findings.json written."""
    import json as json_

    from mjfinger.config.experiment import load_experiment
    from mjfinger.dynamics import pipeline
    from mjfinger.dynamics.run_result import join_chunks
    from mjfinger.output.results import write_results
    from mjfinger.study.findings import FINDINGS, study_columns

    pipeline._MOTION_CACHE.clear()  # (this very case ran just before: its motion must not be served)
    t = [time.perf_counter()]
    mark = lambda: t.append(time.perf_counter())
    exp = load_experiment("pinch", overrides)
    mark()
    run = pipeline._RunSetup(exp, (), False)
    mark()
    res = join_chunks([pipeline._chunk(run, 0, len(exp.trajectory), 0.0)])
    seconds = res.seconds
    mark()
    fr = study_columns(res)
    verdicts = {f.key: f.check(fr) for f in FINDINGS if f.experiment == exp.name}
    mark()
    write_results(res, out, force=True, video=False, figures=False, frames=False, in_claimed=True,
                  extra_files={"findings.json": json_.dumps({k: int(v.holds) for k, v in verdicts.items()}) + "\n"})
    mark()
    motion, forces = seconds.get("inverse_dynamics", 0.0), seconds.get("tendon_forces", 0.0)
    return {"parameters": t[1] - t[0], "set_up": t[2] - t[1], "motion_and_moment_arms": motion, "tendon_forces": forces,
            "rest_of_the_chunk": t[3] - t[2] - motion - forces, "findings": t[4] - t[3], "summary_written": t[5] - t[4]}


def engine_part(overrides: dict) -> float:
    """Seconds of the part of a case only the engine and the solver can do, on an already
    built case (its model, load and solver set up, untimed): the motion recorded at its
    distinct states (with the reactions' paths if the case has them) and the first solve of
    its tendon forces on its distinct frame problems - the floor under a case's time."""
    from mjfinger.config.experiment import load_experiment
    from mjfinger.dynamics.active_sets import ActiveSetTable
    from mjfinger.dynamics.inverse import record_motion
    from mjfinger.dynamics.pipeline import _RunSetup
    from mjfinger.dynamics.solvers import ForceSolver

    exp = load_experiment("pinch", overrides)
    run = _RunSetup(exp, (), False)
    kin, inv, _, W, eps, _, _ = run.solve(0, len(exp.trajectory), {})  # the frame problems (untimed)
    paths = run.reaction_solver if run.with_reactions else None
    t0 = time.perf_counter()
    record_motion(run.finger, kin, run.load, paths)
    t1 = time.perf_counter()
    ActiveSetTable.clear_shared()  # a first solve: every active set factorised
    solver = ForceSolver(exp.params, run.mech.in_roles())
    t2 = time.perf_counter()
    solver.solve_frames(W, inv.tau, eps)
    return (t1 - t0) + (time.perf_counter() - t2)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=2, help="runs of each batch, the best kept (default 2)")
    ap.add_argument("--in-process-only", action="store_true",
                    help="only the lean uncertainty case in this process (printed, no JSON written)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        inside = {}
        for reactions in (True, False):
            row = in_process(tmp, args.cases, reactions)
            if row is not None:
                inside[f"uncertainty_reactions_{'on' if reactions else 'off'}"] = row
                print(f"  in process, a lean uncertainty case, reactions {'on' if reactions else 'off'}: "
                      f"{row['ms_per_case']:.1f} ms, {row['engine_passes_per_case']:.2f} passes of bare mj_inverse "
                      f"({row['engine_pass_ms']:.1f} ms each, one after each case; quartiles "
                      f"{row['engine_passes_per_case_q1_q3'][0]:.2f}-{row['engine_passes_per_case_q1_q3'][1]:.2f}; mean "
                      f"{row['engine_passes_per_case_mean']:.2f}); of which the engine's part (the motion at the distinct "
                      f"states, the first solve) {row['engine_part_passes']:.2f}")
                print(f"    stages (ms, medians of {row['stage_cases']} cases): " + ", ".join(f"{k.replace('_', ' ')} {v:.2f}"
                                                                     for k, v in row["stages_ms"].items()))
        if args.in_process_only:
            raise SystemExit(0)
        print(f"mjfinger batch, {args.cases} pinch cases (801 frames each), wall clock including start-up")
        first = time_to_first_case(tmp)
        print(f"  start-up to the first case: {first:.2f} s")
        startup = run(tmp, "load", 1, 1, "summary", False)
        print(f"  start-up and one lean case: {startup:.2f} s")
        floor = engine_floor(tmp)
        base = None
        rows, marginal = [], {}
        for kind in ("load", "uncertainty"):
            for outputs, reactions in (("full", True), ("summary", True), ("summary", False)):
                for jobs in (1, 2):
                    marginal_row = outputs == "summary" and jobs == 1 and args.cases > 1
                    t, one = float("inf"), float("inf")
                    floor_ms = [floor()] if marginal_row and floor else []
                    for _ in range(args.repeat):  # best of: the machine's speed drifts; the N-case and 1-case runs alternate
                        t = min(t, run(tmp, kind, args.cases, jobs, outputs, reactions))
                        if marginal_row:
                            one = min(one, run(tmp, kind, 1, 1, outputs, reactions))
                    rate = args.cases / t
                    base = base or rate
                    rows.append({"sweep": kind, "outputs": outputs, "reactions": reactions, "jobs": jobs, "wall_s": t,
                                 "cases_per_s": rate, "cases_per_s_per_core": rate / jobs,
                                 "ms_per_case_per_core": 1e3 * jobs / rate, "vs_first_row": rate / base})
                    print(f"  {kind:<11} outputs={outputs:<8} reactions={str(reactions):<5} jobs={jobs}: {t:6.1f} s, "
                          f"{rate:5.1f} cases/s, {rate / jobs:5.1f} per core, {rate / base:4.2f}x the first row")
                    if marginal_row:  # the marginal case: start-up and the first case taken off
                        per = (t - one) / (args.cases - 1)
                        row = {"ms_per_case": 1e3 * per, "cases_per_s_per_core": 1.0 / per}
                        if floor_ms:  # the engine's own pass, timed just before and just after: the faster kept
                            floor_ms.append(floor())
                            row |= {"engine_pass_ms": min(floor_ms), "engine_passes_per_case": 1e3 * per / min(floor_ms)}
                        marginal[f"{kind}_reactions_{'on' if reactions else 'off'}"] = row
                        print(f"    marginal: {1e3 * per:.0f} ms a case, {1 / per:.1f} cases/s per core"
                              + (f", {row['engine_passes_per_case']:.1f} passes of bare mj_inverse ({row['engine_pass_ms']:.1f} "
                                 "ms each, timed beside it)" if floor_ms else ""))
    out = dated_json("sweep")
    command = f"python benchmarks/bench_sweep.py --cases {args.cases}" + (f" --repeat {args.repeat}" if args.repeat != 2 else "")
    out.write_text(json.dumps({"command": command, "cases": args.cases,
                               "repeat": args.repeat,
                               "frames_per_case": 801, "rows": rows, "startup_to_first_case_s": first, "startup_and_one_case_s": startup,
                               "marginal": marginal, "in_process": inside,
                               "machine": {"python": platform.python_version(), "cores": os.cpu_count()},
                               "note": "wall clock of `mjfinger batch` as a command, start-up included; 'load' sweeps "
                                       "share one inverse-dynamics pass per worker, 'uncertainty' sweeps give every "
                                       "case its own model; marginal = (N cases - 1 case) / (N - 1), one process; each time the best of "
                                       "`repeat` runs; engine_pass_ms: a C loop of bare mj_inverse over the same 801 "
                                       "frames, timed in the bench's process just before and after the marginal row; "
                                       "in_process: run_case of a lean uncertainty case in the bench's process, each case "
                                       "followed by one such pass, medians"},
                              indent=1) + "\n")
    print(f"wrote {out}")
