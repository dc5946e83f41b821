"""Where the routes run (mjfinger.fitting.anatomy): the capsule distance against analytic cases,
and the report on the model as fitted (the defects issue 15 measured are visible)."""

import numpy as np
import pytest

from mjfinger import TENDONS
from mjfinger.core.params import load_defaults
from mjfinger.fitting.anatomy import anatomy_report
from mjfinger.fitting.geometry import capsule_distance
from mjfinger.model.finger import load_model


def test_capsule_distance_is_the_distance_to_the_surface():
    a, b, r = np.zeros(3), np.array([0.02, 0.0, 0.0]), 0.004
    p = np.array([[0.01, 0.0, 0.0],     # on the axis: -r
                  [0.01, 0.0, 0.007],   # beside the middle: 7 - 4 mm
                  [0.03, 0.0, 0.0],     # beyond the end cap: 10 - 4 mm
                  [-0.003, 0.004, 0.0]])  # by the other cap: 5 - 4 mm
    np.testing.assert_allclose(capsule_distance(p, a, b, r), [-0.004, 0.003, 0.006, 0.001], atol=1e-15)


def test_report_on_the_committed_routes_meets_the_targets():
    """On the committed (anatomically fitted) model, on the check's own 625 postures: the
    targets hold; UI still runs well off the bones (~14 mm: Table 2's 18.8 mm MP arm, its
    demand) and the flexors lie inside the flexed proximal phalanx by about what Table 2's
    flexion-independent MP ab/adduction arm demands (~4 mm); every measure is >= 0, and
    the excess over a demand is never more than the measure itself."""
    r = anatomy_report(load_model("mujoco"), load_defaults())
    assert set(r["per_tendon"]) == set(TENDONS)
    assert r["targets"]["pass"], r["worst"]
    assert r["per_tendon"]["UI"]["off_bone_mm"] > 10.0
    assert r["worst"]["inside_bone_mm"][0] > 2.0
    for t, v in r["per_tendon"].items():
        assert v["off_bone_mm"] >= 0 and v["beyond_envelope_mm"] >= 0 and v["inside_bone_mm"] >= 0, t
        assert v["beyond_table2_demand_mm"] <= v["beyond_envelope_mm"] + 1e-9, t
        assert v["backtrack_mm"] >= 0 and v["backtrack_mp_join_mm"] >= 0, t


def test_report_sees_a_route_through_a_bone():
    """The routing as the excursions alone fitted it (2026-12-16, the FDS MP flexion
    crossing of the test below put back in the committed model): its distal site 4.3 mm
    inside the proximal phalanx shows in inside_bone_beyond_table2_demand (FDS's MP flexion
    arm, 9.1-14.2 mm, clears the bones: no demand), and the targets fail."""
    import mujoco

    from mjfinger.model.mjcf_builder import build_finger_xml
    from mjfinger.model.routing import AXIAL, Crossing, Wrap, load_routing

    p = load_defaults()
    routing = load_routing()
    name = "FDS.mp_flex"
    routing[name] = Crossing(name, P=(-0.009734094748298375, -0.011250207105585372),
                             D=(0.015464090728014931, 0.00012460886452509218), axial=AXIAL[name],
                             wrap=Wrap("distal", (0.0031187121086290693, 0.0025745873038349565), 0.011586286147963889,
                                       (0.012738734194353264, -0.007019282945680312)))
    model = mujoco.MjModel.from_xml_string(build_finger_xml(p, routing, tendon_kind="spatial"))
    r = anatomy_report(model, p, points=3)
    assert r["per_tendon"]["FDS"]["inside_bone_beyond_table2_demand_mm"] > 3.0
    assert not r["targets"]["pass"]


def test_table2_demand_of_ui_at_the_mp_is_its_largest_arm_less_the_envelope():
    """UI's MP arm is the quadratic b + 2 h phi (eq. 3, Table 2); over MP -10..90 deg its
    largest |W| is at -10 deg: b - 2 h (10 deg) = 21.6 mm, 9.6 mm beyond the 12 mm envelope."""
    import math

    from mjfinger.fitting.anatomy import envelope_demands_mm

    p = load_defaults()
    b, h = p.si("excursion.UI.mp_b"), p.si("excursion.UI.mp_h")
    lo, hi = p.si("range_deg.mp_flex")
    W = [abs(b + 2 * h * x) for x in (lo, hi)]
    R = max(p.si("anatomy.envelope_radius_mm.metacarpal"), p.si("anatomy.envelope_radius_mm.proximal"))
    expected = (max(W) - R) * 1e3
    assert math.isclose(envelope_demands_mm(p)[("UI", "mp")], expected, rel_tol=1e-3)  # the 181-point sweep hits both ends
    assert expected == pytest.approx(9.6, abs=0.1)


