"""`mjfinger bench --json` runs to the end and prints its JSON, as a user runs it (a
smoke test: tests never judge a timing, only that every figure is there and finite)."""

import json
import math
import subprocess
import sys


def test_bench_json_prints_every_figure_and_the_open_loop_divergence_as_a_figure():
    p = subprocess.run([sys.executable, "-m", "mjfinger", "bench", "--json"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    # docs/interface.md item 7's keys, and the open-loop figures of item 15
    for key in ("frames", "id_frames_per_s", "so_osqp_frames_per_s", "so_slsqp_frames_per_s", "pipeline_frames_per_s",
                "replay_realtime_factor", "ratio_osqp_vs_slsqp", "replay_open_loop_rollout_realtime_factor",
                "replay_open_loop_muscles_realtime_factor"):
        assert math.isfinite(r[key]) and r[key] > 0, key
    assert r["frames"] == 801
    # open loop the pinch is unstable (growth ~200/s, docs/forward_validation.md): where the
    # whole pinch replay leaves every posture is reported, inside the trial, not raised
    assert "open_loop_diverges_s" in r and "open_loop_muscles_diverges_s" in r
    assert r["open_loop_diverges_s"] is None or r["open_loop_timed_s"] < r["open_loop_diverges_s"] <= 0.4
    assert r["osqp_failed"] == 0 and r["slsqp_failed"] == 0
    # each criterion beside the paper's, on the same frames, by the solver the table gives it
    from mjfinger.dynamics.criteria import CRITERIA

    assert set(r["so_cost_solvers"]) == set(CRITERIA)
    for name in CRITERIA:
        assert math.isfinite(r[f"so_cost_{name}_frames_per_s"]) and r[f"so_cost_{name}_failed"] == 0, name
    assert r["so_cost_paper_vs_paper_speed"] == 1.0


def test_compare_reports_each_timing_as_a_speed_ratio():
    """`mjfinger bench --compare OLD.json`: rates compare now/old, times old/now, so a
    ratio below 1 is always a slowdown; counts and flags are not timings."""
    from mjfinger.study.bench import compare, compare_text

    old = {"id_frames_per_s": 20000.0, "capability_direction_ms": 2.0, "frames": 801, "slsqp_failed": 0,
           "replay_realtime_factor": 1.0, "gone_frames_per_s": 5.0}
    now = {"id_frames_per_s": 10000.0, "capability_direction_ms": 1.0, "frames": 801, "slsqp_failed": 0,
           "replay_realtime_factor": 2.0}
    rows = {k: r for k, _, _, r in compare(now, old)}
    assert rows == {"id_frames_per_s": 0.5, "capability_direction_ms": 2.0, "replay_realtime_factor": 2.0}
    assert "SLOWER" in compare_text(compare(now, old), "old.json").splitlines()[1]
