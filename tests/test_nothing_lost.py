"""Nothing of a user's is lost: no write goes through a link planted in a folder
mjfinger writes, and --force replaces only what mjfinger wrote there (the marker's
manifest), only with a folder of the same kind. Each family with several hostile cases."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from mjfinger.io.outdir import MARKER

SHORT = ["--set", "trajectory.duration_s=0.06", "--set", "trajectory.move_start_s=0.01", "--set", "trajectory.move_end_s=0.05"]
SWEEP = ('[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\noutputs = "summary"\n[grid]\n"load.force_scale" = [1.0, 1.5]\n'
         '[set]\n"trajectory.duration_s" = 0.06\n"trajectory.move_start_s" = 0.01\n"trajectory.move_end_s" = 0.05\n')


def cli(*args, cwd=None):
    p = subprocess.run([sys.executable, "-m", "mjfinger", *args], capture_output=True, text=True, timeout=300, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def one_error(err: str) -> str:
    """The one `error:` line (a batch may have said what it found before it)."""
    lines = [line for line in err.strip().splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and err.strip().endswith(lines[0]) and "Traceback" not in err, err
    return lines[0]


@pytest.fixture()
def run_dir(tmp_path):
    rc, _, err = cli("run", "pinch", "--out", str(tmp_path / "run"), "--no-video", *SHORT)
    assert rc == 0, err
    return tmp_path / "run"


@pytest.fixture()
def batch_dir(tmp_path):
    (tmp_path / "s.toml").write_text(SWEEP)
    rc, _, err = cli("batch", str(tmp_path / "s.toml"), "--out", str(tmp_path / "batch"))
    assert rc == 0, err
    return tmp_path / "batch"


def victim(tmp_path):
    v = tmp_path / "precious.txt"
    v.write_text("a user's file")
    return v


@pytest.mark.parametrize("name", ["cases.csv.tmp", "cases.csv", "batch.json", "cases.parquet", "sweep.png"])
def test_a_resumed_batch_never_writes_through_a_planted_link(tmp_path, batch_dir, name):
    """Every file of a batch folder is written under a fresh temporary name and renamed:
    a link at a predictable temporary name is never opened, a link at a file's own name
    is refused (exit 2) or replaced by the rename - never followed."""
    v = victim(tmp_path)
    target = batch_dir / name
    target.unlink(missing_ok=True)
    target.symlink_to(v)
    rc, _, err = cli("batch", str(tmp_path / "s.toml"), "--out", str(batch_dir))
    assert v.read_text() == "a user's file"
    if rc != 0:
        assert rc == 2 and "symbolic link" in one_error(err)


def test_a_batch_marker_that_is_a_link_is_not_mjfingers(tmp_path, batch_dir):
    v = victim(tmp_path)
    (batch_dir / MARKER).unlink()
    (batch_dir / MARKER).symlink_to(v)
    rc, _, err = cli("batch", str(tmp_path / "s.toml"), "--out", str(batch_dir))
    assert rc == 2 and "not a batch folder mjfinger wrote" in one_error(err)
    assert v.read_text() == "a user's file"


@pytest.mark.parametrize("plant", ["file", "folder", "empty folder", "link", "file in opensim"])
def test_force_refuses_a_run_folder_holding_what_mjfinger_did_not_write(tmp_path, run_dir, plant):
    if plant == "file":
        (run_dir / "my_notes.txt").write_text("notes")
        name = "my_notes.txt"
    elif plant == "folder":
        (run_dir / "analysis").mkdir()
        (run_dir / "analysis" / "fit.py").write_text("x = 1")
        name = "analysis/fit.py"
    elif plant == "empty folder":
        (run_dir / "keep").mkdir()
        name = "keep/"
    elif plant == "link":
        (run_dir / "data").symlink_to(victim(tmp_path))
        name = "data"
    else:
        assert cli("export", "opensim", str(run_dir))[0] == 0
        (run_dir / "opensim" / "my_model.osim").write_text("<OpenSimDocument/>")
        name = "opensim/my_model.osim"
    before = sorted(p.relative_to(run_dir).as_posix() for p in run_dir.rglob("*"))
    rc, _, err = cli("run", "pinch", "--out", str(run_dir), "--no-video", "--force", *SHORT)
    line = one_error(err)
    assert rc == 2 and f"holds {name}" in line and "mjfinger did not write" in line
    assert sorted(p.relative_to(run_dir).as_posix() for p in run_dir.rglob("*")) == before  # nothing removed


def test_force_replaces_a_run_folder_with_what_replay_render_and_export_added(tmp_path, run_dir):
    """The manifest follows mjfinger's own later writes: replay, export (and the run's
    own files) are mjfinger's, so --force may replace them."""
    assert cli("replay", str(run_dir), "--exact", "--feedback", "60")[0] == 0
    assert cli("export", "opensim", str(run_dir))[0] == 0
    files = json.loads((run_dir / MARKER).read_text())["files"]
    assert {"frames.csv", "summary.json", "replay.csv", "replay.png", "opensim/index_finger.osim"} <= set(files)
    rc, _, err = cli("run", "pinch", "--out", str(run_dir), "--no-video", "--force", *SHORT)
    assert rc == 0, err
    assert not (run_dir / "replay.csv").exists()  # replaced by the new run


