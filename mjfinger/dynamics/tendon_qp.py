"""Tendon forces from joint moments: the paper's static optimisation, eqs. (14)-(17).

Per frame, find tendon tensions F >= 0 (11, ``TENDONS`` order) and the alphas of
eq. (14) that satisfy

    tau = W^T F                                                     (15)
    F_TE = chi_RB F_RB + chi_UB F_UB                                (14a)
    F_RB = a_LU F_LU + a_LE F_LE - K eps_RB                         (14b)
    F_UB = a_UI F_UI + a_LE F_LE - K eps_UB                         (14c)
    F_ES = (1-a_LU) F_LU + (1-2 a_LE) F_LE + (1-a_UI) F_UI + K (eps_RB + eps_UB)   (14d)

with F_LE = F_EC + F_EI, alphas within their bounds, minimising eq. (17),
J = sum over the seven muscles of (F / PCSA)^2.

The paper solves this as a nonlinear problem (alphas as unknowns, bilinear
constraints). Substituting P_k = a_k F_k (the force each muscle passes to the lateral
bands) makes every constraint linear - the alpha bounds become lo F <= P <= hi F -
and the cost does not involve P, so the problem is a convex QP in (F, P) whose
optimum is the *global* optimum of the paper's problem; the alphas are recovered as
P / F. Where a muscle force is zero its alpha is undetermined; the QP adds a tiny
pull lambda * (P - a_prior F)^2 (lambda = 1e-6 against muscle weights of order 0.1-10)
so that degenerate alphas sit at the paper's initial values, and reports the prior
for a muscle carrying no force. :class:`PaperSLSQP` solves the paper's nonlinear
form with scipy's SLSQP, as a check.

The cost is scaled by PCSA_REF^2 (1 cm^2) so that its weights are of order one; the
minimiser is unchanged.
"""

from __future__ import annotations

import hashlib

import numpy as np
import osqp
import scipy.sparse as sp

from mjfinger import MUSCLES
from mjfinger.core.status import FrameStatus
from mjfinger.dynamics import compiled
from mjfinger.dynamics.active_sets import ActiveSetTable
from mjfinger.dynamics.criteria import Cost
from mjfinger.dynamics.extensor import (
    ALPHAS,
    N_F,
    ExtensorMechanism,
    FrameSolution,
    T,
    TendonForces,
    onto_force_bounds,
)
from mjfinger.dynamics.qp_problem import I_P, ROW_F_BOUNDS, alphas_of, qp_matrices

OSQP_BOUND_TOL = 1e-7  # [N] per N of the frame's largest force: OSQP (eps 1e-9) round-off put onto a bound


