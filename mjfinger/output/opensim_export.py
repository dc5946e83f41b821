"""`mjfinger export opensim RUN_DIR`: the run as an OpenSim model, motion, load and forces,
with the setups of OpenSim's own tools.

Writes RUN_DIR/opensim/:
- index_finger.osim - the run's compiled model (model.mjb: palm pose, gravity, segment
  data) as OpenSim bodies and joints: hand welded to ground, then mp_link (the first MP
  hinge: ab/adduction, or flexion under the evidence model's MyoHand order), proximal
  (the other MP hinge), middle (PIP), distal (DIP), each joint a PinJoint with one
  coordinate named as in mjfinger (mp_flex, mp_add, pip, dip; same axes, same signs,
  radians inside), with MuJoCo's ranges, clamped, and its default at the run's first
  frame. Each body shows its bone (a cylinder for MuJoCo's capsule) and the distal one
  the pad sphere. One PathActuator per tendon, named as in mjfinger, through the same
  sites (a transfer's rerouted path), pulling only (controls 0..1; a lost muscle's max
  0): optimal_force is F_max (PCSA x
  specific tension) for the seven muscles, so StaticOptimization's activations are
  theirs; a band (TE, ES, RB, UB: no muscle of its own) gets the sum of the F_max of the
  muscles that feed it through eq. (14) (LU, UI, EC, EI), the most the hood could pass.
  A WrapCylinder for every wrap geom, as long as the finger is thick there
  (2 x anatomy.envelope_radius_mm of its segment), its x axis turned toward the centre
  of the arc MuJoCo's path wraps on it over the range of motion (measured from the side
  site, wrap_arc_centres) and wrapping restricted to that quadrant ("+x"), so the path
  wraps where MuJoCo's does, anywhere in the range. The passive joint moments (joint
  springs, damping, the model.joint.passive curves' dead-band springs) as one
  ExpressionBasedCoordinateForce per joint, MuJoCo's qfrc_passive written out.
- kinematics.mot - the run's joint angles (degrees, inDegrees=yes).
- tendon_forces.sto - the run's tendon forces [N], one column per actuator.
- external_loads.xml and external_loads.mot - the fingertip load (an ExternalForce on
  the distal body, force and point in ground), when the run has one.
- setup_id.xml (InverseDynamicsTool) and setup_so.xml (AnalyzeTool with StaticOptimization,
  activation exponent 2, or 3 for solver.cost = activation3): each runs as is from the folder
  (osim.InverseDynamicsTool("setup_id.xml").run()), results in id_results/ and so_results/.
  SO solves the plain problem (no extensor mechanism: OpenSim has no eq. 14).

The .osim file is written directly (no OpenSim installation is needed to export). With
the OpenSim Python package installed, the export reads the file back and measures its
agreement with MuJoCo (export.json): moment arms and lengths at the run's frames and over
the joint ranges, inverse dynamics with the exported load, and StaticOptimization
against mjfinger's solution of the same plain problem.
The lumbrical's origin riding on FDP (eq. 4i, lu_origin = fdp) cannot be carried by a
.osim path: the export reports the moment residual it leaves (F_LU x FDP's arm).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

from mjfinger import JOINTS, MUSCLES, TENDONS
from mjfinger.config.experiment import run_parameters
from mjfinger.core.errors import UserError
from mjfinger.dynamics.criteria import CRITERIA
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.dynamics.replay import external_loads_of
from mjfinger.io.external_loads import read_external_loads
from mjfinger.io.frames import check_run_folder, column_block, read_run_frames
from mjfinger.io.outdir import read_json, refuse_foreign, write_file_atomic
from mjfinger.io.trajectory import Trajectory, euler_consistent_derivatives
from mjfinger.model.contact import PlateFixture, external_load_in_world
from mjfinger.model.finger import Finger, load_run_model
from mjfinger.model.lesions import lesion_of
from mjfinger.model.passive import BAND_END_RAD, ligament_ids, passive_tendon_ids
from mjfinger.output.opensim_tools import ROM_GRID_POINTS, agreement, path_moment_arms, rom_agreement, run_tools

WRAP_LENGTH_M = 0.1  # MuJoCo wraps around an infinite cylinder; OpenSim's has a length: make it long
CHAIN = ("hand", "mp_link", "proximal", "middle", "distal")  # the bodies of the finger, root first


def _euler_xyz(R: np.ndarray) -> tuple[float, float, float]:
    """Body-fixed X-Y-Z Euler angles [rad] of a rotation matrix (OpenSim's frame orientation)."""
    # R = Rx(a) Ry(b) Rz(c)
    b = math.asin(max(-1.0, min(1.0, R[0, 2])))
    a = math.atan2(-R[1, 2], R[2, 2])
    c = math.atan2(-R[0, 1], R[0, 0])
    return a, b, c


def _z_onto(axis: np.ndarray) -> np.ndarray:
    """A rotation matrix whose third column is the unit vector `axis` (z onto axis)."""
    z = axis / np.linalg.norm(axis)
    x = np.cross([0.0, 1.0, 0.0], z) if abs(z[1]) < 0.9 else np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, dtype=float))
    return R.reshape(3, 3)


