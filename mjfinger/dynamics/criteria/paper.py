"""The paper's criterion, eq. (17): J = sum over the muscles of (F / PCSA)^2.

Scaled by PCSA_REF^2 (1 cm^2) so that the weights are of order one (N^2; the minimiser
is unchanged). With one specific tension for all seven muscles, sum (F / F_max)^2 has
the same optimum: it is not a separate choice.
"""

import numpy as np

from mjfinger import MUSCLES
from mjfinger.dynamics.criteria import Criterion, register

PCSA_REF_M2 = 1e-4  # [m^2] the scale of eq. (17)'s weights


@register
class Paper(Criterion):
    """The paper's criterion `paper`, eq. (17): sum (F / PCSA)^2, scaled by (1 cm^2)^2."""

    name = "paper"
    form = "quadratic"
    formula = "sum (F / PCSA)^2, times (1 cm^2)^2"
    unit = "N^2"
    source = "Brook et al. (1995) eq. (17) (Crowninshield & Brand 1981 with exponent 2)"

    def muscle_weights(self, mech) -> np.ndarray:
        """c_m = (PCSA_REF / PCSA_m)^2 [-], (7,) in MUSCLES order: eq. (17)'s 1 / PCSA^2 scaled to weights of order one."""
        return np.array([(PCSA_REF_M2 / mech.pcsa[m]) ** 2 for m in MUSCLES])
