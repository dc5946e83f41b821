"""The sum of the squared muscle forces, sum F^2: one of Pedotti's criteria."""

import numpy as np

from mjfinger.dynamics.criteria import Criterion, register


@register
class Force2(Criterion):
    name = "force2"
    form = "quadratic"
    formula = "sum F^2"
    unit = "N^2"
    source = "Pedotti, Krishnan & Stark (1978), Math Biosci 38:57"

    def muscle_weights(self, mech) -> np.ndarray:
        return np.ones(len(mech.pcsa))
