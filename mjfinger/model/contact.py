"""External loads on the fingertip: the spring-dashpot fixture and prescribed forces.

The paper presses the fingertip against "a spring-dashpot system which represents
fingertip compliance" (its Fig. 1). mjfinger computes that force explicitly,

    f = max(0, k * p + b * dp/dt) * n,

with p the penetration of the fingertip pad sphere into the fixture plane, n the
plane normal (toward the finger), k [N/m] and b [N s/m] given directly. The force
acts at the pad's lowest point along -n. It is applied the same way in inverse
dynamics and in forward replay, so both see the same load law.

Why not MuJoCo's contact solver with a negative solref? There, (-k, -b) set a
reference *acceleration* of the constraint, and the contact force that results is
scaled by the impedance and the contact's effective mass: it is not a force of k
newtons per metre of penetration. The paper's model is a force-level spring-dashpot,
so it is computed here from the pad and fixture geometry of the MJCF model.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from mjfinger.core.errors import InputFileError, UserError
from mjfinger.core.params import ParameterSet
from mjfinger.io.trajectory import Trajectory, tip_force_max
from mjfinger.model.finger import Finger, has_element

LOAD_DIRECTIONS = ("vertical", "pad_normal")  # load.direction: the plate's normal (make_load)


@dataclasses.dataclass(frozen=True)
class PlateFixture:
    """A flat fixture (pinch plate / thumb pulp): surface point [m] and unit normal
    toward the finger (world frame); stiffness [N/m], damping [N s/m]."""

    point: np.ndarray
    normal: np.ndarray
    stiffness: float
    damping: float

    @classmethod
    def from_summary(cls, fx, where: str) -> PlateFixture | None:
        """The fixture a run's summary.json records (its "fixture" entry: None or {type
        "plate", point_m (3,), normal (3,) unit, stiffness_N_per_m > 0, damping_Ns_per_m
        >= 0}), validated: anything else is a damaged run folder, named (`where`)."""
        if fx is None:
            return None
        what = f"{where}: \"fixture\" is not the plate a run records"
        if not isinstance(fx, dict) or fx.get("type") != "plate":
            raise UserError(f"{what} (expected null or an object with type \"plate\"); rerun `mjfinger run`")
        try:
            point, normal = (np.asarray(fx[k], dtype=float) for k in ("point_m", "normal"))
            k, b = float(fx["stiffness_N_per_m"]), float(fx["damping_Ns_per_m"])
        except (KeyError, TypeError, ValueError) as exc:
            raise UserError(f"{what} (missing or not numbers: {exc}); rerun `mjfinger run`") from None
        if point.shape != (3,) or normal.shape != (3,) or not np.all(np.isfinite(np.r_[point, normal, k, b])):
            raise UserError(f"{what} (point_m and normal must be 3 finite numbers each); rerun `mjfinger run`")
        if abs(float(np.linalg.norm(normal)) - 1.0) > 1e-6 or not k > 0 or not b >= 0:
            raise UserError(f"{what} (a unit normal, stiffness > 0, damping >= 0); rerun `mjfinger run`")
        return cls(point, normal, k, b)

    def scaled(self, s: float) -> PlateFixture:
        """The same fixture with stiffness and damping times s (load.force_scale):
        the same motion then produces s times the force."""
        return dataclasses.replace(self, stiffness=self.stiffness * s, damping=self.damping * s)


def plate_force(pen, rate, stiffness: float, damping: float):
    """The fixture law [N] (module doc): max(0, k p + b dp/dt) where the pad touches
    (penetration p > 0 [m], its rate [m/s]), else 0; scalars or arrays."""
    return np.where(pen > 0, plate_actuator_force(pen, rate, stiffness, damping), 0.0)


def plate_actuator_force(pen, rate, stiffness: float, damping: float):
    """The law of the model's `plate` actuator [N]: clamp(k p + b dp/dt, 0, inf), which
    (unlike `plate_force`) can push before contact, within (b/k) |dp/dt| of the plate."""
    return np.maximum(0.0, stiffness * pen + damping * rate)


class FingertipLoad:
    """Evaluates the external fingertip force and its generalized force for a finger.

    fixture: a PlateFixture or None; prescribed: (T, 3) world-frame force [N] at the
    `fingertip` site, or None. At most one of the two. prescribed_point: (T, 3) the
    world point [m] on the distal phalanx where the prescribed force acts instead of the
    fingertip site (an OpenSim ExternalForce), or None.
    """

    def __init__(self, finger, *, fixture: PlateFixture | None = None, prescribed: np.ndarray | None = None,
                 prescribed_point: np.ndarray | None = None):
        if fixture is not None and prescribed is not None:
            raise ValueError("give either a fixture or a prescribed force, not both")
        if prescribed_point is not None and (prescribed is None or np.shape(prescribed_point) != np.shape(prescribed)):
            raise ValueError("prescribed_point needs a prescribed force of the same shape (T, 3)")
        self.finger, self.fixture, self.prescribed = finger, fixture, prescribed
        self.prescribed_point = prescribed_point
        m = finger.model
        self.pad_geom = m.geom("fingertip_pad").id
        self.tip_site = m.site("fingertip").id
        self.distal_body = m.body("distal").id
        self.pad_radius = float(m.geom_size[self.pad_geom][0])
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))

    @property
    def active(self) -> bool:
        """Whether there is a load: a plate fixture or a prescribed force."""
        return self.fixture is not None or self.prescribed is not None

    def evaluate(self, frame: int) -> tuple[np.ndarray, np.ndarray, float]:
        """Force [N] (3,), its point of application [m] (3,) and the penetration [m]
        at the finger's current state (kinematics must be up to date; qvel set)."""
        d = self.finger.data
        if self.prescribed is not None:
            point = d.site_xpos[self.tip_site] if self.prescribed_point is None else self.prescribed_point[frame]
            return self.prescribed[frame].copy(), point.copy(), 0.0
        if self.fixture is None:
            return np.zeros(3), d.site_xpos[self.tip_site].copy(), 0.0
        fx = self.fixture
        c = d.geom_xpos[self.pad_geom]
        pen = self.pad_radius - float(fx.normal @ (c - fx.point))
        point = c - self.pad_radius * fx.normal
        if pen <= 0:
            return np.zeros(3), point, pen
        mujoco.mj_jac(self.finger.model, d, self._jacp, self._jacr, c, self.distal_body)
        pen_rate = -float(fx.normal @ (self._jacp @ d.qvel))
        mag = float(plate_force(pen, pen_rate, fx.stiffness, fx.damping))
        return mag * fx.normal, point, pen

    def plate_forces(self, pad_centre: np.ndarray, pad_jac: np.ndarray, qvel: np.ndarray):
        """The fixture law for many frames at once: pad centres [m] (T, 3), translational
        Jacobians of the pad centre (T, 3, nv), qvel (T, nv) -> force [N] (T, 3), point
        [m] (T, 3), penetration [m] (T,), generalized force J^T f [N m] (T, nv). The
        same law as `evaluate` (the force acts at the pad's lowest point; the moment of
        the offset along the normal is zero, so J at the centre gives J^T f)."""
        fx = self.fixture
        pen = self.pad_radius - (pad_centre - fx.point) @ fx.normal
        point = pad_centre - self.pad_radius * fx.normal
        rate = -np.einsum("tij,tj,i->t", pad_jac, qvel, fx.normal)
        mag = plate_force(pen, rate, fx.stiffness, fx.damping)
        force = mag[:, None] * fx.normal
        # J^T f at the contact point = J^T f at the centre (offset parallel to f, no moment)
        return force, point, pen, np.einsum("tij,ti->tj", pad_jac, force)

    def generalized(self, force: np.ndarray, point: np.ndarray) -> np.ndarray:
        """J^T f [N m] (nv,) for a force at a point of the distal phalanx."""
        mujoco.mj_jac(self.finger.model, self.finger.data, self._jacp, self._jacr, point, self.distal_body)
        return self._jacp.T @ force


