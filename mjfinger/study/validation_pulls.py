"""Single tendon pulls (Nimbarte et al. 2008): one tendon loaded alone, the finger held by
its passive joint structures, forward-simulated to static equilibrium, its rotations set
beside the cadaver's; and eq. (14) for an extensor pull alone (extensor_pull_shares)."""

from __future__ import annotations

import dataclasses
import warnings

import mujoco
import numpy as np

from mjfinger import JOINTS, MUSCLES
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.analysis_model import build_analysis_finger
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.model.finger import Finger, mujoco_warnings, spatial_model
from mjfinger.model.passive import passive_curves
from mjfinger.model.readings import band_epsilons, moment_arm_function
from mjfinger.study.validation_columns import SOURCES, Comparison, T, _params, setup


def extensor_pull_shares(mech, F: float, eps, *, tensions_only: bool = False) -> dict[str, float]:
    """Eq. (14) for a long-extensor pull of F newtons alone, with the paper's initial
    alpha_LE and the K eps terms of eps = (eps_RB, eps_UB) [m]: the band and slip forces
    {TE, ES, RB, UB} [N]. tensions_only: a band or slip that would push carries 0 (a
    forward simulation); TE then takes the bands that pull."""
    a = mech.alpha_prior["LE"]
    clip = (lambda x: max(0.0, x)) if tensions_only else (lambda x: x)
    rb, ub = clip(a * F - mech.K * eps[0]), clip(a * F - mech.K * eps[1])
    es = clip((1 - 2 * a) * F + mech.K * (eps[0] + eps[1]))
    return {"TE": mech.chi_RB * rb + mech.chi_UB * ub, "ES": es, "RB": rb, "UB": ub}


STUDY_NAMES = {"FDP": "FDP", "FDS": "FDS", "EC": "EDC", "EI": "EIP"}  # mjfinger tendon -> the study's name
REPORTED = (0, 2, 3)  # MCP flexion, PIP, DIP: the rotations the study reports (JOINTS order)


@dataclasses.dataclass
class PullResult:
    """A single tendon pull at static equilibrium: the posture [rad] (4,), the rotation
    from rest [deg] (4,), the largest static residual |W^T F - K (q - q_rest)| [N m], the
    simulated time to settle [s], and how far the settled posture lies from the
    root-polished equilibrium [rad]."""

    q: np.ndarray
    rotation_deg: np.ndarray
    residual_Nm: float
    settle_s: float  # nan: the simulation did not settle and the posture is a root of the balance only
    polish_rad: float

    @property
    def settled(self) -> bool:
        """Whether the simulation settled (settle_s finite); else the posture is a root of the balance only."""
        return bool(np.isfinite(self.settle_s))


