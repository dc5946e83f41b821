"""The tendon-force QP against the paper's nonlinear formulation (SLSQP) and its own constraints."""

import numpy as np
import pytest

from mjfinger import MUSCLES, TENDON_INDEX, TENDONS
from mjfinger.config.experiment import load_experiment
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.extensor import ALPHAS, ExtensorMechanism
from mjfinger.dynamics.paper_slsqp import PaperSLSQP
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.dynamics.tendon_qp import TendonForceQP
from mjfinger.model.excursion import ExcursionModel, range_of_motion
from mjfinger.model.readings import band_epsilons

PARAMS = load_defaults()
EM = ExcursionModel.from_params(PARAMS)
T = TENDON_INDEX  # short name for the many index expressions below


def random_feasible_frames(n, seed):
    """Postures, moment arms and joint moments that some admissible (F, alpha) produce:
    muscle forces and alphas drawn at random, bands from eq. (14), tau = W^T F."""
    rng = np.random.default_rng(seed)
    rom = range_of_motion(PARAMS)
    mech = ExtensorMechanism.from_params(PARAMS)
    lo = np.array([rom[j][0] for j in rom])
    hi = np.array([rom[j][1] for j in rom])
    out = []
    while len(out) < n:
        q = lo + (hi - lo) * rng.random(4)
        E, W = EM.evaluate(q)
        eps = band_epsilons(E[None], "literal")[0]
        F = np.zeros(len(TENDONS))
        for m in MUSCLES:
            F[T[m]] = rng.exponential(2.0) * (rng.random() < 0.7)
        a = {k: rng.uniform(*mech.alpha_bounds[k]) for k in ALPHAS}
        F_LE = F[T["EC"]] + F[T["EI"]]
        F[T["RB"]] = a["LU"] * F[T["LU"]] + a["LE"] * F_LE - mech.K * eps[0]
        F[T["UB"]] = a["UI"] * F[T["UI"]] + a["LE"] * F_LE - mech.K * eps[1]
        F[T["ES"]] = (1 - a["LU"]) * F[T["LU"]] + (1 - 2 * a["LE"]) * F_LE + (1 - a["UI"]) * F[T["UI"]] + mech.K * (eps[0] + eps[1])
        F[T["TE"]] = mech.chi_RB * F[T["RB"]] + mech.chi_UB * F[T["UB"]]
        if np.all(F >= 0):
            out.append((q, W, W.T @ F, eps))
    return mech, out


def test_qp_satisfies_equations_14_15_and_bounds():
    mech, frames = random_feasible_frames(60, seed=0)
    qp = TendonForceQP(mech)
    for _q, W, tau, eps in frames:
        s = qp.solve(W, tau, *eps)
        assert s.status == "ok"
        # tau = W^T F to 1e-6 of the largest moment (polished active-set solution)
        assert np.max(np.abs(W.T @ s.F - tau)) <= 1e-6 * np.max(np.abs(tau))
        assert np.max(np.abs(mech.constraint_residuals(s.F, s.alpha, *eps))) < 1e-6
        # every answer is polished onto its active set: bounds hold exactly, not to
        # the last digits of an iterative solver
        assert np.all(s.F >= 0.0)
        for k in ALPHAS:
            lo, hi = mech.alpha_bounds[k]
            assert lo - 1e-7 <= s.alpha[k] <= hi + 1e-7


def test_qp_is_never_worse_than_the_papers_slsqp():
    """The QP's optimum is global; SLSQP on the bilinear problem finds a local one."""
    mech, frames = random_feasible_frames(40, seed=1)
    qp, slsqp = TendonForceQP(mech), PaperSLSQP(mech)
    compared = 0
    for _q, W, tau, eps in frames:
        a = qp.solve(W, tau, *eps)
        b = slsqp.solve(W, tau, *eps)
        if b.status != "ok":
            continue
        compared += 1
        assert np.max(np.abs(W.T @ b.F - tau)) < 1e-6
        assert np.max(np.abs(mech.constraint_residuals(b.F, b.alpha, *eps))) < 1e-6
        assert a.cost <= b.cost * (1 + 1e-6) + 1e-12
    assert compared >= 30


