"""The current figures of benchmarks/README.md and its speed paragraph, from the
newest dated JSON of each benchmark.

    python benchmarks/report.py [--write]

Reads the newest results-<date>.json (bench_pipeline.py: `mjfinger bench`),
sweep-<date>.json (bench_sweep.py), peers-<date>.json (bench_peers.py), threads-<date>.json
(bench_threads.py) and memory-<date>.json (bench_memory.py) beside this file and prints
the tables, each headed by the JSON it came from, the speed targets against their
measurements, and the README's paragraph; --write puts the tables between the
`<!-- bench:current -->` markers of benchmarks/README.md and the paragraph between the
`<!-- bench:readme -->` markers of benchmarks/README.md. No figure is typed in by hand
(tests/test_benchmark_report.py checks that both files hold what this prints).
"""

import argparse
import datetime
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
MARK = "<!-- bench:current -->"
README_MARK = "<!-- bench:readme -->"
README = HERE / "README.md"  # the speed paragraph sits in benchmarks/README.md too (the top README points here)


def dated_json(kind: str, when: datetime.datetime | None = None) -> Path:
    """Where a benchmark saves its JSON: benchmarks/<kind>-YYYY-MM-DD.json, or, when an
    earlier run of the day has that name (perhaps committed, perhaps quoted),
    <kind>-YYYY-MM-DDTHHMMSS.json beside it: a rerun never overwrites a figure a doc
    quotes, and the names sort in time order (newest() takes the last)."""
    when = when or datetime.datetime.now()
    path = HERE / f"{kind}-{when.date().isoformat()}.json"
    return path if not path.exists() else HERE / f"{kind}-{when.strftime('%Y-%m-%dT%H%M%S')}.json"


def newest(prefix: str) -> Path | None:
    files = sorted(HERE.glob(f"{prefix}-*.json"))
    return files[-1] if files else None


def latest(*kinds: str) -> tuple[dict, dict] | None:
    """({kind: the newest JSON's content}, {kind: its file name}), or None if a kind has none."""
    paths = {k: newest(k) for k in kinds}
    if None in paths.values():
        return None
    return {k: json.loads(v.read_text()) for k, v in paths.items()}, {k: v.name for k, v in paths.items()}


