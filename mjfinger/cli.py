"""The `mjfinger` command line. The one place user errors become `error:` lines.

Every command exits 0 on success and 2 on bad arguments or files, printing a single
line that starts with `error:` on stderr (``--debug`` shows the traceback instead).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from mjfinger import JOINTS, TENDONS, __version__, api
from mjfinger.config.experiment import load_experiment
from mjfinger.core.assets import source_root
from mjfinger.core.children import clear_interrupt, interrupt_handler
from mjfinger.core.errors import ArgumentParser, UserError
from mjfinger.core.params import load_defaults, option_number, parse_sets, plain_count, plain_float, plain_int, plain_seed
from mjfinger.core.progress import StageProgress, outputs_outlive_their_reader
from mjfinger.core.status import FrameStatus
from mjfinger.dynamics.pipeline import MAX_THREADS, iter_pipeline
from mjfinger.dynamics.tracking import DEFAULT_FEEDBACK_HZ, DEFAULT_MAX_ERROR_DEG, DEFAULT_TIMESTEP_S, replay_with_options
from mjfinger.fitting import anatomy, fit
from mjfinger.fitting import report as fit_checks
from mjfinger.fitting.targets import changed_crossings
from mjfinger.io.frames import check_run_folder, significant
from mjfinger.io.outdir import check_out_dir, claimed_out_dir, read_json
from mjfinger.model import moment_arm_data
from mjfinger.model.finger import load_model, spatial_key
from mjfinger.model.routing import ROUTING_FILE, ROUTING_FILES, crossing_names, load_routing
from mjfinger.output import capability_plots, render
from mjfinger.output.opensim_export import export_opensim
from mjfinger.output.results import past_bound_line, replay_report, run_report, write_replay, write_results
from mjfinger.output.video_overlay import VIDEO_SIZES, VideoStyle, parse_colour_max, parse_video_size
from mjfinger.study import lesions
from mjfinger.study.batch import MAX_CASES, run_batch
from mjfinger.study.bench import check_timings, compare, compare_text, main_text, run_bench
from mjfinger.study.docgen import add_docs_arguments, docs_command
from mjfinger.study.processes import usable_cores

M_TO_MM = 1e3

# Exit codes (docs/interface.md): 0 success; 2 anything the user got wrong; 3 the command ran
# but could not obtain its result; 4 a batch with failed cases; 5 a feedback replay past its
# error bound; 130 interrupted; 1 only for a bug in mjfinger (an internal error).
EXIT_USER_ERROR = 2
EXIT_NOT_OBTAINED = 3
EXIT_CASES_FAILED = 4
EXIT_REPLAY_PAST_BOUND = 5
EXIT_INTERRUPTED = 130


def parse_posture(text: str, option: str = "--posture") -> np.ndarray:
    """'MP_FLEX,MP_ADD,PIP,DIP' in degrees -> angles [rad], shape (4,)."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 4:
        raise UserError(f"{option} {text!r}: expected 4 comma-separated angles in degrees (mp_flex,mp_add,pip,dip), got {len(parts)}")
    values = []
    for joint, part in zip(JOINTS, parts):
        v = plain_float(part)
        if v is None:
            raise UserError(f"{option} {text!r}: {joint} angle {part!r} is not a plain decimal number (degrees)")
        if not np.isfinite(v):
            raise UserError(f"{option} {text!r}: {joint} angle {part!r} is not a finite number (degrees)")
        values.append(v)
    return np.radians(values)


# ----------------------------------------------------------------------------
# moment-arms
# ----------------------------------------------------------------------------
def cmd_moment_arms(args: argparse.Namespace) -> int:
    """`mjfinger moment-arms`: print the tendon excursions and moment arms [mm] at --posture (a table, or one JSON object
    with --json); returns the exit status 0."""
    report = api.moment_arm_report(parse_posture(args.posture), args.source, args.moment_arm_data)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    p = report["posture_deg"]
    print(f"source: {report['source']}, data: {report['moment_arm_data']}   posture (deg): " + ", ".join(f"{j} {p[j]:g}" for j in JOINTS))
    print(f"{'tendon':<7}{'E [mm]':>9}" + "".join(f"{'W ' + j + ' [mm]':>16}" for j in JOINTS))
    for t in TENDONS:
        row = report["moment_arm_mm"][t]
        print(f"{t:<7}{report['excursion_mm'][t]:9.3f}" + "".join(f"{row[j]:16.3f}" for j in JOINTS))
    print("E > 0: shortening; W > 0: flexes/adducts that joint.  beta: " + ", ".join(f"{k} {v:g}" for k, v in report["beta"].items()))
    return 0


