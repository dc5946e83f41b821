"""Trajectories: reading and checking CSV files, derivatives, built-in motions.

Kinematics in, SI inside: t [s], q [rad] (T, 4) in ``JOINTS`` order, and an optional
prescribed fingertip force [N] (T, 3) in the world frame.

Derivatives are the ones MuJoCo's semi-implicit Euler integrator reproduces: with
a uniform frame interval h,

    v_k = (q_k - q_{k-1}) / h,     a_k = (q_{k+1} - 2 q_k + q_{k-1}) / h^2,

so that one Euler step from (q_k, v_k) with acceleration a_k (v_{k+1} = v_k + h a_k,
q_{k+1} = q_k + h v_{k+1}) lands exactly on q_{k+1}. Inverse dynamics at
(q_k, v_k, a_k) and a forward replay with timestep h then agree frame by frame
(mjfinger.dynamics.replay). The ends use linear extrapolation (q_{-1} = 2 q_0 - q_1,
q_T = 2 q_{T-1} - q_{T-2}), i.e. zero acceleration in the first and last frame.
Non-uniform time stamps are resampled onto a uniform grid (cubic spline, frame
interval = the median input interval unless given) and the run says so.
"""

from __future__ import annotations

import csv
import dataclasses
import difflib
import math
from pathlib import Path

import numpy as np

from mjfinger import JOINTS
from mjfinger.core.errors import InputFileError
from mjfinger.core.params import load_defaults, plain_float
from mjfinger.io.storage import read_storage

ANGLE_COLUMNS = tuple(f"{j}_deg" for j in JOINTS)
FORCE_COLUMNS = ("tip_fx_N", "tip_fy_N", "tip_fz_N")


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """t [s] (T,), q [rad] (T, 4), tip_force [N] (T, 3) world frame or None,
    phases: list of (name, t_start, t_end) [s] for plots; note: how it was made;
    warnings: things the user should know (printed by the CLI); external: the fingertip
    load of an OpenSim ExternalLoads file (load.external_loads), force and point in their
    own frames, or None."""

    t: np.ndarray
    q: np.ndarray
    tip_force: np.ndarray | None = None
    phases: tuple[tuple[str, float, float], ...] = ()
    note: str = ""
    warnings: tuple[str, ...] = ()
    external: object | None = None  # an OpenSim ExternalForce at these frames (mjfinger.io.external_loads), or None

    @property
    def dt(self) -> float:
        """The frame interval [s], t[1] - t[0]."""
        return float(self.t[1] - self.t[0])

    def __len__(self) -> int:
        return len(self.t)


@dataclasses.dataclass(frozen=True)
class Kinematics:
    """q [rad], v [rad/s], a [rad/s^2], each (T, 4); h: frame interval [s]."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    h: float


def euler_consistent_derivatives(traj: Trajectory, start: int = 0, stop: int | None = None) -> Kinematics:
    """Velocities and accelerations that MuJoCo's Euler integrator reproduces (module
    doc), for frames start..stop-1 (default all): the same numbers for a chunk as for
    the whole trajectory, so a run can be processed chunk by chunk."""
    q = traj.q
    n = len(q)
    if n < 3:
        raise InputFileError(f"{traj.note or 'trajectory'}: needs at least 3 frames, got {n}")
    stop = n if stop is None else stop
    if not 0 <= start < stop <= n:
        raise ValueError(f"frames {start}..{stop} outside 0..{n}")
    h = traj.dt
    if not np.allclose(np.diff(traj.t[max(start - 1, 0) : stop + 1]), h, rtol=1e-6, atol=1e-12):
        raise ValueError("euler_consistent_derivatives needs uniform time stamps (resample first)")
    # the frames and one neighbour each side; past the ends, the linear extrapolation
    before = 2 * q[0] - q[1] if start == 0 else q[start - 1]
    after = 2 * q[-1] - q[-2] if stop == n else q[stop]
    qe = np.vstack([before, q[start:stop], after])
    v = (qe[1:-1] - qe[:-2]) / h
    a = (qe[2:] - 2 * qe[1:-1] + qe[:-2]) / (h * h)
    return Kinematics(traj.t[start:stop].copy(), q[start:stop].copy(), v, a, h)


MAX_FRAMES = 2_000_000
"""Largest trajectory [frames]: 2,000 s at 1 kHz; its frames.csv is ~1.4 GB. Longer
trials are split by the user (a typo in a time column must not fill a disk)."""
MAX_RESAMPLE_GROWTH = 20.0
"""Largest ratio of resampled frames to rows given: a gap of many median steps would
otherwise be filled with invented frames (50 rows with a 100 s gap -> 1e8 frames)."""


def check_frame_count(n: int, what: str) -> None:
    """Refuse a trajectory of more than MAX_FRAMES frames, before it is built."""
    if n > MAX_FRAMES:
        raise InputFileError(f"{what}: {n:,} frames, more than the {MAX_FRAMES:,} mjfinger accepts in one run; "
                             "use a longer frame interval or split the trial")


def resample_uniform(t: np.ndarray, values: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Cubic-spline resampling of values (T, k) onto t0, t0 + dt, ... <= t_end."""
    n = int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
    tu = t[0] + dt * np.arange(n)
    from scipy.interpolate import CubicSpline  # (a second of start-up, for the rare non-uniform file)

    return tu, CubicSpline(t, values, axis=0)(tu)