def tables() -> str:
    L = []
    p = newest("results")
    if p is not None:
        r = json.loads(p.read_text())
        L += [f"### `mjfinger bench` ({p.name}, `python benchmarks/bench_pipeline.py`)", "",
              f"{r['frames']} pinch frames, one process.", "",
              "| stage | figure |", "|---|---|",
              f"| inverse dynamics + moment arms | {r['id_frames_per_s']:,.0f} frames/s |",
              f"| tendon forces as run (batched active set) | {r['so_osqp_frames_per_s']:,.0f} frames/s |",
              f"| tendon forces, OSQP every frame | {r['so_osqp_every_frame_frames_per_s']:,.0f} frames/s |",
              f"| tendon forces, the paper's SLSQP | {r['so_slsqp_frames_per_s']:,.0f} frames/s |",
              f"| **pipeline (ID + tendon forces)** | **{r['pipeline_frames_per_s']:,.0f} frames/s** |",
              f"| joint reactions | {r['reactions_frames_per_s']:,.0f} frames/s |",
              f"| replay, 60 Hz feedback | {r['replay_realtime_factor']:.2f}x real time |"]
        if "open_loop_timed_s" in r:
            div = r.get("open_loop_diverges_s")
            L += [f"| replay open loop, rollout (first {r['open_loop_timed_s']:g} s) | "
                  f"{r['replay_open_loop_rollout_realtime_factor']:.1f}x real time (bare rollout "
                  f"{r['bare_rollout_realtime_factor']:.1f}x, ratio {r['ratio_replay_vs_bare_rollout']:.2f}) |",
                  "| open loop, the whole pinch | " + (f"leaves every posture at t = {div:.4f} s |" if div is not None
                                                      else "holds |"),
                  f"| replay, Hill muscles open loop | {r['replay_open_loop_muscles_realtime_factor']:.2f}x real time |"]
        L += [f"| capability, one direction | {r['capability_direction_ms']:.2f} ms |",
              f"| capability, whole polytope | {r['capability_polytope_s']:.2f} s ({r['capability_polytope_vertices']} vertices) |",
              f"| QP as run vs SLSQP | {r['ratio_osqp_vs_slsqp']:.0f}x faster, cost difference "
              f"{r['cost_osqp_minus_slsqp_relative_max']:.1e} (negative: the QP's optimum is lower) |", ""]
    p = newest("sweep")
    if p is not None:
        s = json.loads(p.read_text())
        L += [f"### Sweep throughput ({p.name}, `{s['command']}`)", "",
              "| sweep | outputs | reactions | processes | cases/s | per core | ms a case per core | vs first row |",
              "|---|---|---|---|---|---|---|---|"]
        L += [f"| {r.get('sweep', 'load')} | {r['outputs']} | {'on' if r['reactions'] else 'off'} | {r['jobs']} | "
              f"{r['cases_per_s']:.1f} | {r['cases_per_s_per_core']:.1f} | {r['ms_per_case_per_core']:.0f} | "
              f"{r['vs_first_row']:.2f}x |" for r in s["rows"]]
        L += ["", f"Wall clock of `mjfinger batch` on {s['cases']} cases, start-up included ('load': a grid of load "
              "scales, one inverse-dynamics pass shared; 'uncertainty': every case its own model)."]
        if "marginal" in s:
            passes = all("engine_passes_per_case" in v for v in s["marginal"].values())
            L += ["", "| marginal lean case, one process | ms a case | cases/s per core |"
                  + (" in passes of bare mj_inverse, timed beside it |" if passes else ""),
                  "|---|---|---|" + ("---|" if passes else "")]
            L += [f"| {k.replace('_', ' ')} | {v['ms_per_case']:.0f} | {v['cases_per_s_per_core']:.1f} |"
                  + (f" {v['engine_passes_per_case']:.1f} ({v['engine_pass_ms']:.1f} ms a pass) |" if passes else "")
                  for k, v in s["marginal"].items()]
            if s.get("in_process"):
                L += ["", "| a lean uncertainty case in a worker's process (run_case) | ms a case | in passes of bare "
                      "mj_inverse, one timed after each case (median; quartiles) |", "|---|---|---|"]
                L += [f"| {k.replace('_', ' ')} | {v['ms_per_case']:.1f} | {v['engine_passes_per_case']:.2f} "
                      f"({v['engine_passes_per_case_q1_q3'][0]:.2f}-{v['engine_passes_per_case_q1_q3'][1]:.2f}; "
                      f"{v['engine_pass_ms']:.1f} ms a pass) |" for k, v in s["in_process"].items()]
            first = (f"Start-up to the first case: {s['startup_to_first_case_s']:.2f} s; "
                     if "startup_to_first_case_s" in s else "")
            L += ["", first + f"start-up, one lean case, cases.csv and sweep.png: {s['startup_and_one_case_s']:.2f} s."]
        L += [""]
    p = newest("peers")
    if p is not None:
        r = json.loads(p.read_text())
        L += [f"### Against the peers and the engine's floor ({p.name}, `python benchmarks/bench_peers.py`)", "",
              f"The built-in pinch, {r['frames']} frames, one process, every row measured in the same run "
              f"(mujoco {r['mujoco_version']}" + (f", OpenSim {r['opensim']['opensim_version']}" if "opensim" in r else "")
              + ")" + (f"; mjfinger's frame loop: {r['inverse_dynamics_loop']}" if "inverse_dynamics_loop" in r else "")
              + ".", "", "| what | frames/s | ratio |", "|---|---|---|"]
        if "compiled_mj_inverse_frames_per_s" in r:
            L += [f"| mj_inverse in a compiled C loop (the engine's floor) | {r['compiled_mj_inverse_frames_per_s']:,.0f} | 1 |",
                  f"| mjfinger ID stage (mj_inverse, tendon lengths and Jacobians, the load) | "
                  f"{r['id_stage_frames_per_s']:,.0f} | {r['ratio_id_stage_vs_compiled_loop']:.2f} of the C loop |",
                  f"| **mjfinger pipeline (ID + moment arms + tendon forces), a run's first solve** | "
                  f"**{r['pipeline_frames_per_s']:,.0f}** | **{r['ratio_pipeline_vs_compiled_loop']:.2f} of the C loop** |"]
            if "id_stage_python_loop_frames_per_s" in r:
                L += [f"| the ID stage with the Python frame loop (`MJFINGER_COMPILED_LOOP=0`) | "
                      f"{r['id_stage_python_loop_frames_per_s']:,.0f} | "
                      f"{r['id_stage_python_loop_frames_per_s'] / r['compiled_mj_inverse_frames_per_s']:.2f} of the C loop |",
                      f"| the frame loop with the joint reactions' paths and pulls, C / Python | "
                      f"{r['record_with_reaction_paths_frames_per_s']:,.0f} / "
                      f"{r['record_with_reaction_paths_python_loop_frames_per_s']:,.0f} | "
                      f"C {r['record_with_reaction_paths_frames_per_s'] / r['record_with_reaction_paths_python_loop_frames_per_s']:.1f}x |"]
            if "pipeline_shared_sets_frames_per_s" in r:
                L += [f"| mjfinger pipeline, the active sets factorised by an earlier solver (a sweep's later cases, "
                      f"a run's later chunks) | {r['pipeline_shared_sets_frames_per_s']:,.0f} | "
                      f"{r['ratio_pipeline_shared_sets_vs_compiled_loop']:.2f} of the C loop |",
                      f"| tendon forces alone, first solve / sets shared | {r['tendon_forces_frames_per_s']:,.0f} / "
                      f"{r['tendon_forces_shared_sets_frames_per_s']:,.0f} | |"]
            if "tendon_forces_numpy_rounds_frames_per_s" in r:
                L += [f"| tendon forces alone, first solve, the active-set rounds in numpy (where the C library is not "
                      f"built) | {r['tendon_forces_numpy_rounds_frames_per_s']:,.0f} | the {r['active_set_rounds']} rounds "
                      f"{r['tendon_forces_frames_per_s'] / r['tendon_forces_numpy_rounds_frames_per_s']:.1f}x faster |"]
        if "opensim" in r:
            o = r["opensim"]
            L += [f"| OpenSim InverseDynamicsSolver, per state from Python (no load) | {o['id_solver_frames_per_s']:,.0f} | "
                  f"mjfinger's load-free ID stage {r['ratio_id_stage_vs_opensim_solver']:.1f}x faster |",
                  f"| OpenSim InverseDynamicsTool (files, tip load) | {o['id_tool_frames_per_s']:,.0f} | mjfinger's ID stage "
                  f"{r['ratio_id_stage_vs_opensim_tool']:.1f}x faster |",
                  f"| OpenSim StaticOptimization (plain problem) | {o['static_optimization_frames_per_s']:,.0f} | mjfinger's "
                  f"tendon forces (with the extensor mechanism) {r['ratio_tendon_forces_vs_static_optimization']:,.0f}x faster |",
                  f"| the same plain problem by OSQP per frame | {o['plain_qp_osqp_frames_per_s']:,.0f} | "
                  f"{r['ratio_plain_qp_vs_static_optimization']:.1f}x StaticOptimization |", "",
                  f"OpenSim's and MuJoCo's moments on identical states differ by at most {o['moments_max_difference_Nm']:.1e} N m."]
        L += [""]
    L += targets()
    p = newest("threads")
    if p is not None:
        r = json.loads(p.read_text())
        L += [f"### A long trial on two workers ({p.name}, `python benchmarks/bench_threads.py`)", "",
              f"The pinch held to {r['frames']:,} frames, {r['cores']} cores, `mjfinger run --threads N` in the same run. "
              "The workers are processes forked from the run: they compute the chunks and format their frames.csv "
              "rows, and the figures are drawn by as many processes.", "",
              "| what | 1 worker | 2 workers | speed-up |", "|---|---|---|---|",
              f"| pipeline (ID, moment arms, tendon forces, reactions) | {r['pipeline_s']['1']:.2f} s | "
              f"{r['pipeline_s']['2']:.2f} s | {r['pipeline_speedup_2_threads']:.2f}x |",
              f"| `mjfinger run --no-video` (frames.csv and figures included) | {r['command_s']['1']:.1f} s | "
              f"{r['command_s']['2']:.1f} s | {r['command_speedup_2_threads']:.2f}x |", "",
              f"frames.csv identical: {'yes' if r['frames_csv_identical'] else 'NO'}."]
        if "stage_seconds" in r:
            one, two = r["stage_seconds"]["1"], r["stage_seconds"]["2"]
            L[-1] += (" Per stage (seconds, summed over the workers: summary.json `stage_seconds`), one worker / two: "
                      + ", ".join(f"{k.replace('_', ' ')} {one[k]:.2f} / {two[k]:.2f}" for k in one if k in two) + ".")
        L[-1] += (f" Bare mj_inverse calls on two threads: {r['gil_probe_speedup_2_threads']:.2f}x one thread (the "
                  "bindings release the GIL during the call).")
        if r["pipeline_s"]["1"] < 1.0:  # the held trial is a few hundred distinct states (mjfinger.core.repeats)
            L[-1] += (f" The held trial's frames repeat a few hundred states, each computed once, so its whole pipeline "
                      f"takes {r['pipeline_s']['1']:.2f} s on one worker: forking a second costs more than it can take "
                      "over, and what two workers share is frames.csv's formatting and the figures.")
        L += [""]
    p = newest("memory")
    if p is not None:
        m = json.loads(p.read_text())
        L += [f"### Memory ({p.name}, `python benchmarks/bench_memory.py`)", "",
              "| mode | frames | peak MB |", "|---|---|---|"]
        L += [f"| {r['mode']} | {r['frames']:,} | {r['peak_MB']:.0f} |" for r in m["rows"]]
        L += ["", "Growth per 10,000 frames: " + ", ".join(f"{k} {v:.2f} MB" for k, v in m["MB_per_10k_frames"].items()) + ".", ""]
    return "\n".join(L)


