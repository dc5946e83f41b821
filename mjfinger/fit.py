"""Fit the MJCF tendon routing to the excursion model, and report the fit error.

Each crossing (see mjfinger.routing) is fitted on its own, in MuJoCo itself: a small
model holds the proximal site, the wrapping cylinder and many copies of the distal
body frozen at the angles of a sweep, so one `mj_kinematics` + `mj_tendon` call
gives the crossing's length at every angle (and at +-delta for the moment arm).
The residuals are excursion and moment-arm errors against the analytic target
(eqs. 4a-4k, single-joint sweep), plus penalties that keep sites outside wrapping
cylinders (MuJoCo silently drops a wrap when a site is inside it). scipy's
least_squares with bounds (the soft-tissue envelope) and multiple random starts
finds the geometry.

Targets per crossing: the analytic excursion of that tendon with only that joint
moved, from the straight finger. Two cases are special:
- LU is fitted without eq. (4i)'s -E_FDP term (its own path); mjfinger.model adds
  -E_FDP back when `model.lu_origin = fdp` (the LU origin rides on FDP).
- EC/EI beyond MP follow min[...] of eqs. (4j)-(4k), a function of PIP *and* DIP
  that no sum of a PIP part and a DIP part reproduces. The hood crossings are fitted
  to the least-squares additive approximation: the PIP crossing's moment arm is the
  mean over the DIP range of the min's PIP arm, and likewise for DIP.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import sys
from collections.abc import Callable

import mujoco
import numpy as np
from scipy.optimize import least_squares

from mjfinger import JOINTS, TENDON_INDEX, TENDONS
from mjfinger.excursion import ExcursionModel, range_of_motion
from mjfinger.outdir import write_file_atomic
from mjfinger.params import ParameterSet
from mjfinger.routing import AXIAL, JOINT_AXES, PATHS, Crossing, Wrap, crossing_joint, crossing_names, plane_to_body

# Fit and check tolerances (mm), issue #3.
W_RMS_TOL_MM, W_MAX_TOL_MM, E_RMS_TOL_MM = 0.5, 1.0, 0.3
MIN_CLEARANCE_M = 1.0e-3  # sites at least this far outside a wrapping cylinder
FD_STEP_RAD = 1e-4

# Soft-tissue envelope [m]: (u, v) boxes for the proximal site P and distal site D of a
# crossing at each joint, relative to the joint centre; also bounds the cylinder centre.
# Within 15 mm of the bone axis at the MP (UI's 18.8 mm arm needs most of it), 10 mm at
# the PIP and 7 mm at the DIP, and at least 2 mm away from the joint along the bone.
ENVELOPE = {
    "mp_add": {"P": ((-0.030, -0.004), (-0.015, 0.015)), "D": ((-0.010, 0.010), (-0.015, 0.015))},
    "mp_flex": {"P": ((-0.015, -0.002), (-0.015, 0.015)), "D": ((0.002, 0.025), (-0.015, 0.015))},
    "pip": {"P": ((-0.020, -0.002), (-0.010, 0.010)), "D": ((0.002, 0.018), (-0.010, 0.010))},
    "dip": {"P": ((-0.015, -0.002), (-0.007, 0.007)), "D": ((0.002, 0.012), (-0.007, 0.007))},
}
CYL_CENTRE_BOX = ((-0.012, 0.012), (-0.014, 0.014))
CYL_RADIUS = (0.001, 0.015)

# Crossings that are Landsmeer I (eq. 1): exact with a cylinder on the joint axis.
LANDSMEER1 = {"TE.dip": "TE", "ES.pip": "ES", "EC.mp_flex": "EC", "EI.mp_flex": "EI", "RB.dip": "RB", "UB.dip": "UB"}


HARD_CROSSINGS = {"UI.mp_flex", "LU.mp_flex", "hood.pip", "hood.dip"}


@dataclasses.dataclass(frozen=True)
class Target:
    """Excursion E(phi) [m] and moment arm W(phi) [m/rad] of one crossing (angles phi
    [rad] (n,) -> (n,), (n,)); `arm`: W alone, where it is cheaper than with E."""

    name: str
    joint: str
    fn: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    arm: Callable[[np.ndarray], np.ndarray] | None = None

    def moment_arm(self, phi: np.ndarray) -> np.ndarray:
        return self.arm(phi) if self.arm is not None else self.fn(phi)[1]


def crossing_targets(params: ParameterSet, *, n_avg: int = 181) -> dict[str, Target]:
    """The analytic target of every crossing (see module docstring)."""
    em = ExcursionModel.from_params(params.with_overrides({"model.lu_origin": "fixed"}, origin="fit"))
    rom = range_of_motion(params)
    ti = TENDON_INDEX

    def sweep(tendon: str, joint: str):
        k = JOINTS.index(joint)

        def fn(phi):
            q = np.zeros((len(phi), 4))
            q[:, k] = phi
            E, W = em.evaluate(q)
            return E[:, ti[tendon]], W[:, ti[tendon], k]

        return fn

    def hood(joint: str):
        k = JOINTS.index(joint)
        other = "dip" if joint == "pip" else "pip"
        ko = JOINTS.index(other)
        grid = np.linspace(*rom[other], n_avg)

        def mean_arm(phi):
            q = np.zeros((len(phi) * n_avg, 4))
            q[:, k] = np.repeat(phi, n_avg)
            q[:, ko] = np.tile(grid, len(phi))
            W = em.moment_arms(q)[:, ti["EC"], k].reshape(len(phi), n_avg)
            return W.mean(axis=1)

        def fn(phi):
            # E(phi) = integral_0^phi of the mean arm (Gauss-Legendre, 24 nodes per point)
            x, w = np.polynomial.legendre.leggauss(24)
            nodes = 0.5 * (x[None, :] + 1) * phi[:, None]
            E = 0.5 * phi * (mean_arm(nodes.ravel()).reshape(nodes.shape) @ w)
            return E, mean_arm(phi)

        return fn, mean_arm

    out = {}
    for name in crossing_names():
        owner, joint = name.split(".")
        fn, arm = hood(joint) if owner == "hood" else (sweep(owner, joint), None)
        out[name] = Target(name, joint, fn, arm)
    return out


class CrossingEvaluator:
    """MuJoCo lengths of one crossing at many angles in one call (frozen copies)."""

    def __init__(self, joint: str, angles: np.ndarray, wrap_body: str | None):
        self.joint, self.angles, self.wrap_body = joint, np.asarray(angles, float), wrap_body
        all_angles = np.concatenate([[0.0], self.angles, self.angles - FD_STEP_RAD, self.angles + FD_STEP_RAD])
        self.all_angles = all_angles
        self.n = len(self.angles)
        axis = np.array(JOINT_AXES[joint])
        bodies, tendons = [], []
        prox_wrap = ""
        if wrap_body == "proximal":
            prox_wrap = f'<geom name="cyl" type="cylinder" size="0.005 0.003" zaxis="{axis[0]} {axis[1]} {axis[2]}"/><site name="side"/>'
        for i, a in enumerate(all_angles):
            quat = np.zeros(4)
            mujoco.mju_axisAngle2Quat(quat, axis, a)
            extra = ""
            if wrap_body == "distal":
                extra = f'<geom name="cyl{i}" type="cylinder" size="0.005 0.003" zaxis="{axis[0]} {axis[1]} {axis[2]}"/><site name="side{i}"/>'
            bodies.append(f'<body name="b{i}" quat="{quat[0]:.17g} {quat[1]:.17g} {quat[2]:.17g} {quat[3]:.17g}"><site name="D{i}"/>{extra}</body>')
            if wrap_body is None:
                mid = ""
            elif wrap_body == "proximal":
                mid = '<geom geom="cyl" sidesite="side"/>'
            else:
                mid = f'<geom geom="cyl{i}" sidesite="side{i}"/>'
            tendons.append(f'<spatial name="t{i}"><site site="P"/>{mid}<site site="D{i}"/></spatial>')
        xml = (
            '<mujoco><option><flag contact="disable"/></option><worldbody><body name="prox">'
            # a joint (held at 0) so MuJoCo recomputes the frames: static bodies are cached
            '<joint name="hold" type="slide"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/><site name="P"/>'
            + prox_wrap + "".join(bodies) + "</body></worldbody><tendon>" + "".join(tendons) + "</tendon></mujoco>"
        )
        self.model = mujoco.MjModel.from_xml_string(xml)
        m = self.model
        # Sites/geoms compiled at their body origin are flagged 'sameframe' and then
        # ignore site_pos/geom_pos; the fit moves them, so clear the flags.
        m.site_sameframe[:] = 0
        m.geom_sameframe[:] = 0
        self.data = mujoco.MjData(m)
        # per copy, the rotation from the proximal frame into its distal body's (by -angle)
        self._back = np.zeros((len(all_angles), 3, 3))
        for i, a in enumerate(all_angles):
            q, R = np.zeros(4), np.zeros(9)
            mujoco.mju_axisAngle2Quat(q, axis, -a)
            mujoco.mju_quat2Mat(R, q)
            self._back[i] = R.reshape(3, 3)
        sid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n)
        gid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n)
        self.P = sid("P")
        count = len(all_angles)
        self.D = np.array([sid(f"D{i}") for i in range(count)])
        if wrap_body == "proximal":
            self.cyl, self.side = np.array([gid("cyl")]), np.array([sid("side")])
        elif wrap_body == "distal":
            self.cyl = np.array([gid(f"cyl{i}") for i in range(count)])
            self.side = np.array([sid(f"side{i}") for i in range(count)])

    def _pos(self, uv) -> np.ndarray:
        return plane_to_body(self.joint, tuple(uv), 0.0, np.zeros(3))

    def evaluate(self, P, D, wrap: Wrap | None = None):
        """Returns E [m] (n,), W [m/rad] (n,) and the smallest site-to-cylinder-axis
        clearance minus the radius [m] over all angles (inf without a wrap)."""
        m, d = self.model, self.data
        m.site_pos[self.P] = self._pos(P)
        m.site_pos[self.D] = self._pos(D)
        clearance = np.inf
        if wrap is not None:
            m.geom_pos[self.cyl] = self._pos(wrap.center)
            m.geom_size[self.cyl, 0] = wrap.radius
            m.site_pos[self.side] = self._pos(wrap.side)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_tendon(m, d)
        L = d.ten_length
        n = self.n
        E = -(L[1 : n + 1] - L[0])
        W = -(L[2 * n + 1 :] - L[n + 1 : 2 * n + 1]) / (2 * FD_STEP_RAD)
        if wrap is not None:
            axis = np.array(JOINT_AXES[self.joint])
            gx = d.geom_xpos[self.cyl]
            for pts in (d.site_xpos[[self.P]], d.site_xpos[self.D]):
                rel = pts - gx
                planar = rel - np.outer(rel @ axis, axis)
                clearance = min(clearance, float(np.min(np.linalg.norm(planar, axis=1))) - wrap.radius)
        return E, W, clearance

    def forced_wrap_miss(self) -> float:
        """After `evaluate` with a wrap: how far [m] the straight segment P-D misses the
        cylinder at the sweep angles where MuJoCo wraps anyway (its side site lies beyond
        the cylinder from the segment); 0 where no wrap is forced. OpenSim's
        quadrant-restricted cylinder wraps only a segment that meets it
        (mjfinger.opensim_export), so there the two paths differ."""
        d, n = self.data, self.n
        axis = np.array(JOINT_AXES[self.joint])
        flat = lambda x: x - np.multiply.outer(x @ axis, axis)  # onto the plane square to the joint axis
        copies = np.arange(1, n + 1)
        i = copies[d.ten_wrapnum[copies] == 4]  # the copies that wrap
        if not len(i):
            return 0.0
        k = i if len(self.cyl) > 1 else np.zeros_like(i)
        p, q, c = flat(d.site_xpos[self.P]), flat(d.site_xpos[self.D[i]]), flat(d.geom_xpos[self.cyl[k]])
        seg = q - p
        length = np.linalg.norm(seg, axis=1)
        u = seg / np.maximum(length, 1e-12)[:, None]
        t = np.clip(np.einsum("ij,ij->i", c - p, u), 0.0, length)  # the segment's point nearest the axis
        miss = np.linalg.norm(p + t[:, None] * u - c, axis=1) - self.model.geom_size[self.cyl[k], 0]
        return float(max(0.0, miss.max()))

    def backtrack(self) -> float:
        """After `evaluate`: how far [m] the path at 0 deg (the straight finger) steps back
        along the bone (-x) from the furthest point it has reached; 0 for a path that runs
        distally throughout."""
        from mjfinger.anatomy import retreat

        d = self.data
        return retreat(d.wrap_xpos.reshape(-1, 3)[d.ten_wrapadr[0] : d.ten_wrapadr[0] + d.ten_wrapnum[0], 0])

    def tangent_points(self, samples: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """After `evaluate`: the wrap tangent points of the sweep angles in the proximal
        body's frame (joint centre at the origin) (K, 3), and the same points in the
        distal body's frame at their angle (K, 3); empty where the path does not wrap.
        samples > 0 adds that many evenly spaced interior points of each straight segment
        of the path (site to tangent point, tangent point to site, or site to site), so
        that a segment through a bone is seen, not only its ends."""
        d, n = self.data, self.n
        X = d.wrap_xpos.reshape(-1, 3)
        copy = np.arange(1, n + 1)  # the sweep copies (not the finite-difference ones)
        adr, wraps = d.ten_wrapadr[copy], d.ten_wrapnum[copy] == 4
        t = np.arange(1, samples + 1) / (samples + 1)
        aw, an = adr[wraps], adr[~wraps]
        # per copy, in this order: the two tangent points, then each segment's samples
        parts = [(copy[wraps], [X[aw + 1], X[aw + 2]])]
        if samples:
            between = lambda a, b: [X[a] + tk * (X[b] - X[a]) for tk in t]
            parts += [(copy[wraps], between(aw, aw + 1) + between(aw + 2, aw + 3)), (copy[~wraps], between(an, an + 1))]
        pts = np.concatenate([np.stack(p, axis=1).reshape(-1, 3) for c, p in parts if len(c)] or [np.zeros((0, 3))])
        of = np.concatenate([np.repeat(c, len(p)) for c, p in parts if len(c)] or [np.zeros(0, dtype=int)])
        order = np.argsort(of, kind="stable")
        pts, of = pts[order], of[order]
        return pts, np.einsum("nij,nj->ni", self._back[of], pts)


SEGMENT_SAMPLES = 4  # interior points per straight path segment the anatomical fit keeps out of the bones
BONE_CLEARANCE_M = 0.5e-3  # path points (other than a tendon's ends) at least this far outside a bone
# Crossings whose Table-2 target cannot be met inside the envelope: UI's MP arm is 18.8 mm
# at 0 deg (models/README.md); they keep the wide boxes of ENVELOPE.
ENVELOPE_EXEMPT = {"UI.mp_flex"}


@dataclasses.dataclass(frozen=True)
class JointAnatomy:
    """The bones and the soft-tissue envelope on each side of a joint, in joint-centred
    body coordinates (x along the bone): bone = (x0, x1, radius) [m], envelope radius [m].
    The two MP hinges sit in separate bodies, so the mp_link side of an MP crossing also
    meets a bone that turns with the other MP hinge: `*_moving` are that bone's capsules
    (end point, end point, radius) over the other hinge's range of motion.
    `*_envelope_caps`: the envelope capsule of each side, one per pose of the other MP
    hinge (one capsule where nothing else moves): the soft tissue is their union, as in
    mjfinger.anatomy's check."""

    prox_bone: tuple[float, float, float]
    dist_bone: tuple[float, float, float]
    prox_envelope: float
    dist_envelope: float
    prox_moving: tuple = ()
    dist_moving: tuple = ()
    prox_envelope_caps: tuple = ()
    dist_envelope_caps: tuple = ()


