"""Writing a run: frames.csv, summary.json, model.xml, model.mjb, figures, video.

Chunks of mjfinger.dynamics.pipeline are written as they come (memory is one chunk); the folder
is claimed, written aside and moved into place by mjfinger.io.outdir.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import mujoco
import numpy as np

from mjfinger import JOINTS, MUSCLES, TENDONS, __version__
from mjfinger.config.experiment import Experiment
from mjfinger.core.errors import UserError
from mjfinger.core.progress import StageProgress
from mjfinger.core.status import SOLVED
from mjfinger.dynamics.capability import CapabilityProblem, cannot_move
from mjfinger.dynamics.cocontraction import joint_moments_by_side
from mjfinger.dynamics.compiled import loop_status, rounds_status
from mjfinger.dynamics.criteria import CRITERIA
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.dynamics.run_result import RunResult, combined_digest
from mjfinger.dynamics.solvers import resolve
from mjfinger.io import frames as frames_mod
from mjfinger.io.outdir import claimed_out_dir, read_json, write_file_atomic
from mjfinger.model.contact import PlateFixture
from mjfinger.model.lesions import lesion_of
from mjfinger.model.moment_arm_data import pair_sources
from mjfinger.model.routing import mp_hinge_order
from mjfinger.output import plots, render
from mjfinger.output.measured_ranges import MeasuredRanges
from mjfinger.output.measured_ranges import report_line as measured_line
from mjfinger.output.plots import write_replay_figure


def write_frame_rows(res: RunResult, f) -> None:
    """Append the frames of a run (or of one chunk of it) to an open frames.csv (the text
    a chunk worker formatted already, mjfinger.dynamics.pipeline, when it has one)."""
    if res.frames_text is not None:
        f.write(res.frames_text)
        return
    head, status, tail = frames_mod.table_of(res)
    frames_mod.write_rows(f, head.tolist(), status, tail.tolist())


class RunTotals:
    """What summary.json says of a run, gathered chunk by chunk (memory flat in frames)."""

    def __init__(self):
        self.frames = 0
        self.counts: dict[str, int] = {}
        self.seconds: dict[str, float] = {}
        self.osqp_frames = 0
        self.motion_reused = 0  # frames whose inverse-dynamics pass was reused (superposition)
        self.motion_digests: list[str] = []
        self.torque_max, self.tau_max, self.constraint_max = 0.0, 0.0, 0.0
        self.passive_max = 0.0
        self.peak = np.full(len(TENDONS), np.nan)
        self.sum_F, self.n_solved = np.zeros(len(TENDONS)), 0
        self.peak_activation = np.full(len(MUSCLES), np.nan)
        self.h = None
        self.muscles = None  # MuscleArchitecture of a model.muscles = hill run
        self.u_min, self.u_max = np.full(len(MUSCLES), np.inf), np.full(len(MUSCLES), -np.inf)
        self.u_outside = 0  # frames whose excitation lies outside 0..1
        self.first_failed: dict | None = None  # {frame, t_s, status} of the first unsolved frame
        self.antagonist_max = np.zeros(len(JOINTS))  # the largest antagonist moment per joint [N m] (co-contraction)
        self.antagonist_t = np.full(len(JOINTS), np.nan)  # and when [s]
        self.antagonist_net = np.full(len(JOINTS), np.nan)  # the net tendon moment there [N m]
        self.antagonist_sum = np.zeros(len(JOINTS))
        self.measured = MeasuredRanges()  # the forces beside the measured ranges, phase by phase

    def add(self, res: RunResult) -> None:
        """Add a chunk's frames: status counts, seconds, residuals, peak and mean forces, activations and excitations."""
        if self.first_failed is None:
            bad = [i for i, s_ in enumerate(res.status) if s_ not in SOLVED]
            if bad:
                self.first_failed = {"frame": res.first_frame + bad[0], "t_s": float(res.kin.t[bad[0]]),
                                     "status": res.status[bad[0]]}
        self.frames += len(res.status)
        for s_ in res.status:
            self.counts[s_] = self.counts.get(s_, 0) + 1
        for k, v in res.seconds.items():
            self.seconds[k] = self.seconds.get(k, 0.0) + v
        self.osqp_frames += int(res.solver_info.get("osqp_frames") or 0)
        self.motion_reused += int(res.solver_info.get("motion_reused_frames") or 0)
        self.motion_digests.append(res.motion_digest)
        r = res.residuals
        self.torque_max = max(self.torque_max, r["torque_max_Nm"])
        self.tau_max = max(self.tau_max, r.get("tau_max_Nm", 0.0))
        self.constraint_max = max(self.constraint_max, r["constraint_max_N"])
        self.passive_max = max(self.passive_max, float(np.max(np.abs(res.inverse.passive))))
        if np.any(np.isfinite(res.F)):
            self.peak = np.fmax(self.peak, np.nanmax(res.F, axis=0))
        solved = np.array([s_ in SOLVED for s_ in res.status], dtype=bool)
        self.measured.add(res.kin.t, res.kin.v, res.F, res.inverse.tip_force, solved)
        if solved.any():
            self.sum_F += res.F[solved].sum(axis=0)
            self.n_solved += int(solved.sum())
            flexing, extending = joint_moments_by_side(res.W[solved], res.F[solved])
            antagonist = np.minimum(flexing, extending)
            self.antagonist_sum += antagonist.sum(axis=0)
            k = antagonist.argmax(axis=0)
            for j in np.nonzero(antagonist[k, range(len(JOINTS))] > self.antagonist_max)[0]:
                self.antagonist_max[j] = antagonist[k[j], j]
                self.antagonist_t[j] = float(res.kin.t[solved][k[j]])
                self.antagonist_net[j] = float(flexing[k[j], j] - extending[k[j], j])
        if res.activation is not None and np.any(np.isfinite(res.activation)):
            self.peak_activation = np.fmax(self.peak_activation, np.nanmax(res.activation, axis=0))
        self.h = res.kin.h
        if res.excitation is not None:
            self.muscles = res.muscles
            u = res.excitation
            finite = np.isfinite(u)  # unsolved frames carry NaN (np.nanmin would warn on an all-NaN chunk)
            self.u_min = np.minimum(self.u_min, np.where(finite, u, np.inf).min(axis=0, initial=np.inf))
            self.u_max = np.maximum(self.u_max, np.where(finite, u, -np.inf).max(axis=0, initial=-np.inf))
            self.u_outside += int(np.sum(np.any((u < -EXCITATION_TOL) | (u > 1.0 + EXCITATION_TOL), axis=1)))


