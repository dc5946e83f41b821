"""Sweep throughput, measured the way users run sweeps: `mjfinger batch` as a command,
lean outputs, N cases on 1 and 2 processes, so that start-up, the process pool and
scheduling are counted. Prints cases per second and per core, and the ratio to one
process in the same run, and saves them as benchmarks/sweep-<date>.json.

    python benchmarks/bench_sweep.py [--cases 200]
"""

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(cases: int, jobs: int, tmp: Path, outputs: str, reactions: bool = True) -> float:
    sweep = tmp / f"s_{jobs}_{outputs}_{reactions}.toml"
    scales = ", ".join(f"{1 + 0.01 * k:.2f}" for k in range(cases))
    sweep.write_text(f'[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\noutputs = "{outputs}"\n'
                     f'[grid]\n"load.force_scale" = [{scales}]\n[set]\n"output.reactions" = {str(reactions).lower()}\n')
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "mjfinger", "batch", str(sweep), "--out", str(tmp / f"b_{jobs}_{outputs}_{reactions}"),
                    "--jobs", str(jobs)], check=True, capture_output=True)
    return time.perf_counter() - t0


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=200)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        print(f"mjfinger batch, {args.cases} pinch cases (801 frames each), wall clock including start-up")
        base = None
        rows = []
        for outputs, reactions in (("full", True), ("summary", True), ("summary", False)):
            for jobs in (1, 2):
                t = run(args.cases, jobs, tmp, outputs, reactions)
                rate = args.cases / t
                base = base or rate
                rows.append({"outputs": outputs, "reactions": reactions, "jobs": jobs, "wall_s": t, "cases_per_s": rate,
                             "cases_per_s_per_core": rate / jobs, "ms_per_case_per_core": 1e3 * jobs / rate,
                             "vs_first_row": rate / base})
                print(f"  outputs={outputs:<8} reactions={str(reactions):<5} jobs={jobs}: {t:6.1f} s, {rate:5.1f} cases/s, "
                      f"{rate / jobs:5.1f} per core, {rate / base:4.2f}x the first row")
    out = Path(__file__).parent / f"sweep-{datetime.date.today().isoformat()}.json"
    out.write_text(json.dumps({"command": f"python benchmarks/bench_sweep.py --cases {args.cases}", "cases": args.cases,
                               "frames_per_case": 801, "rows": rows,
                               "machine": {"python": platform.python_version(), "cores": os.cpu_count()},
                               "note": "wall clock of `mjfinger batch` as a command, start-up included"}, indent=1) + "\n")
    print(f"wrote {out}")
