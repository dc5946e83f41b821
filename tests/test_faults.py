"""Fault injection, family by family, as a hostile user or a failing machine would try it.

Each family of issue 18 has its cases here: output safety (--force, claims, stale
folders, folders that appear mid-run, symlinks, modes), absurd values (physical
domains), unbounded trajectories, corrupt run folders given to replay and render,
non-finite results, divergence, interrupts, renders. The rule every case checks: exit
2 (or 3 where the command ran but could not obtain its result) with one `error:`
line naming what is wrong, no traceback, nothing deleted that mjfinger did not write,
no half-written output that looks complete.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from file_helpers import set_csv_cell
from proc_helpers import HAVE_PROC, alive, children

from mjfinger.cli import main
from mjfinger.io.outdir import MARKER, atomic_path, claimed_out_dir, write_file_atomic

SHORT = ["--set", "trajectory.duration_s=0.12", "--set", "trajectory.move_end_s=0.1"]  # 241 frames, ~1 s


def run_cli(capsys, *args) -> tuple[int, str]:
    code = main([str(a) for a in args])
    err = capsys.readouterr().err
    return code, err


def assert_one_error(code: int, err: str, fragment: str, expected: int = 2) -> None:
    assert code == expected, err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1, err
    assert fragment in errors[0], err
    assert "Traceback" not in err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("faults") / "pinch"
    assert main(["run", "pinch", "--out", str(out), "--no-video", *SHORT]) == 0
    return out


def copy_run(run_dir: Path, dest: Path) -> Path:
    shutil.copytree(run_dir, dest)
    return dest


# ----------------------------------------------------------------------------
# Output safety
# ----------------------------------------------------------------------------
def test_force_never_replaces_the_working_directory(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.txt").write_text("precious")
    (tmp_path / MARKER).write_text("{}")  # even a marked working directory
    for out in (".", "sub/..", str(tmp_path)):
        code, err = run_cli(capsys, "run", "pinch", "--out", out, "--force", "--no-video", *SHORT)
        assert_one_error(code, err, "working directory")
    assert (tmp_path / "mine.txt").read_text() == "precious"


def test_force_never_replaces_a_folder_mjfinger_did_not_write(tmp_path, capsys):
    theirs = tmp_path / "a"
    (theirs / "b").mkdir(parents=True)
    (theirs / "data.csv").write_text("x")
    code, err = run_cli(capsys, "run", "pinch", "--out", tmp_path / "a" / "b" / "..", "--force", "--no-video", *SHORT)
    assert_one_error(code, err, "not a folder mjfinger wrote")
    assert (theirs / "data.csv").read_text() == "x" and (theirs / "b").is_dir()


def test_force_never_replaces_the_folder_holding_the_input(tmp_path, capsys):
    folder = tmp_path / "trial"
    folder.mkdir()
    csv = folder / "t.csv"
    csv.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n" + "".join(f"{k * 0.01},20,0,20,20\n" for k in range(5)))
    (folder / MARKER).write_text("{}")  # marked, and still refused: it holds the input
    code, err = run_cli(capsys, "run", csv, "--out", folder, "--force", "--no-video")
    assert_one_error(code, err, "holds the input file")
    assert csv.exists()


def test_force_replaces_mjfinger_results_and_marks_them(tmp_path, capsys):
    out = tmp_path / "r"
    assert run_cli(capsys, "run", "pinch", "--out", out, "--no-video", *SHORT)[0] == 0
    assert (out / MARKER).is_file()
    assert oct(out.stat().st_mode & 0o777) == "0o755"  # readable results, not mkdtemp's 0700
    code, err = run_cli(capsys, "run", "pinch", "--out", out, "--no-video", *SHORT)
    assert_one_error(code, err, "pass --force")
    assert run_cli(capsys, "run", "pinch", "--out", out, "--force", "--no-video", *SHORT)[0] == 0
    assert not list(tmp_path.glob(".r.*"))  # no temporary, replaced or lock entries left


def test_a_live_claim_refuses_a_second_run_and_a_dead_one_is_taken_over(tmp_path, capsys):
    out = tmp_path / "r"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / ".r.lock").write_text(f"{sleeper.pid}\n")
        code, err = run_cli(capsys, "run", "pinch", "--out", out, "--no-video", *SHORT)
        assert_one_error(code, err, f"another mjfinger process (pid {sleeper.pid})")
    finally:
        sleeper.kill()
        sleeper.wait()
    # the claimant is gone: its lock and its half-written folder are stale
    stale = tmp_path / f".r.incomplete-{sleeper.pid}-abcd"
    stale.mkdir()
    (stale / "frames.csv").write_text("t_s\n")
    assert run_cli(capsys, "run", "pinch", "--out", out, "--no-video", *SHORT)[0] == 0
    assert not stale.exists() and not (tmp_path / ".r.lock").exists()


def test_two_concurrent_runs_into_one_folder_one_fails_clearly(tmp_path):
    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "mjfinger", "run", "pinch", "--out", str(out), "--no-video", *SHORT]
    procs = [subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    codes = sorted(c for c, _ in results)
    assert codes == [0, 2], results
    err = next(e for c, e in results if c == 2)
    assert "another mjfinger process" in err or "not empty" in err, err
    assert sum("wrote" in e for _, e in results) == 1


def test_a_folder_that_appears_while_a_run_works_is_left_alone(tmp_path):
    out = tmp_path / "r"
    with pytest.raises(Exception, match="left alone") as e:
        with claimed_out_dir(out, force=False) as tmp:
            (tmp / "frames.csv").write_text("results\n")
            out.mkdir()
            (out / "theirs.txt").write_text("someone else's")
    assert (out / "theirs.txt").read_text() == "someone else's"
    kept = Path(str(e.value).rsplit("results are in ", 1)[1])
    assert (kept / "frames.csv").read_text() == "results\n"


def test_no_write_follows_a_symlink_in_a_run_folder(run_dir, tmp_path, capsys):
    d = copy_run(run_dir, tmp_path / "run")
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    (d / "replay.csv").symlink_to(victim)
    code, err = run_cli(capsys, "replay", d, "--exact", "--feedback", "60")
    assert_one_error(code, err, "symbolic link")
    assert victim.read_text() == "keep"
    with pytest.raises(Exception, match="symbolic link"):
        write_file_atomic(d / "replay.csv", "x")
    (d / "video.mp4").symlink_to(victim)
    code, err = run_cli(capsys, "render", d)
    assert_one_error(code, err, "not a plain file")
    assert victim.read_text() == "keep"


def test_a_run_folder_model_with_includes_is_refused(run_dir, tmp_path, capsys):
    d = copy_run(run_dir, tmp_path / "run")
    (d / "model.mjb").unlink()
    xml = (d / "model.xml").read_text()
    start = xml.index(">", xml.index("<mujoco")) + 1  # just inside <mujoco ...>
    (d / "model.xml").write_text(xml[:start] + '\n  <include file="/etc/passwd"/>' + xml[start:])
    code, err = run_cli(capsys, "replay", d)
    assert_one_error(code, err, "<include")
    code, err = run_cli(capsys, "render", d)
    assert_one_error(code, err, "<include")


# ----------------------------------------------------------------------------
# Absurd values: physical domains
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("setting,fragment", [
    ("load.target_force_N=1e300", "outside its physical domain [0, 200] N"),
    ("model.pcsa_m2.FDS=0", "model.pcsa_m2.FDS = 0 m^2 is outside its physical domain"),
    ("model.pcsa_m2.LU=-2e-5", "outside its physical domain"),
    ("solver.max_stress_Pa=-1", "outside its physical domain"),
    ("model.alpha_prior.UI=1.5", "outside its physical domain [0, 1]"),
    ("model.K_N_per_m=-1", "outside its physical domain"),
    ("model.alpha_bounds.LU=[0.9,0.1]", "low <= high"),
    ("model.alpha_prior.LE=0.45", "lies outside model.alpha_bounds.LE"),
    ("trajectory.dt_s=0", "outside its physical domain"),
    ("trajectory.dt_s=-0.001", "outside its physical domain"),
    ("trajectory.duration_s=-1", "outside its physical domain"),
    ("load.stiffness_N_per_m=0", "outside its physical domain"),
    ("hand.gravity_mps2=nan", "expected a finite number"),
    ("load.force_scale=inf", "expected a finite number"),
])
def test_values_outside_their_domain_are_refused(tmp_path, capsys, setting, fragment):
    extra = ["--set", "model.alpha_bounds.LE=[0.0,0.4]"] if "alpha_prior.LE" in setting else []
    code, err = run_cli(capsys, "run", "pinch", "--out", tmp_path / "o", "--no-video", "--set", setting, *extra)
    assert_one_error(code, err, fragment)
    assert not (tmp_path / "o").exists()


def test_experiment_file_values_are_checked_too(tmp_path, capsys):
    f = tmp_path / "e.toml"
    base = (Path(__file__).parent.parent / "experiments" / "pinch.toml").as_posix()
    f.write_text(f'[experiment]\nbase = "{base}"\n[load]\ntarget_force_N = 1e300\n')
    code, err = run_cli(capsys, "run", f, "--out", tmp_path / "o", "--no-video")
    assert_one_error(code, err, "load.target_force_N = 1e+300 N is outside its physical domain")


# ----------------------------------------------------------------------------
# Unbounded trajectories
# ----------------------------------------------------------------------------
def test_a_gap_is_not_resampled_into_millions_of_frames(tmp_path, capsys):
    rows = [f"{k * 0.01:.2f},20,0,20,20" for k in range(49)] + ["100.5,20,0,20,20"]
    f = tmp_path / "gap.csv"
    f.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n" + "\n".join(rows) + "\n")
    code, err = run_cli(capsys, "run", f, "--out", tmp_path / "o", "--no-video")
    assert_one_error(code, err, "line 51: a gap of 100.02 s")  # line 1 is the header


def test_too_many_frames_are_refused_before_they_are_built(tmp_path, capsys):
    code, err = run_cli(capsys, "run", "pinch", "--out", tmp_path / "o", "--no-video",
                        "--set", "trajectory.duration_s=3000", "--set", "trajectory.dt_s=1e-5")
    assert_one_error(code, err, "more than the 2,000,000 mjfinger accepts")


# ----------------------------------------------------------------------------
# Corrupt run folders given to replay and render
# ----------------------------------------------------------------------------
def _truncate(path: Path, keep: float) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


@pytest.mark.parametrize("damage,fragment", [
    (lambda d: _truncate(d / "frames.csv", 0.5), "truncated or edited frames.csv"),
    (lambda d: _truncate(d / "summary.json", 0.5), "summary.json: not a readable summary.json"),
    (lambda d: (d / "summary.json").write_text("[1, 2]"), "expected a JSON object"),
    (lambda d: (d / "frames.csv").write_text("a,b\n1,2\n"), "missing column 't_s'"),
    (lambda d: (d / "frames.csv").write_bytes(b"\xff\xfe\x00garbage"), "not a frames.csv"),
    (lambda d: (d / "model.mjb").write_bytes(b"not a model"), "model.mjb: cannot be loaded"),
])
def test_corrupt_run_files_are_clear_errors(run_dir, tmp_path, capsys, damage, fragment):
    d = copy_run(run_dir, tmp_path / "run")
    damage(d)
    code, err = run_cli(capsys, "replay", d, "--exact", "--feedback", "60")
    assert_one_error(code, err, fragment)
    assert not (d / "replay.csv").exists()


def test_replay_refuses_non_finite_forces(run_dir, tmp_path, capsys):
    d = copy_run(run_dir, tmp_path / "run")
    set_csv_cell(d / "frames.csv", 11, "F_FDP_N", "nan")
    code, err = run_cli(capsys, "replay", d)
    assert_one_error(code, err, "line 11: non-finite tendon forces")


def test_replay_exits_5_on_a_diverging_simulation(run_dir, tmp_path, capsys):
    """Forces three hundred times too large throw the finger about: MuJoCo resets the
    state (bad accelerations) or the angles run away - never a passed replay: exit 5 (past
    the bound), one error line naming the frame, summary.json saying it did not pass."""
    d = copy_run(run_dir, tmp_path / "run")
    lines = (d / "frames.csv").read_text().splitlines()
    header = lines[0].split(",")
    cols = [header.index(f"F_{t}_N") for t in ("FDP", "FDS")]
    for i in range(1, len(lines)):
        cells = lines[i].split(",")
        for c in cols:
            cells[c] = repr(float(cells[c]) * 300.0)
        lines[i] = ",".join(cells)
    (d / "frames.csv").write_text("\n".join(lines) + "\n")
    code, err = run_cli(capsys, "replay", d)
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert code == 5 and len(errors) == 1 and "past its bound" in errors[0] and "frame" in errors[0], err
    replayed = json.loads((d / "summary.json").read_text())["replay"]
    assert replayed["passed"] is False and "diverged" in replayed


def test_a_corrupt_batch_plan_is_a_clear_error(tmp_path, capsys):
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\n[grid]\n"load.force_scale" = [1.0]\n'
                     '[set]\n"trajectory.duration_s" = 0.12\n"trajectory.move_end_s" = 0.1\n')
    out = tmp_path / "b"
    out.mkdir()
    (out / MARKER).write_text('{"kind": "batch"}')
    (out / "batch.json").write_text('{"cases": [')
    code, err = run_cli(capsys, "batch", sweep, "--out", out)
    assert_one_error(code, err, "batch.json: unreadable")
    (out / "batch.json").unlink()
    (out / MARKER).unlink()
    (out / "notes.txt").write_text("mine")
    code, err = run_cli(capsys, "batch", sweep, "--out", out)
    assert_one_error(code, err, "not a batch folder mjfinger wrote")


# ----------------------------------------------------------------------------
# Non-finite results are never 'ok'
# ----------------------------------------------------------------------------
def test_a_non_finite_frame_is_marked_and_the_run_says_so(tmp_path, monkeypatch, capsys):
    from mjfinger.dynamics import reactions

    real = reactions.ReactionSolver.reactions_from_record

    def poisoned(self, *args, **kwargs):
        R = real(self, *args, **kwargs)
        R[5] = np.nan  # a reaction gone bad in one frame
        return R

    monkeypatch.setattr(reactions.ReactionSolver, "reactions_from_record", poisoned)
    out = tmp_path / "r"
    code, err = run_cli(capsys, "run", "pinch", "--out", out, "--no-video", *SHORT)
    assert code == 3 and "status 'nonfinite'" in err, err
    from mjfinger.io.frames import read_frames

    fr = read_frames(out / "frames.csv")
    assert fr["status"][5] == "nonfinite" and np.sum(fr["status"] == "ok") == len(fr["status"]) - 1


# ----------------------------------------------------------------------------
# Renders
# ----------------------------------------------------------------------------
def test_render_checks_the_extension_before_any_work(run_dir, tmp_path, capsys):
    t0 = time.perf_counter()
    code, err = run_cli(capsys, "render", run_dir, "--out", tmp_path / "x.gif")
    assert_one_error(code, err, "expected a file ending .mp4")
    assert time.perf_counter() - t0 < 5 and not (tmp_path / "x.gif").exists()


def test_an_interrupted_write_leaves_no_file(tmp_path):
    target = tmp_path / "video.mp4"
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"half a video")
            raise KeyboardInterrupt
    assert not target.exists() and not list(tmp_path.iterdir())


# ----------------------------------------------------------------------------
# Interrupts
# ----------------------------------------------------------------------------
@pytest.mark.skipif(not HAVE_PROC, reason="needs Linux /proc to see the workers")
@pytest.mark.parametrize("signals", [[signal.SIGINT], [signal.SIGINT, signal.SIGINT], [signal.SIGTERM]])
def test_a_batch_stops_promptly_and_leaves_no_workers(tmp_path, signals):
    sweep = tmp_path / "s.toml"
    scales = ", ".join(f"{1 + 0.1 * k:.1f}" for k in range(40))  # ~1 s a case: a minute of work in all
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\n[grid]\n'
                     f'"load.force_scale" = [{scales}]\n[set]\n"trajectory.duration_s" = 1.5\n')
    p = subprocess.Popen([sys.executable, "-m", "mjfinger", "batch", str(sweep), "--out", str(tmp_path / "b"), "--jobs", "2"],
                         stderr=subprocess.PIPE, text=True)
    workers: list[int] = []
    deadline = time.time() + 120
    while time.time() < deadline and len(workers) < 2:
        workers = children(p.pid)
        time.sleep(0.1)
    assert len(workers) >= 2, "the batch never started its workers"
    time.sleep(1.0)  # let the workers get into a case
    for s in signals:
        p.send_signal(s)
        time.sleep(0.2)
    t0 = time.time()
    code = p.wait(timeout=30)
    err = p.stderr.read()
    assert time.time() - t0 < 15, "the batch did not stop promptly"
    assert code == 130 and "error: interrupted" in err, err
    assert "Traceback" not in err, err
    time.sleep(0.5)
    assert not [w for w in workers if alive(w)], "orphaned workers"
    assert not (tmp_path / ".b.lock").exists()
    assert os.path.exists(tmp_path / "b" / "cases.csv")  # what finished is kept: a rerun resumes
    assert not list((tmp_path / "b").glob(".case*.incomplete-*")), "the killed workers' half-written cases remain"


def test_a_run_that_finishes_between_check_and_claim_is_seen(tmp_path, monkeypatch):
    """The race two concurrent runs can hit: the first places its results after the
    second checked the folder but before it claimed it. The second must then refuse
    (folder not empty), not run and report an intruder."""
    from mjfinger.io import outdir

    out = tmp_path / "r"
    real = outdir.claim_lock

    def first_run_finishes_now(o, option):
        out.mkdir()
        (out / MARKER).write_text("{}")
        (out / "frames.csv").write_text("first run\n")
        return real(o, option)

    monkeypatch.setattr(outdir, "claim_lock", first_run_finishes_now)
    with pytest.raises(Exception, match="not empty"):
        with claimed_out_dir(out, force=False):
            raise AssertionError("the block must not run")
    assert (out / "frames.csv").read_text() == "first run\n" and not (tmp_path / ".r.lock").exists()


@pytest.mark.parametrize("value", ["1e308", "6000", "-0.5"])
def test_replay_refuses_forces_no_tendon_makes(run_dir, tmp_path, capsys, value):
    """A frames.csv whose tendon force is absurd (MuJoCo would zero a control above 1e10
    and the replay would report an error RMS for FDP = 0) or a push is a damaged run."""
    d = copy_run(run_dir, tmp_path / "run")
    set_csv_cell(d / "frames.csv", 11, "F_FDP_N", value)
    code, err = run_cli(capsys, "replay", d)
    assert_one_error(code, err, f"line 11: F_FDP_N = {float(value):g} N; a tendon pulls with 0 to 5000 N")
    assert "replay" not in json.loads((d / "summary.json").read_text())


@pytest.mark.parametrize("command", [["replay"], ["export", "opensim"], ["render"]])
def test_a_model_xml_edited_beside_its_model_mjb_is_refused(run_dir, tmp_path, capsys, command):
    """replay and export use model.mjb (exact), render draws model.xml: an edit of either
    after the run makes them different models, which is refused, naming both."""
    import re

    d = copy_run(run_dir, tmp_path / "run")
    text = (d / "model.xml").read_text()
    edited = re.sub(r'(<body name="middle" pos=")([-0-9.e]+)', lambda m: m.group(1) + repr(float(m.group(2)) + 0.005),
                    text, count=1)
    assert edited != text
    (d / "model.xml").write_text(edited)
    code, err = run_cli(capsys, *command, d)
    assert_one_error(code, err, "is not the model in model.mjb (body_pos differs)")


@pytest.mark.parametrize("fixture,fragment", [
    ("garbage", "expected null or an object with type"), ({}, "expected null or an object with type"),
    ({"type": "plate"}, "missing or not numbers"),
    ({"type": "plate", "point_m": [0, 1], "normal": [0, 0, 1], "stiffness_N_per_m": 800, "damping_Ns_per_m": 1},
     "3 finite numbers each"),
    ({"type": "plate", "point_m": [0, 0, 0], "normal": [0, 0, 2], "stiffness_N_per_m": 800, "damping_Ns_per_m": 1},
     "a unit normal"),
    ({"type": "plate", "point_m": [0, 0, 0], "normal": [0, 0, 1], "stiffness_N_per_m": -8, "damping_Ns_per_m": 1},
     "stiffness > 0"),
])
@pytest.mark.parametrize("command", [["replay"], ["render"]])
def test_a_damaged_fixture_in_summary_json_is_a_clear_error(run_dir, tmp_path, capsys, fixture, fragment, command):
    d = copy_run(run_dir, tmp_path / "run")
    s = json.loads((d / "summary.json").read_text())
    s["fixture"] = fixture
    (d / "summary.json").write_text(json.dumps(s))
    code, err = run_cli(capsys, *command, d)
    assert_one_error(code, err, fragment)


def test_export_refuses_an_opensim_entry_that_is_a_file(run_dir, tmp_path, capsys):
    d = copy_run(run_dir, tmp_path / "run")
    (d / "opensim").write_text("mine")
    code, err = run_cli(capsys, "export", "opensim", d)
    assert_one_error(code, err, "exists and is not a folder")
    assert (d / "opensim").read_text() == "mine"


@pytest.mark.parametrize("damage,fragment", [("shift", "t_s = "), ("header only", "has 0 frames; need at least 3")])
@pytest.mark.parametrize("command", [["replay"], ["export", "opensim"], ["render"]])
def test_a_damaged_frames_csv_is_refused_by_every_reader(run_dir, tmp_path, capsys, damage, fragment, command):
    """replay, export and render read a run's frames.csv through one validating reader:
    a time stamp shifted by 0.2 ms or a header-only file is one error line, never an
    internal error or a video of a damaged run."""
    d = copy_run(run_dir, tmp_path / "run")
    if damage == "shift":
        set_csv_cell(d / "frames.csv", 101, "t_s", lambda old: repr(float(old) + 2e-4))
    else:
        (d / "frames.csv").write_text((d / "frames.csv").read_text().splitlines()[0] + "\n")
    code, err = run_cli(capsys, *command, d)
    assert_one_error(code, err, fragment)
    if damage == "shift":
        assert "line 101" in err and "breaks the uniform time steps" in err


def test_an_angle_outside_the_range_in_frames_csv_is_a_damaged_file(run_dir, tmp_path, capsys):
    """pip_deg = 1e30 in a frames.csv was replayed and reported as a diverged simulation
    ('try --feedback 60'): it is a damaged run folder, named as one."""
    d = copy_run(run_dir, tmp_path / "run")
    set_csv_cell(d / "frames.csv", 5, "pip_deg", "1e30")
    code, err = run_cli(capsys, "replay", d, "--exact", "--feedback", "60")
    assert_one_error(code, err, "pip_deg = 1e+30 is outside the joint's range")
    assert "damaged" in err and not (d / "replay.csv").exists()


def test_check_with_only_is_refused_not_ignored(capsys):
    """--only chooses what a refit changes; with --check it was ignored (exit 0)."""
    code, err = run_cli(capsys, "fit-tendons", "--check", "--only", "XX.yy")
    assert_one_error(code, err, "--only sets a refit; --check only measures the routes as they are")


def test_a_huge_direction_is_normalised_without_overflow(capsys):
    """1e308,1e308,0: its norm overflowed (a RuntimeWarning leaked); scaled first, it is (0.707, 0.707, 0)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning would end the command as an internal error
        code, err = run_cli(capsys, "capability", "--posture", "45,0,50,20", "--direction", "1e308,1e308,0", "--json")
    assert code == 0, err