def _num(text: str, path: str, row: int, col: str) -> float:
    v = plain_float(text)
    if v is None:
        hint = ""
        if "," in text and text.replace(",", ".", 1).replace("-", "", 1).replace(".", "", 1).isdigit():
            hint = " (a decimal comma: write decimal points, e.g. 0.5)"
        raise InputFileError(f"{path}: line {row}, column '{col}': {text!r} is not a plain decimal number{hint}")
    if not math.isfinite(v):
        raise InputFileError(f"{path}: line {row}, column '{col}': {text!r} is not a finite number")
    return v


def read_csv(path: str | Path, *, rom_rad: dict[str, tuple[float, float]], dt: float | None = None) -> Trajectory:
    """Read and check a trajectory file (docs/interface.md). Row numbers in
    messages are line numbers of the file (the header is line 1 unless comments precede it).

    rom_rad: range of motion per joint [rad]; every angle must lie inside it.
    dt: frame interval for resampling non-uniform files [s] (default: median interval).
    """
    path = str(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:  # a UTF-8 byte-order mark (Excel) is dropped
            lines = f.read().splitlines()
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot be read as UTF-8 text ({exc.__class__.__name__}); save it as UTF-8 "
                             "CSV") from None
    numbered = [(i + 1, line) for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if numbered and numbered[0][1].startswith(("\ufeff", "\ufffe")):
        raise InputFileError(f"{path}: line {numbered[0][0]}: a second byte-order mark or a UTF-16 file; save it as "
                             "UTF-8 CSV")
    return _trajectory_from_rows(numbered, path, rom_rad=rom_rad, dt=dt, delimiter=_delimiter(numbered, path))


def _delimiter(numbered: list[tuple[int, str]], path: str) -> str:
    """The column separator of a CSV trajectory, told from its header: a comma, else a tab
    or a semicolon (spreadsheets write both); a header with none of them and more than
    one name (spaces) is an error naming it."""
    if not numbered:
        return ","
    line, header = numbered[0]
    for sep in (",", "\t", ";"):
        if sep in header:
            return sep
    if len(header.split()) > 1:
        raise InputFileError(f"{path}: line {line}: columns separated by spaces; expected commas (or tabs or "
                             "semicolons) between t_s, " + ", ".join(ANGLE_COLUMNS))
    return ","


def read_mot(path: str | Path, *, rom_rad: dict[str, tuple[float, float]], column_map: str = "",
             dt: float | None = None) -> Trajectory:
    """An OpenSim motion or storage file (.mot, .sto: inverse kinematics output) as a
    trajectory. The header (up to `endheader`) may say inDegrees=yes|no; the table is
    tab- or space-separated with a `time` column. Coordinates are found by mjfinger's
    joint names (mp_flex, mp_add, pip, dip) unless column_map says otherwise:
    "mp_flex=MCP2_flex,mp_add=-MCP2_abd,..." (a leading '-' negates the column, e.g. an
    abduction-positive coordinate for mjfinger's adduction-positive mp_add). The rows
    then pass every check of read_csv (time, range of motion, resampling bounds)."""
    path = str(path)
    st = read_storage(path)
    if "nrows" in st.header:  # a file cut short (or grown) after its header was written
        n = st.header["nrows"]
        if not n.isdigit() or int(n) != len(st.rows):
            raise InputFileError(f"{path}: the header says nRows={n} but the file holds {len(st.rows)} data rows; "
                                 "expected as many rows as nRows (a truncated or edited file)")
    in_degrees = True
    if "indegrees" in st.header:
        value = st.header["indegrees"]
        if value.lower() not in ("yes", "no"):
            raise InputFileError(f"{path}: inDegrees={value!r}; expected yes or no")
        in_degrees = value.lower() == "yes"
    labels, labels_line = st.labels, st.labels_line
    mapping = {j: (j, 1.0) for j in JOINTS}
    for item in filter(None, (x.strip() for x in column_map.split(","))):
        joint, eq, col = item.partition("=")
        joint, col = joint.strip(), col.strip()
        if not eq or joint not in JOINTS or not col:
            raise InputFileError(f"trajectory.column_map {column_map!r}: expected joint=column pairs with joints "
                                 f"{', '.join(JOINTS)}, e.g. mp_add=-MCP2_abd")
        sign = -1.0 if col.startswith("-") else 1.0
        mapping[joint] = (col.lstrip("-"), sign)
    for joint, (col, _) in mapping.items():
        if col not in labels:
            raise InputFileError(f"{path}: line {labels_line}: no column {col!r} for {joint}; columns: "
                                 f"{', '.join(labels[:12])}{'...' if len(labels) > 12 else ''} (map them with "
                                 "--set trajectory.column_map=joint=column,...)")
    idx = {c: labels.index(c) for c in labels}
    rows = [(labels_line, "t_s," + ",".join(ANGLE_COLUMNS))]
    for ln_no, cells in st.rows:
        out = [cells[idx["time"]]]
        for joint in JOINTS:
            col, sign = mapping[joint]
            v = _num(cells[idx[col]], path, ln_no, col)
            out.append(repr(sign * (v if in_degrees else math.degrees(v))))
        rows.append((ln_no, ",".join(out)))
    return _trajectory_from_rows(rows, path, rom_rad=rom_rad, dt=dt)


def _cells(text: str, delimiter: str, path: str, line: int) -> list[str]:
    """One CSV line's cells, stripped; a cell over the csv module's field limit (131,072
    characters) is an error naming the line."""
    try:
        return [c.strip() for c in next(csv.reader([text], delimiter=delimiter))]
    except csv.Error as exc:
        raise InputFileError(f"{path}: line {line}: not a CSV row ({exc}); a cell holds at most "
                             f"{csv.field_size_limit():,} characters") from None


def _trajectory_from_rows(numbered: list[tuple[int, str]], path: str, *, rom_rad, dt,
                          delimiter: str = ",") -> Trajectory:
    """The checks and conversion of a trajectory table: (line number, CSV text) rows,
    the first the header (read_csv, read_mot), cells separated by `delimiter`."""
    if not numbered:
        raise InputFileError(f"{path}: empty file; expected a header row with t_s and {', '.join(ANGLE_COLUMNS)}")
    header_line, header_text = numbered[0]
    header = _cells(header_text, delimiter, path, header_line)
    known = ("t_s",) + ANGLE_COLUMNS + FORCE_COLUMNS
    for h in header:  # a near miss would be ignored, and its data with it (tip_fx_n: a run with no load)
        near = [k for k in known if k.lower() == h.lower()] or difflib.get_close_matches(h, known, n=1, cutoff=0.85)
        if h not in known and near and not h.endswith(("_rad", "_ms")):  # those two have their own hints below
            raise InputFileError(f"{path}: line {header_line}: column {h!r} is not {near[0]!r} (column names are exact, "
                                 "case included); rename it - as it is, it would be ignored")
    ignored = [h for h in header if h not in known]
    missing = [c for c in ("t_s",) + ANGLE_COLUMNS if c not in header]
    if missing:
        hint = ""
        if any(h.endswith("_rad") and h.replace("_rad", "_deg") in ANGLE_COLUMNS for h in header):
            hint = " (angles must be in degrees, columns named <joint>_deg)"
        elif "t_ms" in header:
            hint = " (time must be in seconds, column t_s)"
        raise InputFileError(f"{path}: line {header_line}: missing column '{missing[0]}'; required: t_s, {', '.join(ANGLE_COLUMNS)}{hint}")
    dup = {h for h in header if header.count(h) > 1}
    if dup:
        raise InputFileError(f"{path}: line {header_line}: column '{sorted(dup)[0]}' appears twice")
    force_present = [c for c in FORCE_COLUMNS if c in header]
    if force_present and len(force_present) != 3:
        absent = [c for c in FORCE_COLUMNS if c not in header]
        raise InputFileError(f"{path}: line {header_line}: has {force_present[0]} but not {absent[0]}; give all of {', '.join(FORCE_COLUMNS)} or none")
    col = {h: i for i, h in enumerate(header)}
    rows = []
    for lineno, text in numbered[1:]:
        cells = _cells(text, delimiter, path, lineno)
        if len(cells) != len(header):
            raise InputFileError(f"{path}: line {lineno}: {len(cells)} values, expected {len(header)} (one per header column)")
        rows.append((lineno, cells))
    if len(rows) < 3:
        raise InputFileError(f"{path}: {len(rows)} data rows; need at least 3 frames")
    t = np.array([_num(c[col["t_s"]], path, ln, "t_s") for ln, c in rows])
    q_deg = np.array([[_num(c[col[a]], path, ln, a) for a in ANGLE_COLUMNS] for ln, c in rows])
    force = np.array([[_num(c[col[a]], path, ln, a) for a in FORCE_COLUMNS] for ln, c in rows]) if force_present else None
    dts = np.diff(t)
    bad = np.nonzero(dts <= 0)[0]
    if len(bad):
        i = bad[0]
        raise InputFileError(f"{path}: line {rows[i + 1][0]}: t_s = {t[i + 1]:g} s is not after the previous {t[i]:g} s; time must increase strictly")
    if t[-1] - t[0] > 120 and np.median(dts) >= 0.5:
        raise InputFileError(f"{path}: column 't_s' spans {t[-1] - t[0]:g} s with a median step of {np.median(dts):g} s; "
                             "it looks like milliseconds - give seconds")
    lo, hi = _dt_domain()
    step = float(np.median(dts))
    # a trial in milliseconds (0.5 "s" a frame), or one frame a second; times written in
    # decimal differ from the bound in the last bits (0.1 s steps read as 0.10000000000000003)
    if not lo * (1 - 1e-9) <= step <= hi * (1 + 1e-9):
        raise InputFileError(f"{path}: column 't_s': the median frame interval is {step:g} s, outside the domain of "
                             f"trajectory.dt_s [{lo:g}, {hi:g}] s" + ("; it looks like milliseconds - give seconds"
                                                                     if 1e-4 <= step / 1e3 <= hi else ""))
    if force is not None:
        f_max = tip_force_max()
        norm = np.hypot(np.hypot(force[:, 0], force[:, 1]), force[:, 2])  # no overflow at 1e300 N
        if np.any(norm > f_max):
            i = int(np.argmax(norm > f_max))
            raise InputFileError(f"{path}: line {rows[i][0]}: a prescribed tip force of {norm[i]:g} N, outside the "
                                 f"physical domain [0, {f_max:g}] N of a fingertip force (load.target_force_N)")
    for k, joint in enumerate(JOINTS):
        lo, hi = (math.degrees(v) for v in rom_rad[joint])
        out = np.nonzero((q_deg[:, k] < lo - 1e-9) | (q_deg[:, k] > hi + 1e-9))[0]
        if len(out):
            i = out[0]
            raise InputFileError(f"{path}: line {rows[i][0]}, column '{ANGLE_COLUMNS[k]}': {q_deg[i, k]:g} deg is outside the range of motion [{lo:g}, {hi:g}] deg")
    shown = [c if c.strip() == c and c else f"{c!r} (unnamed: a trailing or doubled separator?)" for c in ignored]
    warnings = [f"{path}: column(s) {', '.join(shown)} not read (only t_s, the <joint>_deg and the tip_f*_N "
                "columns are)"] if ignored else []
    span = np.max(np.abs(q_deg))
    if span < math.pi and 0 < np.ptp(q_deg) < 2.0:
        warnings.append(f"{path}: all angles lie within +-{span:.3g} deg and move less than 2 deg; "
                        "if they are radians, convert them to degrees")
    check_frame_count(len(t), str(path))
    note = f"{path}: {len(t)} frames"
    q = np.radians(q_deg)
    if not np.allclose(dts, dts[0], rtol=1e-6, atol=1e-9):
        h = float(dt if dt is not None else np.median(dts))
        n_new = int(math.floor((t[-1] - t[0]) / h + 1e-9)) + 1
        if n_new > MAX_RESAMPLE_GROWTH * len(t):
            i = int(np.argmax(dts))
            raise InputFileError(f"{path}: line {rows[i + 1][0]}: a gap of {dts[i]:g} s after t_s = {t[i]:g} s; resampling "
                                 f"{len(t)} rows at the median step {h:g} s would invent {n_new:,} frames (more than "
                                 f"{MAX_RESAMPLE_GROWTH:g}x the rows); fill the gap or split the file")
        check_frame_count(n_new, str(path))
        values = np.hstack([q, force]) if force is not None else q
        t, values = resample_uniform(t, values, h)
        q = values[:, :4]
        force = values[:, 4:] if force is not None else None
        note += f", non-uniform time stamps resampled to a uniform {h * 1e3:g} ms grid (cubic spline, {len(t)} frames)"
    return Trajectory(t=t, q=q, tip_force=force, note=note, warnings=tuple(warnings))


def _dt_domain() -> tuple[float, float]:
    """The physical domain of a frame interval [s] (trajectory.dt_s, parameters.toml)."""
    return load_defaults().domain_of("trajectory.dt_s")


def tip_force_max() -> float:
    """The largest fingertip force a trajectory may prescribe [N] (load.target_force_N's domain)."""
    return load_defaults().domain_of("load.target_force_N")[1]


def minimum_jerk(t: np.ndarray, t0: float, t1: float, x0: float, x1: float) -> np.ndarray:
    """Minimum-jerk transition from x0 at t0 to x1 at t1 (single-peaked velocity)."""
    s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    return x0 + (x1 - x0) * (10 * s**3 - 15 * s**4 + 6 * s**5)


# ----------------------------------------------------------------------------
# Built-in motions (the paper's experiments; every number is a parameter)
# ----------------------------------------------------------------------------
def _ramp_posture(t: np.ndarray, q0: np.ndarray, q1: np.ndarray, t0: float, t1: float) -> np.ndarray:
    return np.stack([minimum_jerk(t, t0, t1, a, b) for a, b in zip(q0, q1)], axis=1)


def _time_grid(dt: float, duration: float, move_start: float, move_end: float) -> np.ndarray:
    """0, dt, ... duration [s]; the movement must lie inside it and last a frame or more."""
    if not 0 <= move_start < move_end <= duration:
        raise InputFileError(f"trajectory: expected 0 <= move_start_s ({move_start:g}) < move_end_s ({move_end:g}) "
                             f"<= duration_s ({duration:g})")
    if move_end - move_start < 2 * dt:
        raise InputFileError(f"trajectory: the movement ({move_end - move_start:g} s) is shorter than two frames of dt_s = {dt:g} s")
    n = int(round(duration / dt)) + 1
    check_frame_count(n, f"trajectory: duration_s = {duration:g} s at dt_s = {dt:g} s")
    return dt * np.arange(n)


def pinch_trajectory(p) -> Trajectory:
    """Rapid pinch after Cole & Abbs (1986) as the paper used it: from ~20 deg at every
    joint, MP and PIP flex with single-peaked (minimum-jerk) velocity profiles while
    the DIP is held, then the posture is held. The load comes from the fixture.
    p: ParameterSet with the trajectory.* keys of experiments/pinch.toml."""
    dt = p.si("trajectory.dt_s")
    T_end = p.si("trajectory.duration_s")
    t0, t1 = p.si("trajectory.move_start_s"), p.si("trajectory.move_end_s")
    q0 = np.array([p.si("trajectory.start_deg.mp_flex"), p.si("trajectory.mp_add_deg"),
                   p.si("trajectory.start_deg.pip"), p.si("trajectory.dip_deg")])
    q1 = np.array([p.si("trajectory.end_deg.mp_flex"), p.si("trajectory.mp_add_deg"),
                   p.si("trajectory.end_deg.pip"), p.si("trajectory.dip_deg")])
    t = _time_grid(dt, T_end, t0, t1)
    return Trajectory(t=t, q=_ramp_posture(t, q0, q1, t0, t1), note="built-in rapid pinch (minimum-jerk MP and PIP flexion, DIP held)")


def disc_trajectory(p) -> Trajectory:
    """Hypothetical disc rotation: MP ab/adduction through the disc's rotation while MP
    flexes slightly and PIP/DIP extend slightly (minimum jerk). The load is prescribed
    in the distal phalanx's frame, so it rotates with the finger (mjfinger.config.experiment)."""
    dt = p.si("trajectory.dt_s")
    T_end = p.si("trajectory.duration_s")
    t0, t1 = p.si("trajectory.move_start_s"), p.si("trajectory.move_end_s")
    q0 = np.array([p.si(f"trajectory.start_deg.{j}") for j in JOINTS])
    q1 = np.array([p.si(f"trajectory.end_deg.{j}") for j in JOINTS])
    t = _time_grid(dt, T_end, t0, t1)
    return Trajectory(t=t, q=_ramp_posture(t, q0, q1, t0, t1), note="built-in disc rotation (minimum-jerk)")


GENERATORS = {"pinch": pinch_trajectory, "disc": disc_trajectory}
