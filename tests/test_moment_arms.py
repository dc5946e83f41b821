"""docs/moment_arms.md: Table 2, the MJCF routes and published data side by side."""

import numpy as np

from mjfinger.study.moment_arms import build, published, sweeps


def test_the_sweeps_are_the_derivatives_of_the_excursions():
    """The analytic moment arm of the sweep equals the central difference of the analytic
    excursion along the swept joint (1e-6 mm: second-order error of a 1e-5 rad step)."""
    from mjfinger.core.params import load_defaults
    from mjfinger.model.readings import moment_arm_function

    fn = moment_arm_function(load_defaults().with_overrides({"model.moment_arm_source": "analytic"}))
    sw = sweeps()
    h = 1e-5
    for k, j in enumerate(("mp_flex", "mp_add", "pip", "dip")):
        for i in (5, 20, 40):
            q = np.zeros(4)
            q[k] = np.radians(sw[j]["angle_deg"][i])
            dq = np.zeros(4)
            dq[k] = h
            Ep, _ = fn((q + dq)[None])
            Em, _ = fn((q - dq)[None])
            fd = (Ep[0] - Em[0]) / (2 * h) * 1e3
            np.testing.assert_allclose(sw[j]["analytic"][i], fd, atol=1e-4)


def test_report_flags_the_implausible_arms_with_numbers():
    text = build(figure=None)
    assert "UI at the MP" in text and "18.8 mm" in text
    assert "Ketchum" in text and "LU under eq. (4i)" in text
    assert set(published()["ketchum1978"]["FDP"]) == {"mp_flex", "pip", "dip"}
    assert "| FDP | dip |" in text
    assert "Against MyoHand" in text and "Trend over flexion" in text


def test_measured_option_puts_the_mean_arm_on_the_measurement():
    """model.moment_arm_data = measured: for every measured flexor/joint the mean arm over
    range_deg, (E(hi) - E(lo)) / (hi - lo) from the excursion model itself, is the measured
    value (1e-12 m: the derivation is exact); every other coefficient keeps Table 2; the
    replaced ones are marked derived."""
    from mjfinger import JOINTS, TENDON_INDEX
    from mjfinger.core.params import load_defaults
    from mjfinger.model import measured_arms
    from mjfinger.model.excursion import ExcursionModel

    base = load_defaults().with_overrides({"model.moment_arm_source": "analytic"})
    meas = measured_arms.apply(base.with_overrides({"model.moment_arm_data": "measured"}))
    changed = set()
    for (t, j), (W, _) in measured_arms.measured_values().items():
        lo, hi = base.si(f"range_deg.{j}")
        q = np.zeros((2, 4))
        q[:, JOINTS.index(j)] = (lo, hi)
        E, _ = ExcursionModel.from_params(meas).evaluate(q)
        assert abs((E[1, TENDON_INDEX[t]] - E[0, TENDON_INDEX[t]]) / (hi - lo) - W) < 1e-12, (t, j)
        key = f"excursion.{t}.{measured_arms.JOINT_PREFIX[j]}_d"
        assert meas[key].status == "derived" and "Ketchum" in meas[key].source
        changed.add(key)
    assert len(changed) == 5  # FDS at MP and PIP, FDP at MP, PIP and DIP
    for key in base.keys():
        if key not in changed and key != "model.moment_arm_data":
            assert meas[key].value == base[key].value, key


def test_measured_option_runs_and_replays_under_both_sources(tmp_path):
    """End to end through the CLI: a run under the analytic source records the measured d
    in summary.json and replays; under the MJCF source the run's model is the measured
    routes'; the fixed-tendon model (fitted to Table 2) exits 2."""
    import json

    from mjfinger.cli import main

    out = tmp_path / "m"
    sets = ["--set", "model.moment_arm_data=measured", "--set", "model.moment_arm_source=analytic",
            "--set", "trajectory.duration_s=0.2", "--set", "trajectory.move_end_s=0.15"]
    assert main(["run", "pinch", "--out", str(out), "--no-video", *sets]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["parameters"]["excursion.FDP.dip_d"]["value"] > 5.0  # Table 2's 2.97 mm moved to the 6.5 mm mean
    assert main(["replay", str(out), "--exact", "--feedback", "60"]) == 0
    assert "replay" in json.loads((out / "summary.json").read_text())
    mj = tmp_path / "mj"
    assert main(["run", "pinch", "--out", str(mj), "--no-video", *sets[:2], *sets[4:]]) == 0
    assert 'model="index_finger_measured"' in (mj / "model.xml").read_text()
    assert main(["replay", str(mj), "--exact", "--feedback", "60"]) == 0
    assert main(["run", "pinch", "--out", str(tmp_path / "x"), "--no-video", "--set", "model.moment_arm_data=measured",
                 "--set", "model.moment_arm_source=fixed"]) == 2


def test_measured_routes_match_the_measured_excursions():
    """models/index_finger_measured.xml against the measured analytic model: the refitted
    flexor pairs within the fit tolerance (moment arm RMS <= 0.5 mm, max <= 1 mm), and its
    FDP DIP arm at DIP 40 deg within 1 mm of the measured model's (6.5 mm mean, not
    Table 2's 4.1)."""
    from mjfinger.core.params import load_defaults
    from mjfinger.fitting import report
    from mjfinger.model import measured_arms
    from mjfinger.model.excursion import ExcursionModel
    from mjfinger.model.finger import Finger

    p = measured_arms.apply(load_defaults().with_overrides({"model.moment_arm_data": "measured"}))
    rep = report.fit_report(p, source="mujoco_measured")
    for pair in ("FDS.mp_flex", "FDS.pip", "FDP.mp_flex", "FDP.pip", "FDP.dip"):
        assert rep["pairs"][pair]["W_rms_mm"] <= report.W_RMS_TOL_MM and rep["pairs"][pair]["W_max_mm"] <= report.W_MAX_TOL_MM
    q = np.radians([[0.0, 0.0, 0.0, 40.0]])
    _, W_mj = Finger.load("mujoco_measured").excursions_and_moment_arms(q, lu_origin="fixed")
    W_an = ExcursionModel.from_params(p).moment_arms(q)
    from mjfinger import TENDON_INDEX
    assert abs(W_mj[0, TENDON_INDEX["FDP"], 3] - W_an[0, TENDON_INDEX["FDP"], 3]) < 1e-3
