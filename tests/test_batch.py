"""Batch planner and resume logic (no timings)."""

import csv
import tomllib

import pytest

from mjfinger.core.assets import EXPERIMENTS_DIR
from mjfinger.core.errors import InputFileError, UserError
from mjfinger.study.batch import plan_cases, run_batch
from mjfinger.study.processes import max_local_jobs


def test_grid_is_the_cartesian_product():
    keys, cases = plan_cases({"sweep": {"target": "pinch", "mode": "grid"},
                              "grid": {"load.force_scale": [1, 6], "hand.palm_elevation_deg": [40.0, 50.0, 60.0]},
                              "set": {"solver.reserves": True}}, "s.toml")
    assert keys == ["load.force_scale", "hand.palm_elevation_deg"]
    assert len(cases) == 6 and cases[0]["solver.reserves"] == "true"
    assert {(c["load.force_scale"], c["hand.palm_elevation_deg"]) for c in cases} == {
        (a, b) for a in ("1", "6") for b in ("40.0", "50.0", "60.0")}


def test_random_is_seeded_and_in_range():
    sweep = {"sweep": {"target": "pinch", "mode": "random", "samples": 10, "seed": 3},
             "random": {"model.K_N_per_m": [0.0, 5000.0], "model.beta_RB": [0.5, 1.0]}}
    k1, c1 = plan_cases(sweep, "s")
    k2, c2 = plan_cases(sweep, "s")
    assert c1 == c2 and len(c1) == 10
    assert all(0 <= float(c["model.K_N_per_m"]) <= 5000 and 0.5 <= float(c["model.beta_RB"]) <= 1 for c in c1)
    sweep["sweep"]["seed"] = 4
    assert plan_cases(sweep, "s")[1] != c1


def test_uncertainty_covers_every_estimate_with_a_range():
    keys, cases = plan_cases({"sweep": {"target": "pinch", "mode": "uncertainty", "samples": 2}}, "s")
    assert "model.K_N_per_m" in keys and "load.stiffness_N_per_m" in keys
    assert "model.chi_RB" not in keys  # a paper value is not swept
    assert "hand.palm_elevation_deg" not in keys
    # compiled into the MJCF (would be a silent no-op): not swept
    assert "segment.metacarpal.length" not in keys and "model.beta_RB" not in keys
    # with the analytic excursion model, beta acts and is swept
    keys, _ = plan_cases({"sweep": {"target": "pinch", "mode": "uncertainty", "samples": 2},
                          "set": {"model.moment_arm_source": "analytic"}}, "s")
    assert "model.beta_RB" in keys


