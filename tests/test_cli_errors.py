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
    ("[trajectory]\nkind = { value = \"csv\", unit = \"-\", status = \"estimate\", source = \"x\" }\n"
     "file = { value = 5, unit = \"-\", status = \"estimate\", source = \"x\" }\n", "expected the trajectory's file name"),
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
    (["batch", "force-scale", "--out", "OUT", "--jobs", "two"], "is not a whole number"),
    (["batch", "force-scale", "--out", "OUT", "--jobs", "4_5"], "is not a whole number"),  # int() reads it as 45
    (["fit-tendons", "--only", "XX.pip"], "unknown crossing 'XX.pip'"),
    (["fit-tendons", "--anatomical", "--excursions-only"], "exclude each other"),
    (["frobnicate"], "invalid choice"),
    (["run", "pinch", "--out", "OUT", "--set", "=3"], "empty key"),
    (["fit-tendons", "--seed", "-1", "--only", "UI.mp_flex"], "a seed is a whole number >= 0"),  # numpy's ValueError
    (["fit-tendons", "--starts", "-1", "--only", "UI.mp_flex"], "expected a whole number >= 1"),  # an AssertionError
    (["batch", "SWEEP_SEED", "--out", "OUT"], "seed = -5; expected a whole number >= 0"),
    (["batch", "GRID_SEED", "--out", "OUT"], "[sweep] seed is read by the sampled modes, not by mode = 'grid'"),
    (["fit-tendons", "--check", "--starts", "5"], "--starts sets a refit; --check only measures"),  # ignored before
    (["fit-tendons", "--check", "--excursions-only"], "--excursions-only sets a refit"),
])
def test_bad_commands(tmp_path, args, fragment):
    sweep = tmp_path / "seed.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "random"\nsamples = 2\nseed = -5\n[random]\n"model.K_N_per_m" = [0.0, 5000.0]\n')
    grid = tmp_path / "grid.toml"
    grid.write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\nseed = 3\n[grid]\n"load.force_scale" = [1.0, 2.0]\n')
    args = [a.replace("NODIR", str(tmp_path / "nodir")).replace("OUT", str(tmp_path / "out")).replace("SWEEP_SEED", str(sweep))
            .replace("GRID_SEED", str(grid)) for a in args]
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


@pytest.mark.parametrize("args,fragment", [
    (["moment-arms", "--posture", "4_5,0,50,20"], "is not a plain decimal number"),
    (["moment-arms", "--posture", "\u0664\u0665,0,50,20"], "is not a plain decimal number"),  # Arabic-Indic 45
    (["moment-arms", "--posture", "45,0,0x32,20"], "is not a plain decimal number"),
    (["capability", "--posture", "45,0,45,10", "--direction", "0,0,-1_0"], "plain decimal numbers"),
    (["capability", "--posture", "45,0,45,10", "--direction", "\uff11,0,0"], "plain decimal numbers"),  # fullwidth 1
    (["run", "pinch", "--out", "OUT", "--set", "model.K_N_per_m=1_000"], "plain decimal number"),
    (["run", "pinch", "--out", "OUT", "--set", "model.K_N_per_m=0x10"], "plain decimal number"),
    (["replay", "OUT", "--feedback", "6_0"], "plain decimal number"),
])
def test_numbers_in_unusual_spellings_are_refused(tmp_path, capsys, args, fragment):
    """Python's float() and TOML read 4_5, Arabic-Indic and fullwidth digits, 0x32 as
    numbers: a user's text is taken only as a plain decimal number, else one error line."""
    from mjfinger.cli import main

    args = [str(tmp_path / "r") if a == "OUT" else a for a in args]
    code = main(args)
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and fragment in lines[0], err
    assert not (tmp_path / "r").exists()


def test_a_trajectory_cell_in_an_unusual_spelling_is_refused(tmp_path, capsys):
    from mjfinger.cli import main

    f = tmp_path / "t.csv"
    f.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n" + "".join(f"{k * 0.001},2_0,0,20,20\n" for k in range(5)))
    assert main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video"]) == 2
    err = capsys.readouterr().err
    assert "line 2, column 'mp_flex_deg': '2_0' is not a plain decimal number" in err


