"""model.moment_arm_data = evidence: each tendon x joint pair from its source (mjfinger.model.moment_arm_data).

Oracles: MyoHand itself (models/myohand_arms.py recomputes the tables from MyoHand's own
files), numpy's polyfit as a second least-squares solver, the anatomy of the interossei
(which way each pulls, independent of any model), and the CLI end to end.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from mjfinger import JOINTS, TENDON_INDEX
from mjfinger.core.params import load_defaults
from mjfinger.model import measured_arms, moment_arm_data
from mjfinger.model.excursion import ExcursionModel

REPO = Path(__file__).resolve().parents[1]
T = TENDON_INDEX


def _evidence(**extra):
    return moment_arm_data.apply(load_defaults().with_overrides({"model.moment_arm_data": "evidence",
                                                                "model.moment_arm_source": "analytic", **extra}))


def _myohand():
    return tomllib.loads((REPO / "mjfinger/data/moment_arms.toml").read_text())["myohand"]


def test_myohand_tables_are_what_myohand_gives():
    """Every [myohand.*] table of moment_arms.toml is reproduced by the script from MyoHand's
    own files (models/myohand/, verbatim from myo_sim 2cef885) to the 0.001 mm printed."""
    out = subprocess.run([sys.executable, str(REPO / "models/myohand_arms.py")], capture_output=True, text=True,
                         check=True).stdout
    new, stored = tomllib.loads(out)["myohand"], _myohand()
    assert set(new) == {"mp_flex", "pip", "dip", "mp_add", "mp_add_over_flexion", "mp_add_flexed", "mp_add_segment"}
    assert new["mp_add_segment"].pop("quantity") == stored["mp_add_segment"]["quantity"]
    for table, rows in new.items():
        assert set(rows) == set(stored[table]) - ({"quantity"} if table == "mp_add_segment" else set()), table
        for key, values in rows.items():
            assert np.max(np.abs(np.asarray(values) - np.asarray(stored[table][key]))) < 5e-4, (table, key)


def test_adduction_signs_follow_the_anatomy():
    """The interossei and the lumbrical pull the index as anatomy says, whatever MyoHand's own
    convention: the first dorsal interosseous (RI) and the lumbrical (LU, radial side) abduct,
    the first palmar interosseous (UI) adducts - in the stored table and in the evidence model."""
    add = _myohand()["mp_add"]
    at0 = add["angle_deg"].index(0)
    assert add["RI"][at0] < -3 and add["LU"][at0] < -3 and add["UI"][at0] > 3  # mm: clearly, not by rounding
    W = ExcursionModel.from_params(_evidence(**{"model.lu_origin": "fixed"})).moment_arms(np.zeros(4))
    k = JOINTS.index("mp_add")
    assert W[T["RI"], k] < -3e-3 and W[T["LU"], k] < -3e-3 and W[T["UI"], k] > 3e-3


def test_myohand_coefficients_are_the_least_squares_fits():
    """Each MyoHand-sourced coefficient against numpy's polyfit (a second solver) on the
    table it comes from: W = b + 2 h x for the quadratic crossings (RI from 20 deg: its
    wrap jump below), the mean for Landsmeer I (EC, EI), with the ab/adduction terms'
    signs of eqs. (4a)-(4k). 1e-9 mm: two exact solutions of one least-squares problem."""
    myo, coef = _myohand(), moment_arm_data.myohand_coefficients()
    flex = myo["mp_flex"]
    phi = np.radians(flex["angle_deg"])
    for t in ("RI", "UI", "LU"):
        keep = phi >= (np.radians(20) if t == "RI" else 0.0)
        slope, b = np.polyfit(phi[keep], np.asarray(flex[t])[keep], 1)
        assert abs(coef[f"excursion.{t}.mp_b"][0] - b) < 1e-9 and abs(coef[f"excursion.{t}.mp_h"][0] - slope / 2) < 1e-9
    for t in ("EC", "EI"):
        assert abs(coef[f"excursion.{t}.mp_r"][0] + np.mean(flex[t])) < 1e-9
    add = myo["mp_add"]
    theta = np.radians(add["angle_deg"])
    for t, sign in moment_arm_data.ADDUCTION_SIGN.items():
        slope, b = np.polyfit(theta, sign * np.asarray(add[t]), 1)
        assert abs(coef[f"excursion.{t}.mp_ba"][0] - b) < 1e-9 and abs(coef[f"excursion.{t}.mp_ha"][0] - slope / 2) < 1e-9


def test_each_pair_takes_its_best_source():
    """Measured pairs: the mean arm over the joint's range is Ketchum's (to 1e-12 m, the
    closed form of measured_d); MyoHand pairs: the analytic arm at MyoHand's angles within
    the fit residual of Table 2's form (the largest, EI's constant arm against MyoHand's
    -9.2..-5.5 mm, is 1.9 mm); Table 2 pairs: the coefficients untouched."""
    ev, base = _evidence(**{"model.lu_origin": "fixed"}), load_defaults()
    em = ExcursionModel.from_params(ev)
    sources = moment_arm_data.pair_sources(ev)
    assert sum(s["status"] == "derived" for s in sources.values()) == 5
    assert sum(s["status"] == "model" for s in sources.values()) == 12
    for (t, j), (W, _) in measured_arms.measured_values().items():
        k = JOINTS.index(j)
        lo, hi = ev.si(f"range_deg.{j}")
        q = np.zeros((2, 4))
        q[:, k] = (lo, hi)
        E = em.excursion(q)[:, T[t]]
        assert abs((E[1] - E[0]) / (hi - lo) - W) < 1e-12
        assert sources[f"{t}.{j}"]["status"] == "derived"
    myo = _myohand()
    for pair, s in sources.items():
        t, j = pair.split(".")
        if s["status"] == "model":
            table = myo[j]
            ang = np.radians(table["angle_deg"])
            keep = ang >= np.radians(20) if pair == "RI.mp_flex" else np.ones(len(ang), bool)
            q = np.zeros((len(ang), 4))
            q[:, JOINTS.index(j)] = ang
            W = em.moment_arms(q)[:, T[t], JOINTS.index(j)] * 1e3
            assert np.max(np.abs(W[keep] - np.asarray(table[t])[keep])) < 1.9, pair
    for t in ("TE", "ES", "RB", "UB"):
        for key in base.keys():
            if key.startswith(f"excursion.{t}."):
                assert ev.value(key) == base.value(key)


def test_evidence_from_the_cli(tmp_path):
    """A run records every pair's source in summary.json and the coefficients with their
    status; under the MJCF source the run's model is the evidence routes' and replays; the
    fixed-tendon model, or a coefficient the choice sets also set by hand, exits 2."""
    from mjfinger.cli import main

    short = ["--set", "trajectory.duration_s=0.2", "--set", "trajectory.move_end_s=0.15"]
    out = tmp_path / "an"
    assert main(["run", "pinch", "--out", str(out), "--no-video", "--set", "model.moment_arm_data=evidence",
                 "--set", "model.moment_arm_source=analytic", *short]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["moment_arm_sources"]["UI.mp_flex"]["status"] == "model"
    assert s["moment_arm_sources"]["FDP.dip"]["status"] == "derived"
    assert s["moment_arm_sources"]["TE.dip"]["status"] == "paper"
    assert s["parameters"]["excursion.UI.mp_b"]["status"] == "model"
    assert s["parameters"]["excursion.UI.mp_b"]["value"] < 6.0  # Table 2's 18.76 mm gone
    # the replay drives the finger with the run's own (evidence, analytic) arms: with Table 2's
    # it drifted 3.9 deg RMS (11.6 deg at the DIP); with the run's it tracks as the Table 2 run does
    assert main(["replay", str(out), "--exact", "--feedback", "60"]) == 0
    assert json.loads((out / "summary.json").read_text())["replay"]["rms_deg"] < 1e-3
    mj = tmp_path / "mj"
    assert main(["run", "pinch", "--out", str(mj), "--no-video", "--set", "model.moment_arm_data=evidence", *short]) == 0
    assert 'model="index_finger_evidence"' in (mj / "model.xml").read_text()
    assert json.loads((mj / "summary.json").read_text())["mp_hinge_order"] == "flexion_first"  # MyoHand's order
    assert s["mp_hinge_order"] == "flexion_first"  # the analytic source simulates the same kinematics
    assert main(["replay", str(mj), "--exact", "--feedback", "60"]) == 0
    assert json.loads((mj / "summary.json").read_text())["replay"]["rms_deg"] < 1.0
    for bad in (["--set", "model.moment_arm_source=fixed"], ["--set", "excursion.UI.mp_b=5"]):
        assert main(["run", "pinch", "--out", str(tmp_path / "x"), "--no-video", "--set",
                     "model.moment_arm_data=evidence", *bad]) == 2


@pytest.mark.parametrize("data", ["table2", "evidence"])
def test_moment_arms_command_names_its_data(data, capsys):
    from mjfinger.cli import main

    assert main(["moment-arms", "--posture", "30,0,20,10", "--moment-arm-data", data, "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["moment_arm_data"] == data
    ui = rep["moment_arm_mm"]["UI"]["mp_flex"]
    assert (ui > 10.0) if data == "table2" else (ui < 6.0)  # 18.76 - 2 x 8.16 x 0.52 vs MyoHand's ~3.4 mm


def test_evidence_routes_check_reports_without_demands_or_exemptions():
    """`fit-tendons --check --moment-arm-data evidence` holds every path point to the plain
    targets (no Table 2 demand, no exempt crossing): UI's route, exempt under Table 2 (9.7 mm
    outside the finger there), lies inside the envelope; the RI and UI MP flexion pairs fit
    within tolerance; and the check exits 3 naming what it misses (docs/moment_arms.md says why)."""
    proc = subprocess.run([sys.executable, "-m", "mjfinger", "fit-tendons", "--check", "--moment-arm-data", "evidence"],
                          capture_output=True, text=True, cwd=REPO)
    rep = json.loads(proc.stdout)
    a = rep["anatomy"]
    assert a["demands"].startswith("none") and a["table2_bone_demand_mm"] == {} and a["table2_envelope_demand_mm"] == {}
    assert a["per_tendon"]["UI"]["beyond_table2_demand_mm"] <= a["targets"]["beyond_table2_demand_mm"]
    assert a["per_tendon"]["RI"]["beyond_table2_demand_mm"] <= a["targets"]["beyond_table2_demand_mm"]
    for pair in ("UI.mp_flex", "RI.mp_flex", "UI.mp_add", "RI.mp_add", "FDS.pip", "FDP.dip"):
        assert rep["pairs"][pair]["within_tolerance"], pair
    missed = not (rep["all_within_tolerance"] and a["targets"]["pass"])
    assert proc.returncode == (3 if missed else 0), proc.stderr
    if missed:
        assert proc.stderr.count("error:") == 1


def test_a_refit_changes_only_the_crossings_the_data_change():
    """changed_crossings (targets compared numerically) against what each choice says it sets:
    measured, the five measured flexor crossings; evidence, those and every MP crossing of the
    seven muscles MyoHand supplies (the Landsmeer I ones among them refitted exactly)."""
    from mjfinger.fitting.targets import changed_crossings

    base = load_defaults()
    measured = moment_arm_data.apply(base.with_overrides({"model.moment_arm_data": "measured"}))
    assert sorted(changed_crossings(base, measured)) == measured_arms.crossings()
    ev = moment_arm_data.apply(base.with_overrides({"model.moment_arm_data": "evidence"}))
    expected = set(measured_arms.crossings()) | {f"{t}.mp_flex" for t in moment_arm_data.MYOHAND_FLEXION} | \
        {f"{t}.mp_add" for t in moment_arm_data.ADDUCTION_SIGN}
    assert set(changed_crossings(base, ev)) == expected


def test_a_coefficient_the_run_sets_is_named_as_the_pairs_source():
    """--set excursion.TE.dip_r=2 under the evidence model: TE.dip is the run's own, not Table 2's."""
    p = moment_arm_data.apply(load_defaults().with_overrides({"model.moment_arm_data": "evidence",
                                                             "excursion.TE.dip_r": "2"}), {"excursion.TE.dip_r"})
    s = moment_arm_data.pair_sources(p)
    assert s["TE.dip"]["status"] == "set by the run" and "excursion.TE.dip_r = 2.0" in s["TE.dip"]["source"]
    assert s["ES.pip"]["status"] == "paper" and s["UI.mp_flex"]["status"] == "model"


def test_capability_says_which_moment_arms_it_used(capsys):
    from mjfinger.cli import main

    assert main(["capability", "--posture", "45,0,50,20", "--set", "model.moment_arm_data=evidence", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["moment_arm_data"] == "evidence" and "index_finger_evidence.xml" in rep["frame"]


def test_an_overloaded_run_gives_advice_that_works(tmp_path, capsys):
    """The disc rotation under the evidence MJCF routes overloads its muscles (the flexors'
    ab/adduction misfit, docs/moment_arms.md): the run exits 3 with one error line whose
    advice - rerun with model.max_activation = 1 and reserves - solves every frame when followed."""
    from mjfinger.cli import main

    ev = ["--set", "model.moment_arm_data=evidence"]
    assert main(["run", "disc", "--out", str(tmp_path / "a"), "--no-video", *ev]) == 3
    err = capsys.readouterr().err
    assert err.count("error:") == 1 and "status 'overload'" in err
    advice = err.split("rerun with ")[1].split(" (docs/")[0].split()
    assert advice == ["--set", "model.max_activation=1", "--set", "solver.reserves=true"]
    assert main(["run", "disc", "--out", str(tmp_path / "b"), "--no-video", *ev, *advice]) == 0
    solver = json.loads((tmp_path / "b" / "summary.json").read_text())["solver"]
    assert solver["failed_frames"] == 0 and solver["reserve_frames"] > 0


def test_myohand_segment_explains_its_adduction_slopes():
    """Mechanism oracle: for each MyoHand tendon that crosses both MP hinges with one straight
    segment from a metacarpal site, the small-angle slope -u_P u_D / (u_D - u_P) of that
    segment agrees with the slope of MyoHand's own differenced ab/adduction arms over +-15 deg
    (least squares) within 1 mm/rad (the segment is not perpendicular to the axis and the
    arms curve: UI's peaks mid-range), and FDS's is positive, as Table 2's form cannot carry
    in a crossing that turns with MP flexion (docs/moment_arms.md)."""
    myo = _myohand()
    theta = np.radians(np.asarray(myo["mp_add"]["angle_deg"], dtype=float))
    seg = {t: v for t, v in myo["mp_add_segment"].items() if t != "quantity"}
    assert {"FDS", "EC", "EI"} <= set(seg)
    for t, (u_p, u_d, slope) in seg.items():
        assert slope == pytest.approx(-u_p * u_d / (u_d - u_p), abs=2e-3), t
        differenced = np.polyfit(theta, np.asarray(myo["mp_add"][t], dtype=float), 1)[0]
        assert abs(slope - differenced) < 1.0, (t, slope, differenced)
    assert seg["FDS"][0] < 0 < seg["FDS"][1] and seg["FDS"][2] > 0