TARGETS = {  # the speed targets the project set itself: (what, the figure, at least / at most, value)
    "uncertainty_reactions_on": ("a lean uncertainty case (801 frames), reactions on", "cases/s per core", ">=", 20.0),
    "uncertainty_reactions_off": ("a lean uncertainty case (801 frames), reactions off", "cases/s per core", ">=", 40.0),
    "passes_reactions_on": ("a lean uncertainty case through `mjfinger batch` (the marginal case), reactions on",
                            "passes of bare mj_inverse", "<=", 1.5),
    "passes_reactions_off": ("the same, reactions off", "passes of bare mj_inverse", "<=", 1.0),
    "in_process_reactions_on": ("a lean uncertainty case in a worker's process, reactions on", "passes of bare mj_inverse",
                                "<=", 1.5),
    "in_process_reactions_off": ("the same, reactions off", "passes of bare mj_inverse", "<=", 1.0),
    "startup": ("`mjfinger batch` from launch to its first case", "s", "<=", 3.0),
    "pipeline_vs_floor": ("the pipeline, a run's first solve", "of a C loop of bare mj_inverse", ">=", 0.5),
    "pipeline_2_cores": ("a 100,001-frame trial's pipeline, 2 workers", "x 1 worker", ">=", 1.7),
    "command_2_cores": ("`mjfinger run` of that trial, 2 workers", "x 1 worker", ">=", 1.7),
}


