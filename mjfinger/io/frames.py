"""frames.csv: the one definition of its columns, its number format and its reader.

Written by mjfinger.output.results, read by plots, findings, replay, render and the tests.
"""

from __future__ import annotations

import csv
import itertools
import math
import warnings
from pathlib import Path

import numpy as np

from mjfinger import JOINTS, MUSCLES, TENDONS
from mjfinger.core.errors import InputFileError
from mjfinger.core.status import FrameStatus
from mjfinger.io.outdir import read_json

ALPHA_NAMES = ("LU", "UI", "LE")


def frame_columns() -> list[str]:
    """The columns of frames.csv, in order (docs/interface.md)."""
    cols = ["t_s"] + [f"{j}_deg" for j in JOINTS] + [f"tau_{j}_Nm" for j in JOINTS]
    cols += [f"F_{t}_N" for t in TENDONS] + [f"alpha_{a}" for a in ALPHA_NAMES]
    cols += [f"reaction_{r}_N" for r in ("MP", "PIP", "DIP")] + ["tip_fx_N", "tip_fy_N", "tip_fz_N"]
    cols += ["reserve_max_Nm", "status"]
    cols += [f"E_{t}_mm" for t in TENDONS] + ["eps_RB_mm", "eps_UB_mm", "penetration_mm"]
    cols += [f"a_{m}" for m in MUSCLES]  # activation: F / F_max (PCSA x specific tension), or the Hill activation
    cols += ["capability_N", "capability_share"]  # with output.capability (else nan)
    cols += [f"u_{m}" for m in MUSCLES]  # excitation, with model.muscles = hill (else nan)
    return cols


COLUMNS = tuple(frame_columns())
HEADER = ",".join(COLUMNS)
TEXT_COLUMNS = ("status",)
# columns added after mjfinger 0.1.0's first runs: a frames.csv without them reads as nan
OPTIONAL_COLUMNS = tuple(f"u_{m}" for m in MUSCLES)


def format_row(values: list[float]) -> str:
    """Values joined by commas, each the shortest text that reads back as the same double
    ('nan' for a non-finite one): the replay integrates these numbers open loop through
    unstable phases, where 9 digits would seed the drift."""
    return ",".join("0" if v == 0.0 else repr(v) if v - v == 0.0 else "nan" for v in values)


def write_rows(f, head: list[list[float]], status: list[str], tail: list[list[float]]) -> None:
    """Append rows to an open frames.csv: the numbers before `status`, the status word,
    the numbers after it (COLUMNS order)."""
    f.writelines(f"{format_row(h)},{st},{format_row(t)}\n" for h, st, t in zip(head, status, tail))


def rows_text(res) -> str:
    """The frames.csv rows of a RunResult (or a chunk of one) as text, as write_rows writes them."""
    head, status, tail = table_of(res)
    return "".join(f"{format_row(h)},{st},{format_row(t)}\n" for h, st, t in zip(head.tolist(), status, tail.tolist()))


def table_of(res) -> tuple[np.ndarray, list[str], np.ndarray]:
    """The frames.csv content of a RunResult (mjfinger.dynamics.pipeline): the numbers before
    `status` (T, n), the status words (T,), the numbers after it (T, m), in COLUMNS
    order. The one mapping from results to columns: the writer and `frames_of` use it."""
    k = res.kin
    res_max = np.max(np.abs(res.reserve), axis=1)
    res_max[~np.all(np.isfinite(res.reserve), axis=1)] = np.nan
    head = np.column_stack([k.t, np.degrees(k.q), res.inverse.tau, res.F, res.alpha, res.reactions,
                            res.inverse.tip_force, res_max])
    act = res.activation if res.activation is not None else np.full((len(k.t), len(MUSCLES)), np.nan)
    cap = res.capability if res.capability is not None else np.full((len(k.t), 2), np.nan)
    exc = res.excitation if res.excitation is not None else np.full((len(k.t), len(MUSCLES)), np.nan)
    tail = np.column_stack([res.E * 1e3, res.eps * 1e3, np.maximum(res.inverse.penetration, 0.0) * 1e3, act, cap, exc])
    return head, [str(s) for s in res.status], tail


def frames_of(res) -> dict[str, np.ndarray]:
    """The columns of frames.csv for a RunResult, in memory (what read_frames gives)."""
    head, status, tail = table_of(res)
    i = COLUMNS.index("status")
    out = {c: head[:, j] for j, c in enumerate(COLUMNS[:i])}
    out["status"] = np.array(status, dtype=str)
    out.update({c: tail[:, j] for j, c in enumerate(COLUMNS[i + 1:])})
    return out


def count_frames(path: Path) -> int:
    """Number of frame rows of a frames.csv (streamed, not loaded)."""
    with open(path, "rb") as f:
        return max(sum(1 for _ in f) - 1, 0)