HEADER = "t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg"


def _rows(n, dt, extra=""):
    return "".join(f"{k * dt:.6g},20,0,20,20{extra}\n" for k in range(n))


@pytest.mark.parametrize("text,fragment", [
    (HEADER + "\n" + _rows(5, 1.0), "median frame interval is 1 s, outside the domain of trajectory.dt_s"),  # 1 s a frame
    (HEADER + "\n" + _rows(201, 0.5), "it looks like milliseconds"),  # a 100 ms trial at 2 kHz written in ms
    (HEADER + "\n" + _rows(5, 1e-6), "outside the domain of trajectory.dt_s"),
    (HEADER + ",tip_fx_n,tip_fy_N,tip_fz_N\n" + _rows(5, 1e-3, ",0,0,1"), "column 'tip_fx_n' is not 'tip_fx_N'"),
    (HEADER + ",Tip_Fx_N,tip_fy_N,tip_fz_N\n" + _rows(5, 1e-3, ",0,0,1"), "column 'Tip_Fx_N' is not 'tip_fx_N'"),
    ("T_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n" + _rows(5, 1e-3), "column 'T_s' is not 't_s'"),
    (HEADER.replace("pip_deg", "pip_degs") + "\n" + _rows(5, 1e-3), "column 'pip_degs' is not 'pip_deg'"),
    (HEADER + ",tip_fx_N,tip_fy_N,tip_fz_N\n" + _rows(5, 1e-3, ",0,0,1e300"), "a prescribed tip force of 1e+300 N"),
    (HEADER + ",tip_fx_N,tip_fy_N,tip_fz_N\n" + _rows(5, 1e-3, ",150,150,0"), "outside the physical domain [0, 200] N"),
])
def test_trajectory_units_names_and_loads_are_checked(tmp_path, capsys, text, fragment):
    """Silent misreads of a trajectory file: a frame interval outside trajectory.dt_s's
    domain (a trial in milliseconds, a frame a second), a column name that nearly matches
    (its data would be ignored: a run with no load), a tip force no finger can make."""
    from mjfinger.cli import main

    f = tmp_path / "t.csv"
    f.write_text(text)
    assert main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video"]) == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and fragment in lines[0], lines
    assert not (tmp_path / "r").exists()


def test_an_extra_column_is_said_to_be_unread(tmp_path, capsys):
    from mjfinger.cli import main

    f = tmp_path / "t.csv"
    f.write_text(HEADER + ",emg_fds\n" + "".join(f"{k * 5e-4:.6g},{20 + 0.05 * k:.4f},0,20,20,0.1\n" for k in range(61)))
    assert main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video"]) == 0
    assert "column(s) emg_fds not read" in capsys.readouterr().err


def test_a_mot_with_a_duplicated_coordinate_is_refused(tmp_path, capsys):
    from mjfinger.cli import main

    f = tmp_path / "ik.mot"
    f.write_text("Coordinates\nversion=1\ninDegrees=yes\nendheader\ntime\tmp_flex\tmp_add\tpip\tdip\tmp_flex\n"
                 + "".join(f"{k * 1e-3}\t20\t0\t20\t20\t40\n" for k in range(5)))
    assert main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video"]) == 2
    assert "column 'mp_flex' appears twice" in capsys.readouterr().err


def test_a_huge_or_broken_csv_cell_is_a_clear_error(tmp_path, capsys):
    from mjfinger.cli import main

    f = tmp_path / "t.csv"
    for row in ("0.001," + "1" * 10_000_000 + ",0,20,20", '0.001,"20,0,20,20'):
        f.write_text(HEADER + "\n0,20,0,20,20\n" + row + "\n0.002,20,0,20,20\n")
        assert main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video"]) == 2
        lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
        assert len(lines) == 1 and "line 3:" in lines[0], lines
