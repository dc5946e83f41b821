"""Where the MJCF tendon routes run relative to the bones and the finger's soft tissue.

`anatomy_report(model, params)` walks every tendon path - its sites and MuJoCo's wrap
tangent points - over a grid of postures spanning the range of motion and measures:
- off_bone_mm: how far a path point lies from the nearest bone surface (the model's bone
  capsules, `<segment>_bone`);
- beyond_envelope_mm: how far outside the finger a path point lies - the soft-tissue
  envelope of each segment, a capsule about its bone axis from joint to joint whose
  radius is `anatomy.envelope_radius_mm.<segment>` (an estimate of half the finger's
  thickness); the origin (where a tendon enters the model) and the insertion excluded;
- inside_bone_mm: how deep a path point of a fitted crossing, or one of four interior
  points of a straight segment between two such points, lies inside a bone capsule (a
  segment can pass through a bone whose ends are clear of it); the exact Landsmeer I
  crossings (TE and the bands at the DIP, ES at the PIP, EC/EI at the MP) apart
  (`inside_bone_landsmeer1_mm`: their tendon wraps a trochlea of Table 2's radius on the
  joint axis, 1.5-2.9 mm beyond the MP, under the bone radii);
- backtrack_mm: how far a path runs back toward the wrist in the straight finger, the
  join of its two MP crossings apart (`backtrack_mp_join_mm`, see backtrack_mm()).
`mjfinger fit-tendons --check` prints it beside the fit error and fails on a missed target.

Targets (`targets` of the report), what an anatomical route must meet:
- outside the envelope: at most ENVELOPE_TOLERANCE_MM beyond what Table 2 demands. A
  tendon whose moment arm is W runs |W| from the joint axis; a path parallel to the bone
  then lies |W| - R beyond an envelope of radius R. The demand of a tendon at a joint
  (both MP hinges one joint) is its largest |W| over the joint's sweep less the larger
  envelope radius beside the joint (UI at the MP: 21.6 mm at -10 deg, 9.6 mm beyond the
  12 mm envelope).
- inside a bone: at most BONE_TOLERANCE_MM beyond what Table 2 demands, for every path
  point but the origin and the insertion and for four interior points of every straight
  segment between two such points. A path parallel to the bone |W| from the joint axis
  lies R - |W| inside a bone of radius R: the bone demand of a crossing is the larger bone
  radius beside its joint less the crossing's smallest |W| over the sweep (for the MP
  ab/adduction crossing the proximal phalanx; with the ab/adduction hinge first, as in the
  Table 2 models, it lies along the ab/adduction axis at MP 90 deg). Table 2's small
  arms - the extensors' trochleae (1.5-2.9 mm), the hood, FDS at the PIP (4.1 mm at 0
  deg), FDP at the DIP (3.0 mm), the flexors' MP ab/adduction arms (0.1-1.6 mm, the same at every MP flexion) - are under the model's
  round bone radii (3.4-5.5 mm, estimates; a real phalanx is flatter dorsopalmarly).
  A segment between two crossings takes the larger of their demands.
- running distally: at most BACKTRACK_TOLERANCE_MM back toward the wrist in the straight
  finger, outside the join of the two MP crossings.
"""

from __future__ import annotations

import itertools

import mujoco
import numpy as np

from mjfinger import JOINTS, TENDONS
from mjfinger.fitting.geometry import SEGMENT_SAMPLES, capsule_distance, retreat
from mjfinger.fitting.targets import LANDSMEER1, crossing_targets
from mjfinger.model.excursion import ExcursionModel, range_of_motion
from mjfinger.model.finger import Finger
from mjfinger.model.mjcf_builder import BONE_RADII

