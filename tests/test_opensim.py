"""`mjfinger export opensim`: the OpenSim model is the MuJoCo one (moment arms, inverse
dynamics), checked with OpenSim itself (pip install opensim; skipped without it)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from mjfinger import JOINTS, TENDONS
from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.io.frames import read_frames
from mjfinger.output.results import write_results

osim = pytest.importorskip("opensim")

TOL_MM = 0.3  # the bound on moment-arm agreement


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A free (no load) pinch exported: its inverse dynamics is the skeleton's alone."""
    from mjfinger.output.opensim_export import export_opensim

    run = tmp_path_factory.mktemp("osim") / "free"
    write_results(run_pipeline(load_experiment("pinch", {"load.kind": "none"})), run, video=False, figures=False)
    out, report = export_opensim(run)
    return run, out, report


def test_moment_arms_and_inverse_dynamics_agree_at_the_runs_frames(exported):
    _, out, report = exported
    assert report["checked"] and report["frames_checked"] >= 100
    for t in TENDONS:
        assert report["moment_arm_max_difference_mm"][t] < TOL_MM, t
        assert report["length_max_difference_mm"][t] < TOL_MM, t
    assert report["inverse_dynamics_max_difference_relative"] < 1e-6  # the same equations at the same states
    assert json.loads((out / "export.json").read_text()) == report


def test_the_osim_file_loads_and_opensims_own_tools_reproduce_the_run(exported, tmp_path):
    """The written files, read back by OpenSim: the model loads with mjfinger's coordinate
    and actuator names, and OpenSim's InverseDynamicsTool on kinematics.mot (its own
    spline derivatives, no filter) gives mjfinger's joint moments within 2% of the
    largest (the derivatives differ: mjfinger's are Euler-consistent differences)."""
    run, out, _ = exported
    model = osim.Model(str(out / "index_finger.osim"))
    model.initSystem()
    cs = model.getCoordinateSet()
    assert sorted(cs.get(i).getName() for i in range(cs.getSize())) == sorted(JOINTS)
    fs = model.getForceSet()
    assert sorted(fs.get(i).getName() for i in range(fs.getSize())) == sorted(TENDONS)
    tool = osim.InverseDynamicsTool()
    tool.setModel(model)
    tool.setCoordinatesFileName(str(out / "kinematics.mot"))
    tool.setLowpassCutoffFrequency(-1)
    fr = read_frames(run / "frames.csv")
    tool.setStartTime(float(fr["t_s"][0]))
    tool.setEndTime(float(fr["t_s"][-1]))
    excl = osim.ArrayStr()
    excl.append("Muscles")
    excl.append("Actuators")
    tool.setExcludedForces(excl)
    tool.setResultsDir(str(tmp_path))
    tool.setOutputGenForceFileName("id.sto")
    assert tool.run()
    table = osim.TimeSeriesTable(str(tmp_path / "id.sto"))
    labels = list(table.getColumnLabels())
    tau = np.stack([fr[f"tau_{j}_Nm"] for j in JOINTS], axis=1)
    scale = np.max(np.abs(tau))
    for i, j in enumerate(JOINTS):
        col = table.getDependentColumn(f"{j}_moment" if f"{j}_moment" in labels else j)
        got = np.array([col[k] for k in range(col.size())])
        inner = slice(5, -5)  # the spline's end conditions
        assert np.max(np.abs(got[inner] - tau[inner, i])) < 0.02 * scale, j


def test_export_from_the_command_line(exported):
    run, _, _ = exported
    p = subprocess.run([sys.executable, "-m", "mjfinger", "export", "opensim", str(run)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "moment arms within" in p.stdout and "Traceback" not in p.stderr
    mot = (run / "opensim" / "kinematics.mot").read_text()
    assert "inDegrees=yes" in mot and "time\tmp_flex\tmp_add\tpip\tdip" in mot
    sto = (run / "opensim" / "tendon_forces.sto").read_text().splitlines()
    assert sto[sto.index("endheader") + 1].split("\t") == ["time", *TENDONS]
