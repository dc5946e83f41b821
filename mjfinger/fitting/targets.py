"""What each crossing of the MJCF routes is fitted to: the analytic excursion and
moment arm of that tendon with only that joint moved (eqs. 4a-4k), and which crossings
are Landsmeer I (exact with a cylinder on the joint axis)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from mjfinger import JOINTS, TENDON_INDEX
from mjfinger.core.params import ParameterSet
from mjfinger.model.excursion import ExcursionModel, range_of_motion
from mjfinger.model.routing import crossing_names

# Crossings that are Landsmeer I (eq. 1): exact with a cylinder on the joint axis.
LANDSMEER1 = {"TE.dip": "TE", "ES.pip": "ES", "EC.mp_flex": "EC", "EI.mp_flex": "EI", "RB.dip": "RB", "UB.dip": "UB"}


HARD_CROSSINGS = {"UI.mp_flex", "LU.mp_flex", "hood.pip", "hood.dip"}


@dataclasses.dataclass(frozen=True)
class Target:
    """Excursion E(phi) [m] and moment arm W(phi) [m/rad] of one crossing (angles phi
    [rad] (n,) -> (n,), (n,)); `arm`: W alone, where it is cheaper than with E."""

    name: str
    joint: str
    fn: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    arm: Callable[[np.ndarray], np.ndarray] | None = None

    def moment_arm(self, phi: np.ndarray) -> np.ndarray:
        """W [m/rad] (n,) at angles phi [rad] (n,): from `arm` where given, else from `fn`."""
        return self.arm(phi) if self.arm is not None else self.fn(phi)[1]


def crossing_targets(params: ParameterSet, *, n_avg: int = 181) -> dict[str, Target]:
    """The analytic target of every crossing (see module docstring)."""
    em = ExcursionModel.from_params(params.with_overrides({"model.lu_origin": "fixed"}, origin="fit"))
    rom = range_of_motion(params)
    ti = TENDON_INDEX

    def sweep(tendon: str, joint: str):
        k = JOINTS.index(joint)

        def fn(phi):
            q = np.zeros((len(phi), 4))
            q[:, k] = phi
            E, W = em.evaluate(q)
            return E[:, ti[tendon]], W[:, ti[tendon], k]

        return fn

    def hood(joint: str):
        k = JOINTS.index(joint)
        other = "dip" if joint == "pip" else "pip"
        ko = JOINTS.index(other)
        grid = np.linspace(*rom[other], n_avg)

        def mean_arm(phi):
            q = np.zeros((len(phi) * n_avg, 4))
            q[:, k] = np.repeat(phi, n_avg)
            q[:, ko] = np.tile(grid, len(phi))
            W = em.moment_arms(q)[:, ti["EC"], k].reshape(len(phi), n_avg)
            return W.mean(axis=1)

        def fn(phi):
            # E(phi) = integral_0^phi of the mean arm (Gauss-Legendre, 24 nodes per point)
            x, w = np.polynomial.legendre.leggauss(24)
            nodes = 0.5 * (x[None, :] + 1) * phi[:, None]
            E = 0.5 * phi * (mean_arm(nodes.ravel()).reshape(nodes.shape) @ w)
            return E, mean_arm(phi)

        return fn, mean_arm

    out = {}
    for name in crossing_names():
        owner, joint = name.split(".")
        fn, arm = hood(joint) if owner == "hood" else (sweep(owner, joint), None)
        out[name] = Target(name, joint, fn, arm)
    return out


def changed_crossings(base: ParameterSet, params: ParameterSet, *, n: int = 49) -> list[str]:
    """The crossings whose fit target differs (moment arm, more than 1e-9 m/rad anywhere on
    n angles over the range) between two parameter sets: what a refit to params changes."""
    rom = range_of_motion(base)
    a, b = crossing_targets(base), crossing_targets(params)
    out = []
    for name, target in a.items():
        phi = np.linspace(*rom[target.joint], n)
        if np.max(np.abs(target.moment_arm(phi) - b[name].moment_arm(phi))) > 1e-9:
            out.append(name)
    return out
