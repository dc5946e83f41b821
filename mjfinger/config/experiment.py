"""Reading an experiment: a built-in name, an experiment file (.toml) or a trajectory
(.csv) -> an Experiment (parameters and trajectory), checked.

The later stages live in their own modules (docs/architecture.md): mjfinger.model.readings
(moment-arm readings), mjfinger.dynamics.pipeline (inverse dynamics -> tendon forces ->
reactions), mjfinger.output.results (the results folder).
"""

from __future__ import annotations

import dataclasses
import difflib
from pathlib import Path
from typing import Any

import numpy as np

from mjfinger import TENDONS
from mjfinger.config.effects import LOAD_KEYS, UNREAD, experiment_key_reason, ineffective_reason, is_experiment_key
from mjfinger.config.presets import PRESET_KEY, apply_preset
from mjfinger.core.assets import EXPERIMENTS_DIR
from mjfinger.core.errors import InputFileError, ParameterError, UserError
from mjfinger.core.params import STATUSES, Param, ParameterSet, _coerce, load_defaults, read_toml
from mjfinger.io.emg import read_emg
from mjfinger.io.external_loads import read_external_loads
from mjfinger.io.trajectory import GENERATORS, Trajectory, read_csv, read_mot
from mjfinger.model import moment_arm_data
from mjfinger.model.contact import LOAD_DIRECTIONS
from mjfinger.model.excursion import check_posture, range_of_motion

BUILTIN = {"pinch": "pinch.toml", "pinch-strong": "pinch_strong.toml", "disc": "disc.toml"}
T = {t: i for i, t in enumerate(TENDONS)}


# ----------------------------------------------------------------------------
# Loading an experiment
# ----------------------------------------------------------------------------
@dataclasses.dataclass
class Experiment:
    """What load_experiment returns: the name, the checked parameters and trajectory, and `origin` (the path of the
    experiment or trajectory file read)."""

    name: str
    params: ParameterSet
    trajectory: Trajectory
    origin: str
    inputs: tuple[Path, ...] = ()  # the files read (experiment, its bases, trajectory): a results folder may not hold them
    emg: np.ndarray | None = None  # normalised EMG at the frames (T, 7) in MUSCLES order, NaN where not listed (load.emg)


def _flatten_file(tree: dict, prefix: str, origin: str, out: dict[str, Any]) -> None:
    for k, v in tree.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict) and "value" not in v:
            _flatten_file(v, key, origin, out)
        else:
            out[key] = v


MAX_BASE_DEPTH = 32  # experiment.base files in one chain


def _experiment_entries(path: Path, seen: tuple[Path, ...] = (), read: list[Path] | None = None) -> dict[str, Any]:
    """Dotted key -> value or {value, unit, status, source} table, with `experiment.base`
    inheritance; the files read are appended to `read`."""
    if read is not None:
        read.append(path)
    if path in seen:
        raise InputFileError(f"{path}: experiment.base forms a cycle")
    if len(seen) >= MAX_BASE_DEPTH:
        raise InputFileError(f"{seen[0]}: a chain of more than {MAX_BASE_DEPTH} experiment.base files; flatten it")
    tree = read_toml(path, "experiment file")
    for section in tree:
        if section not in ("experiment", "trajectory", "hand", "load", "model", "solver", "output"):
            raise InputFileError(f"{path}: unknown section [{section}]; expected experiment, trajectory, hand, load, model, "
                                 "solver, output")
    entries: dict[str, Any] = {}
    _flatten_file(tree, "", str(path), entries)
    base = entries.pop("experiment.base", None)
    if base is not None:
        base_name = base["value"] if isinstance(base, dict) else base
        if not isinstance(base_name, str) or not base_name.strip():
            raise InputFileError(f"{path}: experiment.base = {base_name!r}; expected the file name of a base experiment "
                                 "(a string, relative to this file)")
        inherited = _experiment_entries((path.parent / base_name).resolve(), seen + (path,), read)
        for key, v in entries.items():
            if not isinstance(v, dict) and isinstance(inherited.get(key), dict):
                # a plain value for a key the base describes: the base's table, new value
                v = {**inherited[key], "value": v, "source": f"{path} (base: {inherited[key]['source']})"}
            inherited[key] = v
        entries = inherited
    return entries


_ENTRIES_CACHE: dict[Path, tuple[tuple, dict[str, Any], list[Path]]] = {}


