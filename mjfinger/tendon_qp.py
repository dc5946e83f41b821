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

import dataclasses

import numpy as np
import osqp
import scipy.sparse as sp
from scipy.optimize import minimize

from mjfinger import MUSCLES, TENDONS
from mjfinger.params import ParameterSet

PCSA_REF_M2 = 1e-4
ALPHA_PULL = 1e-6
RESERVE_WEIGHT = 1e6  # per (N m)^2: 1 mN m of reserve costs as much as ~4 N of FDP
ALPHAS = ("LU", "UI", "LE")
ZERO_FORCE_N = 1e-6  # below this a muscle is 'silent' and its alpha is reported as the prior

T = {t: i for i, t in enumerate(TENDONS)}
N_F = len(TENDONS)
I_P = {"LU": N_F, "UI": N_F + 1, "LE": N_F + 2}


@dataclasses.dataclass(frozen=True)
class ExtensorMechanism:
    """Constants of eqs. (14) and (17), SI.

    pcsa: per muscle [m^2]; chi_RB, chi_UB [-]; K [N/m]; alpha_bounds {LU, UI, LE}:
    (lo, hi); alpha_prior {LU, UI, LE}; max_stress [Pa] or None (per-muscle upper force
    = max_stress * PCSA); lu_fdp_tension: impose F_FDP >= F_LU (eq. 4i is physical only
    while the FDP segment distal to the LU origin stays in tension).
    """

    pcsa: dict[str, float]
    chi_RB: float
    chi_UB: float
    K: float
    alpha_bounds: dict[str, tuple[float, float]]
    alpha_prior: dict[str, float]
    max_stress: float | None = None
    lu_fdp_tension: bool = False

    @classmethod
    def from_params(cls, params: ParameterSet) -> "ExtensorMechanism":
        max_stress = params.value("solver.max_stress_Pa") if "solver.max_stress_Pa" in params else 0.0
        return cls(
            pcsa={m: float(params.si(f"model.pcsa_m2.{m}")) for m in MUSCLES},
            chi_RB=float(params.si("model.chi_RB")),
            chi_UB=float(params.si("model.chi_UB")),
            K=float(params.si("model.K_N_per_m")),
            alpha_bounds={a: tuple(params.si(f"model.alpha_bounds.{a}")) for a in ALPHAS},
            alpha_prior={a: float(params.si(f"model.alpha_prior.{a}")) for a in ALPHAS},
            max_stress=float(max_stress) if max_stress and max_stress > 0 else None,
            lu_fdp_tension=bool(params.value("model.lu_fdp_tension")) if "model.lu_fdp_tension" in params else False,
        )

    def upper_forces(self) -> np.ndarray:
        """Upper bound per tendon [N] (inf unless a stress limit is set; bands unbounded)."""
        ub = np.full(N_F, np.inf)
        if self.max_stress is not None:
            for m in MUSCLES:
                ub[T[m]] = self.max_stress * self.pcsa[m]
        return ub

    def muscle_cost(self, F: np.ndarray) -> np.ndarray:
        """Eq. (17) scaled by PCSA_REF^2 [N^2], for F of shape (..., 11)."""
        w = np.array([PCSA_REF_M2 / self.pcsa[m] for m in MUSCLES])
        Fm = F[..., [T[m] for m in MUSCLES]]
        return np.sum((Fm * w) ** 2, axis=-1)

    def constraint_residuals(self, F: np.ndarray, alpha: dict[str, float], eps_RB: float, eps_UB: float) -> np.ndarray:
        """Residuals of (14a)-(14d) [N], shape (4,)."""
        F_LE = F[T["EC"]] + F[T["EI"]]
        K = self.K
        a_lu, a_ui, a_le = alpha["LU"], alpha["UI"], alpha["LE"]
        return np.array([
            F[T["TE"]] - self.chi_RB * F[T["RB"]] - self.chi_UB * F[T["UB"]],
            F[T["RB"]] - a_lu * F[T["LU"]] - a_le * F_LE + K * eps_RB,
            F[T["UB"]] - a_ui * F[T["UI"]] - a_le * F_LE + K * eps_UB,
            F[T["ES"]] - (1 - a_lu) * F[T["LU"]] - (1 - 2 * a_le) * F_LE - (1 - a_ui) * F[T["UI"]] - K * (eps_RB + eps_UB),
        ])


@dataclasses.dataclass
class FrameSolution:
    """One frame's answer: F [N] (11,), alpha {LU, UI, LE}, reserve moments [N m] (4,),
    cost (eq. 17 scaled, N^2), status ('ok', 'reserve', 'infeasible', 'inaccurate',
    'failed'), iterations."""

    F: np.ndarray
    alpha: dict[str, float]
    reserve: np.ndarray
    cost: float
    status: str
    iterations: int = 0