def test_silent_muscle_reports_prior_alpha():
    mech, frames = random_feasible_frames(1, seed=2)
    q, W, _, eps = frames[0]
    # pure extension moment at the DIP only: no intrinsic needed
    tau = np.array([0.0, 0.0, 0.0, -0.002])
    s = TendonForceQP(mech).solve(W, tau, 0.0, 0.0)
    assert s.status == "ok"
    if s.F[T["UI"]] < 1e-6:
        assert s.alpha["UI"] == pytest.approx(mech.alpha_prior["UI"])


def test_stress_limit_makes_a_load_infeasible_and_reserves_recover_it():
    mech, frames = random_feasible_frames(1, seed=3)
    q, W, tau, eps = frames[0]
    # 1 N/cm^2 caps FDP at 4.8 N; eps = 0 so that elasticity asks nothing of the caps
    # (reserves relax the moment equations, not eq. 14)
    capped = ExtensorMechanism(**{**mech.__dict__, "max_stress": 1e4})
    big = 50 * tau
    s = TendonForceQP(capped).solve(W, big, 0.0, 0.0)
    assert s.status == "infeasible"
    r = TendonForceQP(capped, reserves=True).solve(W, big, 0.0, 0.0)
    assert r.status == "reserve" and np.max(np.abs(r.reserve)) > 0
    assert np.max(np.abs(W.T @ r.F + r.reserve - big)) < 1e-6 * np.max(np.abs(big))


def test_lu_fdp_tension_option():
    mech, frames = random_feasible_frames(20, seed=4)
    m2 = ExtensorMechanism(**{**mech.__dict__, "lu_fdp_tension": True})
    qp = TendonForceQP(m2)
    for _q, W, tau, eps in frames:
        s = qp.solve(W, tau, *eps)
        if s.status == "ok":
            assert s.F[T["FDP"]] >= s.F[T["LU"]] - 1e-7


@pytest.mark.parametrize("experiment", ["pinch", "disc"])
def test_trajectory_qp_equals_osqp_on_every_frame(experiment):
    """The batched active-set solver reaches the same optimum as OSQP frame by frame."""
    from mjfinger.config.experiment import load_experiment
    from mjfinger.dynamics.analysis_model import build_analysis_finger
    from mjfinger.dynamics.inverse import inverse_dynamics
    from mjfinger.dynamics.tendon_qp import TrajectoryQP
    from mjfinger.io.trajectory import euler_consistent_derivatives
    from mjfinger.model.contact import make_load
    from mjfinger.model.readings import compose_moment_arms

    exp = load_experiment(experiment, {"trajectory.duration_s": "0.3"} if experiment == "pinch" else {})
    kin = euler_consistent_derivatives(exp.trajectory)
    f = build_analysis_finger(exp.params, kin.h)
    load, _ = make_load(exp.params, f, exp.trajectory)
    inv = inverse_dynamics(f, kin, load)
    E, W = compose_moment_arms(-(inv.ten_length - f.L0), -inv.ten_jacobian, lu_origin="fdp", network=False)
    eps = band_epsilons(E, "literal")
    mech = ExtensorMechanism.from_params(exp.params)
    qp = TendonForceQP(mech)
    ref = [qp.solve(W[k], inv.tau[k], *eps[k]) for k in range(len(W))]
    F, alpha, status, info = TrajectoryQP(mech).solve(W, inv.tau, eps)
    assert status == ["ok"] * len(W)
    assert info["osqp_frames"] < len(W) / 10  # the batched path did the work
    cost = mech.muscle_cost(F)
    cost_ref = np.array([r.cost for r in ref])
    np.testing.assert_allclose(cost, cost_ref, rtol=1e-6, atol=1e-12)
    tau_max = np.max(np.abs(inv.tau))
    assert np.max(np.abs(np.einsum("tij,ti->tj", W, F) - inv.tau)) <= 1e-6 * tau_max
    for k in range(0, len(W), 7):
        assert np.max(np.abs(mech.constraint_residuals(F[k], dict(zip(ALPHAS, alpha[k])), *eps[k]))) < 1e-6
    assert F.min() >= 0.0


