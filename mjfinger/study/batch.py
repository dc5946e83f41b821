"""Batch runs: grids and seeded random samples over any `--set` keys, in parallel, resumable.

Sweep file (TOML):

    [sweep]
    target = "pinch"            # what every case runs (built-in, .toml or .csv)
    mode = "grid"               # grid | random | uncertainty
    samples = 24                # random / uncertainty: number of cases
    seed = 0                    # random / uncertainty
    video = false               # a video per case (default false)
    figures = true              # the figures per case (default true; ~1.3 s a case)

    [grid]                      # grid: the Cartesian product of these lists
    "load.force_scale" = [1, 2, 3, 4, 5, 6]

    [random]                    # random: uniform in [low, high] per key
    "model.K_N_per_m" = [0.0, 5000.0]

    [set]                       # fixed overrides for every case
    "solver.reserves" = true

`uncertainty` samples every parameter of the target whose status is `estimate` or
`calibrated` and which has a numeric `range`, uniformly within it - except those the
[set] table fixes. A key both swept in [grid] or [random] and fixed in [set] is an error.

Each case is a complete run folder DIR/caseNNNN (written atomically by
mjfinger.config.experiment); a case whose folder holds all the batch reads back from it
(summary.json, findings.json, frames.csv unless outputs = "summary", each complete) is done
and skipped on a rerun, anything else (interrupted, failed, damaged) is run again. DIR/cases.csv has one
row per case: case, each swept key, status, peak_F_<tendon>_N, the findings of the
target's experiment (1 holds / 0 fails) and the error of a failed case."""

from __future__ import annotations

import contextlib
import csv
import itertools
import json
import logging
import math
import re
import signal
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from mjfinger import TENDONS, __version__
from mjfinger.config.effects import ineffective_reason
from mjfinger.config.experiment import load_experiment
from mjfinger.core.assets import EXPERIMENTS_DIR
from mjfinger.core.errors import InputFileError, UserError
from mjfinger.core.errors import UserError as _UE
from mjfinger.core.params import _coerce, check_value, read_toml
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.io.frames import frames_csv_problem, summary_problem
from mjfinger.io.outdir import MARKER, atomic_path, check_out_dir, claim_lock, clean_stale_cases, write_file_atomic
from mjfinger.output.plots import write_sweep_figure
from mjfinger.output.results import write_results
from mjfinger.study.docgen import file_digests, inputs_hash
from mjfinger.study.findings import FINDINGS, study_columns
from mjfinger.study.processes import check_jobs, ignore_interrupts, map_processes, sigterm_as_interrupt

CASES_CSV_EVERY_S = 2.0  # cases.csv is rewritten at most this often while a batch runs (and at its end)
BUILTIN_SWEEPS = {"force-scale": "sweep_force_scale.toml", "palm-elevation": "sweep_palm_elevation.toml",
                  "uncertainty": "sweep_uncertainty.toml"}


def _fmt_value(v) -> str:
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


SWEEP_KEYS = ("target", "mode", "samples", "seed", "video", "figures", "outputs")
SECTIONS = ("sweep", "grid", "random", "set")
MODES = ("grid", "random", "uncertainty", "sobol", "morris")


MAX_CASES = 100_000  # cases in one sweep unless --max-cases raises it (a case is ~0.1-0.3 s a core)


def _too_many(n: int, max_cases: int, origin: str, what: str) -> None:
    """Refuse a sweep of more than max_cases cases, counted before any is built."""
    if n > max_cases:
        raise InputFileError(f"{origin}: {what} gives {n:,} cases, more than {max_cases:,}; make the sweep smaller or "
                             f"raise the limit with --max-cases {n}")


TABLE_MODES = {"grid": ("grid",), "random": ("random", "sobol", "morris")}
"""The modes that read each table of values ([set] is read by every mode)."""