# ----------------------------------------------------------------------------
# fit-tendons
# ----------------------------------------------------------------------------
def cmd_fit_tendons(args: argparse.Namespace) -> int:
    """`mjfinger fit-tendons`: refit the MJCF tendon routing to the excursion model and rewrite models/ (or, --check, only
    measure the routes), printing the fit report as JSON; returns 0, or EXIT_NOT_OBTAINED (3) where the routes miss the
    documented tolerance or the anatomy target."""
    params = load_defaults()
    data = args.moment_arm_data
    derived = data != "table2"  # routes fitted to other arms than Table 2's
    if derived:
        if args.source == "fixed":
            raise UserError(f"--moment-arm-data {data}: the fixed-tendon model has no {data} variant; drop --source fixed")
        params = moment_arm_data.apply(params.with_overrides({"model.moment_arm_data": data}, origin="fit-tendons"))
    spatial = spatial_key(data)
    if args.check and (idle := next((o for o, v in (("--only", args.only), ("--starts", args.starts), ("--seed", args.seed),
                                                     ("--excursions-only", args.excursions_only)) if v), None)):
        raise UserError(f"fit-tendons: {idle} sets a refit; --check only measures the routes as they are - drop one")
    if not args.check:
        source_root("fit-tendons (a refit)")  # it rewrites models/: a source checkout's, never an installed package's
        only = None
        if args.only:
            only = [c.strip() for c in args.only.split(",") if c.strip()]
            unknown = [c for c in only if c not in crossing_names()]
            if unknown:
                raise UserError(f"--only: unknown crossing {unknown[0]!r}; expected names like {', '.join(crossing_names()[:4])}")
        elif derived:
            only = changed_crossings(load_defaults(), params)  # the crossings whose target the data change
        if args.anatomical and args.excursions_only:
            raise UserError("fit-tendons: --anatomical and --excursions-only exclude each other; the anatomy is the default")
        anatomical = not args.excursions_only
        # warm-started from the current routing, a few random starts suffice (about 30 s; 10
        # starts take over 3 minutes and reach the same fit errors to 0.001 mm)
        warm = anatomical and ROUTING_FILE.exists()  # no routing to start from: a fit from random starts
        starts = args.starts if args.starts is not None else (3 if warm else 48)
        fit.progress(f"fitting the tendon routing ({starts} starts per crossing, seed {args.seed}"
                     f"{', anatomical' if anatomical else ', excursions only'}) ...")
        # the routing as it stands: kept for the crossings not --only, and with --anatomical the first start
        # of every crossing; the measured/evidence routes are the Table 2 routes with the crossings their data
        # change refitted (a Table 2 refit is followed by theirs); under evidence no exemption, no bone demand
        start_from = ROUTING_FILES[data] if derived and args.only and ROUTING_FILES[data].exists() else ROUTING_FILE
        previous = load_routing(start_from) if (only or anatomical) and start_from.exists() else None
        routing = fit.fit_all(params, seed=args.seed, starts=starts, log=fit.progress, only=only,
                              previous=previous, anatomical=anatomical, exemptions=data != "evidence")
        fit_checks.write_models(params, routing, moment_arm_data=data)  # the report is computed on the written model
        report = fit_checks.fit_report(params, source=spatial)
        fit_checks.write_models(params, routing, report, moment_arm_data=data)
        if not derived:
            fit_checks.update_readme_table(report, fit_checks.fit_report(params, source="fixed"))
        for path in fit_checks.outputs(data):
            fit.progress(f"wrote {path}")
    report = fit_checks.fit_report(params, source=spatial if args.source == "mujoco" else args.source)
    verdict = fit_checks.verdict(report)
    report["verdict"] = verdict
    if args.source == "mujoco":
        # where the routes run: off the bones, outside the finger, inside a bone (mjfinger.fitting.anatomy)
        report["anatomy"] = anatomy.anatomy_report(load_model(spatial), params, demands=data != "evidence")
    print(json.dumps(report, indent=1))
    failing = list(verdict["failing"]) if args.source == "mujoco" else []
    if "anatomy" in report:
        a = report["anatomy"]
        w, tg = a["worst"], a["targets"]
        if data != "evidence":
            _say(f"routes: up to {w['off_bone_mm'][0]:.1f} mm off the bones ({w['off_bone_mm'][1]}), "
                 f"{w['beyond_envelope_mm'][0]:.1f} mm outside the soft-tissue envelope ({w['beyond_envelope_mm'][1]}; "
                 f"{w['beyond_table2_demand_mm'][0]:.2f} mm beyond what Table 2's arms demand, target "
                 f"<= {tg['beyond_table2_demand_mm']}), {w['inside_bone_mm'][0]:.2f} mm inside a bone "
                 f"({w['inside_bone_mm'][1]}; {w['inside_bone_beyond_table2_demand_mm'][0]:.2f} mm beyond what "
                 f"Table 2's arms demand ({w['inside_bone_beyond_table2_demand_mm'][1]}), target "
                 f"<= {tg['inside_bone_beyond_table2_demand_mm']}) over {a['postures']} postures")
        else:  # no demands, no exemptions: the plain measures are the targets
            _say(f"routes: up to {w['off_bone_mm'][0]:.1f} mm off the bones ({w['off_bone_mm'][1]}), "
                 f"{w['beyond_table2_demand_mm'][0]:.2f} mm outside the soft-tissue envelope "
                 f"({w['beyond_table2_demand_mm'][1]}; target <= {tg['beyond_table2_demand_mm']}), "
                 f"{w['inside_bone_beyond_table2_demand_mm'][0]:.2f} mm inside a bone "
                 f"({w['inside_bone_beyond_table2_demand_mm'][1]}, the Landsmeer I crossings included; target "
                 f"<= {tg['inside_bone_beyond_table2_demand_mm']}), {w['backtrack_mm'][0]:.2f} mm back toward the wrist "
                 f"(target <= {tg['backtrack_mm']}) over {a['postures']} postures")
    misses = []  # one error line with everything the check misses
    if failing:
        misses.append(f"{', '.join(failing)} worse than the documented tolerance (models/README.md)")
    if "anatomy" in report and not report["anatomy"]["targets"]["pass"]:
        tg, w = report["anatomy"]["targets"], report["anatomy"]["worst"]
        missed = [f"{measure} {w[measure][0]:.2f} > {tol} mm ({w[measure][1]})"
                  for measure, verdict, tol in anatomy.TARGETS if not tg[verdict]]
        misses.append(f"the routes miss the anatomy target ({', '.join(missed)}; models/README.md, 'Where the routes run')")
    if misses:
        print(f"error: fit-tendons --check: {'; '.join(misses)}", file=sys.stderr)
        return EXIT_NOT_OBTAINED
    return 0