@pytest.mark.parametrize("variant", ["paper", "stress_cap", "lu_fdp_tension"])
def test_trajectory_qp_on_unrelated_frames_and_infeasible_ones(variant):
    """No continuity to exploit: random postures and loads in random order, a third of
    them pushed out of reach (50x the moments, and a cap on muscle stress where set).
    Every frame the batched active-set solver accepts must be OSQP's optimum; every
    frame OSQP cannot solve must come back marked, never as 'ok'."""
    from mjfinger.dynamics.tendon_qp import TrajectoryQP

    mech, frames = random_feasible_frames(120, seed=11)
    if variant == "stress_cap":
        mech = ExtensorMechanism(**{**mech.__dict__, "max_stress": 3e4})
    elif variant == "lu_fdp_tension":
        mech = ExtensorMechanism(**{**mech.__dict__, "lu_fdp_tension": True})
    W = np.array([f[1] for f in frames])
    tau = np.array([f[2] for f in frames])
    eps = np.array([f[3] for f in frames])
    tau[::3] *= 50.0
    qp = TendonForceQP(mech)
    ref = [qp.solve(W[k], tau[k], *eps[k]) for k in range(len(W))]
    F, alpha, status, info = TrajectoryQP(mech).solve(W, tau, eps)
    n_ok = 0
    for k, r in enumerate(ref):
        if r.status == "ok":
            assert status[k] == "ok", k
            assert mech.muscle_cost(F[k]) == pytest.approx(r.cost, rel=1e-6, abs=1e-10), k
            n_ok += 1
        else:
            assert status[k] != "ok" and np.all(np.isnan(F[k])), (k, r.status, status[k])
    assert n_ok >= len(W) // 2


def test_trajectory_qp_reused_across_chunks_with_a_bounded_cache():
    """One solver for consecutive chunks (as iter_pipeline uses it), its cache of
    active-set factorisations kept, or emptied between calls when over its bound:
    the same optimum as OSQP either way."""
    from mjfinger.dynamics.tendon_qp import TrajectoryQP

    mech, frames = random_feasible_frames(60, seed=5)
    W = np.array([f[1] for f in frames])
    tau = np.array([f[2] for f in frames])
    eps = np.array([f[3] for f in frames])
    qp = TendonForceQP(mech)
    ref = np.array([qp.solve(W[k], tau[k], *eps[k]).cost for k in range(len(W))])
    cached = {}
    for bound in (10**6, 0):
        solver = TrajectoryQP(mech)
        solver.MAX_CACHED_SETS = bound
        costs = []
        for a in range(0, len(W), 20):
            F, _, status, _ = solver.solve(W[a : a + 20], tau[a : a + 20], eps[a : a + 20])
            assert status == ["ok"] * len(F)
            costs.append(mech.muscle_cost(F))
        np.testing.assert_allclose(np.concatenate(costs), ref, rtol=1e-6, atol=1e-10)
        cached[bound] = len(solver._set_index)
    assert cached[0] < cached[10**6]  # emptied: only the last call's sets remain


