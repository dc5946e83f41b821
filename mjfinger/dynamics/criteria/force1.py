"""The sum of the muscle forces, sum F: one of Pedotti's criteria. A linear programme,
whose optimum can be a face: among its optima the one with the least eq. (17) cost."""

import numpy as np

from mjfinger.dynamics.criteria import Criterion, register


@register
class Force1(Criterion):
    """The sum-of-forces criterion `force1`: sum F (Pedotti, Krishnan & Stark 1978)."""

    name = "force1"
    form = "linear"
    tie_break = True
    formula = "sum F; among its optima, the least eq. (17)"
    unit = "N"
    source = "Pedotti, Krishnan & Stark (1978), Math Biosci 38:57"

    def muscle_weights(self, mech) -> np.ndarray:
        """c_m = 1 for every muscle, (7,): the linear form's sum c_m F_m is the sum of the muscle forces [N]."""
        return np.ones(len(mech.pcsa))
