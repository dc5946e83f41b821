"""Joint reaction forces: the force each joint transmits (MP, PIP, DIP).

For each segment b, from the fingertip inward (Newton's second law),

    R_b = m_b (a_b - g) + R_child - T_b - F_ext,b

where R_b is the force the proximal neighbour exerts on b through its proximal joint
[N, world frame], a_b the acceleration of b's centre of mass, T_b the net force of
all tendon tensions on b, and F_ext the fingertip load (distal segment only).
T_b follows the tendons along their MuJoCo paths (sites and wrap tangent points):
each path point is pulled toward its neighbours by the tension, and points in the
same body cancel. The MP reaction is taken on the proximal phalanx together with the
near-massless link between the two MP hinges (tendon sites on the link load the MP).

The tension of each path is the solved tendon force, except FDP when the LU origin
rides on FDP (model.lu_origin = fdp): the FDP segment distal to the lumbrical origin
carries F_FDP - F_LU, consistent with the moment arms of eq. (4i).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from mjfinger import TENDONS

SEGMENTS = ("distal", "middle", "proximal")
REACTION_NAMES = ("DIP", "PIP", "MP")


@dataclasses.dataclass
class PathRecord:
    """What the reactions need of T frames, recorded from MuJoCo: the tendon paths
    (wrap_obj (T, P), wrap_xpos [m] (T, P, 3), points per tendon (T, ntendon), padded to
    the model's capacity) and the accelerations of the distal, middle, proximal and link
    bodies (T, 4, 6) (angular, linear; they include -g). With `index` (T,) the arrays hold
    U distinct states instead, frame k's at row index[k] (record_motion's distinct_states)."""

    obj: np.ndarray
    pts: np.ndarray
    num: np.ndarray
    acc: np.ndarray
    pulls: np.ndarray | None = None  # (T, ntendon, 3, 3) net force per unit tension (ReactionSolver._unit_pulls), once computed
    index: np.ndarray | None = None  # (T,) the row of each frame, where the rows are distinct states

    def of_frames(self, x: np.ndarray) -> np.ndarray:
        """An array of this record's rows (obj, pts, num, acc, pulls) as one row per frame."""
        return x if self.index is None else x[self.index]


