"""An OpenSim user's fingertip force as input: `mjfinger run TRIAL.mot --set
load.external_loads=FILE.xml`. The joint moments are checked against MuJoCo's own
application of a force at a point (mj_applyFT, the oracle of tests/test_superposition.py),
for a force and point in ground and in the distal phalanx's frame; bad files are refused
with one line naming the file and what was expected."""

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from mjfinger.config.experiment import load_experiment
from mjfinger.core.errors import UserError
from mjfinger.dynamics.analysis_model import build_analysis_finger
from mjfinger.dynamics.pipeline import run_pipeline

N = 120  # frames: 0.12 s at 1 ms


def write_trial(folder, *, force_frame="ground", point_frame="distal", force=(0.0, 0.3, -1.2), point=(0.014, 0.0, -0.006),
                t_end=None, extra="", forces=1, flexion_deg=(30.0, 40.0)):
    """A trial (.mot: MP and PIP flexing from 20 deg by flexion_deg) and an ExternalLoads
    file with a constant force [N] and point [m] in the given frames; returns the two paths."""
    t = np.arange(N) * 1e-3
    s = t / t[-1]
    mot = folder / "trial.mot"
    mp, pip = flexion_deg
    rows = [f"{float(a)!r}\t{float(20 + mp * b)!r}\t0.0\t{float(20 + pip * b)!r}\t20.0" for a, b in zip(t, s)]
    mot.write_text("trial\nversion=1\ninDegrees=yes\nendheader\ntime\tmp_flex\tmp_add\tpip\tdip\n" + "\n".join(rows) + "\n")
    tl = np.linspace(0.0, t[-1] if t_end is None else t_end, 50)
    cols = ["time"] + [f"tip_v{a}" for a in "xyz"] + [f"tip_p{a}" for a in "xyz"]
    data = [[x, *force, *point] for x in tl]
    (folder / "loads.mot").write_text("loads\nversion=1\nendheader\n" + "\t".join(cols) + "\n"
                                      + "\n".join("\t".join(repr(float(v)) for v in r) for r in data) + "\n")
    one = (f'<ExternalForce name="tip"><applied_to_body>distal</applied_to_body>'
           f"<force_expressed_in_body>{force_frame}</force_expressed_in_body>"
           f"<point_expressed_in_body>{point_frame}</point_expressed_in_body>"
           f"<force_identifier>tip_v</force_identifier><point_identifier>tip_p</point_identifier>{extra}</ExternalForce>")
    xml = folder / "loads.xml"
    xml.write_text('<?xml version="1.0"?><OpenSimDocument Version="40600"><ExternalLoads name="l"><objects>'
                   + one * forces + "</objects><datafile>loads.mot</datafile></ExternalLoads></OpenSimDocument>")
    return mot, xml


def oracle_tau(exp, force_frame, point_frame, force, point):
    """The joint moments with the force applied by MuJoCo: tau(no load) - J_p^T f, the
    generalized force from mj_applyFT at the point, both turned into the world frame here."""
    bare = run_pipeline(load_experiment(str(exp.origin), {}))
    finger = build_analysis_finger(exp.params, exp.trajectory.dt)
    m, d = finger.model, finger.data
    dist = m.body("distal").id
    out = bare.inverse.tau.copy()
    for k, q in enumerate(exp.trajectory.q):
        finger.set_posture(q)
        R, x = d.xmat[dist].reshape(3, 3), d.xpos[dist]
        f = R @ np.array(force) if force_frame == "distal" else np.array(force)
        p = x + R @ np.array(point) if point_frame == "distal" else np.array(point)
        qfrc = np.zeros(m.nv)
        mujoco.mj_applyFT(m, d, f, np.zeros(3), p, dist, qfrc)
        out[k] -= qfrc[finger.dofadr]
    return out


@pytest.mark.parametrize("force_frame,point_frame,point,flexion_deg", [
    ("ground", "distal", (0.014, 0.0, -0.006), (30.0, 40.0)),  # a pulp point riding on the phalanx
    ("distal", "distal", (0.010, 0.002, -0.005), (30.0, 40.0)),  # a force turning with the phalanx
    # a point fixed in the world (OpenSim's export writes this), under a small motion: it
    # stays within 6 mm of the fingertip, on the phalanx (a point off it is refused, below)
    ("ground", "ground", (0.073, 0.0, 0.009), (3.0, 4.0)),
])
def test_the_moments_equal_mujocos_own_force_at_the_point(tmp_path, force_frame, point_frame, point, flexion_deg):
    """1e-10 N m: the same rigid-body arithmetic two ways (a force at the fingertip site
    plus the moment of its offset, against mj_applyFT at the point)."""
    force = (0.2, 0.3, -1.2)
    mot, xml = write_trial(tmp_path, force_frame=force_frame, point_frame=point_frame, force=force, point=point,
                           flexion_deg=flexion_deg)
    exp = load_experiment(str(mot), {"load.external_loads": str(xml)})
    res = run_pipeline(exp)
    expected = oracle_tau(exp, force_frame, point_frame, force, point)
    assert np.max(np.abs(res.inverse.tau - expected)) <= 1e-10
    assert np.max(np.abs(res.inverse.tau - run_pipeline(load_experiment(str(mot))).inverse.tau)) > 1e-3  # the load acts
    assert str(xml) in exp.trajectory.note and any(p.name == "loads.mot" for p in exp.inputs)


