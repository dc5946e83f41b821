"""The extensor mechanism of eq. (14) and the per-frame tendon-force records.

ExtensorMechanism holds the band constants (chi, K, the alpha bounds and priors, the
PCSAs and maximal forces) and evaluates eq. (14)'s residuals and eq. (17)'s cost;
FrameSolution and TendonForces are what the optimisers (mjfinger.dynamics.tendon_qp)
return, one frame or a whole trajectory. Forces in N (11, TENDONS order).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mjfinger import MUSCLES, TENDON_INDEX, TENDONS
from mjfinger.core.params import ParameterSet
from mjfinger.core.status import FrameStatus
from mjfinger.dynamics.criteria import CRITERIA
from mjfinger.dynamics.criteria.paper import PCSA_REF_M2  # noqa: F401  (re-exported: the scale of eq. 17's weights)
from mjfinger.model.lesions import lesion_of

ALPHAS = ("LU", "UI", "LE")


ZERO_FORCE_N = 1e-6  # below this a muscle is 'silent' and its alpha is reported as the prior


T = TENDON_INDEX  # short name for the many index expressions below


N_F = len(TENDONS)


def onto_force_bounds(F: np.ndarray, upper: np.ndarray, tol: np.ndarray | float,
                      lower: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Put round-off onto the force bounds: F (B, 11) [N] within tol [N] (scalar or (B,))
    below `lower` (0, or (11,) / (B, 11) e.g. EMG bounds) or above `upper` ((11,) or
    (B, 11)) is set to the bound exactly, so that no returned force is negative. Returns
    (F, ok (B,)): ok is False for a frame with a violation larger than tol (that frame
    is left as it was: it is not a solution)."""
    F = np.array(F, dtype=float, copy=True)
    lower = np.zeros(F.shape[-1]) if lower is None else np.asarray(lower, dtype=float)
    tol = np.broadcast_to(np.asarray(tol, dtype=float), (len(F),))[:, None]
    low = F < lower
    high = F > upper
    ok = ~np.any((low & (F < lower - tol)) | (high & (F > upper + tol)), axis=1)
    fix = ok[:, None]
    F = np.where(low & fix, lower, F)
    F = np.where(high & fix, upper, F)
    return F, ok


