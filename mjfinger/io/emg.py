"""Normalised EMG for EMG-informed bounds: `--set load.emg=FILE.csv`.

The file is a CSV (comma, tab or semicolon) whose header is `t_s` and then one column per
muscle, named as in mjfinger.MUSCLES (FDS, FDP, EI, EC, LU, UI, RI), for some or all of
them, in any order; lines starting with '#' are comments. Each row is a time [s]
(strictly increasing) and each listed muscle's EMG normalised to its maximal voluntary
contraction, in [0, 1]. It is interpolated linearly to the trial's frames, whose times
it must cover. A bad file is one error line naming the file, line and column.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from mjfinger import MUSCLES
from mjfinger.core.errors import InputFileError

TIME_SLACK_S = 1e-9  # [s] the EMG's time span may miss the trial's by round-off


def read_emg(path: str | Path, t: np.ndarray) -> np.ndarray:
    """The EMG of `path` at the frame times t [s] (T,): (T, 7) in MUSCLES order, NaN for
    a muscle the file does not list."""
    path = str(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            lines = f.read().splitlines()
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such file (load.emg)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot be read as UTF-8 text ({exc.__class__.__name__}) (load.emg)") from None
    numbered = [(i + 1, line) for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise InputFileError(f"{path}: no header; expected t_s and one column per muscle ({', '.join(MUSCLES)}) (load.emg)")
    head_line, head = numbered[0]
    sep = next((s for s in (",", "\t", ";") if s in head), ",")
    names = [n.strip() for n in next(csv.reader([head], delimiter=sep))]
    if names[0] != "t_s":
        raise InputFileError(f"{path}: line {head_line}, column 1: {names[0]!r}; expected t_s, then muscle columns (load.emg)")
    muscles = names[1:]
    if not muscles:
        raise InputFileError(f"{path}: line {head_line}: no muscle column; expected some of {', '.join(MUSCLES)} (load.emg)")
    for j, name in enumerate(muscles):
        if name not in MUSCLES:
            raise InputFileError(f"{path}: line {head_line}, column {j + 2}: {name!r} is not a muscle; expected one of "
                                 f"{', '.join(MUSCLES)} (load.emg)")
        if muscles.index(name) != j:
            raise InputFileError(f"{path}: line {head_line}, column {j + 2}: {name} appears twice (load.emg)")
    rows = []
    for line_no, line in numbered[1:]:
        cells = [c.strip() for c in next(csv.reader([line], delimiter=sep))]
        if len(cells) != len(names):
            raise InputFileError(f"{path}: line {line_no}: {len(cells)} values; expected {len(names)} "
                                 f"({', '.join(names)}) (load.emg)")
        values = []
        for j, cell in enumerate(cells):
            try:
                v = float(cell)
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                raise InputFileError(f"{path}: line {line_no}, column {j + 1} ({names[j]}): {cell!r}; expected a finite "
                                     "number (load.emg)")
            if j > 0 and not 0.0 <= v <= 1.0:
                raise InputFileError(f"{path}: line {line_no}, column {j + 1} ({names[j]}): {v:g} is outside [0, 1]; "
                                     "expected EMG normalised to the maximal voluntary contraction (load.emg)")
            values.append(v)
        if rows and not values[0] > rows[-1][0][0]:
            raise InputFileError(f"{path}: line {line_no}, column 1 (t_s): {values[0]:g} s does not follow "
                                 f"{rows[-1][0][0]:g} s; expected strictly increasing times (load.emg)")
        rows.append((values, line_no))
    if len(rows) < 2:
        raise InputFileError(f"{path}: {len(rows)} data row(s); expected at least two, spanning the trial (load.emg)")
    data = np.array([r[0] for r in rows])
    t_emg = data[:, 0]
    if t_emg[0] > t[0] + TIME_SLACK_S or t_emg[-1] < t[-1] - TIME_SLACK_S:
        raise InputFileError(f"{path}: column 1 (t_s) spans {t_emg[0]:g}-{t_emg[-1]:g} s; expected it to cover the trial's "
                             f"{t[0]:g}-{t[-1]:g} s (load.emg)")
    out = np.full((len(t), len(MUSCLES)), np.nan)
    for j, name in enumerate(muscles):
        out[:, MUSCLES.index(name)] = np.interp(t, t_emg, data[:, j + 1])
    return out