def read_frames(path: Path, *, stride: int = 1) -> dict[str, np.ndarray]:
    """Columns of a frames.csv as arrays (every `stride`-th frame): float64 for the
    numbers, str for the status. Parsed line by line into numbers, so memory is
    8 bytes per cell, not a text row per frame. A file that is not a complete
    frames.csv (missing columns, a short or garbled row, an unknown status) raises
    InputFileError naming the line."""
    path = Path(path)
    try:
        f = open(path, newline="")
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None
    with f:
        try:
            header = next(csv.reader([f.readline()]), [])
        except (UnicodeDecodeError, csv.Error):
            raise InputFileError(f"{path}: not a frames.csv written by `mjfinger run` (unreadable header)") from None
        missing = [c for c in COLUMNS if c not in header and c not in OPTIONAL_COLUMNS]
        if missing:
            raise InputFileError(f"{path} line 1: not a frames.csv written by `mjfinger run`; missing column {missing[0]!r}")
        text_cols = [i for i, h in enumerate(header) if h in TEXT_COLUMNS]
        num_cols = [i for i in range(len(header)) if i not in text_cols]
        texts: list[list[str]] = []
        n_cells = len(header)

        def rows():  # the text cells are kept aside as the numbers are parsed
            for k, ln in enumerate(itertools.islice(f, 0, None, stride)):
                cells = ln.rstrip("\r\n").split(",")
                line_no = 2 + k * stride
                if len(cells) != n_cells:
                    raise InputFileError(f"{path} line {line_no}: {len(cells)} cells, expected {n_cells} "
                                         "(a truncated or edited frames.csv)")
                for i in text_cols:
                    if cells[i] not in FrameStatus.__members__.values():
                        raise InputFileError(f"{path} line {line_no}: status {cells[i]!r} is not one of "
                                             f"{', '.join(s.value for s in FrameStatus)}")
                texts.append([cells[i] for i in text_cols])
                yield ln

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # an empty run: no rows
            try:
                nums = np.loadtxt(rows(), delimiter=",", usecols=num_cols, ndmin=2, dtype=float)
            except (ValueError, UnicodeDecodeError) as exc:
                raise InputFileError(f"{path}: a cell is not a number ({str(exc).splitlines()[0][:120]})") from None
    out: dict[str, np.ndarray] = {}
    for j, i in enumerate(num_cols):
        out[header[i]] = nums[:, j] if len(nums) else np.zeros(0)
    for j, i in enumerate(text_cols):
        out[header[i]] = np.array([r[j] for r in texts], dtype=str)
    for c in OPTIONAL_COLUMNS:
        if c not in out:
            out[c] = np.full(len(nums), np.nan)
    return {h: out[h] for h in (*header, *(c for c in OPTIONAL_COLUMNS if c not in header))}


def column_block(fr: dict[str, np.ndarray], kind: str) -> np.ndarray:
    """frames.csv columns as one array (T, n): kind 'q_deg' (the joint angles [deg], JOINTS
    order), 'F' (tendon forces [N], TENDONS order), 'tip' (fingertip force [N], x y z),
    'u' and 'a' (muscle excitations and activations, MUSCLES order). The one mapping from
    column names to the arrays the stages compute with. 'tau': the joint moments [N m]."""
    names = {"q_deg": [f"{j}_deg" for j in JOINTS], "F": [f"F_{t}_N" for t in TENDONS],
             "tip": ["tip_fx_N", "tip_fy_N", "tip_fz_N"], "tau": [f"tau_{j}_Nm" for j in JOINTS],
             "u": [f"u_{m}" for m in MUSCLES],
             "a": [f"a_{m}" for m in MUSCLES]}[kind]
    return np.stack([fr[c] for c in names], axis=1)


REPORT_DIGITS = 4
"""Significant digits of the numbers a report prints (capability --json, capability.json):
the model's parameters are known to two or three, so more digits would be noise."""