def external_load_in_world(finger, q: np.ndarray, ext) -> tuple[np.ndarray, np.ndarray]:
    """An OpenSim ExternalForce (mjfinger.io.external_loads) in the world frame at the
    postures q [rad] (T, 4): force [N] and point [m] (T, 3). A vector in `distal` turns
    with the distal phalanx; a point in `distal` moves with it."""
    dist = finger.model.body("distal").id
    force, point = np.array(ext.force, dtype=float), np.array(ext.point, dtype=float)
    if "distal" in (ext.force_frame, ext.point_frame):
        for k, qk in enumerate(q):
            finger.set_posture(qk)
            R, x = finger.data.xmat[dist].reshape(3, 3), finger.data.xpos[dist]
            if ext.force_frame == "distal":
                force[k] = R @ ext.force[k]
            if ext.point_frame == "distal":
                point[k] = x + R @ ext.point[k]
    return force, point


# ---------------------------------------------------------------------------
# The load as MuJoCo elements (compiled replay, mujoco.rollout)
# ---------------------------------------------------------------------------
# Every run model carries the load as actuators, so that MuJoCo alone can step the
# finger with it (replay with mujoco.rollout, or a user's own simulation of model.xml):
#   plate   a site actuator on the pad centre measured in the plate's frame (z = normal):
#           force along the normal clamp(k (r - s) - b ds/dt, 0, inf), s the pad centre's
#           height above the plate, r the pad radius - the law above wherever the pad
#           touches; before first contact it can push within (b/k) |ds/dt| of the plate,
#           where the explicit law gives 0 (replay reports the difference it made);
#   tip_x, tip_y, tip_z  motors on the fingertip site along the world axes: a prescribed
#           force is their controls.
LOAD_ACTUATORS = ("plate", "tip_x", "tip_y", "tip_z")
_LOAD_SITES = ('<site name="load_frame" pos="0 0 0" size="0.002" group="5" />'
               '<site name="world_axes" pos="0 0 0" size="0.002" group="5" />')