SEGMENT_BODIES = {"metacarpal": "hand", "proximal": "proximal", "middle": "middle", "distal": "distal"}
# The anatomical fit keeps 0.5 mm of clearance at its sweep angles (one joint at a time);
# between them and in the grid's combinations a point may come that much closer.
BONE_TOLERANCE_MM = 0.5
# The envelope is a capsule of one radius per segment (an estimate); a point may pass its
# demanded line by this much where the route turns.
ENVELOPE_TOLERANCE_MM = 0.5
# A path runs distally along the finger; in the straight finger a wrap's tangent point may
# sit this far behind the site before it where the route turns around a condyle.
BACKTRACK_TOLERANCE_MM = 0.5
# The targets of the module doc: (measure of `worst`, its verdict key in `targets`, tolerance [mm]).
TARGETS = (("inside_bone_beyond_table2_demand_mm", "inside_bone_within", BONE_TOLERANCE_MM),
           ("beyond_table2_demand_mm", "envelope_within", ENVELOPE_TOLERANCE_MM),
           ("backtrack_mm", "order_within", BACKTRACK_TOLERANCE_MM))
# the segments on either side of each joint, whose envelopes a crossing may use
_JOINT_SEGMENTS = {"mp_flex": ("metacarpal", "proximal"), "mp_add": ("metacarpal", "proximal"),
                   "pip": ("proximal", "middle"), "dip": ("middle", "distal")}




def _bone_capsules(model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """World end points and radius of each segment's bone capsule at the current state."""
    out = {}
    for seg in SEGMENT_BODIES:
        g = model.geom(f"{seg}_bone").id
        c, R = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3)
        half = model.geom_size[g][1]
        out[seg] = (c - R[:, 2] * half, c + R[:, 2] * half, float(model.geom_size[g][0]))
    return out


def _envelopes(model: mujoco.MjModel, data: mujoco.MjData, radii: dict[str, float], bones: dict):
    """Each segment's soft-tissue capsule: along its body x from its joint to the next
    joint (the metacarpal: from its bone's proximal end, to the MP), radius
    radii[segment] [m]; bones: _bone_capsules of the same state."""
    out = {}
    for seg, body in SEGMENT_BODIES.items():
        b = model.body(body).id
        x, R = data.xpos[b], data.xmat[b].reshape(3, 3)
        if seg == "metacarpal":
            out[seg] = (bones["metacarpal"][0], x.copy(), radii[seg])
            continue
        children = [c for c in range(model.nbody) if model.body_parentid[c] == b]
        length = float(model.body_pos[children[0]][0]) if children else 2 * float(
            model.geom_pos[model.geom(f"{seg}_bone").id][0])
        out[seg] = (x.copy(), x + R[:, 0] * length, radii[seg])
    return out


def envelope_demands_mm(params) -> dict[tuple[str, str], float]:
    """Per (tendon, joint) - the two MP hinges one joint "mp" (_joint_group), the hood's
    crossings as EC's - how far [mm] beyond the soft-tissue envelope Table 2's moment arm
    puts a path parallel to the bone (module doc): the largest |W| over the joint's
    single-joint sweep (eqs. 4a-4k, LU on its own path as routed) minus the larger envelope
    radius beside the joint; 0 where the arm fits inside."""
    em = ExcursionModel.from_params(params.with_overrides({"model.lu_origin": "fixed"}, origin="anatomy"))
    rom = range_of_motion(params)
    out: dict[tuple[str, str], float] = {}
    for k, joint in enumerate(JOINTS):
        q = np.zeros((181, 4))
        q[:, k] = np.linspace(*rom[joint], 181)
        W = em.moment_arms(q)[:, :, k]
        R = max(params.si(f"anatomy.envelope_radius_mm.{s}") for s in _JOINT_SEGMENTS[joint])
        group = _joint_of_group(joint)
        for i, t in enumerate(TENDONS):
            v = max(0.0, float(np.max(np.abs(W[:, i]))) - R) * 1e3
            out[(t, group)] = max(v, out.get((t, group), 0.0))
    for group in ("mp", "pip", "dip"):
        out[("hood", group)] = out[("EC", group)]
    return out