def joint_anatomy(params: ParameterSet) -> dict[str, JointAnatomy]:
    """Per joint, from the segment lengths, the model's bone capsules (mjcf_builder) and
    anatomy.envelope_radius_mm."""
    from mjfinger.mjcf_builder import BONE_RADII, bone_extent

    L = {s: params.si(f"segment.{s}.length") for s in ("metacarpal", "proximal", "middle", "distal")}
    env = {s: params.si(f"anatomy.envelope_radius_mm.{s}") for s in L}
    meta, prox, mid, dist = ((*bone_extent(s, L[s]), BONE_RADII[s]) for s in L)
    back = lambda b, length: (b[0] - length, b[1] - length, b[2])  # a distal-side bone seen from its far joint
    ends = lambda b, d: (b[0] * d, b[1] * d, b[2])
    # in mp_link: the proximal phalanx turned by MP flexion (x -> (cos, 0, -sin)), and the
    # metacarpal seen turned by the MP ab/adduction about -z (x -> (cos, sin, 0))
    flexed = tuple(ends(prox, np.array([math.cos(a), 0.0, -math.sin(a)]))
                   for a in np.linspace(*params.si("range_deg.mp_flex"), 7))
    adducted = tuple(ends(meta, np.array([math.cos(a), math.sin(a), 0.0]))
                     for a in np.linspace(*params.si("range_deg.mp_add"), 7))
    o = np.zeros(3)
    cap = lambda direction, length, R: (o, direction * length, R)  # a segment's envelope from its joint
    x = np.array([1.0, 0.0, 0.0])
    meta_env = cap(-x, L["metacarpal"], env["metacarpal"])
    prox_env = cap(x, L["proximal"], env["proximal"])
    flexed_env = tuple(cap(np.array([math.cos(a), 0.0, -math.sin(a)]), L["proximal"], env["proximal"])
                       for a in np.linspace(*params.si("range_deg.mp_flex"), 7))
    adducted_env = tuple(cap(-np.array([math.cos(a), math.sin(a), 0.0]), L["metacarpal"], env["metacarpal"])
                         for a in np.linspace(*params.si("range_deg.mp_add"), 7))
    return {
        "mp_add": JointAnatomy(meta, prox, env["metacarpal"], env["proximal"], dist_moving=flexed,
                               prox_envelope_caps=(meta_env,), dist_envelope_caps=flexed_env),
        "mp_flex": JointAnatomy(meta, prox, env["metacarpal"], env["proximal"], prox_moving=adducted,
                                prox_envelope_caps=adducted_env, dist_envelope_caps=(prox_env,)),
        "pip": JointAnatomy(back(prox, L["proximal"]), mid, env["proximal"], env["middle"],
                            prox_envelope_caps=(cap(-x, L["proximal"], env["proximal"]),),
                            dist_envelope_caps=(cap(x, L["middle"], env["middle"]),)),
        "dip": JointAnatomy(back(mid, L["middle"]), dist, env["middle"], env["distal"],
                            prox_envelope_caps=(cap(-x, L["middle"], env["middle"]),),
                            dist_envelope_caps=(cap(x, L["distal"], env["distal"]),)),
    }