_LOAD_ACTS = ('<general name="plate" site="pad_centre" refsite="load_frame" gear="0 0 1 0 0 0" gainprm="0" '
              'biastype="affine" biasprm="0 0 0" forcelimited="true" forcerange="0 1e9" />'
              + "".join(f'<general name="tip_{ax}" site="fingertip" refsite="world_axes" gear="{g}" />'
                        for ax, g in (("x", "1 0 0 0 0 0"), ("y", "0 1 0 0 0 0"), ("z", "0 0 1 0 0 0"))))
_LOAD_SENSORS = ('<sensor><actuatorfrc name="plate_force" actuator="plate" />'
                 '<actuatorpos name="plate_height" actuator="plate" /><actuatorvel name="plate_rate" actuator="plate" />'
                 '</sensor>')


def with_load_elements(xml: str) -> str:
    """The MJCF text with the load's sites, actuators and force sensor added (all inert
    until `set_load_elements` gives them the run's load)."""
    pad = '<site name="pad_centre" pos="0 0 0" size="0.001" group="5" />'
    i = xml.index('<geom name="fingertip_pad"')
    xml = xml[:i] + pad + xml[i:]
    xml = xml.replace("<worldbody>", "<worldbody>" + _LOAD_SITES, 1)
    xml = xml.replace("</actuator>", _LOAD_ACTS + "</actuator>", 1)
    return xml.replace("</mujoco>", _LOAD_SENSORS + "</mujoco>", 1)


def set_load_elements(model: mujoco.MjModel, fixture: PlateFixture | None) -> None:
    """Place the pad-centre site on the pad and give the plate actuator the fixture's pose
    and law (or none: zero force)."""
    pad = model.geom("fingertip_pad").id
    model.site_pos[model.site("pad_centre").id] = model.geom_pos[pad]
    unpin_load_sites(model)
    plate = model.actuator("plate").id
    if fixture is None:
        model.actuator_biasprm[plate, :3] = 0.0
        return
    frame = model.site("load_frame").id
    model.site_pos[frame] = fixture.point
    quat = np.zeros(4)
    mujoco.mju_quatZ2Vec(quat, np.asarray(fixture.normal, dtype=float))
    model.site_quat[frame] = quat
    r = float(model.geom_size[pad][0])
    model.actuator_biasprm[plate, :3] = (fixture.stiffness * r, -fixture.stiffness, -fixture.damping)


def unpin_load_sites(model: mujoco.MjModel) -> None:
    """Let the load's sites sit where site_pos puts them. Compiled at their body's origin,
    MuJoCo flags them 'sameframe' and then places them at the origin whatever site_pos
    says: the plate actuator measured its height from the world origin to the pad body's
    origin, not from the plate to the pad (14 N of plate force where the run had 1 N).
    A run model written before this fix carries the flags, so its readers call this too."""
    for name in ("pad_centre", "load_frame"):
        model.site_sameframe[model.site(name).id] = 0


def silence_load_elements(model: mujoco.MjModel) -> None:
    """Make the plate actuator exert nothing (a replay that applies the load itself)."""
    if has_element(model, "actuator", "plate"):
        model.actuator_biasprm[model.actuator("plate").id, :3] = 0.0


