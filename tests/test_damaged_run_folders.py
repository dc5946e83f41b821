"""Damaged run and case folders are refused or rerun, never read as if whole: a batch
resumes only the cases whose files hold everything it reads back; replay and export
refuse a frames.csv with fewer (or more) rows than summary.json's frame count; a .mot
whose rows do not match its nRows is refused."""

import csv
import json
import math
import shutil

import pytest

from mjfinger import TENDONS
from mjfinger.cli import main
from mjfinger.config.experiment import load_experiment
from mjfinger.core.errors import InputFileError
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.io.frames import read_run_frames
from mjfinger.io.trajectory import read_mot
from mjfinger.model.excursion import range_of_motion
from mjfinger.output.results import write_results

SHORT = {"trajectory.duration_s": "0.12", "trajectory.move_end_s": "0.1"}


def _error_lines(err: str) -> list[str]:
    return [ln for ln in err.splitlines() if ln.startswith("error:")]


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("damaged") / "run"
    write_results(run_pipeline(load_experiment("pinch", SHORT)), out, video=False, figures=False)
    return out


def _copy_cut(run, dest, keep_lines: int):
    """A copy of the run folder whose frames.csv keeps its first keep_lines lines (the header included)."""
    shutil.copytree(run, dest)
    lines = (run / "frames.csv").read_text().splitlines(keepends=True)
    (dest / "frames.csv").write_text("".join(lines[:keep_lines]))
    return dest


def test_the_intact_run_reads(short_run):
    n = json.loads((short_run / "summary.json").read_text())["trajectory"]["frames"]
    assert len(read_run_frames(short_run, "replay")["t_s"]) == n > 50


@pytest.mark.parametrize("command", [["replay"], ["export", "opensim"]])
def test_a_truncated_frames_csv_is_refused(short_run, tmp_path, capsys, command):
    n = json.loads((short_run / "summary.json").read_text())["trajectory"]["frames"]
    cut = _copy_cut(short_run, tmp_path / "T", 50)
    assert main([*command, str(cut)]) == 2
    lines = _error_lines(capsys.readouterr().err)
    assert lines == [f"error: {cut / 'frames.csv'}: 49 rows, summary.json says {n} frames; the run folder is damaged "
                     "(rerun mjfinger run)"]
    assert not (cut / "opensim").exists() and not (cut / "replay.csv").exists()


def test_a_frames_csv_with_rows_added_or_a_summary_without_its_count_is_refused(short_run, tmp_path):
    grown = _copy_cut(short_run, tmp_path / "G", 10**6)
    last = (grown / "frames.csv").read_text().splitlines()[-1]
    with open(grown / "frames.csv", "a") as f:
        f.write(last + "\n")
    with pytest.raises(InputFileError, match=r"frames.csv: \d+ rows, summary.json says \d+ frames"):
        read_run_frames(grown, "replay")
    s = json.loads((short_run / "summary.json").read_text())
    del s["trajectory"]["frames"]
    (grown / "summary.json").write_text(json.dumps(s))
    with pytest.raises(InputFileError, match=r"summary.json: trajectory.frames = None; expected the run's frame count"):
        read_run_frames(grown, "replay")


def _mot(path, n_rows: int, rows: int):
    head = f"Coordinates\nversion=1\nnRows={n_rows}\nnColumns=5\ninDegrees=yes\nendheader\ntime\tmp_flex\tmp_add\tpip\tdip\n"
    path.write_text(head + "".join(f"{0.01 * i!r}\t20.0\t0.0\t20.0\t20.0\n" for i in range(rows)))
    return path


def test_a_mot_whose_rows_do_not_match_nrows_is_refused(tmp_path, capsys):
    rom = range_of_motion(load_defaults())
    assert len(read_mot(_mot(tmp_path / "whole.mot", 43, 43), rom_rad=rom).t) == 43
    cut = _mot(tmp_path / "cut.mot", 121, 43)
    with pytest.raises(InputFileError, match=r"cut.mot: the header says nRows=121 but the file holds 43 data rows"):
        read_mot(cut, rom_rad=rom)
    with pytest.raises(InputFileError, match=r"nRows=many but the file holds 43"):
        read_mot(_mot(tmp_path / "odd.mot", "many", 43), rom_rad=rom)
    assert main(["run", str(cut), "--out", str(tmp_path / "r")]) == 2
    lines = _error_lines(capsys.readouterr().err)
    assert len(lines) == 1 and str(cut) in lines[0] and "nRows=121" in lines[0] and "43 data rows" in lines[0]
    assert not (tmp_path / "r").exists()


def _sweep(tmp_path, outputs: str = "full", n: int = 6):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\noutputs = "{outputs}"\n'
                     f'[grid]\n"load.force_scale" = {[float(i + 1) for i in range(n)]}\n'
                     '[set]\n"trajectory.duration_s" = 0.12\n"trajectory.move_end_s" = 0.1\n')
    return sweep


