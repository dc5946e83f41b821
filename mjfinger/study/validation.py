"""The model beside in-vivo and cadaver measurements: docs/validation.md.

    python -m mjfinger.study.validation [--out docs/validation.md]

Each measurement of mjfinger/data/measurements.toml (value, source, and what kind of
text it was read from) is reproduced as an experiment - a static posture and load, or
a run of the pipeline - under the default model (MJCF tendons) and the paper's analytic
moment arms, and set beside the measured value with a ratio, a verdict and its
criterion, and for a disagreement the input that drives it. Nothing is typed in: the
numbers are computed on every run.
"""

from __future__ import annotations

import dataclasses
import sys
import tomllib
import warnings
from importlib import resources

import mujoco
import numpy as np

from mjfinger import JOINTS, MUSCLES, TENDON_INDEX
from mjfinger.config.experiment import load_experiment
from mjfinger.core.assets import EXPERIMENTS_DIR
from mjfinger.core.params import ParameterSet, load_defaults, read_toml
from mjfinger.dynamics.analysis_model import build_analysis_finger
from mjfinger.dynamics.capability import CapabilityProblem
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.dynamics.tendon_qp import TendonForceQP
from mjfinger.model import moment_arm_data
from mjfinger.model.excursion import ExcursionModel
from mjfinger.model.finger import Finger, mujoco_warnings, spatial_model
from mjfinger.model.readings import band_epsilons, moment_arm_function
from mjfinger.study import docgen

T = TENDON_INDEX
KGF_N = 9.80665
SOURCES = ("mujoco", "analytic", "evidence")
# the models set beside each measurement: the MJCF tendons and the analytic arms of Table 2, and
# the evidence model (model.moment_arm_data = evidence) on its MJCF routes
SOURCE_LABELS = {"mujoco": "Table 2, MJCF", "analytic": "Table 2, analytic", "evidence": "evidence, MJCF"}


def _settings(source: str) -> dict[str, str]:
    """The parameter settings of a column: a moment-arm source (mujoco, analytic, fixed), or
    evidence = model.moment_arm_data = evidence on its MJCF routes."""
    if source == "evidence":
        return {"model.moment_arm_source": "mujoco", "model.moment_arm_data": "evidence"}
    return {"model.moment_arm_source": source}


VALIDATION_DIR = EXPERIMENTS_DIR / "validation"


def setup(name: str) -> dict:
    """experiments/validation/NAME.toml flattened: dotted key -> value (as written, in the
    unit it names). Each leaf is {value, unit, status, source}."""
    out = {}

    def walk(node, prefix):
        for k, v in node.items():
            key = f"{prefix}{k}"
            if isinstance(v, dict) and "value" in v and "source" in v:
                out[key] = v["value"]
            elif isinstance(v, dict):
                walk(v, key + ".")

    walk(read_toml(VALIDATION_DIR / f"{name}.toml", "validation experiment"), "")
    return out


def measurements() -> dict:
    """mjfinger/data/measurements.toml, parsed: measurement -> its values, source and the text it was read from."""
    return tomllib.loads(resources.files("mjfinger.data").joinpath("measurements.toml").read_text())


@dataclasses.dataclass
class Comparison:
    """One measured quantity beside the model: per moment-arm source, the model value and verdict."""

    id: str
    group: str
    quantity: str
    experiment: str
    measured: str
    source: str
    text: str
    criterion: str
    model: dict[str, str]  # source -> value text
    ratio: dict[str, float | None]
    holds: dict[str, bool | None]  # None: not reproduced
    mechanism: str = ""


def static_tendon_forces(params: ParameterSet, q_deg, f_world: np.ndarray) -> tuple[np.ndarray, object]:
    """Tendon forces [N] (11,) of the static optimisation (eqs. 14-17) holding the force
    f_world [N] (3,) of the finger on the environment at the fingertip, at posture q_deg;
    no gravity, no inertia (the measured ratios are per newton of tip force)."""
    prob = CapabilityProblem(params, np.radians(q_deg))
    return _static_forces(prob, f_world), prob


def _static_forces(prob, f_world: np.ndarray) -> np.ndarray:
    """static_tendon_forces on a CapabilityProblem already at its posture."""
    tau = prob.J.T @ np.asarray(f_world, dtype=float)
    return TendonForceQP(prob.mech).solve(prob.W, tau, *prob.eps).F