def _envelope_excess(tp: np.ndarray, td: np.ndarray, anatomy: JointAnatomy) -> float:
    """How far [m] the worst of points tp (proximal frame) / td (the same points in the
    distal frame at their angle) lies outside the union of the two sides' envelope
    capsules, at the worst pose of the other MP hinge."""
    from mjfinger.anatomy import capsule_distance

    poses = itertools.product(anatomy.prox_envelope_caps, anatomy.dist_envelope_caps)  # one side moves, at most
    return float(max(np.max(np.minimum(capsule_distance(tp, *a), capsule_distance(td, *b))) for a, b in poses))


def _capsule_depth(points: np.ndarray, capsule) -> np.ndarray:
    """How far [m] (N,) points (N, 3) lie inside a capsule (end point (3,), end point (3,),
    radius), plus the clearance (<= 0: clear of it)."""
    from mjfinger.anatomy import capsule_distance

    return BONE_CLEARANCE_M - capsule_distance(points, *capsule)


def _bone_depth(points: np.ndarray, bone: tuple[float, float, float]) -> np.ndarray:
    """_capsule_depth of a bone x0..x1 along x, radius r, in joint-centred body coordinates."""
    x0, x1, r = bone
    return _capsule_depth(points, (np.array([x0, 0.0, 0.0]), np.array([x1, 0.0, 0.0]), r))


