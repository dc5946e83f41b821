"""Every optimality criterion against an independent oracle: scipy's SLSQP on the paper's own
bilinear problem (Brook et al. 1995, eqs. 14-16) in its own unknowns, the eleven tendon
tensions F and the three alphas (LU, UI, LE), from many starting points.

The constraints and the five objectives below are written here from the paper's equations
and the criteria's definitions, not taken from the product. On random feasible frames, for
each criterion, the convex reformulation (ConicTendonForces; TrajectoryQP too for the
quadratic criteria) must return 'ok', meet eqs. (14)-(15) and the bounds, and cost - by the
functions here - what the best of the oracle's local optima costs: the product claims the
GLOBAL optimum, and SLSQP's best over many starts of a small problem is taken to be it.
"""

import numpy as np
import pytest
from scipy.optimize import minimize

from mjfinger import MUSCLES, TENDON_INDEX, TENDONS
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.criteria import CRITERIA, Cost
from mjfinger.dynamics.extensor import ALPHAS, ExtensorMechanism
from mjfinger.model.excursion import ExcursionModel, range_of_motion
from mjfinger.model.readings import band_epsilons

PARAMS = load_defaults()
MECH = ExtensorMechanism.from_params(PARAMS)
T = TENDON_INDEX
NF = len(TENDONS)
M_IDX = np.array([T[m] for m in MUSCLES])  # the seven muscles, the only tendons that carry a cost
PCSA = np.array([MECH.pcsa[m] for m in MUSCLES])
F_MAX = MECH.max_forces()
ALPHA_LO = np.array([MECH.alpha_bounds[k][0] for k in ALPHAS])
ALPHA_HI = np.array([MECH.alpha_bounds[k][1] for k in ALPHAS])
N_FRAMES = 20


# --- the criteria, from their definitions, over the muscle forces f = F[M_IDX] ---------------
# each is (value, gradient with respect to f)

def _paper(f):
    s = 1e-4 / PCSA  # eq. (17), scaled to N^2: (F * 1 cm^2 / PCSA)^2
    return np.sum((f * s) ** 2), 2 * f * s**2


def _activation3(f):
    a = np.maximum(f, 0.0) / F_MAX  # a round-off negative force must not lower a cube
    return np.sum(a**3), 3 * a**2 / F_MAX


def _force1(f):
    return np.sum(f), np.ones_like(f)


def _force2(f):
    return np.sum(f**2), 2 * f


def _minmax(f):
    return np.max(f / F_MAX), None  # minimised through an epigraph variable, see _oracle


CRITERION = {"paper": _paper, "activation3": _activation3, "minmax": _minmax, "force1": _force1, "force2": _force2}


def criterion_value(name, F):
    return CRITERION[name](np.asarray(F)[M_IDX])[0]


# --- the constraints, eqs. (14)-(16) ---------------------------------------------------------

def eq14_residuals(F, a, eps, mech=MECH):
    """(14a)-(14d) as residuals [N]; a = (alpha_LU, alpha_UI, alpha_LE), eps = (eps_RB, eps_UB)."""
    aLU, aUI, aLE = a
    F_LE = F[T["EC"]] + F[T["EI"]]
    return np.array([
        F[T["TE"]] - mech.chi_RB * F[T["RB"]] - mech.chi_UB * F[T["UB"]],
        F[T["RB"]] - aLU * F[T["LU"]] - aLE * F_LE + mech.K * eps[0],
        F[T["UB"]] - aUI * F[T["UI"]] - aLE * F_LE + mech.K * eps[1],
        F[T["ES"]] - (1 - aLU) * F[T["LU"]] - (1 - 2 * aLE) * F_LE - (1 - aUI) * F[T["UI"]] - mech.K * (eps[0] + eps[1]),
    ])


def _eq14_jacobian(F, a, mech=MECH):
    """d(eq14_residuals)/d(F, alpha), (4, 14)."""
    aLU, aUI, aLE = a
    F_LE = F[T["EC"]] + F[T["EI"]]
    J = np.zeros((4, NF + 3))
    J[0, T["TE"]], J[0, T["RB"]], J[0, T["UB"]] = 1.0, -mech.chi_RB, -mech.chi_UB
    J[1, T["RB"]], J[1, T["LU"]], J[1, T["EC"]], J[1, T["EI"]] = 1.0, -aLU, -aLE, -aLE
    J[1, NF + 0], J[1, NF + 2] = -F[T["LU"]], -F_LE
    J[2, T["UB"]], J[2, T["UI"]], J[2, T["EC"]], J[2, T["EI"]] = 1.0, -aUI, -aLE, -aLE
    J[2, NF + 1], J[2, NF + 2] = -F[T["UI"]], -F_LE
    J[3, T["ES"]], J[3, T["LU"]], J[3, T["UI"]] = 1.0, -(1 - aLU), -(1 - aUI)
    J[3, T["EC"]] = J[3, T["EI"]] = -(1 - 2 * aLE)
    J[3, NF + 0], J[3, NF + 1], J[3, NF + 2] = F[T["LU"]], F[T["UI"]], 2 * F_LE
    return J