def _palmar_static(source: str, q_deg, f_N: float):
    """(tendon forces [N], the problem, the load [N] (3,)): f_N newtons palmar to the
    distal phalanx at q_deg, under the moment-arm source."""
    prob = CapabilityProblem(_params(source), np.radians(q_deg))
    f_world = f_N * prob.anatomical_directions()["palmar"]
    return _static_forces(prob, f_world), prob, f_world


def _posture(st: dict) -> tuple[float, ...]:
    """The posture [deg] (4,) of a validation experiment's [posture_deg] table, JOINTS order."""
    return tuple(float(st[f"posture_deg.{j}"]) for j in JOINTS)


def _params(source: str) -> ParameterSet:
    """The parameters of a column (_settings applied)."""
    return moment_arm_data.apply(load_defaults().with_overrides(_settings(source), origin="validation"))


def _dip_mechanism(F: np.ndarray, prob, f_world: np.ndarray) -> str:
    """Why FDP carries what it does: it is the only flexor that crosses the DIP, so it
    must hold the load's DIP moment (less what the bands' tension there leaves)."""
    tau = prob.J.T @ f_world
    r = prob.W[T["FDP"], 3]
    f = float(np.linalg.norm(f_world))
    return (f"the load's DIP moment is {1e3 * tau[3] / f:.1f} N mm per N and FDP, the only DIP flexor, has a DIP moment arm "
            f"of {1e3 * r:.2f} mm, so FDP needs at least {tau[3] / r / f:.2f} N per N (the model gives "
            f"{F[T['FDP']] / f:.2f}, the rest balancing TE); a contact point further proximal on the pulp or a longer "
            "FDP DIP arm lowers it (the pad position)")


def tip_pinch(m: dict) -> Comparison:
    """Schuind et al. (1992)'s tip pinch as a Comparison: the larger flexor force per newton of pinch [N/N] of a static
    pinch, held to lie between the criterion's lower bound and the measured maximum."""
    e = m["schuind1992_tip_pinch"]
    st = setup("tip_pinch")
    pinch_N = st["load.pinch_force_kgf"] * KGF_N  # the mean applied pinch force of the measurement
    q, lower = _posture(st), st["criterion.lower_bound_N_per_N"]
    model, ratio, holds = {}, {}, {}
    runs = {s: _palmar_static(s, q, pinch_N) for s in SOURCES}
    for s, (F, _, _) in runs.items():
        r = max(F[T["FDP"]], F[T["FDS"]]) / pinch_N
        model[s] = f"FDP {F[T['FDP']] / pinch_N:.2f}, FDS {F[T['FDS']] / pinch_N:.2f} N/N"
        ratio[s] = r / e["value"]
        holds[s] = bool(lower <= r <= e["value"])
    c = Comparison("tip_pinch_flexor_ratio", "in-vivo flexor force in tip pinch", e["quantity"],
                   f"static pinch at MP {q[0]:g} / PIP {q[2]:g} / DIP {q[3]:g} deg, {pinch_N:.1f} N palmar to the distal "
                   "phalanx (Schuind's mean pinch force), no gravity (experiments/validation/tip_pinch.toml)",
                   f"up to {e['value']} N/N ({e['derivation']})", e["source"], e["text"],
                   f"the model's larger flexor ratio lies within {lower:g} N/N and the measured maximum",
                   model, ratio, holds)
    if not all(holds.values()):
        c.mechanism = "(mujoco) " + _dip_mechanism(*runs["mujoco"])
    c.mechanism += ("; " if c.mechanism else "") + _evidence_flexors(runs)
    return c


def _evidence_flexors(runs: dict) -> str:
    """Why the evidence model's flexor forces differ from Table 2's (MJCF both), in numbers:
    FDP's floor from the DIP, and what FDS carries at the PIP beyond FDP's share."""
    parts = []
    for s in ("mujoco", "evidence"):
        F, prob, f_world = runs[s]
        tau = prob.J.T @ f_world / np.linalg.norm(f_world)  # joint moments of the load per N [N m / N]
        W = prob.W
        f = float(np.linalg.norm(f_world))
        fdp, fds = F[T["FDP"]] / f, F[T["FDS"]] / f
        parts.append(f"{SOURCE_LABELS[s]}: FDP DIP arm {1e3 * W[T['FDP'], 3]:.2f} mm for a load DIP moment of "
                     f"{1e3 * tau[3]:.1f} N mm per N, so FDP >= {tau[3] / W[T['FDP'], 3]:.2f} N/N (gives {fdp:.2f}); at the "
                     f"PIP FDP's {fdp:.2f} N/N x {1e3 * W[T['FDP'], 2]:.2f} mm = {1e3 * fdp * W[T['FDP'], 2]:.1f} N mm against "
                     f"the load's {1e3 * tau[2]:.1f}, FDS ({1e3 * W[T['FDS'], 2]:.2f} mm) adding {fds:.2f} N/N")
    return "(evidence against Table 2) " + "; ".join(parts)


