"""Hill muscles (model.muscles = hill): MuJoCo's curves, their exact inverse, the
excitations through MuJoCo's activation step, and the run and replay with them.

References are independent of mjfinger.dynamics.muscles' formulas: MuJoCo's C functions
(mju_muscleGain/Bias/Dynamics) and MuJoCo's own stepping of the run's model.xml.
"""

import json

import mujoco
import numpy as np
import pytest

from mjfinger import MUSCLES
from mjfinger.config.experiment import load_experiment
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.muscles import MuscleArchitecture, architecture_of, muscle_actuators
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.dynamics.replay import replay
from mjfinger.io.frames import read_frames
from mjfinger.model.finger import Finger, load_model, load_run_model
from mjfinger.output.results import write_replay, write_results

HILL = {"model.muscles": "hill"}


@pytest.fixture(scope="module")
def arch():
    return MuscleArchitecture.from_params(load_defaults().with_overrides({"model.muscle.fp_max": 1.3}), load_model())


@pytest.fixture(scope="module")
def hill_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("hill") / "pinch"
    write_results(run_pipeline(load_experiment("pinch", overrides=HILL)), out, video=False)
    return out


def test_curves_are_mujocos(arch):
    """FL x FV and FP equal MuJoCo's mju_muscleGain / mju_muscleBias over lengths beyond
    both ends of the curves and speeds beyond +-vmax (1e-9 N: round-off of ~100 N forces)."""
    rng = np.random.default_rng(0)
    for i in range(len(MUSCLES)):
        prm, lr = arch.gainprm(i), arch.lengthrange[i]
        L = rng.uniform(lr[0] - 0.03, lr[1] + 0.03, 300)
        v = rng.uniform(-2, 2, 300) * arch.L0[i] * arch.vmax
        Ls, vs = np.tile(L[:, None], (1, 7)), np.tile(v[:, None], (1, 7))
        l, V = arch.normalised(Ls, vs)
        gain = -arch.F0[i] * arch.force_length(l)[:, i] * arch.force_velocity(V)[:, i]
        bias = -arch.F0[i] * arch.passive(l)[:, i]
        ref_g = [mujoco.mju_muscleGain(a, b, lr, 0.0, prm) for a, b in zip(L, v)]
        ref_b = [mujoco.mju_muscleBias(a, lr, 0.0, prm) for a in L]
        np.testing.assert_allclose(gain, ref_g, rtol=0, atol=1e-9)
        np.testing.assert_allclose(bias, ref_b, rtol=0, atol=1e-9)


def test_activation_inverts_the_tension(arch):
    """tension(activation(F)) = F wherever the muscle can produce F (1e-9 relative)."""
    rng = np.random.default_rng(1)
    l = rng.uniform(arch.lmin + 0.05, arch.lmax - 0.05, (200, 7))  # fibre lengths with active force
    L = arch.lengthrange[:, 0] + (l - arch.span[:, 0]) * arch.L0
    Ldot = rng.uniform(-0.3, 0.3, (200, 7)) * arch.L0 * arch.vmax
    a = rng.uniform(0, 1, (200, 7))
    F = arch.tension(a, L, Ldot)
    np.testing.assert_allclose(arch.activation(F, L, Ldot), a, rtol=1e-9, atol=1e-12)


def test_excitation_lands_on_the_next_activation(arch):
    """Stepping MuJoCo's activation dynamics (mju_muscleDynamics, Euler) from a[k] with
    u[k] gives a[k+1], rising and falling (1e-12)."""
    h = 5e-4
    t = np.arange(40) * h
    a = 0.3 + 0.25 * np.sin(2 * np.pi * 12 * t)[:, None] * np.linspace(0.2, 1, 7)
    u = arch.excitation(a, h)
    assert np.all((u >= 0) & (u <= 1))  # a slow enough change: realisable
    prm = np.array([arch.tau_act, arch.tau_deact, 0.0])
    for k in range(len(t) - 1):
        for i in range(7):
            nxt = a[k, i] + h * mujoco.mju_muscleDynamics(u[k, i], a[k, i], prm)
            assert abs(nxt - a[k + 1, i]) < 1e-12


