"""An OpenSim ExternalLoads file (.xml) with its data file (.mot/.sto) as the fingertip
load of a run: `mjfinger run TRIAL.mot --set load.external_loads=FILE.xml`.

What is read: the file's one ExternalForce, applied to the body `distal` (the
distal phalanx: the body names of mjfinger's own .osim export), its force and point
expressed in `ground` or `distal`, their columns `<identifier>x`, `<identifier>y`,
`<identifier>z` in the data file, in newtons and metres (OpenSim's S.I. units). A
torque_identifier is refused (a free moment on the fingertip is not a load mjfinger
represents). The data are interpolated linearly onto the trial's frames, which must lie
within the data's time span. OpenSim's ground is mjfinger's world frame (z up, the hand
at the palm elevation hand.palm_elevation_deg), as in the export; `distal` is the
distal phalanx's body frame, turned into the world frame at each frame's posture by
mjfinger.model.contact.external_load_in_world.
"""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from mjfinger.core.errors import InputFileError
from mjfinger.io.storage import read_storage
from mjfinger.io.trajectory import tip_force_max

FRAMES = ("ground", "distal")
TIME_TOL_S = 1e-9  # a trial frame this far outside the data's time span still counts as inside
MAX_POINT_M = 1.0  # a fingertip load's point lies within a metre of the world origin (the hand): else not metres


@dataclasses.dataclass(frozen=True)
class ExternalForce:
    """One force: name; force [N] and point [m] (T, 3) at the trial's frames, each in its
    frame ('ground' or 'distal')."""

    name: str
    force: np.ndarray
    point: np.ndarray
    force_frame: str
    point_frame: str


def _text(el: ET.Element, tag: str, path: str, where: str, default: str | None = None) -> str:
    child = el.find(tag)
    if child is None or child.text is None or not child.text.strip():
        if default is not None:
            return default
        raise InputFileError(f"{path}: {where}: no <{tag}>; expected one")
    return child.text.strip()


def read_external_loads(path: str | Path, t: np.ndarray) -> tuple[ExternalForce, list[Path]]:
    """The file's force at the trial's times t [s] (T,), and the files read (the .xml and
    its data file). Raises InputFileError naming the file, element or line."""
    xml_path = Path(path)
    where = str(xml_path)
    try:
        root = ET.parse(xml_path).getroot()
    except FileNotFoundError:
        raise InputFileError(f"{where}: no such file (load.external_loads)") from None
    except (ET.ParseError, OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{where}: not an XML file ({exc})") from None
    loads = root if root.tag == "ExternalLoads" else root.find("ExternalLoads")
    if loads is None:
        raise InputFileError(f"{where}: no <ExternalLoads> element; expected an OpenSim ExternalLoads file")
    datafile = _text(loads, "datafile", where, "<ExternalLoads>")
    data_path = Path(datafile) if Path(datafile).is_absolute() else xml_path.parent / datafile
    forces_el = loads.findall("./objects/ExternalForce")
    if len(forces_el) != 1:
        raise InputFileError(f"{where}: {len(forces_el)} <ExternalForce> elements in <ExternalLoads><objects>; expected "
                             "one, the fingertip force")
    st = read_storage(data_path)
    col = {c: i for i, c in enumerate(st.labels)}
    time = _column(st, col, "time")
    if np.any(np.diff(time) <= 0):
        i = int(np.argmax(np.diff(time) <= 0)) + 1
        raise InputFileError(f"{data_path}: line {st.rows[i][0]}: time {time[i]:g} s is not after the previous "
                             f"{time[i - 1]:g} s; time must increase strictly")
    outside = np.nonzero((t < time[0] - TIME_TOL_S) | (t > time[-1] + TIME_TOL_S))[0]
    if len(outside):
        k = outside[0]
        raise InputFileError(f"{data_path}: the load data span {time[0]:g}-{time[-1]:g} s, but the trial has a frame at "
                             f"t = {t[k]:g} s; give load data over the whole trial")
    el = forces_el[0]
    name = el.get("name") or "(unnamed)"
    here = f"ExternalForce {name!r}"
    body = _text(el, "applied_to_body", where, here)
    if body != "distal":
        raise InputFileError(f"{where}: {here}: applied_to_body = {body!r}; mjfinger loads the fingertip: expected "
                             "'distal' (the distal phalanx, as in mjfinger's .osim export)")
    frames = []
    for tag in ("force_expressed_in_body", "point_expressed_in_body"):
        frame = _text(el, tag, where, here, "ground")
        if frame not in FRAMES:
            raise InputFileError(f"{where}: {here}: {tag} = {frame!r}; expected one of {', '.join(FRAMES)}")
        frames.append(frame)
    torque = el.find("torque_identifier")
    if torque is not None and torque.text and torque.text.strip():
        raise InputFileError(f"{where}: {here}: torque_identifier {torque.text.strip()!r}: a free moment on the "
                             "fingertip is not a load mjfinger applies; give a force and its point")
    series = {}
    for what in ("force", "point"):
        ident = _text(el, f"{what}_identifier", where, here)
        series[what] = np.column_stack([np.interp(t, time, _column(st, col, ident + ax)) for ax in "xyz"])
    magnitude = np.linalg.norm(series["force"], axis=1)
    f_max = tip_force_max()
    if np.any(magnitude > f_max):
        k = int(np.argmax(magnitude > f_max))
        raise InputFileError(f"{data_path}: {here}: a force of {magnitude[k]:g} N at t = {t[k]:g} s, outside the "
                             f"physical domain [0, {f_max:g}] N of a fingertip force (load.target_force_N)")
    if np.any(np.linalg.norm(series["point"], axis=1) > MAX_POINT_M):
        raise InputFileError(f"{data_path}: {here}: a point more than {MAX_POINT_M:g} m from the origin; expected "
                             "metres (OpenSim's S.I. units)")
    return ExternalForce(name, series["force"], series["point"], *frames), [xml_path, data_path]


def _column(st, col: dict[str, int], name: str) -> np.ndarray:
    """A column of the storage as numbers; a missing column or a non-number names its line."""
    if name not in col:
        raise InputFileError(f"{st.path}: line {st.labels_line}: no column {name!r} (the ExternalForce identifiers name "
                             f"the columns <identifier>x, y, z); columns: {', '.join(st.labels[:12])}")
    out = np.empty(len(st.rows))
    for k, (line, cells) in enumerate(st.rows):
        try:
            v = float(cells[col[name]])
        except ValueError:
            raise InputFileError(f"{st.path}: line {line}, column {name!r}: {cells[col[name]]!r} is not a number") from None
        if not math.isfinite(v):
            raise InputFileError(f"{st.path}: line {line}, column {name!r}: {v} is not a finite number")
        out[k] = v
    if len(out) < 2:
        raise InputFileError(f"{st.path}: {len(out)} data rows; need at least 2 to interpolate")
    return out