def _depth(points: np.ndarray, bone, moving) -> float:
    """The deepest of points inside the side's bone or any of its moving capsules [m]."""
    if not len(points):
        return 0.0
    return float(max([np.max(_bone_depth(points, bone))] + [np.max(_capsule_depth(points, c)) for c in moving]))


def _side_point(center, radius, psi):
    return (center[0] + (radius + 0.002) * math.cos(psi), center[1] + (radius + 0.002) * math.sin(psi))


def fit_angles(joint: str, rom: dict[str, tuple[float, float]], n: int = 49) -> np.ndarray:
    """Sweep angles [rad]: the range of motion plus 1 degree each side."""
    lo, hi = rom[joint]
    return np.linspace(lo - math.radians(1), hi + math.radians(1), n)


@dataclasses.dataclass
class FitResult:
    crossing: Crossing
    w_rms_mm: float
    w_max_mm: float
    e_rms_mm: float
    e_max_mm: float
    starts: int


def _metrics(E, W, E_t, W_t):
    return (float(np.sqrt(np.mean((W - W_t) ** 2)) * 1e3), float(np.max(np.abs(W - W_t)) * 1e3),
            float(np.sqrt(np.mean((E - E_t) ** 2)) * 1e3), float(np.max(np.abs(E - E_t)) * 1e3))


def landsmeer1_crossing(name: str, radius: float, axial: float) -> Crossing:
    """Exact Landsmeer I geometry: cylinder of radius r on the joint axis, dorsal
    sites low enough (v = 0.6 r) that the tendon stays wrapped into hyperextension,
    and at least 2 mm outside the cylinder."""
    h = 0.6 * radius
    s = max(0.004, math.sqrt((radius + 0.002) ** 2 - h * h))
    return Crossing(name, P=(-s, h), D=(s, h), axial=axial,
                    wrap=Wrap("proximal", (0.0, 0.0), radius, (0.0, radius + 0.002)),
                    note=f"Landsmeer I: cylinder r = {radius * 1e3:.3f} mm on the joint axis (exact)")


