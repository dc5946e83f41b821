"""Tendon excursions E(q) and moment arms W(q) = dE/dq: the paper's eqs. (1)-(4k).

Conventions (docs/interface.md):
- q = (mp_flex, mp_add, pip, dip) = (phi_1, theta, phi_2, phi_3) in rad,
  flexion and adduction positive.
- E in m, positive = shortening (proximal travel), measured from the straight
  finger (q = 0). W in m/rad, positive = the tendon flexes / adducts that joint,
  so tau = W^T F for tensions F >= 0.

Models (Table 2 coefficients, phi in rad):
- Landsmeer I (eq. 1), extensors:      E = -r phi,             dE/dphi = -r
- Landsmeer III (eq. 2), FDS and FDP:  E = phi d + 2 y (1 - u cot u),  u = phi/2
                                        dE/dphi = d + y (u / sin^2 u - cot u)
- quadratic (eq. 3), intrinsics and all ab/adduction terms:
                                        E = (b + h x) x,        dE/dx = b + 2 h x
The derivative of each model is written out analytically; W is never obtained by
finite differences here (the tests do that, as an independent check).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mjfinger import JOINTS, TENDON_INDEX, TENDONS
from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet

MP_FLEX, MP_ADD, PIP, DIP = range(4)
T_INDEX = TENDON_INDEX

HOOD_BRANCHES = ("ES", "UB", "RB")
"""Order of the branches inside the min of eqs. (4j)-(4k); ties go to the first."""

# Below this |u| = |phi/2| the Landsmeer III term uses its Taylor series: the
# closed form is 0/0 at u = 0 and loses digits nearby (cancellation ~ eps/u^2).
_SERIES_U = 1e-3


def landsmeer1(r: float, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (1): tendon over a trochlea of radius r [m]. Returns (E [m], dE/dphi [m/rad])."""
    return -r * phi, np.full_like(phi, -r)


