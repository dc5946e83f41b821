"""A run's forces beside the measured ranges (mjfinger.output.measured_ranges), by hand and
through a run."""

import json

import numpy as np

from mjfinger import TENDON_INDEX as T
from mjfinger.output.measured_ranges import MeasuredRanges, report_line


def _frames():
    """Six frames: two moving without load (FDP 2 and 3 N, FDS 0), two held with 2 N on the
    tip (FDP 5 N: 2.5 N/N; FDS 8 N: 4.0 N/N), one held with 0.2 N (under MIN_LOAD_N, FDP 9 N:
    not compared) and one unsolved (NaN, ignored)."""
    t = np.arange(6) * 0.01
    v = np.zeros((6, 4))
    v[:2, 0] = 1.0  # 57 deg/s: moving
    F = np.zeros((6, 11))
    F[0, T["FDP"]], F[1, T["FDP"]] = 2.0, 3.0
    F[2, T["FDP"]], F[3, T["FDS"]], F[4, T["FDP"]] = 5.0, 8.0, 9.0
    F[5] = np.nan
    tip = np.zeros((6, 3))
    tip[2:4, 2], tip[4, 2], tip[5, 2] = 2.0, 0.2, 2.0
    solved = np.array([True] * 5 + [False])
    return t, v, F, tip, solved


def test_the_ranges_by_hand_and_chunk_by_chunk():
    t, v, F, tip, solved = _frames()
    whole = MeasuredRanges()
    whole.add(t, v, F, tip, solved)
    rows = {r["quantity"]: r for r in whole.report()}
    assert rows["peak FDP in free motion"]["model"] == 3.0 and rows["peak FDP in free motion"]["inside"] is True
    assert rows["peak FDS in free motion"]["model"] == 0.0 and rows["peak FDS in free motion"]["inside"] is False
    assert rows["largest flexor force in free motion"]["inside"] is True
    pinch = rows["largest flexor force per N of tip force"]
    assert pinch["model"] == 4.0 and pinch["t_s"] == t[3] and pinch["inside"] is False  # 8 N / 2 N > 3.43
    chunked = MeasuredRanges()
    for a, b in ((0, 3), (3, 6)):
        chunked.add(t[a:b], v[a:b], F[a:b], tip[a:b], solved[a:b])
    assert chunked.report() == whole.report()
    line = report_line(whole.report())
    assert line.startswith("measured ranges: 2 of 4 inside; outside: peak FDS in free motion 0.00 N")


def test_a_range_without_its_phase_is_not_applicable():
    r = MeasuredRanges()
    t, v, F, tip, solved = _frames()
    r.add(t[:2], v[:2], F[:2], tip[:2], solved[:2])  # free motion only
    pinch = next(x for x in r.report() if x["measurement"] == "schuind1992_tip_pinch")
    assert pinch["inside"] is None and pinch["model"] is None
    assert report_line(r.report()).startswith("measured ranges: 2 of 3 inside")


def test_a_runs_summary_and_line_say_where_its_forces_lie(tmp_path):
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "mjfinger", "run", "pinch", "--out", str(tmp_path / "r"), "--no-video"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    rows = json.loads((tmp_path / "r" / "summary.json").read_text())["measured_ranges"]
    assert {r["measurement"] for r in rows} == {"kursa_active_motion", "schuind1992_active_motion", "schuind1992_tip_pinch"}
    assert report_line(rows) in p.stderr
    fds = next(r for r in rows if r["quantity"] == "peak FDS in free motion")
    assert fds["inside"] is False  # the paper's model leaves FDS silent in free flexion (docs/validation.md)