def _edit_summary(case, change):
    s = json.loads((case / "summary.json").read_text())
    change(s)
    (case / "summary.json").write_text(json.dumps(s))


def test_a_resumed_batch_reruns_its_damaged_cases(tmp_path, capsys):
    sweep, out = _sweep(tmp_path), tmp_path / "B"
    assert main(["batch", str(sweep), "--out", str(out), "--jobs", "2"]) == 0
    case = [out / f"case{i:04d}" for i in range(6)]
    _edit_summary(case[0], lambda s: (s["peak_forces_N"].update({t: float("nan") for t in TENDONS}),
                                      s["solver"].update(failed_frames=None)))
    _edit_summary(case[1], lambda s: s.update(peak_forces_N={}))
    _edit_summary(case[2], lambda s: s["peak_forces_N"].update({t: "abc" for t in TENDONS}))
    (case[3] / "frames.csv").unlink()
    (case[3] / "findings.json").unlink()
    lines = (case[4] / "frames.csv").read_text().splitlines(keepends=True)
    (case[4] / "frames.csv").write_text("".join(lines[:50]))
    intact = (case[5] / "summary.json").stat().st_mtime_ns
    capsys.readouterr()
    assert main(["batch", str(sweep), "--out", str(out), "--jobs", "2"]) == 0
    err = capsys.readouterr().err
    assert "6 cases (1 already done, 5 to run)" in err
    assert "case0000: damaged (summary.json solver.failed_frames = None" in err
    assert f"case0001: damaged (summary.json peak_forces_N.{TENDONS[0]} is missing), rerunning" in err
    assert f"case0002: damaged (summary.json peak_forces_N.{TENDONS[0]} = 'abc' is not a finite number), rerunning" in err
    assert "case0003: damaged (findings.json is missing), rerunning" in err
    assert "case0004: damaged (frames.csv has 49 rows, summary.json says" in err
    assert "case0005: damaged" not in err and (case[5] / "summary.json").stat().st_mtime_ns == intact
    rows = list(csv.DictReader(open(out / "cases.csv")))
    assert [r["status"] for r in rows] == ["ok"] * 6
    for r in rows:
        assert all(math.isfinite(float(r[f"peak_F_{t}_N"])) for t in TENDONS), r
        findings = [k for k in r if k.startswith("finding_")]
        assert findings and all(r[k] in ("0", "1") for k in findings), r
    assert (case[3] / "frames.csv").exists() and (case[3] / "findings.json").exists()
    # and a third run finds every case whole
    assert main(["batch", str(sweep), "--out", str(out)]) == 0
    assert "(6 already done, 0 to run)" in capsys.readouterr().err


def test_a_lean_batch_resumes_without_frames_and_reruns_a_bad_finding(tmp_path, capsys):
    sweep, out = _sweep(tmp_path, "summary", 2), tmp_path / "L"
    assert main(["batch", str(sweep), "--out", str(out)]) == 0
    assert not (out / "case0000" / "frames.csv").exists()
    found = json.loads((out / "case0001" / "findings.json").read_text())
    key = sorted(found["holds"])[0]
    found["holds"][key] = "yes"
    (out / "case0001" / "findings.json").write_text(json.dumps(found))
    capsys.readouterr()
    assert main(["batch", str(sweep), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "2 cases (1 already done, 1 to run)" in err
    assert f"case0001: damaged (findings.json {key} is not a verdict (1 or 0) with a margin (a number)), rerunning" in err
    assert json.loads((out / "case0001" / "findings.json").read_text())["holds"][key] in (0, 1)


def test_a_summary_is_whole_only_with_finite_forces_when_every_frame_was_solved(short_run):
    from mjfinger.io.frames import summary_problem

    s = json.loads((short_run / "summary.json").read_text())
    assert s["solver"]["failed_frames"] == 0 and summary_problem(s) is None
    t = TENDONS[-1]
    for key, value, fragment in [("peak_forces_N", float("nan"), f"peak_forces_N.{t} = nan is not a finite number"),
                                 ("mean_forces_N", float("inf"), f"mean_forces_N.{t} = inf is not a finite number"),
                                 ("peak_forces_N", True, f"peak_forces_N.{t} = True is not a finite number")]:
        bad = json.loads(json.dumps(s))
        bad[key][t] = value
        assert summary_problem(bad) == f"summary.json {fragment}"
    failed = json.loads(json.dumps(s))  # a case whose frames all failed: its forces are nan, and that is whole
    failed["solver"]["failed_frames"] = failed["trajectory"]["frames"]
    failed["peak_forces_N"] = failed["mean_forces_N"] = {t: float("nan") for t in TENDONS}
    assert summary_problem(failed) is None
    del failed["inverse_dynamics"]
    assert summary_problem(failed) == "summary.json inverse_dynamics.motion_digest is missing"