def check_tables(sweep: dict, origin: str) -> None:
    """Every section of a sweep file is one of its tables, and a table (not a value)."""
    for sec, value in sweep.items():
        if sec not in SECTIONS:
            raise InputFileError(f"{origin}: unknown section [{sec}]; expected {', '.join(SECTIONS)}")
        if not isinstance(value, dict):
            raise InputFileError(f"{origin}: {sec} = {value!r} is a value, not a table; expected a [{sec}] section")


def plan_cases(sweep: dict, origin: str, info: dict | None = None, *, max_cases: int = MAX_CASES
               ) -> tuple[list[str], list[dict[str, str]]]:
    """(swept keys, one {key: value-text} per case) from a parsed sweep file; `info`, if
    given, receives the sampled ranges {key: [low, high]} (the Sobol/Morris problem).
    The cases are counted first: more than max_cases is an error, before any is built."""
    check_tables(sweep, origin)
    meta = sweep.get("sweep", {})
    for k, v in meta.items():
        if k not in SWEEP_KEYS:
            raise InputFileError(f"{origin}: [sweep] {k} is not a sweep setting; expected one of {', '.join(SWEEP_KEYS)}")
        if k in ("video", "figures") and not isinstance(v, bool):
            raise InputFileError(f"{origin}: [sweep] {k} = {v!r}; expected true or false")
        if k == "outputs" and v not in ("full", "summary"):
            raise InputFileError(f"{origin}: [sweep] outputs = {v!r}; expected 'full' (a run folder per case) or 'summary' "
                                 "(summary.json and findings only: no frames.csv, figures or models)")
    mode = meta.get("mode", "grid")
    target = meta.get("target")
    if not isinstance(target, str):
        raise InputFileError(f"{origin}: [sweep] target is missing; expected a built-in experiment, .toml or .csv")
    fixed = {k: _fmt_value(v) for k, v in sweep.get("set", {}).items()}
    for table, modes in TABLE_MODES.items():  # a table the mode never reads would be ignored without a word
        if table in sweep and mode in MODES and mode not in modes:
            raise InputFileError(f"{origin}: mode = '{mode}' does not read a [{table}] table (it is read by mode = "
                                 + " | ".join(f"'{m}'" for m in modes) + "); remove it or change the mode")
    if mode == "grid":
        grid = sweep.get("grid", {})
        if idle := [k for k in ("samples", "seed") if k in meta]:  # a grid is every combination: nothing is drawn
            raise InputFileError(f"{origin}: [sweep] {idle[0]} is read by the sampled modes, not by mode = 'grid'; remove it")
        if not grid:
            raise InputFileError(f"{origin}: mode = 'grid' needs a [grid] table of key = [values]")
        for k, v in grid.items():
            if not isinstance(v, list) or not v:
                raise InputFileError(f"{origin}: [grid] {k} must be a non-empty list of values")
        keys = list(grid)
        _too_many(math.prod(len(v) for v in grid.values()), max_cases, origin, "the [grid] (the product of its lists)")
        cases = [dict(zip(keys, map(_fmt_value, combo))) for combo in itertools.product(*grid.values())]
    elif mode in ("random", "uncertainty", "sobol", "morris"):
        n = meta.get("samples")
        if not isinstance(n, int) or n < 1:
            raise InputFileError(f"{origin}: [sweep] samples must be a positive integer for mode = '{mode}'")
        seed = meta.get("seed", 0)
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise InputFileError(f"{origin}: [sweep] seed = {seed!r}; expected a whole number >= 0")
        if mode == "random" or (mode in ("sobol", "morris") and sweep.get("random")):
            ranges = sweep.get("random", {})
            if not ranges:
                raise InputFileError(f"{origin}: mode = 'random' needs a [random] table of key = [low, high]")
        else:
            params = load_experiment(target, fixed).params
            source = params.value("model.moment_arm_source")
            # every unsourced number that acts in this run (not those compiled into the MJCF)
            ranges = {k: list(params[k].range) for k in params.keys()
                      if params[k].status in ("estimate", "calibrated") and params[k].range is not None
                      and isinstance(params[k].value, float) and not k.startswith("solver.") and params[k].sweep
                      and ineffective_reason(k, source, params.value("model.muscles"), "mot", params) is None
                      and k not in fixed}  # a key the [set] table fixes is not sampled
        for k, r in ranges.items():
            if not (isinstance(r, list) and len(r) == 2 and all(isinstance(x, (int, float)) for x in r) and r[0] <= r[1]):
                raise InputFileError(f"{origin}: range of {k} must be [low, high] numbers with low <= high, got {r!r}")
        keys = sorted(ranges)
        per = {"sobol": len(keys) + 2, "morris": len(keys) + 1}.get(mode, 1)  # SALib's designs: N (D + 2), N (D + 1)
        _too_many(n * per, max_cases, origin, f"samples = {n:,}" + (f" x {per} (mode = '{mode}')" if per > 1 else ""))
        if info is not None:
            info["ranges"] = {k: [float(ranges[k][0]), float(ranges[k][1])] for k in keys}
        if mode in ("sobol", "morris"):
            X = salib_sample(mode, keys, ranges, n, seed, origin)
        else:
            rng = np.random.default_rng(seed)
            u = rng.random((n, len(keys)))
            lo = np.array([float(ranges[k][0]) for k in keys]).reshape(1, -1)
            hi = np.array([float(ranges[k][1]) for k in keys]).reshape(1, -1)
            X = lo + (hi - lo) * u  # the same IEEE operations, element by element, as a Python loop
        cases = [dict(zip(keys, map(repr, row))) for row in np.asarray(X, dtype=float).tolist()]
    else:
        raise InputFileError(f"{origin}: [sweep] mode = {mode!r}; expected one of {', '.join(MODES)}")
    both = sorted(set(keys) & set(fixed))
    if both:
        raise InputFileError(f"{origin}: {both[0]} is both swept ([{'grid' if mode == 'grid' else 'random'}]) and "
                             "fixed ([set]); keep it in one of the two tables")
    for c in cases:
        c.update(fixed)
    return keys, cases


