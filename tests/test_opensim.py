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


@pytest.fixture(scope="module")
def loaded(tmp_path_factory):
    """The default pinch (its plate load) exported: the setups, the load and the tools."""
    from mjfinger.output.opensim_export import export_opensim

    run = tmp_path_factory.mktemp("osim") / "pinch"
    write_results(run_pipeline(load_experiment("pinch")), run, video=False, figures=False)
    out, report = export_opensim(run)
    return run, out, report


def test_opensims_tools_run_on_the_export_as_is_from_anywhere(loaded, tmp_path):
    """setup_id.xml and its external loads, copied elsewhere and run from there by
    OpenSim's InverseDynamicsTool: the run's joint moments within 0.1% of the largest
    (the rest is OpenSim's spline derivatives against mjfinger's Euler-consistent ones)."""
    import os
    import shutil

    run, out, _ = loaded
    copy = tmp_path / "moved"
    shutil.copytree(out, copy)
    shutil.rmtree(copy / "id_results")
    here = os.getcwd()
    try:
        os.chdir(copy)
        assert osim.InverseDynamicsTool("setup_id.xml").run()
    finally:
        os.chdir(here)
    table = osim.TimeSeriesTable(str(copy / "id_results" / "inverse_dynamics.sto"))
    fr = read_frames(run / "frames.csv")
    tau = np.stack([fr[f"tau_{j}_Nm"] for j in JOINTS], axis=1)
    got = np.stack([np.array(table.getDependentColumn(f"{j}_moment").to_numpy()) for j in JOINTS], axis=1)
    assert np.max(np.abs(got - tau)) < 1e-3 * np.max(np.abs(tau))
    assert np.max(np.abs(fr["tip_fz_N"])) > 0.5  # a loaded run: the exported load is what makes ID agree


def test_static_optimization_pulls_only_and_is_the_plain_qp(loaded):
    """StaticOptimization on setup_so.xml: every tendon force >= 0 (controls 0..1) and,
    frame by frame, within 1e-3 N of mjfinger's solution of the same plain problem
    (min sum (F / F_opt)^2 with the moments SO balanced), solved by Clarabel."""
    _, out, report = loaded
    tools = report["tools"]
    assert tools["frames"] == 801 and tools["external_loads"] and tools["activation_exponent"] == 2
    assert tools["static_optimization_min_force_N"] >= -1e-6
    assert tools["static_optimization_vs_plain_qp_max_N"] < 1e-3
    assert tools["static_optimization_moments_vs_id_max_Nm"] < 1e-4  # SO balanced (nearly) the ID tool's moments
    assert (out / "so_results" / "mjfinger_so_StaticOptimization_activation.sto").exists()


def test_static_optimization_with_exponent_3_is_mjfingers_activation3_plain_solve(tmp_path):
    """A run of solver.cost = activation3 exports setup_so.xml with activation exponent 3;
    OpenSim's StaticOptimization on it (its own optimiser) gives, frame by frame, the
    forces of mjfinger's Clarabel solve of the same plain criterion, sum (F / F_opt)^3,
    within 1e-3 N (the issue's bound; SO's convergence criterion is 1e-10)."""
    from mjfinger.output.opensim_export import export_opensim

    run = tmp_path / "a3"
    exp = load_experiment("pinch", {"solver.cost": "activation3", "trajectory.duration_s": "0.2"})
    write_results(run_pipeline(exp), run, video=False, figures=False)
    out, report = export_opensim(run)
    assert "<activation_exponent>3</activation_exponent>" in (out / "setup_so.xml").read_text()
    tools = report["tools"]
    assert tools["activation_exponent"] == 3.0 and tools["frames"] == 401
    assert tools["static_optimization_min_force_N"] >= -1e-6
    assert tools["static_optimization_vs_plain_qp_max_N"] < 1e-3


