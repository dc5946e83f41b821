"""Fit the MJCF tendon routing to the excursion model, and report the fit error.

Each crossing (see mjfinger.model.routing) is fitted on its own, in MuJoCo itself: a small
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
- LU is fitted without eq. (4i)'s -E_FDP term (its own path); mjfinger.model.finger adds
  -E_FDP back when `model.lu_origin = fdp` (the LU origin rides on FDP).
- EC/EI beyond MP follow min[...] of eqs. (4j)-(4k), a function of PIP *and* DIP
  that no sum of a PIP part and a DIP part reproduces. The hood crossings are fitted
  to the least-squares additive approximation: the PIP crossing's moment arm is the
  mean over the DIP range of the min's PIP arm, and likewise for DIP.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Callable

import mujoco
import numpy as np

from mjfinger.core.params import ParameterSet
from mjfinger.fitting.anatomy import bone_demands_mm
from mjfinger.fitting.geometry import (
    BONE_CLEARANCE_M,
    CYL_CENTRE_BOX,
    CYL_RADIUS,
    ENVELOPE_EXEMPT,
    MIN_CLEARANCE_M,
    SEGMENT_SAMPLES,
    JointAnatomy,
    _depth,
    _envelope_excess,
    _side_point,
    capsule_distance,
    envelope,
    joint_anatomy,
    retreat,
)
from mjfinger.fitting.targets import HARD_CROSSINGS, LANDSMEER1, Target, crossing_targets
from mjfinger.model.excursion import ExcursionModel, range_of_motion
from mjfinger.model.routing import (
    AXIAL,
    JOINT_AXES,
    MP_HINGE_ORDERS,
    Crossing,
    Wrap,
    crossing_joint,
    crossing_names,
    mp_hinge_order,
    paths,
    plane_to_body,
)

FD_STEP_RAD = 1e-4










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
        sid = lambda n: m.site(n).id
        gid = lambda n: m.geom(n).id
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
        (mjfinger.output.opensim_export), so there the two paths differ."""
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


















def fit_angles(joint: str, rom: dict[str, tuple[float, float]], n: int = 49) -> np.ndarray:
    """Sweep angles [rad]: the range of motion plus 1 degree each side."""
    lo, hi = rom[joint]
    return np.linspace(lo - math.radians(1), hi + math.radians(1), n)


@dataclasses.dataclass
class FitResult:
    """One crossing's fit: the fitted Crossing, its moment-arm (w) and excursion (e) errors against the target, RMS and max
    [mm], and the starts tried."""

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


def _site_bounds(joint: str, W_t: np.ndarray, axial: float, anatomy: JointAnatomy | None,
                 u_bounds: tuple[float, float], env: dict) -> tuple[list[float], list[float]]:
    """Bounds [m] of (u_P, v_P, u_D, v_D): the soft-tissue envelope box of the joint and,
    with anatomy, the envelope's radius, the side of the bone the tendon acts on, and
    u_bounds that keep the joins with the neighbouring crossings from running back.
    env: the joint's site boxes (mjfinger.fitting.geometry.envelope)."""
    lo_b = [env["P"][0][0], env["P"][1][0], env["D"][0][0], env["D"][1][0]]
    hi_b = [env["P"][0][1], env["P"][1][1], env["D"][0][1], env["D"][1][1]]
    if anatomy is None:
        return lo_b, hi_b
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
    return lo_b, hi_b