def salib_sample(mode: str, keys: list[str], ranges: dict, n: int, seed: int, origin: str) -> np.ndarray:
    """SALib's sample for a Sobol (Saltelli/Sobol' sequence, first and total order: n (D + 2)
    cases) or Morris (n trajectories of D + 1 cases, 4 levels) analysis."""
    try:
        from SALib.sample import morris as morris_sample
        from SALib.sample import sobol as sobol_sample
    except ImportError:
        raise InputFileError(f"{origin}: mode = '{mode}' needs SALib: pip install 'mjfinger[sensitivity]' (bash install.sh "
                             "--all installs it)") from None
    problem = {"num_vars": len(keys), "names": keys, "bounds": [list(map(float, ranges[k])) for k in keys]}
    if mode == "sobol":
        if n & (n - 1):
            raise InputFileError(f"{origin}: [sweep] samples = {n}: a Sobol' sequence needs a power of two (e.g. 64)")
        return sobol_sample.sample(problem, n, calc_second_order=False, seed=seed)
    return morris_sample.sample(problem, n, num_levels=4, seed=seed)


def run_case(target: str, overrides: dict[str, str], out: str, video: bool, figures: bool = True,
             outputs: str = "full") -> dict:
    """One case in a worker process: run, write, evaluate findings (verdicts and margins). Never raises. outputs
    'summary': summary.json and findings.json only. `out` lies in the batch's claimed folder (claimed_batch_dir)."""
    t0 = time.perf_counter()
    try:
        exp = load_experiment(target, overrides)
        lean = outputs == "summary"
        res = run_pipeline(exp, model_text=not lean)  # one case in memory: its findings are read from it, not a file
        fr = study_columns(res)
        verdicts = {f.key: f.check(fr) for f in FINDINGS if f.experiment == exp.name}
        findings = {k: int(v.holds) for k, v in verdicts.items()}
        # a finding not testable in the case (alpha_lu where LU carries no force) has no margin: nan, not -inf
        margins = {k: float(v.margin) if np.isfinite(v.margin) else float("nan") for k, v in verdicts.items()}
        summary = write_results(res, Path(out), force=True, video=video and not lean, figures=figures and not lean, frames=not lean,
                                in_claimed=True, extra_files={"findings.json": json.dumps({"holds": findings, "margins": margins}) + "\n"})
        failed = summary["solver"]["failed_frames"]
        return {"status": "ok" if not failed else f"{failed} failed frames", "peaks": summary["peak_forces_N"],
                "means": summary["mean_forces_N"], "findings": findings, "margins": margins,
                "motion_digest": summary["inverse_dynamics"]["motion_digest"],
                "seconds": time.perf_counter() - t0, "error": ""}
    except _UE as exc:
        return {"status": "error", "error": str(exc), "peaks": {}, "findings": {}, "seconds": time.perf_counter() - t0}
    except Exception as exc:  # a numerical or internal failure: record it, keep the batch going
        return {"status": "error", "error": f"{type(exc).__name__}: {exc}", "peaks": {}, "findings": {},
                "seconds": time.perf_counter() - t0}