def test_solvers_with_the_same_matrices_share_their_factorised_sets_and_others_do_not():
    """A second solver of the same mechanism starts from the first one's table of
    factorised active sets and gives the same answer bit for bit (the table holds the
    same numbers a cold solver computes); a solver of another mechanism (another K, so
    another block) never reads it; OSQP's optimum is the oracle for both."""
    from mjfinger.dynamics.active_sets import ActiveSetTable
    from mjfinger.dynamics.tendon_qp import TrajectoryQP

    mech, frames = random_feasible_frames(40, seed=3)
    W, tau, eps = (np.array([f[i] for f in frames]) for i in (1, 2, 3))
    ActiveSetTable.clear_shared()
    first = TrajectoryQP(mech)
    F1, _, s1, _ = first.solve(W, tau, eps)
    second = TrajectoryQP(mech)
    assert second._table is first._table and len(second._set_index) > 0
    F2, _, s2, _ = second.solve(W, tau, eps)
    ActiveSetTable.clear_shared()
    F0, _, s0, _ = TrajectoryQP(mech).solve(W, tau, eps)  # cold
    assert s0 == s1 == s2 and np.array_equal(F1, F2) and np.array_equal(F0, F2)
    other = TrajectoryQP(ExtensorMechanism(**{**mech.__dict__, "K": 2 * mech.K}))
    assert other._table is not second._table
    qp = TendonForceQP(mech)
    ref = np.array([qp.solve(W[k], tau[k], *eps[k]).cost for k in range(len(W))])
    np.testing.assert_allclose(mech.muscle_cost(F2), ref, rtol=1e-6, atol=1e-10)


EDGE_FRAMES = [  # (posture as a fraction of the range, tau [N m], K [N/m]): found exploring
    ([0.9065575108285355, 0.6736451694162736, 1.0, 0.31637673536031197],
     [0.0, 0.07267313192855424, -0.01551351097976203, 0.1239299192394202], 0.001),
    ([0.32627300195487186, 0.221024981679528, 1.0, 0.26510313981994216],
     [0.09726982696239245, 0.0, 0.0938559169911819, 0.1460441491909063], 0.001),
]


@pytest.mark.parametrize("frame", range(len(EDGE_FRAMES)))
def test_feasible_edge_frames_with_huge_forces_are_solved(frame):
    """Demands at the edge of the range of motion that only ~100-300 N tensions meet:
    OSQP stops 'inaccurate' or out of iterations and SLSQP fails, but the problem is
    feasible. The answer must come back 'ok', meet eqs. (14)-(15) relative to its forces,
    and cost no more than OSQP's approximate point."""
    u, tau, K = EDGE_FRAMES[frame]
    rom = range_of_motion(PARAMS)
    lo = np.array([rom[j][0] for j in rom])
    hi = np.array([rom[j][1] for j in rom])
    p = PARAMS.with_overrides({"model.K_N_per_m": K})
    E, W = ExcursionModel.from_params(p).evaluate(lo + (hi - lo) * np.array(u))
    eps = band_epsilons(E[None], "literal")[0]
    mech = ExtensorMechanism.from_params(p)
    tau = np.array(tau)
    raw = TendonForceQP(mech, certify=False).solve(W, tau, *eps)
    assert raw.status in ("inaccurate", "failed")  # what OSQP alone gives
    s = TendonForceQP(mech).solve(W, tau, *eps)
    assert s.status == "ok"
    scale = np.max(s.F)
    assert scale > 50.0
    assert np.max(np.abs(W.T @ s.F - tau)) <= 1e-9 * scale
    assert np.max(np.abs(mech.constraint_residuals(s.F, s.alpha, *eps))) <= 1e-9 * scale
    assert s.F.min() >= 0.0
    if raw.status == "inaccurate":
        assert s.cost <= raw.cost * (1 + 1e-9)


