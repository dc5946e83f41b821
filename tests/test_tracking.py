"""The tracking replay (`mjfinger replay DIR`): its own physics step, the loop in C, and a
loud failure. Trials are written here as a user would write them (CSV), at the frame
rates and loads a user records, none tuned to."""

import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics import tracking_loop
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.dynamics.tracking import DEFAULT_FEEDBACK_HZ, DEFAULT_TIMESTEP_S, tracking_replay
from mjfinger.dynamics.tracking_loop import WH_BOUND, TrackInputs
from mjfinger.output.results import write_results

HOLD = np.array([45.0, 0.0, 45.0, 10.0])
START, END = np.array([10.0, 0.0, 10.0, 5.0]), np.array([60.0, 0.0, 70.0, 40.0])


def _min_jerk(t):
    s = np.clip(t, 0, 1)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _trial(path, rate_hz, q_of_t, force_of_t=None, duration=1.0):
    t = np.arange(0, duration + 1e-9, 1.0 / rate_hz)
    head = "t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg" + (",tip_fx_N,tip_fy_N,tip_fz_N" if force_of_t else "")
    rows = [head]
    for ti, qi in zip(t, q_of_t(t)):
        rows.append(",".join(f"{v:.10g}" for v in [ti, *qi, *(force_of_t(ti) if force_of_t else ())]))
    path.write_text("\n".join(rows) + "\n")
    return path


