"""A long trial on one and on two workers (`mjfinger run --threads N`: on Linux processes
forked from the run, which compute the chunks and format their frames.csv rows; the
figures drawn by as many): the pipeline's chunks in-process, and the whole command with
its frames.csv, whose bytes must not change with the workers. Also the GIL probe (bare
mj_inverse on two threads), which says why threads would not do. Prints the times and
the speed-up measured in the same run and saves benchmarks/threads-<date>.json.

    python benchmarks/bench_threads.py [--seconds 50] [--repeat 3]
"""

from mjfinger.core.blas import blas_threads_setting, hold_blas_to_one_thread

hold_blas_to_one_thread()  # as the mjfinger command does, before numpy loads

import argparse
import datetime
import filecmp
import json
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
from report import dated_json  # benchmarks/report.py: where each benchmark's JSON goes

from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics import pipeline
from mjfinger.dynamics.pipeline import iter_pipeline
from mjfinger.study.processes import usable_cores

HERE = Path(__file__).resolve().parent


def gil_probe(n: int = 20000) -> float:
    """Speed-up of bare mj_inverse calls on two threads (separate MjData) over one: near 2
    if the bindings release the GIL during the call."""
    import concurrent.futures as cf

    from mjfinger.dynamics.analysis_model import build_analysis_finger

    exp = load_experiment("pinch")
    m = build_analysis_finger(exp.params, exp.trajectory.dt).model
    datas = [mujoco.MjData(m) for _ in range(2)]

    def loop(d):
        for _ in range(n):
            mujoco.mj_inverse(m, d)

    t0 = time.perf_counter()
    loop(datas[0])
    loop(datas[1])
    serial = time.perf_counter() - t0
    with cf.ThreadPoolExecutor(2) as pool:
        t0 = time.perf_counter()
        list(pool.map(loop, datas))
        both = time.perf_counter() - t0
    return serial / both


REPEAT = 3  # rounds, one and two workers alternating in each: this machine's speed drifts from minute to minute


def pipeline_pass(exp, threads: int) -> float:
    pipeline._MOTION_CACHE.clear()
    t0 = time.perf_counter()
    for _chunk in iter_pipeline(exp, threads=threads):
        pass
    return time.perf_counter() - t0


def command_pass(tmp: Path, seconds: float, threads: int) -> tuple[float, Path]:
    out = tmp / f"run{threads}"
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "mjfinger", "run", "pinch", "--set", f"trajectory.duration_s={seconds}",
                    "--out", str(out), "--no-video", "--threads", str(threads)], check=True, capture_output=True)
    return time.perf_counter() - t0, out


def alternating_best(fn, repeat: int = REPEAT) -> dict[int, float]:
    """Best seconds of fn(threads) for 1 and 2 workers over `repeat` rounds, the two
    alternating within each round (so both see the machine alike)."""
    best = {1: float("inf"), 2: float("inf")}
    for _ in range(repeat):
        for threads in (1, 2):
            best[threads] = min(best[threads], fn(threads))
    return best


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=50.0, help="trial length [s] at 0.5 ms frames (default 50: 100,001 frames)")
    ap.add_argument("--repeat", type=int, default=REPEAT, help=f"rounds, the best kept (default {REPEAT})")
    args = ap.parse_args()
    exp = load_experiment("pinch", {"trajectory.duration_s": repr(args.seconds)})
    n = len(exp.trajectory)
    print(f"bench_threads: the pinch held for {args.seconds:g} s, {n:,} frames, {usable_cores()} cores")
    probe = gil_probe()
    print(f"  bare mj_inverse, 2 threads vs 1: {probe:.2f}x")
    p = alternating_best(lambda k: pipeline_pass(exp, k), args.repeat)
    one, two = p[1], p[2]
    print(f"  pipeline (ID, moment arms, tendon forces, reactions): 1 worker {one:.2f} s, 2 workers {two:.2f} s, "
          f"{one / two:.2f}x")
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        c = alternating_best(lambda k: command_pass(tmp, args.seconds, k)[0], args.repeat)
        c1, c2 = c[1], c[2]
        o1, o2 = tmp / "run1", tmp / "run2"  # the last round's (its stage_seconds below)
        same = filecmp.cmp(o1 / "frames.csv", o2 / "frames.csv", shallow=False)
        stages = {t: json.loads((o / "summary.json").read_text())["solver"]["stage_seconds"] for t, o in ((1, o1), (2, o2))}
    print(f"  mjfinger run --no-video: 1 worker {c1:.1f} s, 2 workers {c2:.1f} s, {c1 / c2:.2f}x; frames.csv identical: {same}")
    result = {"date": datetime.date.today().isoformat(), "machine": platform.platform(), "cores": usable_cores(),
              "frames": n, "mujoco_version": mujoco.__version__, "blas_threads": blas_threads_setting(),
              "gil_probe_speedup_2_threads": probe,
              "pipeline_s": {"1": one, "2": two}, "pipeline_speedup_2_threads": one / two,
              "command_s": {"1": c1, "2": c2}, "command_speedup_2_threads": c1 / c2,
              "frames_csv_identical": bool(same), "stage_seconds": {str(k): v for k, v in stages.items()},
              "note": "workers are processes forked from the run (the pipeline's per-frame Python holds the GIL: "
                      "threads ran it at 0.97x on 2026-12-18); they compute the chunks and format their frames.csv "
                      "rows, and the figures are drawn by as many processes; the parent writes in order; times: best of "
                      f"{args.repeat} rounds, 1 and 2 workers alternating; stage_seconds: the last round's runs"}
    path = dated_json("threads")
    path.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {path}")
    if not same:
        sys.exit("frames.csv differs between 1 and 2 threads")

