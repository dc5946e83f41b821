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

from mjfinger.core.errors import UserError
from mjfinger.core.status import FrameStatus
from mjfinger.dynamics.criteria import MUSCLE_TENDON_COLUMNS, Cost
from mjfinger.dynamics.extensor import N_F, ExtensorMechanism, TendonForces, onto_force_bounds
from mjfinger.dynamics.qp_problem import ALPHA_MUSCLES, alphas_of, frame_bounds, pull_vectors, qp_matrices

BOUND_TOL = 1e-7  # [N] per N of the frame's largest force: Clarabel's round-off put onto a bound
ARM_SCALE_M = 0.01  # [m] a tendon's moment arm, roughly: tau / ARM_SCALE is a frame's force scale
FORCE_FLOOR_N = 1e-3  # [N] the force scale of a frame with (nearly) no moment
MOMENT_TOL = 1e-7  # [N m] per N likewise: a frame missing its moment equations by more is 'inaccurate'
CERTIFY_RESIDUAL = 1e-8  # Clarabel's relative primal and dual residuals that certify a point it stopped short at
CERTIFY_GAP = 1e-6  # ... and its duality gap, relative to the objective (of order one): the cost within 1e-6 of the optimum
ZERO_OPTIMUM = 1e-10  # a max or linear criterion's optimum at or below this is 0 to the solve's round-off
_STATUS = {"Solved": FrameStatus.OK, "AlmostSolved": FrameStatus.INACCURATE, "PrimalInfeasible": FrameStatus.INFEASIBLE,
           "AlmostPrimalInfeasible": FrameStatus.INFEASIBLE}


def _status(sol) -> FrameStatus:
    """The frame status of a Clarabel solution. 'AlmostSolved' (it stopped short of its own
    tolerances, 1e-10, for want of progress: seen on power cones, with gaps of 1e-8 to
    1e-7) is 'ok' where the point certifies itself: primal and dual residuals within
    CERTIFY_RESIDUAL and the duality gap within CERTIFY_GAP (weak duality: the cost is
    then within that fraction of the optimum's)."""
    word = str(sol.status).split(".")[-1]
    if word == "AlmostSolved":
        gap = abs(sol.obj_val - sol.obj_val_dual) / max(1.0, abs(sol.obj_val))
        if max(sol.r_prim, sol.r_dual) <= CERTIFY_RESIDUAL and gap <= CERTIFY_GAP:
            return FrameStatus.OK
    return _STATUS.get(word, FrameStatus.FAILED)


def _settings():
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs, s.tol_gap_rel, s.tol_feas = 1e-12, 1e-10, 1e-10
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
        # the criterion's weights over their largest (the minimiser is the same): activation3's
        # 1/F_max^3 ~ 1e-6 would leave costs below the solver's absolute tolerances
        weights = cost.criterion.muscle_weights(mech)
        self.weights = weights / weights.max()
        self._settings = _settings()
        self._force_scale = 1.0  # [N] the frame's (solve_frames)
        self._objective_scale = 1.0  # and a second try's factor on the objective
        self._last_objective = 1.0  # the last solve's objective, as Clarabel saw it

    # --- one conic programme ------------------------------------------------------
    @staticmethod
    def _rows(A: np.ndarray, l: np.ndarray, u: np.ndarray):
        """(A_eq, b_eq, A_le, b_le) of l <= A x <= u: equal sides as equations, else one
        A x <= b row per finite side."""
        eq = np.isfinite(l) & (l == u)
        hi = ~eq & np.isfinite(u)
        lo = ~eq & np.isfinite(l)
        return A[eq], l[eq], np.vstack([A[hi], -A[lo]]), np.concatenate([u[hi], -l[lo]])

    def _solve(self, H: np.ndarray, q: np.ndarray, A_eq, b_eq, A_le, b_le, power: list[tuple[np.ndarray, float]], p: float,
               degree: float, extra_degree: float = 1.0):
        """min x^T H x + q x s.t. A_eq x = b_eq, A_le x <= b_le and, per (a, i) in power,
        x_i >= |a x|^p; x's first n entries are forces (N, N m), the rest epigraph unknowns
        of degree extra_degree in the forces. Solved in units of the frame's force scale
        F_s (x = F_s^degree y) with the objective over F_s^degree (its degree): unknowns
        and objective of order one on a light frame or a heavy one, so that Clarabel
        neither stops early at its absolute tolerances nor stalls. Returns (x or None,
        FrameStatus)."""
        F_s = self._force_scale
        nz = len(q)
        u = np.full(nz, F_s)
        u[self.n :] = F_s**extra_degree
        S = F_s**-degree * self._objective_scale
        blocks, b = [A_eq * u, A_le * u], [b_eq, b_le]
        cones = [clarabel.ZeroConeT(len(b_eq)), clarabel.NonnegativeConeT(len(b_le))]
        for a, i in power:  # (x_i, 1, a x) in K_pow(1/p):  x_i^(1/p) >= |a x|
            rows = np.zeros((3, nz))
            rows[0, i] = -u[i]
            rows[2] = -a * u
            blocks.append(rows)
            b.append(np.array([0.0, 1.0, 0.0]))
            cones.append(clarabel.PowerConeT(1.0 / p))
        A = sp.csc_matrix(np.vstack(blocks))
        P = sp.csc_matrix(np.triu(2.0 * S * H * u[:, None] * u[None, :]))
        sol = clarabel.DefaultSolver(P, S * q * u, A, np.concatenate(b), cones, self._settings).solve()
        status = _status(sol)
        self._last_objective = abs(sol.obj_val)
        x = np.asarray(sol.x, dtype=float) * u
        if status in (FrameStatus.OK, FrameStatus.INACCURATE) and np.all(np.isfinite(x)):
            return x, status
        return None, status

    def _stage_one(self, A_eq, b_eq, A_le, b_le):
        """The criterion's own programme: (x (n,) or None, status, its optimum)."""
        crit, n, c = self.cost.criterion, self.n, self.weights
        muscles = MUSCLE_TENDON_COLUMNS
        form = crit.form
        if form == "quadratic":
            x, st = self._solve(self.qm.H, np.zeros(n), A_eq, b_eq, A_le, b_le, [], 2.0, 2.0)
            return x, st, None
        if form == "linear":
            q = np.zeros(n)
            q[muscles] = c
            x, st = self._solve(self.qm.H, q, A_eq, b_eq, A_le, b_le, [], 2.0, 1.0)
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
                                [], 2.0, 1.0)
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
        x, st = self._solve(H, q, pad(A_eq), b_eq, pad(A_le), b_le, power, p, p, p)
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
        return self._solve(self.tie_qm.H, np.zeros(n), A_eq, b_eq, np.vstack([A_le, G]), np.concatenate([b_le, h]), [], 2.0, 2.0)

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
            self._force_scale = max(float(np.max(np.abs(tau[k]))) / ARM_SCALE_M, FORCE_FLOOR_N)
            x, st, value = self._stage_one(*rows)
            if st == FrameStatus.INACCURATE:  # the scales were guesses: again at those of the answer
                self._force_scale = max(float(np.max(np.abs(x[MUSCLE_TENDON_COLUMNS]))), FORCE_FLOOR_N)
                self._objective_scale = 1.0 / max(self._last_objective, 1e-300)
                x, st, value = self._stage_one(*rows)
            self._objective_scale = 1.0
            # (a zero optimum - no muscle need act - is the only optimum: no tie to break, and the
            # tie-break's bound, value plus a relative tolerance, would fall below 0 with round-off)
            if x is not None and self.tie_qm is not None and value > ZERO_OPTIMUM:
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
        lo, hi = (np.array([self.mech.alpha_bounds[a][i] for a in ALPHA_MUSCLES]) for i in (0, 1))
        alpha = np.clip(alphas_of(F, x[N_F : N_F + 3], self.mech), lo, hi)  # interior-point round-off at a bound
        if self.reserves and np.max(np.abs(reserve)) > 1e-6 and status == FrameStatus.OK:
            status = FrameStatus.RESERVE
        return F, alpha, reserve, status



