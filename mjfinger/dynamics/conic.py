"""Tendon forces under any criterion, frame by frame, with Clarabel (an interior-point
conic solver): the criteria that are not quadratic, and the frames with EMG bounds.

The unknowns and constraints are those of mjfinger.dynamics.qp_problem; each form of
mjfinger.dynamics.criteria becomes a conic programme:

    quadratic  min x^T H x                                  (the QP itself)
    power      min sum s_m + sum u_k,  s_m >= c_m F_m^p,  u_k >= lambda c_k |P_k - prior_k F_k|^p
               (power cones (s, 1, c^(1/p) F) in K_pow(1/p); the alpha pull of the same degree
               as the criterion, c_k the mean weight of the alpha's muscles)
    linear     min sum c_m F_m                              (a linear programme)
    max        min t,  c_m F_m <= t                         (a linear programme)

plus reserve_weight |r|^2 for the reserve moments. A criterion with `tie_break` is solved
again for the least eq. (17) cost (with the alpha pull) among its optima: the criterion
kept within tie_tolerance of the first solve's optimum, the reserves at its values.
"""

from __future__ import annotations

import clarabel
import numpy as np
import scipy.sparse as sp

from mjfinger.core.status import FrameStatus
from mjfinger.dynamics.criteria import MUSCLE_TENDON_COLUMNS, Cost
from mjfinger.dynamics.extensor import N_F, ZERO_FORCE_N, ExtensorMechanism, T, TendonForces, onto_force_bounds
from mjfinger.dynamics.qp_problem import ALPHA_MUSCLES, I_P, frame_bounds, pull_vectors, qp_matrices

BOUND_TOL = 1e-7  # [N] per N of the frame's largest force: Clarabel's round-off put onto a bound
MOMENT_TOL = 1e-7  # [N m] per N likewise: a frame missing its moment equations by more is 'inaccurate'
_STATUS = {"Solved": FrameStatus.OK, "AlmostSolved": FrameStatus.INACCURATE, "PrimalInfeasible": FrameStatus.INFEASIBLE,
           "AlmostPrimalInfeasible": FrameStatus.INFEASIBLE}


def _settings():
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs, s.tol_gap_rel, s.tol_feas = 1e-10, 1e-8, 1e-9
    s.tol_infeas_abs, s.tol_infeas_rel = 1e-10, 1e-10
    s.max_iter = 400
    return s