def fit_crossing(name: str, target: Target, rom, *, rng: np.random.Generator, starts: int = 40,
                 log: Callable[[str], None] = lambda s: None, anatomy: JointAnatomy | None = None,
                 previous: Crossing | None = None, bone_demand: float = 0.0,
                 u_bounds: tuple[float, float] = (-math.inf, math.inf)) -> FitResult:
    """Least-squares routing of one crossing against its target, multi-start (the first
    start from `previous` when given). With `anatomy`, the sites stay inside the
    soft-tissue envelope (their bounds) and every path point outside the bones and
    inside the envelope (penalties), except for the ENVELOPE_EXEMPT crossings. A crossing
    whose Table 2 arm clears the bones keeps BONE_CLEARANCE_M off them; one whose arm does
    not (bone_demand [m] > 0, mjfinger.anatomy.bone_demands_mm) may lie as deep in a bone
    as that arm puts a path parallel to it, no deeper (as a site may reach the envelope's
    surface, no further). With anatomy the path also runs distally: its points in the
    straight finger keep their order along the bone (a penalty on any step back), and
    u_bounds [m] - (lowest u of P, highest u of D), from the neighbouring crossings of
    its tendons (`_join_bounds`) - keep the joins from running back."""
    joint = target.joint
    angles = fit_angles(joint, rom)
    E_t, W_t = target.fn(angles)
    env = ENVELOPE[joint]
    lo_b = [env["P"][0][0], env["P"][1][0], env["D"][0][0], env["D"][1][0]]
    hi_b = [env["P"][0][1], env["P"][1][1], env["D"][0][1], env["D"][1][1]]
    axial = AXIAL[name]
    body_pt = lambda uv: plane_to_body(joint, tuple(uv), axial, np.zeros(3))
    use_anatomy = anatomy is not None and name not in ENVELOPE_EXEMPT
    # _depth counts the clearance in: a depth of (clearance + demand) is the demand itself
    allowed_depth = bone_demand + BONE_CLEARANCE_M if bone_demand > 0 else 0.0
    if use_anatomy:
        for i, R in ((1, anatomy.prox_envelope), (3, anatomy.dist_envelope)):  # v of P, of D
            vmax = math.sqrt(max(R * R - axial * axial, 1e-8))
            lo_b[i], hi_b[i] = max(lo_b[i], -vmax), min(hi_b[i], vmax)
            # a flexor's sites palmar of the bone axis, an extensor's dorsal (v = dorsal in a
            # flexion plane): a route may not start or end on the far side of the bone and
            # reach its side by wrapping (which OpenSim wraps the other way, models/README.md)
            if joint != "mp_add" and np.all(W_t > 0):
                hi_b[i] = min(hi_b[i], 0.0)
            elif joint != "mp_add" and np.all(W_t < 0):
                lo_b[i] = max(lo_b[i], 0.0)
        lo_b[0] = min(max(lo_b[0], u_bounds[0]), hi_b[0] - 1e-4)  # a join within reach of the box
        hi_b[2] = max(min(hi_b[2], u_bounds[1]), lo_b[2] + 1e-4)
    best: tuple[float, Crossing] | None = None
    evaluators = {b: CrossingEvaluator(joint, angles, b) for b in (None, "proximal", "distal")}
    sigma_e, sigma_w = 0.05e-3, 0.1e-3

    def unpack(x, wrap_body, psi):
        P, D = (x[0], x[1]), (x[2], x[3])
        wrap = None
        if wrap_body is not None:
            c, r = (x[4], x[5]), x[6]
            wrap = Wrap(wrap_body, c, r, _side_point(c, r, psi))
        return P, D, wrap

    def anatomy_penalties(P, D, ev) -> list[float]:
        """Bone depth of the sites, and of the tangent points and the straight segments'
        interior points; envelope excess of those points (the sites' is in their bounds);
        and the miss of a wrap MuJoCo forces (CrossingEvaluator.forced_wrap_miss)
        [1e-5 m units]."""
        if not use_anatomy:
            return [0.0] * 5
        p_site, d_site = body_pt(P)[None], body_pt(D)[None]
        site_depth = max(_depth(p_site, anatomy.prox_bone, anatomy.prox_moving),
                         _depth(d_site, anatomy.dist_bone, anatomy.dist_moving))
        tp, td = ev.tangent_points(samples=SEGMENT_SAMPLES)
        tan_depth = tan_out = 0.0
        if len(tp):
            shift = np.array([0.0, axial, 0.0]) if joint != "mp_add" else np.array([0.0, 0.0, axial])
            tp, td = tp + shift, td + shift  # the plane evaluator has no axial offset
            tan_depth = max(_depth(tp, anatomy.prox_bone, anatomy.prox_moving),
                            _depth(td, anatomy.dist_bone, anatomy.dist_moving))
            tan_out = _envelope_excess(tp, td, anatomy)
        forced = ev.forced_wrap_miss() if ev.wrap_body is not None else 0.0  # a wrap OpenSim would not make
        return [max(0.0, site_depth - allowed_depth) / 1e-5, max(0.0, tan_depth - allowed_depth) / 1e-5,
                max(0.0, tan_out) / 1e-5, forced / 1e-5, ev.backtrack() / 1e-5]

    def residuals(x, wrap_body, psi):
        P, D, wrap = unpack(x, wrap_body, psi)
        ev = evaluators[wrap_body]
        E, W, clr = ev.evaluate(P, D, wrap)
        pen = [max(0.0, MIN_CLEARANCE_M - clr) / 1e-5] if wrap is not None else [0.0]
        return np.concatenate([(E - E_t) / sigma_e, (W - W_t) / sigma_w, pen, anatomy_penalties(P, D, ev)])

    w0 = float(W_t[np.argmin(np.abs(angles))])
    tried = 0
    for k in range(starts + (previous is not None)):
        warm = previous is not None and k == 0
        wrap_body = None if k < max(4, starts // 8) else ("proximal" if k % 2 else "distal")
        v0 = float(np.clip(-w0, -0.012, 0.012))
        x0 = [rng.uniform(env["P"][0][0], -0.002), v0 + rng.normal(0, 0.002),
              rng.uniform(0.002, env["D"][0][1]), v0 + rng.normal(0, 0.002)]
        if warm:
            wrap_body = previous.wrap.body if previous.wrap else None
            x0 = [*previous.P, *previous.D]
        lo, hi = list(lo_b), list(hi_b)
        psi = 0.0
        if wrap_body is not None:
            r = rng.uniform(0.002, 0.010)
            c = (rng.uniform(-0.006, 0.006), rng.uniform(-0.010, 0.010))
            if warm:
                c, r = previous.wrap.center, previous.wrap.radius
            x0 += [c[0], c[1], r]
            lo += [CYL_CENTRE_BOX[0][0], CYL_CENTRE_BOX[1][0], CYL_RADIUS[0]]
            hi += [CYL_CENTRE_BOX[0][1], CYL_CENTRE_BOX[1][1], CYL_RADIUS[1]]
            psi = math.atan2(-np.sign(w0) or 1.0, 0.0) + rng.normal(0, 0.6)
            if warm:
                sx, sy = previous.wrap.side[0] - c[0], previous.wrap.side[1] - c[1]
                psi = math.atan2(sy, sx)
        x0 = np.clip(x0, np.array(lo) + 1e-6, np.array(hi) - 1e-6)
        try:
            sol = least_squares(residuals, x0, args=(wrap_body, psi), bounds=(lo, hi), x_scale=1e-3,
                                diff_step=1e-4, max_nfev=400)
        except Exception as exc:  # a degenerate start (e.g. MuJoCo wrap failure): skip it
            log(f"  {name}: start {k} failed ({exc})")
            continue
        tried += 1
        P, D, wrap = unpack(sol.x, wrap_body, psi)
        if wrap is not None:  # re-place the side site at the middle of the side used
            wrap = Wrap(wrap.body, wrap.center, wrap.radius, _side_point(wrap.center, wrap.radius, psi))
        cost = float(np.sum(residuals(sol.x, wrap_body, psi) ** 2))
        cand = Crossing(name, P=P, D=D, axial=AXIAL[name], wrap=wrap)
        if best is None or cost < best[0]:
            best = (cost, cand)
    assert best is not None, f"no start converged for {name}"
    c = best[1]
    wrap_body = c.wrap.body if c.wrap else None
    E, W, _ = evaluators[wrap_body].evaluate(c.P, c.D, c.wrap)
    wr, wm, er, em = _metrics(E, W, E_t, W_t)
    c.note = ("straight segment" if c.wrap is None else f"wrap on a cylinder carried by the {c.wrap.body} body") + \
        f"; fit: W rms {wr:.3f} / max {wm:.3f} mm, E rms {er:.3f} mm"
    log(f"  {name:12s} {c.note}")
    return FitResult(c, wr, wm, er, em, tried)


def fit_all(params: ParameterSet, *, seed: int = 0, starts: int = 40, log: Callable[[str], None] = print,
            only: list[str] | None = None, previous: dict[str, Crossing] | None = None,
            anatomical: bool = False) -> dict[str, Crossing]:
    """Fit every crossing (or only those named, keeping `previous` for the rest);
    returns the routing (name -> Crossing). anatomical: keep the routes inside the
    soft-tissue envelope and outside the bones (`joint_anatomy`), each crossing's first
    start from `previous` (`mjfinger fit-tendons` does, as the committed models were)."""
    rng = np.random.default_rng(seed)
    rom = range_of_motion(params)
    targets = crossing_targets(params)
    em = ExcursionModel.from_params(params)
    r = {c: params.si(f"excursion.{t}.{'dip' if c.endswith('dip') else 'pip' if c.endswith('pip') else 'mp'}_r")
         for c, t in LANDSMEER1.items() if c not in ("RB.dip", "UB.dip")}
    r["RB.dip"] = em.beta_RB * params.si("excursion.TE.dip_r")
    r["UB.dip"] = em.beta_UB * params.si("excursion.TE.dip_r")
    anatomy = joint_anatomy(params) if anatomical else None
    bone_demand: dict[str, float] = {}
    if anatomical:
        from mjfinger.anatomy import bone_demands_mm

        bone_demand = {c: v * 1e-3 for c, v in bone_demands_mm(params).items()}
    routing: dict[str, Crossing] = {}
    lengths = {j: params.si(f"segment.{s}.length") for j, s in (("pip", "proximal"), ("dip", "middle"))}
    for name in crossing_names():
        if only is not None and name not in only and previous is not None and name in previous:
            routing[name] = previous[name]
        elif name in LANDSMEER1:
            routing[name] = landsmeer1_crossing(name, r[name], AXIAL[name])
            log(f"  {name:12s} {routing[name].note}")
        else:
            # UI's MP arm changes sign (18.8 -> -6.9 mm over 0-90 deg): many local minima
            n = starts * 4 if name in HARD_CROSSINGS else starts
            warm = (previous or {}).get(name) if anatomical else None  # the routing as it stands: the first start
            routing[name] = fit_crossing(name, targets[name], rom, rng=rng, starts=n, log=log,
                                         anatomy=anatomy[crossing_joint(name)] if anatomy else None,
                                         previous=warm, bone_demand=bone_demand.get(name, 0.0),
                                         u_bounds=_join_bounds(name, routing, lengths)).crossing  # used with anatomy
    return routing


def _join_bounds(name: str, final: dict[str, Crossing], lengths: dict[str, float]) -> tuple[float, float]:
    """(lowest u of P, highest u of D) [m] for crossing `name` such that, in the straight
    finger, no tendon path through it steps back along the bone where it joins its
    neighbours: P no more proximal than the previous crossing's D, D no more distal than
    the next crossing's P. A neighbour already in `final` (fitted, or kept) gives its site;
    one not yet fitted gives its envelope box's end (ENVELOPE), so that it can still join.
    lengths: segment length [m] before each flexion joint beyond the MP (the u offset
    between the two joints' centres in the shared body).
    The join of the two MP crossings (in the MP link) is left free: Table 2's nearly
    constant ab/adduction arm puts the ab/adduction crossing's end near the joint plane
    (an end s proximal of it gives an arm slope of at least s per radian), while the
    flexion crossing starts >= 2 mm proximal (ENVELOPE; 9.5 mm for EC's Landsmeer I
    trochlea of 8.3 mm) - the two-hinge decomposition's own step back (models/README.md)."""
    offset = lambda joint: lengths.get(joint, 0.0)  # the joint centre's x in its proximal body
    lo, hi = -math.inf, math.inf
    joint = crossing_joint(name)
    for path in PATHS.values():
        if name not in path:
            continue
        i = path.index(name)
        if i > 0 and joint != "mp_flex":
            prev = path[i - 1]
            d_u = final[prev].D[0] if prev in final else ENVELOPE[crossing_joint(prev)]["D"][0][0]
            lo = max(lo, d_u - offset(joint))
        if i + 1 < len(path) and joint != "mp_add":
            nxt = path[i + 1]
            p_u = final[nxt].P[0] if nxt in final else ENVELOPE[crossing_joint(nxt)]["P"][0][1]
            hi = min(hi, p_u + offset(crossing_joint(nxt)))
    return lo, hi


def progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# ----------------------------------------------------------------------------
# Fit report (`mjfinger fit-tendons --check`)
# ----------------------------------------------------------------------------
def check_grids(params: ParameterSet, *, sweep_step_deg: float = 0.25, grid_n: int = 7):
    """Postures [rad] of the check: single-joint sweeps (dict joint -> (T, 4)) and a
    grid_n^4 grid over the whole range of motion (T, 4)."""
    rom = range_of_motion(params)
    sweeps = {}
    for k, j in enumerate(JOINTS):
        lo, hi = rom[j]
        n = int(round(math.degrees(hi - lo) / sweep_step_deg)) + 1
        q = np.zeros((n, 4))
        q[:, k] = np.linspace(lo, hi, n)
        sweeps[j] = q
    axes = [np.linspace(*rom[j], grid_n) for j in JOINTS]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)
    return sweeps, grid


