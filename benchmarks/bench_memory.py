"""Peak memory of a run against its number of frames: streamed (as `mjfinger run`
writes) and, as the baseline in the same run, joined in memory first (run_pipeline).

Each measurement is a fresh Python process (peak resident set size, ru_maxrss), the
built-in pinch held for longer and longer (2 kHz, video off). Prints a table and the
growth per 10,000 frames of each mode between the two longest runs (figures read at
most mjfinger.output.plots.PLOT_MAX_POINTS frames, so below 20,000 frames they grow too, up
to a fixed cap); saves the JSON beside this file.

    python benchmarks/bench_memory.py [--durations 2,10,40]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from report import dated_json  # benchmarks/report.py: where each benchmark's JSON goes

CHILD = r"""
import resource, sys, json
from pathlib import Path
from mjfinger.dynamics.pipeline import iter_pipeline, run_pipeline
from mjfinger.config.experiment import load_experiment
from mjfinger.output.results import write_results
mode, duration, out = sys.argv[1], sys.argv[2], Path(sys.argv[3])
exp = load_experiment("pinch", {"trajectory.duration_s": duration})
res = iter_pipeline(exp) if mode == "streamed" else run_pipeline(exp)
s = write_results(res, out, video=False)
print(json.dumps({"frames": s["trajectory"]["frames"], "peak_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "failed": s["solver"]["failed_frames"]}))
"""


def measure(mode: str, duration: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        p = subprocess.run([sys.executable, "-c", CHILD, mode, str(duration), str(Path(tmp) / "run")],
                           capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise SystemExit(f"bench_memory: {mode} run of {duration} s failed:\n{p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--durations", default="2,10,40", help="pinch durations in s, comma-separated")
    args = ap.parse_args()
    durations = [float(x) for x in args.durations.split(",")]
    rows = []
    for mode in ("streamed", "in memory"):
        for d in durations:
            r = measure(mode, d)
            rows.append({"mode": mode, "duration_s": d, **r})
            print(f"  {mode:9s} {r['frames']:8d} frames  peak {r['peak_MB']:8.1f} MB", file=sys.stderr, flush=True)
    print(f"{'mode':10s} {'frames':>8s} {'peak MB':>9s}")
    for r in rows:
        print(f"{r['mode']:10s} {r['frames']:8d} {r['peak_MB']:9.1f}")
    slopes = {}
    for mode in ("streamed", "in memory"):
        rs = [r for r in rows if r["mode"] == mode]
        a, b = rs[-2], rs[-1]  # the two longest: past the figures' fixed cap of points
        slopes[mode] = (b["peak_MB"] - a["peak_MB"]) / max(b["frames"] - a["frames"], 1) * 1e4
        print(f"growth, {mode}: {slopes[mode]:.2f} MB per 10,000 frames ({a['frames']} to {b['frames']} frames)")
    ratio = slopes["in memory"] / slopes["streamed"] if slopes["streamed"] > 0 else float("inf")
    print(f"streaming grows {ratio:.1f}x less than the in-memory baseline")
    out = dated_json("memory")
    out.write_text(json.dumps({"rows": rows, "MB_per_10k_frames": slopes, "chunk_frames": 4096,
                               "note": "peak RSS of a fresh process; the trajectory itself (t, q, v, a: 104 bytes "
                                       "a frame) stays in memory in both modes"}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