def _done(case_dir: Path, experiment: str, outputs: str = "full") -> dict | str | None:
    """The record of a finished case; None if it never ran; else why it must be rerun: every
    file the batch reads back (summary.json, findings.json; frames.csv of a full case) must
    be there and hold what run_case wrote (mjfinger.io.frames.summary_problem)."""
    if not case_dir.exists():
        return None
    try:
        summary = json.loads((case_dir / "summary.json").read_text())
        found = json.loads((case_dir / "findings.json").read_text())
    except FileNotFoundError as exc:
        return f"{Path(exc.filename).name} is missing"
    except (ValueError, OSError) as exc:
        return f"unreadable ({type(exc).__name__})"
    problem = summary_problem(summary) or _findings_problem(found, experiment or str(summary.get("experiment")))
    if problem is None and outputs == "full":
        problem = frames_csv_problem(case_dir / "frames.csv", summary["trajectory"]["frames"])
    if problem is not None:
        return problem
    failed = summary["solver"]["failed_frames"]
    return {"status": "ok" if not failed else f"{failed} failed frames", "peaks": summary["peak_forces_N"],
            "means": summary["mean_forces_N"], "findings": found["holds"], "margins": found["margins"], "seconds": 0.0,
            "error": "", "motion_digest": summary["inverse_dynamics"]["motion_digest"]}


def _findings_problem(found, experiment: str) -> str | None:
    """Why findings.json is not the verdicts (1/0) and margins (numbers) of the experiment's findings, or None."""
    holds, margins = (found.get("holds"), found.get("margins")) if isinstance(found, dict) else (None, None)
    keys = {f.key for f in FINDINGS if f.experiment == experiment}
    if not isinstance(holds, dict) or not isinstance(margins, dict) or set(holds) != keys or set(margins) != keys:
        return f"findings.json does not hold the verdicts and margins of the {experiment} findings"
    bad = [k for k in sorted(keys) if holds[k] not in (0, 1) or isinstance(holds[k], float)
           or not isinstance(margins[k], (int, float)) or isinstance(margins[k], bool)]
    return f"findings.json {bad[0]} is not a verdict (1 or 0) with a margin (a number)" if bad else None


class Progress:
    """Progress of a batch on stderr: a tqdm bar with rate and ETA (cases resumed from an
    earlier run count as done; the ETA is from the cases run now), the failures and the
    last case in its postfix. Not a terminal (a log, CI): one line per case instead."""

    def __init__(self, total: int, done: int):
        from tqdm import tqdm

        self.failed = 0
        self.tty = sys.stderr.isatty()
        self.bar = tqdm(total=total, initial=done, unit="case", desc="batch", file=sys.stderr, dynamic_ncols=True,
                        disable=not self.tty, smoothing=0.1)
        self.start, self.done, self.total, self.new = time.perf_counter(), done, total, 0

    def update(self, ok: bool, label: str):
        """Count one case done (ok or failed) with its label: in the bar's postfix, or one line on stderr."""
        self.done += 1
        self.new += 1
        self.failed += 0 if ok else 1
        if self.tty:
            self.bar.set_postfix_str(f"{self.failed} failed, {label}", refresh=False)
            self.bar.update(1)
            return
        el = time.perf_counter() - self.start
        eta = el / self.new * (self.total - self.done)
        print(f"{self.done}/{self.total} cases, {self.failed} failed, elapsed {el:.0f} s, ETA {eta:.0f} s  {label}",
              file=sys.stderr, flush=True)

    def close(self):
        """Close the bar."""
        self.bar.close()


