"""The findings about the paper's stated causes (mjfinger.study.stated_causes): each
check on hand-made frames whose answer is computed by hand here, and the contrast run
that leaves a joint's moment equation out, against a second solver.
"""

import numpy as np
import pytest
from test_findings import synthetic

from mjfinger import JOINTS, TENDON_INDEX, TENDONS
from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.study.findings import FINDINGS

BY_KEY = {f.key: f for f in FINDINGS}
SHORT = {"trajectory.duration_s": "0.12", "trajectory.move_end_s": "0.1"}


def with_arms(fr, arms_mm: dict[tuple[str, str], float]):
    """fr with a constant moment-arm array W_m [m]: (tendon, joint) -> arm [mm], 0 elsewhere."""
    W = np.zeros((len(fr["t_s"]), len(TENDONS), len(JOINTS)))
    for (t, j), r in arms_mm.items():
        W[:, TENDON_INDEX[t], JOINTS.index(j)] = 1e-3 * r
    fr["W_m"] = W
    return fr


def test_ec_is_not_an_adductor_when_its_adduction_arm_is_not_positive():
    check = BY_KEY["disc_ec_not_adductor"].check
    assert check(with_arms(synthetic(), {("EC", "mp_add"): -2.0})).holds
    v = check(with_arms(synthetic(), {("EC", "mp_add"): 0.4}))
    assert not v.holds and v.binding.value == pytest.approx(0.4)  # [mm]


def test_fdp_share_of_the_adduction_moment_by_hand():
    """FDP 10 N at +0.5 mm (5 N mm), UI 2 N at +6 mm (12 N mm), RI 3 N at -5 mm (abducts,
    not counted): FDP's share 5 / 17 = 0.294."""
    fr = with_arms(synthetic(FDP=10.0, UI=2.0, RI=3.0), {("FDP", "mp_add"): 0.5, ("UI", "mp_add"): 6.0, ("RI", "mp_add"): -5.0})
    v = BY_KEY["disc_fdp_adduction"].check(fr)
    assert v.holds and v.binding.value == pytest.approx(5.0 / 17.0)
    fr = with_arms(synthetic(FDP=1.0, UI=2.0), {("FDP", "mp_add"): 0.5, ("UI", "mp_add"): 6.0})  # 0.5 / 12.5 = 4%
    assert not BY_KEY["disc_fdp_adduction"].check(fr).holds


def test_es_largest_and_its_small_arm():
    fr = with_arms(synthetic(ES=8.0, FDP=5.0), {("ES", "pip"): -2.9, ("FDS", "pip"): 6.0, ("FDP", "pip"): 7.8})
    assert BY_KEY["es_largest"].check(fr).holds
    v = BY_KEY["es_small_arm"].check(fr)
    assert v.holds and v.binding.value == pytest.approx(2.9 / 6.0)
    assert not BY_KEY["es_largest"].check(synthetic(ES=4.0, FDP=5.0)).holds
    fr = with_arms(synthetic(ES=8.0), {("ES", "pip"): -7.0, ("FDS", "pip"): 6.0, ("FDP", "pip"): 7.8})
    assert not BY_KEY["es_small_arm"].check(fr).holds


def test_extensors_differ_needs_the_constraint_to_account_for_most_of_the_difference():
    """EC 4 N against EI 2 N; with the adduction free they differ by 0.5 N (a quarter
    remains: holds) or by 1.5 N (three quarters: fails)."""
    base = synthetic(EC=4.0, EI=2.0)
    check = BY_KEY["extensors_differ"].check
    v = check({"base": base, "free_mp_add": synthetic(EC=3.0, EI=2.5)})
    assert v.holds and v.binding.value == pytest.approx(0.25)
    assert not check({"base": base, "free_mp_add": synthetic(EC=3.5, EI=2.0)}).holds
    assert not check({"base": synthetic(EC=2.0, EI=2.0), "free_mp_add": synthetic(EC=2.0, EI=2.0)}).holds  # no difference


def test_alpha_ui_minor_is_the_largest_change_over_the_largest_muscle_force():
    """Base FDP 10 N; with alpha_UI fixed FDP moves by 0.5 N (5%: minor) or EI by 2 N (20%)."""
    base = synthetic(FDP=10.0, EI=3.0)
    check = BY_KEY["alpha_ui_minor"].check
    v = check({"base": base, "alpha_ui_fixed": synthetic(FDP=10.5, EI=3.0)})
    assert v.holds and v.binding.value == pytest.approx(0.05)
    assert not check({"base": base, "alpha_ui_fixed": synthetic(FDP=10.0, EI=5.0)}).holds


@pytest.fixture(scope="module")
def free_runs():
    exp = lambda method: load_experiment("pinch", {**SHORT, "solver.method": method})
    return {m: run_pipeline(exp(m), free_dofs=("mp_add",)) for m in ("active_set", "osqp")}, run_pipeline(exp("active_set"))


def test_a_free_joint_is_left_out_by_both_solvers_alike(free_runs):
    """The MP ab/adduction equation left out: the batched active-set solver and OSQP on
    every frame (a second solver) agree to OSQP's tolerance; the other three moment
    equations still hold, while the left-out one is unbalanced by the joint's moment."""
    free, _ = free_runs
    a, o = free["active_set"], free["osqp"]
    np.testing.assert_allclose(a.F, o.F, atol=2e-4)  # OSQP eps 1e-9, polished: ~1e-5 N seen
    j = JOINTS.index("mp_add")
    moment = np.einsum("tij,ti->tj", a.W, a.F)
    kept = [k for k in range(len(JOINTS)) if k != j]
    np.testing.assert_allclose(moment[:, kept], a.inverse.tau[:, kept], atol=1e-8)
    assert np.max(np.abs(moment[:, j] - a.inverse.tau[:, j])) > 1e-4  # the pinch's ab/adduction moment, unbalanced


def test_leaving_an_equation_out_never_costs_more(free_runs):
    """A relaxation: the optimum without the ab/adduction equation costs at most the
    constrained one, frame by frame (cost sum (F/PCSA)^2 over the muscles)."""
    free, full = free_runs
    pcsa = np.array([float(full.experiment.params.si(f"model.pcsa_m2.{m}")) for m in ("FDS", "FDP", "EC", "EI", "RI", "UI", "LU")])
    idx = [TENDON_INDEX[m] for m in ("FDS", "FDP", "EC", "EI", "RI", "UI", "LU")]
    cost = lambda F: np.sum((F[:, idx] / pcsa) ** 2, axis=1)
    assert np.all(cost(free["active_set"].F) <= cost(full.F) * (1 + 1e-9) + 1e-9)


def test_free_dofs_names_joints():
    with pytest.raises(ValueError, match="not joints"):
        run_pipeline(load_experiment("pinch", SHORT), free_dofs=("wrist",))