@pytest.mark.parametrize("sweep,fragment", [
    ({"sweep": {"mode": "grid"}, "grid": {"load.force_scale": [1]}}, "target is missing"),
    ({"sweep": {"target": "pinch", "mode": "grid"}}, "needs a [grid] table"),
    ({"sweep": {"target": "pinch", "mode": "grid"}, "grid": {"load.force_scale": 3}}, "non-empty list"),
    ({"sweep": {"target": "pinch", "mode": "random", "samples": 0}, "random": {"model.K_N_per_m": [0, 1]}}, "positive integer"),
    ({"sweep": {"target": "pinch", "mode": "random", "samples": 2}, "random": {"model.K_N_per_m": [5, 1]}}, "low <= high"),
    ({"sweep": {"target": "pinch", "mode": "spiral"}}, "expected one of grid, random, uncertainty, sobol, morris"),
    ({"sweep": {"target": "pinch", "mode": "sobol", "samples": 6}}, "power of two"),
    ({"sweep": {"target": "pinch", "outputs": "lean"}, "grid": {"load.force_scale": [1]}}, "expected 'full'"),
    ({"sweep": {"target": "pinch", "vidoe": True}, "grid": {"load.force_scale": [1]}}, "vidoe is not a sweep setting"),
    ({"sweep": {"target": "pinch", "figures": "no"}, "grid": {"load.force_scale": [1]}}, "expected true or false"),
    # a section that is a value, not a table (was an internal error)
    ({"sweep": {"target": "pinch"}, "grid": {"load.force_scale": [1]}, "set": 5}, "set = 5 is a value, not a table"),
    ({"sweep": "x"}, "sweep = 'x' is a value, not a table"),
    ({"sweep": {"target": "pinch", "mode": "random", "samples": 2}, "random": [1]}, "random = [1] is a value"),
    # a table the mode never reads (was ignored without a word)
    ({"sweep": {"target": "pinch", "mode": "uncertainty", "samples": 2}, "random": {"load.force_scale": [1, 6]}},
     "mode = 'uncertainty' does not read a [random] table"),
    ({"sweep": {"target": "pinch", "mode": "grid"}, "grid": {"load.force_scale": [1]}, "random": {"model.K_N_per_m": [0, 1]}},
     "mode = 'grid' does not read a [random] table"),
    ({"sweep": {"target": "pinch", "mode": "random", "samples": 2}, "random": {"model.K_N_per_m": [0, 1]},
      "grid": {"trajectory.duration_s": [0.3]}}, "mode = 'random' does not read a [grid] table"),
    ({"sweep": {"target": "pinch"}, "griddle": {}}, "unknown section [griddle]"),
])
def test_bad_sweeps(sweep, fragment):
    with pytest.raises(InputFileError, match=None) as e:
        plan_cases(sweep, "s.toml")
    assert fragment in str(e.value) and "s.toml" in str(e.value)


def test_resume_runs_only_what_is_missing_and_records_failures(tmp_path):
    sweep = tmp_path / "sweep.toml"
    # 3 cases: two good ones and one whose muscles may carry 1 Pa at most (no frame can
    # be solved -> recorded as a failed case; the others go on)
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\n'
                     '[grid]\n"solver.max_stress_Pa" = [0.0, 1.0e6, 1.0]\n'
                     '[set]\n"trajectory.duration_s" = 0.12\n"trajectory.move_end_s" = 0.1\n')
    out = tmp_path / "batch"
    c1 = run_batch(str(sweep), out, jobs=2)
    assert c1 == {"cases": 3, "ok": 2, "failed": 1, "ran": 3}
    rows = list(csv.DictReader(open(out / "cases.csv")))
    assert [r["status"] for r in rows][:2] == ["ok", "ok"] and rows[2]["status"].endswith("failed frames")
    assert float(rows[0]["peak_F_FDP_N"]) > 0
    assert "finding_fds_silent" in rows[0]
    assert not list((out / "case0000").glob("*.png")) and (out / "case0000" / "frames.csv").exists()  # figures = false
    assert (out / "sweep.png").stat().st_size > 10_000  # the sweep's own figure: peaks against the swept parameter
    # an interrupted case: its folder lost summary.json
    first = (out / "case0001" / "frames.csv").read_bytes()
    (out / "case0001" / "summary.json").unlink()
    c2 = run_batch(str(sweep), out, jobs=1)
    assert c2["ran"] == 1  # only the broken case: case0000 is done, case0002 finished with failed frames
    assert (out / "case0001" / "summary.json").exists()
    # determinism across --jobs: the case rerun in a single process is byte-identical
    assert (out / "case0001" / "frames.csv").read_bytes() == first
    # a different sweep into the same folder is refused
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\n[grid]\n"load.force_scale" = [1.0]\n')
    with pytest.raises(Exception, match="different sweep"):
        run_batch(str(sweep), out)


