"""Run `mjfinger bench` and save its JSON as benchmarks/results-<date>.json."""

from mjfinger.core.blas import hold_blas_to_one_thread

hold_blas_to_one_thread()  # as the mjfinger command does, before numpy loads

import json
import sys

from report import dated_json  # benchmarks/report.py: where each benchmark's JSON goes

from mjfinger.study.bench import main_text, run_bench

if __name__ == "__main__":
    r = run_bench(log=lambda s: print(s, file=sys.stderr))
    print(main_text(r))
    out = dated_json("results")
    out.write_text(json.dumps(r, indent=1) + "\n")
    print(f"wrote {out}")