def _v(x) -> str:
    return " ".join(repr(float(v)) for v in np.atleast_1d(x))


def osim_xml(model: mujoco.MjModel, *, q0: np.ndarray | None = None, optimal_force: dict[str, float] | None = None,
             wrap_length: dict[str, float] | None = None, arc_centres: dict[int, float] | None = None,
             lost: frozenset[str] = frozenset()) -> str:
    """The OpenSim model file (.osim, OpenSim 4 format) of the compiled MuJoCo finger (see
    the module doc), written directly: no OpenSim installation is needed to export.
    q0 [rad] (4,): the coordinates' defaults (the run's first frame); optimal_force [N]
    per tendon (default 1); wrap_length [m] per body (default WRAP_LENGTH_M); arc_centres
    [rad] per cylinder geom id (wrap_arc_centres; default: the side site's direction); lost:
    muscles that cannot pull (model.lost: max_control 0)."""
    arc_centres = arc_centres or {}
    q0 = np.zeros(4) if q0 is None else np.asarray(q0, dtype=float)
    optimal_force = optimal_force or {}
    wrap_length = wrap_length or {}
    m = model
    bid = {n: m.body(n).id for n in CHAIN}
    if min(bid.values()) < 0:
        raise UserError("export opensim: the run model lacks one of the bodies " + ", ".join(CHAIN))
    body_name = lambda b: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(b))
    name = lambda kind, i: mujoco.mj_id2name(m, kind, int(i))
    wraps: dict[str, list[str]] = {n: [] for n in CHAIN}  # body -> its WrapCylinder elements
    paths: list[str] = []
    seen: set[str] = set()
    for t in TENDONS:
        tid = m.tendon(t).id
        if tid < 0:
            raise UserError(f"export opensim: the run model has no tendon {t}")
        points, pwraps, pending = [], [], []
        for w in range(m.tendon_adr[tid], m.tendon_adr[tid] + m.tendon_num[tid]):
            kind, obj = m.wrap_type[w], m.wrap_objid[w]
            if kind == mujoco.mjtWrap.mjWRAP_SITE:
                sname = name(mujoco.mjtObj.mjOBJ_SITE, obj)
                points.append(f'<PathPoint name={quoteattr(f"{t}-{sname}")}><socket_parent_frame>/bodyset/'
                              f'{body_name(m.site_bodyid[obj])}</socket_parent_frame><location>{_v(m.site_pos[obj])}'
                              "</location></PathPoint>")
                for g in pending:  # a wrap acts between the point before it and this one (1-based)
                    pwraps.append(f'<PathWrap name={quoteattr(f"{t}-{g}")}><wrap_object>{g}</wrap_object>'
                                  f"<method>hybrid</method><range>{len(points) - 1} {len(points)}</range></PathWrap>")
                pending = []
            elif kind == mujoco.mjtWrap.mjWRAP_CYLINDER:
                g = name(mujoco.mjtObj.mjOBJ_GEOM, obj)
                if g not in seen:
                    seen.add(g)
                    body = body_name(m.geom_bodyid[obj])
                    wraps[body].append(_wrap_cylinder_xml(m, obj, int(m.wrap_prm[w]), wrap_length.get(body, WRAP_LENGTH_M),
                                                          arc_centres.get(int(obj), 0.0)))
                pending.append(g)
            else:
                raise UserError(f"export opensim: tendon {t} wraps a geom type OpenSim export does not handle")
        paths.append(f'<PathActuator name="{t}"><GeometryPath name="path"><PathPointSet><objects>{"".join(points)}'
                     f'</objects></PathPointSet><PathWrapSet><objects>{"".join(pwraps)}</objects></PathWrapSet>'
                     f"</GeometryPath><min_control>0</min_control><max_control>{0 if t in lost else 1}</max_control>"
                     f"<optimal_force>{float(optimal_force.get(t, 1.0))!r}</optimal_force></PathActuator>")
    bodies = []
    for n in CHAIN:
        b = bid[n]
        R = _quat_to_mat(m.body_iquat[b])
        I = R @ np.diag(np.maximum(m.body_inertia[b], 1e-13)) @ R.T
        inertia = _v([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])
        bodies.append(f'<Body name="{n}"><mass>{max(float(m.body_mass[b]), 1e-7)!r}</mass>'  # OpenSim bodies need mass
                      f"<mass_center>{_v(m.body_ipos[b])}</mass_center><inertia>{inertia}</inertia>"
                      f"<components>{_display_geometry(m, b, n)}</components>"
                      f'<WrapObjectSet name="wrapobjectset"><objects>{"".join(wraps[n])}</objects></WrapObjectSet></Body>')

    def frame(fname: str, parent: str, loc, R) -> str:
        return (f'<PhysicalOffsetFrame name="{fname}"><socket_parent>{parent}</socket_parent>'
                f"<translation>{_v(loc)}</translation><orientation>{_v(_euler_xyz(R))}</orientation></PhysicalOffsetFrame>")

    hand = bid["hand"]
    joints = ['<WeldJoint name="hand_weld"><socket_parent_frame>ground_offset</socket_parent_frame>'
              "<socket_child_frame>hand_offset</socket_child_frame><frames>"
              + frame("ground_offset", "/ground", m.body_pos[hand], _quat_to_mat(m.body_quat[hand]))
              + frame("hand_offset", "/bodyset/hand", np.zeros(3), np.eye(3)) + "</frames></WeldJoint>"]
    for parent, child in zip(CHAIN[:-1], CHAIN[1:]):
        b = bid[child]
        jids = [j for j in range(m.njnt) if m.jnt_bodyid[j] == b]
        if len(jids) != 1 or m.jnt_type[jids[0]] != mujoco.mjtJoint.mjJNT_HINGE:
            raise UserError(f"export opensim: body {child} must have one hinge joint")
        j = jids[0]
        jname = name(mujoco.mjtObj.mjOBJ_JOINT, j)
        Rb = _quat_to_mat(m.body_quat[b])
        # a PinJoint turns about the z axis of its frames: both frames carry R_a, which takes
        # z onto the MuJoCo hinge axis, so the child turns about that axis by the coordinate (same sign),
        # about the joint's point; the default posture clipped into the range (90 deg > the rounded 1.570796)
        R_a = _z_onto(np.asarray(m.jnt_axis[j], dtype=float))
        joints.append(
            f'<PinJoint name="{jname}_joint"><socket_parent_frame>{parent}_offset_{jname}</socket_parent_frame>'
            f"<socket_child_frame>{child}_offset_{jname}</socket_child_frame><coordinates>"
            f'<Coordinate name="{jname}"><default_value>{float(np.clip(q0[JOINTS.index(jname)], *m.jnt_range[j]))!r}</default_value>'
            f"<range>{_v(m.jnt_range[j])}</range><clamped>true</clamped></Coordinate></coordinates><frames>"
            + frame(f"{parent}_offset_{jname}", f"/bodyset/{parent}", m.body_pos[b] + Rb @ m.jnt_pos[j], Rb @ R_a)
            + frame(f"{child}_offset_{jname}", f"/bodyset/{child}", m.jnt_pos[j], R_a) + "</frames></PinJoint>")
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40600">\n'
            f'<Model name="mjfinger_index_finger"><gravity>{_v(m.opt.gravity)}</gravity>'
            f'<BodySet name="bodyset"><objects>{"".join(bodies)}</objects></BodySet>'
            f'<JointSet name="jointset"><objects>{"".join(joints)}</objects></JointSet>'
            f'<ForceSet name="forceset"><objects>{"".join(paths)}{"".join(passive_forces_xml(m))}</objects></ForceSet>'
            "</Model>\n</OpenSimDocument>\n")


