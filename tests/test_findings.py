"""The paper's findings: each criterion on synthetic frames whose verdict is known, and
every finding on the model's default run, with the mechanism of each that fails.

The default-run tests mark a finding that the report (docs/reproduction.md) shows
failing as expected-to-fail, with its mechanism; strict, so a change that makes it hold
is noticed and the mark removed.
"""

import numpy as np
import pytest

from mjfinger import JOINTS, TENDONS
from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.study.findings import FINDINGS, SILENT_N, study_columns

BY_KEY = {f.key: f for f in FINDINGS}


def synthetic(n_free=100, n_static=100, **forces):
    """Frames of a pinch-like trial: free flexion (accelerating then decelerating, no
    load), then a static 1 N load. forces: tendon -> array or constant [N]; alphas at
    their priors; reactions and excursions zero unless given."""
    n = n_free + n_static
    t = np.arange(n) * 1e-3
    s = np.clip(np.arange(n) / (n_free - 1), 0, 1)
    q = 20 + 30 * (10 * s**3 - 15 * s**4 + 6 * s**5)  # minimum jerk, then held
    fr = {"t_s": t, "K_N_per_m": 1000.0, "alpha_bounds_LE": (0.0, 0.5)}
    for j in JOINTS:
        fr[f"{j}_deg"] = q if j in ("mp_flex", "pip") else np.full(n, 20.0 if j == "dip" else 0.0)
        fr[f"tau_{j}_Nm"] = np.zeros(n)
    fr["tip_fx_N"], fr["tip_fy_N"] = np.zeros(n), np.zeros(n)
    fr["tip_fz_N"] = np.where(np.arange(n) >= n_free, 1.0, 0.0)
    for tn in TENDONS:
        fr[f"F_{tn}_N"] = np.broadcast_to(np.asarray(forces.get(tn, 0.0), float), (n,)).copy()
        fr[f"E_{tn}_mm"] = np.zeros(n)
    fr["alpha_LU"], fr["alpha_UI"], fr["alpha_LE"] = np.full(n, 0.67), np.full(n, 0.333), np.full(n, 0.33)
    for r in ("MP", "PIP", "DIP"):
        fr[f"reaction_{r}_N"] = np.zeros(n)
    fr["eps_RB_mm"], fr["eps_UB_mm"] = np.zeros(n), np.zeros(n)
    fr["status"] = np.array(["ok"] * n)
    return fr


def test_silent_is_below_the_threshold_with_its_margin():
    v = BY_KEY["fds_silent"].check(synthetic(FDS=0.0))
    assert v.holds and v.margin == pytest.approx(1.0)  # (0.05 - 0) / 0.05
    v = BY_KEY["fds_silent"].check(synthetic(FDS=0.06))
    assert not v.holds and v.margin == pytest.approx((SILENT_N - 0.06) / SILENT_N)


def test_extensor_braking_needs_a_considerable_rise():
    """Onset 1 N, peak while decelerating 2 N: 2x holds (margin +33%); 1.29x, what the
    MJCF pinch gives, fails against the 1.5x threshold."""
    for peak, holds in ((2.0, True), (1.29, False)):
        ec = np.ones(200)
        ec[60:90] = peak  # after the speed peak (frame ~50), still in free motion
        v = BY_KEY["extensors_brake"].check(synthetic(EC=ec))
        assert v.holds is holds
        assert v.binding.value == pytest.approx(peak)


def test_alpha_le_counts_only_frames_where_the_long_extensor_pulls():
    """The old criterion averaged the prior (0.33) reported for silent frames: here the
    long extensor pulls in half the frames with alpha_LE 0.15, which must hold."""
    fr = synthetic(EC=np.r_[np.full(100, 1.0), np.zeros(100)])
    fr["alpha_LE"][:100] = 0.15  # the silent half keeps the reported prior 0.33
    v = BY_KEY["alpha_le"].check(fr)
    assert v.holds and v.binding.value == pytest.approx(0.15)
    assert BY_KEY["alpha_le_steady"].check(fr).holds
    fr["alpha_LE"][:100] = 0.0  # at its bound, as the literal optimum puts it
    assert not BY_KEY["alpha_le"].check(fr).holds