@pytest.mark.parametrize("exponent", [2.0, 3.0])
def test_the_plain_solve_is_the_optimum_of_its_problem(exponent):
    """Oracle for plain_static_optimisation: at random frames, scipy's SLSQP from the
    answer cannot lower sum (F / f_opt)^exponent, and the answer meets the moments and the
    bounds (to 1e-8: Clarabel's tolerances are 1e-10 and 1e-11)."""
    from scipy.optimize import minimize

    from mjfinger.dynamics.conic import plain_static_optimisation

    rng = np.random.default_rng(3)
    W = rng.normal(0, 0.008, size=(3, 11, 4))
    f_opt = rng.uniform(20, 150, size=11)
    F_true = rng.uniform(0, 0.3, size=(3, 11)) * f_opt
    tau = np.einsum("tij,ti->tj", W, F_true)
    F_all = plain_static_optimisation(W, tau, f_opt, exponent)
    for k, F in enumerate(F_all):
        assert np.max(np.abs(W[k].T @ F - tau[k])) < 1e-8 and F.min() > -1e-8 and np.all(F <= f_opt + 1e-8)
        cost = lambda x: float(np.sum((np.abs(x) / f_opt) ** exponent))
        res = minimize(cost, F, method="SLSQP", bounds=[(0, f) for f in f_opt],
                       constraints=[{"type": "eq", "fun": lambda x, k=k: W[k].T @ x - tau[k]}], options={"ftol": 1e-15})
        assert cost(F) <= res.fun * (1 + 1e-7) + 1e-12


def test_the_model_a_gui_user_opens(loaded):
    """Coordinates with MuJoCo's ranges, clamped, starting at the run's first frame;
    every body with display geometry; pull-only actuators with the muscles' strength;
    wrap cylinders as long as the finger is thick."""
    import mujoco

    from mjfinger.core.params import load_defaults
    from mjfinger.dynamics.extensor import ExtensorMechanism
    from mjfinger.model.finger import load_run_model

    run, out, report = loaded
    m = load_run_model(run)
    om = osim.Model(str(out / "index_finger.osim"))
    om.initSystem()
    fr = read_frames(run / "frames.csv")
    cs = om.getCoordinateSet()
    for j in JOINTS:
        c = cs.get(j)
        lo, hi = m.jnt_range[m.joint(j).id]
        assert (c.getRangeMin(), c.getRangeMax()) == pytest.approx((lo, hi)) and c.get_clamped()
        assert c.getDefaultValue() == pytest.approx(np.radians(fr[f"{j}_deg"][0]))
    text = (out / "index_finger.osim").read_text()
    for body in ("hand", "proximal", "middle", "distal"):
        assert f'<PhysicalOffsetFrame name="{body if body != "hand" else "metacarpal"}_bone_frame">' in text
    assert "<Sphere name=\"fingertip_pad_shape\">" in text
    f_max = dict(zip(("FDS", "FDP", "EC", "EI", "RI", "UI", "LU"), ExtensorMechanism.from_params(load_defaults()).max_forces()))
    fs = om.getForceSet()
    for t in TENDONS:
        a = osim.PathActuator.safeDownCast(fs.get(t))
        assert a.getMinControl() == 0.0 and a.getMaxControl() == 1.0
        if t in f_max:
            assert a.getOptimalForce() == pytest.approx(f_max[t])
    assert "<length>0.1</length>" not in text and mujoco.__version__
    lu = report["lu_coupling"]
    assert lu["lu_origin"] == "fdp" and lu["residual_max_Nm"] > 0  # reported, not hidden


def test_moment_arms_agree_over_the_whole_range_of_motion(loaded):
    """Over the export's own 7^4 grid, and over 500 random postures it never saw (the
    wraps' quadrants face the arcs MuJoCo wraps on the grid: an independent sample shows
    that this is the MuJoCo path, not a fit to the grid's nodes)."""
    import opensim as osim

    from mjfinger.model.finger import load_run_model
    from mjfinger.output.opensim_export import rom_agreement

    run, out, report = loaded
    assert max(report["rom_grid"]["moment_arm_max_difference_mm"].values()) < TOL_MM
    model = load_run_model(run)
    lo, hi = model.jnt_range[[model.joint(j).id for j in JOINTS]].T
    unseen = lo + (hi - lo) * np.random.default_rng(7).random((500, 4))
    fresh = rom_agreement(osim.Model(str(out / "index_finger.osim")), model, unseen)
    assert max(fresh["moment_arm_max_difference_mm"].values()) < TOL_MM


