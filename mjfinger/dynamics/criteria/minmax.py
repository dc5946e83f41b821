"""The largest activation, max F / F_max: a fatigue criterion (the min/max criterion of
AnyBody; Rasmussen, Damsgaard & Voigt 2001). Its optima form a set (only the largest
activation is fixed): among them the one with the least eq. (17) cost is returned."""

import numpy as np

from mjfinger.dynamics.criteria import Criterion, register


@register
class MinMax(Criterion):
    """The min/max criterion `minmax`: max F / F_max, the largest activation (Rasmussen, Damsgaard & Voigt 2001)."""

    name = "minmax"
    form = "max"
    tie_break = True
    formula = "max F / F_max; among its optima, the least eq. (17)"
    unit = "-"
    source = "Rasmussen, Damsgaard & Voigt (2001), J Biomech 34:409; F_max = PCSA x model.muscle.specific_tension_Pa"

    def muscle_weights(self, mech) -> np.ndarray:
        """c_m = 1 / F_max [1/N], (7,) in MUSCLES order: the max form's max c_m F_m is then the largest activation."""
        return 1.0 / mech.max_forces()