def _file_stamp(path: Path) -> tuple:
    try:
        st = path.stat()
    except OSError:
        return (path, None)
    return (path, st.st_mtime_ns, st.st_size, st.st_ino)


def _cached_entries(path: Path, read: list[Path]) -> dict[str, Any]:
    """_experiment_entries, parsed once per process while none of the files it read has
    changed (a sweep's worker loads the same experiment for every case). The dict is the
    cache's own: read it, never change it."""
    hit = _ENTRIES_CACHE.get(path)
    if hit is not None and hit[0] == tuple(_file_stamp(f) for f in hit[2]):
        read.extend(hit[2])
        return hit[1]
    files: list[Path] = []
    entries = _experiment_entries(path, read=files)
    _ENTRIES_CACHE[path] = (tuple(_file_stamp(f) for f in files), entries, list(files))
    read.extend(files)
    return entries


_APPLIED_CACHE: dict[tuple[Path, str], tuple[ParameterSet, dict, ParameterSet]] = {}  # -> (defaults, entries, parameters)


def _applied_entries(defaults: ParameterSet, entries: dict[str, Any], path: Path, origin: str) -> ParameterSet:
    """_apply_entries, once per process for the same defaults and the same entries of a
    file (_cached_entries' own dict, so the same object while the file is unchanged; a
    ParameterSet is immutable: every case of a sweep starts from the same one)."""
    hit = _APPLIED_CACHE.get((path, origin))
    if hit is None or hit[0] is not defaults or hit[1] is not entries:
        hit = _APPLIED_CACHE[(path, origin)] = (defaults, entries, _apply_entries(defaults, entries, origin))
        while len(_APPLIED_CACHE) > 16:
            _APPLIED_CACHE.pop(next(iter(_APPLIED_CACHE)))
    return hit[2]


def _apply_entries(defaults: ParameterSet, entries: dict[str, Any], origin: str) -> ParameterSet:
    params = dict((k, defaults[k]) for k in defaults.keys())
    plain = {}
    for key, v in entries.items():
        if isinstance(v, dict):
            missing = [f for f in ("value", "unit", "status", "source") if f not in v]
            if missing:
                raise InputFileError(f"{origin}: '{key}' needs {', '.join(missing)} (a table {{value, unit, status, source}}) or a plain value")
            if v["status"] not in STATUSES:
                raise InputFileError(f"{origin}: '{key}' has status {v['status']!r}; expected one of {', '.join(STATUSES)}")
            if key in params and params[key].unit != v["unit"]:
                raise InputFileError(f"{origin}: '{key}' is in {v['unit']!r}; mjfinger expects {params[key].unit!r}")
            old = params.get(key)
            unknown = sorted(set(v) - {"value", "unit", "status", "source", "range", "choices", "interval", "new"})
            if unknown:
                raise InputFileError(f"{origin}: '{key}' has the field {unknown[0]!r}; a table holds value, unit, status, "
                                     "source and optionally range, choices, interval (and new = true for a new key)")
            near = (difflib.get_close_matches(key, list(defaults.keys()), n=1, cutoff=0.85)
                    if old is None and not is_experiment_key(key) else [])  # (difflib is slow: only for unknown keys)
            if near and v.get("new") is not True:  # a typo of a parameter must not become a new one unseen
                raise InputFileError(f"{origin}: '{key}' is not a known parameter; did you mean '{near[0]}'? (a new key "
                                     "that close to a parameter needs new = true in its table)")
            value = _coerce(v["value"], old, origin) if old is not None else v["value"]  # the type of the key it sets
            rng = v.get("range")
            params[key] = Param(key=key, value=value, unit=v["unit"], status=v["status"], source=v["source"],
                                range=tuple(rng) if rng else (old.range if old else None),
                                choices=old.choices if old else (tuple(v["choices"]) if "choices" in v else None),
                                domain=old.domain if old else None,
                                interval=old.interval if old else bool(v.get("interval", False)),
                                sweep=old.sweep if old else True)
        elif key in params:
            want = params[key].value
            if isinstance(v, str) and isinstance(want, (bool, int, float, list)):  # TOML has types: "5e2" is text
                kind = ("true or false" if isinstance(want, bool) else "a list of finite numbers" if isinstance(want, list)
                        else "a finite number")
                example = str(want).lower() if isinstance(want, bool) else repr(want)
                raise InputFileError(f"{origin}: '{key}' = {v!r} is a string; expected {kind}, written without quotes (the "
                                     f"default: {key.rsplit('.', 1)[1]} = {example})")
            plain[key] = v
        else:
            raise InputFileError(f"{origin}: '{key}' = {v!r} is not a known parameter; new keys need a table {{value, unit, status, source}}")
    out = ParameterSet(params, defaults.domains)
    for key, v in entries.items():
        if isinstance(v, dict):
            out.check(key, origin)
    return out.with_overrides(plain, origin=origin) if plain else out