def significant(obj, digits: int = REPORT_DIGITS):
    """obj (nested dicts and lists) with every float rounded to `digits` significant
    digits (41.699999999999996 -> 41.7); other values as they are."""
    if isinstance(obj, float):
        return float(f"{obj:.{digits}g}") if math.isfinite(obj) else obj
    if isinstance(obj, dict):
        return {k: significant(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [significant(v, digits) for v in obj]
    return obj


def check_run_folder(run_dir: Path, command: str, files: tuple[str, ...] = ("frames.csv", "summary.json")) -> Path:
    """run_dir as a Path, or InputFileError naming the first of `files` it lacks (the one
    "expected a folder written by `mjfinger run`" of replay, render and export)."""
    run_dir = Path(run_dir)
    for f in files:
        if not (run_dir / f).exists():
            raise InputFileError(f"{command}: {run_dir / f} not found; expected a folder written by `mjfinger run`")
    return run_dir


def read_run_frames(run_dir: Path, command: str, *, stride: int = 1) -> dict[str, np.ndarray]:
    """A run folder's frames.csv for `command` (replay, render, export), validated as a
    run writes it: at least 3 frames, time stamps finite, increasing and uniform (a run's
    frames are its model's time steps). Raises InputFileError naming the file and line."""
    path = Path(run_dir) / "frames.csv"
    if path.is_symlink():
        raise InputFileError(f"{command}: {path}: is a symbolic link; expected the file `mjfinger run` wrote")
    check_run_folder(run_dir, command, ("frames.csv",))
    fr = read_frames(path, stride=stride)
    t = fr["t_s"]
    if len(t) < 3:
        raise InputFileError(f"{command}: {path} has {len(t)} frames; need at least 3 (a run writes one per time step)")
    summary = Path(run_dir) / "summary.json"
    if summary.exists():  # whole rows cut off the end (or added) leave a well-formed file, not the run's
        expected, n = summary_frames(read_json(summary, "summary.json"), summary), count_frames(path)
        if n != expected:
            raise InputFileError(f"{path}: {n} rows, summary.json says {expected} frames; the run folder is damaged "
                                 "(rerun mjfinger run)")
    dt = np.diff(t)
    bad = np.nonzero(~np.isfinite(t[1:]) | ~np.isclose(dt, np.median(dt), rtol=1e-6, atol=1e-12))[0]
    if not np.isfinite(t[0]) or len(bad):
        k = 0 if not np.isfinite(t[0]) else int(bad[0]) + 1
        raise InputFileError(f"{command}: {path} line {2 + k * stride}: t_s = {t[k]!r} breaks the uniform time steps of a "
                             "run (an edited frames.csv); rerun `mjfinger run`")
    return fr


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def summary_frames(summary: dict, path: Path) -> int:
    """summary.json's trajectory.frames (the frame count of the run), or InputFileError."""
    n = summary.get("trajectory", {}).get("frames") if isinstance(summary.get("trajectory"), dict) else None
    if not isinstance(n, int) or isinstance(n, bool) or n < 0:
        raise InputFileError(f"{path}: trajectory.frames = {n!r}; expected the run's frame count (a whole number "
                             ">= 0); the run folder is damaged (rerun mjfinger run)")
    return n


def summary_problem(summary) -> str | None:
    """Why a run's summary.json lacks what a batch reads back from it, or None: the frame
    counts (trajectory.frames, solver.failed_frames), a number for every tendon in
    peak_forces_N and mean_forces_N (finite when every frame was solved; a failed frame's
    forces are nan) and inverse_dynamics.motion_digest (text)."""
    if not isinstance(summary, dict):
        return "summary.json is not a JSON object"
    try:
        n = summary_frames(summary, Path("summary.json"))
    except InputFileError:
        return f"summary.json trajectory.frames = {summary.get('trajectory', {})!r:.60}, not a frame count"
    solver = summary.get("solver")
    failed = solver.get("failed_frames") if isinstance(solver, dict) else None
    if not isinstance(failed, int) or isinstance(failed, bool) or not 0 <= failed <= n:
        return f"summary.json solver.failed_frames = {failed!r:.40}, not a count of frames from 0 to {n}"
    for key in ("peak_forces_N", "mean_forces_N"):
        forces = summary.get(key)
        if not isinstance(forces, dict):
            return f"summary.json {key} is {'missing' if forces is None else 'not a table of tendon forces'}"
        for t in TENDONS:
            v = forces.get(t)
            if t not in forces:
                return f"summary.json {key}.{t} is missing"
            if not _is_number(v) or (not failed and not math.isfinite(v)):
                return f"summary.json {key}.{t} = {v!r:.40} is not a finite number"
    motion = summary.get("inverse_dynamics")
    if not isinstance(motion, dict) or not isinstance(motion.get("motion_digest"), str):
        return "summary.json inverse_dynamics.motion_digest is missing"
    return None


def frames_csv_problem(path: Path, frames: int) -> str | None:
    """Why `path` is not the complete frames.csv of a run of `frames` frames (absent, a
    link, another header, rows missing or added), or None. Counts the rows, parses none."""
    if path.is_symlink() or not path.is_file():
        return f"{path.name} {'is a symbolic link' if path.is_symlink() else 'is missing'}"
    try:
        with open(path, "rb") as f:
            header = f.readline().rstrip(b"\r\n").decode("utf-8", "replace").split(",")
            rows = sum(1 for _ in f)
    except OSError as exc:
        return f"{path.name} cannot be read ({exc.strerror})"
    missing = [c for c in COLUMNS if c not in header and c not in OPTIONAL_COLUMNS]
    if missing:
        return f"{path.name} has no column {missing[0]}"
    if rows != frames:
        return f"{path.name} has {rows} rows, summary.json says {frames} frames"
    return None
