"""The command line: output format of INTERFACE.md and `error:` lines for bad input."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from mjfinger import JOINTS, TENDONS
from mjfinger.cli import main


def run_cli(*args):
    """Run `python -m mjfinger` in a subprocess (what a user runs): (rc, stdout, stderr)."""
    p = subprocess.run([sys.executable, "-m", "mjfinger", *args], capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def test_moment_arms_json_matches_interface_and_model():
    rc, out, err = run_cli("moment-arms", "--posture", "45,0,50,20", "--source", "analytic", "--json")
    assert rc == 0, err
    report = json.loads(out)
    assert report["source"] == "analytic"
    assert report["posture_deg"] == {"mp_flex": 45.0, "mp_add": 0.0, "pip": 50.0, "dip": 20.0}
    assert set(report["excursion_mm"]) == set(TENDONS)
    assert all(set(report["moment_arm_mm"][t]) == set(JOINTS) for t in TENDONS)
    assert set(report["beta"]) == {"RB", "UB"}
    # values in mm: ES arm is -r_ES = -2.92 mm; LU at MP ~ -1.4 mm (docs/model.md, reading 3)
    assert report["moment_arm_mm"]["ES"]["pip"] == pytest.approx(-2.92)
    assert report["moment_arm_mm"]["LU"]["mp_flex"] == pytest.approx(-1.42, abs=0.01)
    assert report["excursion_mm"]["ES"] == pytest.approx(-2.92 * np.radians(50))


def test_moment_arms_negative_angle_and_table(capsys):
    assert main(["moment-arms", "--posture", "-5,0,10,10"]) == 0
    out = capsys.readouterr().out
    assert "FDP" in out and "W mp_flex [mm]" in out


@pytest.mark.parametrize("args", [
    ["capability", "--posture", "30,0,45,20", "--direction", "-1,0,-0.5", "--json"],
    ["capability", "--posture", "30,-5,45,20", "--direction", "-.5,1,0", "--json"],
    ["capability", "--posture", "-5,-5,45,20", "--direction", "0,-1,0", "--json", "--source", "analytic"],
    ["moment-arms", "--posture", "-5,-10,10,10", "--json"],
    ["moment-arms", "--json", "--posture", "-.5,0,10,10"],
])
def test_comma_lists_that_start_with_a_minus_are_values(args, capsys):
    """A list typed as a user types it (`--direction -1,0,-0.5`) is the option's value,
    not an unknown option (argparse alone reads it as one)."""
    assert main(args) == 0
    rep = json.loads(capsys.readouterr().out)
    if args[0] == "capability":
        d = np.array([float(v) for v in args[args.index("--direction") + 1].split(",")])
        # printed to 4 significant digits (mjfinger.io.frames.significant): half a unit of the 4th
        np.testing.assert_allclose(rep["direction_world"], d / np.linalg.norm(d), rtol=5e-4, atol=5e-5)
        assert rep["support_N"] >= rep["max_force_N"] - 1e-7
        np.testing.assert_allclose(rep["force_world_N"], rep["max_force_N"] * d / np.linalg.norm(d), rtol=1e-3, atol=1e-4)
    posture = args[args.index("--posture") + 1]
    assert list(rep["posture_deg"].values()) == pytest.approx([float(v) for v in posture.split(",")])


@pytest.mark.parametrize("posture,fragment", [
    ("45,0,50", "expected 4 comma-separated angles"),
    ("45,0,abc,20", "pip angle 'abc' is not a plain decimal number"),
    ("45,0,nan,20", "pip angle 'nan' is not a finite number"),
    ("45,0,inf,20", "pip angle 'inf' is not a finite number"),
    ("120,0,50,20", "mp_flex = 120 deg is outside the range of motion"),
    ("45,0,50,-30", "dip = -30 deg is outside the range of motion"),
    ("", "expected 4 comma-separated angles"),
])
def test_moment_arms_bad_posture(posture, fragment):
    rc, out, err = run_cli("moment-arms", "--posture", posture, "--json")
    assert rc == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and fragment in lines[0], err
    assert "Traceback" not in err


def test_missing_posture_and_unknown_source():
    for args, fragment in [(("moment-arms",), "--posture"), (("moment-arms", "--posture", "1,0,1,1", "--source", "spline"), "invalid choice")]:
        rc, _, err = run_cli(*args)
        assert rc == 2 and err.startswith("error:") and fragment in err and "Traceback" not in err


def test_fit_check_passes_on_the_committed_model_and_fails_a_missed_anatomy_target(capsys, monkeypatch):
    """`fit-tendons --check` on the committed routes: exit 0, every fit pair and every
    anatomy target met, one summary line on stderr. With a route that misses an anatomy
    target (the report replaced by one whose bone target fails) it exits 3 and names it."""
    from mjfinger.fitting import anatomy

    assert main(["fit-tendons", "--check"]) == 0
    out, err = capsys.readouterr()
    report = json.loads(out)
    assert report["verdict"]["pass"] and report["anatomy"]["targets"]["pass"]
    assert err.count("routes: up to") == 1
    real = anatomy.anatomy_report

    def failing(model, params, **kw):
        r = real(model, params, **kw)
        r["targets"] |= {"inside_bone_within": False, "pass": False}
        return r

    monkeypatch.setattr(anatomy, "anatomy_report", failing)
    assert main(["fit-tendons", "--check"]) == 3
    err = capsys.readouterr().err
    assert "error: fit-tendons --check: the routes miss the anatomy target (inside_bone_beyond_table2_demand_mm" in err

    def order_fails(model, params, **kw):  # the order target alone (it once crashed the message)
        r = real(model, params, **kw)
        r["targets"] |= {"order_within": False, "pass": False}
        return r

    monkeypatch.setattr(anatomy, "anatomy_report", order_fails)
    assert main(["fit-tendons", "--check"]) == 3
    assert "the routes miss the anatomy target (backtrack_mm " in capsys.readouterr().err


@pytest.mark.parametrize("user_setting", [None, "2"])
def test_the_command_holds_blas_to_one_thread_before_numpy_loads_unless_the_user_set_it(user_setting):
    """mjfinger.core.blas loads no numpy (so its setting can come first), and the command's
    entry sets each BLAS thread variable before numpy loads, keeping a user's own value."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    if user_setting is not None:
        env["OPENBLAS_NUM_THREADS"] = user_setting
    probe = ("import sys, os; import mjfinger.core.blas; assert 'numpy' not in sys.modules; "
             "import mjfinger.__main__; assert 'numpy' in sys.modules; "
             "print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [user_setting or "1", "1"]