def _errors(dw: np.ndarray, de: np.ndarray) -> dict:
    """RMS / max of moment-arm errors dw [m/rad] and excursion errors de [m], in mm, and
    whether they are within the general tolerance."""
    dw, de = dw * 1e3, de * 1e3
    e = {"W_rms_mm": float(np.sqrt(np.mean(dw**2))), "W_max_mm": float(np.max(np.abs(dw))),
         "E_rms_mm": float(np.sqrt(np.mean(de**2))), "E_max_mm": float(np.max(np.abs(de)))}
    e["within_tolerance"] = bool(e["W_rms_mm"] <= W_RMS_TOL_MM and e["W_max_mm"] <= W_MAX_TOL_MM
                                 and e["E_rms_mm"] <= E_RMS_TOL_MM)
    return e


def _hood_additive(params: ParameterSet, sweeps: dict, grid: np.ndarray) -> dict:
    """The additive reading the hood crossings are fitted to (crossing_targets' hood
    targets), at the check's postures: per joint (pip, dip), E [m] and W [m/rad] on that
    joint's sweep (T,), and W on the grid (G,). E is the arm integrated from 0 by the
    trapezoid rule on the sweep's own 0.25 deg steps (error ~1e-8 m against the 0.3 mm
    tolerance; the targets' own quadrature is too slow for a 2 s check)."""
    targets = crossing_targets(params)
    out = {}
    for j in ("pip", "dip"):
        k = JOINTS.index(j)
        arm = targets[f"hood.{j}"].moment_arm
        phi = sweeps[j][:, k]
        mesh = np.union1d(phi, [0.0])  # from the straight finger, where E = 0
        Wm = arm(mesh)
        E_mesh = np.concatenate([[0.0], np.cumsum(0.5 * (Wm[1:] + Wm[:-1]) * np.diff(mesh))])
        E_mesh -= E_mesh[np.searchsorted(mesh, 0.0)]
        values, where = np.unique(grid[:, k], return_inverse=True)
        out[j] = (np.interp(phi, mesh, E_mesh), np.interp(phi, mesh, Wm), arm(values)[where])
    return out