def passive_moment_expressions(m: mujoco.MjModel) -> dict[str, str]:
    """joint -> MuJoCo's passive moment on it as an OpenSim expression in its coordinate q
    [rad] and speed qdot [rad/s]: the joint spring about its rest angle, the joint damping,
    and the dead-band fixed tendons on it (mjfinger.model.passive: each pulls the angle
    back into its band), written with Lepton's step(); joints with none are left out."""
    out = {}
    for j in JOINTS:
        jid = m.joint(j).id
        terms = []
        k, rest, b = float(m.jnt_stiffness[jid]), float(m.qpos_spring[m.jnt_qposadr[jid]]), float(m.dof_damping[m.jnt_dofadr[jid]])
        if k:
            terms.append(f"-{k!r}*(q-({rest!r}))")
        if b:
            terms.append(f"-{b!r}*qdot")
        for t in passive_tendon_ids(m):
            w = m.tendon_adr[t]
            if m.tendon_num[t] != 1 or m.wrap_type[w] != mujoco.mjtWrap.mjWRAP_JOINT or m.wrap_objid[w] != jid:
                continue
            kt, (lo, hi), c = float(m.tendon_stiffness[t]), m.tendon_lengthspring[t], float(m.wrap_prm[w])
            if c != 1.0:
                raise UserError(f"export opensim: passive tendon {m.tendon(t).name} has coefficient {c}; expected 1")
            if lo > -BAND_END_RAD:  # below lo the spring pushes the angle up
                terms.append(f"{kt!r}*({float(lo)!r}-q)*step({float(lo)!r}-q)")
            if hi < BAND_END_RAD:  # above hi it pulls it down
                terms.append(f"-{kt!r}*(q-{float(hi)!r})*step(q-{float(hi)!r})")
        if terms:
            out[j] = "+".join(terms).replace("+-", "-")
    return out