def targets() -> list[str]:
    """The speed targets against their newest measurements, and what the engine alone
    costs an uncertainty case (the bound the first two meet)."""
    found = latest("sweep", "peers", "threads")
    if found is None or "compiled_mj_inverse_frames_per_s" not in found[0]["peers"]:
        return []
    (s, p, t), names = (found[0][k] for k in ("sweep", "peers", "threads")), found[1]
    got = {"uncertainty_reactions_on": (s["marginal"]["uncertainty_reactions_on"]["cases_per_s_per_core"], "sweep"),
           "uncertainty_reactions_off": (s["marginal"]["uncertainty_reactions_off"]["cases_per_s_per_core"], "sweep"),
           "startup": (s["startup_to_first_case_s"], "sweep"),
           **{f"passes_reactions_{x}": (s["marginal"][f"uncertainty_reactions_{x}"].get("engine_passes_per_case"), "sweep")
              for x in ("on", "off")},
           **{f"in_process_reactions_{x}": (s.get("in_process", {}).get(f"uncertainty_reactions_{x}", {}).get(
               "engine_passes_per_case"), "sweep") for x in ("on", "off")},
           "pipeline_vs_floor": (p["ratio_pipeline_vs_compiled_loop"], "peers"),
           "pipeline_2_cores": (t["pipeline_speedup_2_threads"], "threads"),
           "command_2_cores": (t["command_speedup_2_threads"], "threads")}
    L = ["### Speed targets", "", "| what | target | measured | from | met |", "|---|---|---|---|---|"]
    for key, (what, unit, op, value) in TARGETS.items():
        x, src = got[key]
        if x is None:  # a figure the newest JSON of its kind does not hold (an older benchmark)
            continue
        met = x >= value if op == ">=" else x <= value
        shown = f"{value:.1f}" if unit.startswith("passes") else f"{value:g}"
        L.append(f"| {what} | {'at least' if op == '>=' else 'at most'} {shown} {unit} | {x:.2f} | "
                 f"{names[src]} | {'yes' if met else '**no**'} |")
    n = p["frames"]
    ms = {"bare mj_inverse in C": n / p["compiled_mj_inverse_frames_per_s"],
          "the frame loop with the reactions' paths (C)": n / p["record_with_reaction_paths_frames_per_s"],
          "the tendon forces, first solve": n / p["tendon_forces_frames_per_s"]}
    with_reactions = ms["the frame loop with the reactions' paths (C)"] + ms["the tendon forces, first solve"]
    without = n / p["id_stage_frames_per_s"] + ms["the tendon forces, first solve"]
    um = s["marginal"].get("uncertainty_reactions_on", {})
    if "engine_passes_per_case" in um:
        L += ["", f"In the sweep's run a pass of bare mj_inverse over the {s.get('frames_per_case', n)} frames took "
              f"{um['engine_pass_ms']:.1f} ms (timed beside the marginal row), against "
              f"{1e3 * ms['bare mj_inverse in C'] * s.get('frames_per_case', n) / n:.1f} ms for as many frames in the "
              "peers' run: a lean uncertainty case "
              f"cost {um['engine_passes_per_case']:.1f} such passes with the reactions and "
              f"{s['marginal']['uncertainty_reactions_off']['engine_passes_per_case']:.1f} without (a figure that "
              "moves less with the machine's speed than the milliseconds)."]
    inside = s.get("in_process", {})
    if all("engine_part_passes" in inside.get(f"uncertainty_reactions_{x}", {}) for x in ("on", "off")):
        on, off = inside["uncertainty_reactions_on"], inside["uncertainty_reactions_off"]
        L += ["", f"In a worker's process a lean uncertainty case costs {on['engine_passes_per_case']:.2f} passes with "
              f"the reactions and {off['engine_passes_per_case']:.2f} without (medians; a pass timed after each case). "
              f"Of that, the engine's own part - the motion at the case's distinct states and the first solve of its "
              f"distinct frame problems - is {on['engine_part_passes']:.2f} and {off['engine_part_passes']:.2f} passes: "
              f"the rest ({on['engine_passes_per_case'] - on['engine_part_passes']:.2f} and "
              f"{off['engine_passes_per_case'] - off['engine_part_passes']:.2f}) is the case's Python - its parameters, "
              "its model and solvers set up, the findings, summary.json."]
        if "stages_ms" in off:
            L[-1] += (f" Stage by stage (ms, medians of {off.get('stage_cases', 20)} cases, reactions on / off): " + ", ".join(
                f"{k.replace('_', ' ')} {on['stages_ms'][k]:.2f} / {v:.2f}" for k, v in off["stages_ms"].items()) + ".")
    goals = " and ".join(f"{TARGETS[k][3]:g}" for k in ("uncertainty_reactions_on", "uncertainty_reactions_off"))
    L += ["", f"What the engine alone costs an {n}-frame case ({names['peers']}, the same run): "
          + "; ".join(f"{k} {v * 1e3:.1f} ms" for k, v in ms.items())
          + f". An uncertainty case computes its own inverse dynamics and its first solve, so even with nothing else "
          f"(no model to build, no file to write) it runs at most {1 / with_reactions:.0f} cases/s with the reactions "
          f"and {1 / without:.0f} without (the ID stage and the first solve), against the targets of {goals}.", ""]
    return L


