"""Every setting either acts or is refused (mjfinger.config.effects).

The registry is checked against the runs themselves, not against itself: every numeric
parameter the registry says acts in the pinch is perturbed and must change the run's
tendon forces, activations or moments; every key it says does nothing there must be
refused with exit 2 and one error line.
"""

import json

import numpy as np
import pytest

from mjfinger.cli import main
from mjfinger.config.effects import PARAMETER_SCOPES, experiment_key_reason, ineffective_reason, parameter_scope
from mjfinger.config.experiment import load_experiment
from mjfinger.core.assets import EXPERIMENTS_DIR
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.pipeline import run_pipeline

# Parameters that act, but not in the pinch's posture: the pinch holds MP ab/adduction at
# 0 deg, so its spring (stiffness x (0 - rest 0)) exerts nothing whatever its stiffness.
ACTS_ONLY_AWAY_FROM_THE_PINCH = {
    "model.joint.stiffness_Nm_per_rad.mp_add": "the pinch holds MP ab/adduction at rest",
    # caps on the tendon forces: the pinch's muscles stay below 13% of their strength, so a
    # cap the perturbation puts above that binds nowhere (test_a_force_cap_acts_where_it_binds)
    "model.max_activation": "a cap the 1 N pinch does not reach",
    "solver.max_stress_Pa": "a cap the 1 N pinch does not reach",
}


@pytest.mark.parametrize("key,factor", [("model.max_activation", 0.5), ("solver.max_stress_Pa", 0.5)])
def test_a_force_cap_acts_where_it_binds(key, factor):
    """The caps exempted above do act: put at half the pinch's largest activation (as an
    activation, or as a stress against the specific tension), the forces change."""
    ref = _signature({})
    a_max = float(np.nanmax(run_pipeline(load_experiment("pinch")).activation))
    value = factor * a_max * (load_defaults().si("model.muscle.specific_tension_Pa") if "stress" in key else 1.0)
    assert not np.array_equal(_signature({key: repr(value)}), ref)


def test_every_parameter_declares_where_it_acts():
    """The explicit opt-in: a parameter added to parameters.toml without a scope fails here."""
    undeclared = [k for k in load_defaults().keys() if parameter_scope(k) is None]
    assert not undeclared, undeclared
    assert all(scope in ("run", "scaled", "compiled", "analytic", "hill", "mot", "springs", "passive", "collateral")
               for _, scope in PARAMETER_SCOPES)


def _signature(overrides):
    res = run_pipeline(load_experiment("pinch", overrides))
    act = res.activation if res.activation is not None else np.zeros(1)
    return np.concatenate([np.nan_to_num(res.F).ravel(), np.nan_to_num(act).ravel(), res.inverse.tau.ravel()])


def _perturbed(p) -> str:
    v = float(p.value)
    lo, hi = p.domain if p.domain else (-np.inf, np.inf)
    for nv in (v * 1.2 if v else 0.1 * (hi - lo if np.isfinite(hi - lo) else 1), v * 0.8, v + 1.0):
        if lo <= nv <= hi and nv != v:
            return repr(nv)
    raise AssertionError(f"no perturbation of {p.key} inside its domain")


def test_every_parameter_said_to_act_changes_the_pinch():
    """Oracle: the run itself. Each numeric key whose scope acts in the default pinch
    (mujoco routes, no Hill muscles, no springs) is moved inside its domain; the tendon
    forces, activations or joint moments must change (exactly equal arrays = no effect)."""
    d = load_defaults()
    ref = _signature({})
    silent = []
    for k in d.keys():
        p = d[k]
        if isinstance(p.value, bool) or not isinstance(p.value, (int, float)) or k in ACTS_ONLY_AWAY_FROM_THE_PINCH:
            continue
        if ineffective_reason(k, "mujoco", "none", "mot", d) is not None:
            continue
        sig = _signature({k: _perturbed(p)})
        if sig.shape == ref.shape and np.array_equal(sig, ref):
            silent.append(k)
    assert not silent, f"said to act, but the pinch does not change: {silent}"


def _unchanged(target: str, base: dict, change: dict) -> bool:
    """Whether `change` on top of `base` leaves the target's tendon forces and joint moments exactly as they were."""
    ref = run_pipeline(load_experiment(target, base))
    moved = run_pipeline(load_experiment(target, {**base, **change}))
    return np.array_equal(np.nan_to_num(moved.F), np.nan_to_num(ref.F)) and np.array_equal(moved.inverse.tau, ref.inverse.tau)