def plain_static_optimisation(W: np.ndarray, tau: np.ndarray, f_opt: np.ndarray, exponent: float = 2.0) -> np.ndarray:
    """The plain problem OpenSim's StaticOptimization solves, by Clarabel: per frame,
    min sum a^exponent over the activations a = F / f_opt, with W^T F = tau and
    0 <= a <= 1 (no eq. 14; SO's activation exponent). Solved in a. W: moment arms [m]
    (T, n, 4), tau [N m] (T, 4), f_opt [N] (n,); returns F [N] (T, n). A frame without a
    certified solution is a UserError naming it."""
    n = len(f_opt)
    p = float(exponent)
    out = np.zeros((len(tau), n))
    cones_lin = [clarabel.ZeroConeT(4), clarabel.NonnegativeConeT(2 * n)]
    bounds = np.vstack([-np.eye(n), np.eye(n)])
    for k in range(len(tau)):
        Wa = W[k].T * f_opt  # moments per unit activation
        b_lin = np.concatenate([tau[k], np.zeros(n), np.ones(n)])
        sol = clarabel.DefaultSolver(sp.csc_matrix(2.0 * np.eye(n)), np.zeros(n), sp.csc_matrix(np.vstack([Wa, bounds])), b_lin,
                                     cones_lin, _settings()).solve()
        # exponent 2 is this QP; another exponent is solved in y = a / a_s, a_s the QP's
        # largest activation (the minimiser is the same): unknowns and objective of order
        # one, so that Clarabel neither stalls nor stops early on a light frame
        if p != 2.0 and _status(sol) == FrameStatus.OK:
            a_s = max(float(np.max(np.asarray(sol.x))), 1e-12)
            # unknowns (y, s): s_i >= y_i^p by (s_i, 1, y_i) in K_pow(1/p)
            rows = [np.hstack([np.vstack([Wa * a_s, bounds]), np.zeros((4 + 2 * n, n))])]
            b = [np.concatenate([tau[k], np.zeros(n), np.full(n, 1.0 / a_s)])]
            for i in range(n):
                r = np.zeros((3, 2 * n))
                r[0, n + i] = -1.0
                r[2, i] = -1.0
                rows.append(r)
                b.append(np.array([0.0, 1.0, 0.0]))
            q = np.concatenate([np.zeros(n), np.ones(n)])
            cones = cones_lin + [clarabel.PowerConeT(1.0 / p) for _ in range(n)]
            sol = clarabel.DefaultSolver(sp.csc_matrix((2 * n, 2 * n)), q, sp.csc_matrix(np.vstack(rows)), np.concatenate(b),
                                         cones, _settings()).solve()
            if _status(sol) != FrameStatus.OK:
                raise UserError(f"the plain static optimisation has no certified solution at frame {k} ({sol.status})")
            out[k] = np.clip(np.asarray(sol.x)[:n] * a_s, 0.0, 1.0) * f_opt
            continue
        if _status(sol) != FrameStatus.OK:
            raise UserError(f"the plain static optimisation has no certified solution at frame {k} ({sol.status})")
        out[k] = np.clip(np.asarray(sol.x)[:n], 0.0, 1.0) * f_opt  # interior-point round-off onto the bounds
    return out
