"""Trajectory files and derivatives."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mjfinger.core.errors import InputFileError
from mjfinger.core.params import load_defaults
from mjfinger.io.trajectory import Trajectory, euler_consistent_derivatives, minimum_jerk, read_csv
from mjfinger.model.excursion import range_of_motion

ROM = range_of_motion(load_defaults())
HEADER = "t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg"


def write(tmp_path, text, name="traj.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def good_rows(n=20, dt=0.01):
    return "\n".join(f"{i * dt:.4f},{20 + i},0,{20 + 2 * i},20" for i in range(n))


def test_reads_degrees_and_seconds(tmp_path):
    p = write(tmp_path, "# a comment\n" + HEADER + "\n" + good_rows())
    tr = read_csv(p, rom_rad=ROM)
    assert len(tr) == 20 and tr.dt == pytest.approx(0.01)
    assert tr.q[3, 0] == pytest.approx(math.radians(23))
    assert tr.tip_force is None


def test_non_uniform_time_is_resampled_and_said(tmp_path):
    t = np.round(np.cumsum(np.r_[0, np.random.default_rng(0).uniform(0.004, 0.012, 40)]), 6)
    rows = "\n".join(f"{ti:.6f},{20 + 30 * ti},0,{20 + 40 * ti},20" for ti in t)
    tr = read_csv(write(tmp_path, HEADER + "\n" + rows), rom_rad=ROM)
    assert np.allclose(np.diff(tr.t), tr.dt)
    assert "resampled" in tr.note
    # linear input stays linear under the cubic spline
    np.testing.assert_allclose(np.degrees(tr.q[:, 0]), 20 + 30 * tr.t, atol=1e-9)


@pytest.mark.parametrize("text,fragment", [
    ("", "empty file"),
    ("t_s,mp_flex_deg,mp_add_deg,pip_deg\n0,1,0,1\n", "missing column 'dip_deg'"),
    ("t_s,mp_flex_rad,mp_add_deg,pip_deg,dip_deg\n0,1,0,1,1\n", "angles must be in degrees"),
    ("t_ms,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n0,1,0,1,1\n", "time must be in seconds"),
    (HEADER + "\n0,20,0,20,20\n0.01,abc,0,20,20\n0.02,20,0,20,20\n", "line 3, column 'mp_flex_deg': 'abc' is not a plain decimal number"),
    (HEADER + "\n0,20,0,20,20\n0.01,nan,0,20,20\n0.02,20,0,20,20\n", "line 3, column 'mp_flex_deg': 'nan' is not a finite number"),
    (HEADER + "\n0,20,0,20,20\n0.02,20,0,20,20\n0.01,20,0,20,20\n", "line 4: t_s = 0.01 s is not after the previous 0.02 s"),
    (HEADER + "\n0,20,0,20,20\n0.01,20,0,20,20\n0.01,20,0,20,20\n", "is not after the previous"),
    (HEADER + "\n0,20,0,20,20\n0.01,20,0,150,20\n0.02,20,0,20,20\n", "line 3, column 'pip_deg': 150 deg is outside the range of motion [0, 100]"),
    (HEADER + "\n0,20,0,20,20\n0.01,20,0,20\n", "line 3: 4 values, expected 5"),
    (HEADER + "\n0,20,0,20,20\n", "need at least 3 frames"),
    (HEADER + ",tip_fx_N\n0,20,0,20,20,1\n", "give all of tip_fx_N, tip_fy_N, tip_fz_N or none"),
    (HEADER + "\n" + "\n".join(f"{i},20,0,20,20" for i in range(0, 3000, 10)), "looks like milliseconds"),
])
def test_bad_files_name_the_line_and_column(tmp_path, text, fragment):
    with pytest.raises(InputFileError, match=None) as exc:
        read_csv(write(tmp_path, text), rom_rad=ROM)
    assert fragment in str(exc.value), str(exc.value)
    assert "traj.csv" in str(exc.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputFileError, match="no such file"):
        read_csv(tmp_path / "nope.csv", rom_rad=ROM)


def test_radian_values_get_a_warning(tmp_path):
    rows = "\n".join(f"{i * 0.01:.2f},{0.3 + 0.01 * i},0,{0.4 + 0.01 * i},0.35" for i in range(10))
    tr = read_csv(write(tmp_path, HEADER + "\n" + rows), rom_rad=ROM)
    assert tr.warnings and "radians" in tr.warnings[0]


@settings(max_examples=50, deadline=None)
@given(st.integers(3, 60), st.floats(1e-4, 1e-2), st.integers(0, 10_000))
def test_euler_step_reproduces_the_next_frame(n, h, seed):
    """One semi-implicit Euler step from (q_k, v_k) with a_k lands on q_{k+1}."""
    rng = np.random.default_rng(seed)
    q = np.cumsum(rng.normal(0, 0.01, (n, 4)), axis=0)
    kin = euler_consistent_derivatives(Trajectory(t=h * np.arange(n), q=q))
    v_next = kin.v[:-1] + h * kin.a[:-1]
    np.testing.assert_allclose(kin.q[:-1] + h * v_next, kin.q[1:], rtol=0, atol=1e-12)
    np.testing.assert_allclose(v_next, kin.v[1:], rtol=0, atol=1e-8 / h)


def test_minimum_jerk_is_single_peaked():
    t = np.linspace(0, 1, 1001)
    x = minimum_jerk(t, 0.2, 0.8, 0.0, 1.0)
    v = np.gradient(x, t)
    peak = np.argmax(v)
    assert np.all(np.diff(v[: peak + 1]) >= -1e-12) and np.all(np.diff(v[peak:]) <= 1e-12)
    assert x[0] == 0 and x[-1] == 1


def test_derivatives_of_a_chunk_are_those_of_the_whole():
    """Chunk by chunk (as iter_pipeline takes them) the derivatives are bit for bit
    those of the whole trajectory, ends included."""
    from mjfinger.io.trajectory import Trajectory, euler_consistent_derivatives

    rng = np.random.default_rng(2)
    t = 0.0005 * np.arange(50)
    q = np.cumsum(rng.normal(0, 0.01, (50, 4)), axis=0)
    traj = Trajectory(t=t, q=q)
    whole = euler_consistent_derivatives(traj)
    for a, b in [(0, 7), (7, 31), (31, 50), (0, 50), (49, 50)]:
        part = euler_consistent_derivatives(traj, a, b)
        for name in ("t", "q", "v", "a"):
            np.testing.assert_array_equal(getattr(part, name), getattr(whole, name)[a:b], err_msg=f"{name} {a}:{b}")
    with pytest.raises(ValueError):
        euler_consistent_derivatives(traj, 10, 10)


def _mot(path, in_degrees: bool, rows, labels="time\tmp_flex\tmp_add\tpip\tdip"):
    head = f"Coordinates\nversion=1\nnRows={len(rows)}\nnColumns=5\ninDegrees={'yes' if in_degrees else 'no'}\nendheader\n"
    path.write_text(head + labels + "\n" + "\n".join("\t".join(repr(v) for v in r) for r in rows) + "\n")
    return path


def test_opensim_motion_in_degrees_or_radians_reads_the_same(tmp_path):
    """An OpenSim .mot/.sto: inDegrees honoured, columns found by name or a map, a '-'
    in the map negating a coordinate (abduction-positive files for mjfinger's adduction)."""
    import math

    from mjfinger.io.trajectory import read_mot

    deg = [[0.01 * k, 20 + k, -5.0 + k, 30 + k, 10.0] for k in range(5)]
    rad = [[r[0], *[math.radians(v) for v in r[1:]]] for r in deg]
    rom = range_of_motion(load_defaults())
    a = read_mot(_mot(tmp_path / "a.mot", True, deg), rom_rad=rom)
    b = read_mot(_mot(tmp_path / "b.sto", False, rad), rom_rad=rom)
    np.testing.assert_allclose(a.q, b.q, rtol=1e-12)
    np.testing.assert_allclose(np.degrees(a.q[:, 1]), [r[2] for r in deg])
    flipped = [[r[0], r[1], -r[2], r[3], r[4]] for r in deg]
    c = read_mot(_mot(tmp_path / "c.mot", True, flipped, "time\tMCP_flex\tMCP_abd\tPIP\tDIP"), rom_rad=rom,
                 column_map="mp_flex=MCP_flex,mp_add=-MCP_abd,pip=PIP,dip=DIP")
    np.testing.assert_allclose(c.q, a.q, rtol=1e-12)


def test_bad_opensim_files_name_the_problem(tmp_path):
    from mjfinger.io.trajectory import read_mot

    rom = range_of_motion(load_defaults())
    (tmp_path / "x.mot").write_text("time\tmp_flex\n0\t1\n")
    with pytest.raises(InputFileError, match="no 'endheader'"):
        read_mot(tmp_path / "x.mot", rom_rad=rom)
    f = _mot(tmp_path / "y.mot", True, [[0.0, 20, 0, 20, 20]] * 3, "time\tMCP\tmp_add\tpip\tdip")
    with pytest.raises(InputFileError, match="no column 'mp_flex' for mp_flex"):
        read_mot(f, rom_rad=rom)
    with pytest.raises(InputFileError, match="expected joint=column pairs"):
        read_mot(f, rom_rad=rom, column_map="wrist=MCP")
    g = _mot(tmp_path / "z.mot", True, [[0.0, 20, 0, 20, 20], [0.01, 200, 0, 20, 20], [0.02, 20, 0, 20, 20]])
    with pytest.raises(InputFileError, match="outside the range of motion"):
        read_mot(g, rom_rad=rom)


@pytest.mark.parametrize("sep", [",", ";", "\t"])
def test_spreadsheet_separators_and_a_byte_order_mark_read_the_same(tmp_path, sep):
    """Semicolons and tabs (spreadsheet exports) and a UTF-8 byte-order mark (Excel)
    give the same trajectory as the plain comma file."""
    rows = [(0.001 * k, 20.0 + k, 0.0, 30.0, 10.0) for k in range(10)]
    hdr = ["t_s", "mp_flex_deg", "mp_add_deg", "pip_deg", "dip_deg"]
    text = sep.join(hdr) + "\n" + "".join(sep.join(f"{v:g}" for v in r) + "\n" for r in rows)
    plain = tmp_path / "plain.csv"
    plain.write_text(text.replace(sep, ","))
    other = tmp_path / "other.csv"
    other.write_bytes(b"\xef\xbb\xbf" + text.encode())
    a, b = read_csv(plain, rom_rad=ROM), read_csv(other, rom_rad=ROM)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.t, b.t)