def test_forced_wrap_miss_is_the_gap_between_the_straight_path_and_the_cylinder():
    """A straight path 3 mm above a 2 mm cylinder's axis misses it by 1 mm. With the side
    site above the path MuJoCo does not wrap (miss 0); with the side site below the
    cylinder it forces the wrap, and the measure is the 1 mm gap."""
    from mjfinger.fitting import fit
    from mjfinger.model.routing import Wrap

    ev = fit.CrossingEvaluator("pip", np.array([0.0]), "proximal")
    P, D = (-0.010, 0.003), (0.010, 0.003)
    ev.evaluate(P, D, Wrap("proximal", (0.0, 0.0), 0.002, (0.0, 0.006)))
    assert ev.forced_wrap_miss() == 0.0
    ev.evaluate(P, D, Wrap("proximal", (0.0, 0.0), 0.002, (0.0, -0.004)))
    assert ev.forced_wrap_miss() == pytest.approx(0.001, abs=1e-9)


def test_the_anatomical_fit_keeps_a_crossing_out_of_the_bone_and_on_target():
    """FDS's MP flexion crossing as the excursions alone fitted it (the routing before
    the anatomical refit, 2026-12-16): its distal site lies 4.3 mm inside the proximal
    phalanx (bone radius + 0.5 mm clearance); the anatomical fit puts it outside the bone,
    and still meets the excursion tolerance (moment arm RMS <= 0.5 mm, max <= 1 mm)."""
    from mjfinger.fitting import fit, geometry, report, targets
    from mjfinger.model.excursion import range_of_motion
    from mjfinger.model.routing import AXIAL, Crossing, Wrap, plane_to_body

    p = load_defaults()
    name, an = "FDS.mp_flex", geometry.joint_anatomy(p)["mp_flex"]
    rom = range_of_motion(p)
    before = Crossing(name, P=(-0.009734094748298375, -0.011250207105585372),
                      D=(0.015464090728014931, 0.00012460886452509218), axial=AXIAL[name],
                      wrap=Wrap("distal", (0.0031187121086290693, 0.0025745873038349565), 0.011586286147963889,
                                (0.012738734194353264, -0.007019282945680312)))
    res = fit.fit_crossing(name, targets.crossing_targets(p)[name], rom, rng=np.random.default_rng(0), starts=4,
                           anatomy=an, previous=before)
    depth = lambda c: geometry._bone_depth(plane_to_body("mp_flex", c.D, AXIAL[name], np.zeros(3))[None], an.dist_bone)[0]
    assert depth(before) > 3e-3
    # the penalty is soft (scaled by 1e-5 m): the 0.5 mm clearance is met to ~20 um, the bone by far
    assert depth(res.crossing) <= 2e-5
    assert res.w_rms_mm <= report.W_RMS_TOL_MM and res.w_max_mm <= report.W_MAX_TOL_MM


def test_segment_samples_are_evenly_spaced_on_the_straight_path():
    """A straight PIP crossing at 0 deg from (-10, 3) to (10, 3) mm (plane u, v): four
    interior samples at u = -6, -2, 2, 6 mm, v = 3 mm (body x, z), in both frames alike
    at 0 deg; without samples a straight path has no interior points."""
    from mjfinger.fitting import fit

    ev = fit.CrossingEvaluator("pip", np.array([0.0]), None)
    ev.evaluate((-0.010, 0.003), (0.010, 0.003))
    assert ev.tangent_points()[0].shape == (0, 3)
    prox, dist = ev.tangent_points(samples=4)
    expected = np.array([[u, 0.0, 0.003] for u in (-0.006, -0.002, 0.002, 0.006)])
    np.testing.assert_allclose(prox, expected, atol=1e-12)
    np.testing.assert_allclose(dist, expected, atol=1e-12)


def test_table2_bone_demand_of_fds_at_the_pip_is_the_bone_radius_less_its_d():
    """Landsmeer III (eq. 2) has W = d at 0 deg and W grows with flexion (y > 0), so FDS's
    smallest PIP arm is Table 2's d = 4.13 mm; a path parallel to the bones that far from
    the axis lies 4.8 - 4.13 = 0.67 mm inside the proximal phalanx (radius 4.8 mm, the
    larger beside the PIP). Likewise FDP at the DIP: 4.0 - 2.97 mm. An arm that clears the
    bones (FDS at the MP, d = 9.56 mm against 5.5) demands nothing."""
    from mjfinger.fitting.anatomy import bone_demands_mm
    from mjfinger.model.mjcf_builder import BONE_RADII

    p = load_defaults()
    dem = bone_demands_mm(p)
    r_pip = max(BONE_RADII["proximal"], BONE_RADII["middle"])
    r_dip = max(BONE_RADII["middle"], BONE_RADII["distal"])
    assert dem["FDS.pip"] == pytest.approx((r_pip - p.si("excursion.FDS.pip_d")) * 1e3, abs=1e-6)
    assert dem["FDP.dip"] == pytest.approx((r_dip - p.si("excursion.FDP.dip_d")) * 1e3, abs=1e-6)
    assert dem["FDS.pip"] == pytest.approx(0.67, abs=0.01)
    assert dem["FDS.mp_flex"] == 0.0


