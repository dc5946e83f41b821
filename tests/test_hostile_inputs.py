"""Hostile experiment files: every wrong shape is a clear error (exit 2, one error line
naming the file and key), never an internal error or a silent misread."""

import pytest

from mjfinger.cli import main

TABLE = 'unit = "N/m", status = "estimate", source = "test"'


def run(tmp_path, capsys, text, name="e.toml"):
    f = tmp_path / name
    f.write_text(text)
    code = main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video"])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    return code, lines


@pytest.mark.parametrize("value,fragment", [
    ("true", "expected a finite number"),  # a boolean is not a number (it ran as K = 1 N/m)
    ('"abc"', "expected a finite number"),
    ("[1, 2]", "expected a finite number"),
    ("nan", "expected a finite number"),
])
def test_a_table_value_of_the_wrong_type_is_refused(tmp_path, capsys, value, fragment):
    code, lines = _with_base(tmp_path, capsys, f"[model]\nK_N_per_m = {{ value = {value}, {TABLE} }}\n")
    assert code == 2 and len(lines) == 1 and fragment in lines[0] and "K_N_per_m" in lines[0], lines


def _with_base(tmp_path, capsys, body):
    from mjfinger.core.assets import EXPERIMENTS_DIR

    return run(tmp_path, capsys, f'[experiment]\nbase = "{EXPERIMENTS_DIR / "pinch.toml"}"\n' + body)


@pytest.mark.parametrize("body,fragment", [
    ('[model]\nK_N_per_mm = { value = 5.0, unit = "N/m", status = "estimate", source = "t" }\n',
     "did you mean 'model.K_N_per_m'?"),  # a typo must not become a new parameter
    ('[model]\nK_N_per_m = { value = 5.0, unit = "N/m", status = "estimate", source = "t", sorce = "x" }\n',
     "has the field 'sorce'"),
    ('[model]\nK_N_per_m = { value = 5.0, unit = "N/mm", status = "estimate", source = "t" }\n', "mjfinger expects"),
])
def test_a_misspelt_table_is_refused(tmp_path, capsys, body, fragment):
    code, lines = _with_base(tmp_path, capsys, body)
    assert code == 2 and len(lines) == 1 and fragment in lines[0], lines


def test_a_new_key_close_to_a_parameter_needs_its_opt_in(tmp_path, capsys):
    body = '[model]\nK_N_per_mm = { value = 5.0, unit = "N/m", status = "estimate", source = "t", new = true }\n'
    code, lines = _with_base(tmp_path, capsys, body)
    assert code == 0 and not lines, lines


@pytest.mark.parametrize("base,fragment", [
    ("5", "experiment.base = 5; expected the file name"),
    ('""', "expected the file name"),
    ("[1]", "expected the file name"),
    ('{ value = 7, unit = "-", status = "paper", source = "x" }', "expected the file name"),
])
def test_an_experiment_base_that_is_not_a_file_name_is_refused(tmp_path, capsys, base, fragment):
    code, lines = run(tmp_path, capsys, f"[experiment]\nbase = {base}\n")
    assert code == 2 and len(lines) == 1 and fragment in lines[0], lines


def test_a_long_chain_of_bases_is_refused_before_the_recursion_limit(tmp_path, capsys):
    for i in range(1200):
        (tmp_path / f"b{i}.toml").write_text(f'[experiment]\nbase = "b{i + 1}.toml"\n')
    code = main(["run", str(tmp_path / "b0.toml"), "--out", str(tmp_path / "r"), "--no-video"])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and "a chain of more than 32 experiment.base files" in lines[0], lines


def test_a_base_cycle_is_refused(tmp_path, capsys):
    (tmp_path / "a.toml").write_text('[experiment]\nbase = "b.toml"\n')
    (tmp_path / "b.toml").write_text('[experiment]\nbase = "a.toml"\n')
    code = main(["run", str(tmp_path / "a.toml"), "--out", str(tmp_path / "r"), "--no-video"])
    assert code == 2 and "forms a cycle" in capsys.readouterr().err


