"""The criteria of the static optimisation (`solver.cost`), each defined once.

A criterion is a function of the seven muscle forces (the bands have no muscle, as
eq. (17) is read here) of one of four forms, with one weight c_m per muscle:

    quadratic   sum c_m F_m^2        (paper: eq. 17; force2)
    power       sum c_m F_m^p        (activation3: p = 3)
    linear      sum c_m F_m          (force1)
    max         max c_m F_m          (minmax)

Each lives in its own module here and registers itself (a new criterion is one file);
the solvers (mjfinger.dynamics.solvers) read the form and the weights, never a name.
The extensor constraints (eqs. 14-16), the alpha bounds and the reserves are the same
under every criterion (mjfinger.dynamics.qp_problem). A criterion with `tie_break`
has optima that need not be unique (a linear programme's face): among them the solvers
return the one with the least eq. (17) cost. The numbers that are not a criterion's
definition (the alpha pull, the reserve weight, the tie tolerance) are in
parameters.toml under solver.* (Cost.from_params).
"""

from __future__ import annotations

import dataclasses
import importlib
import pkgutil
from typing import ClassVar

import numpy as np

from mjfinger import MUSCLES, TENDON_INDEX
from mjfinger.core.errors import UserError
from mjfinger.core.params import load_defaults

FORMS = ("quadratic", "power", "linear", "max")
MUSCLE_TENDON_COLUMNS = [TENDON_INDEX[m] for m in MUSCLES]  # the muscles' columns of an (.., 11) force array


class Criterion:
    """One criterion: its form (FORMS), exponent (power form), per-muscle weights and
    what a user reads about it. Subclasses set the class attributes and muscle_weights."""

    name: ClassVar[str]
    form: ClassVar[str]
    formula: ClassVar[str]  # as a reader writes it
    unit: ClassVar[str]  # of value()
    source: ClassVar[str]
    exponent: ClassVar[float] = 2.0  # the power form's p
    tie_break: ClassVar[bool] = False  # optima not unique: the least eq. (17) cost among them

    def muscle_weights(self, mech) -> np.ndarray:
        """c_m per muscle, (7,) in MUSCLES order, for an ExtensorMechanism `mech`."""
        raise NotImplementedError

    def value(self, F: np.ndarray, mech) -> np.ndarray:
        """The criterion at tendon forces F [N] (..., 11) -> (...), in `unit`."""
        c = self.muscle_weights(mech)
        Fm = np.asarray(F)[..., MUSCLE_TENDON_COLUMNS]
        if self.form == "quadratic":
            return np.sum(c * Fm**2, axis=-1)
        if self.form == "power":
            return np.sum(c * np.abs(Fm) ** self.exponent, axis=-1)
        if self.form == "linear":
            return np.sum(c * Fm, axis=-1)
        return np.max(c * Fm, axis=-1)

    @property
    def quadratic(self) -> bool:
        """Whether the criterion is of the quadratic form, sum c_m F_m^2."""
        return self.form == "quadratic"


CRITERIA: dict[str, Criterion] = {}


def register(cls: type[Criterion]) -> type[Criterion]:
    """Class decorator: put one instance of a criterion in CRITERIA under its name."""
    if cls.form not in FORMS:
        raise ValueError(f"criterion {cls.name}: form {cls.form!r} is not one of {FORMS}")
    CRITERIA[cls.name] = cls()
    return cls


def criterion(name: str) -> Criterion:
    """The criterion called `name` (solver.cost), or one error line naming the choices."""
    try:
        return CRITERIA[name]
    except KeyError:
        raise UserError(f"solver.cost = {name!r}: expected one of {', '.join(CRITERIA)}") from None


@dataclasses.dataclass(frozen=True)
class Cost:
    """A run's objective: the criterion and the numbers every solver adds to it.

    alpha_pull [-]: weight of (P_k - alpha_prior_k F_k)^2, which puts an undetermined alpha
    at the paper's initial value (relative to the criterion's own weights; the power
    form uses |P_k - alpha_prior F_k|^p with the muscles' weight, the same degree);
    reserve_weight [cost unit per (N m)^2]: weight of the reserve moments' squares;
    tie_tolerance [-]: a tie-break keeps the criterion within this fraction of its optimum."""

    criterion: Criterion
    alpha_pull: float
    reserve_weight: float
    tie_tolerance: float

    @classmethod
    def from_params(cls, params) -> Cost:
        """The Cost of a parameter set: the criterion solver.cost with solver.alpha_pull, solver.reserve_weight and
        solver.tie_tolerance."""
        return cls(criterion(params.value("solver.cost")), float(params.value("solver.alpha_pull")),
                   float(params.value("solver.reserve_weight")), float(params.value("solver.tie_tolerance")))

    @classmethod
    def paper(cls) -> Cost:
        """Eq. (17) with the default numbers (parameters.toml)."""
        return dataclasses.replace(cls.from_params(load_defaults()), criterion=CRITERIA["paper"])

    def with_criterion(self, name: str) -> Cost:
        """This cost with the criterion called `name` (CRITERIA) instead, the other numbers kept."""
        return dataclasses.replace(self, criterion=CRITERIA[name])


for _module in sorted(pkgutil.iter_modules(__path__), key=lambda m: (m.name != "paper", m.name)):
    importlib.import_module(f"{__name__}.{_module.name}")