@pytest.mark.parametrize("text, fragment", [
    ("t_s;mp_flex_deg;mp_add_deg;pip_deg;dip_deg\n0,0;20;0;30;10\n0,1;20;0;30;10\n0,2;20;0;30;10\n", "decimal comma"),
    ("t_s mp_flex_deg mp_add_deg pip_deg dip_deg\n0 20 0 30 10\n", "separated by spaces"),
])
def test_spreadsheet_mistakes_are_named(tmp_path, text, fragment):
    p = tmp_path / "x.csv"
    p.write_text(text)
    with pytest.raises(InputFileError, match=fragment):
        read_csv(p, rom_rad=ROM)


def test_a_utf16_file_is_named(tmp_path):
    p = tmp_path / "x.csv"
    p.write_bytes("t_s,mp_flex_deg\n".encode("utf-16"))
    with pytest.raises(InputFileError, match="UTF"):
        read_csv(p, rom_rad=ROM)


@pytest.mark.parametrize("dt,digits", [(0.1, 1), (1e-5, 5)])
def test_a_frame_interval_at_the_domain_bound_is_accepted(tmp_path, dt, digits):
    """0.1 s steps written as 0.0, 0.1, 0.2, ... differ from 0.1 in the last bits: they were
    refused as 'outside [1e-05, 0.1] s; it looks like milliseconds'."""
    rows = "\n".join(f"{k * dt:.{digits}f},{20 + 0.01 * k:.4f},0,{20 + 0.01 * k:.4f},20" for k in range(40))
    tr = read_csv(write(tmp_path, HEADER + "\n" + rows), rom_rad=ROM)
    assert len(tr.t) >= 40 and abs(float(np.median(np.diff(tr.t))) - dt) < 1e-9 * dt + 1e-15