def bone_demands_mm(params) -> dict[str, float]:
    """Per crossing (mjfinger.model.routing names, e.g. "FDS.pip", "hood.dip"): how deep [mm]
    inside a bone Table 2's moment arm puts a path parallel to the bone (module doc): the
    larger bone radius beside the joint (mjcf_builder.BONE_RADII; the MP ab/adduction
    crossing: the proximal phalanx) less the crossing's smallest |W| over its fit target's
    sweep (mjfinger.fitting.targets.crossing_targets: LU on its own path, the hood's additive arm);
    0 where the arm clears the bone."""
    rom = range_of_motion(params)
    out = {}
    for name, target in crossing_targets(params).items():
        W = target.moment_arm(np.linspace(*rom[target.joint], 181))
        beside = ("proximal",) if target.joint == "mp_add" else _JOINT_SEGMENTS[target.joint]
        R = max(BONE_RADII[s] for s in beside)
        out[name] = max(0.0, R - float(np.min(np.abs(W)))) * 1e3
    return out


def _tendon_elements(model: mujoco.MjModel, tid: int) -> list[tuple[bool, int, str]]:
    """Tendon tid's wrap elements in path order: (is a site, object id, crossing), the
    crossing read from the element's name ("<crossing>-<part>", e.g. "RB.dip-P")."""
    out = []
    for w in range(model.tendon_adr[tid], model.tendon_adr[tid] + model.tendon_num[tid]):
        site = model.wrap_type[w] == mujoco.mjtWrap.mjWRAP_SITE
        obj = mujoco.mjtObj.mjOBJ_SITE if site else mujoco.mjtObj.mjOBJ_GEOM
        out.append((bool(site), int(model.wrap_objid[w]), mujoco.mj_id2name(model, obj, model.wrap_objid[w]).split("-")[0]))
    return out


def _path_crossings(elements: list[tuple[bool, int, str]], objs: np.ndarray) -> list[str]:
    """The crossing of each current path point of a tendon: each site is one point, each
    wrap geom in use two tangent points (objs: MuJoCo's wrap_obj of the path, -1 = site)."""
    names, k = [], 0
    for site, obj, crossing in elements:
        if site:
            names.append(crossing)
            k += 1
        elif k < len(objs) and objs[k] == obj:  # the wrap is active: its two tangent points
            names += [crossing, crossing]
            k += 2
    assert k == len(objs), "path points and wrap elements disagree"
    return names


def _joint_of_group(joint: str) -> str:
    """Both MP hinges are one joint "mp": a tendon's two MP crossings share the palmar or
    dorsal level its MP flexion arm sets."""
    return "mp" if joint.startswith("mp") else joint


def _joint_group(crossing: str) -> tuple[str, str]:
    """(owner, joint group) of a crossing name, e.g. "FDS.mp_add" -> ("FDS", "mp")."""
    owner, joint = crossing.split(".")
    return owner, _joint_of_group(joint)




def backtrack_mm(finger, elements: dict) -> dict[str, tuple[float, float]]:
    """Per tendon, in the straight finger (every joint at 0, all bones on one line): how far
    [mm] its path runs back toward the wrist along the finger - (outside the join of its
    two MP crossings, at that join). The join lies in the link between the two MP hinges, where the
    two-hinge decomposition puts the ab/adduction crossing's end near the joint plane and
    the flexion crossing's start proximal of it (mjfinger.fitting.fit._join_bounds)."""
    m, d = finger.model, finger.data
    finger.set_posture(np.zeros(4))
    hand = m.body("hand").id
    out = {}
    for ti, t in enumerate(TENDONS):
        tid = finger.tendon_ids[ti]
        adr, num = d.ten_wrapadr[tid], d.ten_wrapnum[tid]
        x = ((d.wrap_xpos.reshape(-1, 3)[adr : adr + num] - d.xpos[hand]) @ d.xmat[hand].reshape(3, 3))[:, 0]
        crossing = _path_crossings(elements[ti], d.wrap_obj.ravel()[adr : adr + num])
        # the join: where the path passes from one MP hinge's crossing to the other's (either order)
        mp = [joint if _joint_of_group(joint) == "mp" else None for joint in (c.split(".")[1] for c in crossing)]
        cut = next((k + 1 for k in range(num - 1) if mp[k] and mp[k + 1] and mp[k] != mp[k + 1]), num)
        join = max(0.0, float(x[cut - 1] - x[cut])) if cut < num else 0.0
        out[t] = (max(retreat(x[:cut]), retreat(x[cut:])) * 1e3, join * 1e3)
    return out


