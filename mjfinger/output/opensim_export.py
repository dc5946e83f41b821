"""`mjfinger export opensim RUN_DIR`: the run as an OpenSim model, motion and forces.

Writes RUN_DIR/opensim/:
- index_finger.osim - the run's compiled model (model.mjb: palm pose, gravity, segment
  data) as OpenSim bodies and joints: hand welded to ground, then mp_link (MP
  ab/adduction), proximal (MP flexion), middle (PIP), distal (DIP), each joint a
  PinJoint with one coordinate named as in mjfinger (mp_flex, mp_add, pip, dip; same
  axes, same signs, radians inside). One PathActuator per tendon, named as in mjfinger,
  through the same sites, and a WrapCylinder for every wrap geom, its x axis turned
  toward the MuJoCo side site and restricted to that quadrant ("+x"), so the path wraps
  on the side MuJoCo's does.
- kinematics.mot - the run's joint angles (degrees, inDegrees=yes).
- tendon_forces.sto - the run's tendon forces [N], one column per actuator.

The .osim file is written directly (no OpenSim installation is needed to export).
With the OpenSim Python package installed, the export reads the file back and measures
its agreement with MuJoCo at the run's frames (export.json): moment arms, lengths,
inverse dynamics (tests/test_opensim.py checks them, and OpenSim's own
InverseDynamicsTool on the exported motion).
The lumbrical's route is its own path (the LU origin on FDP, eq. 4i, is a reading of
mjfinger's, applied to moment arms, not a path).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

from mjfinger import JOINTS, TENDONS
from mjfinger.core.errors import UserError
from mjfinger.io.frames import check_run_folder, column_block, read_run_frames
from mjfinger.io.outdir import write_file_atomic
from mjfinger.io.trajectory import Trajectory, euler_consistent_derivatives
from mjfinger.model.finger import Finger, load_run_model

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


def osim_xml(model: mujoco.MjModel) -> str:
    """The OpenSim model file (.osim, OpenSim 4 format) of the compiled MuJoCo finger (see
    the module doc), written directly: no OpenSim installation is needed to export."""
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
                    wraps[body_name(m.geom_bodyid[obj])].append(_wrap_cylinder_xml(m, obj, int(m.wrap_prm[w])))
                pending.append(g)
            else:
                raise UserError(f"export opensim: tendon {t} wraps a geom type OpenSim export does not handle")
        paths.append(f'<PathActuator name="{t}"><GeometryPath name="path"><PathPointSet><objects>{"".join(points)}'
                     f'</objects></PathPointSet><PathWrapSet><objects>{"".join(pwraps)}</objects></PathWrapSet>'
                     "</GeometryPath><optimal_force>1</optimal_force></PathActuator>")
    bodies = []
    for n in CHAIN:
        b = bid[n]
        R = _quat_to_mat(m.body_iquat[b])
        I = R @ np.diag(np.maximum(m.body_inertia[b], 1e-13)) @ R.T
        inertia = _v([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])
        bodies.append(f'<Body name="{n}"><mass>{max(float(m.body_mass[b]), 1e-7)!r}</mass>'  # OpenSim bodies need mass
                      f"<mass_center>{_v(m.body_ipos[b])}</mass_center><inertia>{inertia}</inertia>"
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
        # z onto the MuJoCo hinge axis, so the child turns about that axis by the coordinate
        # (same sign), about the joint's point
        R_a = _z_onto(np.asarray(m.jnt_axis[j], dtype=float))
        joints.append(
            f'<PinJoint name="{jname}_joint"><socket_parent_frame>{parent}_offset_{jname}</socket_parent_frame>'
            f"<socket_child_frame>{child}_offset_{jname}</socket_child_frame><coordinates>"
            f'<Coordinate name="{jname}"><default_value>0</default_value><range>{-math.pi!r} {math.pi!r}</range>'
            "<clamped>false</clamped></Coordinate></coordinates><frames>"
            + frame(f"{parent}_offset_{jname}", f"/bodyset/{parent}", m.body_pos[b] + Rb @ m.jnt_pos[j], Rb @ R_a)
            + frame(f"{child}_offset_{jname}", f"/bodyset/{child}", m.jnt_pos[j], R_a) + "</frames></PinJoint>")
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40600">\n'
            f'<Model name="mjfinger_index_finger"><gravity>{_v(m.opt.gravity)}</gravity>'
            f'<BodySet name="bodyset"><objects>{"".join(bodies)}</objects></BodySet>'
            f'<JointSet name="jointset"><objects>{"".join(joints)}</objects></JointSet>'
            f'<ForceSet name="forceset"><objects>{"".join(paths)}</objects></ForceSet>'
            "</Model>\n</OpenSimDocument>\n")


def _wrap_cylinder_xml(m: mujoco.MjModel, g: int, side: int) -> str:
    """An OpenSim WrapCylinder for MuJoCo cylinder geom g: the same axis (local z) and
    radius, its local x turned toward the side site and wrapping restricted to +x."""
    R = _quat_to_mat(m.geom_quat[g])
    if side >= 0:
        d = R.T @ (m.site_pos[side] - m.geom_pos[g])
        phi = math.atan2(d[1], d[0])
        c, s = math.cos(phi), math.sin(phi)
        R = R @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    gname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
    return (f'<WrapCylinder name="{gname}"><xyz_body_rotation>{_v(_euler_xyz(R))}</xyz_body_rotation>'
            f"<translation>{_v(m.geom_pos[g])}</translation><quadrant>{'+x' if side >= 0 else 'all'}</quadrant>"
            f"<radius>{float(m.geom_size[g][0])!r}</radius><length>{WRAP_LENGTH_M!r}</length></WrapCylinder>")


def _storage_text(name: str, t: np.ndarray, columns: dict[str, np.ndarray], *, in_degrees: bool | None) -> str:
    """An OpenSim .mot / .sto table: header, endheader, tab-separated time and columns."""
    head = [name, "version=1", f"nRows={len(t)}", f"nColumns={len(columns) + 1}"]
    if in_degrees is not None:
        head.append(f"inDegrees={'yes' if in_degrees else 'no'}")
    lines = head + ["endheader", "\t".join(["time", *columns])]
    data = np.column_stack([t, *columns.values()])
    lines += ["\t".join(repr(float(v)) for v in row) for row in data]
    return "\n".join(lines) + "\n"


def agreement(om, model: mujoco.MjModel, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> dict:
    """How the OpenSim model compares with the MuJoCo one at the states (q, v, a) [rad,
    rad/s, rad/s^2] (T, 4), JOINTS order: the largest differences of tendon length and
    moment arm [mm] per tendon, and of the inverse dynamics (OpenSim's
    InverseDynamicsSolver against mj_inverse, no external load) relative to the largest
    MuJoCo joint moment."""
    import opensim as osim


    finger = Finger(model)
    state = om.initSystem()
    cs = om.getCoordinateSet()
    coords = [cs.get(j) for j in JOINTS]
    order = [JOINTS.index(cs.get(i).getName()) for i in range(cs.getSize())]  # OpenSim's u order
    paths = {t: osim.PathActuator.safeDownCast(om.getForceSet().get(t)).getGeometryPath() for t in TENDONS}
    solver = osim.InverseDynamicsSolver(om)
    dL = {t: 0.0 for t in TENDONS}
    dW = {t: 0.0 for t in TENDONS}
    d = finger.data
    tau_mj, tau_os = np.zeros((len(q), 4)), np.zeros((len(q), 4))
    for k in range(len(q)):
        for c, qj, vj in zip(coords, q[k], v[k]):
            c.setValue(state, float(qj), False)
            c.setSpeedValue(state, float(vj))
        om.realizeVelocity(state)
        finger.set_posture(q[k])
        W = -finger.tendon_jacobian()
        L = d.ten_length[finger.tendon_ids]
        for i, t in enumerate(TENDONS):
            dL[t] = max(dL[t], abs(paths[t].getLength(state) - L[i]))
            for jj, c in enumerate(coords):
                dW[t] = max(dW[t], abs(paths[t].computeMomentArm(state, c) - W[i, jj]))
        udot = osim.Vector(4, 0.0)
        for i, jj in enumerate(order):
            udot.set(i, float(a[k, jj]))
        g = solver.solve(state, udot)
        for i, jj in enumerate(order):
            tau_os[k, jj] = g.get(i)
        d.qpos[finger.qadr], d.qvel[finger.dofadr], d.qacc[finger.dofadr] = q[k], v[k], a[k]
        mujoco.mj_inverse(model, d)
        tau_mj[k] = d.qfrc_inverse[finger.dofadr]
    scale = max(float(np.max(np.abs(tau_mj))), 1e-12)
    return {"frames_checked": len(q),
            "length_max_difference_mm": {t: 1e3 * v_ for t, v_ in dL.items()},
            "moment_arm_max_difference_mm": {t: 1e3 * v_ for t, v_ in dW.items()},
            "inverse_dynamics_max_difference_relative": float(np.max(np.abs(tau_os - tau_mj)) / scale),
            "note": "OpenSim (this folder's index_finger.osim) against MuJoCo (the run's model.mjb) at the run's frames; "
                    "inverse dynamics without the fingertip load (gravity and inertia: the skeleton). Where MuJoCo's "
                    "side site forces a wrap although the straight path misses the cylinder on the other side, "
                    "OpenSim's quadrant does not, and the two paths differ (seen for UI at strong MP abduction)"}


MAX_CHECK_FRAMES = 200  # frames of a run compared (evenly spaced) by export_opensim


def export_opensim(run_dir: Path) -> tuple[Path, dict]:
    """Write RUN_DIR/opensim/ (module doc) and export.json with the agreement at up to
    MAX_CHECK_FRAMES of the run's frames; returns the folder and the agreement."""
    run_dir = check_run_folder(run_dir, "export opensim")
    model = load_run_model(run_dir)
    fr = read_run_frames(run_dir, "export opensim")
    out = run_dir / "opensim"
    if out.is_symlink():
        raise UserError(f"{out}: is a symbolic link; remove it")
    if out.exists() and not out.is_dir():
        raise UserError(f"{out}: exists and is not a folder; move it away (the export writes the folder {out.name}/)")
    out.mkdir(exist_ok=True)
    write_file_atomic(out / "index_finger.osim", osim_xml(model))
    t = fr["t_s"]
    write_file_atomic(out / "kinematics.mot", _storage_text(
        "kinematics", t, {j: fr[f"{j}_deg"] for j in JOINTS}, in_degrees=True))
    write_file_atomic(out / "tendon_forces.sto", _storage_text(
        "tendon_forces", t, {tn: fr[f"F_{tn}_N"] for tn in TENDONS}, in_degrees=None))
    # the Euler-consistent derivatives the run used (mjfinger.io.trajectory), at evenly spaced frames

    q = np.radians(column_block(fr, "q_deg"))
    kin = euler_consistent_derivatives(Trajectory(t, q))
    v, a = kin.v, kin.a
    pick = np.unique(np.linspace(0, len(q) - 1, min(len(q), MAX_CHECK_FRAMES)).astype(int))
    try:
        import opensim
    except ImportError:
        report = {"checked": False, "note": "the agreement with MuJoCo was not measured: the OpenSim Python package "
                                            "is not installed (pip install 'mjfinger[opensim]', ~280 MB; bash install.sh --all installs it)"}
    else:
        opensim.Logger.removeFileSink()  # OpenSim would write opensim.log into the working directory
        opensim.Logger.setLevelString("warn")  # and print its model summary
        om = opensim.Model(str(out / "index_finger.osim"))  # the file as written, read back by OpenSim
        report = {"checked": True, **agreement(om, model, q[pick], v[pick], a[pick])}

    write_file_atomic(out / "export.json", json.dumps(report, indent=1) + "\n")
    return out, report