def _violation(F, a, W, tau, eps, mech=MECH):
    """The largest constraint violation, in N (moments divided by the largest moment arm)."""
    arm = np.max(np.abs(W))
    upper = mech.upper_forces()
    v = [np.max(np.abs(W.T @ F - tau)) / arm, np.max(np.abs(eq14_residuals(F, a, eps, mech))),
         max(0.0, -F.min()), max(0.0, np.max(F - upper)),
         max(0.0, np.max(ALPHA_LO - a)), max(0.0, np.max(a - ALPHA_HI))]
    if mech.lu_fdp_tension:
        v.append(max(0.0, F[T["LU"]] - F[T["FDP"]]))
    return max(v)


def _oracle(name, W, tau, eps, F0, rng, mech=MECH, n_random=4):
    """The best feasible local optimum SLSQP finds from several starts: the alpha priors,
    the corners of the alpha box and random alphas. For each start, the forces first come
    from the problem with the alphas held fixed (linear constraints, a convex objective:
    SLSQP finds that problem's own optimum), from F0, a feasible point of the frame."""
    arm = np.max(np.abs(W))
    upper = mech.upper_forces()
    epi = name == "minmax"
    nx = NF + 3 + epi
    bounds = [(0.0, None if np.isinf(u) else u) for u in upper] + list(zip(ALPHA_LO, ALPHA_HI)) + [(0.0, None)] * epi
    # a fixed scale of the objective, so that ftol is relative: its value at the feasible F0
    scale = max(criterion_value(name, F0), 1e-12)

    def objective(x):
        if epi:
            g = np.zeros(nx)
            g[-1] = 1.0 / scale
            return x[-1] / scale, g
        v, gf = CRITERION[name](x[M_IDX])
        g = np.zeros(nx)
        g[M_IDX] = gf / scale
        return v / scale, g

    def eq(x):
        F, a = x[:NF], x[NF:NF + 3]
        return np.concatenate([(W.T @ F - tau) / arm, eq14_residuals(F, a, eps, mech)])

    def eq_jac(x):
        F, a = x[:NF], x[NF:NF + 3]
        J = np.zeros((8, nx))
        J[:4, :NF] = W.T / arm
        J[4:, :NF + 3] = _eq14_jacobian(F, a, mech)
        return J

    ineq_rows = []
    if epi:  # t - F_m / F_max_m >= 0
        A = np.zeros((len(MUSCLES), nx))
        A[np.arange(len(MUSCLES)), M_IDX] = -1.0 / F_MAX
        A[:, -1] = 1.0
        ineq_rows.append(A)
    if mech.lu_fdp_tension:  # F_FDP - F_LU >= 0
        A = np.zeros((1, nx))
        A[0, T["FDP"]], A[0, T["LU"]] = 1.0, -1.0
        ineq_rows.append(A)
    cons = [{"type": "eq", "fun": eq, "jac": eq_jac}]
    if ineq_rows:
        A = np.vstack(ineq_rows)
        cons.append({"type": "ineq", "fun": lambda x: A @ x, "jac": lambda x: A})

    def start(F, a):
        x = np.concatenate([F, a, [np.max(F[M_IDX] / F_MAX)] if epi else []])
        return x

    prior = np.array([mech.alpha_prior[k] for k in ALPHAS])
    corners = [np.where([(c >> i) & 1 for i in range(3)], ALPHA_HI, ALPHA_LO) for c in range(8)]
    alphas = [prior, *corners, *(ALPHA_LO + (ALPHA_HI - ALPHA_LO) * rng.random((n_random, 3)))]
    opts = {"ftol": 1e-14, "maxiter": 500}
    best = (np.inf, None)
    for a0 in alphas:
        fixed = cons + [{"type": "eq", "fun": lambda x, a0=a0: x[NF:NF + 3] - a0,
                         "jac": lambda x: np.eye(3, nx, NF)}]
        r = minimize(objective, start(F0, a0), jac=True, method="SLSQP", bounds=bounds, constraints=fixed, options=opts)
        x0 = r.x if _violation(r.x[:NF], r.x[NF:NF + 3], W, tau, eps, mech) < 1e-7 else start(F0, a0)
        r = minimize(objective, x0, jac=True, method="SLSQP", bounds=bounds, constraints=cons, options=opts)
        F, a = r.x[:NF], r.x[NF:NF + 3]
        if _violation(F, a, W, tau, eps, mech) < 1e-8:
            best = min(best, (criterion_value(name, F), r.x.tolist()), key=lambda b: b[0])
    return best[0], None if best[1] is None else np.array(best[1])