def readme_paragraph() -> str:
    """README.md's speed paragraph, every figure from the newest JSON it names."""
    found = latest("results", "peers", "sweep", "threads", "memory")
    if found is None:
        return "Run the benchmarks (benchmarks/README.md) for this machine's figures."
    (r, p, s, t, m), names = (found[0][k] for k in ("results", "peers", "sweep", "threads", "memory")), found[1]
    o = p.get("opensim")
    div = r.get("open_loop_diverges_s")
    mu = s["marginal"]
    bytes_streamed = m["MB_per_10k_frames"]["streamed"] * 2**20 / 1e4
    bytes_memory = m["MB_per_10k_frames"]["in memory"] * 2**20 / 1e4
    text = (
        "Measured on the 2-core development machine, one process, figures from dated JSON "
        "(this file's current tables and this paragraph are generated from the same files by "
        "`python benchmarks/report.py --write`; this machine's speed varies with the day and its load, so only "
        f"ratios within one run are compared). From `mjfinger bench` (benchmarks/{names['results']}, "
        f"`python benchmarks/bench_pipeline.py`): inverse dynamics with the spatial moment arms "
        f"{r['id_frames_per_s']:,.0f} frames/s, tendon forces {r['so_osqp_frames_per_s']:,.0f} frames/s, the two "
        f"together {r['pipeline_frames_per_s']:,.0f} frames/s - {r['ratio_osqp_vs_slsqp']:.0f} times the paper's "
        "nonlinear formulation solved with SLSQP in the same run, with the same optimum (cost difference "
        f"{r['cost_osqp_minus_slsqp_relative_max']:.1e}). The tendon-force solver is exact, not approximate: a "
        "batched active-set method on the convex QP, each frame's answer certified by the KKT conditions and put "
        "exactly onto its active bounds, OSQP for any frame it cannot certify (mjfinger/dynamics/tendon_qp.py, "
        "`TrajectoryQP`); `--set solver.method=osqp` runs OSQP on every frame instead, each point polished onto "
        "its active set. Inverse dynamics runs its frame loop in C, and the solver its active-set rounds "
        "(mjfinger/dynamics/compiled.py, built on first use with the system compiler; the frame loop makes the "
        "same MuJoCo calls as the Python loop it falls back to, with bit-identical results, and the rounds agree "
        f"with their numpy form to the solver's tolerance). Joint reactions alone run at "
        f"{r['reactions_frames_per_s']:,.0f} frames/s. The feasible force set of a posture takes "
        f"{r['capability_polytope_s']:.2f} s, one direction of it {r['capability_direction_ms']:.1f} ms "
        "(`mjfinger capability`). An open-loop replay steps in compiled code (`mujoco.rollout`, the load as the "
        f"model's own actuators): {r['replay_open_loop_rollout_realtime_factor']:.1f}x real time on the first "
        f"{r['open_loop_timed_s']:g} s of the pinch against bare rollout's {r['bare_rollout_realtime_factor']:.1f}x "
        "in the same run; open loop the whole pinch "
        + (f"leaves every posture at t = {div:.3f} s. " if div is not None else "holds every posture. ")
        + f"Against the peers, on the same {p['frames']} frames in one run (benchmarks/{names['peers']}, "
        "`python benchmarks/bench_peers.py`): "
        + ((f"the tendon-force solve (with the extensor mechanism) runs "
            f"{p['ratio_tendon_forces_vs_static_optimization']:,.0f} times OpenSim 4.6's StaticOptimization of the "
            f"plain problem; the inverse-dynamics stage runs {p['ratio_id_stage_vs_opensim_tool']:.1f} times "
            f"OpenSim's InverseDynamicsTool and {p['ratio_id_stage_vs_opensim_solver']:.1f} times its "
            f"InverseDynamicsSolver driven from Python, their moments differing by at most "
            f"{o['moments_max_difference_Nm']:.0e} N m; ") if o else "")
        + f"the inverse-dynamics stage runs at {p['ratio_id_stage_vs_compiled_loop']:.2f} of a compiled C loop of "
        f"bare mj_inverse ({p['id_stage_python_loop_frames_per_s'] / p['compiled_mj_inverse_frames_per_s']:.2f} "
        f"with the Python frame loop) and the whole pipeline at {p['ratio_pipeline_vs_compiled_loop']:.2f} "
        f"({p['ratio_pipeline_shared_sets_vs_compiled_loop']:.2f} once the solver's active sets are factorised, "
        f"as in a sweep's later cases). Sweeps (benchmarks/{names['sweep']}, `{s['command']}`): cases that differ "
        "only in the load share one inverse-dynamics pass (summary.json `inverse_dynamics`), "
        f"{mu['load_reactions_on']['ms_per_case']:.0f} ms a lean case with joint reactions; an uncertainty sweep, "
        f"every case its own model, takes {mu['uncertainty_reactions_on']['ms_per_case']:.0f} ms a case with "
        f"reactions and {mu['uncertainty_reactions_off']['ms_per_case']:.0f} ms without"
        + (f" ({mu['uncertainty_reactions_on']['engine_passes_per_case']:.1f} and "
           f"{mu['uncertainty_reactions_off']['engine_passes_per_case']:.1f} passes of bare mj_inverse over the same "
           "frames, timed beside them; a rest or a hold is computed once, bit for bit)"
           if "engine_passes_per_case" in mu["uncertainty_reactions_on"] else "")
        + f"; a batch starts its first "
        f"case {s['startup_to_first_case_s']:.1f} s after it is launched. `mjfinger run` uses the cores: a long "
        "trial's chunks are computed and formatted by worker processes, and the figures drawn by as many "
        "(`--threads N`; frames.csv and the figures byte for byte the same for any N): "
        f"{t['command_speedup_2_threads']:.2f}x on {t['cores']} cores for a {t['frames']:,}-frame trial, its "
        f"pipeline {t['pipeline_speedup_2_threads']:.2f}x (benchmarks/{names['threads']}, "
        "`python benchmarks/bench_threads.py`). `mjfinger run` solves and writes in chunks of "
        f"{m['chunk_frames']:,} frames, so a run holds the trajectory (t, q) and one chunk, not the whole run: peak "
        f"memory grows ~{bytes_streamed:,.0f} bytes a frame instead of ~{bytes_memory:,.0f} "
        f"(benchmarks/{names['memory']}, `python benchmarks/bench_memory.py`); figures and videos of runs over "
        "20,000 frames are drawn from every k-th frame (said in the figure titles), and videos are streamed to "
        "ffmpeg a frame at a time.")
    return text.replace(". ", ".\n")  # a sentence a line


def _put(path: Path, mark: str, text: str) -> bool:
    parts = path.read_text().split(mark)
    if len(parts) != 3:
        print(f"error: {path}: expected two {mark} markers", file=sys.stderr)
        return False
    path.write_text(parts[0] + mark + "\n\n" + text + "\n" + mark + parts[2])
    print(f"wrote {path}", file=sys.stderr)
    return True


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/report.py", description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write the tables and the speed paragraph "
                                                         "into benchmarks/README.md")
    args = ap.parse_args(argv)
    text, paragraph = tables(), readme_paragraph()
    if not args.write:
        print(text + "\n\n" + paragraph)
        return 0
    ok = _put(HERE / "README.md", MARK, text) and _put(README, README_MARK, paragraph)
    return 0 if ok else 2


if __name__ == "__main__":
    sys.exit(main())
