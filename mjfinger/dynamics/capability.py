"""What the finger can do: its feasible fingertip force set (Valero-Cuevas et al. 1998).

At a posture q, static (no gravity, no inertia), the tendon tensions F (11) and the
hood shares P (3) of mjfinger.dynamics.tendon_qp must satisfy

    W(q)^T F + M_p(q) = J(q)^T f     (the joint moments hold the fingertip force; M_p the
                                      passive joint moments, 0 in the paper's model)
    eqs. (14a)-(14d) with eps (13b) at q, the alpha bounds (as P = alpha F),
    0 <= F_m <= F_max,m = PCSA_m x specific tension,  bands F >= 0,

where f [N] (3,) is the force of the finger on the environment at the `fingertip` site,
in the world frame of models/index_finger.xml (palm elevation from hand.*), and J the
site's translational Jacobian (3, 4). The feasible set of f is a convex polytope: the
projection of the polytope in (F, P, f). Two different questions, one LP each (HiGHS):

- `max_along(d)`: the largest force that points along d - max s with f = s d (f held to
  the line by two equality rows). This is what "the finger can push X N along d" means,
  and what `capability --direction`, `max_force_N` and `capability_share` report.
- `support(n)`: the polytope's support value max n . f with f free; its maximiser points
  off n in general (13.4 N support along +y at (15, -5, 30, 10) deg, where the largest
  force along +y is 4.05 N). It builds the polytope and is reported as `support_N`.

`polytope()` is the projection, exact: the convex-hull method of projection (Lassez &
Lassez 1992) - extreme points found by LPs, their hull (Qhull), each facet confirmed by
an LP in its normal direction or a new extreme point added - never sampling.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import scipy.sparse as sp

from mjfinger import JOINTS, MUSCLES, TENDON_INDEX, TENDONS
from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet
from mjfinger.dynamics.analysis_model import static_finger
from mjfinger.dynamics.extensor import ALPHAS, N_F, ExtensorMechanism
from mjfinger.dynamics.qp_problem import frame_bounds, qp_matrices
from mjfinger.model.finger import MODEL_FILES, spatial_model
from mjfinger.model.readings import band_epsilons, moment_arm_function, relaxed_epsilons

T = TENDON_INDEX
# anatomical directions in the distal phalanx's frame: x along the phalanx (distal),
# flexion turns x toward -z (palmar), +y radial (mjfinger.model.contact)
ANATOMICAL = {"palmar": (0, 0, -1), "dorsal": (0, 0, 1), "radial": (0, 1, 0), "ulnar": (0, -1, 0),
              "distal": (1, 0, 0), "proximal": (-1, 0, 0)}


@dataclasses.dataclass
class DirectionResult:
    """The largest fingertip force that points along a unit direction d, and the tendon
    state that gives it: the largest s [N] with f = s d in the feasible set (the ray from
    the origin along d meets the polytope's boundary at s d)."""

    max_force_N: float  # s; negative when even the origin is not feasible and the line meets the set behind it
    direction_world: np.ndarray  # d (3,), unit
    force_N: np.ndarray  # the force at the optimum (3,), = max_force_N * direction_world
    tendon_forces_N: np.ndarray  # (11,) TENDONS order
    alphas: dict[str, float]
    binding: list[str]  # muscles at their strength


@dataclasses.dataclass
class SupportResult:
    """The polytope's support value along a unit normal n: max n . f over the feasible
    set with f free to point anywhere [N], and the force that attains it. This is not a
    force along n (the maximiser points off n in general): it is the offset of the
    supporting plane normal to n, what the polytope's facets are made of."""

    support_N: float  # max n . f
    normal_world: np.ndarray  # n (3,), unit
    force_N: np.ndarray  # the maximiser f (3,): any direction
    tendon_forces_N: np.ndarray  # (11,) TENDONS order
    alphas: dict[str, float]
    binding: list[str]


def _unit(direction: np.ndarray) -> np.ndarray:
    d = np.asarray(direction, dtype=float)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or not np.any(d):
        raise UserError("--direction: expected a finite, non-zero direction x,y,z")
    d = d / np.max(np.abs(d))  # first scaled to 1: the norm of 1e308,1e308,0 would overflow
    return d / float(np.linalg.norm(d))


class CapabilityProblem:
    """The linear programmes of one posture. q: joint angles [rad] (4,)."""

    def __init__(self, params: ParameterSet, q: np.ndarray, *, source: str | None = None):
        self.params = params
        source = source or params.value("model.moment_arm_source")
        if source != params.value("model.moment_arm_source"):
            params = params.with_overrides({"model.moment_arm_source": source}, origin="--source")
            self.params = params
        self.source = source
        self.finger = static_finger(params)
        self._arms = moment_arm_function(params, self.finger if source == "mujoco" else None)
        # the LPs are written in role space (model.transfer: each donor in its recipient's
        # place; mjfinger.model.lesions), a lost muscle's strength 0
        physical = ExtensorMechanism.from_params(params)
        self.roles = physical.roles
        self.mech = physical.in_roles()
        self.F_max = self.mech.max_forces() * (self.mech.max_activation or 1.0)
        self.F_max[[i for i, m in enumerate(MUSCLES) if m in self.mech.lost]] = 0.0
        self.lp_count = 0
        self.warm = True  # support LPs on one HiGHS model, warm-started (False: scipy's linprog afresh each, as before)
        self._highs = None  # that model, built on the first support LP of a posture
        self._build_constant()
        self.set_posture(q)

    def set_posture(self, q: np.ndarray) -> None:
        """Move the problem to posture q [rad] (4,): Jacobian, moment arms, eps (the model
        and the constant constraints are kept: a trajectory costs an LP a frame)."""
        self.q = np.asarray(q, dtype=float)
        self._highs = None  # the support LPs' model is the posture's
        self.finger.set_posture(self.q)
        m, d = self.finger.model, self.finger.data
        site = m.site("fingertip").id
        jac = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jac, None, site)
        self.J = jac[:, self.finger.dofadr]  # (3, 4) world frame
        if np.linalg.matrix_rank(self.J, tol=1e-9) < 3:
            raise UserError(f"--posture: the fingertip Jacobian is singular at {np.degrees(self.q).round(1).tolist()} deg "
                            "(a straight finger cannot push along its own axis by joint moments alone); flex a joint")
        # the passive joint moments (springs, model.joint.passive curves) hold part of the load:
        # W^T F + M_passive = J^T f, at rest (qvel 0: no damping); here, before anything moves the finger
        d.qvel[:] = 0.0
        mujoco.mj_fwdVelocity(m, d)
        mujoco.mj_passive(m, d)
        self.passive = d.qfrc_passive[self.finger.dofadr].copy()  # (4,) [N m]
        distal = m.body("distal").id
        self.R_distal = d.xmat[distal].reshape(3, 3).copy()  # distal frame -> world
        self.tip_world = d.site_xpos[site].copy()
        E, W = self._arms(self.q[None])
        reading = self.params.value("model.epsilon_reading")
        one_sided = self.params.value("model.band_elasticity") == "one_sided"
        if reading == "relaxed" and getattr(self, "_eps_relaxed", None) is None:  # (moves the finger: after the rest)
            self._eps_relaxed = relaxed_epsilons(self.params, self._arms)
        ref = self._eps_relaxed if reading == "relaxed" else None
        self.eps = band_epsilons(E, reading, ref, one_sided=one_sided)[0]  # 'initial' at a single posture: 0
        self.W = W[0]
        # the posture's part of the LP: the moment rows W^T F - J^T f = 0, eq. (14)'s eps
        self.A_eq[4:, :N_F] = self.W.T
        self.A_eq[4:, -3:] = -self.J.T
        K = self.mech.K
        self.b_eq[1:4] = [-K * self.eps[0], -K * self.eps[1], K * (self.eps[0] + self.eps[1])]
        self.b_eq[4:] = -self.passive

    def _build_constant(self) -> None:
        """The parts of the LP that do not change with the posture: eq. (14)'s rows, the
        alpha bounds, F_FDP >= F_LU if imposed, and the strength bounds."""
        qm = qp_matrices(self.mech)
        A, l, u = qm.A, qm.l, qm.u
        nx = A.shape[1]  # F (11), P (3)
        n = nx + 3
        self.A_eq = np.vstack([np.hstack([A[4:8], np.zeros((4, 3))]), np.zeros((4, n))])  # moment rows: set_posture
        self.b_eq = np.concatenate([l[4:8], np.zeros(4)])  # eq. (14b-d) right-hand sides: set_posture
        ub_rows, ub_rhs = [], []
        for r in range(8, 14):  # alpha bounds: lo <= row <= hi
            row = np.concatenate([A[r], np.zeros(3)])
            if np.isfinite(u[r]):
                ub_rows.append(row)
                ub_rhs.append(u[r])
            if np.isfinite(l[r]):
                ub_rows.append(-row)
                ub_rhs.append(-l[r])
        if self.mech.lu_fdp_tension:
            row = np.zeros(n)
            row[[T["FDP"], T["LU"]]] = [-1.0, 1.0]
            ub_rows.append(row)
            ub_rhs.append(0.0)
        self.A_ub, self.b_ub = np.array(ub_rows), np.array(ub_rhs)
        upper = np.full(N_F, np.inf)
        for i, mu in enumerate(MUSCLES):
            upper[T[mu]] = self.F_max[i]
        self.bounds = [(0.0, None if not np.isfinite(v) else float(v)) for v in upper] + [(None, None)] * (nx - N_F + 3)
        self.n = n

    def _support_lp(self, c_f: np.ndarray) -> np.ndarray:
        """max c_f . f over the feasible set by one HiGHS model kept for the posture (only the
        objective changes between calls: the previous basis is the next start), x = (F, P, f).
        The same LP as _lp (without `along`); a status other than optimal goes to _lp, whose
        messages say what failed."""
        import highspy  # (lazy: 0.17 s of start-up that a run without capability need not pay)

        if self._highs is None:
            h = highspy.Highs()
            h.setOptionValue("output_flag", False)
            A = sp.csc_matrix(np.vstack([self.A_eq, self.A_ub]))
            lp = highspy.HighsLp()
            lp.num_col_, lp.num_row_ = self.n, A.shape[0]
            lp.col_cost_ = np.zeros(self.n)
            lp.col_lower_ = np.array([-np.inf if b[0] is None else b[0] for b in self.bounds])
            lp.col_upper_ = np.array([np.inf if b[1] is None else b[1] for b in self.bounds])
            lp.row_lower_ = np.concatenate([self.b_eq, np.full(len(self.b_ub), -np.inf)])
            lp.row_upper_ = np.concatenate([self.b_eq, self.b_ub])
            lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
            lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
            lp.sense_ = highspy.ObjSense.kMaximize
            h.passModel(lp)
            self._highs = h
        h = self._highs
        c = np.zeros(self.n)
        c[-3:] = c_f
        h.changeColsCost(self.n, np.arange(self.n, dtype=np.int32), c)
        h.run()
        self.lp_count += 1
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return self._lp(c_f)
        return np.asarray(h.getSolution().col_value)

    def _lp(self, c_f: np.ndarray, *, along: np.ndarray | None = None):
        """max c_f . f over the feasible set; with `along` = d (unit), f is held to the
        line through the origin along d by two equality rows (f . u = 0 for the two unit
        vectors u normal to d). Returns the LP's x = (F, P, f)."""
        c = np.zeros(self.n)
        c[-3:] = -np.asarray(c_f, dtype=float)
        A_eq, b_eq = self.A_eq, self.b_eq
        if along is not None:
            plane = np.linalg.svd(along[None])[2][1:]  # (2, 3): orthonormal basis of the plane normal to d
            rows = np.zeros((2, self.n))
            rows[:, -3:] = plane
            A_eq, b_eq = np.vstack([A_eq, rows]), np.concatenate([b_eq, np.zeros(2)])
        self.lp_count += 1
        from scipy.optimize import linprog  # (lazy: scipy.optimize is a second of start-up)
        res = linprog(c, A_ub=self.A_ub, b_ub=self.b_ub, A_eq=A_eq, b_eq=b_eq, bounds=self.bounds, method="highs")
        if res.status == 2 and along is not None:
            raise UserError(f"capability: no feasible fingertip force points along {np.round(along, 4).tolist()} at this "
                            "posture (the line through the origin misses the feasible force set)")
        if res.status != 0:
            raise UserError(f"capability: the linear programme ended '{res.message}' at this posture; the extensor "
                            "mechanism's constraints cannot be met with these parameters")
        return res.x

    def _decode(self, x: np.ndarray):
        """The LP's x as (tendon forces [N] (11,), alphas, binding muscles, f [N] (3,)),
        the forces and binding muscles those of the muscles (role space mapped back)."""
        F, P, f = x[:N_F], x[N_F:N_F + 3], x[-3:]
        F = np.where(np.abs(F) < 1e-9 * max(1.0, float(np.max(np.abs(F)))), 0.0, F)
        alphas = {}
        for j, a in enumerate(ALPHAS):
            Fa = F[T["EC"]] + F[T["EI"]] if a == "LE" else F[T[a]]
            alphas[a] = float(P[j] / Fa) if Fa > 1e-6 else float(self.mech.alpha_prior[a])
        binding = [mu for i, mu in enumerate(MUSCLES) if self.F_max[i] > 0 and F[T[mu]] >= self.F_max[i] * (1 - 1e-7)]
        if self.roles is not None:
            F = F[list(self.roles)]
            binding = [TENDONS[self.roles[T[mu]]] for mu in binding]
        return F, alphas, binding, f

    def max_along(self, direction: np.ndarray) -> DirectionResult:
        """The largest fingertip force that points along `direction` (world, normalised
        here): max s subject to f = s d and the feasible set's constraints."""
        d = _unit(direction)
        F, alphas, binding, f = self._decode(self._lp(d, along=d))
        s = float(d @ f)
        return DirectionResult(s, d, s * d, F, alphas, binding)

    def support(self, normal: np.ndarray) -> SupportResult:
        """The polytope's support value along `normal` (world, normalised here): max n . f
        with f free (the supporting plane's offset, not a force along n)."""
        n = _unit(normal)
        F, alphas, binding, f = self._decode(self._support_lp(n) if self.warm else self._lp(n))
        return SupportResult(float(n @ f), n, f, F, alphas, binding)

    def _support_force(self, normal: np.ndarray) -> np.ndarray:
        """The force [N] (3,) of the support LP along `normal` (a unit vector): what the
        polytope's refinement needs, without the tendon forces' decoding."""
        return (self._support_lp(normal) if self.warm else self._lp(normal))[-3:]

    def anatomical_directions(self) -> dict[str, np.ndarray]:
        """World unit vectors of the six anatomical directions, and the pad normal (the
        pulp's outward normal at the fingertip site: the distal segment's palmar axis)."""
        out = {k: self.R_distal @ np.array(v, dtype=float) for k, v in ANATOMICAL.items()}
        out["pad_normal"] = out["palmar"].copy()
        return out

    def along_trajectory(self, q: np.ndarray, tip_force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per frame, the largest force along the frame's own tip-force direction [N] and
        the task's share of it (|f| / max), for q [rad] (T, 4) and tip forces on the
        finger [N] (T, 3) (the finger pushes with -tip_force). NaN where there is no load."""
        cap = np.full(len(q), np.nan)
        for k in range(len(q)):
            f = -np.asarray(tip_force[k], dtype=float)
            if np.linalg.norm(f) > 1e-9:
                self.set_posture(q[k])
                cap[k] = self.max_along(f).max_force_N
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.linalg.norm(tip_force, axis=1) / cap
        return cap, share

    def polytope(self, *, rel_tol: float = 1e-7, max_lps: int = 5000) -> dict:
        """The feasible force set, exact: vertices (V, 3) [N], facets (list of vertex
        index lists), unit outward normals (Fc, 3), offsets (Fc,) [N] (normal . f <= offset),
        volume [N^3], and the number of LPs it took."""
        pts = [self.support(s * e).force_N for e in np.eye(3) for s in (1.0, -1.0)]
        # a few more directions so that the start is a full-dimensional hull
        for d in ((1, 1, 1), (-1, 1, -1), (1, -1, -1), (-1, -1, 1)):
            pts.append(self.support(np.array(d, float)).force_N)
        P = np.unique(np.round(np.array(pts), 12), axis=0)
        scale = float(np.max(np.abs(P))) if len(P) else 1.0
        tol = rel_tol * max(scale, 1.0)
        confirmed: set[bytes] = set()
        from scipy.spatial import ConvexHull  # (lazy: scipy.optimize and scipy.spatial are a second of start-up)

        while True:
            try:
                hull = ConvexHull(P)
            except Exception as exc:  # Qhull: a flat set
                raise UserError(f"capability: the feasible force set is not three-dimensional at this posture ({exc})") from None
            new = []
            keys = np.round(np.column_stack([hull.equations[:, :3], -hull.equations[:, 3] / max(scale, 1.0)]), 9)
            for eq, key_row in zip(hull.equations, keys):
                nrm, off = eq[:3], -eq[3]
                key = key_row.tobytes()
                if key in confirmed:
                    continue
                p = self._support_force(nrm)
                if nrm @ p > off + tol:
                    new.append(p)
                else:
                    confirmed.add(key)
                if self.lp_count > max_lps:
                    raise RuntimeError("capability: the polytope did not close within the LP budget")
            if not new:
                break
            P = np.unique(np.round(np.vstack([P, new]), 12), axis=0)
        hull = ConvexHull(P)
        V = P[hull.vertices]
        index = {i: k for k, i in enumerate(hull.vertices)}
        facets, normals, offsets = _merge_coplanar(hull, index)
        return {"vertices_N": V, "facets": facets, "normals": normals, "offsets_N": offsets,
                "volume_N3": float(hull.volume), "lps": self.lp_count}


def _merge_coplanar(hull, index: dict[int, int]):  # hull: scipy.spatial.ConvexHull
    """Qhull's triangles merged into polygonal facets (triangles sharing a plane)."""
    groups: dict[tuple, list[int]] = {}
    planes: dict[tuple, np.ndarray] = {}
    for simplex, eq in zip(hull.simplices, hull.equations):
        key = tuple(np.round(eq, 7))
        groups.setdefault(key, []).extend(int(index[i]) for i in simplex if i in index)
        planes[key] = eq
    facets, normals, offsets = [], [], []
    for key, verts in groups.items():
        facets.append(sorted(set(verts)))
        normals.append(planes[key][:3])
        offsets.append(-planes[key][3])
    return facets, np.array(normals), np.array(offsets)


def report(problem: CapabilityProblem, *, direction: np.ndarray | None) -> dict:
    """The JSON of `mjfinger capability` (docs/interface.md)."""
    base = {
        "posture_deg": dict(zip(JOINTS, np.degrees(problem.q).tolist())),
        "source": problem.source,
        "moment_arm_data": problem.params.value("model.moment_arm_data"),
        "frame": f"world frame of models/{MODEL_FILES[spatial_model(problem.params)].name} (palm elevation from hand.*); "
                 "force of the finger on the environment",
        "fingertip_world_m": problem.tip_world.tolist(),
        "muscle_max_N": dict(zip(MUSCLES, problem.F_max.tolist())),
        "specific_tension_Pa": problem.mech.specific_tension,
    }
    if direction is not None:
        r = problem.max_along(direction)
        return {**base, "max_force_N": r.max_force_N, "direction_world": r.direction_world.tolist(),
                "force_N": r.force_N.tolist(), "force_world_N": r.force_N.tolist(),  # the same: s d, world frame
                "support_N": problem.support(direction).support_N,
                "tendon_forces_N": dict(zip(TENDONS, r.tendon_forces_N.tolist())), "alphas": r.alphas,
                "binding": r.binding}
    poly = problem.polytope()
    dirs = problem.anatomical_directions()
    along = {}
    for name, d in dirs.items():
        try:
            r = problem.max_along(d)
        except UserError as exc:  # the set leaves out the zero force (a lesion's): no force along d at all
            along[name] = {"direction_world": d.tolist(), "max_force_N": None, "why": str(exc),
                           "support_N": problem.support(d).support_N, "binding": []}
            continue
        along[name] = {"direction_world": d.tolist(), "max_force_N": r.max_force_N,
                       "support_N": problem.support(d).support_N, "binding": r.binding}
    return {**base, "vertices_N": poly["vertices_N"].tolist(), "facets": poly["facets"],
            "facet_normals": poly["normals"].tolist(), "facet_offsets_N": poly["offsets_N"].tolist(),
            "volume_N3": poly["volume_N3"], "n_vertices": len(poly["vertices_N"]), "n_facets": len(poly["facets"]),
            "lps": poly["lps"], "directions": along}


MOVE_TOL_NM = 1e-9  # [N m] a joint direction with no larger moment available cannot be moved


def cannot_move(problem: CapabilityProblem) -> list[dict]:
    """The joint directions no combination of the remaining muscles can turn at the
    posture (the largest moment available <= MOVE_TOL_NM with the other joints' moments
    free and no tip force): [{'joint', 'direction' (+1 flexion/adduction, -1 the other
    way), 'largest_Nm'}]. One LP per joint and direction, in role space."""
    from scipy.optimize import linprog  # (lazy: scipy.optimize is a second of start-up)

    mech = problem.mech
    qm = qp_matrices(mech)
    A, l, u = frame_bounds(qm, problem.W, np.zeros(4), problem.eps, mech.K)
    rows = slice(4, None)  # eq. (14) and the bounds; the moment rows are the objective
    Ar, lr, ur = A[rows], l[rows], u[rows]
    eq = np.isfinite(lr) & (lr == ur)
    ub_rows = np.vstack([Ar[~eq & np.isfinite(ur)], -Ar[~eq & np.isfinite(lr)]])
    ub = np.concatenate([ur[~eq & np.isfinite(ur)], -lr[~eq & np.isfinite(lr)]])
    upper = np.full(N_F, np.inf)
    upper[[i for i, t in enumerate(("TE", "ES", "RB", "UB", *MUSCLES)) if t in MUSCLES]] = problem.F_max
    bounds = [(0.0, None if not np.isfinite(v) else float(v)) for v in upper] + [(None, None)] * (A.shape[1] - N_F)
    out = []
    for j, joint in enumerate(JOINTS):
        for s in (1.0, -1.0):
            c = np.zeros(A.shape[1])
            c[:N_F] = -s * problem.W[:, j]
            res = linprog(c, A_ub=ub_rows, b_ub=ub, A_eq=Ar[eq], b_eq=lr[eq], bounds=bounds, method="highs")
            best = float(-res.fun) if res.status == 0 else 0.0
            if best <= MOVE_TOL_NM:
                out.append({"joint": joint, "direction": int(s), "largest_Nm": best})
    return out