def run_batch(sweep_path: str, out: Path, *, jobs: int = 1, engine: str = "local", scheduler: str | None = None,
              samples: int | None = None, max_cases: int = MAX_CASES) -> dict:
    """Run (or resume) a sweep; returns counts. Writes DIR/cases.csv and DIR/batch.json.
    engine 'local': a process pool of `jobs`; 'dask': Dask distributed, a LocalCluster of
    `jobs` single-threaded worker processes, or the cluster at `scheduler` (its workers
    must see DIR). Both run the same cases and write the same cases.csv, byte for byte."""
    if engine not in ("local", "dask"):
        raise UserError(f"--engine {engine!r}: expected local or dask")
    if scheduler and engine != "dask":
        raise UserError("--scheduler needs --engine dask")
    if scheduler and not re.fullmatch(r"(?:(?:tcp|tls)://)?(?:[A-Za-z0-9_.-]+|\[[0-9A-Fa-f:.]+\]):\d{1,5}", scheduler):
        raise UserError(f"--scheduler {scheduler!r}: expected a Dask scheduler address, e.g. tcp://10.0.0.5:8786 "
                        "(tcp:// or tls://, a host and a port)")
    path = Path(EXPERIMENTS_DIR / BUILTIN_SWEEPS[sweep_path]) if sweep_path in BUILTIN_SWEEPS else Path(sweep_path)
    sweep = read_toml(path, "sweep file")
    check_tables(sweep, str(path))
    if scheduler is None:  # local processes (or a LocalCluster's): bounded by this machine
        check_jobs(jobs)
    elif jobs < 1:
        raise UserError(f"--jobs {jobs}: expected a positive number of processes")
    meta = sweep.setdefault("sweep", {})
    if samples is not None:  # --samples: the sweep at another size (a smoke run of a large design)
        if meta.get("mode", "grid") == "grid":
            raise UserError(f"--samples: {path} is a grid sweep (its cases are its [grid] values); --samples sets the "
                            "sample count of random, uncertainty, sobol and morris sweeps")
        if samples < 1:
            raise UserError(f"--samples {samples}: expected a positive number of samples")
        meta["samples"] = samples
    target = meta.get("target")
    if isinstance(target, str) and target.endswith((".toml", ".csv")) and not Path(target).is_absolute():
        target = str((path.parent / target).resolve()) if (path.parent / target).exists() else target
        meta["target"] = target
    info: dict = {}
    if max_cases < 1:
        raise UserError(f"--max-cases {max_cases}: expected a positive number of cases")
    keys, cases = plan_cases(sweep, str(path), info, max_cases=max_cases)
    # validate every case's keys up front (fast), so a typo fails the batch, not 24 cases

    first = load_experiment(target, cases[0])
    _check_case_domains(first.params, keys, cases, str(path))
    plan = {"sweep": str(path), "target": target, "keys": keys, "cases": cases, "seed": meta.get("seed", 0),
            "mode": meta.get("mode", "grid"), "samples": meta.get("samples"), "ranges": info.get("ranges"),
            "inputs_sha256": inputs_hash(),  # the code and data the cases are computed with (mjfinger.study.docgen)
            "input_files_sha256": file_digests([path, *first.inputs])}  # the user's sweep, experiment and trajectory
    handlers = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    try:
        with claimed_batch_dir(Path(out), plan, inputs=[path, *first.inputs]) as out_dir:
            return _run_cases(out_dir, plan, meta, jobs, engine=engine, scheduler=scheduler, experiment=first.name)
    finally:
        signal.signal(signal.SIGINT, handlers[0])
        signal.signal(signal.SIGTERM, handlers[1])