class SinglePull:
    """One tendon loaded alone, the finger held by linear passive joint springs about a
    rest posture (experiments/validation/single_pulls.toml), no gravity. An extensor
    (EC, EI) pull is shared by eq. (14) with the paper's initial alphas and the K eps terms
    of the posture (bands that would push carry 0); a flexor pull acts alone."""

    def __init__(self, source: str, setup: dict, *, stiffness_scale: float = 1.0):

        # the springs are the model's passive joint parameters (model.joint.*), set from the file
        ov = {"hand.gravity_mps2": 0.0, "model.joint.damping_Nms_per_rad": setup["settle.damping_Nms_per_rad"]}
        for j in JOINTS:
            ov[f"model.joint.stiffness_Nm_per_rad.{j}"] = stiffness_scale * setup[f"stiffness_Nm_per_rad.{j}"]
            ov[f"model.joint.rest_deg.{j}"] = setup[f"rest_deg.{j}"]
        base = _params(source)
        if passive_curves(base):  # the column's passive curves hold the finger instead of the file's springs (scaled
            for j, c in passive_curves(base).items():  # as they would be), its rest in their neutral zone
                ov[f"model.joint.stiffness_Nm_per_rad.{j}"] = 0.0
                ov[f"model.joint.rest_deg.{j}"] = float(np.clip(setup[f"rest_deg.{j}"], *np.degrees([c.lower, c.upper])))
                ov[f"model.joint.passive_stiffness_Nm_per_rad.{j}"] = stiffness_scale * c.k
        self.params = base.with_overrides(ov, origin="experiments/validation/single_pulls.toml")
        self.curves = passive_curves(self.params)
        self.mech = ExtensorMechanism.from_params(self.params)
        mjcf = self.params.value("model.moment_arm_source") == "mujoco"
        self.arms = moment_arm_function(self.params, Finger.load(spatial_model(self.params)) if mjcf else None)
        self.rest = np.array([self.params.si(f"model.joint.rest_deg.{j}") for j in JOINTS])
        self.K = np.array([self.params.si(f"model.joint.stiffness_Nm_per_rad.{j}") for j in JOINTS])
        self.setup = setup

    def forces(self, tendon: str, F: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(tendon forces [N] (11,), W [m/rad] (11, 4)) of a pull of F newtons at posture q [rad]."""
        E, W = self.arms(q[None])
        out = np.zeros(len(T))
        out[T[tendon]] = F
        if tendon in ("EC", "EI"):
            shares = extensor_pull_shares(self.mech, F, band_epsilons(E, "literal")[0], tensions_only=True)
            for band, f in shares.items():
                out[T[band]] = f
        return out, W[0]

    def residual(self, tendon: str, F: float, q: np.ndarray) -> np.ndarray:
        """Static joint moment balance [N m] (4,): tendon moments less the springs, plus the passive curves' moments."""
        f, W = self.forces(tendon, F, q)
        passive = np.array([float(self.curves[j].model_moment(q[i])) for i, j in enumerate(JOINTS)]) if self.curves else 0.0
        return W.T @ f - self.K * (q - self.rest) + passive

    def equilibrium(self, tendon: str, F: float) -> PullResult | None:
        """Forward simulation from rest (MuJoCo, Euler, the springs and damping as joint
        properties, the pull as applied joint moments W(q)^T F) until every joint is
        slower than the tolerance; then the static residual is polished to zero by a root
        solve from the settled posture, which must barely move it (a stable equilibrium).
        Where the simulation does not settle (it runs away, or is still moving after
        max_time_s) the root solve starts from the slowest posture it passed and the result
        is marked unsettled;
        None when there is no root near rest either."""
        st = self.setup
        # the analysis model as a run builds it: the springs and damping of model.joint.*,
        # no gravity, Euler at the settling timestep, no contacts or joint limits
        finger = build_analysis_finger(self.params, st["settle.timestep_s"])
        m, d = finger.model, finger.data
        d.qpos[finger.qadr] = self.rest
        vtol, h = st["settle.velocity_tol_rad_per_s"], m.opt.timestep
        steps = int(st["settle.max_time_s"] / h)
        settled, slowest, q_slowest = False, np.inf, self.rest.copy()
        with mujoco_warnings():  # a run-away pull warns; its messages stay out of MUJOCO_LOG.TXT
            for k in range(steps):
                q = d.qpos[finger.qadr].copy()
                f, W = self.forces(tendon, F, q)
                d.qfrc_applied[finger.dofadr] = W.T @ f
                mujoco.mj_step(m, d)
                speed = np.max(np.abs(d.qvel[finger.dofadr]))
                if k > 10 and speed < vtol:
                    settled = True
                    break
                if k > 10 and speed < slowest:
                    slowest, q_slowest = speed, d.qpos[finger.qadr].copy()
                if not np.all(np.isfinite(d.qpos)) or np.max(np.abs(d.qpos[finger.qadr] - self.rest)) > np.pi:
                    break  # runs away (half a turn from rest)
        q_sim = d.qpos[finger.qadr].copy() if settled else q_slowest  # unsettled: root solve from its slowest posture
        self.last_slowest = q_sim
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # "not making good progress": already at the root
            from scipy.optimize import fsolve  # (lazy: scipy.optimize is a second of start-up)
            q_eq = fsolve(lambda q: self.residual(tendon, F, q), q_sim, xtol=1e-13)
        res = float(np.max(np.abs(self.residual(tendon, F, q_eq))))
        if not settled and (res > 1e-9 or np.max(np.abs(q_eq - self.rest)) > np.pi):
            return None  # neither a settled simulation nor a root of the balance near rest
        return PullResult(q_eq, np.degrees(q_eq - self.rest), res, (k + 1) * h if settled else float("nan"),
                          float(np.max(np.abs(q_eq - q_sim))) if settled else float("nan"))

    def largest_moment_jump(self, tendon: str, F: float, q: np.ndarray) -> tuple[str, float, float, float]:
        """Where the pull's joint moment jumps near posture q [rad]: scanning each joint
        +-2 deg in 0.05 deg steps, the (joint, angle [deg], moment before, after [N m]) of
        the largest step change - a kink of the excursion model (a moment-arm jump)."""
        best = ("", 0.0, 0.0, 0.0)
        for i, j in enumerate(JOINTS):
            grid = q[i] + np.radians(np.arange(-2.0, 2.0001, 0.05))
            tau = []
            for a in grid:
                qq = q.copy()
                qq[i] = a
                f, W = self.forces(tendon, F, qq)
                tau.append((W.T @ f)[i])
            k = int(np.argmax(np.abs(np.diff(tau))))
            if abs(tau[k + 1] - tau[k]) > abs(best[3] - best[2]):
                best = (j, float(np.degrees(grid[k])), float(tau[k]), float(tau[k + 1]))
        return best

    def implied_stiffness(self, tendon: str, F: float, rotation_deg: np.ndarray) -> np.ndarray:
        """The stiffness [N m/rad] (4,) each joint would need for the model to stop at the
        measured rotation (rest + rotation): the tendon moment there over the rotation
        (nan where the rotation is under 2 deg)."""
        rot = np.radians(np.asarray(rotation_deg, dtype=float))
        f, W = self.forces(tendon, F, self.rest + rot)
        tau = W.T @ f
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(np.abs(rot) >= np.radians(2.0), tau / rot, np.nan)


def single_pulls(m: dict, *, quick: bool = False, sources: tuple[str, ...] = SOURCES) -> Comparison:
    """quick: the nominal springs only (no half/twice range)."""
    e = m["nimbarte2008_single_pulls"]
    st = setup("single_pulls")
    tol = st["criterion.tolerance_deg"]

    F0 = dict(zip(MUSCLES, ExtensorMechanism.from_params(load_defaults()).max_forces()))
    frac = st["pull.fraction_of_F0"]
    tendons = st["pull.tendons"]
    measured = {t: np.array(e[STUDY_NAMES[t]], dtype=float) for t in tendons}
    model, ratio, holds, lines = {}, {}, {}, []
    self_implied = {}
    for s in sources:
        pulls = {scale: SinglePull(s, st, stiffness_scale=scale) for scale in ((1.0,) if quick else (1.0, 0.5, 2.0))}
        texts, worst, ok, unsettled = [], 0.0, True, False
        implied = {}
        for t in tendons:
            F = frac * F0[t]
            got = {scale: p.equilibrium(t, F) for scale, p in pulls.items()}
            implied[t] = pulls[1.0].implied_stiffness(t, F, _full_rotation(measured[t]))
            if got[1.0] is None:
                texts.append(f"{STUDY_NAMES[t]} no equilibrium near rest")
                ok = False
                j, ang, before, after = pulls[1.0].largest_moment_jump(t, F, pulls[1.0].last_slowest)
                lines.append(f"({s}) the {STUDY_NAMES[t]} pull has no equilibrium: its {j} moment jumps from "
                             f"{1e3 * before:.1f} to {1e3 * after:.1f} N mm across 0.05 deg at {j} {ang:.1f} deg (a kink of "
                             "the excursion model: the moment arm changes branch, as where the min of eqs. 4j-4k switches), "
                             "straddling the springs' balance, so the finger chatters about the kink and settles nowhere")
                continue
            got = {k: g for k, g in got.items() if g is not None}
            rot = got[1.0].rotation_deg[list(REPORTED)]
            lo = np.min([g.rotation_deg[list(REPORTED)] for g in got.values()], axis=0)
            hi = np.max([g.rotation_deg[list(REPORTED)] for g in got.values()], axis=0)
            err = np.abs(rot - measured[t])
            worst = max(worst, float(err.max()))
            ok &= bool(np.all(err <= tol))
            star = "" if got[1.0].settled else "*"
            unsettled |= not got[1.0].settled
            texts.append(f"{STUDY_NAMES[t]} {'/'.join(f'{v:.0f}' for v in rot)}{star} ("
                         + "/".join(f"{a:.0f}..{b:.0f}" for a, b in zip(lo, hi)) + ")")
            assert max(g.residual_Nm for g in got.values()) < 1e-9, "single pull: static residual not zero"
        model[s] = "; ".join(texts) + " deg" + (" (*: a root of the static balance; the forward simulation did not "
                                                   "settle there)" if unsettled else "")
        ratio[s] = None
        holds[s] = ok
        self_implied[s] = implied
    if "mujoco" in self_implied:
        lines.insert(0, _implied_text(self_implied["mujoco"], st))
    if "evidence" in self_implied:
        lines.insert(min(1, len(lines)), "(evidence) the same, on the evidence arms (longer flexor arms at the PIP and "
                     "DIP, so a pull of the same force turns them further): "
                     + "; ".join(_implied_parts(self_implied["evidence"], st)))
    c = Comparison("single_tendon_pulls", "single tendon pulls, cadaver", e["quantity"],
                   f"forward simulation to static equilibrium, no gravity: each tendon alone at {100 * frac:.0f}% of its "
                   "F0 = PCSA x specific tension (extensors shared by eq. 14 with the initial alphas), passive joint springs "
                   "(estimates MCP {0:g}, PIP {1:g}, DIP {2:g} N m/rad; in brackets the range at half and twice them) about "
                   "a rest posture MCP {3:g} / PIP {4:g} / DIP {5:g} deg (experiments/validation/single_pulls.toml)".format(
                       st["stiffness_Nm_per_rad.mp_flex"], st["stiffness_Nm_per_rad.pip"], st["stiffness_Nm_per_rad.dip"],
                       st["rest_deg.mp_flex"], st["rest_deg.pip"], st["rest_deg.dip"]),
                   "FDP " + "/".join(map(str, e["FDP"])) + ", FDS " + "/".join(map(str, e["FDS"])) + ", EDC "
                   + "/".join(map(str, e["EDC"])) + ", EIP " + "/".join(map(str, e["EIP"])) + " deg (MCP/PIP/DIP)",
                   e["source"], e["text"], f"every rotation within {tol:g} deg of the measured mean", model, ratio, holds)
    if not all(holds.values()):
        c.mechanism = "; ".join(lines)
    return c


def _full_rotation(reported: np.ndarray) -> np.ndarray:
    """MCP, PIP, DIP rotations [deg] to the four joints (no ab/adduction)."""
    return np.array([reported[0], 0.0, reported[1], reported[2]])


def _implied_text(implied: dict[str, np.ndarray], st: dict) -> str:
    """What the measured rotations ask of the joints: per joint, the stiffness each tendon's
    pull would need to stop there. A joint property should come out the same for every
    tendon; where the flexor and extensor pulls disagree, one linear spring about the rest
    posture cannot serve both, or the model's flexor/extensor moment-arm ratio is off."""
    return ("(mujoco) the stiffness each joint would need for the model to stop at the measured rotations - a property "
            "of the joint, so it should not depend on which tendon pulls - " + "; ".join(_implied_parts(implied, st))
            + ". Where flexor and extensor pulls ask for different stiffness of the same joint, one linear spring about "
            "the rest posture cannot serve both: either the passive joint is stiffer one way than the other (passive "
            "finger-joint moments are not symmetric) or the model's flexor-to-extensor moment-arm ratio differs from "
            "the cadaver's. The springs are estimates, not sourced, and set the size of every rotation (the ranges in "
            "brackets)")


def _implied_parts(implied: dict[str, np.ndarray], st: dict) -> list[str]:
    """Per joint, the implied stiffness of each pull (_implied_text)."""
    parts = []
    flex, ext = ("FDP", "FDS"), ("EC", "EI")
    for i, j in ((0, "mp_flex"), (2, "pip"), (3, "dip")):
        vals = {t: v[i] for t, v in implied.items() if np.isfinite(v[i])}
        if not vals:
            continue
        txt = ", ".join(f"{STUDY_NAMES[t]} {v:.3f}" for t, v in vals.items())
        fl = [v for t, v in vals.items() if t in flex and v > 0]
        ex = [v for t, v in vals.items() if t in ext and v > 0]
        ratio = f"; flexor / extensor pulls x{np.mean(fl) / np.mean(ex):.1f}" if fl and ex else ""
        neg = [STUDY_NAMES[t] for t, v in vals.items() if v <= 0]
        parts.append(f"{j.replace('_flex', '')}: {txt} N m/rad (estimate {st[f'stiffness_Nm_per_rad.{j}']:g}{ratio}"
                     + (f"; {', '.join(neg)} turn the joint the other way in the model" if neg else "") + ")")
    return parts
