"""The feasible fingertip force set against an independent LP, and the capability command."""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import linprog

from mjfinger import MUSCLES, TENDON_INDEX
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.capability import CapabilityProblem
from mjfinger.dynamics.tendon_qp import TrajectoryQP

PARAMS = load_defaults()
T = TENDON_INDEX


@pytest.fixture(scope="module", params=[(45, 0, 45, 10), (20, -10, 60, 30)])
def problem(request):
    return CapabilityProblem(PARAMS, np.radians(request.param), source="analytic")


def independent_max(problem, d):
    """max d . f by another formulation: the reduced unknowns w (7 muscles + 3 shares;
    the bands follow from eq. 14 through TrajectoryQP's Z), the moment equations in the
    null-space form n^T tau = 0 with f = pinv(J^T) tau, strength as w bounds; solved
    with HiGHS' interior-point method (the capability LP uses its simplex)."""
    qp = TrajectoryQP(problem.mech)
    Z, X0, Gz, h, GX0 = qp.Z, qp.X0, qp.Gz, qp.h, qp.G @ qp.X0
    eps = problem.eps
    x0 = X0 @ eps  # the bands' elastic part
    At = problem.W.T @ Z[:11]  # tau = At w + W^T x0[:11]
    c0 = problem.W.T @ x0[:11]
    null = np.linalg.svd(problem.J)[2][-1]  # J null = 0: tau must lie in range(J^T)
    Jp = np.linalg.pinv(problem.J.T)  # f = Jp tau
    bounds = [(0.0, problem.F_max[i]) for i in range(len(MUSCLES))] + [(None, None)] * 3
    res = linprog(-(d @ Jp @ At), A_ub=Gz, b_ub=h - GX0 @ eps, A_eq=(null @ At)[None], b_eq=[-(null @ c0)],
                  bounds=bounds, method="highs-ipm")
    assert res.status == 0, res.message
    return float(d @ Jp @ (At @ res.x + c0))


def _reduced_form(problem):
    """The feasible set in the reduced unknowns of independent_max: tau = At w + c0,
    f = Jp tau, n^T tau = 0, Gz w <= h - G X0 eps, strength as bounds on w."""
    qp = TrajectoryQP(problem.mech)
    eps = problem.eps
    x0 = qp.X0 @ eps
    At = problem.W.T @ qp.Z[:11]
    c0 = problem.W.T @ x0[:11]
    null = np.linalg.svd(problem.J)[2][-1]
    Jp = np.linalg.pinv(problem.J.T)
    bounds = [(0.0, problem.F_max[i]) for i in range(len(MUSCLES))] + [(None, None)] * 3
    return At, c0, null, Jp, qp.Gz, qp.h - qp.G @ qp.X0 @ eps, bounds


