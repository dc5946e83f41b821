"""Hill-type muscles on the seven muscle tendons (`model.muscles = hill`).

MuJoCo's own muscle actuator (mjDYN_MUSCLE, mjGAIN_MUSCLE, mjBIAS_MUSCLE) replaces the
force motor of FDS, FDP, EC, EI, RI, UI and LU; the four hood bands (TE, ES, RB, UB)
keep their motors (their tensions are set by eq. 14, they have no muscle). With the
tendon rigid and no pennation, MuJoCo's muscle pulls its tendon with

    F = F0 (a FL(l) FV(v) + FP(l)),   l = r0 + (L - LR0) / L0,   v = dL/dt / (L0 vmax)

F0 = PCSA x specific tension [N], L the MJCF tendon length [m] (LR0..LR1 over the range
of motion), L0 the optimal fibre length [m], a the activation, FL/FV/FP MuJoCo's
piecewise-quadratic force-length, force-velocity and passive curves. Because F is
linear in a, the activation that gives a tendon force at a frame's length and velocity
is exact: a = (F / F0 - FP(l)) / (FL(l) FV(v)) (`activation`). The excitation u that
reaches it through MuJoCo's activation dynamics (Euler, da/dt = (u - a) / tau(u, a),
tau = tau_act (0.5 + 1.5 a) rising, tau_deact / (0.5 + 1.5 a) falling) is exact too
(`excitation`). tests/test_muscles.py checks both against MuJoCo's C functions and a
stepped model.

The MJCF tendons are the finger-local part of each path (the forearm is not modelled),
so a tendon slack length has no anatomical meaning here: only length *changes* enter
l, and l = 1 at the estimated posture `model.muscle.optimal_posture_deg` (the relaxed
hand's cascade).
"""

from __future__ import annotations

import dataclasses
import itertools
import re

import mujoco
import numpy as np

from mjfinger import JOINTS, MUSCLES, TENDON_INDEX
from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.model.finger import Finger
from mjfinger.model.lesions import lesion_of

MINVAL = 1e-15  # MuJoCo's mjMINVAL: the floor of every division in its muscle functions
MUSCLE_COLUMNS = [TENDON_INDEX[m] for m in MUSCLES]  # the seven muscle tendons in TENDONS order


