"""Co-contraction (mjfinger.dynamics.cocontraction): the antagonist moment per joint,
checked by hand and on a run against the moment arms mjfinger.moment_arms gives and the
run's own net moments."""

import json

import numpy as np

from mjfinger import JOINTS, TENDONS
from mjfinger.dynamics.cocontraction import antagonist_moment, joint_moments_by_side


def test_the_sides_and_the_antagonist_moment_by_hand():
    """One joint, three tendons: arms +10, -5 and 0 mm, forces 2, 3 and 7 N: flexing
    0.02 N m, extending 0.015 N m, antagonist 0.015 N m; a frame with an unknown force
    has no sides (NaN), and a joint turned by one side only has no antagonist."""
    W = np.array([[[0.010, 0.0], [-0.005, 0.004], [0.0, 0.001]], [[0.010, 0.0], [-0.005, 0.004], [0.0, 0.001]]])
    F = np.array([[2.0, 3.0, 7.0], [2.0, np.nan, 7.0]])
    flexing, extending = joint_moments_by_side(W, F)
    np.testing.assert_allclose(flexing[0], [0.02, 0.012 + 0.007], rtol=1e-12)
    np.testing.assert_allclose(extending[0], [0.015, 0.0], rtol=1e-12)
    np.testing.assert_allclose(antagonist_moment(W, F)[0], [0.015, 0.0], rtol=1e-12)
    assert np.isnan(flexing[1]).all() and np.isnan(antagonist_moment(W, F)[1]).all()


def test_a_runs_co_contraction_against_the_moment_arms_and_its_net_moments(tmp_path):
    """summary.json's co_contraction at the frame it names, recomputed from frames.csv's
    forces and the MJCF moment arms of mjfinger.moment_arms at that frame's posture (ten_J,
    another path than the solve's W): the antagonist moment to 1e-9 N m; the net there is
    frames.csv's tau (no reserves in the pinch) to 1e-9 N m."""
    import mjfinger
    from mjfinger.io.frames import column_block, read_frames

    mjfinger.run("pinch", set={"trajectory.duration_s": "0.3"}, out=tmp_path / "r")
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    fr = read_frames(tmp_path / "r" / "frames.csv")
    cc = summary["co_contraction"]
    assert cc["unit"] == "N m" and set(cc["joints"]) == set(JOINTS)
    for j, entry in cc["joints"].items():
        if entry["antagonist_max_Nm"] == 0.0:
            continue
        k = int(np.argmin(np.abs(fr["t_s"] - entry["t_s"])))
        arms = mjfinger.moment_arms(column_block(fr, "q_deg")[k].tolist(), source="mujoco")["moment_arm_mm"]
        c = np.array([1e-3 * arms[t][j] * column_block(fr, "F")[k][i] for i, t in enumerate(TENDONS)])
        flexing, extending = c[c > 0].sum(), -c[c < 0].sum()
        np.testing.assert_allclose(entry["antagonist_max_Nm"], min(flexing, extending), atol=1e-9)
        np.testing.assert_allclose(entry["net_at_max_Nm"], fr[f"tau_{j}_Nm"][k], atol=1e-9)
    mp = cc["joints"]["mp_flex"]
    assert mp["antagonist_max_Nm"] > abs(mp["net_at_max_Nm"])  # the paper's finger co-contracts more than it nets