# ----------------------------------------------------------------------------
# run / render
# ----------------------------------------------------------------------------
def _say(msg: str) -> None:
    sys.stdout.flush()  # what was printed before comes first, in a terminal or a log
    print(msg, file=sys.stderr, flush=True)


def cmd_run(args: argparse.Namespace) -> int:
    """`mjfinger run`: inverse dynamics and tendon forces of an experiment or trajectory, written to --out (frames.csv,
    summary.json, model.xml, figures, video); returns 0, or EXIT_NOT_OBTAINED (3) when a frame could not be solved."""
    if args.threads is None:
        args.threads = min(usable_cores(), MAX_THREADS)
    if not 1 <= args.threads <= MAX_THREADS:
        raise UserError(f"--threads {args.threads}: expected 1 to {MAX_THREADS} threads")
    check_out_dir(args.out, args.force, inputs=[args.target] if Path(args.target).is_file() else [])  # before any work
    exp = load_experiment(args.target, parse_sets(args.set))
    for w in exp.trajectory.warnings:
        _say(f"warning: {w}")
    _say(f"mjfinger run {exp.name}: {len(exp.trajectory)} frames ({exp.trajectory.note})")
    # chunks of frames are solved and written as they come: memory does not grow with the run

    bar = StageProgress("solve", len(exp.trajectory), "frame")

    def tick(done: int, total: int) -> None:
        bar.done(done)
        if done >= total:
            bar.close()  # before the figures and the video report theirs

    try:
        summary = write_results(iter_pipeline(exp, tick=tick, threads=args.threads, format_frames=True), Path(args.out),
                                force=args.force,
                                video=not args.no_video, progress=_say, inputs=exp.inputs, show_progress=True,
                                workers=args.threads)
    finally:
        bar.close()
    solver = summary["solver"]
    _say(f"wrote {args.out}: frames.csv, summary.json, model.xml, figures" + ("" if args.no_video else f"; {summary.get('video', '')}"))
    for line in run_report(summary):
        _say(line)
    if solver["failed_frames"]:
        bad = solver["first_failed_frame"]
        _say(f"error: {solver['failed_frames']} frame(s) could not be solved (first: frame {bad['frame']}, t = {bad['t_s']:.4f} s, "
             f"status '{bad['status']}'); see the status column of frames.csv, or rerun with {FrameStatus(bad['status']).remedy}")
        return EXIT_NOT_OBTAINED
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    """`mjfinger render`: the off-screen video of a run folder (DIR/video.mp4 or --out); returns 0, or EXIT_NOT_OBTAINED (3)
    when no video could be made (no OpenGL)."""
    run_dir = check_run_folder(Path(args.dir), "render", ("frames.csv", "model.xml"))
    out = render.check_video_path(Path(args.out) if args.out else run_dir / "video.mp4", force=args.force)  # before any work
    width, height = parse_video_size(args.size)
    style = VideoStyle(width, height, None if args.colour_max is None else parse_colour_max(args.colour_max))
    summary = read_json(Path(args.summary) if args.summary else run_dir / "summary.json", "summary.json")
    msg = render.render_run(run_dir, out, summary=summary, show_progress=True, force=args.force, style=style)
    if not out.exists():  # no OpenGL: the message says why
        _say(msg)
        return EXIT_NOT_OBTAINED
    _say(f"wrote {out}: {msg}")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """`mjfinger replay`: forward simulation of a run driven by its tendon forces, written to the run folder (replay.csv,
    replay.png, summary.json); returns 0, or EXIT_REPLAY_PAST_BOUND (5) when the angle error passes --max-error-deg."""
    hz = option_number(args.feedback, "--feedback", 0.0, 1e4, "a bandwidth in Hz")
    step = option_number(args.timestep, "--timestep", 0.0, 0.1, "a physics step in seconds")
    bound = option_number(args.max_error_deg, "--max-error-deg", 0.0, 360.0, "an angle error in degrees")
    res = replay_with_options(run_dir := Path(args.dir), feedback_hz=hz, timestep_s=step, max_error_deg=bound, exact=args.exact,
                              open_loop=args.open_loop, open_loop_muscles=args.open_loop_muscles, engine=args.engine)
    also = "replay_muscles" if args.open_loop_muscles else None
    write_replay(res, run_dir, also_as=also)
    print("\n".join(replay_report(res.metrics, run_dir, also_as=also)))
    if res.metrics.get("passed", True):
        return 0
    _say(past_bound_line(res.metrics))
    return EXIT_REPLAY_PAST_BOUND


