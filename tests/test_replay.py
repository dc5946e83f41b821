"""Forward replay of computed tendon forces reproduces the motion."""

import json

import numpy as np
import pytest

from mjfinger import JOINTS
from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.dynamics.replay import range_of_motion, replay
from mjfinger.model.finger import Finger
from mjfinger.output.results import write_replay, write_results

FEEDBACK_HZ = 60.0  # above the ~35 Hz open-loop growth rate; suppresses round-off growth only (checked below)


@pytest.fixture(scope="module")
def pinch_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay") / "pinch"
    write_results(run_pipeline(load_experiment("pinch")), out, video=False)
    return out


def test_pinch_replays_with_negligible_feedback(pinch_dir):
    r = replay(pinch_dir, feedback_hz=FEEDBACK_HZ)
    assert r.metrics["range_of_motion"]["left"] is False  # tracking: within the ranges the run respects
    m = r.metrics
    assert m["rms_deg"] < 0.1 and m["max_deg"] < 0.5
    assert m["tip_force_max_N"] < 0.01
    # the forces do the work: feedback stays below a millionth of the joint moments
    assert m["feedback_max_relative"] < 1e-6
    write_replay(r, pinch_dir)
    s = json.loads((pinch_dir / "summary.json").read_text())
    assert s["replay"]["rms_deg"] == m["rms_deg"]
    assert (pinch_dir / "replay.csv").exists() and (pinch_dir / "replay.png").exists()


def test_open_loop_tracks_until_the_instability_amplifies_round_off(pinch_dir):
    """Open loop, errors grow at the rate the linearised dynamics predicts: the replay
    is exact at first, and the trial is unstable enough (amplification > 1e12) that
    no open-loop replay of it can stay within 0.1 deg.
    'Exact at first': in the 50 ms of rest the only error source is the solve's torque
    residual (summary residuals.torque_max_Nm, ~3e-11 N m), which accelerates the
    lightest joint (smallest diagonal of the mass matrix, the DIP's ~6e-7 kg m^2) by at
    most tau / M; over t that is 1/2 (tau / M) t^2 (~1.5e-6 deg at 30 ms). Bound: 10x that,
    for the growth (rate ~100/s, x e^3 over 30 ms) on top of it."""
    import mujoco

    from mjfinger.model.finger import Finger

    r = replay(pinch_dir, record=True)  # the open-loop measurement: its divergence recorded, not raised
    g = r.metrics["open_loop_stability"]
    rom = r.metrics["range_of_motion"]
    assert rom["left"] and rom["t_s"] > 0.03  # it flails out of the joints' ranges, after tracking exactly
    assert g["max_growth_rate_per_s"] > 0 and g["log10_amplification"] > 12
    early = r.t < 0.03
    tau_res = json.loads((pinch_dir / "summary.json").read_text())["residuals"]["torque_max_Nm"]
    f = Finger.load("mujoco")
    f.set_posture(r.q_ref[0])
    mujoco.mj_forward(f.model, f.data)  # the mass matrix of that posture
    M = np.zeros((f.model.nv, f.model.nv))
    mujoco.mj_fullM(f.model, f.data, M)
    bound = 10 * 0.5 * tau_res / float(np.min(np.diag(M)[f.dofadr])) * 0.03**2
    assert np.max(np.abs(r.q - r.q_ref)[early]) < bound


def test_random_smooth_trajectory_replays(tmp_path):
    rng = np.random.default_rng(11)
    t = np.arange(0, 0.5, 0.001)
    base = np.array([40.0, 0.0, 45.0, 30.0])
    amp = np.array([15.0, 8.0, 20.0, 15.0])
    freq = rng.uniform(0.8, 2.5, 4)
    phase = rng.uniform(0, 2 * np.pi, 4)
    q = base + amp * np.sin(2 * np.pi * freq * t[:, None] + phase)
    csv = tmp_path / "smooth.csv"
    lines = ["t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg"] + [",".join(f"{v:.10g}" for v in [ti, *qi]) for ti, qi in zip(t, q)]
    csv.write_text("\n".join(lines) + "\n")
    out = tmp_path / "run"
    res = run_pipeline(load_experiment(str(csv)))
    assert all(s == "ok" for s in res.status)
    write_results(res, out, video=False)
    r = replay(out, feedback_hz=FEEDBACK_HZ)
    assert r.metrics["rms_deg"] < 0.1 and r.metrics["max_deg"] < 0.5
    assert r.metrics["feedback_max_relative"] < 1e-6


def test_analytic_source_replays_through_joint_moments(tmp_path):
    out = tmp_path / "an"
    write_results(run_pipeline(load_experiment("pinch", {"model.moment_arm_source": "analytic"})), out, video=False)
    r = replay(out, feedback_hz=FEEDBACK_HZ)
    assert r.metrics["actuation"].startswith("equivalent joint moments")
    assert r.metrics["rms_deg"] < 0.1 and r.metrics["max_deg"] < 0.5