def test_a_round_trip_through_the_export_gives_the_same_moments(loaded, tmp_path):
    """OpenSim in, too: the exported kinematics.mot run with the exported ExternalLoads
    (`--set load.external_loads=`) reproduces the original run's joint moments, the
    plate's force now arriving as a force at its point in ground (1e-10 N m: the same
    rigid-body arithmetic; 5.8e-14 N m measured), and so its tendon forces."""
    run, out, _ = loaded
    exp = load_experiment(str(out / "kinematics.mot"), {"load.external_loads": str(out / "external_loads.xml")})
    again = run_pipeline(exp)
    before = read_frames(run / "frames.csv")
    tau = np.column_stack([before[f"tau_{j}_Nm"] for j in JOINTS])
    assert np.max(np.abs(again.inverse.tau - tau)) <= 1e-10
    for t in TENDONS:
        np.testing.assert_allclose(again.F[:, TENDONS.index(t)], before[f"F_{t}_N"], rtol=0, atol=1e-6, err_msg=t)


def test_the_evidence_routes_export_with_the_same_moment_arms(tmp_path):
    """The evidence routes (models/index_finger_evidence.xml, refitted without exemptions)
    in OpenSim: the same moment arms over the export's 7^4 grid and 200 random postures it
    never saw - OpenSim wraps them as MuJoCo does, so no wrap of theirs is forced by a side
    site (the fit's own penalty, checked here by the second engine)."""
    import opensim as osim

    from mjfinger.model.finger import load_run_model
    from mjfinger.output.opensim_export import export_opensim, rom_agreement

    run = tmp_path / "evidence"
    exp = load_experiment("pinch", {"load.kind": "none", "model.moment_arm_data": "evidence",
                                    "trajectory.duration_s": "0.2", "trajectory.move_end_s": "0.15"})
    write_results(run_pipeline(exp), run, video=False, figures=False)
    out, report = export_opensim(run)
    assert max(report["rom_grid"]["moment_arm_max_difference_mm"].values()) < TOL_MM
    model = load_run_model(run)
    assert model.nbody > 0 and 'index_finger_evidence' in (run / "model.xml").read_text()
    lo, hi = model.jnt_range[[model.joint(j).id for j in JOINTS]].T
    unseen = lo + (hi - lo) * np.random.default_rng(11).random((200, 4))
    fresh = rom_agreement(osim.Model(str(out / "index_finger.osim")), model, unseen)
    assert max(fresh["moment_arm_max_difference_mm"].values()) < TOL_MM


def test_a_lesioned_run_exports_its_rerouted_path_and_lost_muscle(tmp_path):
    """A run with FDS transferred along RI's whole path (model.transfer_route =
    recipient_path) and LU lost: the .osim's FDS path runs through RI's sites and matches
    MuJoCo's moment arms (0.3 mm, the export's bound), LU's actuator cannot pull
    (max_control 0), and StaticOptimization - which then leaves LU at 0 - agrees with
    mjfinger's plain solve without LU to 1e-3 N. (The default route, from FDS's own origin,
    shares RI's wrap cylinders from another side: one cylinder's quadrant serves both
    paths, and the export's arms differ by up to 0.14 mm - within its bound, but SO then
    solves a slightly other problem.)"""
    from mjfinger.output.opensim_export import export_opensim

    run = tmp_path / "lesion"
    exp = load_experiment("pinch", {"model.transfer": "FDS:RI", "model.lost": "LU", "trajectory.duration_s": "0.2",
                                    "model.transfer_route": "recipient_path"})
    write_results(run_pipeline(exp), run, video=False, figures=False)
    out, report = export_opensim(run)
    osim_text = (out / "index_finger.osim").read_text()
    lu = osim_text.split('<PathActuator name="LU">')[1].split("</PathActuator>")[0]
    fds = osim_text.split('<PathActuator name="FDS">')[1].split("</PathActuator>")[0]
    assert "<max_control>0</max_control>" in lu and "RI.mp_flex-D" in fds
    assert max(report["moment_arm_max_difference_mm"].values()) < TOL_MM
    tools = report["tools"]
    assert tools["static_optimization_vs_plain_qp_max_N"] < 1e-3
    names, rows = [], None
    sto = (out / "so_results" / "mjfinger_so_StaticOptimization_force.sto").read_text().splitlines()
    k = sto.index("endheader")
    names = sto[k + 1].split("\t")
    rows = np.array([[float(v) for v in line.split("\t")] for line in sto[k + 2:] if line.strip()])
    assert np.max(np.abs(rows[:, names.index("LU")])) < 1e-6