def passive_forces_xml(m: mujoco.MjModel) -> list[str]:
    """One ExpressionBasedCoordinateForce per joint with passive moments (passive_moment_expressions),
    and one PathSpring per MP collateral ligament (mjfinger.model.passive: a spring that only
    pulls, beyond its slack length, as OpenSim's PathSpring does)."""
    out = [f'<ExpressionBasedCoordinateForce name="passive_{j}"><coordinate>{j}</coordinate>'
           f"<expression>{expr}</expression></ExpressionBasedCoordinateForce>"
           for j, expr in passive_moment_expressions(m).items()]
    for t in ligament_ids(m):
        points = []
        for w in range(m.tendon_adr[t], m.tendon_adr[t] + m.tendon_num[t]):
            site = int(m.wrap_objid[w])
            body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.site_bodyid[site]))
            points.append(f'<PathPoint name="{m.site(site).name}"><socket_parent_frame>/bodyset/{body}'
                          f"</socket_parent_frame><location>{_v(m.site_pos[site])}</location></PathPoint>")
        out.append(f'<PathSpring name="{m.tendon(t).name}"><GeometryPath name="path"><PathPointSet><objects>'
                   f'{"".join(points)}</objects></PathPointSet></GeometryPath>'
                   f"<resting_length>{float(m.tendon_lengthspring[t][1])!r}</resting_length>"
                   f"<stiffness>{float(m.tendon_stiffness[t])!r}</stiffness><dissipation>0</dissipation></PathSpring>")
    return out