def test_degenerate_frames_do_not_crash_the_batched_solver():
    """No moment arms at all (W = 0): a zero demand is met by zero forces, a non-zero
    one is reported infeasible (by the OSQP fallback) - no singular-matrix error."""
    from mjfinger.dynamics.tendon_qp import TrajectoryQP

    mech = ExtensorMechanism.from_params(PARAMS)
    W = np.zeros((3, len(TENDONS), 4))
    tau = np.array([[0.0, 0.0, 0.0, 0.0], [0.1, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    F, alpha, status, _ = TrajectoryQP(mech).solve(W, tau, np.zeros((3, 2)))
    assert status == ["ok", "infeasible", "ok"]
    np.testing.assert_allclose(F[[0, 2]], 0.0, atol=1e-12)
    assert np.all(np.isnan(F[1]))


@pytest.mark.parametrize("cap", [None, 3e4])
def test_trajectory_qp_with_reserves_equals_osqp(cap):
    """Reserves in the batched solver: the same optimum as OSQP with reserves, frame by
    frame, on random frames a third of which are out of reach (50x the moments and,
    with the cap, a stress limit); statuses 'reserve' where a reserve is needed."""
    from mjfinger.dynamics.criteria import Cost
    from mjfinger.dynamics.tendon_qp import TrajectoryQP

    RESERVE_WEIGHT = Cost.paper().reserve_weight

    mech, frames = random_feasible_frames(90, seed=12)
    mech = ExtensorMechanism(**{**mech.__dict__, "max_stress": cap})
    W = np.array([f[1] for f in frames])
    tau = np.array([f[2] for f in frames])
    eps = np.array([f[3] for f in frames])
    tau[::3] *= 50.0
    qp = TendonForceQP(mech, reserves=True)
    ref = [qp.solve(W[k], tau[k], *eps[k]) for k in range(len(W))]
    F, alpha, status, info = TrajectoryQP(mech, reserves=True).solve(W, tau, eps)
    R = info["reserve"]
    total = mech.muscle_cost(F) + RESERVE_WEIGHT * np.sum(R**2, axis=1)
    total_ref = np.array([mech.muscle_cost(r.F) + RESERVE_WEIGHT * np.sum(r.reserve**2) for r in ref])
    np.testing.assert_allclose(total, total_ref, rtol=1e-6, atol=1e-10)
    assert status == [r.status for r in ref]
    np.testing.assert_allclose(np.einsum("tij,ti->tj", W, F) + R, tau, rtol=0, atol=1e-8)
    if cap is not None:
        assert "reserve" in status


def test_activations_and_the_strength_bound():
    """a = F / (PCSA x specific tension); a frame that needs a > 1 is marked 'overload';
    model.max_activation bounds the solve (the weak finger then cannot do the pinch)."""
    from mjfinger import MUSCLES as M
    from mjfinger.core.status import FrameStatus

    exp = load_experiment("pinch", {"trajectory.duration_s": "0.12", "trajectory.move_end_s": "0.1"})
    res = run_pipeline(exp)
    mech = ExtensorMechanism.from_params(exp.params)
    F_max = np.array([mech.pcsa[m] * 3.0e5 for m in M])  # 30 N/cm^2, the parameter file's value
    np.testing.assert_allclose(res.activation, res.F[:, [T[m] for m in M]] / F_max, rtol=1e-12)
    # muscles a hundred times weaker: the same forces need activations above 1
    weak = run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.12", "trajectory.move_end_s": "0.1",
                                                  "model.muscle.specific_tension_Pa": "1e4"}))
    over = [s == FrameStatus.OVERLOAD for s in weak.status]
    assert any(over) and np.all(weak.activation[over].max(axis=1) > 1)
    # bounded at full strength, those frames have no solution within the muscles
    bounded = run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.12", "trajectory.move_end_s": "0.1",
                                                     "model.muscle.specific_tension_Pa": "1e4", "model.max_activation": "1"}))
    ok = [s == FrameStatus.OK for s in bounded.status]
    assert np.all(bounded.activation[ok] <= 1 + 1e-9)
    # where the unbounded optimum is within strength the bound is inactive: same forces
    fine = [s == FrameStatus.OK for s in weak.status]
    assert any(fine) and all(bounded.status[k] == FrameStatus.OK for k in np.nonzero(fine)[0])
    np.testing.assert_allclose(bounded.F[fine], weak.F[fine], atol=1e-9)
    # and some frames the muscles cannot do at all (the demand exceeds their strength)
    assert any(s != FrameStatus.OK for s in bounded.status)