@dataclasses.dataclass(frozen=True)
class ExtensorMechanism:
    """Constants of eqs. (14) and (17), SI.

    pcsa: per muscle [m^2]; chi_RB, chi_UB [-]; K [N/m]; alpha_bounds {LU, UI, LE}:
    (lo, hi); alpha_prior {LU, UI, LE}; max_stress [Pa] or None (per-muscle upper force
    = max_stress * PCSA); lu_fdp_tension: impose F_FDP >= F_LU (eq. 4i is physical only
    while the FDP segment distal to the LU origin stays in tension); specific_tension [Pa]
    (F_max = PCSA x specific tension); max_activation: bound F <= max_activation F_max;
    lost: muscles with no force; roles: the transfers' permutation (mjfinger.model.lesions).
    The solvers take `in_roles()`, the mechanism of the problem in role space.
    """

    pcsa: dict[str, float]
    chi_RB: float
    chi_UB: float
    K: float
    alpha_bounds: dict[str, tuple[float, float]]
    alpha_prior: dict[str, float]
    max_stress: float | None  # [Pa] or None
    lu_fdp_tension: bool
    specific_tension: float  # [Pa]: F_max = PCSA x specific tension (model.muscle.specific_tension_Pa)
    max_activation: float | None  # bound F <= max_activation x F_max in the solve (None: no bound)
    lost: frozenset[str] = frozenset()  # muscles bounded to 0 (mjfinger.model.lesions)
    roles: tuple[int, ...] | None = None  # transfers: role column r is played by tendon roles[r] (None: none)

    @classmethod
    def from_params(cls, params: ParameterSet) -> ExtensorMechanism:
        """The mechanism of a parameter set (PCSAs, chi, K, the alpha bounds and priors, stress and activation bounds [SI]),
        with its lesion's lost muscles and transfer roles."""
        max_stress = params.value("solver.max_stress_Pa")
        lesion = lesion_of(params)
        roles = lesion.roles
        return cls(
            pcsa={m: float(params.si(f"model.pcsa_m2.{m}")) for m in MUSCLES},
            chi_RB=float(params.si("model.chi_RB")),
            chi_UB=float(params.si("model.chi_UB")),
            K=float(params.si("model.K_N_per_m")),
            alpha_bounds={a: tuple(params.si(f"model.alpha_bounds.{a}")) for a in ALPHAS},
            alpha_prior={a: float(params.si(f"model.alpha_prior.{a}")) for a in ALPHAS},
            max_stress=float(max_stress) if max_stress and max_stress > 0 else None,
            lu_fdp_tension=bool(params.value("model.lu_fdp_tension")),
            specific_tension=float(params.si("model.muscle.specific_tension_Pa")),
            max_activation=float(params.value("model.max_activation")) or None,
            lost=lesion.lost,
            roles=None if roles is None else tuple(int(r) for r in roles),
        )

    def in_roles(self) -> ExtensorMechanism:
        """The mechanism of the problem in role space (no transfer: itself): each role's
        muscle's PCSA and loss, F_FDP >= F_LU only while LU's own muscle plays LU."""
        if self.roles is None:
            return self
        name = lambda r: TENDONS[self.roles[T[r]]]  # the tendon that plays role r
        return dataclasses.replace(self, pcsa={m: self.pcsa[name(m)] for m in MUSCLES},
                                   lost=frozenset(m for m in MUSCLES if name(m) in self.lost),
                                   lu_fdp_tension=self.lu_fdp_tension and name("LU") == "LU", roles=None)

    def to_roles(self, X: np.ndarray, axis: int = 1) -> np.ndarray:
        """A tendon array in role space, its tendon axis `axis` permuted (forces (T, 11)
        and arms (T, 11, 4): axis 1); its own inverse (each transfer a swap)."""
        return X if self.roles is None else np.take(X, self.roles, axis=axis)

    def max_forces(self) -> np.ndarray:
        """F_max = PCSA x specific tension per muscle [N], (7,) in MUSCLES order."""
        return np.array([self.pcsa[m] * self.specific_tension for m in MUSCLES])

    def activations(self, F: np.ndarray) -> np.ndarray:
        """a = F / F_max of the seven muscles, for F of shape (..., 11) -> (..., 7)."""
        return F[..., [T[m] for m in MUSCLES]] / self.max_forces()

    def upper_forces(self) -> np.ndarray:
        """Upper bound per tendon [N] (inf unless a stress limit is set; bands unbounded)."""
        ub = np.full(N_F, np.inf)
        for i, m in enumerate(MUSCLES):
            if m in self.lost:
                ub[T[m]] = 0.0
                continue
            if self.max_stress is not None:
                ub[T[m]] = self.max_stress * self.pcsa[m]
            if self.max_activation is not None:
                ub[T[m]] = min(ub[T[m]], self.max_activation * self.max_forces()[i])
        return ub

    def muscle_cost(self, F: np.ndarray) -> np.ndarray:
        """Eq. (17) scaled by PCSA_REF^2 [N^2], for F of shape (..., 11) (mjfinger.dynamics.criteria.paper)."""
        return CRITERIA["paper"].value(F, self)

    def constraint_residuals(self, F: np.ndarray, alpha: dict, eps_RB, eps_UB) -> np.ndarray:
        """Residuals of (14a)-(14d) [N], shape (..., 4), for F (..., 11), alphas and eps
        of matching shape (scalars for one frame, (T,) arrays for T frames). F is the
        muscles' forces; with transfers the residuals are those of role space."""
        F = np.asarray(F)
        if self.roles is not None:
            F = F[..., list(self.roles)]
        f = lambda name: F[..., T[name]]
        F_LE = f("EC") + f("EI")
        K = self.K
        a_lu, a_ui, a_le = alpha["LU"], alpha["UI"], alpha["LE"]
        return np.stack([
            f("TE") - self.chi_RB * f("RB") - self.chi_UB * f("UB"),
            f("RB") - a_lu * f("LU") - a_le * F_LE + K * eps_RB,
            f("UB") - a_ui * f("UI") - a_le * F_LE + K * eps_UB,
            f("ES") - (1 - a_lu) * f("LU") - (1 - 2 * a_le) * F_LE - (1 - a_ui) * f("UI") - K * (eps_RB + eps_UB),
        ], axis=-1)


@dataclasses.dataclass
class FrameSolution:
    """One frame's answer: F [N] (11,), alpha {LU, UI, LE}, reserve moments [N m] (4,),
    cost (the run's criterion, mjfinger.dynamics.criteria), status (FrameStatus), iterations."""

    F: np.ndarray
    alpha: dict[str, float]
    reserve: np.ndarray
    cost: float
    status: FrameStatus
    iterations: int = 0


@dataclasses.dataclass
class TendonForces:
    """Tendon forces of T frames, what both solvers' `solve_frames` return.

    F [N] (T, 11) in TENDONS order; alpha (T, 3) in ALPHAS order; reserve [N m] (T, 4)
    (zeros without reserves); status: T FrameStatus; info: counts {'osqp_frames',
    'rounds', 'active_sets'}. `frame(k)` is frame k as a FrameSolution."""

    F: np.ndarray
    alpha: np.ndarray
    reserve: np.ndarray
    status: list[FrameStatus]
    info: dict

    def __len__(self) -> int:
        return len(self.F)

    def frame(self, k: int, mech: ExtensorMechanism) -> FrameSolution:
        """Frame k as a FrameSolution, its cost eq. (17)'s under `mech` (mech.muscle_cost) [N^2]."""
        return FrameSolution(self.F[k], dict(zip(ALPHAS, self.alpha[k].tolist())), self.reserve[k],
                             float(mech.muscle_cost(self.F[k])), self.status[k])

    def replace(self, rows: np.ndarray, other: TendonForces) -> None:
        """Put the frames of `other` at `rows` (e.g. a second solve with reserves)."""
        self.F[rows], self.alpha[rows], self.reserve[rows] = other.F, other.alpha, other.reserve
        for j, k in enumerate(np.asarray(rows).tolist()):
            self.status[k] = other.status[j]
        self.info["osqp_frames"] = self.info.get("osqp_frames", 0) + other.info.get("osqp_frames", 0)