def test_a_sweep_outside_a_physical_domain_is_refused_before_any_case(tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\n[grid]\n"load.stiffness_N_per_m" = [800.0, 0.0]\n')
    with pytest.raises(Exception, match=r"case0001: load.stiffness_N_per_m = 0 N/m is outside its physical domain"):
        run_batch(str(sweep), tmp_path / "batch")
    assert not (tmp_path / "batch").exists()


def test_the_parquet_file_holds_what_cases_csv_holds(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\noutputs = "summary"\n'
                     '[grid]\n"load.force_scale" = [1.0, 2.0]\n'
                     '[set]\n"trajectory.duration_s" = 0.12\n"trajectory.move_end_s" = 0.1\n')
    run_batch(str(sweep), tmp_path / "b", jobs=1)
    table = pq.read_table(tmp_path / "b" / "cases.parquet").to_pydict()
    rows = list(csv.DictReader(open(tmp_path / "b" / "cases.csv")))
    assert table["case"] == [r["case"] for r in rows]
    assert table["load.force_scale"] == [1.0, 2.0]
    for col in ("peak_F_FDP_N", "margin_fds_silent"):
        assert table[col] == [float(r[col]) for r in rows]
    assert all(v > 0 for v in table["mean_F_FDP_N"])


def test_a_lean_case_skips_the_model_text_and_a_full_write_refuses_it(tmp_path):
    """A lean sweep case computes no model.xml text (run_pipeline model_text=False); its
    numbers are the same as a run's with the text, and writing a full run folder from it
    is refused, never a folder with an empty model.xml."""
    import numpy as np

    from mjfinger.config.experiment import load_experiment
    from mjfinger.dynamics.pipeline import run_pipeline
    from mjfinger.output.results import write_results

    exp = load_experiment("pinch", {"trajectory.duration_s": "0.12", "trajectory.move_end_s": "0.1"})
    lean, full = run_pipeline(exp, model_text=False), run_pipeline(exp)
    assert lean.model_xml == "" and full.model_xml.startswith("<mujoco")
    assert np.array_equal(lean.F, full.F) and np.array_equal(lean.inverse.tau, full.inverse.tau)
    write_results(lean, tmp_path / "lean", video=False, figures=False, frames=False)
    assert (tmp_path / "lean" / "summary.json").is_file()
    with pytest.raises(ValueError, match="without its model text"):
        write_results(lean, tmp_path / "full", video=False, figures=False)
    assert not (tmp_path / "full").exists()


@pytest.mark.parametrize("sweep,count", [
    ({"mode": "grid"}, 1_000_000_000),  # three lists of 1,000: counted, never built
    ({"mode": "random", "samples": 1_000_000}, 1_000_000),
    ({"mode": "sobol", "samples": 65536}, 65536 * 4),  # N (D + 2) with D = 2
    ({"mode": "morris", "samples": 60_000}, 60_000 * 3),
])
def test_a_sweep_too_large_is_counted_and_refused_before_it_is_built(sweep, count):
    """A sweep's cases are counted before any is built: beyond MAX_CASES it is a clear
    error naming the count and how to raise the limit; --max-cases N raises it."""
    from mjfinger.core.errors import InputFileError
    from mjfinger.study.batch import MAX_CASES, plan_cases

    spec = {"sweep": {"target": "pinch", **sweep}}
    if sweep["mode"] == "grid":
        spec["grid"] = {k: list(range(1000)) for k in ("load.force_scale", "model.K_N_per_m", "hand.palm_elevation_deg")}
    else:
        spec["random"] = {"model.K_N_per_m": [0.0, 10.0], "load.force_scale": [0.5, 2.0]}
    # (a 10^9 grid, if it were built, would die of MemoryError: that it is refused at all shows it is counted)
    with pytest.raises(InputFileError, match=f"gives {count:,} cases, more than {MAX_CASES:,}.*--max-cases {count}"):
        plan_cases(spec, "s.toml")
    if count <= 200_000 and sweep["mode"] == "random":
        assert len(plan_cases(spec, "s.toml", max_cases=count)[1]) == count


def test_max_cases_on_the_command_line(tmp_path, capsys):
    from mjfinger.cli import main

    assert main(["batch", "uncertainty", "--out", str(tmp_path / "b"), "--samples", "5", "--max-cases", "4"]) == 2
    err = capsys.readouterr().err
    assert "gives 5 cases, more than 4" in err and not (tmp_path / "b").exists()
    assert main(["batch", "uncertainty", "--out", str(tmp_path / "b"), "--max-cases", "0"]) == 2


@pytest.mark.parametrize("address", ["not a url", "http://10.0.0.5:8786", "tcp://host", "tcp://:8786", "10.0.0.5:port"])
def test_a_scheduler_address_that_is_not_one_is_a_clear_error(tmp_path, capsys, address):
    from mjfinger.cli import main

    assert main(["batch", "uncertainty", "--out", str(tmp_path / "b"), "--engine", "dask", "--scheduler", address]) == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "expected a Dask scheduler address" in lines[0]
    assert not (tmp_path / "b").exists()


def test_a_key_the_set_table_fixes_is_fixed_in_every_case():
    """[set] means fixed: an uncertainty sweep does not sample a key [set] names (it used
    to, silently, keeping the sampled value), and a key both swept in [grid] or [random]
    and fixed in [set] is refused with the key named."""
    base = '[sweep]\ntarget = "pinch"\nmode = "uncertainty"\nsamples = 3\nseed = 1\n'
    keys, _ = plan_cases(tomllib.loads(base), "s.toml")
    assert "trajectory.dt_s" in keys  # sampled unless fixed
    keys, cases = plan_cases(tomllib.loads(base + '[set]\n"trajectory.dt_s" = 0.0005\n'), "s.toml")
    assert "trajectory.dt_s" not in keys and {c["trajectory.dt_s"] for c in cases} == {"0.0005"}
    for table in ('[grid]\n"load.force_scale" = [1.0, 2.0]\n', '[random]\n"load.force_scale" = [1.0, 2.0]\n'):
        mode = "grid" if "grid" in table else "random"
        samples = "samples = 2\n" if mode == "random" else ""  # a grid draws nothing: samples is refused there
        text = f'[sweep]\ntarget = "pinch"\nmode = "{mode}"\n{samples}{table}[set]\n"load.force_scale" = 1.5\n'
        with pytest.raises(InputFileError, match=r"s.toml: load.force_scale is both swept .* and fixed \(\[set\]\)"):
            plan_cases(tomllib.loads(text), "s.toml")


@pytest.mark.parametrize("jobs,fragment", [(0, "expected a positive number of processes"),
                                           (1_000_000, "local processes")])
def test_jobs_beyond_the_machine_are_refused_before_any_work(tmp_path, jobs, fragment):
    """--jobs 1000000 forked a worker (~60 MB) per job at once and the machine ran out of
    memory (exit 137, thousands of orphans): refused, with nothing written."""
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\n[grid]\n"load.force_scale" = [1.0, 2.0]\n')
    with pytest.raises(UserError, match=fragment):
        run_batch(str(sweep), tmp_path / "b", jobs=jobs)
    assert not (tmp_path / "b").exists() and max_local_jobs() >= 4


def test_a_resume_after_the_target_experiment_changed_is_refused(tmp_path):
    """The cases done were computed with K = 100; after the target file says 3000 a resume
    ran the rest with 3000 and exited 0 (the code hash does not cover the user's files)."""
    exp = tmp_path / "c.toml"
    exp.write_text(f'[experiment]\nbase = "{EXPERIMENTS_DIR / "pinch.toml"}"\n[model]\nK_N_per_m = 100.0\n'
                   '[trajectory]\nduration_s = 0.06\nmove_start_s = 0.01\nmove_end_s = 0.05\n')
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'[sweep]\ntarget = "{exp}"\nmode = "grid"\nfigures = false\noutputs = "summary"\n'
                     '[grid]\n"load.force_scale" = [1.0, 2.0]\n')
    run_batch(str(sweep), tmp_path / "b", jobs=1)
    exp.write_text(exp.read_text().replace("100.0", "3000.0"))
    with pytest.raises(UserError, match=r"c.toml changed since this batch began"):
        run_batch(str(sweep), tmp_path / "b", jobs=1)
