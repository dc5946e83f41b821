"""The reproduction study's report: its JSON carries what the interface promises."""

import json

import pytest

from mjfinger.study.findings import FINDINGS
from mjfinger.study.scorecard import DEFAULT, REFERENCE, build, calibrate, conflicts


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    figure = tmp_path_factory.mktemp("scorecard") / "r.png"
    return (*build(quick=True, samples=3, figure=figure, log=lambda s: None), figure)


def test_the_study_is_the_same_on_two_processes(quick):
    """The readings and samples on the batch engine's pool (--jobs 2) give the report of
    one process, key for key (only the time taken differs)."""
    _, report, _ = quick
    _, pooled = build(quick=True, samples=3, jobs=2, log=lambda s: None)
    strip = lambda r: json.loads(json.dumps({k: v for k, v in r.items() if k != "seconds"}, default=float))
    assert strip(pooled) == strip(report)


def test_quick_report_has_both_literal_readings_margins_calibration_and_conflicts(quick):
    text, report, figure = quick
    json.dumps(report, default=float)  # serialisable
    assert report["default_reading"] == DEFAULT and report["reference_reading"] == REFERENCE
    assert len(report["findings"]) == len(FINDINGS) >= 18
    for e in report["findings"]:
        assert {"id", "paper", "criterion", "mechanism", "readings"} <= set(e)
        for name in (REFERENCE, DEFAULT, "calibrated"):
            r = e["readings"][name]
            assert {"value", "margin", "holds", "status"} <= set(r)
            assert r["holds"] == (r["status"] == "holds")
            if r["status"] in ("holds", "fails"):
                assert (r["margin"] >= 0) == r["holds"]  # the margin's sign is the verdict
        rb = e["robustness"]
        assert rb["samples"] == 3 and rb["reading"] == REFERENCE and 0 <= rb["p_holds"] <= 1
        assert set(e["grade"].values()) <= {"robust", "knife_edge", "untestable", "fails"}
        if not (e["readings"][REFERENCE]["holds"] and e["readings"][DEFAULT]["holds"]):
            assert e["mechanism"], f"{e['id']} fails without a mechanism"
            assert e["cause"] in {c["id"] for c in report["causes"]}
            cf = e["counterfactual"]
            if cf is not None:  # re-scored as claimed: its text is in the mechanism
                assert {"set", "holds", "margin"} <= set(cf) and "Counterfactual (" in e["mechanism"]
            # shown only where a counterfactual holds: the first that does ends the tries
            tried = e["counterfactuals_tried"]
            assert e["cause_shown"] == any(t["holds"] for t in tried) == (cf is not None and cf["holds"])
            assert all(not t["holds"] for t in tried[:-1])
            assert "search" not in e  # the quick study searches nothing
    assert sum(report["headline"][REFERENCE].values()) == len(FINDINGS)
    assert {"choice", "key", "value"} <= set(report["literal_choices"][0])
    assert "have their cause shown" in text
    assert "paper_solver" in report["readings"] and report["paper_solver"]["experiments"]["pinch"] is not None
    c = report["calibration"]
    assert {"method", "parameters", "in_sample", "held_out"} <= set(c)
    assert 0 <= c["held_out"] <= len(FINDINGS) and c["in_sample"] >= c["held_out"] - len(FINDINGS)
    assert isinstance(report["conflicts"], list)
    assert "literal_analytic" in text and figure.stat().st_size > 1000


def _result(held: set[str]):
    """A fake evaluation: the findings in `held` hold with margin +0.5, the rest fail at -0.5."""
    from mjfinger.study.verdicts import Condition, Verdict

    def v(ok):
        return Verdict("x", (Condition("c", 1.0 if ok else 0.0, ">=", 0.5 if ok else 0.5, "", 1.0),))

    return {f.key: (v(f.key in held), "") for f in FINDINGS}


def test_leave_one_out_counts_what_the_others_choose():
    """Two settings: A holds findings a and b, B holds only c. In-sample picks A (2);
    held out: a is tested at the setting chosen without a - A still holds b, so A is
    chosen and a holds; likewise b; c is tested at A (chosen on a, b): fails."""
    a, b, c = (f.key for f in FINDINGS[:3])
    settings = [({"s": "A"}, _result({a, b})), ({"s": "B"}, _result({c}))]
    cal = calibrate(settings)
    assert cal["in_sample"] == 2 and cal["held_out"] == 2
    assert cal["held_out_per_finding"][c] is False


def test_conflicts_are_pairs_never_held_together():
    a, b, c = (f.key for f in FINDINGS[:3])
    found = conflicts([("A", _result({a, b})), ("B", _result({c}))], min_support=1)
    pairs = {frozenset(x["findings"]) for x in found}
    assert frozenset({a, c}) in pairs and frozenset({b, c}) in pairs and frozenset({a, b}) not in pairs