def landsmeer3(d: float, y: float, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (2): flexor held by a sheath. d, y in m, phi in rad.

    Returns (E [m], dE/dphi [m/rad]). Smooth through phi = 0, where dE/dphi = d.
    """
    u = 0.5 * np.asarray(phi, dtype=float)
    small = np.abs(u) < _SERIES_U
    us = np.where(small, 1.0, u)  # placeholder away from 0 so the closed form never sees 0/0
    # g(u) = 1 - u cot u  and  g'(u) = u / sin^2 u - cot u
    g_closed = 1.0 - us / np.tan(us)
    dg_closed = us / np.sin(us) ** 2 - 1.0 / np.tan(us)
    u2 = u * u
    g_series = u2 / 3.0 + u2 * u2 / 45.0 + 2.0 * u2**3 / 945.0
    dg_series = 2.0 * u / 3.0 + 4.0 * u * u2 / 45.0 + 12.0 * u * u2 * u2 / 945.0
    g = np.where(small, g_series, g_closed)
    dg = np.where(small, dg_series, dg_closed)
    # E = phi d + 2 y g(phi/2);  dE/dphi = d + 2 y g'(u) * 1/2
    return phi * d + 2.0 * y * g, d + y * dg


def quadratic(b: float, h: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (3): E = (b + h x) x with b [m/rad], h [m/rad^2]. Returns (E, dE/dx)."""
    return (b + h * x) * x, b + 2.0 * h * x


@dataclasses.dataclass(frozen=True)
class ExcursionModel:
    """The paper's excursion model with its coefficients in SI.

    coef: per tendon, the Table 2 entries in SI keyed like the parameters file
          (``coef["FDP"]["pip_d"]`` in m).
    beta_RB, beta_UB: eq. (4e)-(4f) coupling of the bands to TE [-].
    hood: ``"min"`` (eqs. 4j-4k as printed), ``"ideal"`` (lateral bands move
          with ES: the long extensor receives E_ES) or ``"max"``.
    lu_origin: ``"fdp"`` (eq. 4i: minus E_FDP) or ``"fixed"`` (term dropped).
    """

    coef: dict[str, dict[str, float]]
    beta_RB: float
    beta_UB: float
    hood: str = "min"
    lu_origin: str = "fdp"

    def __post_init__(self):
        if self.hood not in ("min", "ideal", "max"):
            raise UserError(f"model.hood_excursion={self.hood!r}: expected min, ideal or max")
        if self.lu_origin not in ("fdp", "fixed"):
            raise UserError(f"model.lu_origin={self.lu_origin!r}: expected fdp or fixed")

    @classmethod
    def from_params(cls, params: ParameterSet) -> ExcursionModel:
        """The model of a parameter set: the excursion.* coefficients [SI], beta_RB, beta_UB, model.hood_excursion and
        model.lu_origin."""
        coef: dict[str, dict[str, float]] = {}
        for key, p in params.group("excursion").items():
            tendon, name = key.split(".")
            coef.setdefault(tendon, {})[name] = float(p.si())
        return cls(
            coef=coef,
            beta_RB=float(params.si("model.beta_RB")),
            beta_UB=float(params.si("model.beta_UB")),
            hood=params.value("model.hood_excursion"),
            lu_origin=params.value("model.lu_origin"),
        )

    # ------------------------------------------------------------------
    def evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Excursions and moment arms at postures q.

        q: joint angles [rad], shape (T, 4) or (4,), order ``JOINTS``.
        Returns E [m] of shape (T, 11) and W [m/rad] of shape (T, 11, 4)
        (or (11,) and (11, 4) for a single posture), tendon order ``TENDONS``.
        """
        q = np.asarray(q, dtype=float)
        single = q.ndim == 1
        q2 = np.atleast_2d(q)
        if q2.shape[-1] != 4:
            raise ValueError(f"q must have 4 columns {JOINTS}, got shape {q.shape}")
        E, W = self._evaluate(q2)
        return (E[0], W[0]) if single else (E, W)

    def excursion(self, q: np.ndarray) -> np.ndarray:
        """E(q) [m], shape (T, 11) (see :meth:`evaluate`)."""
        return self.evaluate(q)[0]

    def moment_arms(self, q: np.ndarray) -> np.ndarray:
        """W(q) = dE/dq [m/rad], shape (T, 11, 4) (see :meth:`evaluate`)."""
        return self.evaluate(q)[1]

    def hood_terms(self, q: np.ndarray) -> np.ndarray:
        """The three candidates of the min of eqs. (4j)-(4k) [m], shape (T, 3),
        in ``HOOD_BRANCHES`` order: E_ES, E_UB + (1-beta_UB) E_TE, E_RB + (1-beta_RB) E_TE."""
        c = self.coef
        q = np.atleast_2d(np.asarray(q, dtype=float))
        e_te, _ = landsmeer1(c["TE"]["dip_r"], q[:, DIP])
        e_es, _ = landsmeer1(c["ES"]["pip_r"], q[:, PIP])
        e_rb = -quadratic(c["RB"]["pip_b"], c["RB"]["pip_h"], q[:, PIP])[0] + self.beta_RB * e_te
        e_ub = -quadratic(c["UB"]["pip_b"], c["UB"]["pip_h"], q[:, PIP])[0] + self.beta_UB * e_te
        return np.stack([e_es, e_ub + (1 - self.beta_UB) * e_te, e_rb + (1 - self.beta_RB) * e_te], axis=1)

    def hood_branch(self, q: np.ndarray) -> np.ndarray:
        """Index into ``HOOD_BRANCHES`` of the branch the long extensors follow, shape (T,)."""
        terms = self.hood_terms(q)
        if self.hood == "ideal":
            return np.zeros(len(terms), dtype=int)
        return np.argmin(terms, axis=1) if self.hood == "min" else np.argmax(terms, axis=1)

    def _evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = self.coef
        n = len(q)
        phi1, theta, phi2, phi3 = q[:, MP_FLEX], q[:, MP_ADD], q[:, PIP], q[:, DIP]
        E = np.zeros((n, len(TENDONS)))
        W = np.zeros((n, len(TENDONS), 4))

        def put(name: str, e: np.ndarray, w: np.ndarray) -> None:
            E[:, T_INDEX[name]] = e
            W[:, T_INDEX[name], :] = w

        def grad(**parts: np.ndarray) -> np.ndarray:
            w = np.zeros((n, 4))
            for joint, d in parts.items():
                w[:, JOINTS.index(joint)] = d
            return w

        # (4c), (4d): terminal extensor and extensor slip, Landsmeer I
        e_te, d_te = landsmeer1(c["TE"]["dip_r"], phi3)
        put("TE", e_te, grad(dip=d_te))
        e_es, d_es = landsmeer1(c["ES"]["pip_r"], phi2)
        put("ES", e_es, grad(pip=d_es))
        w_te, w_es = W[:, T_INDEX["TE"]].copy(), W[:, T_INDEX["ES"]].copy()

        # (4e), (4f): lateral bands = -quadratic(PIP) + beta * E_TE
        q_rb, dq_rb = quadratic(c["RB"]["pip_b"], c["RB"]["pip_h"], phi2)
        e_rb = -q_rb + self.beta_RB * e_te
        w_rb = grad(pip=-dq_rb) + self.beta_RB * w_te
        put("RB", e_rb, w_rb)
        q_ub, dq_ub = quadratic(c["UB"]["pip_b"], c["UB"]["pip_h"], phi2)
        e_ub = -q_ub + self.beta_UB * e_te
        w_ub = grad(pip=-dq_ub) + self.beta_UB * w_te
        put("UB", e_ub, w_ub)

        # (4a), (4b): flexors, Landsmeer III at each joint crossed + quadratic in adduction
        fdp = c["FDP"]
        e1, d1 = landsmeer3(fdp["mp_d"], fdp["mp_y"], phi1)
        e2, d2 = landsmeer3(fdp["pip_d"], fdp["pip_y"], phi2)
        e3, d3 = landsmeer3(fdp["dip_d"], fdp["dip_y"], phi3)
        ea, da = quadratic(fdp["mp_ba"], fdp["mp_ha"], theta)
        e_fdp = e1 + e2 + e3 + ea
        w_fdp = grad(mp_flex=d1, mp_add=da, pip=d2, dip=d3)
        put("FDP", e_fdp, w_fdp)
        fds = c["FDS"]
        e1, d1 = landsmeer3(fds["mp_d"], fds["mp_y"], phi1)
        e2, d2 = landsmeer3(fds["pip_d"], fds["pip_y"], phi2)
        ea, da = quadratic(fds["mp_ba"], fds["mp_ha"], theta)
        put("FDS", e1 + e2 + ea, grad(mp_flex=d1, mp_add=da, pip=d2))

        # (4g): RI, MP only; abducts (minus adduction term)
        ri = c["RI"]
        ef, df = quadratic(ri["mp_b"], ri["mp_h"], phi1)
        ea, da = quadratic(ri["mp_ba"], ri["mp_ha"], theta)
        put("RI", ef - ea, grad(mp_flex=df, mp_add=-da))

        # (4h): UI, MP (adducts) + the ulnar band it inserts into
        ui = c["UI"]
        ef, df = quadratic(ui["mp_b"], ui["mp_h"], phi1)
        ea, da = quadratic(ui["mp_ba"], ui["mp_ha"], theta)
        put("UI", ef + ea + e_ub, grad(mp_flex=df, mp_add=da) + w_ub)

        # (4i): LU, MP (abducts) + radial band - FDP (its origin travels with FDP)
        lu = c["LU"]
        ef, df = quadratic(lu["mp_b"], lu["mp_h"], phi1)
        ea, da = quadratic(lu["mp_ba"], lu["mp_ha"], theta)
        e_lu = ef - ea + e_rb
        w_lu = grad(mp_flex=df, mp_add=-da) + w_rb
        if self.lu_origin == "fdp":
            e_lu = e_lu - e_fdp
            w_lu = w_lu - w_fdp
        put("LU", e_lu, w_lu)

        # (4j), (4k): long extensors, MP + what the extensor hood passes down.
        cand_e = np.stack([e_es, e_ub + (1 - self.beta_UB) * e_te, e_rb + (1 - self.beta_RB) * e_te], axis=1)
        cand_w = np.stack([w_es, w_ub + (1 - self.beta_UB) * w_te, w_rb + (1 - self.beta_RB) * w_te], axis=1)
        if self.hood == "ideal":
            branch = np.zeros(n, dtype=int)
        elif self.hood == "min":
            branch = np.argmin(cand_e, axis=1)
        else:
            branch = np.argmax(cand_e, axis=1)
        rows = np.arange(n)
        e_hood, w_hood = cand_e[rows, branch], cand_w[rows, branch]  # gradient of the active branch
        ec, ei = c["EC"], c["EI"]
        e_mp, d_mp = landsmeer1(ec["mp_r"], phi1)
        ea, da = quadratic(ec["mp_ba"], ec["mp_ha"], theta)
        put("EC", e_mp - ea + e_hood, grad(mp_flex=d_mp, mp_add=-da) + w_hood)
        e_mp, d_mp = landsmeer1(ei["mp_r"], phi1)
        ea, da = quadratic(ei["mp_ba"], ei["mp_ha"], theta)
        put("EI", e_mp + ea + e_hood, grad(mp_flex=d_mp, mp_add=da) + w_hood)
        return E, W


def range_of_motion(params: ParameterSet) -> dict[str, tuple[float, float]]:
    """Documented range of motion per joint [rad] (parameters ``range_deg.<joint>``)."""
    return {j: tuple(params.si(f"range_deg.{j}")) for j in JOINTS}


def check_posture(q: np.ndarray, params: ParameterSet, *, what: str = "posture") -> None:
    """Raise UserError when any angle of q [rad] (shape (..., 4)) is NaN or outside the ROM."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    rom = range_of_motion(params)
    for j, joint in enumerate(JOINTS):
        col = q[:, j]
        where = (lambda i: f" (row {i + 1})") if len(q) > 1 else (lambda i: "")
        bad = ~np.isfinite(col)
        if bad.any():
            raise UserError(f"{what}: {joint} is not a finite number{where(int(np.argmax(bad)))}")
        lo, hi = rom[joint]
        out = (col < lo - 1e-9) | (col > hi + 1e-9)
        if out.any():
            i = int(np.argmax(out))
            raise UserError(
                f"{what}: {joint} = {np.degrees(col[i]):.4g} deg{where(i)} is outside the range of motion "
                f"[{np.degrees(lo):.4g}, {np.degrees(hi):.4g}] deg"
            )