def _solver_block(exp: Experiment, tot: RunTotals) -> dict:
    """summary.json "solver"'s first keys: which solver answered which criterion
    (mjfinger.dynamics.solvers.TABLE), and the EMG bounds when the run had them."""
    params = exp.params
    entry = resolve(params, emg=exp.emg is not None)
    name = entry.name
    if name == "active_set" and tot.osqp_frames:  # it left some frames to OSQP
        name = "active_set+osqp"
    crit = CRITERIA[params.value("solver.cost")]
    out = {"name": name, "formulation": "convex problem in (F, P = alpha F), eqs. (14)-(16)" if name != "paper_slsqp"
           else "the bilinear problem in (F, alpha), eqs. (14)-(17), solved locally",
           "cost": {"criterion": crit.name, "formula": crit.formula, "unit": crit.unit, "source": crit.source},
           "method": entry.solver + ("; reserve moments where the muscles alone cannot meet the joint moments"
                                     if params.value("solver.reserves") else ""),
           "active_set_rounds": rounds_status() if name.startswith("active_set") else f"not used (solver: {name})"}
    if exp.emg is not None:
        listed = [m for j, m in enumerate(MUSCLES) if not np.all(np.isnan(exp.emg[:, j]))]
        out["emg"] = {"file": params.value("load.emg"), "tolerance": params.value("solver.emg_tolerance"), "muscles": listed,
                      "infeasible_frames": tot.counts.get("emg_infeasible", 0)}
    return out


def lesion_block(exp: Experiment) -> dict | None:
    """summary.json "lesion" of a run with lost or transferred muscles (mjfinger.model.lesions):
    what was lost and moved, and the joint directions no muscle left can turn at the trial's
    first posture (capability.cannot_move; allowed, and named); None for an intact finger."""
    lesion = lesion_of(exp.params)
    if lesion.intact:
        return None
    try:
        stuck = cannot_move(CapabilityProblem(exp.params, exp.trajectory.q[0]))
    except UserError as exc:  # a posture the LP cannot set up (a singular Jacobian): said, not hidden
        stuck = f"not computed: {exc}"
    return {"description": lesion.describe(), "lost": sorted(lesion.lost), "transfers": [list(t) for t in lesion.transfers],
            "transfer_route": exp.params.value("model.transfer_route") if lesion.transfers else None,
            "cannot_move_at_first_frame": stuck}


