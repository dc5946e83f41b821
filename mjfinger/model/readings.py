"""The moment-arm readings: which excursions and moment arms enter the solve.

The sources (analytic eqs. 4a-4k, the MJCF's spatial tendons, the fixed-arm variant),
the lumbrical's origin on FDP (eq. 4i), the 'network' force transmission and the
band displacements eps of eq. (13b) with their readings (docs/model.md).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mjfinger import JOINTS, TENDON_INDEX
from mjfinger.core.params import ParameterSet
from mjfinger.model.excursion import ExcursionModel
from mjfinger.model.finger import Finger, spatial_model
from mjfinger.model.lesions import lesion_of
from mjfinger.model.scaling import hand_scale

T = TENDON_INDEX


def relaxed_epsilons(params: ParameterSet, arms) -> np.ndarray:
    """The literal eps (2,) [m] at the relaxed posture model.joint.rest_deg.* (the 'relaxed'
    reading's reference); arms: q (T, 4) -> (E, W), the run's moment_arm_function."""
    q = np.radians([[params.value(f"model.joint.rest_deg.{j}") for j in JOINTS]])
    return band_epsilons(arms(q)[0], "literal")[0]


def band_epsilons(E: np.ndarray, reading: str, first: np.ndarray | None = None, *, one_sided: bool = False) -> np.ndarray:
    """eps_RB, eps_UB of eq. (13b) [m], shape (T, 2), from excursions E (T, 11).

    literal: eps = E_band + E_TE - E_ES from the straight finger, as printed; initial:
    the same minus its value at the trial's first posture (`first`, the literal eps (2,)
    there, when E is a later chunk of the trial; default E's first frame, so a single
    posture gives 0); relaxed: minus its value at the relaxed posture model.joint.rest_deg
    (`first`: the literal eps there, relaxed_epsilons), so the bands are unstretched where
    the finger rests; flipped: the literal value negated; band_es: eps = E_band - E_ES
    (the band's travel relative to ES, without adding E_TE, which the band excursions of
    eqs. 4e-4f already contain). The one definition of the readings (pipeline, capability).

    one_sided (`model.band_elasticity = one_sided`): the elastic element of eq. (14) pulls
    when stretched and does not push when slack. Its tension on a band is -K eps (eqs.
    14b-c), so a slack element (eps > 0) gives none: eps is replaced by min(eps, 0)."""
    if reading == "band_es":
        return np.stack([E[:, T["RB"]] - E[:, T["ES"]], E[:, T["UB"]] - E[:, T["ES"]]], axis=1)
    eps = np.stack([E[:, T["RB"]] + E[:, T["TE"]] - E[:, T["ES"]], E[:, T["UB"]] + E[:, T["TE"]] - E[:, T["ES"]]], axis=1)
    if reading in ("initial", "relaxed"):
        eps = eps - (eps[0] if first is None else first)
    elif reading == "flipped":
        eps = -eps
    return np.minimum(eps, 0.0) if one_sided else eps


# Joints each element acts on in the 'network' reading (docs/model.md, reading 7): the long
# extensors and the intrinsics act at the MP only, the bands distally; flexors and
# LU's FDP coupling keep their whole-path arms.
NETWORK_JOINTS = {
    "TE": ("dip",), "ES": ("pip",), "RB": ("pip", "dip"), "UB": ("pip", "dip"),
    "FDS": JOINTS, "FDP": JOINTS, "EC": ("mp_flex", "mp_add"), "EI": ("mp_flex", "mp_add"),
    "RI": ("mp_flex", "mp_add"), "UI": ("mp_flex", "mp_add"), "LU": ("mp_flex", "mp_add"),
}


def network_moment_arms(W_own: np.ndarray, lu_origin: str) -> np.ndarray:
    """Mask whole-path moment arms (T, 11, 4) to the network reading. W_own must hold
    LU's own path (no -FDP term); the FDP coupling is added back after masking."""
    W = np.zeros_like(W_own)
    for t, joints in NETWORK_JOINTS.items():
        for j in joints:
            W[:, T[t], JOINTS.index(j)] = W_own[:, T[t], JOINTS.index(j)]
    if lu_origin == "fdp":
        W[:, T["LU"]] -= W_own[:, T["FDP"]]
    return W


def moment_arm_function(params: ParameterSet, finger: Finger | None = None) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """q [rad] (T, 4) -> (E [m] (T, 11), W [m/rad] (T, 11, 4)) of the source and reading
    in params: model.moment_arm_source, model.lu_origin, model.force_transmission; in
    role space with transfers (model.transfer; compose_moment_arms).
    `finger` is the spatial model to use for the 'mujoco' source (loaded if None)."""
    source = params.value("model.moment_arm_source")
    lu_origin = params.value("model.lu_origin")
    network = params.value("model.force_transmission") == "network"
    if source == "analytic":
        em_own = ExcursionModel.from_params(params.with_overrides({"model.lu_origin": "fixed"}, origin="analysis"))
        s = hand_scale(params)  # Table 2's moment arms scale with the subject's hand (mjfinger.model.scaling)
        own = em_own.evaluate if s == 1.0 else (lambda q: tuple(x * s for x in em_own.evaluate(q)))
    else:
        f = finger if (source == "mujoco" and finger is not None) else \
            Finger.load(spatial_model(params) if source == "mujoco" else source)
        own = lambda q: f.excursions_and_moment_arms(q, lu_origin="fixed")

    roles = lesion_of(params).roles

    def fn(q):
        return compose_moment_arms(*own(np.atleast_2d(q)), lu_origin=lu_origin, network=network, roles=roles)

    return fn


def compose_moment_arms(E_own: np.ndarray, W_own: np.ndarray, *, lu_origin: str, network: bool,
                        roles: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """From the tendons' own paths (LU without -E_FDP) to the excursions and moment arms
    of the reading: the LU origin on FDP (eq. 4i) and the network transmission. roles
    (mjfinger.model.lesions.Lesion.roles): the result in role space, column r the tendon
    that plays r's part (a transferred muscle playing LU has its own origin, not FDP's)."""
    if roles is not None:
        E_own, W_own = E_own[:, roles], W_own[:, roles]
        if roles[T["LU"]] != T["LU"]:
            lu_origin = "fixed"
    E = E_own.copy()
    if lu_origin == "fdp":
        E[:, T["LU"]] -= E[:, T["FDP"]]
    if network:
        return E, network_moment_arms(W_own, lu_origin)
    W = W_own.copy()
    if lu_origin == "fdp":
        W[:, T["LU"]] -= W[:, T["FDP"]]
    return E, W