@dataclasses.dataclass(frozen=True)
class MuscleArchitecture:
    """The seven muscles (MUSCLES order). Arrays (7,); lengthrange and span (7, 2)."""

    F0: np.ndarray  # maximal isometric force [N]
    L0: np.ndarray  # optimal fibre length [m]
    lengthrange: np.ndarray  # MJCF tendon length over the range of motion [m]
    span: np.ndarray  # the normalised fibre length at LR0, LR1 (MuJoCo's muscle `range`) [-]
    lmin: float
    lmax: float
    vmax: float  # [L0/s]
    fpmax: float
    fvmax: float
    tau_act: float  # [s]
    tau_deact: float  # [s]

    @classmethod
    def from_params(cls, params: ParameterSet, model: mujoco.MjModel) -> MuscleArchitecture:
        """From parameters.toml (model.muscle.*, model.fibre_length_mm.*, PCSA) and the
        MJCF tendon lengths of `model` over the documented range of motion."""
        F0 = ExtensorMechanism.from_params(params).max_forces()
        L0 = np.array([float(params.si(f"model.fibre_length_mm.{m}")) for m in MUSCLES])
        LR = tendon_length_range(model, {j: params.si(f"range_deg.{j}") for j in JOINTS})
        q_opt = np.array([params.si(f"model.muscle.optimal_posture_deg.{j}") for j in JOINTS])
        L_opt = muscle_tendon_lengths(model, q_opt)
        donors = [MUSCLES.index(d) for d, _ in lesion_of(params).transfers]
        if donors:  # a transfer's tension is set at its own posture (model.muscle.transfer_posture_deg)
            q_tr = np.array([params.si(f"model.muscle.transfer_posture_deg.{j}") for j in JOINTS])
            L_opt[donors] = muscle_tendon_lengths(model, q_tr)[donors]
        width = (LR[:, 1] - LR[:, 0]) / L0
        lo = 1.0 - (L_opt - LR[:, 0]) / L0  # l = 1 at the optimal posture
        g = lambda k: float(params.value(f"model.muscle.{k}"))
        return cls(F0, L0, LR, np.column_stack([lo, lo + width]), g("fl_lmin"), g("fl_lmax"),
                   g("max_velocity_L0_per_s"), g("fp_max"), g("fv_max"), g("activation_time_s"),
                   g("deactivation_time_s"))

    # -- MuJoCo's parameters ---------------------------------------------------
    def gainprm(self, i: int) -> np.ndarray:
        """MuJoCo's muscle gainprm of muscle i: range, force, scale, lmin, lmax, vmax, fpmax, fvmax.
        The gain does not use fpmax, but MuJoCo requires it positive: with no passive
        force (fpmax = 0) the slot holds 1 and the actuator has no bias (`xml_element`)."""
        fp = self.fpmax if self.fpmax > 0 else 1.0
        return np.array([*self.span[i], self.F0[i], 1.0, self.lmin, self.lmax, self.vmax, fp, self.fvmax])

    def xml_element(self, name: str) -> str:
        """The <general> muscle actuator of muscle `name` (repr: every double exact in the XML compiled):
        MuJoCo's muscle dynamics and gain, and its passive bias unless fpmax = 0."""
        i = MUSCLES.index(name)
        f = lambda v: repr(float(v))
        prm = " ".join(f(v) for v in self.gainprm(i))
        bias = f'biastype="muscle" biasprm="{prm}"' if self.fpmax > 0 else 'biastype="none"'
        return (f'<general name="{name}" tendon="{name}" dyntype="muscle" gaintype="muscle" {bias} gainprm="{prm}" '
                f'dynprm="{f(self.tau_act)} {f(self.tau_deact)} 0" lengthrange="{f(self.lengthrange[i, 0])} '
                f'{f(self.lengthrange[i, 1])}" ctrllimited="true" ctrlrange="0 1" />')

    # -- the curves, vectorised (MuJoCo's engine_util_misc.c, same branches) ----
    def normalised(self, L: np.ndarray, Ldot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fibre length l [L0] and velocity v [L0 vmax] (lengthening > 0) from the
        tendon lengths L [m] and their rates [m/s], (..., 7)."""
        l = self.span[:, 0] + (L - self.lengthrange[:, 0]) / self.L0
        return l, Ldot / np.maximum(MINVAL, self.L0 * self.vmax)

    def force_length(self, l: np.ndarray) -> np.ndarray:
        """MuJoCo's active force-length curve FL [-] at normalised fibre lengths l [L0] (any shape): 1 at l = 1, 0 outside
        [lmin, lmax]."""
        lmin, lmax = self.lmin, self.lmax
        a, b = 0.5 * (lmin + 1), 0.5 * (1 + lmax)
        x1 = (l - lmin) / max(MINVAL, a - lmin)
        x2 = (1 - l) / max(MINVAL, 1 - a)
        x3 = (l - 1) / max(MINVAL, b - 1)
        x4 = (lmax - l) / max(MINVAL, lmax - b)
        out = np.select([l <= a, l <= 1, l <= b], [0.5 * x1 * x1, 1 - 0.5 * x2 * x2, 1 - 0.5 * x3 * x3], 0.5 * x4 * x4)
        return np.where((l < lmin) | (l > lmax), 0.0, out)

    def force_velocity(self, v: np.ndarray) -> np.ndarray:
        """MuJoCo's force-velocity curve FV [-] at normalised velocities v [L0 vmax] (lengthening > 0): 0 at v <= -1, 1 at v = 0,
        fvmax from v = fvmax - 1 on."""
        y = self.fvmax - 1
        return np.select([v <= -1, v <= 0, v <= y], [0.0, (v + 1) ** 2, self.fvmax - (y - v) ** 2 / max(MINVAL, y)],
                         self.fvmax)

    def passive(self, l: np.ndarray) -> np.ndarray:
        """MuJoCo's passive force-length curve FP [-] (a fraction of F0) at normalised fibre lengths l [L0]: 0 up to l = 1,
        fpmax / 2 at (1 + lmax) / 2, linear beyond."""
        b = 0.5 * (1 + self.lmax)
        x_lo, x_hi = (l - 1) / max(MINVAL, b - 1), (l - b) / max(MINVAL, b - 1)
        return np.select([l <= 1, l <= b], [0.0, self.fpmax * 0.5 * x_lo * x_lo], self.fpmax * (0.5 + x_hi))

    def tension(self, a: np.ndarray, L: np.ndarray, Ldot: np.ndarray) -> np.ndarray:
        """Tendon tension F [N] (..., 7) of activations a at tendon lengths L [m], rates Ldot [m/s]."""
        l, v = self.normalised(L, Ldot)
        return self.F0 * (a * self.force_length(l) * self.force_velocity(v) + self.passive(l))

    def activation(self, F: np.ndarray, L: np.ndarray, Ldot: np.ndarray) -> np.ndarray:
        """The activation (..., 7) whose tension at (L, Ldot) is F [N]: the exact inverse of
        `tension` (inf where FL FV = 0 and F exceeds the passive force; may be < 0
        where the passive force alone exceeds F, or > 1 where the muscle is too weak)."""
        l, v = self.normalised(L, Ldot)
        active = self.force_length(l) * self.force_velocity(v)
        need = F / self.F0 - self.passive(l)
        with np.errstate(divide="ignore", invalid="ignore"):
            a = need / active
        return np.where(active > 0, a, np.where(need > 1e-12, np.inf, 0.0))

    def excitation(self, a: np.ndarray, h: float) -> np.ndarray:
        """Excitations u (T, 7) such that MuJoCo's Euler activation step from a[k] with
        control u[k] lands on a[k+1] (the last frame holds its activation: u = a).
        u outside 0..1 means the change is faster than the activation dynamics allow."""
        a = np.asarray(a, dtype=float)
        da = np.diff(a, axis=0)
        ak = np.clip(a[:-1], 0.0, 1.0)
        tau = np.where(da > 0, self.tau_act * (0.5 + 1.5 * ak), self.tau_deact / (0.5 + 1.5 * ak))
        u = a[:-1] + da * tau / h
        return np.vstack([u, a[-1:]])


def muscle_tendon_lengths(model: mujoco.MjModel, q: np.ndarray) -> np.ndarray:
    """The seven muscle tendons' MJCF lengths [m] (7,) at posture q [rad] (4,), JOINTS order."""
    return Finger(model).tendon_lengths(q)[MUSCLE_COLUMNS]


def tendon_length_range(model: mujoco.MjModel, rom: dict[str, tuple[float, float]], *, points: int = 5) -> np.ndarray:
    """Smallest and largest length [m] (7, 2) of each muscle tendon over a grid of
    `points` angles per joint spanning the range of motion rom[joint] = (lo, hi) [rad]."""
    finger = Finger(model)
    grids = [np.linspace(*rom[j], points) for j in JOINTS]
    L = np.array([finger.tendon_lengths(np.array(q))[MUSCLE_COLUMNS] for q in itertools.product(*grids)])
    return np.column_stack([L.min(axis=0), L.max(axis=0)])


_MOTOR = re.compile(r'<motor name="(?P<name>[A-Z]+)" tendon="(?P=name)" gear="-1"\s*/>')


def with_muscles(xml: str, arch: MuscleArchitecture) -> str:
    """The MJCF text with the seven muscle motors replaced by MuJoCo muscle actuators
    (gear 1: the actuator length is the tendon length); the band motors are left as they are."""
    found = {m.group("name") for m in _MOTOR.finditer(xml)}
    missing = [m for m in MUSCLES if m not in found]
    if missing:
        raise UserError(f"model has no force motor for {missing[0]}; cannot add its muscle")

    def swap(m: re.Match) -> str:
        name = m.group("name")
        if name not in MUSCLES:
            return m.group(0)
        return arch.xml_element(name)

    return _MOTOR.sub(swap, xml)


def muscle_actuators(model: mujoco.MjModel) -> np.ndarray:
    """Actuator ids of the seven muscles (MUSCLES order) when they are MuJoCo muscles, else empty."""
    ids = np.array([model.actuator(m).id for m in MUSCLES])
    if ids.min() < 0 or any(model.actuator_gaintype[i] != mujoco.mjtGain.mjGAIN_MUSCLE for i in ids):
        return np.zeros(0, dtype=int)
    return ids


def architecture_of(model: mujoco.MjModel) -> MuscleArchitecture:
    """The architecture a compiled model's muscles hold (what a run's model.mjb simulates)."""
    ids = muscle_actuators(model)
    if not len(ids):
        raise UserError("the model has no muscle actuators (it was run with model.muscles = none)")
    g = model.actuator_gainprm[ids]
    lr = model.actuator_lengthrange[ids].copy()
    span = g[:, 0:2].copy()
    L0 = (lr[:, 1] - lr[:, 0]) / np.maximum(MINVAL, span[:, 1] - span[:, 0])
    dyn = model.actuator_dynprm[ids[0]]
    fpmax = float(g[0, 7]) if model.actuator_biastype[ids[0]] == mujoco.mjtBias.mjBIAS_MUSCLE else 0.0
    lmin, lmax, vmax, _, fvmax = map(float, g[0, 4:9])
    return MuscleArchitecture(g[:, 2].copy(), L0, lr, span, lmin, lmax, vmax, fpmax, fvmax, float(dyn[0]), float(dyn[1]))


def as_force_motors(model: mujoco.MjModel, ids: np.ndarray) -> None:
    """Turn the compiled muscle actuators `ids` into force motors in place (the tendon-force
    replay of a Hill run): no activation state, fixed gain -1 on the tendon (gear 1), so a
    control of F newtons is a pull of F newtons, as the motors of a run without muscles."""
    for i in ids:
        model.actuator_dyntype[i] = mujoco.mjtDyn.mjDYN_NONE
        model.actuator_gaintype[i] = mujoco.mjtGain.mjGAIN_FIXED
        model.actuator_biastype[i] = mujoco.mjtBias.mjBIAS_NONE
        model.actuator_gainprm[i] = 0.0
        model.actuator_gainprm[i, 0] = -1.0
        model.actuator_biasprm[i] = 0.0
        model.actuator_ctrllimited[i] = 0
        model.actuator_actadr[i] = -1  # the force is gain x ctrl (MuJoCo reads act only where actadr >= 0)
        model.actuator_actnum[i] = 0
