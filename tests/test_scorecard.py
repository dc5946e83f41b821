"""The reproduction study's report: its JSON carries what the interface promises."""

import json

from mjfinger.study.findings import FINDINGS
from mjfinger.study.scorecard import DEFAULT, REFERENCE, build, calibrate, conflicts


def test_quick_report_has_both_literal_readings_margins_calibration_and_conflicts(tmp_path):
    text, report = build(quick=True, samples=3, figure=tmp_path / "r.png", log=lambda s: None)
    json.dumps(report, default=float)  # serialisable
    assert report["default_reading"] == DEFAULT and report["reference_reading"] == REFERENCE
    assert len(report["findings"]) == len(FINDINGS) >= 18
    for e in report["findings"]:
        assert {"id", "paper", "criterion", "mechanism", "readings"} <= set(e)
        for name in (REFERENCE, DEFAULT, "calibrated"):
            r = e["readings"][name]
            assert {"value", "margin", "holds"} <= set(r)
            assert (r["margin"] >= 0) == r["holds"]  # the margin's sign is the verdict
        if not (e["readings"][REFERENCE]["holds"] and e["readings"][DEFAULT]["holds"]):
            assert e["mechanism"], f"{e['id']} fails without a mechanism"
    c = report["calibration"]
    assert {"method", "parameters", "in_sample", "held_out"} <= set(c)
    assert 0 <= c["held_out"] <= len(FINDINGS) and c["in_sample"] >= c["held_out"] - len(FINDINGS)
    assert isinstance(report["conflicts"], list)
    assert "literal_analytic" in text and (tmp_path / "r.png").stat().st_size > 1000


def _result(held: set[str]):
    """A fake evaluation: the findings in `held` hold with margin +0.5, the rest fail at -0.5."""
    from mjfinger.study.findings import Condition, Verdict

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