def _check_effective(params: ParameterSet, keys, origin: str, trajectory: str = "") -> None:
    """Refuse a key set here that would have no effect in this run (ineffective_reason)."""
    source = params.value("model.moment_arm_source")
    muscles = params.value("model.muscles")
    defaults = load_defaults()
    for key in keys:
        if key not in defaults:
            continue  # an experiment key: _check_experiment_keys (or the unknown-key error) has it
        why = ineffective_reason(key, source, muscles, trajectory, params)
        if why:
            raise UserError(f"{origin}: {key} {why}")


def _check_load_choices(params: ParameterSet, overrides, origin: str) -> None:
    """load.kind and load.direction are words from a list: a wrong one is named before
    any other key is judged by it (a 'laser' kind made load.direction look misplaced)."""
    for key, choices in (("load.kind", tuple(LOAD_KEYS)), ("load.direction", LOAD_DIRECTIONS)):
        if key in params and params.value(key) not in choices:
            where = "--set" if key in overrides else origin
            raise InputFileError(f"{where}: {key} = {params.value(key)!r}; expected one of {', '.join(choices)}")


def _check_there_is_a_load(params: ParameterSet, traj: Trajectory, origin: str) -> None:
    """load.force_scale scales the fingertip load: set in a run without one, it does nothing."""
    kind = params.value("load.kind") if "load.kind" in params else "none"
    if kind == "none" and traj.tip_force is None and traj.external is None:
        raise UserError(f"{origin}: load.force_scale scales the fingertip load, but this run has none (load.kind = none, no "
                        "tip_f*_N columns, no load.external_loads); drop it or give the run a load")


def _check_experiment_keys(entries: dict[str, Any], defaults: ParameterSet, traj: Trajectory, origin: str) -> None:
    """Refuse an experiment file's key (one parameters.toml does not hold) that this
    experiment does not read (mjfinger.config.effects); a key mjfinger reads nowhere may
    be kept as a record only with new = true in its table (the explicit opt-in)."""
    # the file's own kinds: its keys must be read by them (a --set load.kind=none that drops
    # a file's fixture is the user's choice of this run, not a key of the file gone idle)
    value = lambda k: (entries[k]["value"] if isinstance(entries[k], dict) else entries[k]) if k in entries else None
    kind, load = value("trajectory.kind"), value("load.kind")
    for key, v in entries.items():
        if key in defaults:
            continue
        why = experiment_key_reason(key, kind, load, prescribed_force=traj.tip_force is not None)
        if why is None:
            continue
        if why == UNREAD and isinstance(v, dict) and v.get("new") is True:
            continue  # a record the user opted into: carried into summary.json's parameters, read by nothing
        raise InputFileError(f"{origin}: '{key}' {why}" + ("; keep it as a record only with new = true in a table "
                                                         "{value, unit, status, source, new = true}"
                                                         if why == UNREAD else ""))