def test_rollout_engine_steps_as_the_python_engine(pinch_dir):
    """The compiled replay (mujoco.rollout, the load as the model's plate actuator) and the
    Python replay (the explicit load law) take the same steps until the first frame where
    the two load laws differ - the plate actuator also pushes just before contact, within
    (b/k) |dpen/dt| of the plate. Before it they agree to 1e-12 rad (the same MuJoCo
    operations); on the prescribed motion the laws differ by under 0.2 N (b = 1 N s/m times
    an approach speed of ~0.1 m/s) in at most 3 frames. The trial is cut at the end of the
    movement (0.2 s): open loop the 0.4 s pinch flails (errors of ~200 deg from 0.15 s on,
    both engines), and the Python engine's replay stops where it leaves every posture
    (0.216 s: an angle a turn away or a state no longer finite)."""
    short = pinch_dir.parent / "pinch_short"
    if not short.exists():
        write_results(run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.2"})), short, video=False)
    py = replay(short, engine="python", stability=False)
    ro = replay(short, engine="rollout", stability=False)
    assert "rollout" in ro.metrics["engine"] and "python" in py.metrics["engine"]
    differ = np.nonzero(np.abs(py.tip_force - ro.tip_force).max(axis=1) > 1e-9)[0]
    k = int(differ[0]) if len(differ) else len(py.t)
    assert k > 100  # the free approach: no load, both engines bit for bit
    assert np.max(np.abs(py.q[:k] - ro.q[:k])) < 1e-12
    law = ro.metrics["load_law"]
    assert law["difference_on_reference_max_N"] < 0.2 and law["frames_differing_on_reference"] <= 3
    with pytest.raises(Exception, match="rollout"):
        replay(short, engine="rollout", feedback_hz=60.0)


def test_rollout_applies_a_prescribed_force_as_the_python_engine_does(tmp_path):
    """A prescribed fingertip force (CSV tip_f* columns) is the controls of the model's
    fingertip motors under rollout and J^T f in Python: the replays agree to 1e-9 deg
    over a 50 ms trial (round-off of two summation orders, amplified open loop: 7.9e-11
    deg measured under MuJoCo 4.0.1, 1.6e-10 under 4.1.0; the same replay with the tip
    force halved ends 240 deg away, open loop)."""
    t = np.arange(0, 0.05, 0.0005)
    rows = "".join(f"{ti:.4f},{30 + 50 * ti:.6f},0,{30 + 40 * ti:.6f},20,0.1,0.05,0.5\n" for ti in t)
    csv = tmp_path / "pf.csv"
    csv.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg,tip_fx_N,tip_fy_N,tip_fz_N\n" + rows)
    out = tmp_path / "run"
    write_results(run_pipeline(load_experiment(str(csv))), out, video=False, figures=False)
    py = replay(out, engine="python", stability=False)
    ro = replay(out, engine="rollout", stability=False)
    assert np.max(np.abs(np.degrees(py.q - ro.q))) < 1e-9
    np.testing.assert_array_equal(py.tip_force, ro.tip_force)


def test_a_diverging_replay_leaves_no_mujoco_log_in_the_working_folder(pinch_dir, tmp_path, monkeypatch):
    """Open loop on the Python engine the pinch diverges and MuJoCo warns (bad
    accelerations). The warning is judged, named in the error, and never written to
    MUJOCO_LOG.TXT in the user's folder (MuJoCo's default)."""
    import mujoco

    from mjfinger.core.errors import ReplayDiverged

    monkeypatch.chdir(tmp_path)
    before = mujoco.get_mju_user_warning()
    with pytest.raises(ReplayDiverged):
        replay(pinch_dir, engine="python", stability=False)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert mujoco.get_mju_user_warning() is before  # the previous handler is back


def test_range_of_motion_names_the_first_joint_beyond_its_range():
    """Hand-made angles against the model's own ranges: 0.5 deg past a limit is within the
    1 deg tolerance, 2 deg past it is out, and the first such frame and joint are named."""
    m = Finger.load("mujoco").model
    lo, hi = np.degrees(m.jnt_range[[m.joint(j).id for j in JOINTS]]).T
    q = np.tile(np.radians((lo + hi) / 2), (5, 1))
    q[1, 3] = np.radians(hi[3] + 0.5)
    assert not range_of_motion(m, np.arange(5) * 0.01, q)["left"]
    q[3, 2] = np.radians(lo[2] - 2.0)
    q[4, 3] = np.radians(hi[3] + 5.0)
    rom = range_of_motion(m, np.arange(5) * 0.01, q)
    assert rom["left"] and rom["joint"] == JOINTS[2] and rom["t_s"] == 0.03
    assert abs(rom["angle_deg"] - (lo[2] - 2.0)) < 1e-9 and abs(rom["beyond_max_deg"] - 5.0) < 1e-9


def test_a_feedback_too_fast_for_the_step_says_so(tmp_path):
    """At 4 ms frames a 60 Hz loop has w h = 1.5: the discrete loop itself diverges, and
    the advice ('--feedback 60') was the command that failed. The message names the bound,
    and a bandwidth under it runs to the end (how well it tracks at such steps is its metrics')."""
    from mjfinger.core.errors import ReplayDiverged

    rows = "".join(f"{k * 0.004:.3f},{20 + 0.4 * k:.4f},0,{20 + 0.4 * k:.4f},20\n" for k in range(51))
    csv = tmp_path / "dt4.csv"
    csv.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n" + rows)
    out = tmp_path / "run"
    write_results(run_pipeline(load_experiment(str(csv))), out, video=False, figures=False)
    with pytest.raises(ReplayDiverged, match=r"w h = 1.5 > 1, unstable itself; the tracking replay"):
        replay(out, feedback_hz=60.0, stability=False)
    assert np.isfinite(replay(out, feedback_hz=39.0, stability=False).metrics["max_deg"])
