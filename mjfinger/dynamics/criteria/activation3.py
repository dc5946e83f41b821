"""Sum of cubed activations, sum (F / F_max)^3: Crowninshield & Brand (1981)'s criterion
of maximal endurance, OpenSim StaticOptimization's activation exponent 3."""

import numpy as np

from mjfinger.dynamics.criteria import Criterion, register


@register
class Activation3(Criterion):
    """The cubed-activation criterion `activation3`: sum (F / F_max)^3 (Crowninshield & Brand 1981)."""

    name = "activation3"
    form = "power"
    exponent = 3.0
    formula = "sum (F / F_max)^3"
    unit = "-"
    source = "Crowninshield & Brand (1981), J Biomech 14:793; F_max = PCSA x model.muscle.specific_tension_Pa"

    def muscle_weights(self, mech) -> np.ndarray:
        """c_m = F_max^-3 [N^-3], (7,) in MUSCLES order: the power form's sum c_m F_m^3 is then sum (F / F_max)^3."""
        return mech.max_forces() ** -self.exponent