def test_a_folder_of_another_kind_is_never_replaced_or_written_into(tmp_path, run_dir, batch_dir):
    rc, _, err = cli("run", "pinch", "--out", str(batch_dir), "--no-video", "--force", *SHORT)
    assert rc == 2 and "holds a batch mjfinger wrote" in one_error(err)
    assert (batch_dir / "cases.csv").exists() and (batch_dir / "case0000").is_dir()
    rc, _, err = cli("batch", str(tmp_path / "s.toml"), "--out", str(run_dir))
    assert rc == 2 and "holds a run mjfinger wrote, not a batch" in one_error(err)
    assert (run_dir / "frames.csv").exists() and not (run_dir / "cases.csv").exists()
    rc, _, err = cli("capability", "--posture", "45,0,45,10", "--direction", "0,0,-1", "--out", str(run_dir), "--force")
    assert rc == 2 and "holds a run mjfinger wrote" in one_error(err)
    assert (run_dir / "frames.csv").exists() and not (run_dir / "capability.json").exists()


def test_a_folder_from_before_the_manifest_is_not_replaced(tmp_path, run_dir):
    (run_dir / MARKER).write_text(json.dumps({"kind": "run", "mjfinger_version": "0.1.0"}) + "\n")
    rc, _, err = cli("run", "pinch", "--out", str(run_dir), "--no-video", "--force", *SHORT)
    assert rc == 2 and "no manifest" in one_error(err)
    assert (run_dir / "frames.csv").exists()


def test_a_lock_is_never_seen_empty(tmp_path, monkeypatch):
    """The lock file appears with its PID in it (hard-linked from a file written aside):
    at the instant it exists, a competitor reads a live PID, never an empty file that it
    would take for a stale lock and delete."""
    import os

    from mjfinger.io import outdir

    out = tmp_path / "r"
    seen = []
    real_link = os.link

    def link_and_look(src, dst, *a, **k):
        real_link(src, dst, *a, **k)
        seen.append(open(dst).read())  # what a competitor would read the moment the lock exists

    monkeypatch.setattr(os, "link", link_and_look)
    lock = outdir.claim_lock(out, "--out")
    assert seen == [f"{os.getpid()}\n"] and lock.read_text() == f"{os.getpid()}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".r.lock"]  # the staged file is gone
    with pytest.raises(Exception, match="another mjfinger process"):
        monkeypatch.setattr(outdir, "_pid_alive", lambda pid: True)
        monkeypatch.setattr(os, "getpid", lambda: 1)
        outdir.claim_lock(out, "--out")


@pytest.mark.parametrize("command", [["run", "pinch", "--no-video"], ["batch", "uncertainty", "--samples", "1"],
                                     ["capability", "--posture", "45,0,45,10", "--direction", "0,0,-1"]])
def test_an_output_name_too_long_is_a_clear_error_before_any_work(tmp_path, command):
    rc, _, err = cli(*command, "--out", str(tmp_path / ("r" * 240)))
    assert rc == 2 and "the folder name is 240 bytes long; at most 200" in one_error(err)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("where", ["target", "parent"])
def test_an_unwritable_target_is_refused_before_any_work(tmp_path, monkeypatch, where):
    """A read-only target folder, or a parent mjfinger cannot write its working folder in,
    is an error before the run computes anything (root bypasses file modes, so the
    refusal is simulated where the check asks the system)."""
    import os
    import tempfile

    from mjfinger.core.errors import UserError
    from mjfinger.io import outdir

    target = tmp_path / "ro"
    target.mkdir()
    if where == "target":
        monkeypatch.setattr(outdir.os, "access", lambda p, mode: Path(p) != target)
    else:
        def refuse(*a, **k):
            raise PermissionError(13, "Permission denied")

        monkeypatch.setattr(outdir.tempfile, "mkdtemp", refuse)
    with pytest.raises(UserError, match="read-only|cannot write in"):
        outdir.check_out_dir(target, False)
    monkeypatch.undo()
    assert outdir.check_out_dir(target, False) == target.resolve()  # writable: accepted
    assert [p.name for p in tmp_path.iterdir()] == ["ro"]  # the probe leaves nothing
    assert os.access(target, os.W_OK) and tempfile.gettempdir()