class TendonForceQP:
    """The convex QP in (F, P[, reserves]) with OSQP: set up once, updated per frame,
    warm-started from the previous frame."""

    def __init__(self, mech: ExtensorMechanism, *, reserves: bool = False, eps: float = 1e-9, max_iter: int = 50000):
        self.mech, self.reserves = mech, reserves
        self.n = N_F + 3 + (4 if reserves else 0)
        n = self.n
        # --- cost: x^T H x with P = 2H for OSQP's 0.5 x^T P x
        H = np.zeros((n, n))
        for m in MUSCLES:
            H[T[m], T[m]] = (PCSA_REF_M2 / mech.pcsa[m]) ** 2
        for a, muscles in {"LU": ["LU"], "UI": ["UI"], "LE": ["EC", "EI"]}.items():
            v = np.zeros(n)  # tie-break pull: (P_a - prior * F_a)^2
            v[I_P[a]] = 1.0
            for mu in muscles:
                v[T[mu]] = -mech.alpha_prior[a]
            H += ALPHA_PULL * np.outer(v, v)
        if reserves:
            H[N_F + 3 :, N_F + 3 :] += RESERVE_WEIGHT * np.eye(4)
        self._P = sp.csc_matrix(np.triu(2 * H))
        # --- constraints: rows 0-3 torque, 4-7 eq. (14a-d), 8-13 alpha bounds, then F bounds
        rows = []
        A_torque = np.zeros((4, n))
        A_torque[:, :N_F] = 1.0  # placeholder pattern: every W entry is a stored value
        if reserves:
            A_torque[:, N_F + 3 :] = np.eye(4)
        rows.append(A_torque)
        c = mech
        A14 = np.zeros((4, n))
        A14[0, [T["TE"], T["RB"], T["UB"]]] = [1.0, -c.chi_RB, -c.chi_UB]
        A14[1, [T["RB"], I_P["LU"], I_P["LE"]]] = [1.0, -1.0, -1.0]
        A14[2, [T["UB"], I_P["UI"], I_P["LE"]]] = [1.0, -1.0, -1.0]
        A14[3, [T["ES"], T["LU"], T["EC"], T["EI"], T["UI"], I_P["LU"], I_P["LE"], I_P["UI"]]] = [1, -1, -1, -1, -1, 1, 2, 1]
        rows.append(A14)
        Aal = np.zeros((6, n))
        lo_al, hi_al = [], []
        for k, (a, muscles) in enumerate({"LU": ["LU"], "UI": ["UI"], "LE": ["EC", "EI"]}.items()):
            lo, hi = c.alpha_bounds[a]
            Aal[2 * k, I_P[a]] = 1.0
            Aal[2 * k + 1, I_P[a]] = 1.0
            for mu in muscles:
                Aal[2 * k, T[mu]] = -lo
                Aal[2 * k + 1, T[mu]] = -hi
            lo_al += [0.0, -np.inf]
            hi_al += [np.inf, 0.0]
        rows.append(Aal)
        AF = np.zeros((N_F, n))
        AF[:, :N_F] = np.eye(N_F)
        rows.append(AF)
        lo_extra, hi_extra = [], []
        if c.lu_fdp_tension:
            Afl = np.zeros((1, n))
            Afl[0, [T["FDP"], T["LU"]]] = [1.0, -1.0]
            rows.append(Afl)
            lo_extra, hi_extra = [0.0], [np.inf]
        A = np.vstack(rows)
        self._A = sp.csc_matrix(A)
        # positions of the torque block's W entries inside A.data (CSC order), for updates
        self._w_idx = np.zeros((4, N_F), dtype=np.int64)
        for col in range(N_F):
            start, end = self._A.indptr[col], self._A.indptr[col + 1]
            for pos in range(start, end):
                r = self._A.indices[pos]
                if r < 4:
                    self._w_idx[r, col] = pos
        self._l = np.concatenate([np.zeros(4), np.zeros(4), lo_al, np.zeros(N_F), lo_extra])
        self._u = np.concatenate([np.zeros(4), np.zeros(4), hi_al, c.upper_forces(), hi_extra])
        self._Ax = self._A.data.copy()
        self._solver = osqp.OSQP()
        self._solver.setup(self._P, np.zeros(n), self._A, self._l, self._u, eps_abs=eps, eps_rel=eps,
                           polishing=True, max_iter=max_iter, verbose=False, warm_starting=True)

    def solve(self, W: np.ndarray, tau: np.ndarray, eps_RB: float, eps_UB: float) -> FrameSolution:
        """W: moment arms [m/rad] (11, 4); tau: joint moments [N m] (4,);
        eps_RB, eps_UB: relative displacements of eq. (13b) [m]."""
        K = self.mech.K
        self._Ax[self._w_idx] = W.T
        l, u = self._l, self._u
        l[:4] = u[:4] = tau
        l[5] = u[5] = -K * eps_RB
        l[6] = u[6] = -K * eps_UB
        l[7] = u[7] = K * (eps_RB + eps_UB)
        self._solver.update(Ax=self._Ax, l=l, u=u)
        res = self._solver.solve(raise_error=False)
        status_val = res.info.status_val
        x = res.x
        if status_val not in (1, 2) or x is None or not np.all(np.isfinite(x)):  # solved / solved inaccurate
            word = "infeasible" if "infeasible" in res.info.status else "failed"
            return FrameSolution(np.full(N_F, np.nan), {a: np.nan for a in ALPHAS}, np.full(4, np.nan), np.nan, word, res.info.iter)
        F = x[:N_F].copy()
        alpha = {}
        for a, muscles in {"LU": ["LU"], "UI": ["UI"], "LE": ["EC", "EI"]}.items():
            Fa = sum(F[T[mu]] for mu in muscles)
            alpha[a] = float(x[I_P[a]] / Fa) if Fa > ZERO_FORCE_N else self.mech.alpha_prior[a]
        reserve = x[N_F + 3 :].copy() if self.reserves else np.zeros(4)
        status = "ok" if status_val == 1 else "inaccurate"
        if self.reserves and np.max(np.abs(reserve)) > 1e-6:
            status = "reserve"
        return FrameSolution(F, alpha, reserve, float(self.mech.muscle_cost(F)), status, res.info.iter)