def test_joint_forces_phase_by_phase():
    fr = synthetic()
    fr["reaction_MP_N"][:], fr["reaction_PIP_N"][:], fr["reaction_DIP_N"][:] = 7.0, 7.5, 5.0
    assert BY_KEY["mp_pip_similar"].check(fr).holds
    assert BY_KEY["dip_smallest"].check(fr).holds
    assert BY_KEY["joint_forces_6_9n"].check(fr).holds
    fr["reaction_PIP_N"][:100] = 12.0  # free motion: PIP 71% above MP
    assert not BY_KEY["mp_pip_similar"].check(fr).holds
    fr["reaction_DIP_N"][100:] = 7.2  # static: DIP above MP
    assert not BY_KEY["dip_smallest"].check(fr).holds


def test_rb_ub_and_es_elastic():
    fr = synthetic(RB=1.0, UB=1.02, ES=8.0)
    assert BY_KEY["rb_equals_ub"].check(fr).holds
    fr["eps_RB_mm"][:], fr["eps_UB_mm"][:] = 3.0, 2.0  # K (eps_RB + eps_UB) = 5 N of ES's 8 N
    v = BY_KEY["es_large_elastic"].check(fr)
    assert v.holds and v.binding.value == pytest.approx(5.0 / 8.0)
    assert BY_KEY["es_about_8n"].check(fr).holds
    assert not BY_KEY["rb_equals_ub"].check(synthetic(RB=1.0, UB=1.2)).holds


def test_fds_first_on_a_force_sweep():
    check = BY_KEY["strong_fds_first"].check
    sweep = {"scale": np.array([1.0, 1.5, 2.0]), "FDS": np.array([0.0, 0.5, 1.0]), "intrinsic": np.array([0.0, 0.0, 0.4])}
    assert check(sweep).holds  # FDS at 1.5x, intrinsics at 2x
    sweep["intrinsic"] = np.array([0.0, 0.3, 0.4])
    assert not check(sweep).holds


def test_every_finding_quotes_the_paper_and_states_its_reason():
    assert len(FINDINGS) >= 18 and len({f.key for f in FINDINGS}) == len(FINDINGS)
    for f in FINDINGS:
        assert f.paper.endswith((".", ")")) and len(f.paper) > 30, f.key
        assert f.criterion and f.reason, f.key


# the findings that fail on the default run (literal_mujoco), with what decides each
MECHANISMS = {
    "extensors_brake": "150 ms movement: the deceleration the extensors brake is small (1.29x, 2.1x with 90 ms)",
    "fds_silent": "the vertical load demands MP/PIP 2.9, FDP's arms give 1.3: the cheapest MP flexors (FDS, RI, UI) join",
    "intrinsics_silent": "as fds_silent: RI/UI are the cheap MP flexors under the vertical load",
    "ui_practically_zero": "as fds_silent",
    "bands_follow_extensor": "alpha_LE at its bound 0: the bands carry only the elastic term, which follows the posture",
    "es_large_elastic": "literal eps (eq. 13b from the straight finger) is negative: K tensions the bands and unloads ES",
    "rb_equals_ub": "Table 2 gives RB and UB different PIP coefficients, so K (eps_RB - eps_UB) separates them",
    "alpha_ui_free": "UI is recruited in free motion with alpha_UI at its bound 0, away from the paper's initial 0.333",
    "alpha_le": "alpha_LE at its bound 0: all long-extensor force goes to ES (alpha_LE >= 0.15 is infeasible)",
    "mp_pip_similar": "free motion: MP 31% under PIP with the anatomical routes (it held by 4% with the routes fitted "
                      "to the excursions alone): the balance depends on where the routes run",
    "dip_smallest": "every path ending on the distal phalanx (FDP, TE, the bands, UI) presses the DIP as the PIP is pressed",
    "strong_fds_first": "FDS and the intrinsics are recruited together from the first load step",
    "strong_fds_intrinsics": "the contrast with the 1 N pinch: FDS and the intrinsics already act at 1x (fds_silent)",
    "disc_ec_large": "the reconstructed disc load needs flexion at PIP/DIP, met by FDP: nothing calls on EC",
    "extensors_differ": "with the adduction free EC and EI still differ by 52% of the constrained difference (knife "
                        "edge): the PCSAs and the MP flexion arms split them too",
    "alpha_ui_minor": "UI is not practically zero (0.9 N at the change): fixing alpha_UI moves FDP by 0.76 N (18%)",
}