@pytest.mark.parametrize("command,planted", [
    (("replay", "{run}", "--exact", "--feedback", "60"), "replay.csv"),
    (("replay", "{run}", "--exact", "--feedback", "60"), "replay.png"),
    (("render", "{run}"), "video.mp4"),  # a --no-video run: the user's own video beside it
    (("render", "{run}", "--out", "{tmp}/mine.mp4"), "../mine.mp4"),
    (("export", "opensim", "{run}"), "opensim/notes.txt"),
    (("export", "opensim", "{run}"), "opensim/index_finger.osim"),
])
def test_a_users_file_where_a_command_writes_is_never_replaced(tmp_path, run_dir, command, planted):
    """A file that replay, render or export would write, but that mjfinger did not record
    as its own (the folder's manifest), is refused before any work: exit 2, untouched."""
    target = (run_dir / planted).resolve()
    target.parent.mkdir(exist_ok=True)
    target.write_text("a user's file")
    rc, _, err = cli(*(a.format(run=run_dir, tmp=tmp_path) for a in command))
    assert rc == 2 and "is not a file mjfinger recorded as its own" in one_error(err) and str(target.name) in err, err
    assert target.read_text() == "a user's file"


def test_replay_and_export_rerun_over_their_own_files(run_dir):
    """What they wrote joins the run's manifest, so a second run replaces it."""
    for _ in range(2):
        assert cli("replay", str(run_dir), "--exact", "--feedback", "60")[0] == 0
        assert cli("export", "opensim", str(run_dir))[0] == 0


@pytest.mark.parametrize("name,content,fragment", [
    ("notes.md", "# my notes\n", "exists and is not a report mjfinger generated"),
    ("clip.mp4", "a video", "expected a file ending .md"),
])
def test_a_report_never_replaces_a_users_file(tmp_path, batch_dir, name, content, fragment):
    target = tmp_path / name
    target.write_text(content)
    p = subprocess.run([sys.executable, "-m", "mjfinger.sensitivity", str(batch_dir), "--write", "--out", str(target)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and fragment in one_error(p.stderr), p.stderr
    assert target.read_text() == content


def test_render_force_replaces_a_named_file_and_only_then(tmp_path, run_dir):
    """A standalone video (outside a results folder) is not recorded as mjfinger's, so a
    second render to it is refused, with --force as the way to replace it."""
    out = tmp_path / "clip.mp4"
    assert cli("render", str(run_dir), "--out", str(out))[0] == 0
    rc, _, err = cli("render", str(run_dir), "--out", str(out))
    assert rc == 2 and "pass --force to replace it" in one_error(err)
    assert cli("render", str(run_dir), "--out", str(out), "--force")[0] == 0


def test_a_claimed_folder_makes_no_probe_folder(tmp_path, monkeypatch):
    """claimed_out_dir writes through its lock and one working folder, and no probe folder
    (the claim shows the parent can be written); a parent it cannot write in is still one
    UserError, and nothing is left."""
    import tempfile

    from mjfinger.core.errors import UserError
    from mjfinger.io import outdir

    made = []
    real = tempfile.mkdtemp
    monkeypatch.setattr(outdir.tempfile, "mkdtemp", lambda *a, **k: made.append(k.get("prefix", "")) or real(*a, **k))
    with outdir.claimed_out_dir(tmp_path / "case0001", False) as tmp:
        (tmp / "x.txt").write_text("1")
    assert made and not any(".probe-" in p for p in made) and all(".incomplete-" in p for p in made)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case0001"]

    def refuse(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(outdir.tempfile, "mkstemp", refuse)  # the lock cannot be made: the parent is not writable
    with pytest.raises(UserError, match="cannot write there"):
        with outdir.claimed_out_dir(tmp_path / "case0002", False):
            pass
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case0001"]


def test_a_new_case_in_a_claimed_batch_folder_is_placed_whole_or_not_at_all(tmp_path):
    """A batch's new case folder (claimed_out_dir in_claimed) appears with its files and its
    manifest, and no lock; if a folder with files appeared there while the case worked, that
    folder is left as it was, the case's working folder removed, and one UserError says so."""
    from mjfinger.core.errors import UserError
    from mjfinger.io import outdir

    with outdir.claimed_out_dir(tmp_path / "case0000", True, in_claimed=True) as tmp:
        (tmp / "summary.json").write_text("{}\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case0000"]  # no lock, no working folder left
    assert json.loads((tmp_path / "case0000" / MARKER).read_text())["files"] == ["summary.json"]
    with pytest.raises(UserError, match="something was written there while this case worked"):
        with outdir.claimed_out_dir(tmp_path / "case0001", True, in_claimed=True) as tmp:
            (tmp / "summary.json").write_text("{}\n")
            (tmp_path / "case0001").mkdir()
            (tmp_path / "case0001" / "theirs.txt").write_text("keep")
    assert (tmp_path / "case0001" / "theirs.txt").read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case0000", "case0001"]
    # an existing case folder (a case run again on resume) goes through the whole claim: replaced
    with outdir.claimed_out_dir(tmp_path / "case0000", True, in_claimed=True) as tmp:
        (tmp / "summary.json").write_text('{"again": 1}\n')
    assert json.loads((tmp_path / "case0000" / "summary.json").read_text()) == {"again": 1}