def test_force_scale_scales_the_external_force(tmp_path):
    mot, xml = write_trial(tmp_path)
    one = run_pipeline(load_experiment(str(mot), {"load.external_loads": str(xml)}))
    two = run_pipeline(load_experiment(str(mot), {"load.external_loads": str(xml), "load.force_scale": "2"}))
    np.testing.assert_allclose(two.inverse.tip_force, 2 * one.inverse.tip_force, rtol=0, atol=1e-15)


@pytest.mark.parametrize("change,message", [
    ({"t_end": 0.05}, "the load data span 0-0.05 s, but the trial has a frame at"),
    ({"force_frame": "proximal"}, "force_expressed_in_body = 'proximal'; expected one of ground, distal"),
    ({"extra": "<torque_identifier>tip_m</torque_identifier>"}, "a free moment on the fingertip is not a load"),
    ({"forces": 2}, "2 <ExternalForce> elements"),
    ({"force": (0.0, 0.0, 5e3)}, "outside the physical domain"),
    ({"point": (14.0, 0.0, -6.0)}, "expected metres"),
])
def test_a_bad_external_loads_file_is_refused_naming_it(tmp_path, change, message):
    mot, xml = write_trial(tmp_path, **change)
    with pytest.raises(UserError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_experiment(str(mot), {"load.external_loads": str(xml)})


@pytest.mark.parametrize("frame,point,message", [
    ("ground", (0.9, 0.0, 0.0), "lies 8"),  # 0.9 m: within the reader's metre, not on a 10 cm finger
    ("distal", (0.0, 0.0, -0.05), "from the fingertip; expected a point on the distal phalanx"),
])
def test_a_point_off_the_distal_phalanx_is_refused(tmp_path, frame, point, message):
    """A force 'on the distal phalanx' at a point far from it is a misread file (wrong
    body, frame or units), not a load: refused before any frame is solved."""
    mot, xml = write_trial(tmp_path, point_frame=frame, point=point)
    with pytest.raises(UserError, match=message):
        run_pipeline(load_experiment(str(mot), {"load.external_loads": str(xml)}))


def test_force_scale_cannot_carry_the_external_force_past_the_domain(tmp_path):
    """150 N is within the 200 N domain of a fingertip force; scaled by 2 it is not."""
    mot, xml = write_trial(tmp_path, force=(0.0, 0.0, -150.0))
    with pytest.raises(UserError, match=r"load.force_scale = 2: the ExternalForce scaled reach 300 N"):
        run_pipeline(load_experiment(str(mot), {"load.external_loads": str(xml), "load.force_scale": "2"}))


def test_missing_files_columns_and_bodies_are_named(tmp_path):
    mot, xml = write_trial(tmp_path)
    with pytest.raises(UserError, match="no such file"):
        load_experiment(str(mot), {"load.external_loads": str(tmp_path / "none.xml")})
    xml.write_text(xml.read_text().replace("tip_p</point", "tip_q</point"))
    with pytest.raises(UserError, match="no column 'tip_qx'"):
        load_experiment(str(mot), {"load.external_loads": str(xml)})
    xml.write_text(xml.read_text().replace(">distal</applied", ">middle</applied"))
    with pytest.raises(UserError, match="applied_to_body = 'middle'"):
        load_experiment(str(mot), {"load.external_loads": str(xml)})
    xml.write_text("<notxml")
    with pytest.raises(UserError, match="not an XML file"):
        load_experiment(str(mot), {"load.external_loads": str(xml)})


def test_the_cli_refuses_external_loads_without_a_mot_and_a_replay_of_them(tmp_path):
    """A built-in experiment reads no .mot: the key is refused, exit 2; a run with external
    loads cannot be replayed (the replay's motors act at the fingertip site): exit 2."""
    mot, xml = write_trial(tmp_path)
    cmd = [sys.executable, "-m", "mjfinger"]
    r = subprocess.run([*cmd, "run", "pinch", "--set", f"load.external_loads={xml}", "--out", str(tmp_path / "p")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("error:") and "load.external_loads" in r.stderr
    out = tmp_path / "run"
    r = subprocess.run([*cmd, "run", str(mot), "--set", f"load.external_loads={xml}", "--out", str(out), "--no-video"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([*cmd, "replay", str(out)], capture_output=True, text=True)
    assert r.returncode == 2 and "load.external_loads" in r.stderr and "Traceback" not in r.stderr