TRIALS = {  # name: (frame rate [Hz], angles [deg] of t, tip force [N] of t or None)
    "hold_5N_100Hz": (100, lambda t: np.tile(HOLD, (len(t), 1)), lambda t: (0.0, 0.0, 5.0)),
    "free_200Hz": (200, lambda t: START + (END - START) * (0.5 - 0.5 * np.cos(2 * np.pi * t))[:, None], None),
    "ramp_0_4N_50Hz": (50, lambda t: START + (END - START) * _min_jerk(t)[:, None], lambda t: (0.0, 0.0, 4.0 * t)),
    "slow_10Hz": (10, lambda t: START + (END - START) * _min_jerk(t)[:, None], None),
    "slow_1kHz": (1000, lambda t: START + (END - START) * _min_jerk(t)[:, None], None),
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("tracking")
    out = {}
    for name, (rate, q, f) in TRIALS.items():
        csv = _trial(root / f"{name}.csv", rate, q, f)
        out[name] = root / name
        write_results(run_pipeline(load_experiment(str(csv))), out[name], video=False)
    out["pinch"] = root / "pinch"
    write_results(run_pipeline(load_experiment("pinch")), out["pinch"], video=False)
    return out


@pytest.mark.parametrize("name", list(TRIALS) + ["pinch"])
def test_ordinary_trials_hold_within_the_issue_bounds(runs, name):
    """0.5 deg RMS and 2 deg max (the issue's bar for ordinary trials) with the defaults;
    each of these diverged in the exact mode's open loop and at its feedback bound."""
    m = tracking_replay(runs[name]).metrics
    assert m["passed"] and "diverged" not in m
    assert m["rms_deg"] < 0.5 and m["max_deg"] < 2.0
    assert m["engine"] == f"tracking loop, {tracking_loop.loop_status()}"
    assert m["wh"] < WH_BOUND


def test_a_static_hold_in_exact_equilibrium_stays_put_and_the_feedback_does_nothing(runs):
    """The oracle: forces that balance the moments with no motion. The only error source is
    the solve's torque residual (~1e-11 N m), which the loop (stiffness M w^2, ~1 N m/rad at
    the lightest joint) answers with ~1e-11 rad: the hold stays within 1e-6 deg over the
    whole second and the feedback's share of the moments stays below 1e-6."""
    m = tracking_replay(runs["hold_5N_100Hz"]).metrics
    assert m["max_deg"] < 1e-6
    assert m["feedback_max_relative"] < 1e-6 and m["feedback_share_rms"] < 1e-6
    assert m["open_loop_growth"]["max_rate_per_s"] > 100  # open loop this hold is unstable: the loop is what holds it


def _inputs(run_dir):
    """The model and loop inputs tracking_replay builds (captured from its call of track)."""
    from mjfinger.dynamics import tracking

    seen = {}
    real = tracking.track

    def spy(m, d, inp, div, engine="auto"):
        seen.update(m=m, inp=inp, q0=d.qpos.copy(), v0=d.qvel.copy(), div=div)
        return real(m, d, inp, div, engine=engine)

    tracking.track = spy
    try:
        tracking_replay(run_dir)
    finally:
        tracking.track = real
    return seen


def test_the_compiled_loop_and_a_plain_python_loop_of_the_same_equations_agree(runs):
    """The C loop against tracking_loop.track_python (the same MuJoCo calls and
    arithmetic, one by one): the same angles to 1e-10 deg on a loaded, moving trial."""
    if tracking_loop.loop_status() != "compiled":
        pytest.skip(f"no compiled loop here: {tracking_loop.loop_status()}")
    seen = _inputs(runs["ramp_0_4N_50Hz"])
    m, inp = seen["m"], seen["inp"]
    outs = []
    for fn in (tracking_loop.track_compiled, tracking_loop.track_python):
        d = mujoco.MjData(m)
        d.qpos[:], d.qvel[:] = seen["q0"], seen["v0"]
        outs.append(fn(m, d, inp, seen["div"]))
    c, p = outs
    assert c.stopped is None and p.stopped is None
    assert np.max(np.abs(np.degrees(c.q - p.q))) < 1e-10
    assert np.max(np.abs(c.u - p.u)) < 1e-10 * max(np.max(np.abs(p.u)), 1e-12) + 1e-15


def _second_order_loop(w, h, steps=4000):
    """The loop's error dynamics on their own (an inertia of 1, no other force), written from
    the definition: v' = v + h (w^2 e - 2 w v'), e' = e + h v' (damping implicit)."""
    e, v = 1.0, 0.0
    for _ in range(steps):
        v = (v - h * w * w * e) / (1 + 2 * w * h)
        e = e + h * v
    return abs(e)


def test_the_stability_bound_of_the_implicit_damping_loop():
    """WH_BOUND = 2 + 2 sqrt(2) from the Jury test: just inside it the error decays, just
    outside it grows - checked on the recursion written from the definition."""
    assert _second_order_loop(1.0, 0.98 * WH_BOUND) < 1e-3
    assert _second_order_loop(1.0, 1.02 * WH_BOUND) > 1e3


def test_the_c_loop_follows_the_definition_on_a_free_body():
    """A model with no force but the loop (a free hinge in zero gravity): the C loop's
    error decays exactly as the recursion written from the definition."""
    if tracking_loop.loop_status() != "compiled":
        pytest.skip(f"no compiled loop here: {tracking_loop.loop_status()}")
    m = mujoco.MjModel.from_xml_string('<mujoco><option gravity="0 0 0" timestep="0.001" integrator="Euler"/>'
                                       '<worldbody><body><joint type="hinge" axis="0 1 0"/><geom size="0.1" mass="2"/>'
                                       "</body></worldbody></mujoco>")
    d = mujoco.MjData(m)
    d.qpos[0] = 1.0
    n, w = 200, 2 * np.pi * 50.0
    inp = TrackInputs(np.zeros((n + 1, 0)), np.zeros((n + 1, 1)), np.zeros((n + 1, 1)), 1, w)
    out = tracking_loop.track_compiled(m, d, inp, 10.0)
    assert abs(out.q[-1, 0] - _second_order_loop(w, 0.001, n)) < 1e-12


def test_a_replay_past_its_bound_exits_5_with_one_line_naming_frame_and_joint(runs):
    """20 Hz cannot hold a finger whose open-loop growth rate is ~500/s: exit 5, the first
    frame and joint named, advice that is neither the setting tried nor one that cannot work."""
    run_dir = runs["hold_5N_100Hz"]
    r = subprocess.run([sys.executable, "-m", "mjfinger", "replay", str(run_dir), "--feedback", "20"],
                       capture_output=True, text=True)
    assert r.returncode == 5, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "frame" in lines[0] and any(j in lines[0] for j in ("mp_flex", "mp_add", "pip", "dip"))
    assert "--feedback 20" not in lines[0]
    s = json.loads((run_dir / "summary.json").read_text())["replay"]
    assert s["passed"] is False and s["max_error_deg"] == 2.0
    hz = float(lines[0].split("--feedback ")[1].split()[0])
    assert 2 * np.pi * hz > s["open_loop_growth"]["max_rate_per_s"]  # the advised loop beats the growth
    ok = subprocess.run([sys.executable, "-m", "mjfinger", "replay", str(run_dir), "--feedback", f"{hz:g}"],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr  # and it holds: the advice leads somewhere


def test_the_open_loop_measurement_exits_0_and_reports_its_divergence(runs):
    run_dir = runs["hold_5N_100Hz"]
    r = subprocess.run([sys.executable, "-m", "mjfinger", "replay", str(run_dir), "--open-loop"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    s = json.loads((run_dir / "summary.json").read_text())["replay"]
    assert s["diverged"]["t_s"] > 0 and "passed" not in s
    rows = (run_dir / "replay.csv").read_text().splitlines()
    assert 1 < len(rows) - 1 <= s["diverged"]["frame"] + 2  # replay.csv ends at the divergence, never a nan row
    assert "nan" not in "".join(rows).lower()


@pytest.mark.parametrize("args, expected", [
    (["--open"], "unrecognized option --open"),  # no abbreviation: it was --open-loop-muscles, silently
    (["--feedback", "2000", "--timestep", "0.001"], "past the loop's stability bound"),
    (["--open-loop", "--feedback", "60"], "has no feedback"),
    (["--open-loop", "--timestep", "0.001"], "steps at the run's frame interval"),
    (["--open-loop", "--max-error-deg", "1"], "judged by no bound"),
    (["--exact"], "--exact needs --feedback"),
    (["--timestep", "0"], "expected a physics step"),
    (["--max-error-deg", "nan"], "expected an angle error"),
    (["--engine", "rollout"], "serves the open-loop measurement"),
])
def test_replay_options_that_cannot_act_are_refused(runs, args, expected):
    r = subprocess.run([sys.executable, "-m", "mjfinger", "replay", str(runs["free_200Hz"]), *args],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.count("error:") == 1 and expected in r.stderr, r.stderr


def test_the_default_step_and_loop_sit_inside_the_bound():
    assert 2 * np.pi * DEFAULT_FEEDBACK_HZ * DEFAULT_TIMESTEP_S < 0.25 * WH_BOUND


@pytest.mark.parametrize("overrides, actuation", [
    ({"model.muscles": "hill"}, "Hill muscles driven by the run's excitations"),
    ({"model.moment_arm_source": "analytic"}, "equivalent joint moments"),
])
def test_a_hill_run_and_an_analytic_run_replay_through_their_own_actuation(tmp_path, overrides, actuation):
    """A Hill run's tracking replay drives its muscles by the run's excitations with the
    same loop on top; the analytic source acts as joint moments W^T F. Both hold the pinch."""
    out = tmp_path / "run"
    write_results(run_pipeline(load_experiment("pinch", overrides)), out, video=False, figures=False)
    m = tracking_replay(out).metrics
    assert actuation in m["actuation"]
    assert m["passed"] and m["rms_deg"] < 0.5 and m["max_deg"] < 2.0
    if "model.muscles" in overrides:
        assert 0.0 <= m["muscle_drive"]["excitation_clamped_fraction"] < 1.0
