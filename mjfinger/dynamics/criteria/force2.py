"""The sum of the squared muscle forces, sum F^2: one of Pedotti's criteria."""

import numpy as np

from mjfinger.dynamics.criteria import Criterion, register


@register
class Force2(Criterion):
    """The sum-of-squared-forces criterion `force2`: sum F^2 (Pedotti, Krishnan & Stark 1978)."""

    name = "force2"
    form = "quadratic"
    formula = "sum F^2"
    unit = "N^2"
    source = "Pedotti, Krishnan & Stark (1978), Math Biosci 38:57"

    def muscle_weights(self, mech) -> np.ndarray:
        """c_m = 1 for every muscle, (7,): the quadratic form's sum c_m F_m^2 is the sum of the squared muscle forces [N^2]."""
        return np.ones(len(mech.pcsa))