def tapping(m: dict) -> Comparison:
    """Wu et al. (2008)'s modelled tapping as a Comparison: FDP and FDS force per newton of tip force [N/N] at a static
    posture, each held to lie within the tolerance of the published ratio."""
    e = m["wu2008_tapping"]
    st = setup("tapping")
    q, tol = _posture(st), st["criterion.tolerance_fraction"]
    model, ratio, holds = {}, {}, {}
    f_N = st["load.force_N"]
    runs = {s: _palmar_static(s, q, f_N) for s in SOURCES}
    for s, (F, _, _) in runs.items():
        fdp, fds = F[T["FDP"]] / f_N, F[T["FDS"]] / f_N
        model[s] = f"FDP {fdp:.2f}, FDS {fds:.2f} N/N"
        ratio[s] = fdp / e["FDP"]
        holds[s] = bool(abs(fdp / e["FDP"] - 1) <= tol and abs(fds / e["FDS"] - 1) <= tol)
    c = Comparison("tapping_ratios", "modelled tapping", e["quantity"],
                   f"static, MP {q[0]:g} / PIP {q[2]:g} / DIP {q[3]:g} deg, {f_N:g} N palmar to the distal phalanx, no "
                   "gravity (experiments/validation/tapping.toml)", f"FDP {e['FDP']}, FDS {e['FDS']} N/N", e["source"],
                   e["text"], f"both ratios within {100 * tol:.0f}% of the published ones", model, ratio, holds)
    if not all(holds.values()):
        c.mechanism = "(mujoco) " + _dip_mechanism(*runs["mujoco"])
    c.mechanism += ("; " if c.mechanism else "") + _evidence_flexors(runs)
    return c


def _free_flexion(source: str):
    st = setup("active_motion")
    return run_pipeline(load_experiment(st["experiment.target"], {"load.kind": st["experiment.load_kind"],
                                                                   **_settings(source)}))


def active_motion(m: dict) -> list[Comparison]:
    """Active unresisted motion, two Comparisons: the peak FDP and FDS forces [N] of free flexion against Schuind et al.'s
    measured maximum and Kursa et al.'s ranges."""
    e1, e2 = m["schuind1992_active_motion"], m["kursa_active_motion"]
    runs = {s: _free_flexion(s) for s in SOURCES}
    peaks = {s: (float(np.max(r.F[:, T["FDP"]])), float(np.max(r.F[:, T["FDS"]]))) for s, r in runs.items()}
    exp = ("the built-in rapid pinch without a load (free flexion MP 20-45, PIP 20-50 deg in 150 ms, gravity on; "
           "experiments/validation/active_motion.toml)")
    c1 = Comparison("active_motion_upper", "active unresisted motion", e1["quantity"], exp, f"up to {e1['value']} N",
                    e1["source"], e1["text"], "the model's peak flexor force does not exceed the measured maximum",
                    {s: f"peak FDP {a:.2f}, FDS {b:.2f} N" for s, (a, b) in peaks.items()},
                    {s: max(a, b) / e1["value"] for s, (a, b) in peaks.items()},
                    {s: bool(max(a, b) <= e1["value"]) for s, (a, b) in peaks.items()})
    (lo1, hi1), (lo2, hi2) = e2["FDP"], e2["FDS"]
    c2 = Comparison("active_motion_ranges", "active unresisted motion", e2["quantity"], exp,
                    f"FDP {lo1}-{hi1} N, FDS {lo2}-{hi2} N", e2["source"], e2["text"],
                    "the model's peak FDP and FDS lie within the measured ranges",
                    {s: f"peak FDP {a:.2f}, FDS {b:.2f} N" for s, (a, b) in peaks.items()},
                    {s: a / hi1 for s, (a, b) in peaks.items()},
                    {s: bool(lo1 <= a <= hi1 and lo2 <= b <= hi2) for s, (a, b) in peaks.items()})
    failing = [s for s in SOURCES if not c2.holds[s]]
    if failing:
        a, b = peaks[failing[0]]
        c2.mechanism = (f"({failing[0]}) in free flexion the optimum uses FDP ({a:.2f} N) and "
                        f"{'no' if b < 0.05 else f'{b:.2f} N of'} FDS: eq. (17) weights FDS and FDP alike (equal PCSA) "
                        "and FDP's longer moment arms make it the cheaper flexor, so FDS stays below the measured "
                        "1.3 N lower bound; the movement speed (150 ms, an estimate) sets the sizes")
    return [c1, c2]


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


