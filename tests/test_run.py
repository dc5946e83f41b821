"""`mjfinger run` end to end: files of INTERFACE.md, residuals, and bad input."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from mjfinger import JOINTS, TENDONS
from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics.extensor import ALPHAS
from mjfinger.dynamics.pipeline import run_pipeline

REQUIRED = (["t_s"] + [f"{j}_deg" for j in JOINTS] + [f"tau_{j}_Nm" for j in JOINTS] + [f"F_{t}_N" for t in TENDONS]
            + [f"alpha_{a}" for a in ALPHAS] + ["reaction_MP_N", "reaction_PIP_N", "reaction_DIP_N",
                                               "tip_fx_N", "tip_fy_N", "tip_fz_N", "reserve_max_Nm", "status"])
INTERFACE_KEYS = ["hand.palm_elevation_deg", "hand.gravity_mps2", "load.force_scale", "model.moment_arm_source",
                  "model.K_N_per_m", "model.chi_RB", "model.chi_UB", "model.beta_RB", "model.beta_UB", "solver.reserves"]


def cli(*args, cwd=None):
    p = subprocess.run([sys.executable, "-m", "mjfinger", *args], capture_output=True, text=True, timeout=600, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture(scope="module")
def pinch_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "pinch"
    rc, _, err = cli("run", "pinch", "--out", str(out), "--no-video")
    assert rc == 0, err
    return out


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def test_pinch_files_and_columns(pinch_run):
    from mjfinger.io import frames

    rows = read(pinch_run / "frames.csv")
    # the interface's columns (written out above, independently of the code) are in the
    # schema, and the file is the schema
    assert set(REQUIRED) <= set(frames.COLUMNS)
    assert (pinch_run / "frames.csv").read_text().split("\n", 1)[0] == frames.HEADER
    assert all(r["status"] == "ok" for r in rows)
    s = json.loads((pinch_run / "summary.json").read_text())
    for k in ("experiment", "parameters", "residuals", "solver", "mujoco_version", "mjfinger_version"):
        assert k in s
    for k in INTERFACE_KEYS + [f"model.pcsa_m2.{m}" for m in ("FDS", "LU")] + ["model.alpha_bounds.LE", "model.alpha_prior.UI"]:
        assert {"value", "unit", "source"} <= set(s["parameters"][k]), k
    assert s["solver"]["failed_frames"] == 0 and s["solver"]["frames"] == len(rows)
    for png in ("inputs", "excursions", "tendon_forces", "joint_moments", "alphas", "joint_forces"):
        assert (pinch_run / f"{png}.png").stat().st_size > 10_000
    import mujoco

    mujoco.MjModel.from_xml_path(str(pinch_run / "model.xml"))


def test_pinch_residuals_and_signs(pinch_run):
    rows = read(pinch_run / "frames.csv")
    F = np.array([[float(r[f"F_{t}_N"]) for t in TENDONS] for r in rows])
    tau = np.array([[float(r[f"tau_{j}_Nm"]) for j in JOINTS] for r in rows])
    s = json.loads((pinch_run / "summary.json").read_text())
    assert s["residuals"]["torque_max_Nm"] <= 1e-6 * np.max(np.abs(tau))
    assert s["residuals"]["constraint_max_N"] < 1e-6
    assert np.all(F >= 0.0)  # polished onto the active set: no round-off below a bound
    fz = np.array([float(r["tip_fz_N"]) for r in rows])
    assert fz[-1] == pytest.approx(1.0, abs=0.01)  # static pinch force ~1 N, vertical
    assert np.max(np.abs([float(r["tip_fx_N"]) for r in rows])) == 0.0


def test_rerun_is_byte_identical(pinch_run, tmp_path):
    out = tmp_path / "again"
    rc, _, err = cli("run", "pinch", "--out", str(out), "--no-video")
    assert rc == 0, err
    assert (out / "frames.csv").read_bytes() == (pinch_run / "frames.csv").read_bytes()


def test_existing_folder_needs_force(pinch_run):
    rc, _, err = cli("run", "pinch", "--out", str(pinch_run), "--no-video")
    assert rc == 2 and err.startswith("error:") and "--force" in err


def test_set_changes_parameter_and_is_recorded(tmp_path):
    exp = load_experiment("pinch", {"hand.palm_elevation_deg": "40", "model.moment_arm_source": "analytic"})
    assert exp.params.value("hand.palm_elevation_deg") == 40.0
    assert "--set" in exp.params["hand.palm_elevation_deg"].source


@pytest.mark.parametrize("source", ["analytic", "fixed"])
def test_other_moment_arm_sources_solve(source):
    exp = load_experiment("pinch", {"model.moment_arm_source": source, "trajectory.duration_s": "0.25"})
    res = run_pipeline(exp)
    assert all(s == "ok" for s in res.status)
    assert res.residuals["torque_max_relative"] < 1e-6


HEADER = "t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg"


@pytest.mark.parametrize("content,args,fragment", [
    ("t_s,mp_flex_deg,mp_add_deg,pip_deg\n0,20,0,20\n0.01,20,0,20\n0.02,20,0,20\n", [], "missing column 'dip_deg'"),
    (HEADER + "\n0,20,0,20,20\n0.01,nan,0,20,20\n0.02,20,0,20,20\n", [], "line 3"),
    (HEADER + "\n0,20,0,20,20\n0.01,twenty,0,20,20\n0.02,20,0,20,20\n", [], "'twenty' is not a plain decimal number"),
    (HEADER + "\n0,20,0,20,20\n0.02,20,0,20,20\n0.01,20,0,20,20\n", [], "time must increase"),
    ("", [], "empty file"),
    (HEADER + "\n0,20,0,20,20\n0.01,20,0,20,130\n0.02,20,0,20,20\n", [], "outside the range of motion"),
    (HEADER + "\n0,20,0,20,20\n0.01,20,0,20,20\n0.02,20,0,20,20\n", ["--set", "model.K=3"], "unknown parameter key 'model.K'"),
    (HEADER + "\n0,20,0,20,20\n0.01,20,0,20,20\n0.02,20,0,20,20\n", ["--set", "model.K_N_per_m"], "expected KEY=VALUE"),
    (HEADER + "\n0,20,0,20,20\n0.01,20,0,20,20\n0.02,20,0,20,20\n", ["--set", "solver.reserves=perhaps"], "expected true or false"),
    (HEADER + "\n0,20,0,20,20\n0.01,20,0,20,20\n0.02,20,0,20,20\n", ["--set", "segment.distal.mass=0.004"], "compiled into models/index_finger.xml"),
    (HEADER + "\n0,20,0,20,20\n0.01,20,0,20,20\n0.02,20,0,20,20\n", ["--set", "model.beta_RB=0.9"], "add --set model.moment_arm_source=analytic"),
])
def test_bad_trajectory_input_exits_2_without_results(tmp_path, content, args, fragment):
    f = tmp_path / "t.csv"
    f.write_text(content)
    out = tmp_path / "out"
    rc, _, err = cli("run", str(f), "--out", str(out), "--no-video", *args)
    assert rc == 2, err
    assert err.startswith("error:") and fragment in err and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1
    assert not (out / "frames.csv").exists()
    assert not list(tmp_path.glob(".out.incomplete-*"))


def test_unknown_target():
    rc, _, err = cli("run", "pinchh", "--out", "/tmp/never", "--no-video")
    assert rc == 2 and "not a built-in experiment" in err


def test_infeasible_load_is_reported_and_reserves_say_how_far(tmp_path):
    """A stress cap of 0.2 N/cm^2 cannot hold the pinch: frames are marked, counted,
    and the command fails; with reserves the run completes and says how much was missing."""
    out = tmp_path / "capped"
    sets = ["--set", "solver.max_stress_Pa=2000", "--set", "model.K_N_per_m=0", "--set", "trajectory.duration_s=0.25"]
    rc, _, err = cli("run", "pinch", "--out", str(out), "--no-video", *sets)
    assert rc == 3 and "could not be solved" in err and "solver.reserves=true" in err
    rows = read(out / "frames.csv")
    assert any(r["status"] == "infeasible" for r in rows)
    s = json.loads((out / "summary.json").read_text())
    assert s["solver"]["failed_frames"] == sum(r["status"] != "ok" for r in rows) > 0
    out2 = tmp_path / "reserves"
    rc, _, err = cli("run", "pinch", "--out", str(out2), "--no-video", *sets, "--set", "solver.reserves=true")
    assert rc == 0, err
    rows = read(out2 / "frames.csv")
    assert any(r["status"] == "reserve" and float(r["reserve_max_Nm"]) > 0 for r in rows)


CHUNK_CASES = {
    "plate": ("pinch", {"trajectory.duration_s": "0.3"}),
    "initial_eps_reserves": ("pinch", {"trajectory.duration_s": "0.3", "model.epsilon_reading": "initial",
                                       "solver.reserves": "true"}),
    "finger_frame_force": ("disc", {}),
}


@pytest.mark.parametrize("case", sorted(CHUNK_CASES))
def test_chunked_pipeline_equals_one_pass(case):
    """Streaming in chunks of 97 frames (not a divisor of anything) changes nothing: the
    inverse dynamics are the same numbers, the forces the same optimum, eps 'initial'
    still counts from the run's first frame, prescribed forces stay on their frames."""
    from mjfinger.dynamics.pipeline import iter_pipeline
    from mjfinger.dynamics.run_result import join_chunks

    target, sets = CHUNK_CASES[case]
    exp = load_experiment(target, sets)
    whole = run_pipeline(exp, chunk_frames=10**6)
    chunks = list(iter_pipeline(exp, chunk_frames=97))
    assert len(chunks) == -(-len(whole.status) // 97) > 1
    assert [c.first_frame for c in chunks] == list(range(0, len(whole.status), 97))
    parts = join_chunks(chunks)
    for name in ("tau", "tip_force", "ten_length"):
        np.testing.assert_array_equal(getattr(parts.inverse, name), getattr(whole.inverse, name), err_msg=name)
    np.testing.assert_array_equal(parts.eps, whole.eps)
    assert parts.status == whole.status
    scale = np.nanmax(np.abs(whole.F))
    np.testing.assert_allclose(parts.F, whole.F, rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(parts.reactions, whole.reactions, rtol=0, atol=1e-6 * np.nanmax(whole.reactions))


def test_streamed_run_writes_what_the_joined_run_writes(tmp_path):
    """write_results from chunks (as `mjfinger run` does) and from the run joined in
    memory: the same frames.csv, byte for byte, and the same summary numbers."""
    from mjfinger.dynamics.pipeline import iter_pipeline
    from mjfinger.output.results import write_results

    exp = load_experiment("pinch", {"trajectory.duration_s": "0.3"})
    s1 = write_results(iter_pipeline(exp, chunk_frames=64), tmp_path / "streamed", video=False)
    s2 = write_results(run_pipeline(exp, chunk_frames=64), tmp_path / "joined", video=False)
    assert (tmp_path / "streamed" / "frames.csv").read_bytes() == (tmp_path / "joined" / "frames.csv").read_bytes()
    for key in ("residuals", "peak_forces_N", "passive_moments_max_Nm", "trajectory"):
        assert s1[key] == s2[key], key
    assert s1["solver"]["status_counts"] == s2["solver"]["status_counts"]


def test_failure_mid_stream_leaves_no_results(tmp_path):
    """A chunk that fails after others were written: nothing appears at --out."""
    from mjfinger.dynamics.pipeline import iter_pipeline
    from mjfinger.output.results import write_results

    exp = load_experiment("pinch", {"trajectory.duration_s": "0.3"})

    def broken():
        it = iter_pipeline(exp, chunk_frames=64)
        yield next(it)
        raise RuntimeError("disk gone")

    with pytest.raises(RuntimeError):
        write_results(broken(), tmp_path / "out", video=False)
    assert not (tmp_path / "out").exists()
    assert list(tmp_path.iterdir()) == []


def test_solver_method_osqp_gives_the_same_forces():
    """solver.method = osqp (OSQP on every frame) against the default batched
    active-set solver: the same tendon forces, and summary.json says which ran."""
    from mjfinger.output.results import summary_dict

    sets = {"trajectory.duration_s": "0.3"}
    fast = run_pipeline(load_experiment("pinch", sets))
    slow = run_pipeline(load_experiment("pinch", {**sets, "solver.method": "osqp"}))
    assert slow.status == fast.status == ["ok"] * len(fast.status)
    np.testing.assert_allclose(slow.F, fast.F, rtol=0, atol=1e-5 * np.max(fast.F))
    assert "OSQP on every frame" in summary_dict(slow)["solver"]["method"]
    assert "active-set" in summary_dict(fast)["solver"]["method"]


@pytest.mark.parametrize("method", ["active_set", "osqp"])
def test_reserves_only_where_the_muscles_cannot(method):
    """With reserves on, a frame the muscles can hold keeps the reserve-free answer
    (status ok, zero reserve, the same forces); a frame they cannot gets status
    'reserve' and the reserve that closes the moment equations."""
    free = run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.25"}))
    on = run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.25", "solver.reserves": "true",
                                                "solver.method": method}))
    assert on.status == ["ok"] * len(on.status)
    assert np.max(np.abs(on.reserve)) == 0.0
    np.testing.assert_allclose(on.F, free.F, rtol=0, atol=1e-5 * np.max(free.F))
    capped = run_pipeline(load_experiment("pinch", {"trajectory.duration_s": "0.25", "solver.reserves": "true",
                                                    "solver.method": method, "solver.max_stress_Pa": "2000",
                                                    "model.K_N_per_m": "0"}))
    st = np.array(capped.status)
    assert set(st) == {"ok", "reserve"} and (st == "reserve").sum() > 0
    assert np.all(np.abs(capped.reserve[st == "ok"]) == 0.0)
    assert np.all(np.abs(capped.reserve[st == "reserve"]).max(axis=1) > 1e-6)
    r = np.einsum("tij,ti->tj", capped.W, capped.F) + capped.reserve - capped.inverse.tau
    assert np.max(np.abs(r)) < 1e-6 * np.max(np.abs(capped.inverse.tau))
