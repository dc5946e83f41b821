"""Co-contraction: how much of the tendons' moment at a joint cancels out.

At joint j the tendons' moments are c_ij = W_ij F_i [N m] (W: the moment arms the solve
used [m/rad], + = flexion / adduction; F >= 0 the tendon forces [N]); they sum, with the
reserve, to the net moment of the inverse dynamics (eq. 15). The flexing moment is the
sum of the positive c_ij, the extending moment minus the sum of the negative ones, and
the antagonist moment min(flexing, extending): the moment that tendons pulling one way
spend against tendons pulling the other, beyond what the motion and the load ask for
(0 when every tendon that carries force turns the joint the same way).
"""

from __future__ import annotations

import numpy as np


def joint_moments_by_side(W: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(flexing, extending) [N m] (T, J), both >= 0, from the moment arms W [m/rad]
    (T, n, J) and the tendon forces F [N] (T, n): the sums of the tendons' positive and of
    their negative moments W_ij F_i (the latter negated). Unsolved (NaN) forces give NaN."""
    c = np.asarray(W, dtype=float) * np.asarray(F, dtype=float)[:, :, None]
    unknown = np.isnan(c).any(axis=1)  # a frame whose forces are unknown has no sides either
    flexing, extending = np.where(c > 0, c, 0.0).sum(axis=1), np.where(c < 0, -c, 0.0).sum(axis=1)
    flexing[unknown], extending[unknown] = np.nan, np.nan
    return flexing, extending


def antagonist_moment(W: np.ndarray, F: np.ndarray) -> np.ndarray:
    """min(flexing, extending) [N m] (T, J) at each frame and joint (module docstring)."""
    flexing, extending = joint_moments_by_side(W, F)
    return np.minimum(flexing, extending)