def _start_point(rng: np.random.Generator, env: dict, lo_b: list[float], hi_b: list[float], w0: float,
                 wrap_body: str | None, previous: Crossing | None):
    """One start of the multi-start fit: (x0, lower bounds, upper bounds, psi). x0 is
    (u_P, v_P, u_D, v_D) and, with a wrap, the cylinder's centre and radius [m]; psi
    [rad] the side of the cylinder the path passes. `previous`: start from that route."""
    v0 = float(np.clip(-w0, -0.012, 0.012))
    x0 = [rng.uniform(env["P"][0][0], -0.002), v0 + rng.normal(0, 0.002),
          rng.uniform(env["D"][0][0], env["D"][0][1]), v0 + rng.normal(0, 0.002)]  # (the MP ab/adduction
    # box reaches behind the joint: a site there clears the proximal phalanx at every MP flexion)
    if previous is not None:
        x0 = [*previous.P, *previous.D]
    lo, hi = list(lo_b), list(hi_b)
    psi = 0.0
    if wrap_body is not None:
        r = rng.uniform(0.002, 0.010)
        c = (rng.uniform(-0.006, 0.006), rng.uniform(-0.010, 0.010))
        if previous is not None:
            c, r = previous.wrap.center, previous.wrap.radius
        x0 += [c[0], c[1], r]
        lo += [CYL_CENTRE_BOX[0][0], CYL_CENTRE_BOX[1][0], CYL_RADIUS[0]]
        hi += [CYL_CENTRE_BOX[0][1], CYL_CENTRE_BOX[1][1], CYL_RADIUS[1]]
        psi = math.atan2(-np.sign(w0) or 1.0, 0.0) + rng.normal(0, 0.6)
        if previous is not None:
            sx, sy = previous.wrap.side[0] - c[0], previous.wrap.side[1] - c[1]
            psi = math.atan2(sy, sx)
    return x0, lo, hi, psi