def test_the_readings_document_is_the_studys_own_list():
    """docs/readings.md is generated from scorecard.READINGS: it lists every reading and
    cannot drift from what the study runs (regenerate with --readings)."""
    from mjfinger.study.docgen import REPO, body
    from mjfinger.study.scorecard import READINGS, readings_text

    text = readings_text()
    assert all(f"`{name}`" in text for name in READINGS)
    assert body((REPO / "docs" / "readings.md").read_text()) == text


def test_a_counterfactual_rescores_as_claimed():
    """The counterfactual the study reports for es_about_8n (K = 0 on the reference) is
    what `scorecard --set model.K_N_per_m=0` gives: the same verdict and margin."""
    import subprocess
    import sys

    _, report = build(quick=True, samples=1, log=lambda s: None)
    e = next(e for e in report["findings"] if e["id"] == "es_about_8n")
    cf = e.get("counterfactual")
    assert cf is not None and cf["set"] == {"model.K_N_per_m": "0"} and cf["reading"] == REFERENCE
    p = subprocess.run([sys.executable, "-m", "mjfinger.scorecard", "--quick", "--samples", "1", "--json",
                        "--set", "model.K_N_per_m=0"], capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-2000:]
    again = json.loads(p.stdout)
    r = next(x for x in again["findings"] if x["id"] == "es_about_8n")["readings"][REFERENCE]
    assert again["overrides"] == {"model.K_N_per_m": "0"}
    assert r["holds"] == cf["holds"] and r["margin"] == cf["margin"]


def test_the_grading_tables_name_real_findings():
    """A typo in COUNTERFACTUALS or CAUSES would silently drop a finding from the grading."""
    from mjfinger.study import grading

    keys = {f.key for f in FINDINGS}
    assert set(grading.COUNTERFACTUALS) <= keys
    grouped = [k for c in grading.CAUSES for k in c["findings"]]
    assert set(grouped) <= keys and len(grouped) == len(set(grouped))  # each finding in one cause at most


def test_an_unsolved_experiment_says_how_and_when():
    """The study's text for an experiment with unsolved frames counts them (against the
    frames' own status list), gives the first one's time, and glosses 'overload' only
    where that status occurs."""
    import types

    import numpy as np

    from mjfinger.study.scoring import _unsolved

    res = types.SimpleNamespace(status=["ok", "ok", "overload", "ok", "overload"],
                                kin=types.SimpleNamespace(t=np.array([0.0, 0.1, 0.2, 0.3, 0.4])))
    text = _unsolved("disc", res)
    assert text.startswith("2 of 5 frames of the disc experiment") and "t = 0.200 s" in text and "strength" in text
    res.status = ["ok", "infeasible", "ok", "ok", "ok"]
    text = _unsolved("disc", res)
    assert "1 of 5" in text and "t = 0.100 s" in text and "status infeasible)" in text and "strength" not in text


def test_a_pair_counterfactual_rescores_as_claimed():
    """rb_equals_ub's cause is shown by a named pair (K = 0 with the bands moving with ES):
    `scorecard --set` with both changes on the reference gives the same verdict and margin."""
    import subprocess
    import sys

    _, report = build(quick=True, samples=1, log=lambda s: None)
    e = next(e for e in report["findings"] if e["id"] == "rb_equals_ub")
    cf = e["counterfactual"]
    assert e["cause_shown"] and len(cf["set"]) == 2 and cf["reading"] == REFERENCE
    sets = [a for k, v in cf["set"].items() for a in ("--set", f"{k}={v}")]
    sets += ["--set", "model.moment_arm_source=analytic"]  # the reference's own; the MJCF reading refuses hood_excursion
    p = subprocess.run([sys.executable, "-m", "mjfinger.scorecard", "--quick", "--samples", "1", "--json", *sets],
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-2000:]
    r = next(x for x in json.loads(p.stdout)["findings"] if x["id"] == "rb_equals_ub")["readings"][REFERENCE]
    assert r["holds"] and r["margin"] == cf["margin"]


def test_the_search_tries_every_change_and_pair(monkeypatch):
    """_search on three changes: three alone and two pairs (a pair of two values of one
    key is no pair), each re-scored; it names exactly those under which the finding holds,
    as evaluate gives them one by one."""
    from mjfinger.study import grading, scorecard
    from mjfinger.study.scoring import evaluate

    changes = {"K = 0": {"model.K_N_per_m": "0"}, "K = 5000": {"model.K_N_per_m": "5000"},
               "pad_normal": {"load.direction": "pad_normal"}}
    monkeypatch.setattr(grading, "SEARCH_CHANGES", changes)
    f = next(f for f in FINDINGS if f.key == "rb_equals_ub")
    found = scorecard._search(f, REFERENCE, {}, {}, lambda s: None)
    base = scorecard.READINGS[REFERENCE][0]
    expect = []
    for combo in (("K = 0",), ("K = 5000",), ("pad_normal",), ("K = 0", "pad_normal"), ("K = 5000", "pad_normal")):
        v, _ = evaluate({**base, **{k: x for n in combo for k, x in changes[n].items()}})[f.key]
        if v is not None and v.holds:
            expect.append(" + ".join(combo))
    assert found["combinations"] == 5 and found["holds_under"] == expect