def cmd_batch(args: argparse.Namespace) -> int:
    """`mjfinger batch`: run (or resume) a sweep's cases into --out; returns 0, or EXIT_CASES_FAILED (4) when a case failed."""
    counts = run_batch(args.sweep, Path(args.out), jobs=args.jobs, engine=args.engine, scheduler=args.scheduler,
                       samples=args.samples, max_cases=args.max_cases)
    _say(f"batch: {counts['cases']} cases, {counts['ok']} ok, {counts['failed']} failed ({counts['ran']} run now); "
         f"see {Path(args.out) / 'cases.csv'}")
    return 0 if counts["failed"] == 0 else EXIT_CASES_FAILED


def parse_direction(text: str) -> np.ndarray | str:
    """--direction: a world vector x,y,z, or a name of the anatomical table (api.DIRECTION_NAMES)."""
    if text.strip() in api.DIRECTION_NAMES:
        return text.strip()
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3:
        raise UserError(f"--direction {text!r}: expected 3 comma-separated components x,y,z (world frame: z up, y radial, "
                        f"x the way the hand points) or one of {', '.join(api.DIRECTION_NAMES)}")
    values = [plain_float(p) for p in parts]
    if any(v is None for v in values):
        raise UserError(f"--direction {text!r}: expected plain decimal numbers x,y,z")
    d = np.array(values)
    if not np.all(np.isfinite(d)) or not np.any(d):
        raise UserError(f"--direction {text!r}: expected a finite, non-zero direction")
    return d