def extensor_mechanism(m: dict) -> Comparison:
    """An extensor pull alone: eq. (14) with the paper's initial alphas (no optimisation:
    one tendon loaded, the hood shares are its constants) gives the slip forces."""
    e = m["lee2008_extensor"]
    st = setup("extensor_slips")
    F_LE, mcp, tol = st["pull.force_N"], st["pull.mcp_flexed_deg"], st["criterion.ratio_tolerance"]

    def slips(p, q_deg):
        E, _ = ExcursionModel.from_params(p).evaluate(np.radians(q_deg)[None])
        sh = extensor_pull_shares(ExtensorMechanism.from_params(p), F_LE, band_epsilons(E, "literal")[0])
        return sh["TE"], sh["ES"]

    ratios, drops = {}, {}
    for s in SOURCES:  # eq. (14) and (13b) with each source's excursions (the hood's are Table 2's in all three)
        p = _params(s)
        (te0, es0), (te9, es9) = slips(p, (0, 0, 0, 0)), slips(p, (mcp, 0, 0, 0))
        ratios[s], drops[s] = te0 / es0, 1 - (te9 + es9) / (te0 + es0)
    mech = ExtensorMechanism.from_params(load_defaults())
    a_le, chi = mech.alpha_prior["LE"], (mech.chi_RB + mech.chi_UB) / 2
    ratio, drop = ratios["mujoco"], drops["mujoco"]
    c = Comparison("extensor_slips", "extensor mechanism, cadaver", e["quantity"],
                   f"an extensor pull of {F_LE:g} N shared by eq. (14) with the paper's initial alpha_LE {a_le}, "
                   f"finger extended, then MCP flexed {mcp:g} deg (experiments/validation/extensor_slips.toml)",
                   f"TE:ES {e['ratio']}:1; MCP flexion lowers both by > {100 * e['mcp_flexion_drop']:.0f}%", e["source"],
                   e["text"], f"TE:ES within {100 * tol:.0f}% of {e['ratio']}, and MCP flexion lowers the slip forces by "
                   f"{100 * e['mcp_flexion_drop']:.0f}% or more",
                   {s: f"TE:ES {ratios[s]:.2f}:1; MCP flexion changes them by {-100 * drops[s]:+.0f}%" for s in SOURCES},
                   {s: ratios[s] / e["ratio"] for s in SOURCES},
                   {s: bool(abs(ratios[s] / e["ratio"] - 1) <= tol and drops[s] >= e["mcp_flexion_drop"]) for s in SOURCES})
    c.mechanism = (f"TE:ES = chi 2 alpha_LE / (1 - 2 alpha_LE) = {chi:.3f} x {2 * a_le:.2f} / {1 - 2 * a_le:.2f} = {ratio:.2f} "
                   "under every model (the evidence model keeps Table 2's hood: no reachable source separates its elements) "
                   "with the paper's initial alpha_LE; and in eqs. (4c)-(4f) the bands and slips do not cross the MP, so MP "
                   f"flexion leaves eps, and so the slip forces, unchanged ({-100 * drop:+.0f}%): the measured drop must come "
                   "from structures the model lacks (sagittal bands, the EDC's MP moment)")
    return c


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
        self.params = _params(source).with_overrides(ov, origin="experiments/validation/single_pulls.toml")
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
        """Static joint moment balance [N m] (4,): tendon moments less the springs."""
        f, W = self.forces(tendon, F, q)
        return W.T @ f - self.K * (q - self.rest)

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


def single_pulls(m: dict, *, quick: bool = False) -> Comparison:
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
    for s in SOURCES:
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
    lines.insert(0, _implied_text(self_implied["mujoco"], st))
    lines.insert(1, "(evidence) the same, on the evidence arms (longer flexor arms at the PIP and DIP, so a pull of the same "
                 "force turns them further): " + "; ".join(_implied_parts(self_implied["evidence"], st)))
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