def feasible_along(problem, d, s):
    """Is the fingertip force f = s d [N] feasible? A feasibility LP (zero objective) in
    the reduced form, written from the definition: equilibrium with f exactly s d."""
    At, c0, null, Jp, Gz, h, bounds = _reduced_form(problem)
    A_eq = np.vstack([null @ At, Jp @ At])  # n^T tau = 0 and Jp tau = s d
    b_eq = np.concatenate([[-(null @ c0)], s * d - Jp @ c0])
    res = linprog(np.zeros(At.shape[1]), A_ub=Gz, b_ub=h, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs-ipm")
    assert res.status in (0, 2), res.message  # solved (feasible) or infeasible
    return res.status == 0


def bisect_along(problem, d, tol=1e-8):
    """The largest s with s d feasible, by bisection on feasible_along: the definition of
    "the largest force along d", with no optimisation over s at all."""
    lo, hi = 0.0, 1.0
    assert feasible_along(problem, d, lo)  # the relaxed finger holds no load
    while feasible_along(problem, d, hi):
        lo, hi = hi, 2 * hi
        assert hi < 1e5
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible_along(problem, d, mid) else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_max_along_is_the_largest_feasible_force_along_the_direction(seed):
    """max_along(d) against a bisection on feasibility (f = s d) at random postures and
    directions: to 1e-6 N (the bisection stops at 1e-8 N; HiGHS' feasibility tolerance is
    ~1e-9 of the force scale, ~1e-7 N). Its force is s d, and the support value is never
    below it (n . (s d) = s for n = d)."""
    rng = np.random.default_rng(100 + seed)
    q = np.radians([rng.uniform(5, 80), rng.uniform(-15, 15), rng.uniform(10, 90), rng.uniform(5, 60)])
    problem = CapabilityProblem(PARAMS, q, source=("analytic", "mujoco")[seed % 2])
    for d in rng.normal(size=(3, 3)):
        d /= np.linalg.norm(d)
        r = problem.max_along(d)
        assert r.max_force_N == pytest.approx(bisect_along(problem, d), abs=1e-6)
        np.testing.assert_allclose(r.force_N, r.max_force_N * d, atol=1e-9)
        assert np.linalg.norm(np.cross(r.force_N, d)) < 1e-7 * max(1.0, r.max_force_N)
        assert problem.support(d).support_N >= r.max_force_N - 1e-7


def test_max_along_at_the_outside_checks_posture():
    """The case an outside check measured with its own bisection: at (15, -5, 30, 10) deg,
    analytic arms, +y: 4.0 N along +y is feasible, 4.1 N is not (the support value along
    +y is 13.37 N, its maximiser 23 N off the axis)."""
    problem = CapabilityProblem(PARAMS, np.radians([15, -5, 30, 10]), source="analytic")
    d = np.array([0.0, 1.0, 0.0])
    assert feasible_along(problem, d, 4.0) and not feasible_along(problem, d, 4.1)
    assert 4.0 < problem.max_along(d).max_force_N < 4.1
    sup = problem.support(d)
    assert sup.support_N == pytest.approx(13.37, abs=0.01)
    assert np.linalg.norm(np.cross(sup.force_N, d)) > 20  # the support's force points far off +y


def test_max_along_is_where_the_ray_leaves_the_polytope(problem):
    """The ray s d (s >= 0) leaves the polytope {f: n_k . f <= b_k} at s = min over the
    facets facing it of b_k / (n_k . d): to 1e-6 relative."""
    poly = problem.polytope()
    N, b = poly["normals"], poly["offsets_N"]
    rng = np.random.default_rng(7)
    for d in rng.normal(size=(10, 3)):
        d /= np.linalg.norm(d)
        den = N @ d
        ray = float(np.min(b[den > 1e-12] / den[den > 1e-12]))
        assert problem.max_along(d).max_force_N == pytest.approx(ray, rel=1e-6, abs=1e-6)


def test_polytope_support_equals_an_independent_lp(problem):
    """h(d) = max over the polytope's vertices of d . v must equal the LP optimum in any
    direction: to 1e-6 relative (the two HiGHS methods stop at ~1e-9 of the force scale)."""
    poly = problem.polytope()
    V = poly["vertices_N"]
    rng = np.random.default_rng(4)
    for d in rng.normal(size=(25, 3)):
        d /= np.linalg.norm(d)
        ref = independent_max(problem, d)
        assert np.max(V @ d) == pytest.approx(ref, rel=1e-6, abs=1e-6)
    # the facets describe the same set: every vertex on or inside every facet plane
    assert np.all(V @ poly["normals"].T <= poly["offsets_N"] + 1e-6 * np.max(np.abs(V)))
    assert poly["volume_N3"] > 0


def test_the_optimum_is_a_static_equilibrium_within_strength(problem):
    r = problem.max_along(np.array([0.0, 0.0, -1.0]))
    F = r.tendon_forces_N
    np.testing.assert_allclose(problem.W.T @ F, problem.J.T @ r.force_N, atol=1e-7 * max(1, r.max_force_N))
    res = problem.mech.constraint_residuals(F, r.alphas, *problem.eps)
    assert np.max(np.abs(res)) < 1e-6 * max(1.0, float(np.max(F)))
    assert np.all(F >= 0)
    Fm = F[[T[m] for m in MUSCLES]]
    assert np.all(Fm <= problem.F_max * (1 + 1e-9))
    assert set(r.binding) == {m for i, m in enumerate(MUSCLES) if Fm[i] >= problem.F_max[i] * (1 - 1e-7)}
    assert r.max_force_N > 0


def test_stronger_muscles_scale_the_set_when_nothing_else_binds():
    """With K = 0 (no elastic offset) every constraint is homogeneous but the strengths:
    doubling the specific tension doubles every maximal force exactly."""
    q = np.radians([45, 0, 45, 10])
    p1 = PARAMS.with_overrides({"model.K_N_per_m": "0"})
    p2 = p1.with_overrides({"model.muscle.specific_tension_Pa": "6e5"})
    a, b = CapabilityProblem(p1, q, source="analytic"), CapabilityProblem(p2, q, source="analytic")
    for d in np.eye(3):
        assert b.max_along(d).max_force_N == pytest.approx(2 * a.max_along(d).max_force_N, rel=1e-7)


def cli(*args):
    p = subprocess.run([sys.executable, "-m", "mjfinger", "capability", *args], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


def test_capability_command_direction_polytope_and_files(tmp_path):
    rc, out, err = cli("--posture", "45,0,45,10", "--direction", "0,0,-1", "--json")
    assert rc == 0, err
    r = json.loads(out)
    assert {"max_force_N", "direction_world", "tendon_forces_N", "alphas", "muscle_max_N", "binding"} <= set(r)
    assert r["muscle_max_N"]["FDP"] == pytest.approx(4.79e-4 * 3.0e5)
    floats = []

    def collect(v):
        if isinstance(v, float):
            floats.append(v)
        elif isinstance(v, (dict, list)):
            for x in v.values() if isinstance(v, dict) else v:
                collect(x)

    collect(r)
    assert floats and all(float(f"{v:.4g}") == v for v in floats), "printed to 4 significant digits (no 41.699999999999996)"
    rc, out, err = cli("--posture", "45,0,45,10", "--out", str(tmp_path / "cap"), "--source", "analytic")
    assert rc == 0, err
    rep = json.loads((tmp_path / "cap" / "capability.json").read_text())
    assert {"vertices_N", "facets", "volume_N3", "directions"} <= set(rep)
    assert set(rep["directions"]) == {"palmar", "dorsal", "radial", "ulnar", "distal", "proximal", "pad_normal"}
    assert (tmp_path / "cap" / "capability.png").stat().st_size > 5000
    rc, _, err = cli("--posture", "45,0,45,10", "--direction", "0,0,0")
    assert rc == 2 and err.startswith("error:") and "non-zero" in err
    rc, _, err = cli("--posture", "45,0,45,10", "--set", "model.muscle.specific_tension_Pa=0")
    assert rc == 2 and "physical domain" in err


def test_capability_along_a_trajectory_is_the_lp_at_each_frame():
    """output.capability: per loaded frame, the largest force along the frame's own load
    (the finger pushes with -tip force) and the task's share of it; NaN without a load."""
    from mjfinger.config.experiment import load_experiment
    from mjfinger.dynamics.pipeline import run_pipeline

    exp = load_experiment("pinch", {"output.capability": "true", "trajectory.duration_s": "0.25"})
    res = run_pipeline(exp)
    cap, share = res.capability[:, 0], res.capability[:, 1]
    loaded = np.linalg.norm(res.inverse.tip_force, axis=1) > 1e-9
    assert np.all(np.isnan(cap[~loaded])) and np.all(np.isfinite(cap[loaded]))
    k = int(np.nonzero(loaded)[0][-1])
    ref = CapabilityProblem(exp.params, res.kin.q[k]).max_along(-res.inverse.tip_force[k]).max_force_N
    assert cap[k] == pytest.approx(ref, rel=1e-9)
    assert share[k] == pytest.approx(np.linalg.norm(res.inverse.tip_force[k]) / ref, rel=1e-9)
    assert 0 < share[k] < 1  # a 1 N pinch is far from the finger's limit


@pytest.mark.parametrize("q_deg,sets", [((45.0, 0.0, 45.0, 10.0), {}), ((30.0, 5.0, 20.0, 10.0), {}),
                                        ((60.0, 0.0, 80.0, 40.0), {"model.palsy": "ulnar"})])
def test_the_warm_started_polytope_is_the_linprog_one(q_deg, sets):
    """The polytope from one warm-started HiGHS model (the default) and from scipy's
    linprog afresh for each LP (the method before it) are the same set: each one's facet
    offsets are the other's support values along the facet normals, to 1e-6 of the set's
    size, and the volumes agree to 1e-6 relative (the issue's bounds; measured ~1e-14)."""
    params = load_defaults().with_overrides(sets) if sets else load_defaults()
    a = CapabilityProblem(params, np.radians(q_deg)).polytope()
    old = CapabilityProblem(params, np.radians(q_deg))
    old.warm = False
    b = old.polytope()
    scale = float(np.max(np.abs(b["vertices_N"])))
    for P, Q in ((a, b), (b, a)):
        for n, off in zip(P["normals"], P["offsets_N"]):
            assert np.max(Q["vertices_N"] @ n) == pytest.approx(off, abs=1e-6 * scale)
    assert a["volume_N3"] == pytest.approx(b["volume_N3"], rel=1e-6)
