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

import mujoco
import numpy as np

from mjfinger import TENDONS

SEGMENTS = ("distal", "middle", "proximal")
REACTION_NAMES = ("DIP", "PIP", "MP")


class ReactionSolver:
    """Computes joint reactions on a spatial-tendon Finger (mjfinger.model.Finger)."""

    def __init__(self, finger):
        self.finger = finger
        m = finger.model
        bid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)
        self.body = {s: bid(s) for s in SEGMENTS}
        self.link = bid("mp_link")
        # group bodies: MP reaction acts on proximal + link
        self.group_of = {self.body["distal"]: "distal", self.body["middle"]: "middle",
                         self.body["proximal"]: "proximal", self.link: "proximal"}
        self._acc = np.zeros(6)
        # the model's path definition, to attach each data path point to a body
        self._paths = []
        for t in finger.tendon_ids:
            adr, num = m.tendon_adr[t], m.tendon_num[t]
            self._paths.append([(int(m.wrap_type[w]), int(m.wrap_objid[w])) for w in range(adr, adr + num)])

    def _path_points(self, k: int) -> list[tuple[np.ndarray, int]]:
        """Data path of tendon index k: (point [m], body id) list, proximal to distal."""
        m, d = self.finger.model, self.finger.data
        t = self.finger.tendon_ids[k]
        adr, num = d.ten_wrapadr[t], d.ten_wrapnum[t]
        # MuJoCo 4 exposes these as (n, 2) and (n, 6) pairs: flatten to one entry per point
        objs = d.wrap_obj.ravel()[adr : adr + num]
        pts = d.wrap_xpos.reshape(-1, 3)[adr : adr + num]
        sites = [oid for typ, oid in self._paths[k] if typ == int(mujoco.mjtWrap.mjWRAP_SITE)]
        out, si = [], 0
        for obj, x in zip(objs, pts):
            if obj == -1:  # a site, in model order
                out.append((x.copy(), int(m.site_bodyid[sites[si]])))
                si += 1
            elif obj >= 0:  # a tangent point on wrap geom `obj`
                out.append((x.copy(), int(m.geom_bodyid[obj])))
        return out

    def tendon_forces_on_segments(self, F: np.ndarray, *, lu_origin: str = "fdp") -> dict[str, np.ndarray]:
        """Net tendon force [N] on each segment group (world frame), current state."""
        tension = np.array(F, dtype=float).copy()
        if lu_origin == "fdp":
            tension[TENDONS.index("FDP")] -= tension[TENDONS.index("LU")]
        net = {s: np.zeros(3) for s in SEGMENTS}
        for k in range(len(TENDONS)):
            if tension[k] == 0.0:
                continue
            pts = self._path_points(k)
            for i, (x, b) in enumerate(pts):
                g = self.group_of.get(b)
                if g is None:
                    continue  # hand (fixed) or world
                f = np.zeros(3)
                for j in (i - 1, i + 1):
                    if 0 <= j < len(pts):
                        seg = pts[j][0] - x
                        L = np.linalg.norm(seg)
                        if L > 1e-12:
                            f += seg / L
                net[g] += tension[k] * f
        return net

    def reactions(self, F: np.ndarray, tip_force: np.ndarray, *, lu_origin: str = "fdp") -> dict[str, np.ndarray]:
        """Joint reaction forces {MP, PIP, DIP} [N] (3,) on the distal side of each joint,
        world frame. The finger's data must hold qpos, qvel, qacc of the frame with
        kinematics evaluated (e.g. right after mj_inverse)."""
        m, d = self.finger.model, self.finger.data
        mujoco.mj_rnePostConstraint(m, d)  # fills cacc (which includes -gravity)
        T = self.tendon_forces_on_segments(F, lu_origin=lu_origin)
        out, R_child = {}, np.zeros(3)
        for seg, name in zip(SEGMENTS, REACTION_NAMES):
            b = self.body[seg]
            mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, b, self._acc, 0)
            inertial = m.body_mass[b] * self._acc[3:]  # m (a - g): cacc carries -g
            if seg == "proximal":
                mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, self.link, self._acc, 0)
                inertial = inertial + m.body_mass[self.link] * self._acc[3:]
            ext = tip_force if seg == "distal" else 0.0
            R = inertial + R_child - T[seg] - ext
            out[name] = R
            R_child = R
        return out