def _check_case_domains(params, keys: list[str], cases: list[dict[str, str]], origin: str) -> None:
    """Every swept value inside its key's physical domain, before any case runs."""
    for key in keys:
        if key not in params:
            continue  # an unknown key fails in load_experiment with its own message
        p = params[key]
        d = params.domains.get(key)
        for i, c in enumerate(cases):
            value = _coerce(c[key], p, f"{origin}: case{i:04d}")
            check_value(key, value, params.domain_of(key), p.unit, interval=p.interval, origin=f"{origin}: case{i:04d}",
                        why=d[3] if d else "")


@contextlib.contextmanager
def claimed_batch_dir(out: Path, plan: dict, *, inputs) -> Iterator[Path]:
    """The batch folder, claimed for this process (mjfinger.io.outdir's lock) for the whole
    batch: new, or one mjfinger wrote for this very sweep (resume)."""
    out = check_out_dir(out, force=False, inputs=inputs, kind="batch")
    try:
        out.mkdir(parents=True, exist_ok=True)
        lock = claim_lock(out, "--out")
    except OSError as exc:
        raise UserError(f"--out {out}: cannot write there ({exc.strerror})") from None
    try:
        plan_file = out / "batch.json"
        if plan_file.is_symlink():
            raise UserError(f"{plan_file}: is a symbolic link; mjfinger does not read or write through links in a batch "
                            "folder")
        if plan_file.exists():
            try:
                old = json.loads(plan_file.read_text())
                if not isinstance(old, dict):
                    raise ValueError("not a JSON object")
            except (ValueError, OSError) as exc:
                raise UserError(f"{plan_file}: unreadable ({exc}); the batch folder is damaged - start the sweep in "
                                "another folder") from None
            if old.get("cases") != plan["cases"] or old.get("target") != plan["target"]:
                raise UserError(f"--out {out}: holds a different sweep (batch.json); choose another folder to start a new one")
            changed = [f for f, h in (old.get("input_files_sha256") or {}).items()
                       if plan["input_files_sha256"].get(f) != h]
            if changed:  # the cases done were computed from other settings than those still to run
                raise UserError(f"--out {out}: {changed[0]} changed since this batch began (batch.json input_files_sha256); "
                                "a resume would mix cases of two settings - start the sweep in another folder")
            if old.get("inputs_sha256") != plan["inputs_sha256"]:  # resumed under other code or data
                plan = {**plan, "inputs_sha256": "mixed"}
        if not (out / MARKER).exists():
            write_file_atomic(out / MARKER, json.dumps({"kind": "batch", "mjfinger_version": __version__}) + "\n")
        write_file_atomic(plan_file, json.dumps(plan, indent=1) + "\n")  # never through a link
        yield out
    finally:
        clean_stale_cases(out)  # after a Ctrl-C, the killed workers' half-written cases
        lock.unlink(missing_ok=True)


def run_cases_task(target: str, items: list[tuple[int, dict, str]], video: bool, figures: bool, outputs: str) -> list:
    """A Dask task: several cases in one call (a task's overhead is paid once per chunk);
    the worker process keeps its parsed parameters and checked models between tasks."""
    return [(i, run_case(target, ov, out, video, figures, outputs)) for i, ov, out in items]


