"""Malformed input through the command line: exit code, one `error:` line, no traceback,
no complete-looking output. (More cases: tests/test_cli.py, tests/test_run.py.)"""

import subprocess
import sys

import pytest


def cli(*args):
    p = subprocess.run([sys.executable, "-m", "mjfinger", *args], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


def assert_user_error(rc, err, fragment, code=2):
    assert rc == code, err
    lines = [l for l in err.strip().splitlines() if not l.startswith("mjfinger run") and not l.startswith("batch:")]
    assert lines and lines[-1].startswith("error:"), err
    assert fragment in err, err
    assert "Traceback" not in err


EXPERIMENT_CASES = [
    ("[trajectory\nkind = 1\n", "not valid TOML"),
    ("[trajectroy]\nkind = 'pinch'\n", "unknown section [trajectroy]"),
    ("[model]\nK_N_per_meter = 3.0\n", "'model.K_N_per_meter' = 3.0 is not a known parameter"),
    ("[model]\nK_N_per_m = { value = 3.0, unit = \"N/mm\", status = \"estimate\", source = \"x\" }\n", "mjfinger expects 'N/m'"),
    ("[model]\nK_N_per_m = { value = 3.0, unit = \"N/m\", status = \"guess\", source = \"x\" }\n", "status 'guess'"),
    ("[model]\nK_N_per_m = { value = 3.0, unit = \"N/m\" }\n", "needs status, source"),
    ("[model]\nK_N_per_m = 'stiff'\n", "expected a finite number"),
    ("[trajectory]\nkind = { value = \"spiral\", unit = \"-\", status = \"estimate\", source = \"x\" }\n", "trajectory.kind = 'spiral'"),
    ("[experiment]\nbase = \"missing.toml\"\n", "no such experiment file"),
    ("[model]\nmoment_arm_source = 'spline'\n", "expected one of mujoco, fixed, analytic"),
]


@pytest.mark.parametrize("text,fragment", EXPERIMENT_CASES)
def test_bad_experiment_files(tmp_path, text, fragment):
    f = tmp_path / "exp.toml"
    f.write_text(text)
    rc, _, err = cli("run", str(f), "--out", str(tmp_path / "out"), "--no-video")
    assert_user_error(rc, err, fragment)
    assert not (tmp_path / "out" / "frames.csv").exists()


def test_missing_trajectory_and_out_is_a_file(tmp_path):
    rc, _, err = cli("run", str(tmp_path / "none.csv"), "--out", str(tmp_path / "o"), "--no-video")
    assert_user_error(rc, err, "no such file")
    (tmp_path / "file").write_text("x")
    rc, _, err = cli("run", "pinch", "--out", str(tmp_path / "file"), "--no-video")
    assert_user_error(rc, err, "exists and is not a folder")


@pytest.mark.parametrize("args,fragment", [
    (["replay", "NODIR"], "frames.csv not found"),
    (["render", "NODIR"], "frames.csv not found"),
    (["replay", "NODIR", "--feedback", "fast"], "expected a bandwidth in Hz"),
    (["batch", "nosuch.toml", "--out", "OUT"], "no such sweep file"),
    (["batch", "force-scale", "--out", "OUT", "--jobs", "0"], "expected a positive number of processes"),
    (["batch", "force-scale", "--out", "OUT", "--jobs", "two"], "invalid int value"),
    (["fit-tendons", "--only", "XX.pip"], "unknown crossing 'XX.pip'"),
    (["fit-tendons", "--anatomical", "--excursions-only"], "exclude each other"),
    (["frobnicate"], "invalid choice"),
    (["run", "pinch", "--out", "OUT", "--set", "=3"], "empty key"),
])
def test_bad_commands(tmp_path, args, fragment):
    args = [a.replace("NODIR", str(tmp_path / "nodir")).replace("OUT", str(tmp_path / "out")) for a in args]
    rc, _, err = cli(*args)
    assert_user_error(rc, err, fragment)


@pytest.mark.parametrize("text,fragment", [
    ("[sweep]\nmode = 'grid'\n[grid]\n'load.force_scale' = [1.0]\n", "target is missing"),
    ("[sweep]\ntarget = 'pinch'\nmode = 'grid'\n[grid]\n'load.force_sacle' = [1.0]\n", "unknown parameter key 'load.force_sacle'"),
    ("[sweep]\ntarget = 'pinch'\n[griddle]\n", "unknown section [griddle]"),
])
def test_bad_sweep_files(tmp_path, text, fragment):
    f = tmp_path / "s.toml"
    f.write_text(text)
    rc, _, err = cli("batch", str(f), "--out", str(tmp_path / "b"))
    assert_user_error(rc, err, fragment)
    assert not (tmp_path / "b" / "cases.csv").exists()