def summary_dict(res: RunResult | RunTotals, exp: Experiment | None = None, fixture: PlateFixture | None = None) -> dict:
    """summary.json of a joined run, or of the totals of a streamed one (then give the
    experiment and the fixture)."""
    if isinstance(res, RunResult):
        exp, fixture = res.experiment, res.fixture
        tot = RunTotals()
        tot.add(res)
    else:
        tot = res
    n = tot.frames
    counts = tot.counts
    failed = sum(v for k, v in counts.items() if k not in SOLVED)
    residuals = {"torque_max_Nm": tot.torque_max, "torque_max_relative": tot.torque_max / max(tot.tau_max, 1e-12),
                 "constraint_max_N": tot.constraint_max}
    return {
        "experiment": exp.name,
        "origin": exp.origin,
        "trajectory": {"frames": n, "dt_s": tot.h, "note": exp.trajectory.note,
                       "derivatives": "Euler-consistent finite differences (mjfinger.io.trajectory)"},
        "parameters": exp.params.summary(),
        "moment_arm_sources": pair_sources(exp.params),  # where each tendon x joint pair's arm came from
        "mp_hinge_order": mp_hinge_order(exp.params.value("model.moment_arm_data")),  # which MP hinge turns the other's axis
        "residuals": residuals,
        **({"lesion": block} if (block := lesion_block(exp)) is not None else {}),
        "solver": {**_solver_block(exp, tot),
                   "osqp_frames": tot.osqp_frames,
                   "frames": n, "failed_frames": failed, "first_failed_frame": tot.first_failed, "status_counts": counts,
                   "reserve_frames": counts.get("reserve", 0), "seconds": round(sum(tot.seconds.values()), 3),
                   "stage_seconds": {k: round(v, 4) for k, v in tot.seconds.items()}},
        "inverse_dynamics": {
            "motion_digest": combined_digest(tot.motion_digests) if tot.motion_digests else "",
            "frames_reused": tot.motion_reused,
            "loop": loop_status(),
            "reuse": "the load-free inverse-dynamics pass (mj_inverse per frame: joint moments of the motion, tendon "
                     "lengths and Jacobians, the load point's Jacobian, the reactions' paths) depends only on the "
                     "compiled model and the states; a run with the same motion_digest earlier in this process reuses it "
                     "and applies its own load, tau = tau_motion - J^T f (exact: the same arithmetic)"},
        "fixture": None if fixture is None else {"type": "plate", "point_m": fixture.point.tolist(),
                                                 "normal": fixture.normal.tolist(),
                                                 "stiffness_N_per_m": fixture.stiffness, "damping_Ns_per_m": fixture.damping},
        "passive_moments_max_Nm": tot.passive_max,
        "co_contraction": co_contraction_block(tot),
        "measured_ranges": tot.measured.report(),
        "peak_forces_N": {t: float(tot.peak[i]) for i, t in enumerate(TENDONS)},
        "mean_forces_N": {t: float(tot.sum_F[i] / tot.n_solved) if tot.n_solved else float("nan") for i, t in enumerate(TENDONS)},
        "muscle_max_N": dict(zip(MUSCLES, ExtensorMechanism.from_params(exp.params).max_forces().tolist())),
        "peak_activation": {m: float(tot.peak_activation[i]) for i, m in enumerate(MUSCLES)},
        "muscles": muscles_summary(tot),
        "mujoco_version": mujoco.__version__,
        "mjfinger_version": __version__,
    }