def _dask_cases(out: Path, todo: list[int], cases: list[dict], target: str, video: bool, figures: bool, outputs: str,
                jobs: int, scheduler: str | None, on_record) -> None:
    """Run `todo` on Dask; on_record(i, record) as each chunk finishes. Ctrl-C or SIGTERM:
    pending tasks cancelled, a LocalCluster and its workers closed."""
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise UserError("--engine dask needs Dask distributed: pip install 'mjfinger[dask]' (bash install.sh --all installs "
                        "it)") from None
    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="10s")
        else:
            # The workers are spawned with SIGINT ignored (a disposition that survives exec):
            # a terminal's Ctrl-C reaches the whole process group, and a worker that took it
            # would die printing tracebacks, its nanny logging errors. This process alone
            # takes Ctrl-C and closes the cluster.
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                # the workers log nothing below CRITICAL: a case's error comes back in its record, and a
                # heartbeat that meets the closed scheduler while Ctrl-C closes the cluster is not news
                cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None,
                                       silence_logs=logging.CRITICAL)
            finally:
                signal.signal(signal.SIGINT, previous)
            client = Client(cluster)
    except (OSError, TimeoutError) as exc:
        raise UserError(f"--scheduler {scheduler}: cannot reach a Dask scheduler there ({exc})") from None
    futures = []
    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or jobs)
        size = int(min(25, max(1, len(todo) // (4 * n_workers))))  # a few tasks per worker, 1-25 cases each
        for a in range(0, len(todo), size):
            items = [(i, cases[i], str(out / f"case{i:04d}")) for i in todo[a:a + size]]
            futures.append(client.submit(run_cases_task, target, items, video, figures, outputs, pure=False))
        for fut in as_completed(futures):
            for i, rec in fut.result():
                on_record(i, rec)
    except BaseException:
        ignore_interrupts()  # first: a second Ctrl-C must not cut the clean-up short
        with contextlib.suppress(Exception):
            client.cancel(futures)
        raise
    finally:
        with contextlib.suppress(Exception):
            client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()


def _local_cases(out: Path, todo: list[int], cases: list[dict], target: str, video: bool, figures: bool, outputs: str,
                 jobs: int, on_record) -> None:
    """Run `todo` on a local process pool of `jobs`; on_record(i, record) as each case finishes."""
    map_processes(run_case, [(target, cases[i], str(out / f"case{i:04d}"), video, figures, outputs) for i in todo], jobs,
                  lambda k, record: on_record(todo[k], record))


def _run_cases(out: Path, plan: dict, meta: dict, jobs: int, *, engine: str = "local", scheduler: str | None = None,
               experiment: str = "") -> dict:
    keys, cases, target = plan["keys"], plan["cases"], plan["target"]
    video = bool(meta.get("video", False))
    figures = bool(meta.get("figures", True))
    outputs = meta.get("outputs", "full")
    records: dict[int, dict] = {}
    todo = []
    for i, _c in enumerate(cases):
        rec = _done(out / f"case{i:04d}", experiment, outputs)
        if isinstance(rec, dict):
            records[i] = rec
            continue
        todo.append(i)
        if rec is not None:
            print(f"case{i:04d}: damaged ({rec}), rerunning", file=sys.stderr, flush=True)
    print(f"batch: {len(cases)} cases ({len(records)} already done, {len(todo)} to run) with {jobs} process(es)",
          file=sys.stderr, flush=True)
    bar = Progress(len(cases), len(records))
    write_cases_csv(out, keys, cases, records)
    last_write = [time.perf_counter()]

    def on_record(i: int, rec: dict) -> None:
        records[i] = rec
        bar.update(rec["status"] == "ok", f"case{i:04d} {rec['status']}")
        # cases.csv is rewritten every CASES_CSV_EVERY_S seconds, not after every case
        # (a rewrite costs O(cases): per case it would grow quadratically)
        if time.perf_counter() - last_write[0] > CASES_CSV_EVERY_S:
            write_cases_csv(out, keys, cases, records)
            last_write[0] = time.perf_counter()

    if todo:
        try:
            with sigterm_as_interrupt():
                if engine == "dask":
                    _dask_cases(out, todo, cases, target, video, figures, outputs, jobs, scheduler, on_record)
                else:
                    _local_cases(out, todo, cases, target, video, figures, outputs, jobs, on_record)
        except BaseException:
            # Ctrl-C (once or twice) or SIGTERM: the engine has stopped its workers; write
            # cases.csv as it stands - a rerun resumes (half-written cases are temporary
            # folders, removed by the next run)
            ignore_interrupts()
            bar.close()
            with contextlib.suppress(Exception):
                write_cases_csv(out, keys, cases, records)
                write_cases_parquet(out, keys, cases, records)
            raise
    bar.close()
    write_cases_csv(out, keys, cases, records)
    write_cases_parquet(out, keys, cases, records)

    write_sweep_figure(out, keys, cases, records)  # DIR/sweep.png: peak forces against the swept parameters
    n_ok = sum(r["status"] == "ok" for r in records.values())
    return {"cases": len(cases), "ok": n_ok, "failed": len(cases) - n_ok, "ran": len(todo)}


def same_motion_as(records: dict[int, dict]) -> dict[int, str]:
    """case index -> 'caseNNNN', the first case with the same inverse-dynamics pass
    (summary.json's inverse_dynamics.motion_digest): the cases a worker may serve from one
    pass (tau = tau_motion - J^T f). A property of the cases, not of which worker ran
    them, so cases.csv stays the same whatever the engine or the order."""
    first: dict[str, int] = {}
    out = {}
    for i in sorted(records):
        digest = records[i].get("motion_digest") or ""
        if digest:
            out[i] = f"case{first.setdefault(digest, i):04d}"
    return out


def write_cases_parquet(out: Path, keys: list[str], cases: list[dict], records: dict[int, dict]) -> bool:
    """DIR/cases.parquet (pyarrow, written atomically): a row per finished case with its
    swept values (float), status, peak and mean tendon forces, findings' verdicts and
    margins. False (and nothing written) without pyarrow."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return False
    done = sorted(records)
    finding_keys = sorted({k for r in records.values() for k in r.get("findings", {})})
    cols: dict[str, list] = {"case": [f"case{i:04d}" for i in done]}
    for k in keys:
        vals = []
        for i in done:
            try:
                vals.append(float(cases[i][k]))
            except ValueError:
                vals.append(float("nan"))
        cols[k] = vals
    cols["status"] = [records[i]["status"] for i in done]
    for t in TENDONS:
        cols[f"peak_F_{t}_N"] = [float(records[i]["peaks"].get(t, np.nan)) for i in done]
        cols[f"mean_F_{t}_N"] = [float(records[i].get("means", {}).get(t, np.nan)) for i in done]
    for k in finding_keys:
        cols[f"finding_{k}"] = [records[i]["findings"].get(k) for i in done]
        cols[f"margin_{k}"] = [float(records[i].get("margins", {}).get(k, np.nan)) for i in done]
    shared = same_motion_as(records)
    cols["same_motion_as"] = [shared.get(i, "") for i in done]
    with atomic_path(out / "cases.parquet") as tmp:  # a fresh temporary name, never a link
        pq.write_table(pa.table(cols), tmp)
    return True


def write_cases_csv(out: Path, keys: list[str], cases: list[dict], records: dict[int, dict]) -> None:
    """DIR/cases.csv (rewritten atomically): a row per case, 'pending' until it has run."""
    finding_keys = sorted({k for r in records.values() for k in r.get("findings", {})})
    shared = same_motion_as(records)
    cols = (["case"] + keys + ["status"] + [f"peak_F_{t}_N" for t in TENDONS] + [f"finding_{k}" for k in finding_keys]
            + [f"margin_{k}" for k in finding_keys] + ["same_motion_as", "error"])
    with atomic_path(out / "cases.csv") as tmp, open(tmp, "w", newline="") as f:  # never through a link
        w = csv.writer(f)
        w.writerow(cols)
        for i, c in enumerate(cases):
            r = records.get(i)
            row = [f"case{i:04d}"] + [c.get(k, "") for k in keys]
            if r is None:
                row += ["pending"] + [""] * (len(TENDONS) + 2 * len(finding_keys)) + ["", ""]
            else:
                row += [r["status"]] + [repr(float(r["peaks"][t])) if t in r["peaks"] else "" for t in TENDONS]
                row += [str(r["findings"].get(k, "")) for k in finding_keys]
                row += [repr(float(r["margins"][k])) if k in r.get("margins", {}) else "" for k in finding_keys]
                row += [shared.get(i, ""), r["error"]]
            w.writerow(row)