def _display_geometry(m: mujoco.MjModel, b: int, body: str) -> str:
    """What a viewer shows of body b: each capsule (a bone) as a cylinder of the same radius
    and length and each sphere (the pad) as a sphere, on offset frames placed as the geoms
    (an OpenSim cylinder's axis is its frame's y, a MuJoCo capsule's its z)."""
    out = []
    to_y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # Rx(90 deg): y onto z
    for g in range(m.ngeom):
        kind = int(m.geom_type[g])
        if m.geom_bodyid[g] != b or kind not in (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_SPHERE)):
            continue
        gname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        R = _quat_to_mat(m.geom_quat[g])
        r = float(m.geom_size[g][0])
        if kind == int(mujoco.mjtGeom.mjGEOM_CAPSULE):
            R = R @ to_y
            shape = f'<Cylinder name="{gname}_shape"><radius>{r!r}</radius><half_height>{float(m.geom_size[g][1]) + r!r}</half_height></Cylinder>'
        else:
            shape = f'<Sphere name="{gname}_shape"><radius>{r!r}</radius></Sphere>'
        out.append(f'<PhysicalOffsetFrame name="{gname}_frame"><socket_parent>/bodyset/{body}</socket_parent>'
                   f"<translation>{_v(m.geom_pos[g])}</translation><orientation>{_v(_euler_xyz(R))}</orientation>"
                   f"<attached_geometry>{shape}</attached_geometry></PhysicalOffsetFrame>")
    return "".join(out)


def wrap_arc_centres(model: mujoco.MjModel, grid: np.ndarray) -> dict[int, float]:
    """Per cylinder geom that MuJoCo's paths wrap over the postures grid [rad] (N, 4): the
    angle [rad] about its axis, in the geom's frame and measured from its side site, of
    the centre of the arc its tangent points span (MuJoCo's own wraps, no OpenSim). The
    export turns OpenSim's "+x" quadrant there: a quadrant toward the side site itself
    cut RI's MP flexion wrap above ~50 deg of flexion (1.1 mm of moment arm)."""
    finger = Finger(model)
    m, d = model, finger.data
    side_angle = {}
    for w in range(m.nwrap):
        if m.wrap_type[w] == mujoco.mjtWrap.mjWRAP_CYLINDER and m.wrap_prm[w] >= 0:
            g = int(m.wrap_objid[w])
            rel = _quat_to_mat(m.geom_quat[g]).T @ (m.site_pos[int(m.wrap_prm[w])] - m.geom_pos[g])
            side_angle[g] = math.atan2(rel[1], rel[0])
    angles: dict[int, list[float]] = {g: [] for g in side_angle}
    for q in grid:
        finger.set_posture(q)
        obj, xpos = d.wrap_obj.reshape(-1), d.wrap_xpos.reshape(-1, 3)
        for t in range(m.ntendon):
            for k in range(d.ten_wrapadr[t], d.ten_wrapadr[t] + d.ten_wrapnum[t]):
                g = int(obj[k])
                if g in angles:  # a tangent point on this cylinder, in its own frame
                    loc = d.geom_xmat[g].reshape(3, 3).T @ (xpos[k] - d.geom_xpos[g])
                    angles[g].append(math.atan2(loc[1], loc[0]))
    out = {}
    for g, a in angles.items():
        if a:
            rel = (np.array(a) - side_angle[g] + math.pi) % (2 * math.pi) - math.pi
            out[g] = 0.5 * float(rel.min() + rel.max())
    return out


def _wrap_cylinder_xml(m: mujoco.MjModel, g: int, side: int, length: float = 0.1, arc_centre: float = 0.0) -> str:
    """An OpenSim WrapCylinder for MuJoCo cylinder geom g: the same axis (local z) and
    radius, its local x turned toward the side site, then by arc_centre [rad] to the
    centre of the arc MuJoCo's path wraps (wrap_arc_centres), wrapping restricted to +x."""
    R = _quat_to_mat(m.geom_quat[g])
    if side >= 0:
        d = R.T @ (m.site_pos[side] - m.geom_pos[g])
        phi = math.atan2(d[1], d[0]) + arc_centre
        c, s = math.cos(phi), math.sin(phi)
        R = R @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    gname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
    return (f'<WrapCylinder name="{gname}"><xyz_body_rotation>{_v(_euler_xyz(R))}</xyz_body_rotation>'
            f"<translation>{_v(m.geom_pos[g])}</translation><quadrant>{'+x' if side >= 0 else 'all'}</quadrant>"
            f"<radius>{float(m.geom_size[g][0])!r}</radius><length>{float(length)!r}</length></WrapCylinder>")