def test_run_model_pulls_each_tendon_with_the_frames_force(hill_dir):
    """The run's model at a frame's state and activation: MuJoCo's muscle actuators pull
    each tendon with the frame's force (1e-7 N: frames.csv and model.mjb hold every
    double exact; the tolerance is round-off of the curves), and
    one MuJoCo step with the frame's excitation lands on the next frame's activation."""
    fr = read_frames(hill_dir / "frames.csv")
    m = load_run_model(hill_dir)  # model.mjb: the simulated model, every double exact (model.xml rounds to ~7 digits)
    assert len(muscle_actuators(mujoco.MjModel.from_xml_string((hill_dir / "model.xml").read_text()))) == 7
    ids = muscle_actuators(m)
    assert len(ids) == 7 and m.na == 7
    qadr = Finger(m).qadr
    d = mujoco.MjData(m)
    q = np.radians(np.stack([fr[f"{j}_deg"] for j in ("mp_flex", "mp_add", "pip", "dip")], axis=1))
    h = m.opt.timestep
    checked = 0
    for k in range(1, len(q) - 1, 80):
        a = np.array([fr[f"a_{mu}"][k] for mu in MUSCLES])
        u = np.array([fr[f"u_{mu}"][k] for mu in MUSCLES])
        d.qpos[qadr] = q[k]
        d.qvel[qadr] = (q[k] - q[k - 1]) / h  # Euler-consistent velocity (mjfinger.io.trajectory); nq = nv, qadr = dofadr
        d.act[m.actuator_actadr[ids]] = a
        d.ctrl[:] = 0.0
        d.ctrl[ids] = u
        mujoco.mj_forward(m, d)
        F = np.array([fr[f"F_{mu}_N"][k] for mu in MUSCLES])
        np.testing.assert_allclose(-d.actuator_force[ids], F, rtol=0, atol=1e-7)
        if np.all((u >= 0) & (u <= 1)):
            mujoco.mj_step(m, d)
            a_next = np.array([fr[f"a_{mu}"][k + 1] for mu in MUSCLES])
            np.testing.assert_allclose(d.act[m.actuator_actadr[ids]], a_next, rtol=0, atol=1e-12)
            checked += 1
    assert checked >= 3


def test_hill_run_summary_and_replays(hill_dir):
    s = json.loads((hill_dir / "summary.json").read_text())
    mus = s["muscles"]
    assert set(mus["architecture"]) == set(MUSCLES)
    assert mus["architecture"]["FDP"]["F0_N"] == pytest.approx(4.79e-4 * 3e5)
    assert mus["excitation_outside_0_1_frames"] >= 0
    arch = architecture_of(load_run_model(hill_dir))
    assert arch.L0[MUSCLES.index("FDP")] == pytest.approx(0.066, rel=1e-12)  # the model holds the sourced L0
    # the tendon-force replay of a Hill run is the replay without muscles: the same forces
    # through the same tendons (muscles turned into force motors), tracked to round-off
    r = replay(hill_dir, feedback_hz=60.0, stability=False)
    assert r.metrics["max_deg"] < 1e-4
    # open loop with the muscles: MuJoCo integrates the activations from the excitations;
    # at first (before the instability amplifies the clamped excitations) it follows the run
    rm = replay(hill_dir, open_loop_muscles=True)
    g = rm.metrics["open_loop_stability"]
    assert np.isfinite(g["max_growth_rate_per_s"]) and "activations" in g["note"]
    err = np.degrees(np.abs(rm.q - rm.q_ref)).max(axis=1)
    assert err[:20].max() < 1e-3
    assert 0.0 <= rm.metrics["muscles"]["excitation_clamped_fraction"] < 1.0
    # the interface: every replay writes replay.csv and summary.json "replay" (rms_deg, max_deg,
    # open_loop_stability); the muscle replay keeps a copy as "replay_muscles"
    write_replay(rm, hill_dir, also_as="replay_muscles")
    s = json.loads((hill_dir / "summary.json").read_text())
    assert {"rms_deg", "max_deg", "open_loop_stability", "muscles"} <= set(s["replay"])
    assert s["replay_muscles"] == s["replay"] and (hill_dir / "replay.csv").exists()


def test_passive_force_beyond_the_optimum_is_marked():
    """With MuJoCo's default passive curve (fpmax 1.3) the long flexors' passive tension
    in the extended start of the pinch exceeds the optimum's force: frames 'passive'."""
    res = run_pipeline(load_experiment("pinch", overrides={**HILL, "model.muscle.fp_max": 1.3}))
    assert "passive" in res.status
    k = res.status.index("passive")
    assert np.nanmin(res.activation[k]) < 0


def test_hill_needs_the_mjcf_tendons():
    from mjfinger.core.errors import UserError

    with pytest.raises(UserError, match="moment_arm_source = mujoco"):
        run_pipeline(load_experiment("pinch", overrides={**HILL, "model.moment_arm_source": "analytic"}))