def test_every_ligament_key_changes_a_run_with_the_ligaments():
    """Oracle: the run itself, with model.joint.collateral = ligaments (taut once the MP
    passes 40 deg: the pinch reaches 45). Each number moved inside its domain changes the
    pinch's joint moments or tendon forces; the lateral offset, which acts only in ab/adduction
    (the two ligaments mirror each other at none), the disc's."""
    d = load_defaults()
    on = {"model.joint.collateral": "ligaments"}
    silent = []
    for k in d.keys():
        if parameter_scope(k) != "collateral":
            continue
        if _unchanged("disc" if k.endswith("lateral_mm") else "pinch", on, {k: _perturbed(d[k])}):
            silent.append(k)
    assert not silent, f"said to act with the ligaments, but the run does not change: {silent}"


def test_every_passive_curve_key_changes_a_run_with_the_curves():
    """Oracle: the run itself, with model.joint.passive = exponential. Each number of the
    curves moved inside its domain changes the tendon forces, activations or joint moments
    of the pinch, or for the MP ab/adduction (0 in the pinch: the zone's edge) of the disc."""
    d = load_defaults()
    on = {"model.joint.passive": "exponential"}
    silent = []
    for k in d.keys():
        if parameter_scope(k) != "passive":
            continue
        target = "disc" if k.endswith(".mp_add") else "pinch"
        context, value = ({}, _perturbed(d[k]))
        if "_upper_deg." in k:  # the zone opened beyond the relaxed posture
            value = repr(d.value(k) + 5.0)
        if "_lower_deg." in k:  # the zone moved up, past the trial's first angles (its upper edge first)
            context = {k.replace("_lower_deg.", "_upper_deg."): repr(d.value(k) + 20.0)}
            value = repr(d.value(k) + 10.0)
        if _unchanged(target, {**on, **context}, {k: value}):
            silent.append(k)
    assert not silent, f"said to act with the curves, but the run does not change: {silent}"


@pytest.mark.parametrize("sets,fragment", [
    (["model.joint.passive_lower_deg.pip=20"], "model.joint.passive = none"),
    (["anatomy.envelope_radius_mm.proximal=12"], "is compiled into models/index_finger.xml"),
    (["anatomy.envelope_radius_mm.distal=8"], "is compiled into models/index_finger.xml"),
    (["model.joint.rest_deg.pip=40"], "stiffness_Nm_per_rad.pip = 0 (no spring, no moment)"),
    (["model.joint.rest_deg.mp_flex=10"], "stiffness_Nm_per_rad.mp_flex = 0"),
    (["model.joint.rest_deg.dip=10", "model.joint.stiffness_Nm_per_rad.pip=0.1"], "stiffness_Nm_per_rad.dip = 0"),
    (["excursion.FDP.mp_d=9"], "acts only through the analytic excursion model"),
])
def test_a_parameter_that_does_nothing_in_the_run_is_refused(tmp_path, capsys, sets, fragment):
    argv = ["run", "pinch", "--out", str(tmp_path / "r"), "--no-video"]
    for s in sets:
        argv += ["--set", s]
    code = main(argv)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and fragment in lines[0], lines
    assert not (tmp_path / "r").exists()


def test_a_spring_rest_posture_acts_with_its_stiffness():
    base = {"model.joint.stiffness_Nm_per_rad.pip": "0.1"}
    a = _signature(base)
    b = _signature({**base, "model.joint.rest_deg.pip": "45"})
    assert not np.array_equal(a, b)


def _experiment(tmp_path, body, base="pinch.toml"):
    f = tmp_path / "e.toml"
    f.write_text(f'[experiment]\nbase = "{EXPERIMENTS_DIR / base}"\n' + body)
    return f


@pytest.mark.parametrize("base,body,fragment", [
    # a finger-frame force in a plate experiment
    ("pinch.toml", "[load]\nnormal_N = { value = 5.0, unit = \"N\", status = \"estimate\", source = \"t\" }\n", "is read only with load.kind = finger_frame, but this experiment's load.kind = plate"),
    ("pinch.toml", "[load]\ntangential_N = { value = 1.0, unit = \"N\", status = \"estimate\", source = \"t\" }\n", "load.kind = finger_frame"),
    # a plate setting in the disc (a force in the finger's frame)
    ("disc.toml", "[load]\nstiffness_N_per_m = { value = 900.0, unit = \"N/m\", status = \"estimate\", source = \"t\" }\n", "is read only with load.kind = plate"),
    ("disc.toml", "[load]\ndirection = { value = \"pad_normal\", unit = \"-\", status = \"estimate\", source = \"t\" }\n", "load.kind = plate"),
    # the pinch generator holds DIP at dip_deg: a DIP ramp would be ignored
    ("pinch.toml", "[trajectory.end_deg]\ndip = { value = 40.0, unit = \"deg\", status = \"estimate\", source = \"t\" }\n", "is read only with trajectory.kind = disc"),
    ("pinch.toml", "[trajectory]\nfile = { value = \"x.csv\", unit = \"-\", status = \"estimate\", source = \"t\" }\n", "is read only with trajectory.kind = csv"),
    ("disc.toml", "[trajectory]\ndip_deg = { value = 10.0, unit = \"deg\", status = \"estimate\", source = \"t\" }\n", "is read only with trajectory.kind = pinch"),
    # a key nobody reads, plain or as a table without the opt-in
    ("pinch.toml", "[load]\nfrobnicate = 3.0\n", "is not a known parameter"),
    ("pinch.toml", '[model]\nsubject_mass_kg = { value = 70.0, unit = "kg", status = "estimate", source = "t" }\n',
     "is not a setting mjfinger reads; keep it as a record only with new = true"),
])
def test_an_experiment_key_the_experiment_does_not_read_is_refused(tmp_path, capsys, base, body, fragment):
    f = _experiment(tmp_path, body, base)
    code = main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video"])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and fragment in lines[0], lines