# the findings the default run cannot pass because they test nothing there
NOT_TESTED = {
    "alpha_lu": ("untestable", "LU carries no force in any of the pinch's frames: alpha_LU is never the optimum's"),
    "alpha_le_steady": ("untestable", "alpha_LE is held at its bound 0 wherever the long extensors pull: constant by the bound"),
}


@pytest.fixture(scope="module")
def frames():
    from mjfinger.study.scoring import run_experiments

    return run_experiments({})


@pytest.mark.parametrize("finding", FINDINGS, ids=[f.key for f in FINDINGS])
def test_finding_on_the_default_run(frames, finding, request):
    if finding.key in MECHANISMS:
        request.applymarker(pytest.mark.xfail(reason=MECHANISMS[finding.key], strict=True))
    if finding.key in NOT_TESTED:
        request.applymarker(pytest.mark.xfail(reason=NOT_TESTED[finding.key][1], strict=True))
    v = finding.check(frames[finding.experiment])
    assert v.holds, f"{finding.text}: {v.text} ({v.margin_text()})"


@pytest.mark.parametrize("key", sorted(NOT_TESTED))
def test_findings_that_test_nothing_say_so(frames, key):
    f = BY_KEY[key]
    assert f.check(frames[f.experiment]).status == NOT_TESTED[key][0]


@pytest.mark.parametrize("key", sorted(MECHANISMS))
def test_a_failing_finding_explains_itself_with_numbers(frames, key):
    f = BY_KEY[key]
    fr = frames[f.experiment]
    assert f.mechanism is not None, f"{key} fails without a mechanism"
    text = f.mechanism(fr)
    assert any(ch.isdigit() for ch in text), text


def test_frames_in_memory_equal_frames_read_back(tmp_path):
    """findings evaluate either a run in memory or its frames.csv: the two must be the
    same columns with the same numbers (one schema, mjfinger.io.frames)."""
    from mjfinger.io.frames import frames_of as columns
    from mjfinger.io.frames import read_frames
    from mjfinger.output.results import write_results

    res = run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.12", "trajectory.move_end_s": "0.1"}))
    write_results(res, tmp_path / "r", video=False, figures=False)
    back = read_frames(tmp_path / "r" / "frames.csv")
    mem = columns(res)
    assert list(mem) == list(back)
    for c in mem:
        if c == "status":
            assert list(mem[c]) == list(back[c])
        else:
            np.testing.assert_array_equal(mem[c], back[c], err_msg=c)  # repr() round-trips doubles exactly
    assert study_columns(res)["K_N_per_m"] == 1000.0


def test_a_condition_on_no_frame_is_untestable_never_a_pass():
    """LU silent throughout: alpha_LU was tested on no frame, so the finding is
    'untestable' (before, a deviation of 0 made it hold)."""
    fr = synthetic(LU=0.0)
    v = next(f for f in FINDINGS if f.key == "alpha_lu").check(fr)
    assert v.status == "untestable" and not v.holds


def test_a_value_held_at_a_bound_is_pinned_not_steady():
    """alpha_LE at its bound 0 wherever the long extensors pull: sd 0, but 'pinned'."""
    fr = synthetic(EC=2.0, EI=2.0)
    fr["alpha_LE"] = np.zeros_like(fr["t_s"])
    v = next(f for f in FINDINGS if f.key == "alpha_le_steady").check(fr)
    assert v.status == "untestable" and not v.holds and "bound" in v.pinned  # pinned: untestable, with the reason
    fr["alpha_LE"] = np.full_like(fr["t_s"], 0.15)  # held near 0.15 by the optimum: a steady value, a pass
    assert next(f for f in FINDINGS if f.key == "alpha_le_steady").check(fr).status == "holds"
