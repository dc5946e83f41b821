"""The sum of the muscle forces, sum F: one of Pedotti's criteria. A linear programme,
whose optimum can be a face: among its optima the one with the least eq. (17) cost."""

import numpy as np

from mjfinger.dynamics.criteria import Criterion, register


@register
class Force1(Criterion):
    name = "force1"
    form = "linear"
    tie_break = True
    formula = "sum F; among its optima, the least eq. (17)"
    unit = "N"
    source = "Pedotti, Krishnan & Stark (1978), Math Biosci 38:57"

    def muscle_weights(self, mech) -> np.ndarray:
        return np.ones(len(mech.pcsa))
