"""Hypothesis fuzzing of every reader a user's text reaches: experiment and sweep TOML,
`--set`, trajectory CSV (with gaps and time stamps) and frames.csv given to replay.
The property is the same everywhere: the reader returns something that passes its
own checks, or raises a UserError naming the file or option - never another exception."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mjfinger.core.errors import UserError
from mjfinger.core.params import load_defaults

PARAMS = load_defaults()
KEYS = sorted(PARAMS.keys())
NUMERIC = [k for k in KEYS if isinstance(PARAMS.value(k), float)]
SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

# values as a user might type them: numbers of every size, words, lists, TOML fragments
typed = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.text(alphabet="[]{},.=\"'-+e0123456789 abcnatrufl", max_size=24),
    st.lists(st.floats(-10, 10), max_size=3).map(lambda v: "[" + ",".join(map(repr, v)) + "]"),
    st.sampled_from(["true", "false", "nan", "inf", "-inf", "1e300", "-0", "[1.0, 0.0]", "[[[[1]]]]", "mujoco", ""]),
)


@SETTINGS
@given(key=st.sampled_from(KEYS + ["model.K", "", "x.y.z", "load.target_force_N"]), value=typed)
def test_set_is_applied_in_its_domain_or_refused(key, value):
    try:
        p = PARAMS.with_overrides({key: value})
    except UserError as exc:
        assert "--set" in str(exc)
        return
    v = p.value(key)
    if isinstance(v, float):
        lo, hi = p.domain_of(key)
        assert math.isfinite(v) and lo <= v <= hi
    if p[key].choices:
        assert v in p[key].choices


toml_line = st.one_of(
    st.builds(lambda k, v: f"{k.split('.')[-1]} = {v}", st.sampled_from(NUMERIC + KEYS), typed),
    st.sampled_from(["[model]", "[load]", "[trajectory]", "[hand]", "[solver]", "[experiment]", "[nonsense]",
                     'base = "pinch.toml"', 'base = "nope.toml"', "kind = 'pinch'", "kind = 'csv'",
                     "file = '/dev/null'", "[model.pcsa_m2]", "[trajectory.start_deg]", "x = {value = 1}",
                     "K_N_per_m = { value = 1e9, unit = \"N/m\", status = \"estimate\", source = \"fuzz\" }"]),
    st.text(max_size=30),
)


@SETTINGS
@given(lines=st.lists(toml_line, max_size=8))
def test_experiment_files_load_or_name_the_file(tmp_path_factory, lines):
    from mjfinger.config.experiment import load_experiment

    d = tmp_path_factory.mktemp("exp")
    (d / "pinch.toml").write_text(PINCH_TOML)
    f = d / "e.toml"
    f.write_text("[experiment]\nbase = \"pinch.toml\"\n" + "\n".join(lines) + "\n")
    try:
        exp = load_experiment(str(f))
    except UserError as exc:
        assert str(f) in str(exc) or "--set" in str(exc) or "trajectory" in str(exc) or str(d) in str(exc), str(exc)
        return
    exp.params.check_all()  # whatever loaded is inside its domains
    assert np.all(np.isfinite(exp.trajectory.q))


@SETTINGS
@given(lines=st.lists(toml_line, max_size=6), grid=st.lists(typed, min_size=1, max_size=3))
def test_sweep_files_plan_or_name_the_file(tmp_path_factory, lines, grid):
    from mjfinger.core.params import parse_toml
    from mjfinger.study.batch import plan_cases

    text = '[sweep]\ntarget = "pinch"\nmode = "grid"\n[grid]\n"load.force_scale" = [' + ",".join(grid) + "]\n" + "\n".join(lines)
    try:
        sweep = parse_toml(text, "s.toml", "sweep file")
        plan_cases(sweep, "s.toml")
    except UserError as exc:
        assert "s.toml" in str(exc) or "--set" in str(exc), str(exc)


csv_cell = st.one_of(st.floats(-1e3, 1e3).map(lambda v: f"{v:.6g}"), st.just("nan"), st.just(""), st.text(max_size=4))


@SETTINGS
@given(steps=st.lists(st.floats(1e-4, 5.0), min_size=2, max_size=30), angles=st.floats(0, 40),
       poison=st.one_of(st.none(), st.tuples(st.integers(0, 29), st.integers(0, 4), csv_cell)))
def test_trajectory_csv_with_gaps_reads_or_names_the_line(tmp_path_factory, steps, angles, poison):
    from mjfinger.io.trajectory import MAX_FRAMES, read_csv
    from mjfinger.model.excursion import range_of_motion

    t = np.concatenate([[0.0], np.cumsum(steps)])
    rows = [[f"{ti:.9g}", f"{angles:.6g}", "0", f"{angles:.6g}", "10"] for ti in t]
    if poison is not None:
        r, c, v = poison
        rows[r % len(rows)][c] = v
    f = tmp_path_factory.mktemp("csv") / "t.csv"
    f.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n" + "\n".join(",".join(r) for r in rows) + "\n")
    try:
        tr = read_csv(f, rom_rad=range_of_motion(PARAMS))
    except UserError as exc:
        assert str(exc).startswith(str(f))
        return
    assert len(tr) <= MAX_FRAMES and len(tr) <= 20 * len(rows) + 1
    assert np.all(np.isfinite(tr.q)) and np.all(np.diff(tr.t) > 0)


@SETTINGS
@given(cut=st.floats(0, 1), mutate=st.one_of(st.none(), st.tuples(st.integers(0, 2000), st.sampled_from(
    [b",", b"\n", b"x", b"nan", b"\xff", b"", b"-"]))))
def test_frames_reader_on_damaged_files(tmp_path_factory, cut, mutate):
    from mjfinger.io.frames import read_frames

    src = FRAMES_CSV
    data = src[: max(1, int(len(src) * cut))] if cut < 1 else src
    if mutate is not None:
        pos, b = mutate
        pos = pos % max(1, len(data))
        data = data[:pos] + b + data[pos + 1:]
    f = tmp_path_factory.mktemp("fr") / "frames.csv"
    f.write_bytes(data)
    try:
        fr = read_frames(f)
    except UserError as exc:
        assert str(f) in str(exc)
        return
    assert all(len(v) == len(fr["t_s"]) for v in fr.values())


def _frames_csv() -> bytes:

    from mjfinger.config.experiment import load_experiment
    from mjfinger.dynamics.pipeline import run_pipeline
    from mjfinger.io.frames import HEADER
    from mjfinger.output.results import write_frame_rows

    res = run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.12", "trajectory.move_end_s": "0.1",
                                                 "trajectory.dt_s": "0.01"}))
    buf = io.StringIO()
    buf.write(HEADER + "\n")
    write_frame_rows(res, buf)
    return buf.getvalue().encode()


PINCH_TOML = (Path(__file__).parent.parent / "experiments" / "pinch.toml").read_text()
FRAMES_CSV = _frames_csv()