def co_contraction_block(tot: RunTotals) -> dict:
    """summary.json "co_contraction": per joint the largest antagonist moment
    min(flexing, extending) [N m] over the solved frames (mjfinger.dynamics.cocontraction),
    when, the net tendon moment at that frame, and the mean over the frames."""
    n = max(tot.n_solved, 1)
    return {"definition": "antagonist moment min(sum of the flexing W_ij F_i, sum of the extending ones) at each joint",
            "unit": "N m",
            "joints": {j: {"antagonist_max_Nm": float(tot.antagonist_max[i]), "t_s": _finite_or_none(tot.antagonist_t[i]),
                           "net_at_max_Nm": _finite_or_none(tot.antagonist_net[i]),
                           "antagonist_mean_Nm": float(tot.antagonist_sum[i] / n)} for i, j in enumerate(JOINTS)}}


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def run_report(summary: dict) -> list[str]:
    """The lines `mjfinger run` prints after a run: the solver's counts and residuals, the
    co-contraction per joint, the forces beside the measured ranges, and a lesion's joint
    directions no muscle can move."""
    solver, res = summary["solver"], summary["residuals"]
    lines = [f"solver: {solver['frames']} frames, {solver['failed_frames']} failed, {solver['reserve_frames']} with "
             f"reserves; torque residual {res['torque_max_Nm']:.2e} N m, constraint residual {res['constraint_max_N']:.2e} N"]
    cc = summary["co_contraction"]["joints"]
    lines.append("co-contraction (largest antagonist moment, net tendon moment there): " + ", ".join(
        f"{j} {c['antagonist_max_Nm']:.3f} N m (net {c['net_at_max_Nm'] or 0.0:+.3f})" for j, c in cc.items()))
    if summary.get("measured_ranges"):
        lines.append(measured_line(summary["measured_ranges"]))
    if lesion := summary.get("lesion"):
        stuck = lesion["cannot_move_at_first_frame"]
        lines.append(f"lesion: {lesion['description']}" + "".join(
            f"; no muscle left can move {m['joint']} {'+' if m['direction'] > 0 else '-'}" for m in stuck if isinstance(m, dict)))
    return lines


EXCITATION_TOL = 1e-9  # an excitation this far outside 0..1 counts as outside (round-off below it)


def muscles_summary(tot: RunTotals) -> dict | None:
    """summary.json "muscles" of a model.muscles = hill run (None without Hill muscles)."""
    arch = tot.muscles
    if arch is None:
        return None
    return {
        "model": "MuJoCo muscle actuators (mjfinger.dynamics.muscles): F = F0 (a FL(l) FV(v) + FP(l)), rigid tendon, no pennation",
        "architecture": {m: {"F0_N": float(arch.F0[i]), "optimal_fibre_length_mm": float(arch.L0[i] * 1e3),
                             "tendon_length_range_mm": (arch.lengthrange[i] * 1e3).tolist(),
                             "fibre_length_range_L0": arch.span[i].tolist()} for i, m in enumerate(MUSCLES)},
        "curves": {"lmin": arch.lmin, "lmax": arch.lmax, "vmax_L0_per_s": arch.vmax, "fpmax": arch.fpmax,
                   "fvmax": arch.fvmax},
        "time_constants_s": {"activation": arch.tau_act, "deactivation": arch.tau_deact},
        "excitation_min": dict(zip(MUSCLES, [v if np.isfinite(v) else None for v in tot.u_min.tolist()])),
        "excitation_max": dict(zip(MUSCLES, [v if np.isfinite(v) else None for v in tot.u_max.tolist()])),
        "excitation_outside_0_1_frames": tot.u_outside,
        "note": "a_<muscle> in frames.csv is the activation giving each frame's tendon force at its fibre length and "
                "velocity; u_<muscle> the excitation reaching it through MuJoCo's activation dynamics. An excitation "
                "outside 0..1 means the optimum switches a muscle faster than its (de)activation allows: "
                "`replay --open-loop-muscles` clamps it, as MuJoCo does",
    }


