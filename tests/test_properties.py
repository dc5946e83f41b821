"""Property-based tests: malformed files and random loads never escape as crashes."""

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from mjfinger.core.errors import InputFileError
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.dynamics.tendon_qp import TendonForceQP, TrajectoryQP
from mjfinger.io.trajectory import read_csv
from mjfinger.model.excursion import ExcursionModel, range_of_motion
from mjfinger.model.readings import band_epsilons

PARAMS = load_defaults()
ROM = range_of_motion(PARAMS)
HEADER = "t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg"
cell = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.text(max_size=6),
                 st.integers(-500, 500).map(str), st.just(""))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.lists(st.lists(cell, min_size=0, max_size=7), min_size=0, max_size=8),
       header=st.sampled_from([HEADER, HEADER + ",tip_fx_N", "t_s,pip_deg", "", HEADER.replace("t_s", "t_ms")]))
def test_reader_either_reads_or_names_the_problem(tmp_path_factory, rows, header):
    p = tmp_path_factory.mktemp("csv") / "t.csv"
    p.write_text(header + "\n" + "\n".join(",".join(r) for r in rows))
    try:
        tr = read_csv(p, rom_rad=ROM)
    except InputFileError as exc:
        assert str(exc).startswith(str(p))
        return
    assert np.all(np.isfinite(tr.q)) and np.all(np.diff(tr.t) > 0) and len(tr) >= 3


@settings(max_examples=100, deadline=None)
@given(u=st.lists(st.floats(0, 1), min_size=4, max_size=4),
       tau=st.lists(st.floats(-0.2, 0.2), min_size=4, max_size=4),
       K=st.floats(0, 5000))
# OSQP stopped 'solved inaccurate' after 50,000 iterations here; the active-set solver certifies it
@example(u=[0.0, 0.0, 0.5, 0.0], tau=[0.0, 0.0, 0.0, -0.125], K=0.00047394545278911515)
# a degenerate active set at 83 N: eq. (14) met to 1.3e-8 of the force (found exploring)
@example(u=[0.0, 0.0, 1.0, 0.0], tau=[0.0, -0.125, 0.0, 0.125], K=5.0)
# feasible demands met by ~300 N tensions: OSQP inaccurate / out of iterations, SLSQP fails;
# the active set certifies them once its tolerances scale with the forces
@example(u=[0.9065575108285355, 0.6736451694162736, 1.0, 0.31637673536031197],
         tau=[0.0, 0.07267313192855424, -0.01551351097976203, 0.1239299192394202], K=0.001)
@example(u=[0.32627300195487186, 0.221024981679528, 1.0, 0.26510313981994216],
         tau=[0.09726982696239245, 0.0, 0.0938559169911819, 0.1460441491909063], K=0.001)
def test_solver_answers_any_moment_demand(u, tau, K):
    """Any posture, moment demand and elasticity: the QP either solves (and then
    satisfies eqs. 15 and 14) or reports the frame infeasible (or failed, when OSQP can
    neither converge nor certify infeasibility near the boundary) - it never crashes or
    returns an unmarked wrong answer. Infeasible demands exist at the edge of the range
    of motion (e.g. a pure DIP flexion moment at MP 90 deg); with reserves on, an
    answer with the reserve moment needed comes back."""
    lo = np.array([ROM[j][0] for j in ROM])
    hi = np.array([ROM[j][1] for j in ROM])
    q = lo + (hi - lo) * np.array(u)
    p = PARAMS.with_overrides({"model.K_N_per_m": K})
    E, W = ExcursionModel.from_params(p).evaluate(q)
    eps = band_epsilons(E[None], "literal")[0]
    mech = ExtensorMechanism.from_params(p)
    s = TendonForceQP(mech).solve(W, np.array(tau), *eps)
    assert s.status in ("ok", "infeasible", "failed", "inaccurate")
    if s.status == "failed":  # OSQP neither converged nor certified infeasibility: marked, no numbers
        assert np.all(np.isnan(s.F))
        return
    if s.status == "inaccurate":  # OSQP's slightly infeasible point, not certified by the active set: marked
        F, _, st_, _ = TrajectoryQP(mech).solve(W[None], np.array(tau)[None], eps[None], fallback=False)
        assert st_ == ["failed"]
        return
    if s.status == "infeasible":
        r = TendonForceQP(mech, reserves=True).solve(W, np.array(tau), *eps)
        if K == 0:  # eq. (14) is then satisfiable by zero forces: the reserves always answer
            assert r.status in ("reserve", "ok")
            assert np.max(np.abs(W.T @ r.F + r.reserve - np.array(tau))) <= 1e-6 * max(np.max(np.abs(tau)), 1e-3)
        return
    assert np.max(np.abs(W.T @ s.F - np.array(tau))) <= 1e-6 * max(np.max(np.abs(tau)), 1e-3)
    # eq. (14) to 1e-7 of the frame's largest force: the active-set solution is exact on
    # its active set up to the DELTA regularisation of degenerate sets (DELTA times a
    # large multiplier), seen at 1.3e-8 of the force (1.1e-6 N of 83 N, the example pinned
    # above); the alphas reported are P/F put onto their bounds, and for a muscle below
    # ZERO_FORCE_N (1e-6 N, "silent") the prior, so 1e-6 N is the floor
    assert np.max(np.abs(mech.constraint_residuals(s.F, s.alpha, *eps))) < max(1e-6, 1e-7 * float(np.max(s.F)))
    assert s.F.min() >= 0.0  # polished onto the bounds
