"""The excursion model (eqs. 1-11) against independent references.

References used: central finite differences of E (for the analytic W), numerical
quadrature of W (for eqs. 5-7), the Taylor series of Landsmeer III (for phi -> 0)
and the anatomy of Table 1 / the paper's text (for the sign table).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mjfinger import JOINTS, TENDON_INDEX, TENDONS
from mjfinger.core.params import load_defaults
from mjfinger.model.excursion import HOOD_BRANCHES, ExcursionModel, landsmeer3, range_of_motion

PARAMS = load_defaults()
ROM = range_of_motion(PARAMS)
T = TENDON_INDEX  # short name for the many index expressions below
J = {j: i for i, j in enumerate(JOINTS)}


def model(**kw):
    return ExcursionModel.from_params(PARAMS.with_overrides(kw, origin="test") if kw else PARAMS)


def random_postures(n, seed=0):
    rng = np.random.default_rng(seed)
    lo = np.array([ROM[j][0] for j in JOINTS])
    hi = np.array([ROM[j][1] for j in JOINTS])
    return lo + (hi - lo) * rng.random((n, 4))


def central_difference(m, q, h=1e-6):
    """dE/dq by central differences [m/rad], shape (T, 11, 4)."""
    W = np.zeros((len(q), len(TENDONS), 4))
    for k in range(4):
        dq = np.zeros(4)
        dq[k] = h
        W[:, :, k] = (m.excursion(q + dq) - m.excursion(q - dq)) / (2 * h)
    return W


@pytest.mark.parametrize("hood", ["min", "ideal", "max"])
@pytest.mark.parametrize("lu_origin", ["fdp", "fixed"])
def test_moment_arms_equal_finite_differences(hood, lu_origin):
    m = model(**{"model.hood_excursion": hood, "model.lu_origin": lu_origin})
    q = random_postures(500, seed=1)
    # keep away from the min's kinks: the two best branches must differ by more
    # than the FD step can move them (|dE/dq| ~ 1e-2 m/rad * 1e-6 rad)
    terms = np.sort(m.hood_terms(q), axis=1)
    q = q[(terms[:, 1] - terms[:, 0] > 1e-7) & (terms[:, 2] - terms[:, 1] > 1e-7)]
    assert len(q) > 400
    W = m.moment_arms(q)
    W_fd = central_difference(m, q)
    # Relative error per tendon row, scaled by that tendon's largest arm. The FD
    # truncation error (h^2 E''' ~ 1e-12 * 1e-2 m) and rounding (eps E / h ~ 1e-12)
    # are far below 1e-6 of an arm of ~1e-3 m.
    scale = np.maximum(np.abs(W).max(axis=2, keepdims=True), 1e-4)
    rel = np.abs(W - W_fd) / scale
    assert rel.max() < 1e-6


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4))
def test_moment_arms_property_random_posture(u):
    lo = np.array([ROM[j][0] for j in JOINTS])
    hi = np.array([ROM[j][1] for j in JOINTS])
    q = lo + (hi - lo) * np.array(u)
    m = model()
    terms = np.sort(m.hood_terms(q)[0])
    if terms[1] - terms[0] < 1e-6:
        return  # at a kink of the min, W is one-sided
    W = m.moment_arms(q)
    W_fd = central_difference(m, q[None])[0]
    np.testing.assert_allclose(W, W_fd, rtol=0, atol=1e-9)  # 1e-9 m/rad = 1e-6 mm/rad


def quad_avg_arm(m, tendon, joint, deg=100.0):
    """Average moment arm over 0..deg by Gauss-Legendre quadrature of W (eq. 6)."""
    x, w = np.polynomial.legendre.leggauss(40)
    a = np.radians(deg)
    angles = 0.5 * a * (x + 1)
    q = np.zeros((len(angles), 4))
    q[:, J[joint]] = angles
    return 0.5 * np.sum(w * m.moment_arms(q)[:, T[tendon], J[joint]])


# (tendon, joint, model, Table 2 coefficients in mm: r | (b, h), sign of the term)
LANDSMEER1 = [("TE", "dip", 1.88), ("ES", "pip", 2.92), ("EC", "mp_flex", 8.3), ("EI", "mp_flex", 8.82)]
QUADRATIC = [
    ("RB", "pip", 2.54, -0.47, -1), ("UB", "pip", 1.7, 0.57, -1),
    ("RI", "mp_flex", 5.62, -1.29, +1), ("UI", "mp_flex", 18.76, -8.16, +1), ("LU", "mp_flex", 12.53, -2.17, +1),
    ("EC", "mp_add", 2.08, -0.09, -1), ("EI", "mp_add", 0.59, 0.8, +1), ("RI", "mp_add", 5.63, 0.54, -1),
    ("UI", "mp_add", 5.77, 0.03, +1), ("LU", "mp_add", 4.96, -0.18, -1), ("FDS", "mp_add", 1.1, 0.68, +1),
    ("FDP", "mp_add", 0.52, 0.66, +1),
]


@pytest.mark.parametrize("tendon,joint,r_mm", LANDSMEER1)
def test_landsmeer1_eqs_5_to_7(tendon, joint, r_mm):
    m = model(**{"model.lu_origin": "fixed"})
    delta = np.radians(100.0)
    q = np.zeros(4)
    q[J[joint]] = delta
    E = m.excursion(q)[T[tendon]]
    # min of (4j) at PIP = DIP = 0 is 0, so the MP term is alone
    np.testing.assert_allclose(E, -r_mm * 1e-3 * delta, rtol=1e-12)  # eq. (5) with eq. (1)
    # eq. (7): average arm = E(delta)/delta = -r, here by quadrature of W (independent of E)
    np.testing.assert_allclose(quad_avg_arm(m, tendon, joint), -r_mm * 1e-3, rtol=1e-10)


@pytest.mark.parametrize("tendon,joint,b_mm,h_mm,sign", QUADRATIC)
def test_quadratic_eqs_5_to_7(tendon, joint, b_mm, h_mm, sign):
    # isolate the term: the LU -FDP coupling would otherwise add FDP's MP excursion
    m = model(**{"model.lu_origin": "fixed"})
    delta = np.radians(100.0)
    q = np.zeros(4)
    q[J[joint]] = delta
    E = m.excursion(q)[T[tendon]]
    E_table = sign * (b_mm + h_mm * delta) * delta * 1e-3  # eq. (5) with eq. (3)
    np.testing.assert_allclose(E, E_table, rtol=1e-12)
    # eq. (7): mean of W over 0..100 deg equals E(100)/100 deg
    np.testing.assert_allclose(quad_avg_arm(m, tendon, joint), E_table / delta, rtol=1e-10)


@pytest.mark.parametrize("d,y", [(2.97e-3, 3.96e-3), (5.76e-3, 7.5e-3), (9.56e-3, 8.14e-3)])
def test_landsmeer3_smooth_at_zero_and_growing(d, y):
    phi = np.concatenate([-np.logspace(-12, -1, 60)[::-1], [0.0], np.logspace(-12, -1, 60)])
    E, W = landsmeer3(d, y, phi)
    assert np.all(np.isfinite(E)) and np.all(np.isfinite(W))
    # Taylor series about 0 (phi cot phi expanded; the next terms are below 1e-14 here):
    # E = d phi + y (phi^2/6 + phi^4/360 + phi^6/15120), W = d + y (phi/3 + phi^3/90 + phi^5/2520)
    np.testing.assert_allclose(E, d * phi + y * (phi**2 / 6 + phi**4 / 360 + phi**6 / 15120), rtol=1e-9, atol=1e-18)
    np.testing.assert_allclose(W, d + y * (phi / 3 + phi**3 / 90 + phi**5 / 2520), rtol=1e-10)  # closed form loses ~eps/u^2 to cancellation
    assert W[len(phi) // 2] == pytest.approx(d, rel=1e-15)
    # the moment arm grows with flexion over the whole range, both sides of the series switch
    phi_f = np.linspace(0.0, np.radians(100.0), 2001)
    W_f = landsmeer3(d, y, phi_f)[1]
    assert np.all(np.diff(W_f) > 0)
    # continuity across the series/closed-form switch at |phi/2| = 1e-3
    near = np.array([2e-3 * (1 - 1e-9), 2e-3 * (1 + 1e-9)])
    E_n, W_n = landsmeer3(d, y, near)
    assert abs(W_n[1] - W_n[0]) < 1e-12
    assert abs((E_n[1] - E_n[0]) - W_n[0] * (near[1] - near[0])) < 1e-17


def test_sign_table():
    """Anatomy of the paper: which tendon flexes/extends/abducts/adducts what."""
    m = model()
    q = random_postures(300, seed=3)
    q[:, J["mp_add"]] = np.clip(q[:, J["mp_add"]], np.radians(-10), np.radians(10))
    W = m.moment_arms(q)
    w = lambda t, j: W[:, T[t], J[j]]
    for t in ("FDS", "FDP"):  # flexors at every joint they cross
        assert np.all(w(t, "mp_flex") > 0) and np.all(w(t, "pip") > 0)
    assert np.all(w("FDP", "dip") > 0)
    # RI, UI flex MP over the early range (UI's quadratic arm 18.76 - 16.32 phi turns
    # negative past ~66 deg: a property of Table 2, checked here as such)
    early = q[:, J["mp_flex"]] < np.radians(60)
    assert np.all(w("RI", "mp_flex") > 0) and np.all(w("UI", "mp_flex")[early] > 0)
    assert np.all(w("UI", "mp_flex")[q[:, J["mp_flex"]] > np.radians(67)] < 0)
    for t in ("EC", "EI"):
        assert np.all(w(t, "mp_flex") < 0)
    for t in ("ES", "TE", "RB", "UB", "EC", "EI"):
        crossed = {"ES": ["pip"], "TE": ["dip"]}.get(t, ["pip", "dip"])
        for j in crossed:
            if t in ("EC", "EI") and j == "dip":
                # the hood passes DIP travel only when a band branch wins the min
                assert np.all(w(t, j) <= 0) and np.any(w(t, j) < 0)
            else:
                assert np.all(w(t, j) < 0), (t, j)
    assert np.all(w("RI", "mp_add") < 0) and np.all(w("LU", "mp_add") < 0)  # abductors
    assert np.all(w("UI", "mp_add") > 0)  # adductor
    # joints a tendon does not cross have zero arm
    for t, js in {"TE": ["mp_flex", "mp_add", "pip"], "ES": ["mp_flex", "mp_add", "dip"], "RI": ["pip", "dip"], "FDS": ["dip"]}.items():
        for j in js:
            assert np.all(w(t, j) == 0.0), (t, j)


def test_straight_finger_is_the_reference():
    m = model()
    E = m.excursion(np.zeros(4))
    np.testing.assert_array_equal(E, np.zeros(len(TENDONS)))


def test_couplings_of_the_extensor_mechanism():
    """Eqs. (4e)-(4i): bands carry beta*TE, UI carries UB, LU carries RB minus FDP."""
    m = model()
    q = random_postures(50, seed=4)
    E = m.excursion(q)
    q_dip = np.zeros_like(q)
    q_dip[:, J["dip"]] = q[:, J["dip"]]
    E_dip = m.excursion(q_dip)
    np.testing.assert_allclose(E_dip[:, T["RB"]], m.beta_RB * E_dip[:, T["TE"]], rtol=1e-12)
    np.testing.assert_allclose(E_dip[:, T["UB"]], m.beta_UB * E_dip[:, T["TE"]], rtol=1e-12)
    # eq. (8): at DIP flexion alone the long extensor follows TE exactly
    np.testing.assert_allclose(E_dip[:, T["EC"]], E_dip[:, T["TE"]], rtol=1e-12)
    m_fixed = model(**{"model.lu_origin": "fixed"})
    E_fixed = m_fixed.excursion(q)
    np.testing.assert_allclose(E[:, T["LU"]], E_fixed[:, T["LU"]] - E[:, T["FDP"]], rtol=1e-12, atol=1e-15)


def test_min_branch_switch_near_pinch_posture():
    """docs/model.md, reading 2: at pip 50 / dip 20 the UB branch is below ES by ~0.026 mm."""
    m = model()
    q = np.radians([45.0, 0.0, 50.0, 20.0])
    terms = m.hood_terms(q)[0]
    assert HOOD_BRANCHES[int(np.argmin(terms))] == "UB"
    assert terms[0] - terms[1] == pytest.approx(0.0257e-3, abs=0.001e-3)
    # the EC hood gradient is the UB branch's: -2.695 mm at PIP, -1.88 mm at DIP (beta cancels)
    W = m.moment_arms(q)
    np.testing.assert_allclose(W[T["EC"], J["pip"]], -(1.7e-3 + 2 * 0.57e-3 * q[2]), rtol=1e-12)
    np.testing.assert_allclose(W[T["EC"], J["dip"]], -1.88e-3, rtol=1e-12)
    # ideal reading: the long extensor gets exactly the ES arm at PIP, nothing at DIP
    Wi = model(**{"model.hood_excursion": "ideal"}).moment_arms(q)
    assert Wi[T["EC"], J["pip"]] == pytest.approx(-2.92e-3) and Wi[T["EC"], J["dip"]] == 0.0


def test_beta_cancels_inside_the_min():
    q = random_postures(100, seed=5)
    a = model(**{"model.beta_RB": 0.5, "model.beta_UB": 0.5}).hood_terms(q)
    b = model(**{"model.beta_RB": 1.0, "model.beta_UB": 1.0}).hood_terms(q)
    np.testing.assert_allclose(a, b, rtol=1e-12)


def test_vectorised_equals_single_posture():
    m = model()
    q = random_postures(20, seed=6)
    E, W = m.evaluate(q)
    for i in range(len(q)):
        e, w = m.evaluate(q[i])
        np.testing.assert_array_equal(e, E[i])
        np.testing.assert_array_equal(w, W[i])