def test_a_bench_comparison_with_impossible_timings_is_refused_before_timing(tmp_path, capsys):
    """A rate of -1 or a string printed 'x-56006 SLOWER' after minutes of timing: refused
    first (the one error line is all it says: no benchmark started)."""
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"frames": "abc", "pinch_frames_per_s": -1}))
    code, err = run_cli(capsys, "bench", "--compare", old)
    assert_one_error(code, err, "pinch_frames_per_s = -1; expected a timing figure")
    assert err.strip().count("\n") == 0, err


def test_a_removed_model_mjb_is_named_not_replaced_by_model_xml(run_dir, tmp_path, capsys):
    """The run wrote model.mjb (its manifest says so): without it the replay used model.xml
    silently, whose rounded numbers an open-loop replay amplifies (0.09 deg against 88)."""
    d = copy_run(run_dir, tmp_path / "run")
    (d / "model.mjb").unlink()
    code, err = run_cli(capsys, "replay", d)
    assert_one_error(code, err, "model.mjb: missing, though the run wrote it")


@pytest.mark.parametrize("sets,fragment", [
    (["--set", "model.max_activation=0.01"], "frame status 'infeasible'; only a fully solved run is exported"),
    (["--set", "model.moment_arm_source=fixed"], "model.moment_arm_source = fixed; the .osim carries the MJCF routes"),
])
def test_export_refuses_a_run_it_cannot_carry(tmp_path, capsys, sets, fragment):
    """Unsolved frames were exported as rows of nan (and bare NaN in export.json), a
    fixed-arm run through the MJCF paths (its DIP moment 50% off): exit 0 both."""
    out = tmp_path / "run"
    code = main(["run", "pinch", "--out", str(out), "--no-video", "--set", "trajectory.duration_s=0.06",
                 "--set", "trajectory.move_start_s=0.01", "--set", "trajectory.move_end_s=0.05", *sets])
    assert code in (0, 3)
    capsys.readouterr()
    code, err = run_cli(capsys, "export", "opensim", out)
    assert_one_error(code, err, fragment)
    assert not (out / "opensim").exists()


