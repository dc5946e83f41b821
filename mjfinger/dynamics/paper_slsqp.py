"""The paper's own formulation of the static optimisation, solved as printed: the
bilinear problem of eqs. (14)-(17) in (F, alpha), by scipy's SLSQP from a start.

It is the check of the convex reformulation (mjfinger.dynamics.tendon_qp): where SLSQP
converges, its cost is never below the QP's global optimum (benchmarks, tests).
"""

from __future__ import annotations

import numpy as np

from mjfinger.core.status import FrameStatus
from mjfinger.dynamics.criteria import CRITERIA, MUSCLE_TENDON_COLUMNS
from mjfinger.dynamics.extensor import ALPHAS, N_F, ExtensorMechanism, FrameSolution, T, TendonForces


class PaperSLSQP:
    """The paper's formulation: unknowns (F, alpha), bilinear equality constraints,
    solved with scipy's SLSQP. Used as a check of the QP; no reserves."""

    def __init__(self, mech: ExtensorMechanism, *, tol: float = 1e-12, max_iter: int = 500):
        self.mech, self.tol, self.max_iter = mech, tol, max_iter
        self._w = np.zeros(N_F)  # eq. (17)'s weights (mjfinger.dynamics.criteria.paper), zero for the bands
        self._w[MUSCLE_TENDON_COLUMNS] = CRITERIA["paper"].muscle_weights(mech)

    def solve(self, W: np.ndarray, tau: np.ndarray, eps_RB: float, eps_UB: float, *, x0: np.ndarray | None = None) -> FrameSolution:
        """One frame the paper's way: moment arms W [m/rad] (11, 4), joint moments tau [N m] (4,), band strains eps_RB, eps_UB
        [m], started at x0 (F (11,) then the 3 alphas; default 1 N and the priors) -> FrameSolution, status 'failed' where
        SLSQP does not converge onto the constraints."""
        mech, w = self.mech, self._w
        prior = np.array([mech.alpha_prior[a] for a in ALPHAS])

        def unpack(y):
            return y[:N_F], {"LU": y[N_F], "UI": y[N_F + 1], "LE": y[N_F + 2]}

        # a moment equation with no arm and no moment constrains nothing (a joint the study
        # leaves free, pipeline free_dofs): SLSQP is given only the others, or its LSQ
        # subproblem is singular
        rows = np.nonzero(np.any(W != 0.0, axis=0) | (tau != 0.0))[0]
        Wk, tk, e = W[:, rows], tau[rows], len(rows)

        def eq(y):
            F, al = unpack(y)
            return np.concatenate([Wk.T @ F - tk, mech.constraint_residuals(F, al, eps_RB, eps_UB)])

        def eq_jac(y):
            F, al = unpack(y)
            J = np.zeros((e + 4, N_F + 3))
            J[:e, :N_F] = Wk.T
            F_LE = F[T["EC"]] + F[T["EI"]]
            a_lu, a_ui, a_le = al["LU"], al["UI"], al["LE"]
            J[e, [T["TE"], T["RB"], T["UB"]]] = [1, -mech.chi_RB, -mech.chi_UB]
            J[e + 1, T["RB"]], J[e + 1, T["LU"]] = 1, -a_lu
            J[e + 1, T["EC"]] = J[e + 1, T["EI"]] = -a_le
            J[e + 1, N_F], J[e + 1, N_F + 2] = -F[T["LU"]], -F_LE
            J[e + 2, T["UB"]], J[e + 2, T["UI"]] = 1, -a_ui
            J[e + 2, T["EC"]] = J[e + 2, T["EI"]] = -a_le
            J[e + 2, N_F + 1], J[e + 2, N_F + 2] = -F[T["UI"]], -F_LE
            J[e + 3, T["ES"]], J[e + 3, T["LU"]], J[e + 3, T["UI"]] = 1, -(1 - a_lu), -(1 - a_ui)
            J[e + 3, T["EC"]] = J[e + 3, T["EI"]] = -(1 - 2 * a_le)
            J[e + 3, N_F], J[e + 3, N_F + 1], J[e + 3, N_F + 2] = F[T["LU"]], F[T["UI"]], 2 * F_LE
            return J

        ub = mech.upper_forces()
        bounds = [(0.0, None if np.isinf(u) else u) for u in ub] + [tuple(mech.alpha_bounds[a]) for a in ALPHAS]
        cons = [{"type": "eq", "fun": eq, "jac": eq_jac}]
        if mech.lu_fdp_tension:
            cons.append({"type": "ineq", "fun": lambda y: np.array([y[T["FDP"]] - y[T["LU"]]]),
                         "jac": lambda y: np.eye(N_F + 3)[[T["FDP"]]] - np.eye(N_F + 3)[[T["LU"]]]})
        if x0 is None:
            x0 = np.concatenate([np.ones(N_F), prior])
        from scipy.optimize import minimize  # (lazy: scipy.optimize is a second of start-up)
        res = minimize(lambda y: float(np.sum(w * y[:N_F] ** 2)), x0, jac=lambda y: np.concatenate([2 * w * y[:N_F], np.zeros(3)]),
                       method="SLSQP", bounds=bounds, constraints=cons, options={"ftol": self.tol, "maxiter": self.max_iter})
        F, al = unpack(res.x)
        ok = res.success and np.max(np.abs(eq(res.x))) < 1e-6
        return FrameSolution(F.copy(), {k: float(v) for k, v in al.items()}, np.zeros(4), float(mech.muscle_cost(F)),
                             FrameStatus.OK if ok else FrameStatus.FAILED, int(res.nit))


class PaperSequential:
    """The paper's own computation, as its text implies it ("estimated together with the
    forces using a non-linear optimization algorithm"; alpha_LU "remains approximately at
    its initial value of 0.67"): the bilinear problem of eqs. (14)-(17) solved locally by
    SLSQP frame after frame, the first frame from the paper's initial alphas
    (model.alpha_prior: 0.67, 0.333, 0.33) and forces of 1 N, every later frame from the
    previous frame's solution. A local optimum need not be the global one (TrajectoryQP):
    the study reports the cost gap frame by frame. Chunks of a run continue the sequence."""

    def __init__(self, mech: ExtensorMechanism):
        self.mech, self.slsqp, self.start = mech, PaperSLSQP(mech), None

    def solve_frames(self, W: np.ndarray, tau: np.ndarray, eps: np.ndarray) -> TendonForces:
        """W (T, 11, 4) [m/rad], tau (T, 4) [N m], eps (T, 2) [m] -> TendonForces, in order."""
        sols = []
        for k in range(len(W)):
            sol = self.slsqp.solve(W[k], tau[k], eps[k, 0], eps[k, 1], x0=self.start)
            sols.append(sol)
            if sol.status == FrameStatus.OK:  # the next frame starts where this one ended
                self.start = np.concatenate([sol.F, [sol.alpha[a] for a in ALPHAS]])
        n = len(sols)
        return TendonForces(np.array([s_.F for s_ in sols]).reshape(n, N_F),
                            np.array([[s_.alpha[a] for a in ALPHAS] for s_ in sols]).reshape(n, 3),
                            np.zeros((n, 4)), [s_.status for s_ in sols], {"slsqp_frames": n})