class ConicTendonForces:
    """Clarabel on each frame, for `cost`'s criterion (any form); reserves as in the QP."""

    def __init__(self, mech: ExtensorMechanism, cost: Cost | None = None, *, reserves: bool = False):
        self.mech, self.reserves = mech, reserves
        self.cost = cost = cost or Cost.paper()
        self.qm = qp_matrices(mech, cost, reserves=reserves)
        self.tie_qm = qp_matrices(mech, cost.with_criterion("paper"), reserves=reserves) if cost.criterion.tie_break else None
        self.n = self.qm.A.shape[1]
        self.weights = cost.criterion.muscle_weights(mech)
        self._settings = _settings()

    # --- one conic programme ------------------------------------------------------
    @staticmethod
    def _rows(A: np.ndarray, l: np.ndarray, u: np.ndarray):
        """(A_eq, b_eq, A_le, b_le) of l <= A x <= u: equal sides as equations, else one
        A x <= b row per finite side."""
        eq = np.isfinite(l) & (l == u)
        hi = ~eq & np.isfinite(u)
        lo = ~eq & np.isfinite(l)
        return A[eq], l[eq], np.vstack([A[hi], -A[lo]]), np.concatenate([u[hi], -l[lo]])

    def _solve(self, H: np.ndarray, q: np.ndarray, A_eq, b_eq, A_le, b_le, power: list[tuple[np.ndarray, float]], p: float):
        """min x^T H x + q x s.t. A_eq x = b_eq, A_le x <= b_le and, per (a, i) in power,
        x_i >= |a x|^p. Returns (x or None, FrameStatus)."""
        nz = len(q)
        blocks, b, cones = [A_eq, A_le], [b_eq, b_le], [clarabel.ZeroConeT(len(b_eq)), clarabel.NonnegativeConeT(len(b_le))]
        for a, i in power:  # (x_i, 1, a x) in K_pow(1/p):  x_i^(1/p) >= |a x|
            rows = np.zeros((3, nz))
            rows[0, i] = -1.0
            rows[2] = -a
            blocks.append(rows)
            b.append(np.array([0.0, 1.0, 0.0]))
            cones.append(clarabel.PowerConeT(1.0 / p))
        A = sp.csc_matrix(np.vstack(blocks))
        P = sp.csc_matrix(np.triu(2.0 * H))
        sol = clarabel.DefaultSolver(P, q, A, np.concatenate(b), cones, self._settings).solve()
        status = _STATUS.get(str(sol.status).split(".")[-1], FrameStatus.FAILED)
        x = np.asarray(sol.x, dtype=float)
        if status in (FrameStatus.OK, FrameStatus.INACCURATE) and np.all(np.isfinite(x)):
            return x, status
        return None, status

    def _stage_one(self, A_eq, b_eq, A_le, b_le):
        """The criterion's own programme: (x (n,) or None, status, its optimum)."""
        crit, n, c = self.cost.criterion, self.n, self.weights
        muscles = MUSCLE_TENDON_COLUMNS
        form = crit.form
        if form == "quadratic":
            x, st = self._solve(self.qm.H, np.zeros(n), A_eq, b_eq, A_le, b_le, [], 2.0)
            return x, st, None
        if form == "linear":
            q = np.zeros(n)
            q[muscles] = c
            x, st = self._solve(self.qm.H, q, A_eq, b_eq, A_le, b_le, [], 2.0)
            return x, st, None if x is None else float(c @ x[muscles])
        if form == "max":  # one more unknown, t >= c_m F_m
            pad = lambda M: np.hstack([M, np.zeros((len(M), 1))])
            G = np.zeros((len(muscles), n + 1))
            G[np.arange(len(muscles)), muscles] = c
            G[:, n] = -1.0
            H = np.zeros((n + 1, n + 1))
            H[:n, :n] = self.qm.H
            q = np.zeros(n + 1)
            q[n] = 1.0
            x, st = self._solve(H, q, pad(A_eq), b_eq, np.vstack([pad(A_le), G]), np.concatenate([b_le, np.zeros(len(muscles))]),
                                [], 2.0)
            return (None, st, None) if x is None else (x[:n], st, float(x[n]))
        # power: 7 + 3 epigraph unknowns
        p = crit.exponent
        k = len(muscles) + 3
        pad = lambda M: np.hstack([M, np.zeros((len(M), k))])
        power = []
        for j, col in enumerate(muscles):
            a = np.zeros(n + k)
            a[col] = c[j] ** (1.0 / p)
            power.append((a, n + j))
        V = pull_vectors(self.mech, n)
        col_of = {m: j for j, m in enumerate(self.mech.pcsa)}
        for j, mus in enumerate(ALPHA_MUSCLES.values()):
            ck = np.mean([c[col_of[m]] for m in mus])
            power.append((np.concatenate([(self.cost.alpha_pull * ck) ** (1.0 / p) * V[j], np.zeros(k)]), n + len(muscles) + j))
        H = np.zeros((n + k, n + k))
        H[:n, :n] = self.qm.H
        q = np.concatenate([np.zeros(n), np.ones(k)])
        x, st = self._solve(H, q, pad(A_eq), b_eq, pad(A_le), b_le, power, p)
        return (None, st, None) if x is None else (x[:n], st, float(crit.value(x[:N_F], self.mech)))

    def _tie_break(self, x1, value, A_eq, b_eq, A_le, b_le):
        """Among the criterion's optima (within tie_tolerance of `value`), the least eq. (17)."""
        crit, n, c = self.cost.criterion, self.n, self.weights
        muscles = MUSCLE_TENDON_COLUMNS
        bound = value + self.cost.tie_tolerance * max(abs(value), 1e-12)
        if crit.form == "linear":
            G = np.zeros((1, n))
            G[0, muscles] = c
            h = np.array([bound])
        else:  # max: every c_m F_m <= bound
            G = np.zeros((len(muscles), n))
            G[np.arange(len(muscles)), muscles] = c
            h = np.full(len(muscles), bound)
        if self.reserves:  # the reserves stay at the first solve's values
            R = np.zeros((4, n))
            R[:, N_F + 3 :] = np.eye(4)
            A_eq, b_eq = np.vstack([A_eq, R]), np.concatenate([b_eq, x1[N_F + 3 :]])
        return self._solve(self.tie_qm.H, np.zeros(n), A_eq, b_eq, np.vstack([A_le, G]), np.concatenate([b_le, h]), [], 2.0)

    # --- frames -------------------------------------------------------------------
    def solve_frames(self, W: np.ndarray, tau: np.ndarray, eps: np.ndarray, force_bounds: np.ndarray | None = None) -> TendonForces:
        """W (T, 11, 4) [m/rad], tau (T, 4) [N m], eps (T, 2) [m]; force_bounds [N]
        (T, 2, 11): per-frame lower and upper force bounds (EMG), else the constant ones.
        Returns TendonForces (info: 'clarabel_frames')."""
        T_ = len(W)
        F = np.full((T_, N_F), np.nan)
        alpha = np.full((T_, 3), np.nan)
        reserve = np.zeros((T_, 4))
        status = [FrameStatus.FAILED] * T_
        for k in range(T_):
            fb = None if force_bounds is None else force_bounds[k]
            A, l, u = frame_bounds(self.qm, W[k], tau[k], eps[k], self.mech.K, fb)
            rows = self._rows(A, l, u)
            x, st, value = self._stage_one(*rows)
            if x is not None and self.tie_qm is not None:
                x2, st2 = self._tie_break(x, value, *rows)
                x, st = x2, (st if st2 == FrameStatus.OK else st2)  # the worse of the two solves
            status[k] = st
            if x is None:
                continue
            F[k], alpha[k], reserve[k], status[k] = self._answer(x, st, W[k], tau[k], fb)
        return TendonForces(F, alpha, reserve, status, {"clarabel_frames": T_, "osqp_frames": 0, "rounds": 0})

    def _answer(self, x, status, W, tau, fb):
        """F, alpha, reserve and status of one frame from Clarabel's point x."""
        F = x[:N_F].copy()
        scale = max(1.0, float(np.max(np.abs(F))))
        lower, upper = (None, self.mech.upper_forces()) if fb is None else fb
        F1, ok = onto_force_bounds(F[None], upper, BOUND_TOL * scale, lower=lower)
        reserve = x[N_F + 3 : N_F + 7].copy() if self.reserves else np.zeros(4)
        F = F1[0] if ok[0] else F
        if not ok[0] or np.max(np.abs(W.T @ F + reserve - tau)) > MOMENT_TOL * scale:
            status = FrameStatus.INACCURATE
        alpha = np.zeros(3)
        for j, (a, muscles) in enumerate(ALPHA_MUSCLES.items()):
            Fa = sum(F[T[mu]] for mu in muscles)
            lo, hi = self.mech.alpha_bounds[a]
            alpha[j] = np.clip(x[I_P[a]] / Fa, lo, hi) if Fa > ZERO_FORCE_N else self.mech.alpha_prior[a]
        if self.reserves and np.max(np.abs(reserve)) > 1e-6 and status == FrameStatus.OK:
            status = FrameStatus.RESERVE
        return F, alpha, reserve, status