def load_experiment(target: str, overrides: dict[str, str] | None = None) -> Experiment:
    """TARGET: a built-in name, an experiment file (.toml) or a trajectory file (.csv)."""
    defaults = load_defaults()
    overrides = overrides or {}
    entries: dict = {}  # the experiment file's settings (none for a trajectory file)
    if target in BUILTIN or target.endswith(".toml"):
        path = (EXPERIMENTS_DIR / BUILTIN[target]) if target in BUILTIN else Path(target)
        origin = str(path)
        inputs: list[Path] = []
        entries = _cached_entries(path.resolve(), inputs)
        base = _applied_entries(defaults, entries, path.resolve(), origin)
        params = apply_preset(base.with_overrides(overrides), set(overrides) | set(entries),
                              "--set" if PRESET_KEY in overrides else origin)
        _check_effective(params, [k for k in entries if k in defaults], origin)
        _check_effective(params, overrides, "--set")
        params.check_all(origin)  # every value in its physical domain, before anything is built
        base.learn_checks(params)  # (the next case from this file checks only what it sets)
        _check_load_choices(params, overrides, origin)
        kind = params.value("trajectory.kind") if "trajectory.kind" in params else None
        if kind in GENERATORS:
            traj = GENERATORS[kind](params)
        elif kind == "csv":
            file_value = params.value("trajectory.file")
            if not isinstance(file_value, str) or not file_value:
                raise InputFileError(f"{origin}: trajectory.file = {file_value!r}; expected the trajectory's file name (text)")
            csv_path = Path(file_value)
            if not csv_path.is_absolute():
                csv_path = path.parent / csv_path
            traj = read_csv(csv_path, rom_rad=range_of_motion(params))
            inputs.append(csv_path)
        else:
            raise InputFileError(f"{origin}: trajectory.kind = {kind!r}; expected one of {', '.join(list(GENERATORS) + ['csv'])}")
        _check_experiment_keys(entries, defaults, traj, origin)
        name = params.value("experiment.name") if "experiment.name" in params else path.stem
    elif target.endswith((".csv", ".mot", ".sto")):
        params = apply_preset(defaults.with_overrides(overrides), set(overrides))
        _check_effective(params, overrides, "--set", "csv" if target.endswith(".csv") else "mot")
        params.check_all(target)
        if target.endswith(".csv"):
            traj = read_csv(target, rom_rad=range_of_motion(params))
        else:  # OpenSim motion / storage
            traj = read_mot(target, rom_rad=range_of_motion(params), column_map=params.value("trajectory.column_map"))
        origin, name = target, Path(target).stem
        inputs = [Path(target)]
        loads_file = params.value("load.external_loads")
        if loads_file:  # an OpenSim user's fingertip force (only with a .mot/.sto: mjfinger.config.effects)
            force, files = read_external_loads(loads_file, traj.t)
            traj = dataclasses.replace(traj, external=force, note=traj.note + f"; fingertip load {force.name!r} from "
                                       f"{loads_file} (force in {force.force_frame}, point in {force.point_frame})")
            inputs += files
    else:
        raise UserError(f"run: target {target!r} is not a built-in experiment ({', '.join(BUILTIN)}), a .toml experiment file, "
                        "a .csv trajectory or an OpenSim .mot/.sto motion")

    # a file's scale left idle by the user's --set load.kind=none is the user's choice of this run
    if "load.force_scale" in overrides or ("load.force_scale" in entries and "load.kind" not in overrides):
        _check_there_is_a_load(params, traj, "--set" if "load.force_scale" in overrides else origin)
    params = moment_arm_data.apply(params, set(overrides) | set(entries))  # measured / evidence coefficients as overrides
    check_posture(traj.q, params, what=origin)
    emg = _emg_of(params, traj, Path(origin).parent if "load.emg" in entries and "load.emg" not in overrides else None, inputs)
    return Experiment(name=name, params=params, trajectory=traj, origin=origin, inputs=tuple(inputs), emg=emg)


def _emg_of(params: ParameterSet, traj: Trajectory, folder: Path | None, inputs: list[Path]) -> np.ndarray | None:
    """The run's normalised EMG at its frames (load.emg; mjfinger.io.emg), or None. A
    relative path set in an experiment file is relative to that file's folder (`folder`)."""
    name = params.value("load.emg")
    if not name:
        return None
    tol = params.value("solver.emg_tolerance")
    if not 0.0 < tol <= 1.0:
        raise ParameterError(f"solver.emg_tolerance = {tol:g}: expected a tolerance on the activation in (0, 1]")
    path = Path(name)
    if folder is not None and not path.is_absolute():
        path = folder / path
    emg = read_emg(path, traj.t)
    inputs.append(path)
    return emg


# the parameter groups a later stage rebuilds from a run: the model's numbers, the excursion
# coefficients as the run applied them (model.moment_arm_data's included) and the hand's
# size and pose, which scale the analytic arms (mjfinger.model.scaling)
RUN_PARAMETER_GROUPS = ("model.", "excursion.", "hand.")


def run_parameters(summary: dict, origin: str = "summary.json") -> ParameterSet:
    """The model parameters a run used (summary.json "parameters", the RUN_PARAMETER_GROUPS
    keys) over the defaults: what a later stage (replay, export) needs to rebuild the run's
    model numbers and moment arms."""
    defaults = load_defaults()
    return defaults.with_overrides({k: v["value"] for k, v in summary["parameters"].items()
                                    if k.startswith(RUN_PARAMETER_GROUPS) and k in defaults}, origin=origin)