class TendonForceQP:
    """The convex QP in (F, P[, reserves]) with OSQP: set up once, updated per frame,
    warm-started from the previous frame.

    Near the edge of feasibility OSQP can stop at max_iter or at 'solved inaccurate'
    (a slightly infeasible point). Without reserves such a frame is then handed to the
    active-set solver (TrajectoryQP, no fallback): if it certifies the optimum by the
    KKT conditions that answer is returned as 'ok', else OSQP's marked status stays
    (certify=False turns this off)."""

    def __init__(self, mech: ExtensorMechanism, cost: Cost | None = None, *, reserves: bool = False, eps: float = 1e-9,
                 max_iter: int = 50000, certify: bool = True):
        self.mech, self.reserves = mech, reserves
        self.cost = cost = cost or Cost.paper()
        if not cost.criterion.quadratic:
            raise ValueError(f"TendonForceQP solves quadratic criteria; {cost.criterion.name} is {cost.criterion.form}")
        self.certify = certify and not reserves
        self._certifier = None
        qm = qp_matrices(mech, cost, reserves=reserves)
        self.n = n = qm.A.shape[1]
        self._P = sp.csc_matrix(np.triu(2 * qm.H))  # OSQP's 0.5 x^T P x, upper triangle
        self._A = sp.csc_matrix(qm.A)
        # positions of the torque block's W entries inside A.data (CSC order), for updates
        self._w_idx = np.zeros((4, N_F), dtype=np.int64)
        for col in range(N_F):
            start, end = self._A.indptr[col], self._A.indptr[col + 1]
            for pos in range(start, end):
                r = self._A.indices[pos]
                if r < 4:
                    self._w_idx[r, col] = pos
        self._l, self._u = qm.l.copy(), qm.u.copy()
        self._Ax = self._A.data.copy()
        self._solver = osqp.OSQP()
        self._solver.setup(self._P, np.zeros(n), self._A, self._l, self._u, eps_abs=eps, eps_rel=eps,
                           polishing=True, max_iter=max_iter, verbose=False, warm_starting=True)

    def _osqp(self, W: np.ndarray, tau: np.ndarray, eps_RB: float, eps_UB: float, force_bounds: np.ndarray | None = None):
        """OSQP on one frame: (x (n,) or None when not finite, OSQP status_val, status text, iterations).
        force_bounds [N] (2, 11): this frame's lower and upper force bounds (EMG), else the constant ones."""
        K = self.mech.K
        self._Ax[self._w_idx] = W.T
        l, u = self._l.copy(), self._u.copy()
        l[:4] = u[:4] = tau
        l[5] = u[5] = -K * eps_RB
        l[6] = u[6] = -K * eps_UB
        l[7] = u[7] = K * (eps_RB + eps_UB)
        if force_bounds is not None:
            l[ROW_F_BOUNDS : ROW_F_BOUNDS + N_F], u[ROW_F_BOUNDS : ROW_F_BOUNDS + N_F] = force_bounds
        self._solver.update(Ax=self._Ax, l=l, u=u)
        res = self._solver.solve(raise_error=False)
        x = res.x
        finite = x is not None and np.all(np.isfinite(x))
        return (x.copy() if finite else None), res.info.status_val, res.info.status, res.info.iter

    def solve(self, W: np.ndarray, tau: np.ndarray, eps_RB: float, eps_UB: float) -> FrameSolution:
        """W: moment arms [m/rad] (11, 4); tau: joint moments [N m] (4,);
        eps_RB, eps_UB: relative displacements of eq. (13b) [m]."""
        x, status_val, text, iters = self._osqp(W, tau, eps_RB, eps_UB)
        return self._answer(W, tau, eps_RB, eps_UB, x, status_val, text, iters)

    def _answer(self, W, tau, eps_RB, eps_UB, x, status_val, text, iters, *, polished: bool = False,
                force_bounds: np.ndarray | None = None) -> FrameSolution:
        """The frame's solution from OSQP's point x: polished onto its active set and
        certified when possible (polished=True: that was tried already; never with
        per-frame force_bounds [N] (2, 11), which the active-set solver does not take)."""
        lower, upper = (None, None) if force_bounds is None else force_bounds
        certify = self.certify and force_bounds is None
        if status_val not in (1, 2) or x is None:  # solved / solved inaccurate
            word = FrameStatus.INFEASIBLE if "infeasible" in text else FrameStatus.FAILED
            if word == FrameStatus.FAILED and certify:
                exact = self._certified(W, tau, eps_RB, eps_UB, iters, x)
                if exact is not None:
                    return exact
            return FrameSolution(np.full(N_F, np.nan), {a: np.nan for a in ALPHAS}, np.full(4, np.nan), np.nan, word, iters)
        if certify:
            # polish onto the active set: OSQP's point names the active constraints, the
            # active-set solver solves the KKT system on them exactly and certifies it
            # (a 'solved inaccurate' frame gets the same chance from an empty set too)
            exact = self._certified(W, tau, eps_RB, eps_UB, iters, None if polished else x, from_empty=status_val == 2)
            if exact is not None:
                return exact
        F = x[:N_F].copy()
        alpha = dict(zip(ALPHAS, alphas_of(F, x[N_F : N_F + 3], self.mech).tolist()))
        reserve = x[N_F + 3 :].copy() if self.reserves else np.zeros(4)
        status = FrameStatus.OK if status_val == 1 else FrameStatus.INACCURATE
        # not certified: OSQP's own point, round-off below its tolerance put onto the bounds
        scale = max(1.0, float(np.max(np.abs(F))))
        F, snapped = onto_force_bounds(F[None], self.mech.upper_forces() if upper is None else upper, OSQP_BOUND_TOL * scale,
                                       lower=lower)
        F = F[0]
        if not snapped[0]:
            status = FrameStatus.INACCURATE
        if self.reserves and np.max(np.abs(reserve)) > 1e-6 and status == FrameStatus.OK:
            status = FrameStatus.RESERVE
        return FrameSolution(F, alpha, reserve, float(self.cost.criterion.value(F, self.mech)), status, iters)

    def solve_frames(self, W: np.ndarray, tau: np.ndarray, eps: np.ndarray, force_bounds: np.ndarray | None = None) -> TendonForces:
        """T frames by OSQP one by one (W (T, 11, 4) [m/rad], tau (T, 4) [N m], eps
        (T, 2) [m]), then every OSQP point polished onto its own active set in one
        batched solve (the same answers as `solve` frame by frame, without its
        per-frame overhead). force_bounds [N] (T, 2, 11): per-frame lower and upper force
        bounds (EMG); those frames are OSQP's polished points, not certified."""
        n = len(W)
        fb = [None] * n if force_bounds is None else list(force_bounds)
        raw = [self._osqp(W[k], tau[k], eps[k, 0], eps[k, 1], fb[k]) for k in range(n)]
        sols: list[FrameSolution | None] = [None] * n
        idx = [k for k, r in enumerate(raw) if r[0] is not None and r[1] in (1, 2)]
        polished = set()
        if self.certify and idx and force_bounds is None:
            if self._certifier is None:
                self._certifier = TrajectoryQP(self.mech, self.cost, reserves=self.reserves)
            guess = np.array([self._certifier.active_set_of(raw[k][0]) for k in idx])
            F, alpha, status, info = self._certifier.solve(W[idx], tau[idx], eps[idx], fallback=False, initial_active=guess)
            for j, k in enumerate(idx):
                polished.add(k)
                if status[j].solved:
                    reserve = info["reserve"][j] if self.reserves else np.zeros(4)
                    sols[k] = FrameSolution(F[j], dict(zip(ALPHAS, alpha[j].tolist())), reserve,
                                            float(self.cost.criterion.value(F[j], self.mech)), status[j], raw[k][3])
        for k in range(n):
            if sols[k] is None:
                sols[k] = self._answer(W[k], tau[k], eps[k, 0], eps[k, 1], *raw[k], polished=k in polished or fb[k] is not None,
                                       force_bounds=fb[k])
        return TendonForces(np.array([s_.F for s_ in sols]).reshape(n, N_F),
                            np.array([[s_.alpha[a] for a in ALPHAS] for s_ in sols]).reshape(n, 3),
                            np.array([s_.reserve for s_ in sols]).reshape(n, 4),
                            [s_.status for s_ in sols], {"osqp_frames": n, "rounds": 0})

    def _certified(self, W, tau, eps_RB, eps_UB, iterations, x_approx, *, from_empty: bool = True) -> FrameSolution | None:
        """The frame by the active-set solver, if it certifies the optimum; else None.
        It starts from the constraints active at OSQP's approximate point x_approx (when
        there is one) and, failing that (or first, with from_empty), from the empty set."""
        if self._certifier is None:
            self._certifier = TrajectoryQP(self.mech, self.cost, reserves=self.reserves)
        args = (W[None], np.asarray(tau, dtype=float)[None], np.array([[eps_RB, eps_UB]]))
        starts = []
        if x_approx is not None:
            starts.append(self._certifier.active_set_of(x_approx)[None])
        # the empty set first for an inaccurate point, else as the second try
        starts.insert(0 if (from_empty or x_approx is None) else len(starts), None)
        for guess in starts:
            F, alpha, status, info = self._certifier.solve(*args, fallback=False, initial_active=guess)
            if status[0].solved:
                reserve = info["reserve"][0] if self.reserves else np.zeros(4)
                return FrameSolution(F[0], dict(zip(ALPHAS, alpha[0].tolist())), reserve,
                                     float(self.cost.criterion.value(F[0], self.mech)), status[0], iterations)
        return None