@pytest.mark.parametrize("extra,rc", [([], 0), (["--set", "model.max_activation=0.01"], 3)])
def test_a_reader_that_leaves_does_not_end_the_run(tmp_path, extra, rc):
    """`mjfinger run ... 2>&1 | head -1`: the first progress line after head left raised a
    broken pipe, taken for `| head` on stdout: exit 0, and no results folder. The run goes
    on, writes its folder and ends with its own status (3: unsolved frames)."""
    out = tmp_path / "run"
    p = subprocess.Popen([sys.executable, "-m", "mjfinger", "run", "pinch", "--out", str(out), "--no-video",
                          "--set", "trajectory.duration_s=0.06", "--set", "trajectory.move_start_s=0.01",
                          "--set", "trajectory.move_end_s=0.05", *extra],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    assert p.stdout.readline()  # like head -1: one line, then the reader is gone
    p.stdout.close()
    assert p.wait(timeout=300) == rc
    assert (out / "frames.csv").is_file() and (out / "summary.json").is_file()


def test_a_bench_comparison_with_no_timing_is_refused_before_timing(tmp_path, capsys):
    old = tmp_path / "old.json"
    old.write_text("{}")
    code, err = run_cli(capsys, "bench", "--compare", old)
    assert_one_error(code, err, "holds no timing figure")
    assert err.strip().count("\n") == 0, err
