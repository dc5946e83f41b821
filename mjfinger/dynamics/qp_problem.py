"""The frame problem of the static optimisation, as every solver sees it: the unknowns
x = (F (11), P_LU, P_UI, P_LE[, reserves (4)]), the constraints of eqs. (14)-(16) and
the bounds, and the quadratic part of the objective.

P_k = alpha_k F_k is the force muscle k passes to the lateral bands: with it every
constraint of eq. (14) is linear and the alpha bounds become lo F <= P <= hi F
(mjfinger.dynamics.tendon_qp explains why that is the paper's problem). The rows of A:

    0-3     the moment equations W^T F (+ reserves) = tau          (15; W per frame)
    4-7     eq. (14a-d), right-hand sides -K eps_RB, -K eps_UB, K (eps_RB + eps_UB)
    8-13    the alpha bounds, two rows each: P - lo F >= 0, P - hi F <= 0
    14-24   the force bounds 0 <= F <= upper (ROW_F_BOUNDS + TENDONS index)
    25      F_FDP - F_LU >= 0 (only with model.lu_fdp_tension)
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mjfinger import MUSCLES
from mjfinger.dynamics.criteria import Cost
from mjfinger.dynamics.extensor import ALPHAS, N_F, ZERO_FORCE_N, ExtensorMechanism, T

I_P = {"LU": N_F, "UI": N_F + 1, "LE": N_F + 2}  # the shares' columns of x
ALPHA_MUSCLES = {"LU": ("LU",), "UI": ("UI",), "LE": ("EC", "EI")}  # alpha_LE applies to F_LE = F_EC + F_EI
ROW_F_BOUNDS = 14  # first force-bound row of A


@dataclasses.dataclass(frozen=True)
class QPMatrices:
    """The frame problem in OSQP's form, min 1/2 x^T P x s.t. l <= A x <= u. H: the
    quadratic objective x^T H x (n, n), dense (zeros but the pull and reserves for a
    criterion that is not quadratic); A (rows, n) dense with rows 0-3 the moment
    equations (W^T, a placeholder of ones here) and the rest as the module docstring;
    l, u (rows,) with the per-frame entries (0-3, 5-7) zero."""

    H: np.ndarray
    A: np.ndarray
    l: np.ndarray
    u: np.ndarray


def alphas_of(F: np.ndarray, P: np.ndarray, mech: ExtensorMechanism) -> np.ndarray:
    """The alphas P / F_k (..., 3) in ALPHAS order from tensions F [N] (..., 11) and shares
    P [N] (..., 3); the prior where the alpha's muscle(s) carry no more than ZERO_FORCE_N
    (there the optimum leaves it undetermined). Unclipped: a caller puts round-off onto
    the bounds where its point is a certified one."""
    F, P = np.asarray(F, dtype=float), np.asarray(P, dtype=float)
    out = np.empty(P.shape)
    for j, a in enumerate(ALPHAS):
        Fa = sum(F[..., T[mu]] for mu in ALPHA_MUSCLES[a])
        out[..., j] = np.where(Fa > ZERO_FORCE_N, P[..., j] / np.where(Fa > ZERO_FORCE_N, Fa, 1.0), mech.alpha_prior[a])
    return out


def pull_vectors(mech: ExtensorMechanism, n: int) -> np.ndarray:
    """(3, n): row k is P_k - alpha_prior_k F_k, the deviation the alpha pull penalises."""
    V = np.zeros((3, n))
    for k, (a, muscles) in enumerate(ALPHA_MUSCLES.items()):
        V[k, I_P[a]] = 1.0
        for mu in muscles:
            V[k, T[mu]] = -mech.alpha_prior[a]
    return V


def qp_matrices(mech: ExtensorMechanism, cost: Cost | None = None, *, reserves: bool = False) -> QPMatrices:
    """The constant parts of the frame problem (QPMatrices) for `cost` (default: eq. 17)."""
    cost = cost or Cost.paper()
    n = N_F + 3 + (4 if reserves else 0)
    H = np.zeros((n, n))
    if cost.criterion.quadratic:
        for m, c in zip(MUSCLES, cost.criterion.muscle_weights(mech)):
            H[T[m], T[m]] = c
        V = pull_vectors(mech, n)
        H += cost.alpha_pull * V.T @ V
    if reserves:
        H[N_F + 3 :, N_F + 3 :] += cost.reserve_weight * np.eye(4)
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
    for k, (a, muscles) in enumerate(ALPHA_MUSCLES.items()):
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
    l = np.concatenate([np.zeros(4), np.zeros(4), lo_al, np.zeros(N_F), lo_extra])
    u = np.concatenate([np.zeros(4), np.zeros(4), hi_al, c.upper_forces(), hi_extra])
    return QPMatrices(H, np.vstack(rows), l, u)


def frame_bounds(qm: QPMatrices, W: np.ndarray, tau: np.ndarray, eps: np.ndarray, K: float,
                 force_bounds: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One frame's A, l, u: W [m/rad] (11, 4) into the moment rows, tau [N m] (4,), eps [m]
    (2,) into eq. (14)'s right-hand sides, and force_bounds [N] (2, 11) (lower, upper;
    e.g. EMG bounds) when given. Returns copies."""
    A, l, u = qm.A.copy(), qm.l.copy(), qm.u.copy()
    A[:4, :N_F] = W.T
    l[:4] = u[:4] = tau
    l[5] = u[5] = -K * eps[0]
    l[6] = u[6] = -K * eps[1]
    l[7] = u[7] = K * (eps[0] + eps[1])
    if force_bounds is not None:
        l[ROW_F_BOUNDS : ROW_F_BOUNDS + N_F], u[ROW_F_BOUNDS : ROW_F_BOUNDS + N_F] = force_bounds
    return A, l, u
