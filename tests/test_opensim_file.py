"""The .osim file is written without OpenSim installed (tests/test_opensim.py reads it
back with OpenSim when it is)."""

import json
import sys
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from mjfinger import JOINTS, TENDONS
from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.model.finger import load_model, load_run_model
from mjfinger.output.opensim_export import export_opensim, osim_xml
from mjfinger.output.results import write_results


def test_export_without_opensim_writes_the_files_and_says_it_did_not_check(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "opensim", None)  # `import opensim` raises ImportError
    run = tmp_path / "run"
    write_results(run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.22"})), run, video=False,
                  figures=False)
    out, report = export_opensim(run)
    assert report["checked"] is False and "not installed" in report["note"]
    assert json.loads((out / "export.json").read_text()) == report
    root = ET.parse(out / "index_finger.osim").getroot()
    assert [c.get("name") for c in root.iter("Coordinate")] == ["mp_add", "mp_flex", "pip", "dip"]
    acts = {a.get("name"): a for a in root.iter("PathActuator")}
    assert set(acts) == set(TENDONS) and set(JOINTS) <= {c.get("name") for c in root.iter("Coordinate")}
    m = load_run_model(run)
    for t, a in acts.items():  # one path point per MuJoCo site of the tendon, one PathWrap per wrap geom
        tid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, t)
        kinds = [m.wrap_type[w] for w in range(m.tendon_adr[tid], m.tendon_adr[tid] + m.tendon_num[tid])]
        assert len(list(a.iter("PathPoint"))) == sum(k == mujoco.mjtWrap.mjWRAP_SITE for k in kinds), t
        assert len(list(a.iter("PathWrap"))) == sum(k == mujoco.mjtWrap.mjWRAP_CYLINDER for k in kinds), t


def test_a_default_posture_at_a_limit_lies_inside_the_coordinate_range():
    """A run at 90 deg (pi/2) exported a clamped coordinate whose default lay 3e-7 rad past
    its range (the model's 1.570796): OpenSim refuses such a model."""
    m = load_model("mujoco")
    root = ET.fromstring(osim_xml(m, q0=np.radians([90.0, 20.0, 100.0, 90.0])).split("\n", 1)[1])
    coords = root.findall(".//Coordinate")
    assert len(coords) == 4
    for c in coords:
        lo, hi = (float(v) for v in c.find("range").text.split())
        assert lo <= float(c.find("default_value").text) <= hi, c.get("name")