def anatomy_report(model: mujoco.MjModel, params, *, points: int = 5, demands: bool = True) -> dict:
    """The route measures of the module doc, per tendon: the worst value over a grid of
    `points` angles per joint spanning range_deg, and the posture [deg] where it occurs;
    and the targets of the module doc with their verdict. demands=False: no crossing has an
    envelope or bone demand (the *_beyond_table2_demand measures are then the plain depth
    and excess of every path point, the Landsmeer I crossings' included: the evidence
    routes' targets)."""
    seg_t = np.arange(1, SEGMENT_SAMPLES + 1) / (SEGMENT_SAMPLES + 1)  # as the fit samples a segment

    finger = Finger(model)
    m, d = finger.model, finger.data
    radii = {s: float(params.si(f"anatomy.envelope_radius_mm.{s}")) for s in SEGMENT_BODIES}
    by_group = envelope_demands_mm(params) if demands else {}
    elements = {ti: _tendon_elements(m, finger.tendon_ids[ti]) for ti in range(len(TENDONS))}
    wrap_obj = d.wrap_obj.ravel()
    layout: dict = {}
    grids = [np.linspace(*params.si(f"range_deg.{j}"), points) for j in JOINTS]
    bone_by_crossing = bone_demands_mm(params) if demands else {}
    keys = ("off_bone_mm", "beyond_envelope_mm", "inside_bone_mm", "beyond_table2_demand_mm",
            "inside_bone_landsmeer1_mm", "inside_bone_beyond_table2_demand_mm")
    worst = {t: {k: (0.0, None) for k in keys} for t in TENDONS}
    for q in itertools.product(*grids):
        q = np.array(q)
        finger.set_posture(q)
        bones = _bone_capsules(m, d)
        env = _envelopes(m, d, radii, bones)
        X = d.wrap_xpos.reshape(-1, 3)[: int(d.ten_wrapadr[-1] + d.ten_wrapnum[-1])]
        bone_all = np.min([capsule_distance(X, *bones[s]) for s in bones], axis=0)  # every path point at once
        env_all = np.min([capsule_distance(X, *env[s]) for s in env], axis=0)
        # the deepest of seg_t's points on the segment from each path point to the next
        # (pairs across two tendons' paths are computed and never used)
        samples = (X[:-1, None] + seg_t[None, :, None] * (X[1:] - X[:-1])[:, None]).reshape(-1, 3)
        seg_depth = (-np.min([capsule_distance(samples, *bones[s]) for s in bones], axis=0)).reshape(-1, len(seg_t)).max(axis=1)
        for ti, t in enumerate(TENDONS):
            tid = finger.tendon_ids[ti]
            adr, num = d.ten_wrapadr[tid], d.ten_wrapnum[tid]
            sd_bone, sd_env = bone_all[adr : adr + num], env_all[adr : adr + num]  # (N,)
            off = float(np.max(sd_bone))
            # the origin is where the tendon enters the model (at the wrist edge for the
            # extrinsics), the insertion on its bone: the envelope and the bone are asked of
            # the path between
            inner = slice(1, num - 1)
            objs = wrap_obj[adr : adr + num]
            wraps_in_use = (ti, objs.tobytes())  # decides which crossing each path point belongs to
            if wraps_in_use not in layout:
                crossing = _path_crossings(elements[ti], objs)
                landsmeer1 = np.array([c in LANDSMEER1 for c in crossing], dtype=bool)
                # straight segments between two points neither origin nor insertion (a wrap's
                # two tangent points are joined by an arc on the cylinder, not a segment),
                # by their first point; those of the fitted crossings
                straight = [k for k in range(num - 1) if not (k == 0 or k + 1 == num - 1)
                            and not (objs[k] >= 0 and objs[k + 1] == objs[k])]
                segments = [k for k in straight if not (landsmeer1[k] or landsmeer1[k + 1])]
                bone_dem = np.array([bone_by_crossing.get(c, 0.0) for c in crossing])
                layout[wraps_in_use] = (landsmeer1[inner],
                                        np.array([by_group.get(_joint_group(c), 0.0) for c in crossing[inner]]),
                                        np.array(segments, dtype=int), np.array(straight, dtype=int),
                                        bone_dem[inner],
                                        np.maximum(bone_dem[straight], bone_dem[[k + 1 for k in straight]]))
            exact, demand_pts, segments, straight, bone_dem_pts, bone_dem_segs = layout[wraps_in_use]
            beyond_pts = np.maximum(sd_env[inner], 0.0)
            depth_pts = np.maximum(-sd_bone[inner], 0.0)
            fitted_depth = np.concatenate([depth_pts[~exact], np.maximum(seg_depth[adr + segments], 0.0)])
            over = beyond_pts * 1e3 - demand_pts
            # every point and segment (the Landsmeer I crossings included) against its crossing's demand
            bone_over = np.concatenate([depth_pts * 1e3 - bone_dem_pts, seg_depth[adr + straight] * 1e3 - bone_dem_segs])
            vals = {"off_bone_mm": off * 1e3,
                    "beyond_envelope_mm": float(np.max(beyond_pts, initial=0.0)) * 1e3,
                    "inside_bone_mm": float(np.max(fitted_depth, initial=0.0)) * 1e3,
                    "beyond_table2_demand_mm": float(np.max(over, initial=0.0)),
                    "inside_bone_landsmeer1_mm": float(np.max(depth_pts[exact], initial=0.0)) * 1e3,
                    "inside_bone_beyond_table2_demand_mm": float(np.max(bone_over, initial=0.0))}
            for key, v in vals.items():
                if v > worst[t][key][0]:
                    worst[t][key] = (v, np.degrees(q).round(1).tolist())
    per = {t: {k: round(v, 3) for k, (v, _) in w.items()} | {f"{k}_posture_deg": p for k, (_, p) in w.items()}
           for t, w in worst.items()}
    top = {k: max(((w[k][0], t) for t, w in worst.items()), key=lambda x: x[0]) for k in keys}
    back = backtrack_mm(finger, elements)
    for t, (b, j) in back.items():
        per[t] |= {"backtrack_mm": round(b, 3), "backtrack_mp_join_mm": round(j, 3)}
    for k, i in (("backtrack_mm", 0), ("backtrack_mp_join_mm", 1)):
        top[k] = max(((v[i], t) for t, v in back.items()), key=lambda x: x[0])
    within = {verdict: top[measure][0] <= tol for measure, verdict, tol in TARGETS}
    return {
        "postures": int(np.prod([len(g) for g in grids])),
        "demands": "Table 2's (table2_*_demand_mm)" if demands else "none: every path point against the plain target",
        "envelope_radius_mm": {s: r * 1e3 for s, r in radii.items()},
        "per_tendon": per,
        "worst": top,
        "table2_envelope_demand_mm": {f"{o}.{j}": round(v, 3) for (o, j), v in by_group.items() if v > 0 and o != "hood"},
        "table2_bone_demand_mm": {c: round(v, 3) for c, v in bone_by_crossing.items() if v > 0},
        "targets": {measure: tol for measure, _, tol in TARGETS} | within | {"pass": all(within.values())},
        "note": "path points = MuJoCo's sites and wrap tangent points of each tendon; bones = the model's bone capsules; "
                "envelope = a capsule per segment about its axis, radius anatomy.envelope_radius_mm (estimates); "
                "every measure but off_bone excludes each path's origin and insertion; inside_bone excludes the exact "
                "Landsmeer I crossings (their own key); beyond_table2_demand = beyond the envelope less what Table 2's "
                "arm demands of the point's crossing (table2_envelope_demand_mm); inside_bone_beyond_table2_demand = inside "
                "a bone less the depth Table 2's arm demands of the point's crossing (table2_bone_demand_mm), every path "
                "point and segment but the origin and the insertion; backtrack = how far a path runs back toward the wrist "
                "in the straight finger, the join of its two MP crossings apart (backtrack_mp_join)",
    }