def cmd_capability(args: argparse.Namespace) -> int:
    """`mjfinger capability`: the fingertip forces the finger can produce at --posture (the largest along --direction, else
    the whole polytope), printed and with --out written to DIR/capability.json (and capability.png); returns 0."""
    posture = parse_posture(args.posture)
    direction = parse_direction(args.direction) if args.direction else None
    out = None
    if args.out:
        out = check_out_dir(args.out, args.force, kind="capability")  # before any work
    params = api.capability_params(parse_sets(args.set), args.source)
    rep = api.capability_report(params, posture, direction, args.source, robustness=args.robustness)
    shown = significant(rep)  # printed and written to REPORT_DIGITS significant digits (frames.significant)
    if out is not None:
        with claimed_out_dir(out, args.force, kind="capability") as tmp:
            (tmp / "capability.json").write_text(json.dumps(shown, indent=1) + "\n")
            if direction is None:
                capability_plots.capability_figure(rep, tmp / "capability.png")
        _say(f"wrote {out}: capability.json" + ("" if direction is not None else ", capability.png"))
    if args.json:
        print(json.dumps(shown, indent=1))
        return 0
    print(lesions.report_text(rep))
    return 0


AXES = ("World frame: z up (against gravity), y radial (along the flexion axes), x horizontal, the way the hand points. "
        "A run's tip_fx_N, tip_fy_N, tip_fz_N (frames.csv, and a trajectory's prescribed load) are the external force ON "
        "the fingertip; capability reports the force OF the finger on the environment, its negative: pressing down on a "
        "plate is tip_fz_N > 0 in a run and --direction 0,0,-1 (palmar, at a level fingertip) in capability.")
OPENSIM_TOL_MM = 0.3  # moment-arm agreement the export checks and reports


def cmd_export(args: argparse.Namespace) -> int:
    """`mjfinger export opensim`: write a run folder's OpenSim model, motion and forces (DIR/opensim/, export.json) and print
    how OpenSim agrees with MuJoCo; returns 0 (disagreements beyond OPENSIM_TOL_MM [mm] are warnings)."""
    out, rep_ = export_opensim(Path(args.dir))
    print(f"wrote {out}: " + ", ".join(rep_["files"]) + ", export.json")
    lu = rep_["lu_coupling"]
    if lu["residual_max_Nm"]:
        _say(f"note: the LU origin on FDP (eq. 4i) is not carried by the .osim paths: playing tendon_forces.sto "
             f"through them leaves up to {lu['residual_max_Nm']:.2g} N m ({100 * lu['residual_relative']:.2g}% of the "
             "largest joint moment)")
    if not rep_["checked"]:
        _say(f"warning: {rep_['note']}")
        return 0
    worst_t = max(rep_["moment_arm_max_difference_mm"], key=rep_["moment_arm_max_difference_mm"].get)
    worst = rep_["moment_arm_max_difference_mm"][worst_t]
    print(f"OpenSim beside MuJoCo at {rep_['frames_checked']} frames: moment arms within {worst:.3g} mm ({worst_t} the "
          f"largest), inverse dynamics within {100 * rep_['inverse_dynamics_max_difference_relative']:.2g}% of the "
          "largest joint moment")
    grid = rep_["rom_grid"]["moment_arm_max_difference_mm"]
    g_t = max(grid, key=grid.get)
    print(f"over {rep_['rom_grid']['postures']} postures spanning the joint ranges: moment arms within {grid[g_t]:.3g} mm "
          f"({g_t} the largest, at {rep_['rom_grid']['at_posture_deg'][g_t]} deg)")
    tools = rep_["tools"]
    print(f"OpenSim's tools on the export as is: InverseDynamicsTool within "
          f"{100 * tools['inverse_dynamics_vs_run_relative']:.2g}% of the run's moments"
          f"{' (with the fingertip load)' if tools['external_loads'] else ''}; StaticOptimization forces >= "
          f"{tools['static_optimization_min_force_N']:.2g} N, within {tools['static_optimization_vs_plain_qp_max_N']:.2g} N "
          "of mjfinger's solution of the same plain problem (SO has no extensor mechanism, eq. 14: not the run's forces"
          + (f"; its optimizer failed at {n} frame(s))" if (n := tools["static_optimization_failed_frames"]) else ")"))
    for what, value in (("run's frames", worst), ("range of motion", grid[g_t])):
        if value > OPENSIM_TOL_MM:
            t_ = worst_t if what == "run's frames" else g_t
            _say(f"warning: over the {what}, {t_}'s OpenSim moment arm differs from MuJoCo's by {value:.3g} mm "
                 f"(> {OPENSIM_TOL_MM} mm); see export.json")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """`mjfinger bench`: time the pipeline's stages on the pinch frames and print the figures (text, or --json), with
    --compare each timing's ratio against an earlier run's; returns 0."""
    old = None
    if args.compare:  # read before the minutes of timing
        old = read_json(Path(args.compare), "benchmark JSON", writer="mjfinger bench --json")
        old = old.get("bench", old) if isinstance(old, dict) else old
        if not isinstance(old, dict):
            raise UserError(f"--compare {args.compare}: expected a JSON object of benchmark figures")
        check_timings(old, args.compare)
    r = run_bench(log=_say)
    print(json.dumps(r, indent=1) if args.json else main_text(r))
    if old is not None:
        rows = compare(r, old)
        if not rows:
            raise UserError(f"--compare {args.compare}: no timing figure in common with this run")
        (_say if args.json else print)(compare_text(rows, args.compare))
    return 0