class TrajectoryQP:
    """The same QP for every frame of a trajectory at once, exact, without Python per frame.

    Reduced form: eq. (14) fixes the four bands given the seven muscle forces and the
    three shares P, so x = Z w + X0 eps with w = (F_FDS ... F_LU, P_LU, P_UI, P_LE), and
    the frame's problem is min 1/2 w^T Hw w subject to the four moment equations
    At w = c (At = W^T Z changes with the frame) and m inequalities Gz w <= hz (forces
    >= 0, alpha bounds; Hw and Gz are constant, hz moves with eps).

    For a guess of the active inequalities A, the KKT system splits into a constant
    part and a 4 x 4 one. The inverse of the constant block [[Hw, Ga^T], [Ga, -d I]]
    is [[P, Q], [Q^T, -C^-1]] (P the inverse reduced Hessian, d = 1e-14 keeps
    degenerate active sets solvable); it is computed once per distinct active set
    and cached. Per frame: lambda = (At P At^T + d I)^-1 (At Q ha - c),
    w = Q ha - P At^T lambda, z = -C^-1 ha - Q^T At^T lambda: a 4 x 4 solve and a few
    products per frame (in C where built, mjfinger.dynamics.compiled; else numpy, batched).

    A motion has few distinct active sets (the pinch: 7 over 801 frames). First every
    SAMPLE-th frame (and the last) is solved from an empty active set, for at most
    SAMPLE_ROUNDS rounds; then every other frame (and any slow sample) starts from the
    set of the converged sample before it, and, if that fails the KKT conditions, from
    the one after it. A frame whose solution violates an inactive constraint or has a
    negative multiplier on an active one (or misses the moment equations) has its set
    changed - its first MULTI_ROUNDS changes (MULTI_ROUNDS_REST in the second pass)
    flip every violated condition at once (primal-dual active set), later ones one at a
    time (add the most violated, else drop the most negative multiplier) - and is
    solved again; after MAX_ROUNDS it is solved by OSQP (TendonForceQP, built only
    then). An accepted frame meets the KKT conditions to TOL in forces and multipliers
    and TOL_MOMENT in the moment equations (both relative to its largest force, at
    least 1 N; a degenerate active set meets its own constraints to DELTA times its
    multipliers, seen up to ~1e-8 of the force), so these counts change the time
    taken, never the answer; they were chosen by timing the built-in experiments. The
    cache outlives a call and the solver: iter_pipeline's chunks, and every solver
    with the same constant matrices in the process (a sweep's load cases), reuse it. With reserves=True the
    four reserve moments join w (their cost in Hw, an identity in At; no inequality).
    """

    SAMPLE = 16
    MAX_ROUNDS = 40
    MULTI_ROUNDS = 4
    MULTI_ROUNDS_REST = 1
    SAMPLE_ROUNDS = 8
    TOL = 1e-10  # [N] per N of the frame's largest force (at least 1 N)
    TOL_MOMENT = 1e-9  # [N m] moment-equation residual of an accepted frame, per N likewise
    DELTA = 1e-14
    compiled_rounds = True  # the rounds in C where built (False: numpy, as a second formulation in tests)
    MAX_CACHED_SETS = 4096  # ~2.6 kB each; the cache is emptied between calls beyond this

    def __init__(self, mech: ExtensorMechanism, cost: Cost | None = None, *, reserves: bool = False):
        self.mech, self.reserves = mech, reserves
        self.cost = cost = cost or Cost.paper()
        if not cost.criterion.quadratic:
            raise ValueError(f"TrajectoryQP solves quadratic criteria; {cost.criterion.name} is {cost.criterion.form}")
        self._osqp = None
        qm = qp_matrices(mech, cost, reserves=reserves)
        A, l, u, H = qm.A, qm.l, qm.u, qm.H
        n = A.shape[1]
        # F_LU >= 0 and F_UI >= 0 follow from lo F <= P <= hi F when lo < hi: leaving
        # them out keeps a silent muscle's active set non-degenerate
        implied = {14 + T[a] for a in ("LU", "UI") if mech.alpha_bounds[a][0] < mech.alpha_bounds[a][1]}
        G, h = [], []
        for r in range(8, A.shape[0]):
            if np.isfinite(u[r]):
                G.append(A[r])
                h.append(u[r])
            if np.isfinite(l[r]) and r not in implied:
                G.append(-A[r])
                h.append(-l[r])
        G, h = np.array(G), np.array(h)
        c = mech
        names = list(MUSCLES) + ["P_LU", "P_UI", "P_LE"]
        wi = {k: j for j, k in enumerate(names)}
        self.nw = nw = 10 + (4 if reserves else 0)  # unknowns: muscles, P, reserves
        Z = np.zeros((n, nw))
        if reserves:
            Z[N_F + 3 :, 10:] = np.eye(4)
        for j, k in enumerate(MUSCLES):
            Z[T[k], j] = 1.0
        for a_ in ("LU", "UI", "LE"):
            Z[I_P[a_], wi[f"P_{a_}"]] = 1.0
        Z[T["RB"], [wi["P_LU"], wi["P_LE"]]] = 1.0
        Z[T["UB"], [wi["P_UI"], wi["P_LE"]]] = 1.0
        for k_, v_ in {"LU": 1, "EC": 1, "EI": 1, "UI": 1, "P_LU": -1, "P_LE": -2, "P_UI": -1}.items():
            Z[T["ES"], wi[k_]] = v_
        Z[T["TE"]] = c.chi_RB * Z[T["RB"]] + c.chi_UB * Z[T["UB"]]
        # the bands' elastic part is K times its part at K = 1: a set's U0 is taken at K = 1 (its
        # columns for eps then applied to K eps, e1 in solve), so the table holds nothing that depends on K
        self._K = float(c.K)
        X0_unit = np.zeros((n, 2))
        X0_unit[T["RB"]], X0_unit[T["UB"]], X0_unit[T["ES"]] = [-1.0, 0.0], [0.0, -1.0], [1.0, 1.0]
        X0_unit[T["TE"]] = c.chi_RB * X0_unit[T["RB"]] + c.chi_UB * X0_unit[T["UB"]]
        X0 = self._K * X0_unit
        # x = Z w + X0 eps satisfies eq. (14) for every w: check against the OSQP rows
        assert np.allclose(A[4:8] @ Z, 0.0) and np.allclose(A[4:8] @ X0, [[0, 0], [-c.K, 0], [0, -c.K], [c.K, c.K]])
        self.Z, self.X0, self.G, self.h = Z, X0, G, h
        self.Gz = G @ Z
        self._At_reserve = A[:4, N_F:] @ Z[N_F:]  # the reserves' identity in the moment rows (else 0)
        self.m = m = len(h)
        base = np.zeros((nw + m, nw + m))
        base[:nw, :nw] = Z.T @ (2 * H) @ Z  # 1/2 w^T Hw w = x^T H x
        base[:nw, nw:] = self.Gz.T
        base[nw:, :nw] = self.Gz
        self._base = base
        self._bits = 1 << np.arange(m, dtype=np.int64)
        self._GX0 = G @ X0  # hz = h - GX0 eps
        self._GX0_unit = G @ X0_unit
        # the factorised active sets depend only on these constant matrices: solvers with
        # the same ones (a sweep's cases that change the load, the band stiffness K or the
        # motion, a run's chunks) share them
        self._key = hashlib.sha256(b"".join(np.ascontiguousarray(x).tobytes()
                                            for x in (base, self.h, self._GX0_unit, np.array([self.DELTA])))).hexdigest()
        self._table = ActiveSetTable.shared(self._key, nw, m)
        self._delta4 = self.DELTA * np.eye(4)

    @property
    def _set_index(self) -> dict[int, int]:
        return self._table.index

    # --- active sets -------------------------------------------------------------
    def _sets(self, act: np.ndarray) -> tuple[np.ndarray, ActiveSetTable]:
        """Cache index of each row's active set, act (B, m) bool -> ((B,) int, the table
        they index); new sets are factorised together."""
        keys = (act @ self._bits).tolist()
        table = self._table
        with table.lock:
            index = table.index
            ids = [index.get(k, -1) for k in keys]
            if -1 not in ids:
                return np.array(ids), table
            new_keys, first, seen = [], [], set()
            for j, (k, i) in enumerate(zip(keys, ids)):
                if i < 0 and k not in seen:
                    seen.add(k)
                    new_keys.append(k)
                    first.append(j)
            a = act[first]
            m, nw = self.m, self.nw
            Kc = np.repeat(self._base[None], len(first), axis=0)
            fa = a.astype(float)
            Kc[:, :nw, nw:] *= fa[:, None, :]
            Kc[:, nw:, :nw] *= fa[:, :, None]
            ii = np.arange(nw, nw + m)
            Kc[:, ii, ii] = np.where(a, -self.DELTA, 1.0)  # inactive: z_i = 0
            try:
                Kinv = np.linalg.inv(Kc)
            except np.linalg.LinAlgError:  # an exactly singular set (never seen): least squares
                Kinv = np.linalg.pinv(Kc)
            KA = Kinv[:, :, nw:] * fa[:, None, :]
            U0 = np.zeros((len(first), nw + m, 3))
            U0[:, :, 0] = KA @ self.h
            U0[:, :, 1:] = -KA @ self._GX0_unit  # (at K = 1: see __init__)
            table.add(new_keys, Kinv[:, :nw, :], U0)
            return np.array([index[k] for k in keys]), table

    def _round(self, At, ct, hz, e1, act):
        """Solve B frames for their active sets: At (B, 4, nw), ct (B, 4), hz (B, m),
        e1 (B, 3, 1) = (1, K eps_RB, K eps_UB), act (B, m) -> w (B, nw), ok (B,) whether
        the KKT conditions hold, add (B, m) / drop (B, m): the violations (0 where none)."""
        nw = self.nw
        g, table = self._sets(act)
        APQ = At @ table.PQ[g]  # (B, 4, nw + m): At [P | Q]
        M = APQ[:, :, :nw] @ np.transpose(At, (0, 2, 1))
        M += self._delta4
        u0 = (table.U0[g] @ e1)[..., 0]  # (Q ha, -C^-1 ha)
        rhs = At @ u0[:, :nw, None] - ct[..., None]
        try:
            lam = np.linalg.solve(M, rhs)[..., 0]
        except np.linalg.LinAlgError:  # an exactly singular frame: least squares, then the KKT check decides
            lam = (np.linalg.pinv(M) @ rhs)[..., 0]
        u = u0 - (lam[:, None, :] @ APQ)[:, 0]
        w, z = u[:, :nw], u[:, nw:]
        # tolerances relative to the frame's force scale (at least 1 N): a demand met by
        # 300 N tensions cannot be checked to 1e-10 N in double precision
        scale = np.maximum(1.0, np.abs(w).max(axis=1))[:, None]
        viol = w @ self.Gz.T - hz
        add = np.where(act, 0.0, viol)
        add[add <= self.TOL * scale] = 0.0
        drop = np.where(act, -z, 0.0)
        drop[drop <= self.TOL * scale] = 0.0
        moment_ok = np.abs((At @ w[..., None])[..., 0] - ct).max(axis=1) <= self.TOL_MOMENT * scale[:, 0]
        # the active constraints must hold too: a degenerate set, regularised by DELTA,
        # can miss them by DELTA times a huge multiplier - not a certificate (seen: an
        # alpha bound missed by 2e-5 N); such a frame changes set or starts afresh
        active_ok = np.where(act, np.abs(viol), 0.0).max(axis=1, initial=0.0) <= self.TOL_MOMENT * scale[:, 0]
        ok = moment_ok & active_ok & ~(add.any(axis=1) | drop.any(axis=1))
        return w, ok, add, drop

    def _iterate(self, frames, act, At, ct, hz, e1, w_out, *, multi_rounds, max_rounds, alt=None):
        """Active-set iterations for `frames` from guesses act (len(frames), m), writing
        converged w into w_out; the first multi_rounds changes of a frame flip every
        violated condition; alt: a second guess per frame, tried after the first round.
        Returns (final sets, frames not converged, rounds); in C where built (compiled.iterate_active_sets)"""
        if self.compiled_rounds:
            out = compiled.iterate_active_sets(self, frames, act, At, ct, hz, e1, w_out, multi_rounds=multi_rounds,
                                               max_rounds=max_rounds, alt=alt)
            if out is not None:
                return out
        act = act.copy()
        todo = np.arange(len(frames))
        changes = np.zeros(len(frames), dtype=np.int64)
        rounds = 0
        while len(todo) and rounds < max_rounds:
            rounds += 1
            fr = frames[todo]
            a = act[todo]
            ws, ok, add, drop = self._round(At[fr], ct[fr], hz[fr], e1[fr], a)
            w_out[fr[ok]] = ws[ok]
            bad = np.nonzero(~ok)[0]
            tb = todo[bad]
            if not len(bad):
                todo = tb
                break
            new, add, drop = a[bad], add[bad], drop[bad]
            multi = changes[tb] < multi_rounds
            new[multi] ^= (add[multi] > 0) | (drop[multi] > 0)
            single = np.nonzero(~multi)[0]
            if len(single):
                adding = add[single].max(axis=1) > 0
                new[single[adding], np.argmax(add[single[adding]], axis=1)] = True
                dr = single[~adding]
                has_drop = drop[dr].max(axis=1) > 0
                new[dr[has_drop], np.argmax(drop[dr[has_drop]], axis=1)] = False
                new[dr[~has_drop]] = False  # only the moment equations failed: start afresh
            changes[tb] += 1
            if rounds == 1 and alt is not None:
                use_alt = np.any(alt[tb] != a[bad], axis=1)
                new[use_alt] = alt[tb[use_alt]]
                changes[tb[use_alt]] -= 1
            act[tb] = new
            todo = tb
        return act, frames[todo], rounds

    def _past_the_rounds(self, left, W, tau, eps, rows, w, x, x0, status, fallback: bool):
        """The frames the rounds did not certify (left, in order): each first from the active
        set OSQP found at the last such frame before it (a run of them usually shares its
        optimum's set, where the rounds' single changes can cycle), then, if that is not
        certified either, by OSQP. A frame certified so is exact like any other. Writes x
        and status in place; returns (the frames left to OSQP or failed, the frames
        certified from an OSQP frame's set)."""
        At, ct, hz, e1 = rows
        hint, osqp_frames, rescued = None, [], 0
        for k in left.tolist():
            if hint is not None:
                _, still, _ = self._iterate(np.array([k]), hint[None], At, ct, hz, e1, w, multi_rounds=0,
                                            max_rounds=self.MAX_ROUNDS)
                if not len(still):
                    x[k] = w[k] @ self.Z.T + x0[k]
                    rescued += 1
                    continue
            osqp_frames.append(k)
            if fallback:
                x[k], status[k] = self._osqp_frame(W, tau, eps, k)
                if np.all(np.isfinite(x[k])):
                    hint = self.active_set_of(x[k], tol=1e-6 * max(1.0, float(np.abs(x[k]).max())))
            else:
                x[k], status[k] = np.nan, FrameStatus.FAILED
        return np.array(osqp_frames, dtype=int), rescued

    def _osqp_frame(self, W, tau, eps, k):
        """Frame k by OSQP: (x (n,) or NaN, status word)."""
        if self._osqp is None:  # this solver has already tried: no certification round trip
            self._osqp = TendonForceQP(self.mech, self.cost, reserves=self.reserves, certify=False)
        s = self._osqp.solve(W[k], tau[k], eps[k, 0], eps[k, 1])
        n = self.Z.shape[0]
        if not np.all(np.isfinite(s.F)):
            return np.full(n, np.nan), s.status
        P = [s.alpha[a] * (s.F[T["EC"]] + s.F[T["EI"]] if a == "LE" else s.F[T[a]]) for a in ALPHAS]
        return np.concatenate([s.F, P, s.reserve] if self.reserves else [s.F, P]), s.status

    def active_set_of(self, x: np.ndarray, tol: float = 1e-7) -> np.ndarray:
        """The inequalities active at x = (F (11), P_LU, P_UI, P_LE[, reserves]) [N],
        within tol [N]: (m,) bool, a starting guess from an approximate solution."""
        return self.G @ x >= self.h - tol

    def solve_frames(self, W: np.ndarray, tau: np.ndarray, eps: np.ndarray) -> TendonForces:
        """All frames at once (see `solve`), as TendonForces."""
        F, alpha, status, info = self.solve(W, tau, eps)
        reserve = info.pop("reserve") if self.reserves else np.zeros((len(F), 4))
        return TendonForces(F, alpha, reserve, status, info)

    def solve(self, W: np.ndarray, tau: np.ndarray, eps: np.ndarray, *, fallback: bool = True,
              initial_active: np.ndarray | None = None):
        """W (T, 11, 4) [m/rad], tau (T, 4) [N m], eps (T, 2) [m] -> F (T, 11) [N],
        alpha (T, 3), status (list of T words), info: counts {'osqp_frames', 'rounds',
        'active_sets'} and, built with reserves, 'reserve' [N m] (T, 4) (status
        'reserve' where one exceeds 1e-6 N m). fallback=False: frames not certified
        come back 'failed' (NaN) instead of going to OSQP. initial_active (T, m) bool:
        where to start each frame instead of the empty set or a neighbour's set (e.g.
        active_set_of an approximate answer)."""
        T_ = len(W)
        m = self.m
        if len(self._set_index) > self.MAX_CACHED_SETS:  # a long, restless run: start the cache afresh
            self._table = ActiveSetTable.shared(self._key, self.nw, self.m, fresh=True)  # (another solver keeps its own)
        At = np.einsum("tji,jk->tik", W, self.Z[:N_F]) + self._At_reserve  # (T, 4, nw): W^T Z (+ reserves)
        x0 = eps @ self.X0.T  # (T, n): the bands' elastic part
        ct = tau - np.einsum("tji,tj->ti", W, x0[:, :N_F])
        hz = self.h[None] - x0 @ self.G.T
        e1 = np.concatenate([np.ones((T_, 1)), self._K * eps], axis=1)[..., None]  # (U0 is at K = 1)
        w = np.full((T_, self.nw), np.nan)
        # 1. the samples, from an empty active set, for at most SAMPLE_ROUNDS rounds
        if initial_active is None:
            samples = np.unique(np.append(np.arange(0, T_, self.SAMPLE), T_ - 1))
            start = np.zeros((len(samples), m), bool)
        else:  # every frame has its own starting guess (e.g. an approximate solution's set)
            samples = np.arange(T_)
            start = np.asarray(initial_active, bool)
        act_s, left_s, rounds = self._iterate(samples, start, At, ct, hz, e1, w,
                                              multi_rounds=self.MULTI_ROUNDS, max_rounds=self.SAMPLE_ROUNDS)
        # 2. every other frame (slow samples too), from the converged sample before it,
        # then from the one after it
        conv = ~np.isin(samples, left_s)
        seeds, seed_sets = samples[conv], act_s[conv]
        rest = np.setdiff1d(np.arange(T_), seeds)
        if len(seeds):
            after = np.minimum(np.searchsorted(seeds, rest), len(seeds) - 1)
            before = np.maximum(after - 1, 0)
            guess, alt = seed_sets[before], seed_sets[after]
        else:  # nothing converged quickly: every frame from an empty set
            guess, alt = np.zeros((len(rest), m), bool), None
        _, left, r2 = self._iterate(rest, guess, At, ct, hz, e1, w, multi_rounds=self.MULTI_ROUNDS_REST,
                                    max_rounds=self.MAX_ROUNDS, alt=alt)
        status = [FrameStatus.OK] * T_
        x = w @ self.Z.T + x0
        left, rescued = self._past_the_rounds(left, W, tau, eps, (At, ct, hz, e1), w, x, x0, status, fallback)
        # polish: a certified frame meets its active bounds to round-off (DELTA, TOL);
        # put those forces exactly on the bound, and the alphas within theirs
        F = x[:, :N_F]
        certified = np.ones(T_, bool)
        certified[left] = False
        scale = np.maximum(1.0, np.nanmax(np.abs(F), axis=1, initial=0.0))
        F_on, on = onto_force_bounds(F[certified], self.mech.upper_forces(), 10 * self.TOL * scale[certified])
        F[certified] = F_on
        for k in np.nonzero(certified)[0][~on].tolist():  # never seen: a certified frame off its bounds
            status[k] = FrameStatus.INACCURATE
        alpha = alphas_of(F, x[:, N_F : N_F + 3], self.mech)
        lo, hi = (np.array([self.mech.alpha_bounds[a][i] for a in ALPHAS]) for i in (0, 1))
        alpha[certified] = np.clip(alpha[certified], lo, hi)  # P / F round-off at a bound
        info = {"osqp_frames": len(left) if fallback else 0, "rounds": rounds + r2, "active_sets": len(self._set_index),
                "osqp_set_frames": rescued}
        if self.reserves:
            reserve = x[:, N_F + 3 :].copy()
            for k in np.nonzero(certified & (np.abs(reserve).max(axis=1) > 1e-6))[0].tolist():
                if status[k] == FrameStatus.OK:
                    status[k] = FrameStatus.RESERVE
            info["reserve"] = reserve
        return F.copy(), alpha, status, info
