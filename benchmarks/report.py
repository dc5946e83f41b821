"""The current figures of benchmarks/README.md, from the newest dated JSON of each benchmark.

    python benchmarks/report.py [--write]

Reads the newest results-<date>.json (bench_pipeline.py: `mjfinger bench`),
sweep-<date>.json (bench_sweep.py), peers-<date>.json (bench_peers.py), threads-<date>.json
(bench_threads.py) and
memory-<date>.json (bench_memory.py) beside this
file and prints the tables, each headed by the JSON it came from; --write puts them
between the `<!-- bench:current -->` markers of benchmarks/README.md. No figure is typed
in by hand.
"""

import argparse
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
MARK = "<!-- bench:current -->"


def newest(prefix: str) -> Path | None:
    files = sorted(HERE.glob(f"{prefix}-*.json"))
    return files[-1] if files else None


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
            L += ["", "| marginal lean case, one process | ms a case | cases/s per core |", "|---|---|---|"]
            L += [f"| {k.replace('_', ' ')} | {v['ms_per_case']:.0f} | {v['cases_per_s_per_core']:.1f} |"
                  for k, v in s["marginal"].items()]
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
                      f"built) | {r['tendon_forces_numpy_rounds_frames_per_s']:,.0f} | rounds in {r['active_set_rounds']} "
                      f"{r['tendon_forces_frames_per_s'] / r['tendon_forces_numpy_rounds_frames_per_s']:.1f}x faster |"]
        if "opensim" in r:
            o = r["opensim"]
            L += [f"| OpenSim InverseDynamicsSolver, per state from Python (no load) | {o['id_solver_frames_per_s']:,.0f} | "
                  f"mjfinger's load-free ID stage {r['ratio_id_stage_vs_opensim_solver']:.1f}x faster |",
                  f"| OpenSim InverseDynamicsTool (files, tip load) | {o['id_tool_frames_per_s']:,.0f} | mjfinger's ID stage "
                  f"{r['ratio_id_stage_vs_opensim_tool']:.1f}x faster |",
                  f"| OpenSim StaticOptimization (plain problem) | {o['static_optimization_frames_per_s']:,.0f} | mjfinger's "
                  f"tendon forces (with the extensor mechanism) {r['ratio_tendon_forces_vs_static_optimization']:.0f}x faster |",
                  f"| the same plain problem by OSQP per frame | {o['plain_qp_osqp_frames_per_s']:,.0f} | "
                  f"{r['ratio_plain_qp_vs_static_optimization']:.1f}x StaticOptimization |", "",
                  f"OpenSim's and MuJoCo's moments on identical states differ by at most {o['moments_max_difference_Nm']:.1e} N m."]
        L += [""]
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
        L += [""]
    p = newest("memory")
    if p is not None:
        m = json.loads(p.read_text())
        L += [f"### Memory ({p.name}, `python benchmarks/bench_memory.py`)", "",
              "| mode | frames | peak MB |", "|---|---|---|"]
        L += [f"| {r['mode']} | {r['frames']:,} | {r['peak_MB']:.0f} |" for r in m["rows"]]
        L += ["", "Growth per 10,000 frames: " + ", ".join(f"{k} {v:.2f} MB" for k, v in m["MB_per_10k_frames"].items()) + ".", ""]
    return "\n".join(L)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/report.py", description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write the tables into benchmarks/README.md")
    args = ap.parse_args(argv)
    text = tables()
    if not args.write:
        print(text)
        return 0
    readme = HERE / "README.md"
    parts = readme.read_text().split(MARK)
    if len(parts) != 3:
        print(f"error: {readme}: expected two {MARK} markers", file=sys.stderr)
        return 2
    readme.write_text(parts[0] + MARK + "\n\n" + text + "\n" + MARK + parts[2])
    print(f"wrote {readme}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
