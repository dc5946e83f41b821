"""The parameters file: provenance on every number, dotted keys, --set overrides."""

import math
from pathlib import Path

import pytest

from mjfinger import MUSCLES
from mjfinger.core.errors import ParameterError
from mjfinger.core.params import STATUSES, load_defaults

PARAMS = load_defaults()

INTERFACE_KEYS = [
    "hand.palm_elevation_deg", "hand.gravity_mps2", "load.force_scale", "model.moment_arm_source",
    "model.K_N_per_m", "model.chi_RB", "model.chi_UB", "model.beta_RB", "model.beta_UB", "solver.reserves",
    *[f"model.pcsa_m2.{m}" for m in MUSCLES],
    *[f"model.alpha_bounds.{a}" for a in ("LU", "UI", "LE")],
    *[f"model.alpha_prior.{a}" for a in ("LU", "UI", "LE")],
]


def test_every_parameter_has_unit_source_and_status():
    for key in PARAMS.keys():
        p = PARAMS[key]
        assert p.unit and p.source and p.status in STATUSES, key


def test_unsourced_values_have_a_sensitivity_range():
    for key in PARAMS.keys():
        p = PARAMS[key]
        if p.status in ("estimate", "calibrated") and isinstance(p.value, float):
            assert p.range is not None and p.range[0] <= p.value <= p.range[1], key


@pytest.mark.parametrize("key", INTERFACE_KEYS)
def test_interface_keys_exist(key):
    assert key in PARAMS


def test_table2_as_read_in_sources():
    # FDP rows: d 5.76 / y 7.5 is PIP; 8.32 / 8.32 with b_a 0.52, h_a 0.66 is MP
    assert PARAMS.value("excursion.FDP.pip_d") == 5.76 and PARAMS.value("excursion.FDP.pip_y") == 7.5
    assert PARAMS.value("excursion.FDP.mp_d") == 8.32 and PARAMS.value("excursion.FDP.mp_ha") == 0.66
    assert PARAMS.value("excursion.FDS.mp_d") == 9.56
    assert PARAMS.si("excursion.FDS.mp_d") == pytest.approx(9.56e-3)
    assert PARAMS.si("range_deg.pip")[1] == pytest.approx(math.radians(100))
    assert PARAMS.si("model.pcsa_m2.FDP") == pytest.approx(4.79e-4)


def test_overrides_parse_and_type_check():
    p = PARAMS.with_overrides({"model.K_N_per_m": "250", "solver.reserves": "true",
                               "model.alpha_bounds.LE": "[0.1, 0.4]", "model.moment_arm_source": "fixed"})
    assert p.value("model.K_N_per_m") == 250.0 and p.value("solver.reserves") is True
    assert p.value("model.alpha_bounds.LE") == [0.1, 0.4] and p.value("model.moment_arm_source") == "fixed"
    assert "--set" in p["model.K_N_per_m"].source
    assert PARAMS.value("model.K_N_per_m") != 250.0  # the original is unchanged


@pytest.mark.parametrize("key,value,match", [
    ("model.K_Nm", "3", "unknown parameter key 'model.K_Nm'; did you mean model.K_N_per_m"),
    ("model.K_N_per_m", "stiff", "expected a finite number"),
    ("model.K_N_per_m", "nan", "expected a finite number"),
    ("solver.reserves", "maybe", "expected true or false"),
    ("model.alpha_bounds.LU", "0.5", "expected a list of 2 finite numbers"),
    ("model.moment_arm_source", "spline", "expected one of mujoco, fixed, analytic"),
])
def test_bad_overrides_name_the_key(key, value, match):
    with pytest.raises(ParameterError, match=match.replace("(", r"\(").replace("[", r"\[")):
        PARAMS.with_overrides({key: value})


def test_bad_parameter_file_is_reported(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('[model]\nK = { value = 1.0, unit = "N/m", status = "guess", source = "x" }\n')
    with pytest.raises(ParameterError, match="status 'guess'"):
        load_defaults(f)
    f.write_text("[model\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_defaults(f)


def test_every_number_has_a_physical_domain_that_holds_its_value_and_range():
    """Issue 18: every parameter has a domain in parameters.toml (inline, or in
    [domains] for the keys experiment files define); defaults, sensitivity ranges and
    the built-in experiments' values lie inside it."""
    from mjfinger.config.experiment import BUILTIN, load_experiment

    sets = [load_defaults()] + [load_experiment(name).params for name in BUILTIN]
    for params in sets:
        for key in params.keys():
            p = params[key]
            numbers = p.value if isinstance(p.value, list) else [p.value]
            if isinstance(p.value, (str, bool)):
                continue
            dom = params.domain_of(key)
            assert dom is not None, f"{key} has no physical domain"
            assert all(dom[0] <= v <= dom[1] for v in numbers), key
            if p.range is not None:
                assert dom[0] <= p.range[0] <= p.range[1] <= dom[1], f"{key}: range {p.range} outside domain {dom}"


def test_what_one_case_checked_is_not_taken_for_another(tmp_path):
    """A sweep's cases start from one set of the file's parameters, and a key one case
    checked is not checked again (ParameterSet.learn_checks): a later case's bad value is
    still refused, and so is a file's bad value however often it is loaded."""
    from mjfinger.config.experiment import load_experiment
    from mjfinger.core.errors import UserError

    load_experiment("pinch", {"model.K_N_per_m": "1000"})
    with pytest.raises(UserError, match="model.K_N_per_m"):
        load_experiment("pinch", {"model.K_N_per_m": "-5"})
    load_experiment("pinch", {"model.K_N_per_m": "2000"})
    bad = tmp_path / "bad.toml"
    base = Path(__file__).resolve().parents[1] / "experiments" / "pinch.toml"
    bad.write_text(f'[experiment]\nbase = {{ value = "{base}", unit = "-", status = "estimate", source = "a test" }}\n'
                   '[model]\ncom_fraction.distal = 7.0\n')
    for _ in range(2):
        with pytest.raises(UserError, match="com_fraction.distal"):
            load_experiment(str(bad))