def fit_report(params: ParameterSet, source: str = "mujoco") -> dict:
    """Per tendon and joint: RMS/max excursion error (single-joint sweeps) and RMS/max
    moment-arm error (sweeps and the 4-D grid together), in mm, MJCF vs eqs. (4a)-(4k).
    Pairs where the analytic arm is zero everywhere and the model's too are omitted."""
    from mjfinger.model import Finger

    lu_origin = params.value("model.lu_origin")
    em = ExcursionModel.from_params(params)
    finger = Finger.load(source)
    sweeps, grid = check_grids(params)
    hood = _hood_additive(params, sweeps, grid)
    E_grid_mj, W_grid_mj = finger.excursions_and_moment_arms(grid, lu_origin=lu_origin)
    W_grid_an = em.moment_arms(grid)
    report: dict = {"source": source, "units": "mm (moment arms mm/rad)",
                    "tolerance": {"W_rms_mm": W_RMS_TOL_MM, "W_max_mm": W_MAX_TOL_MM, "E_rms_mm": E_RMS_TOL_MM},
                    "grid": {"sweep_step_deg": 0.25, "grid_points_per_joint": 7}, "pairs": {}}
    for k, j in enumerate(JOINTS):
        q = sweeps[j]
        E_mj, W_mj = finger.excursions_and_moment_arms(q, lu_origin=lu_origin)
        E_an, W_an = em.evaluate(q)
        for i, t in enumerate(TENDONS):
            w_an = np.concatenate([W_an[:, i, k], W_grid_an[:, i, k]])
            w_mj = np.concatenate([W_mj[:, i, k], W_grid_mj[:, i, k]])
            if np.all(w_an == 0) and np.all(np.abs(w_mj) < 1e-9):
                continue
            entry = _errors(w_mj - w_an, E_mj[:, i] - E_an[:, i])
            if f"{t}.{j}" in HOOD_PAIRS:
                # held to the general tolerance against the additive reading its path is
                # fitted to; that reading's own error against eqs. (4j)-(4k) is reported beside
                E_add, W_add, W_add_grid = hood[j]
                w_add = np.concatenate([W_add, W_add_grid])
                entry["vs_additive"] = _errors(w_mj - w_add, E_mj[:, i] - E_add)
                entry["additive_reading"] = _errors(w_add - w_an, E_add - E_an[:, i])
                entry["within_tolerance"] = entry["vs_additive"]["within_tolerance"]
            report["pairs"][f"{t}.{j}"] = entry
    report["all_within_tolerance"] = all(e["within_tolerance"] for e in report["pairs"].values())
    return report


# Tendon-joint pairs that no additive path can reproduce: the min of eqs. (4j)-(4k)
# couples PIP and DIP, and its DIP arm jumps between 0 and -r_TE = -1.88 mm, so no
# smooth path gets the max error below ~0.94 mm. Their paths are fitted to the additive
# reading (crossing_targets) and held to the general tolerance against it (`vs_additive`
# of their entry); their error against the min is reported, beside that reading's own
# (`additive_reading`: what a path that met it exactly would show).
HOOD_PAIRS = {"EC.pip", "EC.dip", "EI.pip", "EI.dip"}