def fit_crossing(name: str, target: Target, rom, *, rng: np.random.Generator, starts: int = 40,
                 log: Callable[[str], None] = lambda s: None, anatomy: JointAnatomy | None = None,
                 previous: Crossing | None = None, bone_demand: float = 0.0,
                 u_bounds: tuple[float, float] = (-math.inf, math.inf), exempt: bool = True,
                 order: str = "adduction_first") -> FitResult:
    """Least-squares routing of one crossing against its target, multi-start (the first
    start from `previous` when given). With `anatomy`, the sites stay inside the
    soft-tissue envelope (their bounds) and every path point outside the bones and
    inside the envelope (penalties), except for the ENVELOPE_EXEMPT crossings. A crossing
    whose Table 2 arm clears the bones keeps BONE_CLEARANCE_M off them; one whose arm does
    not (bone_demand [m] > 0, mjfinger.fitting.anatomy.bone_demands_mm) may lie as deep in a bone
    as that arm puts a path parallel to it, no deeper (as a site may reach the envelope's
    surface, no further). With anatomy the path also runs distally: its points in the
    straight finger keep their order along the bone (a penalty on any step back), and
    u_bounds [m] - (lowest u of P, highest u of D), from the neighbouring crossings of
    its tendons (`_join_bounds`) - keep the joins from running back. exempt=False: the
    ENVELOPE_EXEMPT crossings are held to the anatomy as well (the evidence routes).
    order: the MP hinge order (mjfinger.model.routing.MP_HINGE_ORDERS), which sets the
    MP crossings' site boxes (mjfinger.fitting.geometry.envelope)."""
    joint = target.joint
    angles = fit_angles(joint, rom)
    E_t, W_t = target.fn(angles)
    env = envelope(order)[joint]
    axial = AXIAL[name]
    body_pt = lambda uv: plane_to_body(joint, tuple(uv), axial, np.zeros(3))
    use_anatomy = anatomy is not None and not (exempt and name in ENVELOPE_EXEMPT)
    # _depth counts the clearance in: a depth of (clearance + demand) is the demand itself
    allowed_depth = bone_demand + BONE_CLEARANCE_M if bone_demand > 0 else 0.0
    lo_b, hi_b = _site_bounds(joint, W_t, axial, anatomy if use_anatomy else None, u_bounds, env)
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
        interior points; envelope excess of those points and of the sites (their bounds
        hold them in the envelope of their own body; this, at every pose of the other MP
        hinge); and the miss of a wrap MuJoCo forces (CrossingEvaluator.forced_wrap_miss)
        [1e-5 m units]."""
        if not use_anatomy:
            return [0.0] * 5
        p_site, d_site = body_pt(P)[None], body_pt(D)[None]
        site_depth = max(_depth(p_site, anatomy.prox_bone, anatomy.prox_moving),
                         _depth(d_site, anatomy.dist_bone, anatomy.dist_moving))
        tp, td = ev.tangent_points(samples=SEGMENT_SAMPLES)
        tan_depth = 0.0
        tan_out = max(max(float(capsule_distance(p_site, *c)[0]) for c in anatomy.prox_envelope_caps),
                      max(float(capsule_distance(d_site, *c)[0]) for c in anatomy.dist_envelope_caps))
        if len(tp):
            shift = np.array([0.0, axial, 0.0]) if joint != "mp_add" else np.array([0.0, 0.0, axial])
            tp, td = tp + shift, td + shift  # the plane evaluator has no axial offset
            tan_depth = max(_depth(tp, anatomy.prox_bone, anatomy.prox_moving),
                            _depth(td, anatomy.dist_bone, anatomy.dist_moving))
            tan_out = max(tan_out, _envelope_excess(tp, td, anatomy))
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
        if warm:
            wrap_body = previous.wrap.body if previous.wrap else None
        x0, lo, hi, psi = _start_point(rng, env, lo_b, hi_b, w0, wrap_body, previous if warm else None)
        x0 = np.clip(x0, np.array(lo) + 1e-6, np.array(hi) - 1e-6)
        try:
            from scipy.optimize import least_squares  # (lazy: scipy.optimize is a second of start-up)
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
            anatomical: bool = False, exemptions: bool = True) -> dict[str, Crossing]:
    """Fit every crossing (or only those named, keeping `previous` for the rest);
    returns the routing (name -> Crossing). anatomical: keep the routes inside the
    soft-tissue envelope and outside the bones (`joint_anatomy`), each crossing's first
    start from `previous` (`mjfinger fit-tendons` does, as the committed models were).
    exemptions=False: no crossing is exempt from the envelope and none may go deeper into a
    bone than BONE_CLEARANCE_M allows, whatever its arm (the evidence routes)."""
    rng = np.random.default_rng(seed)
    rom = range_of_motion(params)
    targets = crossing_targets(params)
    em = ExcursionModel.from_params(params)
    r = {c: params.si(f"excursion.{t}.{'dip' if c.endswith('dip') else 'pip' if c.endswith('pip') else 'mp'}_r")
         for c, t in LANDSMEER1.items() if c not in ("RB.dip", "UB.dip")}
    r["RB.dip"] = em.beta_RB * params.si("excursion.TE.dip_r")
    r["UB.dip"] = em.beta_UB * params.si("excursion.TE.dip_r")
    order = mp_hinge_order(params.value("model.moment_arm_data"))  # the MP hinge order of the routes' model
    anatomy = joint_anatomy(params, order) if anatomical else None
    bone_demand: dict[str, float] = {}
    if anatomical and exemptions:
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
                                         u_bounds=_join_bounds(name, routing, lengths, order),  # used with anatomy
                                         exempt=exemptions, order=order).crossing
    return routing


def _join_bounds(name: str, final: dict[str, Crossing], lengths: dict[str, float],
                 order: str = "adduction_first") -> tuple[float, float]:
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
    trochlea of 8.3 mm) - the two-hinge decomposition's own step back (models/README.md).
    Under MP flexion first that join is the flexion crossing's end and the ab/adduction
    crossing's start, and it is left free likewise. order: the MP hinge order."""
    offset = lambda joint: lengths.get(joint, 0.0)  # the joint centre's x in its proximal body
    lo, hi = -math.inf, math.inf
    joint = crossing_joint(name)
    first_mp, second_mp = MP_HINGE_ORDERS[order]
    env = envelope(order)
    for path in paths(order).values():
        if name not in path:
            continue
        i = path.index(name)
        if i > 0 and joint != second_mp:
            prev = path[i - 1]
            d_u = final[prev].D[0] if prev in final else env[crossing_joint(prev)]["D"][0][0]
            lo = max(lo, d_u - offset(joint))
        if i + 1 < len(path) and joint != first_mp:
            nxt = path[i + 1]
            p_u = final[nxt].P[0] if nxt in final else env[crossing_joint(nxt)]["P"][0][1]
            hi = min(hi, p_u + offset(crossing_joint(nxt)))
    return lo, hi


def progress(msg: str) -> None:
    """Print a progress line of the fit on stderr, flushed."""
    print(msg, file=sys.stderr, flush=True)




























