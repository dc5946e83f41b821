"""model.preset (mjfinger.config.presets), the relaxed eps reading it uses, and the
calibration that chose it (mjfinger.study.calibration)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from mjfinger.config import presets
from mjfinger.config.experiment import load_experiment

PRESET = {"model.preset": "physiological"}


def test_the_preset_sets_its_keys_and_says_so():
    params = load_experiment("pinch", PRESET).params
    for key, value in presets.PRESETS["physiological"].items():
        assert params.value(key) == value, key
        assert "model.preset = physiological" in params[key].source
    assert load_experiment("pinch").params.value("model.joint.passive") == "none"  # the paper's model by default


def test_a_key_the_preset_sets_given_beside_it_is_one_error_line(tmp_path):
    p = subprocess.run([sys.executable, "-m", "mjfinger", "run", "pinch", "--out", str(tmp_path / "o"), "--no-video",
                        "--set", "model.preset=physiological", "--set", "solver.cost=paper"],
                       capture_output=True, text=True, timeout=300)
    last = p.stderr.strip().splitlines()[-1]
    assert p.returncode == 2 and last == ("error: --set: model.preset = physiological sets solver.cost; drop it or the "
                                          "preset (model.preset = paper and the keys one by one)"), p.stderr
    assert not (tmp_path / "o").exists()
    p = subprocess.run([sys.executable, "-m", "mjfinger", "capability", "--posture", "45,0,45,10", "--json",
                        "--set", "model.preset=physiological", "--set", "model.joint.passive=none"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and "sets model.joint.passive" in p.stderr.strip().splitlines()[-1]


def test_the_relaxed_reading_leaves_the_bands_unstretched_at_the_relaxed_posture():
    """eps = literal eps minus its value at model.joint.rest_deg: 0 there (1e-15 m), and
    at another posture the literal difference (computed here from two literal solves)."""
    from mjfinger.dynamics.capability import CapabilityProblem

    sets = {"model.epsilon_reading": "relaxed"}
    params = load_experiment("pinch", sets).params
    rest = np.radians([params.value(f"model.joint.rest_deg.{j}") for j in ("mp_flex", "mp_add", "pip", "dip")])
    assert np.max(np.abs(CapabilityProblem(params, rest).eps)) < 1e-15
    q = np.radians([45.0, 0.0, 50.0, 20.0])
    literal = load_experiment("pinch").params
    expect = CapabilityProblem(literal, q).eps - CapabilityProblem(literal, rest).eps
    np.testing.assert_allclose(CapabilityProblem(params, q).eps, expect, atol=1e-15)


def test_leave_one_out_chooses_without_the_held_out_comparison():
    """Three candidates by hand: A agrees with a, b; B with c only; C with a, c. In sample
    A and C tie at 2 and the smaller distance (C) wins; held out, a is predicted by the
    best on {b, c} - every candidate has one, C's distance is smallest - and agrees;
    b by the best on {a, c}: C, which disagrees; c by the best on {a, b}: A, disagrees."""
    from mjfinger.study.calibration import _best

    verdicts = {"a": [True, False, True], "b": [True, False, False], "c": [False, True, True]}
    distance = {"a": [0.2, 1.0, 0.1], "b": [0.1, 1.0, 0.9], "c": [1.0, 0.3, 0.2]}
    ids = list(verdicts)
    assert _best(verdicts, distance, ids, 3) == 2
    held = {i: verdicts[i][_best(verdicts, distance, [x for x in ids if x != i], 3)] for i in ids}
    assert held == {"a": True, "b": False, "c": False}


def test_the_doc_refuses_a_preset_that_is_not_the_calibrations_choice(monkeypatch):
    from mjfinger.study.calibration import Calibration, check_the_preset

    cands = presets.candidates()
    k = cands.index({**presets.PHYSICAL, **presets.CHOSEN})
    cal = Calibration(cands, {"x": [False] * len(cands)}, {"x": [0.0] * len(cands)}, k, {"x": (k, False)}, [])
    check_the_preset(cal)  # the committed preset is the choice
    monkeypatch.setattr(presets, "CHOSEN", {**presets.CHOSEN, "solver.cost": "paper" if presets.CHOSEN["solver.cost"] != "paper"
                                                              else "minmax"})
    with pytest.raises(RuntimeError, match="set CHOSEN to the calibration's choice"):
        check_the_preset(cal)


def test_a_preset_run_replays_renders_and_exports(tmp_path):
    """The preset's run through every stage: replay with the forces doing the work, a video
    frame, and (with OpenSim installed) the export's inverse dynamics agreeing."""
    from mjfinger.dynamics.pipeline import run_pipeline
    from mjfinger.dynamics.replay import replay
    from mjfinger.output import render
    from mjfinger.output.results import write_results

    out = tmp_path / "p"
    summary = write_results(run_pipeline(load_experiment("pinch", {**PRESET, "trajectory.duration_s": "0.3"})), out,
                            video=False)
    assert summary["solver"]["failed_frames"] == 0 and summary["passive_moments_max_Nm"] > 0
    r = replay(out, feedback_hz=60.0)
    assert r.metrics["rms_deg"] < 0.1 and r.metrics["feedback_max_relative"] < 1e-6
    from mjfinger.io.frames import column_block, read_run_frames

    fr = read_run_frames(out, "test")
    model = render.scene_model((out / "model.xml").read_text(), summary)
    frame = next(iter(render.render_frames(model, fr["t_s"][:1], np.radians(column_block(fr, "q_deg"))[:1],
                                           column_block(fr, "F")[:1], ["rest"])))
    assert frame.std() > 5.0
    pytest.importorskip("opensim")
    from mjfinger.output.opensim_export import export_opensim

    _, report = export_opensim(out)
    assert report["inverse_dynamics_max_difference_relative"] < 1e-6
    assert json.loads((out / "opensim" / "export.json").read_text())["checked"]


def test_capability_under_the_preset_counts_the_passive_moments_at_its_own_posture():
    """The relaxed reading's reference is computed at the relaxed posture; the passive
    moments the LP holds are still those of the problem's posture (the curves' formula)."""
    from mjfinger.api import capability_params
    from mjfinger.dynamics.capability import CapabilityProblem
    from mjfinger.model.passive import passive_curves

    params = capability_params({"model.joint.passive": "exponential", "model.epsilon_reading": "relaxed"})
    q = np.radians([45.0, 0.0, 50.0, 20.0])
    prob = CapabilityProblem(params, q)
    curves = passive_curves(params)
    expect = [float(curves[j].model_moment(q[i])) for i, j in enumerate(("mp_flex", "mp_add", "pip", "dip"))]
    np.testing.assert_allclose(prob.passive, expect, atol=1e-12)
    assert abs(expect[0]) > 0.01
    prob.set_posture(np.radians([30.0, 5.0, 60.0, 30.0]))  # a second posture: the reference cached, the moments moved
    q2 = np.radians([30.0, 5.0, 60.0, 30.0])
    np.testing.assert_allclose(prob.passive, [float(curves[j].model_moment(q2[i])) for i, j in
                                              enumerate(("mp_flex", "mp_add", "pip", "dip"))], atol=1e-12)