def verdict(report: dict) -> dict:
    """Pass/fail of a fit report: every pair within the general tolerance (the hood pairs
    against the additive reading)."""
    failing = [pair for pair, e in report["pairs"].items() if not e["within_tolerance"]]
    return {"pass": not failing, "failing": failing, "hood_pairs": sorted(HOOD_PAIRS),
            "hood_tolerance": "the general tolerance against the additive reading (vs_additive); "
                              "additive_reading = that reading against eqs. (4j)-(4k)"}


def fixed_coefficients(params: ParameterSet, *, grid_n: int = 9) -> dict[str, dict[str, float]]:
    """Constant moment arms: for each tendon and joint, the constant w that fits the
    paper's moment arm W(q) best in the least-squares sense over a grid_n^4 grid of
    the range of motion, i.e. the mean of W over the grid (for Landsmeer I, exactly -r;
    compare eqs. 6-7, which average over 0-100 deg of one joint). Returns MuJoCo
    fixed-tendon coefficients, dL/dq = -w [m/rad]. LU's coefficients are its own
    path's (eq. 4i without -E_FDP), as for the spatial model."""
    em = ExcursionModel.from_params(params.with_overrides({"model.lu_origin": "fixed"}, origin="fixed fit"))
    rom = range_of_motion(params)
    axes = [np.linspace(*rom[j], grid_n) for j in JOINTS]
    q = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)
    w = em.moment_arms(q).mean(axis=0)  # (11, 4)
    return {t: {j: float(-w[i, k]) for k, j in enumerate(JOINTS)} for i, t in enumerate(TENDONS)}


def _model_outputs():
    from mjfinger.model import FINGERPRINT_FILE, MODEL_FILES
    from mjfinger.routing import ROUTING_FILE

    return [ROUTING_FILE, MODEL_FILES["mujoco"], MODEL_FILES["fixed"], FINGERPRINT_FILE]


def _measured_outputs():
    from mjfinger.model import FINGERPRINT_FILE, MODEL_FILES
    from mjfinger.routing import ROUTING_MEASURED_FILE

    return [ROUTING_MEASURED_FILE, MODEL_FILES["mujoco_measured"], FINGERPRINT_FILE]


MODEL_OUTPUTS = _model_outputs()
MEASURED_OUTPUTS = _measured_outputs()


def write_models(params: ParameterSet, routing: dict[str, Crossing], report: dict | None = None, *,
                 measured: bool = False) -> list[str]:
    """Write models/routing.json, models/index_finger.xml and models/index_finger_fixed.xml;
    measured: models/routing_measured.json and models/index_finger_measured.xml (the routes
    fitted to model.moment_arm_data = measured; no fixed variant)."""
    from mjfinger.mjcf_builder import build_finger_xml
    from mjfinger.model import MODEL_FILES
    from mjfinger.routing import ROUTING_MEASURED_FILE, save_routing

    if measured:
        save_routing(routing, report or {}, ROUTING_MEASURED_FILE)
        write_file_atomic(MODEL_FILES["mujoco_measured"], build_finger_xml(params, routing, tendon_kind="spatial",
                                                                   model_name="index_finger_measured"))
    else:
        save_routing(routing, report or {})  # report: the fit error of the previous write (see cmd_fit_tendons)
        write_file_atomic(MODEL_FILES["mujoco"], build_finger_xml(params, routing, tendon_kind="spatial"))
        write_file_atomic(MODEL_FILES["fixed"], build_finger_xml(params, routing, tendon_kind="fixed",
                                                         fixed_coef=fixed_coefficients(params), model_name="index_finger_fixed"))
    from mjfinger.model import FINGERPRINT_FILE, write_fingerprint

    write_fingerprint()  # the engine these routes were fitted under
    return [str(p) for p in MODEL_FILES.values()] + [str(FINGERPRINT_FILE)]


def report_markdown(spatial: dict, fixed: dict | None = None) -> str:
    """The fit-error table of models/README.md (mm)."""
    head = "| pair | W rms | W max | E rms | E max | within tolerance |" + (" fixed W rms | fixed W max |" if fixed else "")
    sep = "|---|---|---|---|---|---|" + ("---|---|" if fixed else "")
    rows = [head, sep]
    for pair, e in spatial["pairs"].items():
        ok = "yes" if e["within_tolerance"] else "NO"
        if pair in HOOD_PAIRS:  # held against the additive reading (HOOD_PAIRS)
            v, f = e["vs_additive"], e["additive_reading"]
            ok = (f"{ok}, vs additive: W rms {v['W_rms_mm']:.3f} / max {v['W_max_mm']:.3f}, E rms {v['E_rms_mm']:.3f} "
                  f"(the additive reading itself: W rms {f['W_rms_mm']:.3f} / max {f['W_max_mm']:.3f}, E rms {f['E_rms_mm']:.3f})")
        row = f"| {pair} | {e['W_rms_mm']:.3f} | {e['W_max_mm']:.3f} | {e['E_rms_mm']:.3f} | {e['E_max_mm']:.3f} | {ok} |"
        if fixed:
            f = fixed["pairs"].get(pair)
            row += f" {f['W_rms_mm']:.2f} | {f['W_max_mm']:.2f} |" if f else " - | - |"
        rows.append(row)
    return "\n".join(rows) + "\n"


README_BEGIN, README_END = "<!-- fit-table:begin -->", "<!-- fit-table:end -->"


def update_readme_table(spatial: dict, fixed: dict) -> None:
    """Replace the generated table in models/README.md."""
    from mjfinger.routing import MODELS_DIR

    path = MODELS_DIR / "README.md"
    text = path.read_text()
    a, b = text.index(README_BEGIN) + len(README_BEGIN), text.index(README_END)
    write_file_atomic(path, text[:a] + "\n" + report_markdown(spatial, fixed) + text[b:])
