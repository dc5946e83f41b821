"""OpenSim storage files (.mot, .sto): a header up to `endheader`, a line of column
labels, then rows of numbers separated by tabs or spaces. One reader for the motions
(mjfinger.io.trajectory.read_mot) and the ExternalLoads data (mjfinger.io.external_loads)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from mjfinger.core.errors import InputFileError


@dataclasses.dataclass(frozen=True)
class Storage:
    """header: the `key=value` lines before endheader, keys lower-cased; labels: the column
    names; labels_line: their line number (1-based); rows: (line number, cells) per data row."""

    path: str
    header: dict[str, str]
    labels: list[str]
    labels_line: int
    rows: list[tuple[int, list[str]]]


def read_storage(path: str | Path) -> Storage:
    """The file's header, labels and rows (cells as text), checked: an endheader line, a
    `time` column, no label twice, every row as long as the labels."""
    path = str(path)
    try:
        with open(path) as f:
            lines = f.read().splitlines()
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot be read as text ({exc.__class__.__name__})") from None
    end = next((i for i, ln in enumerate(lines) if ln.strip().lower() == "endheader"), None)
    if end is None:
        raise InputFileError(f"{path}: no 'endheader' line; expected an OpenSim .mot/.sto file")
    header = {}
    for ln in lines[:end]:
        key, eq, value = ln.partition("=")
        if eq:
            header[key.strip().lower()] = value.strip()
    body = [(i + 1, ln) for i, ln in enumerate(lines) if i > end and ln.strip()]
    if not body:
        raise InputFileError(f"{path}: no column labels after 'endheader'")
    labels_line, labels_text = body[0]
    labels = [x.strip() for x in (labels_text.split("\t") if "\t" in labels_text else labels_text.split())]
    if "time" not in labels:
        raise InputFileError(f"{path}: line {labels_line}: no 'time' column")
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:  # which of the two is meant cannot be told
        raise InputFileError(f"{path}: line {labels_line}: column '{dup[0]}' appears twice")
    rows = []
    for ln_no, text in body[1:]:
        cells = [c.strip() for c in (text.split("\t") if "\t" in text else text.split())]
        if len(cells) != len(labels):
            raise InputFileError(f"{path}: line {ln_no}: {len(cells)} values, expected {len(labels)} (one per column)")
        rows.append((ln_no, cells))
    return Storage(path, header, labels, labels_line, rows)