def random_feasible_frames(n, seed, mech=MECH):
    """Postures, moment arms, joint moments and band strains that an admissible (F, alpha)
    produces, that F with them: muscle forces and alphas drawn at random, the band tendons
    from eq. (14), tau = W^T F (as tests/test_tendon_qp.py draws its frames)."""
    rng = np.random.default_rng(seed)
    rom = range_of_motion(PARAMS)
    em = ExcursionModel.from_params(PARAMS)
    lo = np.array([rom[j][0] for j in rom])
    hi = np.array([rom[j][1] for j in rom])
    out = []
    while len(out) < n:
        q = lo + (hi - lo) * rng.random(4)
        E, W = em.evaluate(q)
        eps = band_epsilons(E[None], "literal")[0]
        F = np.zeros(NF)
        for m in MUSCLES:
            F[T[m]] = rng.exponential(2.0) * (rng.random() < 0.7)
        a = ALPHA_LO + (ALPHA_HI - ALPHA_LO) * rng.random(3)
        # the band tendons solve eq. (14) for these muscle forces: residuals zero
        F[[T["TE"], T["RB"], T["UB"], T["ES"]]] = 0.0
        r = -eq14_residuals(F, a, eps, mech)
        F[T["RB"]], F[T["UB"]], F[T["ES"]] = r[1], r[2], r[3]
        F[T["TE"]] = mech.chi_RB * F[T["RB"]] + mech.chi_UB * F[T["UB"]]
        if np.all(F >= 0) and (not mech.lu_fdp_tension or F[T["FDP"]] >= F[T["LU"]]):
            out.append((q, W, W.T @ F, eps, F))
    return out


FRAMES = random_feasible_frames(N_FRAMES, seed=21)


def _frames(scale):
    """FRAMES with every force, moment and band strain times `scale` (eq. 14 is linear in
    them: still feasible, the optimum scaled). 30 x puts the optimal activations above 1:
    a heavy frame, where an interior-point solve must neither stall nor stop early."""
    return [(q, W, tau * scale, eps * scale, F0 * scale) for q, W, tau, eps, F0 in FRAMES]


def _solve(solver_cls, name, frames):
    W, tau, eps = (np.array([f[i] for f in frames]) for i in (1, 2, 3))
    return solver_cls(MECH, Cost.paper().with_criterion(name)).solve_frames(W, tau, eps)


def test_the_oracle_covers_every_criterion():
    assert set(CRITERION) == set(CRITERIA)


@pytest.mark.parametrize("scale", [1.0, 30.0])
@pytest.mark.parametrize("name", list(CRITERION))
def test_criterion_reaches_the_global_optimum_of_the_bilinear_problem(name, scale):
    from mjfinger.dynamics.conic import ConicTendonForces
    from mjfinger.dynamics.tendon_qp import TrajectoryQP

    frames = _frames(scale)[: N_FRAMES if scale == 1.0 else 6]  # (the oracle is slow on heavy frames: six of them)
    res = _solve(ConicTendonForces, name, frames)
    qp = _solve(TrajectoryQP, name, frames) if name in ("paper", "force2") else None
    rng = np.random.default_rng(7)
    for k, (_q, W, tau, eps, F0) in enumerate(frames):
        assert res.status[k] == "ok", (k, res.status[k])
        F, a = res.F[k], res.alpha[k]
        # eq. (15): an interior-point solve is accurate to ~1e-8 relative, 1e-6 leaves margin
        assert np.max(np.abs(W.T @ F - tau)) <= 1e-6 * np.max(np.abs(tau)), k
        # eq. (14) with the alphas the product reports: 1e-5 N per unit scale, forces being ~0.1-10 N
        assert np.max(np.abs(eq14_residuals(F, a, eps))) < 1e-5 * scale, k
        # bounds: F >= 0 and the alpha box, to round-off of a solver that polishes onto them
        assert F.min() >= -1e-9 * scale, k
        assert np.all(a >= ALPHA_LO - 1e-9) and np.all(a <= ALPHA_HI + 1e-9), k
        mine = criterion_value(name, F)
        best, x = _oracle(name, W, tau, eps, F0, rng)
        assert x is not None, k  # the frame is feasible (F0 is a solution): some start must succeed
        # the global optimum to 1e-6 relative. The oracle's best is stable to ~1e-12 relative
        # (SLSQP with ftol 1e-14 on an objective scaled to ~1, constraints met to 1e-8 N and in
        # practice to 1e-14; thirty random starts instead of four change no best value by more
        # than 1.4e-12), so 1e-6 is the product's allowance: room for an interior-point solve's
        # stopping tolerances and Cost.tie_tolerance (1e-7), none for a local optimum. Above by
        # more: the product missed the optimum. Below by more: the oracle missed the global
        # optimum (the product's point is feasible, checked above) - a fault of this test.
        rel = (mine - best) / max(abs(best), 1e-12)
        assert abs(rel) <= 1e-6, (name, k, mine, best, rel)
        if qp is not None:
            assert qp.status[k] == "ok", (k, qp.status[k])
            # the active-set QP polishes onto its active set: the same optimum to 1e-6 relative
            assert criterion_value(name, qp.F[k]) == pytest.approx(best, rel=1e-6, abs=1e-12), k