class ReactionSolver:
    """Computes joint reactions on a spatial-tendon Finger (mjfinger.model.finger.Finger)."""

    GEOMETRY_BATCH = 512  # frames whose path geometry is processed together

    def __init__(self, finger):
        self.finger = finger
        m = finger.model
        bid = lambda n: m.body(n).id
        self.body = {s: bid(s) for s in SEGMENTS}
        self.link = bid("mp_link")
        # group bodies: MP reaction acts on proximal + link
        self.group_of = {self.body["distal"]: "distal", self.body["middle"]: "middle",
                         self.body["proximal"]: "proximal", self.link: "proximal"}
        self._acc = np.zeros(6)
        # Static layout of the data paths: MuJoCo lists every tendon's points in model
        # order, sites always present (in path order), tangent points only while wrapping.
        tids = list(range(m.ntendon))
        self._site_bodies = np.array([m.site_bodyid[m.wrap_objid[w]] for t in tids
                                      for w in range(m.tendon_adr[t], m.tendon_adr[t] + m.tendon_num[t])
                                      if m.wrap_type[w] == int(mujoco.mjtWrap.mjWRAP_SITE)], dtype=np.int64)
        self._geom_body = np.asarray(m.geom_bodyid, dtype=np.int64)
        self._group_index = np.full(m.nbody, -1, dtype=np.int64)  # body -> 0 distal, 1 middle, 2 proximal
        for b, g in self.group_of.items():
            self._group_index[b] = SEGMENTS.index(g)
        self._order = np.asarray(finger.tendon_ids)  # TENDONS order -> model tendon id
        self.acc_bodies = [self.body[s] for s in SEGMENTS] + [self.link]
        self._acc_mass = np.array([m.body_mass[b] for b in self.acc_bodies])

    def path_layout(self) -> tuple[np.ndarray, np.ndarray]:
        """(the body of each site point of the paths, in path order; each body's segment
        group, 0 distal, 1 middle, 2 proximal or -1 none), int32: what the compiled loop
        needs to reduce the paths to unit pulls as _unit_pulls does."""
        return self._site_bodies.astype(np.int32), self._group_index.astype(np.int32)

    def _tensions(self, F: np.ndarray, lu_origin: str) -> np.ndarray:
        """Path tensions in model tendon order (..., ntendon) from F (..., 11): FDP
        distal to the LU origin carries F_FDP - F_LU when LU rides on FDP."""
        tm = np.zeros(F.shape[:-1] + (self.finger.model.ntendon,))
        tm[..., self._order] = F
        if lu_origin == "fdp":
            tm[..., self._order[TENDONS.index("FDP")]] -= F[..., TENDONS.index("LU")]
        return tm

    def _paths_now(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The current data paths, padded to the model's capacity: wrap_obj (P,),
        wrap_xpos (P, 3), points per tendon (ntendon,)."""
        d = self.finger.data
        return d.wrap_obj.ravel().copy(), d.wrap_xpos.reshape(-1, 3).copy(), d.ten_wrapnum.copy()

    def _net_forces(self, obj: np.ndarray, pts: np.ndarray, num: np.ndarray, tension: np.ndarray) -> np.ndarray:
        """Net tendon force [N] on each segment group (B, 3, 3) (distal, middle,
        proximal; world frame) from B recorded paths: obj (B, P), pts [m] (B, P, 3),
        num (B, ntendon), tension [N] (B, ntendon) (see _unit_pulls)."""
        return np.einsum("bn,bngc->bgc", tension, self._unit_pulls(obj, pts, num))

    def _unit_pulls(self, obj: np.ndarray, pts: np.ndarray, num: np.ndarray) -> np.ndarray:
        """Net force on each segment group per newton of each tendon's tension (B,
        ntendon, 3, 3) (model tendon order; distal, middle, proximal; world frame) from B
        recorded paths. Each path point is pulled toward its neighbours by the tension; a
        piece i -> i + 1 pulls its first point forward and its second back, so only pieces
        that leave a group move its net force (points of one body carry the wrap arcs
        between them). It depends on the motion alone: the tensions enter linearly."""
        nt = num.shape[1]
        used = int(np.max(np.sum(num, axis=1), initial=0))  # the paths are packed: the rest is padding
        obj, pts = obj[:, :used], pts[:, :used]
        B, P = obj.shape
        end = np.cumsum(num, axis=1)  # (B, nt): one past each tendon's last point
        # (B, P): tendon of each point (the number of tendons ending at or before it); nt = padding
        tendon = np.sum(np.arange(P)[None, :, None] >= end[:, None, :], axis=2)
        body = np.full((B, P), -1, dtype=np.int64)
        is_site = (obj == -1) & (tendon < nt)
        if not np.all(is_site.sum(axis=1) == len(self._site_bodies)):
            raise RuntimeError("tendon path layout differs from the model's sites")
        body[is_site] = np.tile(self._site_bodies, B)
        on_geom = (obj >= 0) & (tendon < nt)
        body[on_geom] = self._geom_body[obj[on_geom]]
        group = np.where(body >= 0, self._group_index[np.maximum(body, 0)], len(SEGMENTS))
        group[group < 0] = len(SEGMENTS)
        same = (tendon[:, :-1] == tendon[:, 1:]) & (tendon[:, :-1] < nt)  # (B, P-1)
        e = pts[:, 1:] - pts[:, :-1]
        L = np.sqrt(e[..., 0] * e[..., 0] + e[..., 1] * e[..., 1] + e[..., 2] * e[..., 2])  # in order, as the C loop sums
        live = same & (L > 1e-12)
        pull = (e * np.where(live, 1.0 / np.where(live, L, 1.0), 0.0)[..., None]).reshape(-1, 3)  # unit vectors
        G = len(SEGMENTS) + 1
        base = (np.arange(B)[:, None] * (nt + 1) + np.minimum(tendon[:, :-1], nt)) * G  # (frame, tendon) of each piece
        first, second = (base + group[:, :-1]).ravel(), (base + group[:, 1:]).ravel()  # ... and the groups of its ends
        size = B * (nt + 1) * G
        net = np.stack([np.bincount(first, pull[:, c], minlength=size) - np.bincount(second, pull[:, c], minlength=size)
                        for c in range(3)], axis=1).reshape(B, nt + 1, G, 3)
        return net[:, :nt, : len(SEGMENTS)]

    def path_point_forces(self, F: np.ndarray, *, lu_origin: str = "fdp") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Forces of the tensions F [N] (11,) on the points of every tendon path, current
        state: points [m] (N, 3), forces [N] (N, 3), body id of each point (N,). A
        point-by-point form of what _net_forces sums (for checks and plots)."""
        m, d = self.finger.model, self.finger.data
        tension = self._tensions(np.asarray(F, dtype=float), lu_origin)
        num = d.ten_wrapnum
        n = int(num.sum())
        obj = d.wrap_obj.ravel()[:n]
        pts = d.wrap_xpos.reshape(-1, 3)[:n].copy()
        tendon = np.repeat(np.arange(m.ntendon), num)
        body = np.full(n, -1, dtype=np.int64)
        body[obj == -1] = self._site_bodies
        body[obj >= 0] = self._geom_body[obj[obj >= 0]]
        force = np.zeros_like(pts)
        for i in np.nonzero(tendon[:-1] == tendon[1:])[0]:
            e = pts[i + 1] - pts[i]
            L = np.linalg.norm(e)
            if L > 1e-12:
                force[i] += tension[tendon[i]] * e / L
                force[i + 1] -= tension[tendon[i]] * e / L
        return pts, force, body

    def tendon_forces_on_segments(self, F: np.ndarray, *, lu_origin: str = "fdp") -> dict[str, np.ndarray]:
        """Net tendon force [N] on each segment group (world frame), current state."""
        obj, pts, num = self._paths_now()
        net = self._net_forces(obj[None], pts[None], num[None], self._tensions(np.asarray(F, dtype=float), lu_origin)[None])[0]
        return {s: net[i] for i, s in enumerate(SEGMENTS)}

    def _accelerations_now(self, out: np.ndarray) -> None:
        """Accelerations of the distal, middle, proximal and link bodies into out
        (4, 6) (angular, linear), current state (after mj_inverse); they include -g."""
        m, d = self.finger.model, self.finger.data
        mujoco.mj_rnePostConstraint(m, d)  # fills cacc (which includes -gravity)
        acc, body_obj = mujoco.mj_objectAcceleration, mujoco.mjtObj.mjOBJ_BODY
        for i, b in enumerate(self.acc_bodies):
            acc(m, d, body_obj, b, out[i], 0)

    def _inertial(self, acc: np.ndarray) -> np.ndarray:
        """m (a - g) [N] of each segment group (..., 3, 3) from accelerations (..., 4, 6):
        the link's is added to the proximal phalanx's."""
        f = self._acc_mass[:, None] * acc[..., 3:]
        return np.concatenate([f[..., :2, :], f[..., 2:3, :] + f[..., 3:4, :]], axis=-2)

    def _inertial_now(self) -> np.ndarray:
        """m (a - g) [N] of each segment group (3, 3), current state (after mj_inverse)."""
        acc = np.zeros((4, 6))
        self._accelerations_now(acc)
        return self._inertial(acc)

    @staticmethod
    def _chain(inertial: np.ndarray, tendon: np.ndarray, tip_force: np.ndarray) -> np.ndarray:
        """Newton's law segment by segment from the tip: (B, 3, 3) inertial and tendon
        forces, (B, 3) tip force -> reactions (B, 3, 3) in DIP, PIP, MP order."""
        R = np.zeros_like(inertial)
        child = np.zeros_like(tip_force)
        for i in range(3):
            ext = tip_force if i == 0 else 0.0
            R[:, i] = inertial[:, i] + child - tendon[:, i] - ext
            child = R[:, i]
        return R

    def reactions(self, F: np.ndarray, tip_force: np.ndarray, *, lu_origin: str = "fdp") -> dict[str, np.ndarray]:
        """Joint reaction forces {MP, PIP, DIP} [N] (3,) on the distal side of each joint,
        world frame. The finger's data must hold qpos, qvel, qacc of the frame with
        kinematics evaluated (e.g. right after mj_inverse)."""
        inertial = self._inertial_now()
        T = self.tendon_forces_on_segments(F, lu_origin=lu_origin)
        tendon = np.stack([T[s] for s in SEGMENTS])
        R = self._chain(inertial[None], tendon[None], np.asarray(tip_force, dtype=float)[None])[0]
        return {name: R[i] for i, name in enumerate(REACTION_NAMES)}

    def new_record(self, n: int) -> PathRecord:
        """Room for n frames of paths and body accelerations (uninitialised: record_frame, or
        the C loop, fills every element of every frame)."""
        obj0, pts0, num0 = self._paths_now()
        return PathRecord(np.empty((n, len(obj0)), dtype=obj0.dtype), np.empty((n,) + pts0.shape),
                          np.empty((n, len(num0)), dtype=num0.dtype), np.empty((n, 4, 6)))

    def record_frame(self, rec: PathRecord, k: int) -> None:
        """Frame k of rec from the current state (right after mj_inverse): the tendon
        paths MuJoCo computed and the segments' accelerations."""
        d = self.finger.data
        self._accelerations_now(rec.acc[k])
        rec.obj[k], rec.pts[k], rec.num[k] = d.wrap_obj.reshape(-1), d.wrap_xpos.reshape(-1, 3), d.ten_wrapnum

    def reactions_from_record(self, rec: PathRecord, F: np.ndarray, tip_force: np.ndarray, *,
                              lu_origin: str = "fdp") -> np.ndarray:
        """Reactions [N] (T, 3, 3) (DIP, PIP, MP; world frame) from T recorded frames, the
        tendon forces F [N] (T, 11) and the tip force [N] (T, 3); the geometry is done for
        all frames at once. Frames with a non-finite force give NaN."""
        good = np.all(np.isfinite(F), axis=1)
        tension = self._tensions(np.where(good[:, None], F, 0.0), lu_origin)
        if rec.pulls is None:  # once per record: a reused motion record brings its pulls along
            rows = len(rec.obj)
            pulls = np.zeros((rows, self.finger.model.ntendon, 3, 3))
            for s in range(0, rows, self.GEOMETRY_BATCH):  # bounded temporaries whatever the chunk
                e = slice(s, s + self.GEOMETRY_BATCH)
                pulls[e] = self._unit_pulls(rec.obj[e], rec.pts[e], rec.num[e])
            rec.pulls = pulls
        net = np.einsum("bn,bngc->bgc", tension, rec.of_frames(rec.pulls))
        R = self._chain(self._inertial(rec.of_frames(rec.acc)), net, tip_force)
        R[~good] = np.nan
        return R

    def reactions_over_frames(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, F: np.ndarray,
                              tip_force: np.ndarray, *, lu_origin: str = "fdp") -> np.ndarray:
        """Reactions [N] (T, 3, 3) (DIP, PIP, MP; world frame) for T frames: q [rad],
        v [rad/s], a [rad/s^2] (T, 4) in JOINTS order, F [N] (T, 11), tip_force [N]
        (T, 3). Per frame MuJoCo gives the state and the paths (record_frame); the run
        records them in its inverse-dynamics pass instead (mjfinger.dynamics.inverse)."""
        f = self.finger
        m, d = f.model, f.data
        rec = self.new_record(len(q))
        d_qpos, d_qvel, d_qacc = d.qpos, d.qvel, d.qacc
        qadr, dof = f.qadr, f.dofadr
        for k in range(len(q)):
            d_qpos[qadr], d_qvel[dof], d_qacc[dof] = q[k], v[k], a[k]
            mujoco.mj_inverse(m, d)
            self.record_frame(rec, k)
        return self.reactions_from_record(rec, F, tip_force, lu_origin=lu_origin)