def test_the_passive_joint_moments_travel_as_coordinate_forces(tmp_path):
    """A run with the passive curves (and a linear spring and damping at the MP) exports
    them as ExpressionBasedCoordinateForces: OpenSim's own evaluation of each, at postures
    and speeds across the range, is MuJoCo's qfrc_passive (1e-9 N m), and the inverse
    dynamics agree as for the plain run; the same .osim without them disagrees by the
    passive moments (the check can fail)."""
    import mujoco

    from mjfinger.model.finger import Finger, load_run_model
    from mjfinger.output.opensim_export import export_opensim
    from mjfinger.output.opensim_tools import agreement

    sets = {"model.joint.passive": "exponential", "model.joint.stiffness_Nm_per_rad.mp_flex": "0.05",
            "model.joint.damping_Nms_per_rad": "0.002", "load.kind": "none"}
    run = tmp_path / "passive"
    write_results(run_pipeline(load_experiment("pinch", sets)), run, video=False, figures=False)
    out, report = export_opensim(run)
    assert report["inverse_dynamics_max_difference_relative"] < 1e-6
    text = (out / "index_finger.osim").read_text()
    assert text.count("<ExpressionBasedCoordinateForce") == 4
    model = load_run_model(run)
    finger = Finger(model)
    om = osim.Model(str(out / "index_finger.osim"))
    state = om.initSystem()
    cs = om.getCoordinateSet()
    forces = {j: osim.ExpressionBasedCoordinateForce.safeDownCast(om.getForceSet().get(f"passive_{j}")) for j in JOINTS}
    rng = np.random.default_rng(4)
    lo, hi = model.jnt_range[[model.joint(j).id for j in JOINTS]].T
    d = finger.data
    for q, v in zip(rng.uniform(lo, hi, (30, 4)), rng.normal(0, 2, (30, 4))):
        for j, qj, vj in zip(JOINTS, q, v):
            cs.get(j).setValue(state, float(qj), False)
            cs.get(j).setSpeedValue(state, float(vj))
        om.realizeVelocity(state)
        d.qpos[[model.jnt_qposadr[model.joint(j).id] for j in JOINTS]] = q
        d.qvel[finger.dofadr] = v
        mujoco.mj_forward(model, d)
        got = [forces[j].calcExpressionForce(state) for j in JOINTS]
        np.testing.assert_allclose(got, d.qfrc_passive[finger.dofadr], atol=1e-9)
    (tmp_path / "bare.osim").write_text(text.split("<ExpressionBasedCoordinateForce")[0] + "</objects></ForceSet></Model>\n"
                                        "</OpenSimDocument>\n")
    fr = read_frames(run / "frames.csv")
    from mjfinger.io.trajectory import Trajectory, euler_consistent_derivatives

    kin = euler_consistent_derivatives(Trajectory(fr["t_s"], np.radians(np.column_stack([fr[f"{j}_deg"] for j in JOINTS]))))
    pick = np.arange(0, len(kin.q), 40)
    bare = agreement(osim.Model(str(tmp_path / "bare.osim")), model, kin.q[pick], kin.v[pick], kin.a[pick])
    assert bare["inverse_dynamics_max_difference_relative"] > 1e-3


def test_the_collateral_ligaments_travel_as_path_springs(tmp_path):
    """A pinch with the MP collateral ligaments (taut once the MP passes 40 deg): the .osim
    holds one PathSpring per ligament, and OpenSim's inverse dynamics with them agrees with
    MuJoCo's, in frames where the ligaments pull (so the check is not empty)."""
    import mujoco

    from mjfinger.model.finger import load_run_model
    from mjfinger.model.passive import ligament_ids
    from mjfinger.output.opensim_export import export_opensim

    run = tmp_path / "lig"
    write_results(run_pipeline(load_experiment("pinch", {"model.joint.collateral": "ligaments", "load.kind": "none"})),
                  run, video=False, figures=False)
    out, report = export_opensim(run)
    assert (out / "index_finger.osim").read_text().count("<PathSpring") == 2
    assert report["inverse_dynamics_max_difference_relative"] < 1e-6
    model = load_run_model(run)
    d = mujoco.MjData(model)
    d.qpos[[model.jnt_qposadr[model.joint(j).id] for j in JOINTS]] = np.radians([45.0, 0.0, 50.0, 20.0])
    mujoco.mj_forward(model, d)
    ids = ligament_ids(model)
    assert np.all(d.ten_length[ids] > model.tendon_lengthspring[ids, 1])  # taut at the pinch's end posture