class PaperSLSQP:
    """The paper's formulation: unknowns (F, alpha), bilinear equality constraints,
    solved with scipy's SLSQP. Used as a check of the QP; no reserves."""

    def __init__(self, mech: ExtensorMechanism, *, tol: float = 1e-12, max_iter: int = 500):
        self.mech, self.tol, self.max_iter = mech, tol, max_iter
        self._w = np.zeros(N_F)
        for m in MUSCLES:
            self._w[T[m]] = (PCSA_REF_M2 / mech.pcsa[m]) ** 2

    def solve(self, W: np.ndarray, tau: np.ndarray, eps_RB: float, eps_UB: float, *, x0: np.ndarray | None = None) -> FrameSolution:
        mech, w = self.mech, self._w
        prior = np.array([mech.alpha_prior[a] for a in ALPHAS])

        def unpack(y):
            return y[:N_F], {"LU": y[N_F], "UI": y[N_F + 1], "LE": y[N_F + 2]}

        def eq(y):
            F, al = unpack(y)
            return np.concatenate([W.T @ F - tau, mech.constraint_residuals(F, al, eps_RB, eps_UB)])

        def eq_jac(y):
            F, al = unpack(y)
            J = np.zeros((8, N_F + 3))
            J[:4, :N_F] = W.T
            F_LE = F[T["EC"]] + F[T["EI"]]
            a_lu, a_ui, a_le = al["LU"], al["UI"], al["LE"]
            J[4, [T["TE"], T["RB"], T["UB"]]] = [1, -mech.chi_RB, -mech.chi_UB]
            J[5, T["RB"]], J[5, T["LU"]] = 1, -a_lu
            J[5, T["EC"]] = J[5, T["EI"]] = -a_le
            J[5, N_F], J[5, N_F + 2] = -F[T["LU"]], -F_LE
            J[6, T["UB"]], J[6, T["UI"]] = 1, -a_ui
            J[6, T["EC"]] = J[6, T["EI"]] = -a_le
            J[6, N_F + 1], J[6, N_F + 2] = -F[T["UI"]], -F_LE
            J[7, T["ES"]], J[7, T["LU"]], J[7, T["UI"]] = 1, -(1 - a_lu), -(1 - a_ui)
            J[7, T["EC"]] = J[7, T["EI"]] = -(1 - 2 * a_le)
            J[7, N_F], J[7, N_F + 1], J[7, N_F + 2] = F[T["LU"]], F[T["UI"]], 2 * F_LE
            return J

        ub = mech.upper_forces()
        bounds = [(0.0, None if np.isinf(u) else u) for u in ub] + [tuple(mech.alpha_bounds[a]) for a in ALPHAS]
        cons = [{"type": "eq", "fun": eq, "jac": eq_jac}]
        if mech.lu_fdp_tension:
            cons.append({"type": "ineq", "fun": lambda y: np.array([y[T["FDP"]] - y[T["LU"]]]),
                         "jac": lambda y: np.eye(N_F + 3)[[T["FDP"]]] - np.eye(N_F + 3)[[T["LU"]]]})
        if x0 is None:
            x0 = np.concatenate([np.ones(N_F), prior])
        res = minimize(lambda y: float(np.sum(w * y[:N_F] ** 2)), x0, jac=lambda y: np.concatenate([2 * w * y[:N_F], np.zeros(3)]),
                       method="SLSQP", bounds=bounds, constraints=cons, options={"ftol": self.tol, "maxiter": self.max_iter})
        F, al = unpack(res.x)
        ok = res.success and np.max(np.abs(eq(res.x))) < 1e-6
        return FrameSolution(F.copy(), {k: float(v) for k, v in al.items()}, np.zeros(4), float(mech.muscle_cost(F)),
                             "ok" if ok else "failed", int(res.nit))