def _storage_text(name: str, t: np.ndarray, columns: dict[str, np.ndarray], *, in_degrees: bool | None) -> str:
    """An OpenSim .mot / .sto table: header, endheader, tab-separated time and columns."""
    head = [name, "version=1", f"nRows={len(t)}", f"nColumns={len(columns) + 1}"]
    if in_degrees is not None:
        head.append(f"inDegrees={'yes' if in_degrees else 'no'}")
    lines = head + ["endheader", "\t".join(["time", *columns])]
    data = np.column_stack([t, *columns.values()])
    lines += ["\t".join(repr(float(v)) for v in row) for row in data]
    return "\n".join(lines) + "\n"


MAX_CHECK_FRAMES = 200  # frames of a run compared (evenly spaced) by export_opensim
BODY_SEGMENT = {"hand": "metacarpal", "mp_link": "proximal", "proximal": "proximal", "middle": "middle", "distal": "distal"}
BAND_FEEDERS = ("LU", "UI", "EC", "EI")  # the muscles whose force reaches the bands (eq. 14)


def optimal_forces(params) -> dict[str, float]:
    """optimal_force [N] of each PathActuator: F_max of a muscle; a band, the sum of its
    feeders' F_max (the module doc)."""
    f_max = dict(zip(MUSCLES, ExtensorMechanism.from_params(params).max_forces().tolist()))
    band = sum(f_max[m] for m in BAND_FEEDERS)
    return {t: f_max.get(t, band) for t in TENDONS}


def load_points(model: mujoco.MjModel, summary: dict, q: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Where the run's fingertip load acts [m] (T, 3), in ground, at the frames' angles q
    [rad] (T, 4) and times t [s] (T,): the fingertip site for a prescribed force, the
    pad's lowest point along the plate normal for a plate (mjfinger.model.contact.FingertipLoad),
    the ExternalForce's own point for a force from load.external_loads (its file read again)."""
    finger = Finger(model)
    external = external_loads_of(summary)
    if external:
        force, _ = read_external_loads(external, t)
        return external_load_in_world(finger, q, force)[1]
    fixture = PlateFixture.from_summary(summary.get("fixture"), "summary.json")
    pad, site = model.geom("fingertip_pad").id, model.site("fingertip").id
    r = float(model.geom_size[pad][0])
    out = np.zeros((len(q), 3))
    for k, qk in enumerate(q):
        finger.set_posture(qk)
        d = finger.data
        out[k] = d.site_xpos[site] if fixture is None else d.geom_xpos[pad] - r * np.asarray(fixture.normal)
    return out


def _external_loads_xml(datafile: str) -> str:
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40600">\n'
            '<ExternalLoads name="fingertip_load"><objects><ExternalForce name="fingertip">'
            "<applied_to_body>distal</applied_to_body><force_expressed_in_body>ground</force_expressed_in_body>"
            "<point_expressed_in_body>ground</point_expressed_in_body><force_identifier>tip_v</force_identifier>"
            "<point_identifier>tip_p</point_identifier><data_source_name>Unassigned</data_source_name>"
            f"</ExternalForce></objects><groups /><datafile>{datafile}</datafile>"
            "</ExternalLoads>\n</OpenSimDocument>\n")


def _setup_id_xml(t0: float, t1: float, loads: bool) -> str:
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40600">\n'
            '<InverseDynamicsTool name="mjfinger_id"><results_directory>id_results</results_directory>'
            f"<model_file>index_finger.osim</model_file><time_range>{t0!r} {t1!r}</time_range>"
            "<forces_to_exclude>Actuators</forces_to_exclude>"
            f"<external_loads_file>{'external_loads.xml' if loads else ''}</external_loads_file>"
            "<coordinates_file>kinematics.mot</coordinates_file>"
            "<lowpass_cutoff_frequency_for_coordinates>-1</lowpass_cutoff_frequency_for_coordinates>"
            "<output_gen_force_file>inverse_dynamics.sto</output_gen_force_file>"
            "</InverseDynamicsTool>\n</OpenSimDocument>\n")