# ----------------------------------------------------------------------------
def _add_render_parser(sub) -> None:
    """`mjfinger render DIR [--out FILE.mp4] [--force] [--size WxH] [--colour-max N]`."""
    p = sub.add_parser("render", help="off-screen video of a run")
    p.add_argument("dir", help="results folder of `mjfinger run`")
    p.add_argument("--out", metavar="FILE.mp4", help="video file (default DIR/video.mp4)")
    p.add_argument("--force", action="store_true", help="replace the file at --out even if mjfinger did not record it as its own")
    p.add_argument("--size", default="640x480", metavar="WxH", help=f"frame size: {' or '.join(VIDEO_SIZES)} (default 640x480)")
    p.add_argument("--colour-max", metavar="N", help="fix the force colour scale at 0..N newtons, so that videos compare "
                   "(default: the run's largest force, said on screen)")
    p.add_argument("--summary", help=argparse.SUPPRESS)
    p.set_defaults(func=cmd_render)


def build_parser() -> argparse.ArgumentParser:
    """The `mjfinger` parser: every subcommand and its options, each with `func` set to the cmd_* that runs it."""
    parser = ArgumentParser(prog="mjfinger", description="MuJoCo index finger after Brook et al. (1995).")
    parser.add_argument("--version", action="version", version=f"mjfinger {__version__}")
    parser.add_argument("--debug", action="store_true", help="show Python tracebacks for errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    sub.required = True

    p = sub.add_parser("moment-arms", help="tendon excursions and moment arms at one posture")
    p.add_argument("--posture", required=True, metavar="MP_FLEX,MP_ADD,PIP,DIP", help="joint angles in degrees")
    p.add_argument("--source", choices=("analytic", "mujoco", "fixed"), default="analytic",
                   help="analytic: eqs. (4a)-(4k); mujoco: the spatial tendons of models/index_finger.xml; fixed: constant moment arms")
    p.add_argument("--moment-arm-data", choices=moment_arm_data.CHOICES, default="table2", help="model.moment_arm_data: Table 2 "
                   "(default), measured or evidence (docs/moment_arms.md); with --source mujoco, the routes fitted to them")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_moment_arms)

    p = sub.add_parser("fit-tendons", help="fit the MJCF tendon routing to the excursion model (or --check it)")
    p.add_argument("--check", action="store_true", help="only report the fit error per tendon and joint (JSON)")
    p.add_argument("--source", choices=("mujoco", "fixed"), default="mujoco",
                   help="with --check: which MJCF model to report on (default: the spatial tendons)")
    p.add_argument("--starts", type=plain_count, default=None, help="random starts per fitted crossing (default 3 after the "
                   "first start from the current routing, 48 with --excursions-only or without a routing; the hard "
                   "crossings get 4x)")
    p.add_argument("--anatomical", action="store_true",
                   help="the default: fit inside the soft-tissue envelope, outside the bones (beyond what Table 2 "
                        "demands) and running distally (mjfinger.fitting.geometry.joint_anatomy, models/README.md), each crossing "
                        "warm-started from the current routing, as the committed model was")
    p.add_argument("--excursions-only", action="store_true",
                   help="fit to the excursions alone, without the anatomy (the routes of an excursion fit alone; "
                        "`--check` then fails the anatomy targets)")
    p.add_argument("--seed", type=plain_seed, default=0, help="random seed of the multi-start fit (default 0)")
    p.add_argument("--only", metavar="CROSSINGS", help="refit only these crossings (comma-separated, e.g. UI.mp_flex), keep the rest")
    p.add_argument("--moment-arm-data", choices=moment_arm_data.CHOICES, default="table2",
                   help="fit (or check) the routes against Table 2 (models/index_finger.xml), against "
                        "model.moment_arm_data = measured (models/index_finger_measured.xml: the measured "
                        "flexor crossings refitted, the rest kept) or evidence (models/index_finger_evidence.xml: "
                        "every crossing the evidence arms change refitted, no anatomy exemption or bone demand)")
    p.set_defaults(func=cmd_fit_tendons)

    p = sub.add_parser("run", help="inverse dynamics and tendon forces for an experiment or trajectory", epilog=AXES)
    p.add_argument("target", help="pinch | pinch-strong | disc | FILE.toml (an experiment) | FILE.csv (a trajectory) | "
                   "FILE.mot or FILE.sto (OpenSim motion, e.g. inverse kinematics output)")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a parameter (repeatable)")
    p.add_argument("--no-video", action="store_true", help="skip video.mp4")
    p.add_argument("--force", action="store_true", help="replace an existing results folder")
    p.add_argument("--threads", type=plain_int, default=None, metavar="N",
                   help="workers computing a long trial's chunks of 4,096 frames and formatting their rows, and drawing "
                        "the figures (processes forked from the run on Linux; default: the usable cores; "
                        "benchmarks/README.md); the files are the same, byte for byte, for any N")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("replay", help="forward simulation driven by a run's tendon forces, held by a tracking loop")
    p.add_argument("dir", help="results folder of `mjfinger run`")
    p.add_argument("--timestep", metavar="S", help=f"the tracking replay's longest physics step [s] (default "
                   f"{DEFAULT_TIMESTEP_S:g}); each frame interval is split into equal steps no longer than this")
    p.add_argument("--feedback", metavar="HZ", help=f"the loop's bandwidth (default {DEFAULT_FEEDBACK_HZ:g}, above the "
                   "finger's open-loop growth rates); its size is reported")
    p.add_argument("--max-error-deg", metavar="DEG", help="a feedback replay whose angle error passes this at a frame "
                   f"fails with exit 5 (default {DEFAULT_MAX_ERROR_DEG:g})")
    p.add_argument("--exact", action="store_true", help="step at the run's frame interval, as the inverse dynamics did, "
                   "with the explicit loop of --feedback HZ (w h < 1)")
    p.add_argument("--open-loop", action="store_true", help="the open-loop measurement at the run's step: the forces "
                   "alone; reports when it diverges (exit 0)")
    p.add_argument("--engine", choices=("auto", "compiled", "rollout", "python"), default="auto",
                   help="compiled: the tracking loop in C; rollout: mujoco.rollout (--open-loop); python: the same "
                        "equations in Python (every mode); auto (default): compiled or rollout where they serve")
    p.add_argument("--open-loop-muscles", action="store_true", help="a Hill run (model.muscles=hill): the muscles "
                   "open loop, driven by the run's excitations; kept also as summary.json['replay_muscles']")
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("batch", help="many runs over a grid or random samples of parameters, in parallel, resumable")
    p.add_argument("sweep", help="SWEEP.toml, or a built-in sweep: force-scale, palm-elevation, uncertainty")
    p.add_argument("--out", required=True, metavar="DIR", help="batch folder (rerun with the same DIR to resume)")
    p.add_argument("--jobs", type=plain_int, default=1, help="parallel processes (default 1; with --engine dask: LocalCluster workers)")
    p.add_argument("--engine", choices=("local", "dask"), default="local",
                   help="local: a process pool; dask: Dask distributed (a LocalCluster, or --scheduler)")
    p.add_argument("--samples", type=plain_int, metavar="N", help="the sweep's `samples` (random, uncertainty, sobol, morris) "
                   "at another size, e.g. --samples 8 for a smoke run of the 4096-case Sobol sweep (a power of two for sobol)")
    p.add_argument("--max-cases", type=plain_int, default=MAX_CASES, metavar="N",
                   help=f"refuse a sweep of more than N cases, counted before any is built (default {MAX_CASES:,})")
    p.add_argument("--scheduler", metavar="ADDRESS", help="with --engine dask: a running scheduler, e.g. tcp://10.0.0.5:8786 "
                   "(its workers must see --out)")
    p.set_defaults(func=cmd_batch)

    p = sub.add_parser("capability", help="the fingertip forces the finger can produce at a posture (feasible force set)", epilog=AXES)
    p.add_argument("--posture", required=True, metavar="MP_FLEX,MP_ADD,PIP,DIP", help="joint angles in degrees")
    p.add_argument("--direction", metavar="X,Y,Z|NAME", help="the largest force of the finger along world x,y,z or along "
                   "palmar|dorsal|radial|ulnar|distal|proximal|pad_normal (as the table's rows); else the whole polytope")
    p.add_argument("--source", choices=("analytic", "mujoco", "fixed"), help="moment arms (default model.moment_arm_source)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a parameter (repeatable)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", metavar="DIR", help="write capability.json (and capability.png for the polytope) there")
    p.add_argument("--force", action="store_true", help="replace an existing results folder mjfinger wrote")
    p.add_argument("--robustness", action="store_true", help="also lose each muscle in turn (JSON key robustness)")
    p.set_defaults(func=cmd_capability)

    p = sub.add_parser("bench", help="time inverse dynamics, OSQP, the paper's SLSQP and replay on the same frames")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--compare", metavar="OLD.json", help="also print each timing's ratio against an earlier run's JSON "
                   "(a benchmarks/results-*.json or a saved `mjfinger bench --json`)")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("docs", help="the generated docs: which are stale against the code and data; --write regenerates")
    add_docs_arguments(p)
    p.set_defaults(func=docs_command)

    _add_render_parser(sub)

    p = sub.add_parser("export", help="write a run in another tool's formats: `export opensim RUN_DIR`")
    p.add_argument("format", choices=("opensim",), help="opensim: RUN_DIR/opensim/ (.osim model, .mot motion, .sto forces)")
    p.add_argument("dir", help="results folder of `mjfinger run`")
    p.set_defaults(func=cmd_export)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the `mjfinger` command on argv (default sys.argv[1:]); returns the exit status: the subcommand's, a user error's
    (2, after one `error:` line), 130 when interrupted, 1 for an internal error."""
    parser = build_parser()
    argv = _join_negative_values(list(sys.argv[1:] if argv is None else argv), _value_options(parser))
    debug = "--debug" in argv
    _sigterm_like_ctrl_c()
    outputs_outlive_their_reader()  # `mjfinger run ... | head -1` must not end the run
    try:
        args = parser.parse_args(argv)
        func: Callable[[argparse.Namespace], int] = args.func
        return int(func(args) or 0)
    except UserError as exc:
        if debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:

        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the way out is not to be interrupted again
        print("error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `mjfinger ... | head`: not an error of ours
        sys.stderr.close()
        return 0
    except Exception as exc:  # a bug or an unforeseen numerical failure: say so, briefly
        if debug:
            raise
        print(f"error: internal error ({type(exc).__name__}: {exc}); rerun with `mjfinger --debug ...` for the traceback "
              "and report it", file=sys.stderr)
        return 1


def _sigterm_like_ctrl_c() -> None:
    """SIGTERM (a kill, a job scheduler's stop) unwinds like Ctrl-C: temporary result
    folders, locks and half-written files are removed on the way out; SIGINT does, even
    where the command was started with it ignored."""
    if threading.current_thread() is not threading.main_thread():
        return

    def handler(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second one must not interrupt the clean-up
        interrupt_handler(signum, frame)

    clear_interrupt()
    signal.signal(signal.SIGTERM, handler)
    # a command started in the background by a script (`mjfinger batch ... &`) inherits an
    # ignored SIGINT: `kill -INT` would do nothing. It is the user's stop: restore it (remembered)
    signal.signal(signal.SIGINT, interrupt_handler)


def _value_options(parser: argparse.ArgumentParser) -> set[str]:
    """The option strings of `parser` and its subcommands that take one value."""
    out: set[str] = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                out |= _value_options(sub)
        elif action.option_strings and action.nargs is None and not isinstance(action, argparse._HelpAction):
            out.update(action.option_strings)
    return out


def _join_negative_values(argv: list[str], value_options: set[str]) -> list[str]:
    """Let `--posture -10,0,20,20` and `--direction -1,0,-0.5` work: argparse reads a
    token that starts with '-' and is not a plain negative number as an option. A value
    option followed by a token that starts with '-' and a digit or '.', or that holds a
    comma (a list as a user types it), is joined as `--option=value`."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if (argv[i] in value_options and len(nxt) > 1 and nxt[0] == "-" and nxt not in value_options
                and (nxt[1].isdigit() or nxt[1] == "." or "," in nxt)):
            out.append(f"{argv[i]}={nxt}")
            i += 2
            continue
        out.append(argv[i])
        i += 1
    return out


if __name__ == "__main__":
    sys.exit(main())