def maximal_forces(m: dict) -> Comparison:
    """Valero-Cuevas et al. (1998)'s maximal fingertip forces as a Comparison: the model's largest palmar, distal and
    dorsal forces [N]; the measured values were not read, so no verdict."""
    e = m["valero_cuevas1998_max"]
    q = _posture(setup("maximal_forces"))
    model = {}
    for s in SOURCES:
        prob = CapabilityProblem(_params(s), np.radians(q))
        d = prob.anatomical_directions()
        model[s] = ", ".join(f"{k} {prob.max_along(d[k]).max_force_N:.1f}" for k in ("palmar", "distal", "dorsal")) + " N"
    return Comparison("maximal_fingertip_forces", "maximal fingertip forces", e["quantity"],
                      f"mjfinger capability at MP {q[0]:g} / PIP {q[2]:g} / DIP {q[3]:g} deg (docs/capability.md; "
                      "experiments/validation/maximal_forces.toml)", "not read",
                      e["source"], e["text"], "-", model, {s: None for s in SOURCES}, {s: None for s in SOURCES},
                      "the measured values could not be read from a reachable text; the model's are shown for when they can")


def build(*, quick: bool = False) -> tuple[str, list[Comparison]]:
    """The report's text and its comparisons; quick: the single pulls at the nominal springs only."""
    m = measurements()
    comps = [tip_pinch(m), tapping(m), *active_motion(m), extensor_mechanism(m), single_pulls(m, quick=quick),
             maximal_forces(m)]
    for c in comps:  # a generic mechanism where none is computed: the ratio says how far
        if not c.mechanism and any(v is False for v in c.holds.values()):
            c.mechanism = "model / measured = " + ", ".join(f"{s} {c.ratio[s]:.2f}" for s in SOURCES if c.ratio[s] is not None)
    L = ["# Validation: the model beside measurements", "",
         "Generated by `python -m mjfinger.study.validation --write`; do not edit by hand.", "",
         "Each measurement (mjfinger/data/measurements.toml: value, source, and what was read - an abstract, a full",
         "text, or a secondary quotation not yet checked against the original) is reproduced by the experiment named,",
         "under the default model (`mujoco`: the MJCF tendons fitted to Table 2), the paper's analytic moment arms",
         "(`analytic`), and the evidence model (`evidence`: `model.moment_arm_data = evidence`, every tendon x joint pair",
         "from a measurement, then MyoHand, then Table 2 - docs/moment_arms.md - on its MJCF routes).",
         "Verdicts on secondary quotations are provisional. Each experiment's numbers (posture, load, passive springs,",
         "criterion), each with its source and status, are in its file in experiments/validation/. The `measured`",
         "moment-arm option (`model.moment_arm_data = measured`) is not compared here; docs/reproduction.md",
         "scores it against the paper's findings.", "",
         "| group | quantity | measured (source; text read) | experiment | criterion | "
         + " | ".join(f"{s} ({SOURCE_LABELS[s]})" for s in SOURCES) + " |",
         "|---|---|---|---|---|" + "---|" * len(SOURCES)]
    for c in comps:
        cells = []
        for s in SOURCES:
            h = c.holds[s]
            verdict = "not reproduced" if h is None else ("**agrees**" if h else "**disagrees**")
            r = f", ratio {c.ratio[s]:.2f}" if c.ratio[s] is not None else ""
            cells.append(f"{c.model[s]}{r}; {verdict}")
        L.append(f"| {c.group} | {c.quantity} | {c.measured} ({c.source.split('(')[0].strip()}; {c.text}) | {c.experiment} | "
                 f"{c.criterion} | " + " | ".join(cells) + " |")
    L += ["", "## Disagreements and what drives them", ""]
    for c in comps:
        if c.mechanism:
            L.append(f"- **{c.id}**: {c.mechanism}")
    agree = {s: sum(1 for c in comps if c.holds[s]) for s in SOURCES}
    scored = sum(1 for c in comps if c.holds[SOURCES[0]] is not None)
    L += ["", f"Scored: {scored} comparisons; agreeing: " + ", ".join(f"{agree[s]} ({SOURCE_LABELS[s]})" for s in SOURCES) + ".",
          "", "## Sources", ""]
    for c in comps:
        L.append(f"- {c.source} - read: {c.text}.")
    L += [""]
    return "\n".join(L), comps


def main(argv=None) -> int:
    """`python -m mjfinger.study.validation [--write] [--out FILE.md]`: docs/validation.md (mjfinger.study.docgen)."""
    ap = docgen.parser("python -m mjfinger.study.validation", __doc__.splitlines()[0])
    return docgen.run(argv, ap, "docs/validation.md", "python -m mjfinger.study.validation --write",
                      lambda args, figure_dir: build()[0])


if __name__ == "__main__":
    sys.exit(main())