def write_results(res: RunResult | Iterable[RunResult], out: Path, *, force: bool = False, video: bool = True,
                  figures: bool = True, progress: Callable[[str], None] | None = None,
                  inputs: Iterable[Path | str] = (), frames: bool = True, extra_files: dict[str, str] | None = None,
                  show_progress: bool = False, workers: int = 1, in_claimed: bool = False) -> dict:
    """Write the results folder atomically; returns the summary. `res` is a run or the
    chunks of one (iter_pipeline): chunks are written as they come, so memory stays
    one chunk. Nothing appears at `out` unless everything was written; the folder rules
    (--force, claims, inputs the folder may not hold) are mjfinger.io.outdir's.
    figures=False and video=False leave out the PNGs and the video (batches); frames=False
    writes only summary.json (lean sweeps: no frames.csv, models, figures or video);
    extra_files: name -> text written beside them. show_progress: the figures and the video
    report their progress (mjfinger.core.progress) on stderr. workers: processes drawing
    the figures (plots.write_run_figures). in_claimed: `out` lies in a folder the command
    has claimed (a batch's case: mjfinger.io.outdir.claimed_out_dir)."""
    chunks = [res] if isinstance(res, RunResult) else res
    with claimed_out_dir(out, force, kind="run", inputs=inputs, in_claimed=in_claimed) as tmp:
        tot, first, csv_s = RunTotals(), None, 0.0
        with open(tmp / "frames.csv", "w", newline="") if frames else contextlib.nullcontext() as f:
            if frames:
                f.write(frames_mod.HEADER + "\n")
            for chunk in chunks:
                if first is None:
                    first = chunk
                    if frames:
                        if not chunk.model_xml:
                            raise ValueError("write_results: the run was computed without its model text "
                                             "(run_pipeline model_text=False) and cannot write model.xml")
                        (tmp / "model.xml").write_text(chunk.model_xml)
                        (tmp / "model.mjb").write_bytes(chunk.model_mjb)  # the same model, every double exact (replay)
                t0 = time.perf_counter()
                if frames:
                    write_frame_rows(chunk, f)
                csv_s += time.perf_counter() - t0
                tot.add(chunk)
        if first is None:
            raise ValueError("write_results: no frames")
        summary = summary_dict(tot, first.experiment, first.fixture)
        summary["solver"]["stage_seconds"]["frames_csv"] = round(csv_s, 4)
        for name, text in (extra_files or {}).items():
            (tmp / name).write_text(text)
        if figures and frames:
            t0 = time.perf_counter()
            fmt = first.experiment.params.value("output.figure_format")
            if show_progress:
                with StageProgress("figures", plots.run_figure_count(first), "figure") as bar:
                    plots.write_run_figures(tmp / "frames.csv", tmp, title=first.experiment.name, fmt=fmt, tick=bar.update,
                                            workers=workers)
            else:
                plots.write_run_figures(tmp / "frames.csv", tmp, title=first.experiment.name, fmt=fmt, workers=workers)
            summary["solver"]["stage_seconds"]["figures"] = round(time.perf_counter() - t0, 4)
        if video and frames:
            t0 = time.perf_counter()
            msg = render.render_run(tmp, tmp / "video.mp4", summary=summary, show_progress=show_progress)
            summary["video"] = msg
            summary["solver"]["stage_seconds"]["video"] = round(time.perf_counter() - t0, 4)
        # a lean sweep case's summary is read by programs: compact (json's C encoder; an
        # indented dump is encoded in Python, several ms a case)
        (tmp / "summary.json").write_text((json.dumps(summary, indent=1) if frames else json.dumps(summary)) + "\n")
    return summary


def write_replay(res, run_dir: Path, *, also_as: str | None = None) -> None:
    """replay.csv, replay.png and summary.json "replay" (written atomically), whatever the
    mode (docs/interface.md); also_as: a second summary.json key that keeps this replay
    when another one replaces "replay" ("replay_muscles" for the open-loop muscle replay)."""
    run_dir = Path(run_dir)
    lines = ["t_s," + ",".join(f"{j}_deg" for j in JOINTS) + ",tip_fx_N,tip_fy_N,tip_fz_N\n"]
    for k in range(len(res.t)):
        vals = [res.t[k], *np.degrees(res.q[k]), *res.tip_force[k]]
        if not np.all(np.isfinite(vals)):  # a replay recorded past its divergence: the file ends there
            break
        lines.append(",".join(f"{v:.9g}" for v in vals) + "\n")
    write_file_atomic(run_dir / "replay.csv", "".join(lines))
    write_replay_figure(res, run_dir / "replay.png")
    s_path = run_dir / "summary.json"
    summary = read_json(s_path, "summary.json")
    summary["replay"] = res.metrics
    if also_as:
        summary[also_as] = res.metrics
    write_file_atomic(s_path, json.dumps(summary, indent=1) + "\n")


def past_bound_line(mt: dict) -> str:
    """The one line of a feedback replay past its bound (exit 5): the first frame and joint, and what to try."""
    fp = mt["first_past_bound"]
    err = "no state (diverged)" if fp["error_deg"] is None else f"{fp['error_deg']:+.3g} deg"
    return (f"error: replay: past its bound of {mt['max_error_deg']:g} deg at frame {fp['frame']} (t = {fp['t_s']:.4g} s), "
            f"{fp['joint']} {err}" + (f"; {mt['advice']}" if mt.get("advice") else ""))