def test_a_record_only_key_needs_and_accepts_its_opt_in(tmp_path, capsys):
    body = '[model]\nsubject_mass_kg = { value = 70.0, unit = "kg", status = "estimate", source = "t", new = true }\n'
    f = _experiment(tmp_path, body)
    assert load_experiment(str(f)).params.value("model.subject_mass_kg") == 70.0


def test_a_prescribed_tip_force_leaves_no_load_key_acting(tmp_path, capsys):
    csv = tmp_path / "t.csv"
    csv.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg,tip_fx_N,tip_fy_N,tip_fz_N\n"
                   + "".join(f"{k * 1e-3},20,0,20,20,0,0,1\n" for k in range(20)))
    f = tmp_path / "e.toml"
    tab = 'unit = "-", status = "estimate", source = "t"'
    f.write_text(f'[trajectory]\nkind = {{ value = "csv", {tab} }}\nfile = {{ value = "t.csv", {tab} }}\n'
                 f'[load]\nkind = {{ value = "plate", {tab} }}\n')
    code = main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video"])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and "the trajectory file prescribes the fingertip force" in lines[0], lines


def test_experiment_key_reason_knows_every_builtin_key():
    """The built-in experiments read every key they set (no refusal of our own files)."""
    for name in ("pinch", "pinch-strong", "disc"):
        exp = load_experiment(name)
        kind, load = exp.params.value("trajectory.kind"), exp.params.value("load.kind")
        for k in exp.params.keys():
            if k not in load_defaults():
                assert experiment_key_reason(k, kind, load) is None, (name, k)


def test_dropping_a_files_load_by_set_is_the_users_choice():
    """--set load.kind=none on the pinch (a free motion, as the validation's active motion
    runs it) leaves the file's plate keys unread: the user chose that, it is not refused."""
    exp = load_experiment("pinch", {"load.kind": "none"})
    assert exp.params.value("load.kind") == "none"


@pytest.mark.parametrize("key_value", ["load.force_scale=3", "solver.reserves=true", "hand.gravity_mps2=20",
                                       "output.figure_format=svg", "trajectory.column_map=x"])
def test_capability_refuses_a_setting_it_has_nothing_to_act_on(capsys, key_value):
    """The probe's settings gave the identical 53.76 N: a static posture has no load, no
    trajectory, no gravity, no reserves, and its figure is always capability.png."""
    code = main(["capability", "--posture", "45,0,50,20", "--direction", "0,0,-1", "--set", key_value])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and "does not act in `mjfinger capability`" in lines[0], lines


def test_capability_takes_the_settings_that_act(capsys):
    """Tendon strength acts (weaker muscles, a smaller largest force), so it is not refused."""
    args = ["capability", "--posture", "45,0,50,20", "--direction", "0,0,-1", "--json"]
    assert main(args) == 0
    base = json.loads(capsys.readouterr().out)["max_force_N"]
    tension = load_defaults().si("model.muscle.specific_tension_Pa")
    assert main([*args, "--set", f"model.muscle.specific_tension_Pa={0.5 * tension!r}"]) == 0
    assert abs(json.loads(capsys.readouterr().out)["max_force_N"] - 0.5 * base) < 0.01 * base  # the LP is linear in F_max


def test_a_key_set_twice_with_two_values_is_refused(capsys):
    code = main(["capability", "--posture", "45,0,50,20", "--set", "model.K_N_per_m=100", "--set", "model.K_N_per_m=900"])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and "already set to '100'" in lines[0], lines


def test_force_scale_in_a_run_without_a_load_is_refused(tmp_path, capsys):
    f = tmp_path / "t.csv"
    f.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n"
                 + "".join(f"{k * 1e-3:.4f},{20 + 0.2 * k:.4f},0,{20 + 0.2 * k:.4f},20\n" for k in range(41)))
    code = main(["run", str(f), "--out", str(tmp_path / "r"), "--no-video", "--set", "load.force_scale=3"])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and "this run has none" in lines[0], lines
    assert not (tmp_path / "r").exists()