@pytest.mark.parametrize("target,sets,fragment", [
    ("pinch", ["model.fibre_length_mm.FDS=100"], "sets the Hill muscles, but model.muscles = none"),
    ("pinch", ["model.muscle.fp_max=0.5"], "sets the Hill muscles"),
    ("pinch", ["model.muscle.optimal_posture_deg.pip=30"], "sets the Hill muscles"),
    ("pinch", ["trajectory.column_map=mp_flex=MCP"], "is read with an OpenSim .mot/.sto trajectory"),
    ("CSV", ["trajectory.column_map=mp_flex=MCP"], "is read with an OpenSim .mot/.sto trajectory"),
])
def test_a_setting_that_would_be_ignored_is_refused(tmp_path, capsys, target, sets, fragment):
    """Every key with no effect in the run is refused, as the compiled and analytic-only
    keys already were: a Hill-muscle parameter without model.muscles = hill, a column map
    on anything but an OpenSim motion file."""
    if target == "CSV":
        target = str(tmp_path / "t.csv")
        (tmp_path / "t.csv").write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n"
                                        + "".join(f"{k * 1e-3},20,0,20,20\n" for k in range(5)))
    argv = ["run", target, "--out", str(tmp_path / "r"), "--no-video"]
    for s in sets:
        argv += ["--set", s]
    code = main(argv)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and fragment in lines[0], lines


def test_the_same_settings_act_where_they_act(tmp_path, capsys):
    code = main(["run", "pinch", "--out", str(tmp_path / "r"), "--no-video", "--set", "model.muscles=hill",
                 "--set", "model.fibre_length_mm.FDS=80"])
    assert code == 0, capsys.readouterr().err


@pytest.mark.parametrize("body,fragment", [
    # a 1 N/m pulp under 5 N: the plate would stand 5 m inside the fingertip (it ran, "ok")
    ("[load]\ntarget_force_N = 5\nstiffness_N_per_m = 1\n", "the pulp would be compressed 5e+03 mm"),
    # 3 N x 100 = 300 N: load.force_scale carried the load past the domain its own key enforces
    ("[load]\ntarget_force_N = 3\nforce_scale = 100\n", "load.target_force_N scaled reach 300 N"),
    # a TOML file has types (a table's quoted value was refused; a bare one ran as 500 N/m)
    ('[model]\nK_N_per_m = " 5e2 "\n', "'model.K_N_per_m' = ' 5e2 ' is a string; expected a finite number, written without quotes"),
    ('[solver]\nreserves = "true"\n', "'solver.reserves' = 'true' is a string; expected true or false, written without quotes"),
])
def test_an_unphysical_or_quoted_value_is_refused_not_solved(tmp_path, capsys, body, fragment):
    code, lines = _with_base(tmp_path, capsys, body)
    assert code == 2 and len(lines) == 1 and fragment in lines[0], lines
    assert not (tmp_path / "r").exists()  # refused before a results folder


def test_a_scaled_tip_force_column_past_the_domain_is_refused(tmp_path, capsys):
    """150 N in the trajectory's own columns is within the domain; x 100 (the probe's
    15 kN, 'ok') is not."""
    rows = "\n".join(f"{k * 1e-3:.4f},{20 + 0.2 * k:.4f},0,{20 + 0.2 * k:.4f},20,0,0,150" for k in range(41))
    f = tmp_path / "tip.csv"
    f.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg,tip_fx_N,tip_fy_N,tip_fz_N\n" + rows + "\n")
    code = main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video", "--set", "load.force_scale=100"])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and "scaled reach 1.5e+04 N" in lines[0], lines
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("body,fragment", [
    ('[load]\nkind = "laser"\n', "load.kind = 'laser'; expected one of none, plate, finger_frame"),  # named load.direction before
    ('[load]\ndirection = "up"\n', "load.direction = 'up'; expected one of vertical, pad_normal"),  # was found mid-solve
])
def test_a_load_word_not_in_its_list_is_named_before_any_work(tmp_path, capsys, body, fragment):
    from mjfinger.core.assets import EXPERIMENTS_DIR

    f = tmp_path / "e.toml"
    f.write_text(f'[experiment]\nbase = "{EXPERIMENTS_DIR / "pinch.toml"}"\n' + body)
    code = main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video"])
    err = capsys.readouterr().err
    assert code == 2 and err.strip().splitlines() == [f"error: {f}: {fragment}"], err  # the one line: no solve started


def test_an_unnamed_column_is_said_to_be_one(tmp_path, capsys):
    """A trailing comma makes a column with no name: the warning says so, not 'column(s)  not read'."""
    rows = "".join(f"{k * 1e-3:.4f},{20 + 0.2 * k:.4f},0,{20 + 0.2 * k:.4f},20,\n" for k in range(41))
    f = tmp_path / "t.csv"
    f.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg,\n" + rows)
    assert main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video"]) == 0
    assert "'' (unnamed: a trailing or doubled separator?) not read" in capsys.readouterr().err