def test_backtrack_is_how_far_the_straight_path_runs_back():
    """A straight PIP crossing at 0 deg from u = -10 to u = +10 mm runs distally
    (backtrack 0); from u = +5 back to u = -5 mm it runs 10 mm back toward the wrist."""
    from mjfinger.fitting import fit

    ev = fit.CrossingEvaluator("pip", np.array([0.0]), None)
    ev.evaluate((-0.010, 0.003), (0.010, 0.003))
    assert ev.backtrack() == 0.0
    ev.evaluate((0.005, 0.003), (-0.005, 0.003))
    assert ev.backtrack() == pytest.approx(0.010, abs=1e-12)


def test_join_bounds_follow_the_neighbouring_sites():
    """FDS's PIP crossing may start no more proximal than its MP flexion crossing ends
    (that site's u in the proximal phalanx, less the phalanx length: the PIP's centre);
    its MP flexion crossing may end no more distal than the PIP crossing starts, or, with
    the PIP crossing not yet fitted, than its envelope box allows. The MP join (between
    the two MP crossings) is free."""
    import math

    from mjfinger.fitting import fit, geometry
    from mjfinger.model.routing import AXIAL, Crossing

    p = load_defaults()
    L = {"pip": p.si("segment.proximal.length"), "dip": p.si("segment.middle.length")}
    mp = Crossing("FDS.mp_flex", P=(-0.005, -0.009), D=(0.015, -0.006), axial=AXIAL["FDS.mp_flex"])
    pip = Crossing("FDS.pip", P=(-0.007, -0.005), D=(0.006, -0.004), axial=AXIAL["FDS.pip"])
    assert fit._join_bounds("FDS.pip", {"FDS.mp_flex": mp}, L) == pytest.approx((0.015 - L["pip"], math.inf))
    lo, hi = fit._join_bounds("FDS.mp_flex", {"FDS.pip": pip}, L)
    assert lo == -math.inf and hi == pytest.approx(-0.007 + L["pip"])
    _, hi_box = fit._join_bounds("FDS.mp_flex", {}, L)
    assert hi_box == pytest.approx(geometry.ENVELOPE["pip"]["P"][0][1] + L["pip"])
    assert fit._join_bounds("FDS.mp_add", {"FDS.mp_flex": mp}, L) == (-math.inf, math.inf)


def test_tangent_points_match_a_copy_by_copy_loop():
    """The vectorised tangent points and segment samples against a plain loop over the
    sweep copies (each copy's path read from MuJoCo, rotated back by its angle with
    MuJoCo's own quaternion functions): the same points, in the same order, to 1e-15 m,
    for a crossing that wraps at some angles and not at others."""
    import mujoco

    from mjfinger.fitting import fit
    from mjfinger.model.routing import JOINT_AXES, Wrap

    angles = np.radians(np.linspace(-10, 100, 23))
    ev = fit.CrossingEvaluator("pip", angles, "proximal")
    ev.evaluate((-0.010, -0.002), (0.009, -0.003), Wrap("proximal", (0.0, 0.0), 0.004, (0.0, -0.006)))
    d, X = ev.data, ev.data.wrap_xpos.reshape(-1, 3)
    assert len({int(k) for k in d.ten_wrapnum[1 : len(angles) + 1]}) == 2  # wraps and straight copies both
    t = np.arange(1, 5) / 5
    prox, dist = [], []
    for i in range(1, len(angles) + 1):
        path = X[d.ten_wrapadr[i] : d.ten_wrapadr[i] + d.ten_wrapnum[i]]
        wraps = len(path) == 4
        pts = [path[1:3]] if wraps else []
        ends = [(path[0], path[1]), (path[2], path[3])] if wraps else [(path[0], path[1])]
        pts = np.vstack(pts + [a + t[:, None] * (b - a) for a, b in ends])
        q, R = np.zeros(4), np.zeros(9)
        mujoco.mju_axisAngle2Quat(q, np.array(JOINT_AXES["pip"]), -angles[i - 1])
        mujoco.mju_quat2Mat(R, q)
        prox.append(pts)
        dist.append(pts @ R.reshape(3, 3).T)
    got_p, got_d = ev.tangent_points(samples=4)
    np.testing.assert_allclose(got_p, np.vstack(prox), atol=1e-15)
    np.testing.assert_allclose(got_d, np.vstack(dist), atol=1e-15)
