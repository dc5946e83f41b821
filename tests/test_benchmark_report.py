"""The speed figures the docs quote are the benchmarks' own: benchmarks/README.md's current
tables and README.md's speed paragraph hold exactly what benchmarks/report.py generates
from the newest dated JSON (no figure typed in by hand, none left stale by a rerun)."""

import importlib.util
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _report():
    spec = importlib.util.spec_from_file_location("bench_report", REPO / "benchmarks" / "report.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _between(path: Path, mark: str) -> str:
    parts = path.read_text().split(mark)
    assert len(parts) == 3, f"{path}: expected two {mark} markers"
    return parts[1].strip()


def test_benchmarks_readme_holds_the_generated_tables():
    report = _report()
    assert _between(REPO / "benchmarks" / "README.md", report.MARK) == report.tables().strip(), \
        "run: python benchmarks/report.py --write"


def test_readme_speed_paragraph_is_the_generated_one():
    report = _report()
    text = _between(REPO / "benchmarks" / "README.md", report.README_MARK)
    assert text == report.readme_paragraph().strip(), "run: python benchmarks/report.py --write"
    assert "benchmarks/peers-" in text and "benchmarks/sweep-" in text  # each figure names its JSON


def test_the_targets_table_judges_each_target_from_its_figure():
    """A target is 'yes' exactly when its measured figure meets it (a hand check of the
    comparison, on the table as generated)."""
    report = _report()
    rows = [line for line in report.targets() if line.startswith("| ") and not line.startswith("| what")]
    assert len(rows) == len(report.TARGETS)
    for row, (_what, _unit, op, value) in zip(rows, report.TARGETS.values()):
        cells = [c.strip() for c in row.strip("|").split("|")]
        measured, met = float(cells[2]), cells[4]
        assert (met == "yes") == (measured >= value if op == ">=" else measured <= value), row