def test_the_papers_sequential_local_solve_against_the_global_optimum():
    """solver.method = paper_slsqp: the bilinear problem solved by SLSQP frame after frame
    (each from the previous solution). Where it converges, its cost is never below the
    convex QP's global optimum (to round-off), and its answer satisfies eqs. (14)-(15)."""
    from mjfinger.dynamics.pipeline import run_pipeline

    exp = load_experiment("pinch", {"trajectory.duration_s": "0.1", "trajectory.move_start_s": "0.01",
                                    "trajectory.move_end_s": "0.09", "model.moment_arm_source": "analytic"})
    glob = run_pipeline(exp)
    local = run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.1", "trajectory.move_start_s": "0.01",
                                                   "trajectory.move_end_s": "0.09", "model.moment_arm_source": "analytic",
                                                   "solver.method": "paper_slsqp"}))
    mech = ExtensorMechanism.from_params(exp.params)
    Jg, Jl = mech.muscle_cost(glob.F), mech.muscle_cost(local.F)
    ok = np.array([s == "ok" for s in local.status])
    assert ok.mean() > 0.9
    assert np.all(Jl[ok] >= Jg[ok] * (1 - 1e-7) - 1e-12)  # a local optimum is never below the global one
    assert local.residuals["torque_max_Nm"] < 1e-8 and local.residuals["constraint_max_N"] < 1e-6


CYCLING_CASE = {  # an uncertainty sample (seed 1) in which the rounds' single changes cycle on 35 consecutive frames
    "load.damping_Ns_per_m": "1.6130473655064028", "load.stiffness_N_per_m": "1588.0998152208435",
    "model.K_N_per_m": "638.103432480348", "model.com_fraction.distal": "0.4222506865946273",
    "model.com_fraction.middle": "0.45620515900997094", "model.com_fraction.proximal": "0.4387769115655954",
    "model.pad.palmar_offset_mm": "4.083312411180681", "model.pad.position_fraction": "0.7512841473193785",
    "model.pad.radius_mm": "6.222533369573988", "trajectory.dt_s": "0.0007992706279942034",
    "trajectory.end_deg.mp_flex": "47.0364689551713", "trajectory.end_deg.pip": "45.752312043919915",
    "trajectory.move_end_s": "0.22610365147187855", "trajectory.mp_add_deg": "-14.974648436578363"}


@pytest.mark.parametrize("compiled_rounds", [True, False])
def test_a_run_of_frames_the_rounds_cannot_certify_starts_from_osqps_set(compiled_rounds):
    """Where the rounds cycle on a run of frames, the first goes to OSQP and the rest start
    from the active set OSQP found: certified there (the KKT check of any frame), at the
    optimum OSQP finds on every frame (its tolerance, 1e-6 N), and not OSQP's work."""
    from mjfinger.dynamics import pipeline
    from mjfinger.dynamics.tendon_qp import TrajectoryQP

    exp = load_experiment("pinch", CYCLING_CASE)
    setup = pipeline._RunSetup(exp)
    kc, inv, E, W, eps, forces, motion = setup.solve(0, len(exp.trajectory), {})
    mech = setup.mech.in_roles()
    qp = TrajectoryQP(mech)
    qp.compiled_rounds = compiled_rounds
    F, alpha, status, info = qp.solve(W, inv.tau, eps)
    assert info["osqp_set_frames"] >= 20 and info["osqp_frames"] <= 2, info
    assert status == ["ok"] * len(W)
    osqp = TendonForceQP(mech)
    ref = np.array([osqp.solve(W[k], inv.tau[k], *eps[k]).F for k in range(len(W))])
    assert np.abs(F - ref).max() <= 1e-6
    strict = TrajectoryQP(mech)  # without OSQP those frames fail: the rounds alone cycle there
    strict.compiled_rounds = compiled_rounds
    assert sum(s != "ok" for s in strict.solve(W, inv.tau, eps, fallback=False)[2]) >= 20