def _setup_so_xml(t0: float, t1: float, loads: bool, exponent: float = 2.0) -> str:
    # SO's convergence criterion bounds its objective, sum a^exponent: with exponent 3 the
    # pinch's light frames have objectives of 1e-8, where 1e-10 left 8.6e-3 N against the
    # optimum (1e-14: 1e-5 N; measured on the 0.2 s pinch, tests/test_opensim.py)
    convergence = 1e-10 if exponent == 2.0 else 1e-14
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40600">\n'
            '<AnalyzeTool name="mjfinger_so"><model_file>index_finger.osim</model_file>'
            "<replace_force_set>false</replace_force_set><results_directory>so_results</results_directory>"
            f"<output_precision>12</output_precision><initial_time>{t0!r}</initial_time><final_time>{t1!r}</final_time>"
            '<AnalysisSet name="Analyses"><objects><StaticOptimization name="StaticOptimization">'
            f"<on>true</on><start_time>{t0!r}</start_time><end_time>{t1!r}</end_time><step_interval>1</step_interval>"
            "<in_degrees>true</in_degrees><use_model_force_set>true</use_model_force_set>"
            f"<activation_exponent>{exponent:g}</activation_exponent><use_muscle_physiology>false</use_muscle_physiology>"
            f"<optimizer_convergence_criterion>{convergence:g}</optimizer_convergence_criterion>"
            "<optimizer_max_iterations>1000</optimizer_max_iterations></StaticOptimization></objects></AnalysisSet>"
            f"<external_loads_file>{'external_loads.xml' if loads else ''}</external_loads_file>"
            "<coordinates_file>kinematics.mot</coordinates_file>"
            "<lowpass_cutoff_frequency_for_coordinates>-1</lowpass_cutoff_frequency_for_coordinates>"
            "</AnalyzeTool>\n</OpenSimDocument>\n")


def rom_grid(model: mujoco.MjModel, points: int = ROM_GRID_POINTS) -> np.ndarray:
    """Postures [rad] (points^4, 4) spanning every joint's range."""
    axes = [np.linspace(lo, hi, points) for lo, hi in model.jnt_range[[model.joint(j).id for j in JOINTS]]]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)


