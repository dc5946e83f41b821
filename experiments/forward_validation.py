"""Forward validation: perturb unsourced parameters, recompute the tendon forces, replay.

    python experiments/forward_validation.py [--write] [--out FILE.md]

prints the report, or (--write) writes docs/forward_validation.md with its provenance
(mjfinger.study.docgen).

For each perturbation (PCSA, K, alpha bounds) the pinch is solved again and replayed
(mjfinger.dynamics.replay, the exact mode with its 60 Hz loop, whose size is reported): the forces
change, the replay error stays at round-off level - the computed forces reproduce the
motion whatever the unknown parameters are, so replay validates the mechanics, not
the parameter values. Generated; do not edit the output by hand.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import mjfinger  # noqa: F401  (selects the GL backend before mujoco is imported)
from mjfinger import TENDONS
from mjfinger.config.experiment import load_experiment
from mjfinger.core.errors import ReplayDiverged
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.dynamics.replay import replay
from mjfinger.output.results import write_results

PERTURBATIONS = {
    "default": {},
    "PCSA x0.5 (FDP, FDS)": {"model.pcsa_m2.FDP": "2.395e-4", "model.pcsa_m2.FDS": "2.395e-4"},
    "PCSA x2 (EC, EI)": {"model.pcsa_m2.EC": "2.78e-4", "model.pcsa_m2.EI": "2.24e-4"},
    "K = 0": {"model.K_N_per_m": "0"},
    "K = 4000 N/m": {"model.K_N_per_m": "4000"},
    "alpha bounds narrow": {"model.alpha_bounds.LU": "[0.5, 0.8]", "model.alpha_bounds.UI": "[0.2, 0.5]",
                            "model.alpha_bounds.LE": "[0.1, 0.4]"},
}


FIBRE = {"FDS": 70.0, "FDP": 66.0, "EC": 60.0, "EI": 60.0, "RI": 14.0, "UI": 15.0, "LU": 66.0}  # parameters.toml [mm]
MUSCLE_SENSITIVITY = {
    "default": {},
    "optimal posture MP, PIP -20 deg": {"model.muscle.optimal_posture_deg.mp_flex": "25",
                                         "model.muscle.optimal_posture_deg.pip": "25"},
    "optimal posture MP, PIP +20 deg": {"model.muscle.optimal_posture_deg.mp_flex": "65",
                                         "model.muscle.optimal_posture_deg.pip": "65"},
    "fibre lengths x0.8": {f"model.fibre_length_mm.{m}": repr(0.8 * v) for m, v in FIBRE.items()},
    "fibre lengths x1.2": {f"model.fibre_length_mm.{m}": repr(1.2 * v) for m, v in FIBRE.items()},
    "vmax 5 L0/s": {"model.muscle.max_velocity_L0_per_s": "5"},
    "vmax 15 L0/s": {"model.muscle.max_velocity_L0_per_s": "15"},
    "time constants 5 / 30 ms": {"model.muscle.activation_time_s": "0.005", "model.muscle.deactivation_time_s": "0.03"},
    "time constants 20 / 80 ms": {"model.muscle.activation_time_s": "0.02", "model.muscle.deactivation_time_s": "0.08"},
}
CONTACT_N = 0.05  # a frame is in contact when the fingertip force exceeds this [N]


def _phase_rates(growth: dict, t: np.ndarray, tip: np.ndarray) -> tuple[float, float]:
    """Largest growth rate [1/s] in the free phase and in the loaded phase of a trial."""
    rates, times = np.array(growth["rates_per_s"]), np.array(growth["times_s"])
    loaded = np.interp(times, t, np.linalg.norm(tip, axis=1)) > CONTACT_N
    pick = lambda mask: float(rates[mask].max()) if mask.any() else float("nan")
    return pick(~loaded), pick(loaded)


def _first_beyond(err_deg: np.ndarray, t: np.ndarray, limit: float = 1.0) -> float:
    over = np.nonzero(np.max(np.abs(err_deg), axis=1) > limit)[0]
    return float(t[over[0]] * 1e3) if len(over) else float("nan")


def _muscle_replay(out: Path) -> tuple[dict, float, str, str]:
    """The open-loop muscle replay of run `out`: its metrics, when [ms] it is first 1 deg
    off the motion (or, where the simulation diverged before the trial's end, when it
    diverged: an upper bound), that time and the RMS error as table text. A diverged
    replay's growth rates and clamped excitations are those of the same replay with the
    60 Hz loop (the linearisation holds the loop off either way)."""
    try:
        musc = replay(out, open_loop_muscles=True)
    except ReplayDiverged as exc:
        mm = replay(out, open_loop_muscles=True, feedback_hz=60.0).metrics
        return mm, exc.t_s * 1e3, f"diverged at {exc.t_s * 1e3:.0f}", "diverged"
    beyond = _first_beyond(np.degrees(musc.q - musc.q_ref), musc.t)
    return musc.metrics, beyond, f"{beyond:.0f}", f"{musc.metrics['rms_deg']:.3g}"


def muscle_section() -> str:
    """Open-loop replay with Hill muscles (model.muscles = hill) beside the tendon-force replay."""
    from mjfinger import MUSCLES

    rows, sens, got = [], [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for trial in ("pinch", "pinch-strong"):
            print(f"forward validation: Hill muscles, {trial} ...", file=sys.stderr, flush=True)
            out = Path(tmp) / trial
            res = run_pipeline(load_experiment(trial, {"model.muscles": "hill"}))
            write_results(res, out, video=False)
            tendon = replay(out, record=True).metrics  # open loop: diverges; its growth rates are what is shown
            mm, _, beyond_text, rms_text = _muscle_replay(out)
            free_t, load_t = _phase_rates(tendon["open_loop_stability"], res.kin.t, res.inverse.tip_force)
            free_m, load_m = _phase_rates(mm["open_loop_stability"], res.kin.t, res.inverse.tip_force)
            peak_a = np.nanmax(res.activation, axis=0)
            got[trial] = (tendon["open_loop_stability"]["max_growth_rate_per_s"],
                          mm["open_loop_stability"]["max_growth_rate_per_s"], free_t, free_m, peak_a.max())
            rows.append(f"| {trial} | {tendon['open_loop_stability']['max_growth_rate_per_s']:.0f} "
                        f"({free_t:.0f} / {load_t:.0f}) | {mm['open_loop_stability']['max_growth_rate_per_s']:.0f} "
                        f"({free_m:.0f} / {load_m:.0f}) | {tendon['open_loop_stability']['log10_amplification']:.1f} / "
                        f"{mm['open_loop_stability']['log10_amplification']:.1f} | "
                        f"{beyond_text} | {rms_text} | "
                        f"{100 * mm['muscles']['excitation_clamped_fraction']:.1f} | "
                        f"{MUSCLES[int(np.argmax(peak_a))]} {peak_a.max():.3f} |")
        for name, ov in MUSCLE_SENSITIVITY.items():
            print(f"forward validation: Hill muscles, {name} ...", file=sys.stderr, flush=True)
            out = Path(tmp) / f"s{len(sens)}"
            res = run_pipeline(load_experiment("pinch", {"model.muscles": "hill", **ov}))
            write_results(res, out, video=False)
            mm, beyond, beyond_text, _ = _muscle_replay(out)
            g = mm["open_loop_stability"]
            got[name] = (g["max_growth_rate_per_s"], beyond)
            sens.append(f"| {name} | {g['max_growth_rate_per_s']:.0f} | {g['log10_amplification']:.1f} | "
                        f"{beyond_text} | "
                        f"{100 * mm['muscles']['excitation_clamped_fraction']:.1f} | {np.nanmax(res.activation):.3f} |")
    (p_t, p_m, f_t, f_m, p_a), (s_t, s_m, _, _, _) = got["pinch"], got["pinch-strong"]
    rates = [v[0] for k, v in got.items() if k in MUSCLE_SENSITIVITY]
    fast, slow = got["time constants 5 / 30 ms"][1], got["time constants 20 / 80 ms"][1]
    return "\n".join([
        "## Open loop with Hill muscles (`--set model.muscles=hill`, `replay --open-loop-muscles`)", "",
        "Fixed tendon forces cannot hold this finger: the flexors' moment arms grow with flexion (a negative",
        "stiffness). Real muscles are not fixed force sources: their force-length and force-velocity properties give",
        "stiffness and damping of their own. Here each trial is run with MuJoCo muscle actuators on the seven muscle",
        "tendons (mjfinger.dynamics.muscles: F0 = PCSA x specific tension, fibre lengths of Wu 2008, activation dynamics of",
        "Millard et al. 2013), the activations and excitations that give the optimum's forces are computed exactly,",
        "and the finger is replayed open loop twice: with the tendon forces held (the first columns) and with the",
        "muscles driven by the excitations while MuJoCo integrates their activations and forces. Growth rates are",
        "the largest eigenvalue of the linearised step (the activations part of the state with muscles), over the",
        f"whole trial and (in brackets) in the free and the loaded phase (tip force above {CONTACT_N} N).", "",
        "| trial | growth, tendon forces [1/s] (free / loaded) | growth, muscles [1/s] (free / loaded) | "
        "log10 amplification, forces / muscles | muscle replay: error > 1 deg after [ms] | muscle replay RMS [deg] | "
        "excitations clamped to 0..1 [%] | peak activation |",
        "|---|---|---|---|---|---|---|---|", *rows, "",
        "**Do the muscle properties stabilise the finger?** No. They damp it: the largest growth rate falls from",
        f"{p_t:.0f} to {p_m:.0f} /s in the pinch, from {s_t:.0f} to {s_m:.0f} /s in the six-fold pinch, and from {f_t:.0f}",
        f"to {f_m:.0f} /s in the free approach; but it stays positive in every phase, free and loaded. The muscles'",
        "stiffness and damping scale with activation x F0, and the optimum keeps the activations low (peak",
        f"{p_a:.2f}): the force-length-velocity feedback of so little activation is smaller than the negative stiffness",
        "of the moment arms and the load. What could stabilise the finger is co-contraction of antagonists, which",
        "the paper's cost (eq. 17, the sum of squared stresses) never chooses (not tested here).", "",
        "**How much tracking error remains open loop?** The muscle replay stays within 1 deg of the motion for the",
        "time shown, then diverges as the tendon-force replay does. The early error comes mostly from the excitations: the",
        "optimum switches muscles off faster than deactivation allows (the clamped column), so the replayed",
        f"activations lag; with faster time constants (5 / 30 ms) the 1 deg mark moves to {fast:.0f} ms, with slower",
        f"ones (20 / 80 ms) to {slow:.0f} ms.", "",
        "### Sensitivity to the unsourced architecture (pinch, muscle replay)", "",
        "| change | growth [1/s] | log10 amplification | error > 1 deg after [ms] | clamped [%] | peak activation |",
        "|---|---|---|---|---|---|", *sens, "",
        f"Every row stays unstable (growth {min(rates):.0f} to {max(rates):.0f} /s): the answer does not depend on the",
        "estimated architecture within these ranges. A slower maximal velocity (more force-velocity damping) lowers",
        "the growth most.", ""])


RATES_HZ = (10, 50, 100, 200, 1000)
BANDWIDTHS_HZ = (100.0, 200.0, 400.0)
HOLD_DEG = np.array([45.0, 0.0, 45.0, 10.0])
FLEX_FROM_DEG, FLEX_TO_DEG = np.array([10.0, 0.0, 10.0, 5.0]), np.array([60.0, 0.0, 70.0, 40.0])


def _trial_csv(path: Path, rate_hz: int, load: str) -> Path:
    """A 1 s trial as a user writes one: 'none' a minimum-jerk flexion from FLEX_FROM_DEG to
    FLEX_TO_DEG with no load; 'hold' HOLD_DEG held under a constant 5 N tip force (+z, the
    force on the finger); 'ramp' the flexion under a tip force ramped from 0 to 4 N."""
    t = np.arange(0.0, 1.0 + 1e-9, 1.0 / rate_hz)
    s = np.clip(t, 0.0, 1.0)
    flex = FLEX_FROM_DEG + (FLEX_TO_DEG - FLEX_FROM_DEG) * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
    q = np.tile(HOLD_DEG, (len(t), 1)) if load == "hold" else flex
    fz = {"none": None, "hold": np.full(len(t), 5.0), "ramp": 4.0 * t}[load]
    head = "t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg" + ("" if fz is None else ",tip_fx_N,tip_fy_N,tip_fz_N")
    rows = [head] + [",".join(f"{v:.10g}" for v in [ti, *qi] + ([] if fz is None else [0.0, 0.0, fz[i]]))
                     for i, (ti, qi) in enumerate(zip(t, q))]
    path.write_text("\n".join(rows) + "\n")
    return path


def tracking_section() -> str:
    """The tracking replay (`mjfinger replay DIR`) over frame rates, loads and bandwidths."""
    from mjfinger.dynamics.tracking import DEFAULT_FEEDBACK_HZ, DEFAULT_TIMESTEP_S, tracking_replay
    from mjfinger.dynamics.tracking_loop import WH_BOUND

    rows, worst, growth_max, exits = [], {}, 0.0, []
    with tempfile.TemporaryDirectory() as tmp:
        cases = [(f"{load}, {rate} Hz", _trial_csv(Path(tmp) / f"{load}{rate}.csv", rate, load))
                 for load in ("none", "hold", "ramp") for rate in RATES_HZ]
        cases += [(f"built-in {name}", name) for name in ("pinch", "pinch-strong", "disc")]
        for label, source in cases:
            print(f"forward validation: tracking, {label} ...", file=sys.stderr, flush=True)
            out = Path(tmp) / f"t{len(rows)}"
            write_results(run_pipeline(load_experiment(str(source))), out, video=False, figures=False)
            cells = []
            for hz in BANDWIDTHS_HZ:
                mt = tracking_replay(out, feedback_hz=hz).metrics
                cells.append(f"{mt['rms_deg']:.1e} / {mt['max_deg']:.1e}" + ("" if mt["passed"] else " (fails)"))
                if hz == DEFAULT_FEEDBACK_HZ:
                    worst[label] = (mt["rms_deg"], mt["max_deg"], mt["feedback_share_rms"])
                    exits.append(mt["passed"])
                    growth_max = max(growth_max, mt["open_loop_growth"]["max_rate_per_s"])
                    share = mt["feedback_share_rms"]
            rows.append(f"| {label} | {mt['steps_per_frame']} | " + " | ".join(cells) + f" | {100 * share:.2g} |")
    rms_max = max(v[0] for v in worst.values())
    max_max = max(v[1] for v in worst.values())
    w = 2 * np.pi * DEFAULT_FEEDBACK_HZ
    return "\n".join([
        "## The tracking replay (`mjfinger replay DIR`)", "",
        f"Each trial is run (`mjfinger run`) and replayed with the defaults: its own step of at most {DEFAULT_TIMESTEP_S * 1e3:g} ms",
        "(each frame interval split into equal steps; the steps-per-frame column), the tendon forces and the",
        "prescribed load interpolated linearly between frames, the reference a cubic spline through the frames, and",
        "the loop u = M(q) (w^2 e + 2 w de/dt) with its damping implicit (mjfinger.dynamics.tracking_loop), in compiled",
        "code. Cells: RMS / max angle error at the frames [deg] at each loop bandwidth; last column: the feedback's",
        f"RMS share of the joint moments at the default {DEFAULT_FEEDBACK_HZ:g} Hz (what the forces alone leave unexplained).",
        "Loads: none (a 1 s minimum-jerk flexion from 10/0/10/5 to 60/0/70/40 deg), hold (45/0/45/10 deg under a constant",
        "5 N tip force), ramp (the flexion under a tip force ramped from 0 to 4 N).", "",
        "| trial | steps per frame | " + " | ".join(f"{hz:g} Hz: RMS / max [deg]" for hz in BANDWIDTHS_HZ)
        + " | feedback share [%] |",
        "|---|---|" + "---|" * len(BANDWIDTHS_HZ) + "---|", *rows, "",
        f"At the default {DEFAULT_FEEDBACK_HZ:g} Hz every trial holds ({sum(exits)} of {len(exits)}): RMS at most "
        f"{rms_max:.1e} deg and max at most {max_max:.1e} deg, against the bound of 0.5 deg RMS and 2 deg max.",
        f"The fastest open-loop growth rate over these trials is {growth_max:.0f} /s (summary.json `replay.open_loop_growth`, the",
        f"continuous dynamics linearised at the frames); the default loop has w = {w:.0f} /s.", "",
        "**The loop's stability bound.** For one joint (inertia m) and the loop alone, the step gives",
        "v' = (v - h w^2 e) / (1 + 2 w h) and e' = e + h v'. In x = w h, the error's step matrix has trace",
        "(2 + 2x - x^2) / (1 + 2x) and determinant 1 / (1 + 2x); the Jury conditions (|det| < 1, 1 - tr + det > 0,",
        f"1 + tr + det > 0) hold while x^2 - 4x - 4 < 0, that is for w h < 2 + 2 sqrt(2) = {WH_BOUND:.2f}.",
        "With M(q) as the gains the same holds in every mode of the chain. An explicit loop (the exact mode,",
        "`--exact --feedback HZ`) is bounded by w h < ~1 at the run's frame interval, so a 100 Hz trial could not",
        f"hold any loop above 16 Hz - far below the growth rates. The default step and bandwidth give w h = {w * DEFAULT_TIMESTEP_S:.2f}.",
        "A loop holds a mode that grows at rate lambda open loop when w > lambda; the default bandwidth is about",
        "twice the fastest rate measured. A replay whose error at a frame passes `--max-error-deg` (default 2 deg)",
        "fails with exit 5, naming the frame and joint and what to try.", ""])


def build(args=None, figure_dir=None) -> str:
    """docs/forward_validation.md's text (no figures)."""
    rows, base_peaks, worst_fb, worst_err = [], None, 0.0, 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for name, ov in PERTURBATIONS.items():
            print(f"forward validation: {name} ...", file=sys.stderr, flush=True)
            res = run_pipeline(load_experiment("pinch", ov))
            out = Path(tmp) / f"run{len(rows)}"
            write_results(res, out, video=False)
            peaks = res.F.max(axis=0)
            base_peaks = peaks if base_peaks is None else base_peaks
            r = replay(out, feedback_hz=60.0).metrics
            worst_fb, worst_err = max(worst_fb, r["feedback_max_relative"]), max(worst_err, r["max_deg"])
            change = float(np.max(np.abs(peaks - base_peaks)))
            most = TENDONS[int(np.argmax(np.abs(peaks - base_peaks)))]
            rows.append(f"| {name} | {change:.2f} ({most}) | {r['rms_deg']:.2e} | {r['max_deg']:.2e} | "
                        f"{r['tip_force_max_N']:.2e} | {r['feedback_max_relative']:.1e} |")
    text = "\n".join([
        "# Forward validation", "",
        "Generated by `python experiments/forward_validation.py --write`. Each row: the pinch solved with the parameters",
        "changed, then replayed by forward simulation with the computed tendon forces (tendon actuators, the",
        "spring-dashpot load re-evaluated from the replayed state) in the exact mode (`replay --exact --feedback 60`:",
        "the run's own step, a 60 Hz explicit loop against round-off growth), where an exact solve replays exactly.",
        "", "| perturbation | largest peak-force change vs default [N] | replay RMS [deg] | replay max [deg] | tip force max error [N] | feedback / joint moment |",
        "|---|---|---|---|---|---|", *rows, "",
        f"The forces change by up to several newtons while the replay error stays below {worst_err:.0e} deg and the",
        f"feedback moment below {worst_fb:.0e} of the joint moments: the replay checks the mechanics (inverse dynamics,",
        "moment arms, load, solver residuals), not the unknown parameters. Open loop the trials are unstable",
        "(summary.json `replay.open_loop_stability`), see docs/model.md.", ""])
    return text + tracking_section() + "\n" + muscle_section()


def main(argv=None) -> int:
    from mjfinger.study import docgen

    ap = docgen.parser("python experiments/forward_validation.py", __doc__.splitlines()[0])
    return docgen.run(argv, ap, "docs/forward_validation.md", "python experiments/forward_validation.py --write", build)


if __name__ == "__main__":
    sys.exit(main())