def make_load(params: ParameterSet, finger: Finger, traj: Trajectory) -> tuple[FingertipLoad, PlateFixture | None]:
    """The fingertip load of an experiment's parameters and trajectory: the plate fixture (load.kind =
    plate), a force fixed in the distal phalanx (finger_frame), the trajectory's tip_f*_N
    columns or an OpenSim ExternalForce, or none; each scaled by load.force_scale."""
    scale = float(params.value("load.force_scale"))
    if traj.external is not None:  # an OpenSim ExternalForce: its own point on the distal phalanx
        force, point = external_load_in_world(finger, traj.q, traj.external)
        _check_tip_force(np.linalg.norm(force, axis=1).max() * scale, scale, "the ExternalForce")
        _check_on_distal(finger, traj.q, point)
        return FingertipLoad(finger, prescribed=force * scale, prescribed_point=point), None
    if traj.tip_force is not None:
        _check_tip_force(np.linalg.norm(traj.tip_force, axis=1).max() * scale, scale, "the trajectory's tip_f*_N columns")
        return FingertipLoad(finger, prescribed=traj.tip_force * scale), None
    kind = params.value("load.kind") if "load.kind" in params else "none"
    if kind == "none":
        return FingertipLoad(finger), None
    if kind == "plate":
        # place the plate (normal up, world z) so that the final posture compresses the
        # pulp by target/k: the static force is then the target (before force_scale)
        k, b = params.si("load.stiffness_N_per_m"), params.si("load.damping_Ns_per_m")
        target = params.si("load.target_force_N")
        if not k > 0:
            raise UserError(f"load.stiffness_N_per_m = {k:g}: expected a positive pulp stiffness in N/m")
        if b < 0 or target < 0:
            raise UserError("load.damping_Ns_per_m and load.target_force_N must be >= 0")
        _check_tip_force(target * scale, scale, "load.target_force_N")
        probe = FingertipLoad(finger)
        if target / k > probe.pad_radius:  # the plate would stand inside the distal phalanx
            raise UserError(f"load.target_force_N / load.stiffness_N_per_m = {target:g} N / {k:g} N/m: the pulp would be "
                            f"compressed {1e3 * target / k:.3g} mm, more than the pad's radius ({1e3 * probe.pad_radius:.3g} mm); "
                            "expected a stiffer pulp or a smaller force")
        finger.set_posture(traj.q[-1])
        c = finger.data.geom_xpos[probe.pad_geom].copy()
        direction = params.value("load.direction") if "load.direction" in params else "vertical"
        if direction == "vertical":
            normal = np.array([0.0, 0.0, 1.0])
        elif direction == "pad_normal":  # plate square to the pulp: force along the distal dorsal axis
            dist = finger.model.body("distal").id
            normal = finger.data.xmat[dist].reshape(3, 3)[:, 2].copy()
        else:
            raise InputFileError(f"load.direction = {direction!r}; expected one of {', '.join(LOAD_DIRECTIONS)}")
        # surface point: the pad's lowest point at the final posture, moved into the pad by target/k
        point = c - (probe.pad_radius - target / k) * normal
        fixture = PlateFixture(point=point, normal=normal, stiffness=k, damping=b).scaled(scale)
        return FingertipLoad(finger, fixture=fixture), fixture
    if kind == "finger_frame":
        # force fixed in the distal phalanx frame: normal pushes the pad dorsally (+z),
        # tangential opposes the pad's ulnar travel (+y, radial)
        local = np.array([0.0, params.si("load.tangential_N"), params.si("load.normal_N")]) * scale
        _check_tip_force(float(np.linalg.norm(local)), scale, "load.normal_N and load.tangential_N")
        dist = finger.model.body("distal").id
        forces = np.zeros((len(traj.t), 3))
        for i, q in enumerate(traj.q):
            finger.set_posture(q)
            forces[i] = finger.data.xmat[dist].reshape(3, 3) @ local
        return FingertipLoad(finger, prescribed=forces), None
    raise InputFileError(f"load.kind = {kind!r}; expected none, plate or finger_frame")


def _check_tip_force(largest_N: float, scale: float, what: str) -> None:
    """The fingertip force a run applies, after load.force_scale, within the domain of a
    human fingertip force (load.target_force_N's): the scale must not carry it past."""
    f_max = tip_force_max()
    if not largest_N <= f_max:
        raise UserError(f"load.force_scale = {scale:g}: {what} scaled reach {largest_N:.4g} N at the fingertip; expected at "
                        f"most {f_max:g} N (the domain of load.target_force_N, parameters.toml)")


def _check_on_distal(finger: Finger, q: np.ndarray, point: np.ndarray) -> None:
    """An ExternalForce's point (T, 3) [m] on the distal phalanx: within the phalanx's
    length (its origin to the fingertip) of the fingertip at every frame."""
    tip = finger.model.site("fingertip").id
    length = float(np.linalg.norm(finger.model.site_pos[tip]))  # the fingertip site in the distal frame
    for k, qk in enumerate(q):
        finger.set_posture(qk)
        d = float(np.linalg.norm(point[k] - finger.data.site_xpos[tip]))
        if not d <= length:
            raise UserError(f"the ExternalForce's point at frame {k} lies {1e3 * d:.4g} mm from the fingertip; expected a point "
                            f"on the distal phalanx, within its length ({1e3 * length:.3g} mm) of the tip")