def export_opensim(run_dir: Path) -> tuple[Path, dict]:
    """Write RUN_DIR/opensim/ (module doc) and export.json with the agreement; returns the
    folder and the agreement."""
    run_dir = check_run_folder(run_dir, "export opensim")
    model = load_run_model(run_dir)
    fr = read_run_frames(run_dir, "export opensim")
    summary = read_json(run_dir / "summary.json", "summary.json")
    out = run_dir / "opensim"
    if out.is_symlink():
        raise UserError(f"{out}: is a symbolic link; remove it")
    if out.exists() and not out.is_dir():
        raise UserError(f"{out}: exists and is not a folder; move it away (the export writes the folder {out.name}/)")
    if out.is_dir():  # a rerun replaces the export's own files: anything else there is a user's
        refuse_foreign(sorted(p for p in out.rglob("*") if not p.is_dir()), "export opensim")
    params = run_parameters(summary, "export opensim")
    if np.any(fr["status"] != "ok"):  # an unsolved frame's forces are nan: OpenSim would read them as a result
        bad = int(np.argmax(fr["status"] != "ok"))
        raise UserError(f"export opensim: {run_dir / 'frames.csv'} line {bad + 2}: frame status '{fr['status'][bad]}'; only a fully solved run is exported")
    if (source := params.value("model.moment_arm_source")) != "mujoco":  # the .osim paths are the MJCF routes
        raise UserError(f"export opensim: {run_dir} was run with model.moment_arm_source = {source}; the .osim carries "
                        "the MJCF routes, whose moment arms are not that run's - export a run of the default source (mujoco)")
    t = fr["t_s"]
    q = np.radians(column_block(fr, "q_deg"))
    tip = column_block(fr, "tip")
    f_opt = optimal_forces(params)
    lengths = {b: 2 * float(params.si(f"anatomy.envelope_radius_mm.{s}")) for b, s in BODY_SEGMENT.items()}
    out.mkdir(exist_ok=True)
    grid = rom_grid(model)
    lost = lesion_of(params).lost  # a lost muscle's actuator cannot pull (max_control 0)
    write_file_atomic(out / "index_finger.osim", osim_xml(model, q0=q[0], optimal_force=f_opt, wrap_length=lengths, lost=lost,
                                                          arc_centres=wrap_arc_centres(model, grid)))
    write_file_atomic(out / "kinematics.mot", _storage_text(
        "kinematics", t, {j: fr[f"{j}_deg"] for j in JOINTS}, in_degrees=True))
    write_file_atomic(out / "tendon_forces.sto", _storage_text(
        "tendon_forces", t, {tn: fr[f"F_{tn}_N"] for tn in TENDONS}, in_degrees=None))
    loads = bool(np.any(tip))
    if loads:
        pts = load_points(model, summary, q, t)
        cols = {f"tip_v{a}": tip[:, i] for i, a in enumerate("xyz")} | {f"tip_p{a}": pts[:, i] for i, a in enumerate("xyz")}
        write_file_atomic(out / "external_loads.mot", _storage_text("external_loads", t, cols, in_degrees=False))
        write_file_atomic(out / "external_loads.xml", _external_loads_xml("external_loads.mot"))
    write_file_atomic(out / "setup_id.xml", _setup_id_xml(float(t[0]), float(t[-1]), loads))
    exponent = so_exponent(summary)
    write_file_atomic(out / "setup_so.xml", _setup_so_xml(float(t[0]), float(t[-1]), loads, exponent))
    # the Euler-consistent derivatives the run used (mjfinger.io.trajectory), at evenly spaced frames
    kin = euler_consistent_derivatives(Trajectory(t, q))
    pick = np.unique(np.linspace(0, len(q) - 1, min(len(q), MAX_CHECK_FRAMES)).astype(int))
    report = {"files": sorted(p.name for p in out.iterdir() if p.is_file() and p.name != "export.json"),
              "lu_coupling": lu_coupling(model, fr, params, pick)}
    try:
        import opensim
    except ImportError:
        report |= {"checked": False, "note": "the agreement with MuJoCo was not measured: the OpenSim Python package "
                   "is not installed (pip install 'mjfinger[opensim]', ~280 MB; bash install.sh --all installs it)"}
    else:
        opensim.Logger.removeFileSink()  # OpenSim would write opensim.log into the working directory
        opensim.Logger.setLevelString("warn")  # and print its model summary
        om = opensim.Model(str(out / "index_finger.osim"))  # the file as written, read back by OpenSim
        report |= {"checked": True, **agreement(om, model, q[pick], kin.v[pick], kin.a[pick])}
        report["rom_grid"] = rom_agreement(om, model, grid)
        report["tools"] = run_tools(out, fr, model, f_opt, loads, exponent, lost)
    write_file_atomic(out / "export.json", json.dumps(report, indent=1) + "\n")
    return out, report


def lu_coupling(model: mujoco.MjModel, fr: dict, params, frames: np.ndarray) -> dict:
    """What the .osim paths cannot carry: with lu_origin = fdp (eq. 4i) the FDP tendon
    distal to the LU origin carries F_FDP - F_LU, so the paths played with the run's
    forces leave the joint moment F_LU x W_FDP [N m]; its largest value over `frames`
    (indices of the frames the export checks)."""
    if params.value("model.lu_origin") != "fdp":
        return {"lu_origin": params.value("model.lu_origin"), "residual_max_Nm": 0.0}
    W_fdp = path_moment_arms(model, np.radians(column_block(fr, "q_deg"))[frames])[:, TENDONS.index("FDP")]
    F_lu = column_block(fr, "F")[frames, TENDONS.index("LU")]
    worst = float(np.max(np.abs(F_lu[:, None] * W_fdp)))
    scale = max(float(np.max(np.abs(column_block(fr, "tau")))), 1e-12)
    return {"lu_origin": "fdp", "residual_max_Nm": worst, "residual_relative": worst / scale,
            "note": "the LU origin rides on FDP (eq. 4i): OpenSim's FDP path carries F_FDP, not F_FDP - F_LU, so "
                    "tendon_forces.sto played through the .osim paths misses F_LU x FDP's moment arm"}


def so_exponent(summary: dict) -> float:
    """StaticOptimization's activation exponent for a run: its criterion's exponent where
    it is a power of the activations (activation3: 3), else 2 (SO's sum of squared
    activations; OpenSim has no min/max or force criterion)."""
    name = summary.get("parameters", {}).get("solver.cost", {}).get("value", "paper")
    crit = CRITERIA.get(name, CRITERIA["paper"])
    return crit.exponent if crit.form == "power" else 2.0