def _tracking_lines(mt: dict) -> list[str]:
    g = mt["open_loop_growth"]
    return [f"replay ({mt['mode']}, {mt['actuation']}): joint angle error RMS {mt['rms_deg']:.3g} deg, max "
            f"{mt['max_deg']:.3g} deg; tip force error RMS {mt['tip_force_rms_N']:.3g} N, max {mt['tip_force_max_N']:.3g} N",
            f"feedback: max {mt['feedback_max_Nm']:.3g} N m, RMS {100 * mt['feedback_share_rms']:.2g}% of the joint moments "
            "(what the computed forces alone leave unexplained)",
            f"open-loop growth rate up to {g['max_rate_per_s']:.3g} /s (t = {g['t_of_max_s']:.3g} s) against the loop's "
            f"w = {2 * np.pi * mt['feedback_hz']:.3g} /s; w h = {mt['wh']:.2g} (stable below {mt['wh_bound']:.3g})",
            f"bound {mt['max_error_deg']:g} deg: " + ("held" if mt["passed"] else "passed - see the error line")]


def replay_report(mt: dict, run_dir: Path, *, also_as: str | None = None) -> list[str]:
    """The lines `mjfinger replay` prints from summary.json "replay" (mt): the errors, the
    open-loop stability, the muscles' errors, whether the replay left the range of motion
    (then its angles are no motion of the finger: said, not shown as a result) and what
    was written."""
    if mt["mode"].startswith("tracking"):
        lines = _tracking_lines(mt)
        lines.append(f"wrote {run_dir / 'replay.csv'}, replay.png; summary.json['replay']")
        return lines
    feedback = not mt["mode"].startswith("open loop")
    g = mt["open_loop_stability"]
    lines = [f"replay ({mt['mode']}, {mt['actuation']}): joint angle error RMS {mt['rms_deg']:.3g} deg, max "
             f"{mt['max_deg']:.3g} deg; tip force error RMS {mt['tip_force_rms_N']:.3g} N, max {mt['tip_force_max_N']:.3g} N"
             + (f"; feedback max {mt['feedback_max_Nm']:.3g} N m ({100 * mt['feedback_max_relative']:.2g}% of the MP moment)"
                if feedback else ""),
             f"open-loop stability: growth rate up to {g['max_growth_rate_per_s']:.3g} /s (at t = {g['t_of_max_s']:.3g} s), "
             f"unstable in {100 * g['unstable_fraction']:.0f}% of the trial; a round-off error can grow by "
             f"10^{g['log10_amplification']:.1f}"
             + ("; open loop cannot track this trial - the tracking replay (`mjfinger replay DIR`, no option) holds it"
                if not feedback and g["log10_amplification"] > 12 else "")]
    if "diverged" in mt:
        dv = mt["diverged"]
        lines.append(f"diverged at frame {dv['frame']} (t = {dv['t_s']:.4g} s)"
                     + (", MuJoCo reported bad accelerations" if dv["bad_accelerations"] else "")
                     + ("; the errors above are of the frames before it, replay.csv ends there" if not feedback else ""))
    if "muscles" in mt:
        mm = mt["muscles"]
        lines.append(f"muscles: activation error max {mm['activation_error_max']:.3g}; excitations clamped to 0..1 in "
                     f"{100 * mm['excitation_clamped_fraction']:.2g}% of the samples")
    rom = mt.get("range_of_motion", {})
    if rom.get("left"):
        lo, hi = rom["range_deg"]
        lines.append(f"warning: the replayed finger left its range of motion at t = {rom['t_s']:.4g} s ({rom['joint']} "
                     f"{rom['angle_deg']:.4g} deg, range {lo:.3g} to {hi:.3g} deg): from there replay.csv holds no motion of "
                     "a finger - these forces do not replay the motion open loop"
                     + ("" if feedback or "muscles" in mt else "; the tracking replay (`mjfinger replay DIR`) holds it"))
    lines.append(f"wrote {run_dir / 'replay.csv'}, replay.png; summary.json['replay']" + (f" (and ['{also_as}'])" if also_as else ""))
    return lines
