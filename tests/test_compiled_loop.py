"""The inverse-dynamics frame loop in C (mjfinger.dynamics.compiled) against the Python
loop it replaces: the same MuJoCo calls in the same order, so every array must be equal
bit for bit (np.array_equal, no tolerance), for each kind of load and with the joint
reactions' paths and accelerations; and the paths' unit pulls it sums against the
vectorised Python reduction (ReactionSolver._unit_pulls) of the same paths."""

import os
import subprocess
import sys

import numpy as np
import pytest

from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics import compiled, pipeline
from mjfinger.dynamics.inverse import record_motion
from mjfinger.dynamics.reactions import ReactionSolver
from mjfinger.io.trajectory import euler_consistent_derivatives

needs_c = pytest.mark.skipif(compiled.loop_status() != "compiled",
                             reason=f"the compiled loop is not available here: {compiled.loop_status()}")


def _setup(target, overrides):
    exp = load_experiment(target, {"trajectory.duration_s": "0.25", **overrides} if target == "pinch" else overrides)
    return pipeline._RunSetup(exp), exp


@needs_c
@pytest.mark.parametrize("target,overrides", [
    ("pinch", {}),  # the plate: the pad's geom and its Jacobian
    ("disc", {}),  # a prescribed force: the rotational Jacobian too
    ("pinch", {"load.force_scale": "0", "model.joint.stiffness_Nm_per_rad.pip": "0.1"}),  # passive moments recorded
])
def test_the_c_loop_equals_the_python_loop_bit_for_bit(target, overrides):
    setup, exp = _setup(target, overrides)
    kin = euler_consistent_derivatives(exp.trajectory, 0, len(exp.trajectory.t))
    solver = ReactionSolver(setup.finger)
    c = record_motion(setup.finger, kin, setup.load, solver)
    py = record_motion(setup.finger, kin, setup.load, ReactionSolver(setup.finger), compiled_loop=False)
    for name in ("qfrc_inverse", "passive", "ten_length", "ten_J", "point", "point_J", "point_Jr"):
        a, b = getattr(c, name), getattr(py, name)
        assert (a is None) == (b is None), name
        if a is not None:
            assert np.array_equal(a, b), name
    for name in ("obj", "pts", "num", "acc"):
        assert np.array_equal(getattr(c.paths, name), getattr(py.paths, name)), name
    # the pulls per newton the C loop reduced the paths to, against the vectorised reduction
    # of the same paths in Python (summed in the same order: equal bit for bit)
    assert py.paths.pulls is None and c.paths.pulls is not None
    assert np.array_equal(c.paths.pulls, solver._unit_pulls(py.paths.obj, py.paths.pts, py.paths.num))
    assert np.abs(c.paths.pulls).max() > 0.5  # unit vectors were summed
    assert np.any(c.qfrc_inverse != 0) and np.any(c.paths.acc != 0)  # something was written


def test_the_switch_and_the_fallback_are_reported(monkeypatch):
    """MJFINGER_COMPILED_LOOP=0 runs the Python loop and says so; the status always names
    the loop that runs."""
    status = compiled.loop_status()
    assert status == "compiled" or status.startswith("python (")
    monkeypatch.setenv(compiled.ENV_SWITCH, "0")
    lib, why = compiled._build()
    assert lib is None and why == f"python ({compiled.ENV_SWITCH}=0)"


def test_an_array_of_another_layout_falls_back_to_python():
    """A non-contiguous or wrongly typed array is never handed to C: record() declines."""
    setup, exp = _setup("pinch", {})
    m, d = setup.finger.model, setup.finger.data
    q = np.zeros((3, 8))[:, ::2]  # not contiguous
    out = {"qfrc": np.zeros((3, 4)), "len": np.zeros((3, m.ntendon)), "tenJ": np.zeros((3, len(d.ten_J))),
           "point": np.zeros((3, 3))}
    assert not compiled.record(m, d, q, q.copy(), q.copy(), out, point_is_geom=False, point_id=0, body=1)
    qi = np.zeros((3, 4), dtype=np.int64)
    assert not compiled.record(m, d, qi, qi, qi, out, point_is_geom=False, point_id=0, body=1)


def test_without_a_working_compiler_the_python_loop_runs_and_says_why(monkeypatch, tmp_path):
    """No compiler, a compiler that fails, an unwritable cache: _build() returns no library
    and a reason, never an exception (the run then takes the Python loop)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))  # nothing built there yet
    monkeypatch.setattr(compiled.shutil, "which", lambda name: None)
    assert compiled._build() == (None, "python (no C compiler found)")
    monkeypatch.undo()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "false")  # exits 1 and says nothing
    lib, why = compiled._build()
    assert lib is None and why == "python (the C loop did not build: exit 1)"
    blocked = tmp_path / "file"
    blocked.write_text("a file where the cache folder would go")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocked))
    monkeypatch.setenv("CC", "true")  # a compiler is found; the cache folder cannot be made
    lib, why = compiled._build()
    assert lib is None and why.startswith("python (the cache folder ") and "is not writable" in why


@needs_c
def test_a_damaged_library_in_the_cache_is_built_again(tmp_path):
    """A truncated .so in the cache (an interrupted copy, a full disk) does not load: the
    next process builds it again rather than running the Python loop for good. (Fresh
    processes: a library once loaded is never read from its file again in the same one.)"""
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    probe = [sys.executable, "-c", "from mjfinger.dynamics import compiled; print(compiled.loop_status())"]
    assert subprocess.run(probe, env=env, capture_output=True, text=True, check=True).stdout.strip() == "compiled"
    built = next((tmp_path / "mjfinger").glob("inverse-loop-*.so"))
    head = built.read_bytes()[:100]
    built.unlink()
    built.write_bytes(head)  # damaged
    assert subprocess.run(probe, env=env, capture_output=True, text=True, check=True).stdout.strip() == "compiled"
    assert built.stat().st_size > 1000


def _qp_frames(target, overrides):
    """A run's moment arms, joint moments and band epsilons: the tendon-force QP's input."""
    setup, exp = _setup(target, overrides)
    captured = {}
    real = setup.forces.solver.solve_frames

    def capture(W, tau, eps):
        captured["args"] = (W, tau, eps)
        return real(W, tau, eps)

    setup.forces.solver.solve_frames = capture
    setup.solve(0, len(exp.trajectory.t), {})
    return setup.mech, captured["args"]


@needs_c
@pytest.mark.parametrize("target,overrides,reserves,scale", [
    ("pinch", {}, False, 1.0),
    ("disc", {}, False, 1.0),
    ("pinch", {"model.K_N_per_m": "50"}, False, 1.0),  # another mechanism: other active sets
    ("pinch", {"solver.max_stress_Pa": "3e4"}, True, 30.0),  # out of the muscles' reach: reserves
])
def test_the_c_active_set_rounds_agree_with_the_numpy_rounds(target, overrides, reserves, scale):
    """TrajectoryQP's rounds in C against the numpy rounds (the second formulation: the
    same KKT algebra as batched array operations), each from a cold table: the same
    status on every frame, and forces equal to the solver's own tolerance. The two sum in
    different orders, and a degenerate active set (regularised by DELTA = 1e-14) is met
    by either to TOL_MOMENT = 1e-9 N m per N of the frame's largest force, so the forces
    may differ by about that much - 1e-7 of the largest force is 100x its margin."""
    from mjfinger.dynamics.active_sets import ActiveSetTable
    from mjfinger.dynamics.extensor import ExtensorMechanism
    from mjfinger.dynamics.tendon_qp import TrajectoryQP

    mech, (W, tau, eps) = _qp_frames(target, overrides)
    if overrides.get("solver.max_stress_Pa"):
        mech = ExtensorMechanism(**{**mech.__dict__, "max_stress": 3e4})
    tau = tau * scale
    out = {}
    for in_c in (True, False):
        ActiveSetTable.clear_shared()
        qp = TrajectoryQP(mech, reserves=reserves)
        qp.compiled_rounds = in_c
        F, alpha, status, info = qp.solve(W, tau, eps)
        out[in_c] = (F, alpha, status, info.get("reserve"))
    (Fc, ac, sc, rc), (Fn, an, sn, rn) = out[True], out[False]
    assert sc == sn
    assert sc.count("ok") + sc.count("reserve") > len(sc) // 2  # most frames solved by the rounds themselves
    big = max(1.0, np.nanmax(np.abs(Fn)))
    np.testing.assert_allclose(Fc, Fn, rtol=0, atol=1e-7 * big)
    np.testing.assert_allclose(ac, an, rtol=0, atol=1e-6)
    if reserves:
        assert "reserve" in sc
        np.testing.assert_allclose(rc, rn, rtol=0, atol=1e-7 * big)


@needs_c
def test_the_c_rounds_factorise_the_sets_as_numpy_inverts_them():
    """The sets the C rounds factorised (Gauss-Jordan), against numpy's inverse (LAPACK) of
    the same KKT blocks, written here from their definition: the Hessian block and the
    active rows of the inequalities, -DELTA on their diagonal, an identity for the
    inactive ones. Compared where the block is well conditioned (cond < 1e8; there the
    two inverses agree to cond x 1e-15 relative); an ill-conditioned block (a degenerate
    set, regularised by DELTA) has no accurate inverse at all, and its frames are accepted
    only by the KKT check of the solution they give."""
    from mjfinger.dynamics.active_sets import ActiveSetTable
    from mjfinger.dynamics.tendon_qp import TrajectoryQP

    mech, (W, tau, eps) = _qp_frames("pinch", {})
    ActiveSetTable.clear_shared()
    qp = TrajectoryQP(mech)
    qp.solve(W, tau, eps)
    table, nw, m = qp._table, qp.nw, qp.m
    assert len(table.index) >= 5
    checked = 0
    for key, row in table.index.items():
        active = np.array([(key >> i) & 1 for i in range(m)], dtype=bool)
        K = qp._base.copy()
        K[:nw, nw:] *= active[None, :]
        K[nw:, :nw] *= active[:, None]
        K[nw + np.arange(m), nw + np.arange(m)] = np.where(active, -qp.DELTA, 1.0)
        cond = np.linalg.cond(K)
        if cond > 1e8:
            continue
        Kinv = np.linalg.inv(K)
        KA = Kinv[:, nw:] * active[None, :]
        U0 = np.column_stack([KA @ qp.h, -KA @ qp._GX0 / qp._K])  # the table's U0 is at K = 1 (TrajectoryQP)
        tol = cond * 1e-15
        assert np.abs(table.PQ[row] - Kinv[:nw]).max() <= tol * np.abs(Kinv).max(), key
        assert np.abs(table.U0[row] - U0).max() <= tol * max(1e-12, np.abs(U0).max()), key
        checked += 1
    assert checked >= 3


def test_without_the_library_the_numpy_rounds_solve_and_the_summary_says_so(monkeypatch, tmp_path):
    """Where the C library cannot be built, iterate_active_sets declines, TrajectoryQP runs
    its numpy rounds (OSQP's optimum the oracle, as for the C rounds), and summary.json
    solver.active_set_rounds names them with the reason."""
    from mjfinger.dynamics.active_sets import ActiveSetTable
    from mjfinger.dynamics.pipeline import run_pipeline
    from mjfinger.dynamics.tendon_qp import TendonForceQP, TrajectoryQP
    from mjfinger.output.results import write_results

    mech, (W, tau, eps) = _qp_frames("pinch", {})
    monkeypatch.setattr(compiled, "_library", lambda: None)
    monkeypatch.setitem(compiled._state, "status", "python (no C compiler found)")
    assert compiled.iterate_active_sets(TrajectoryQP(mech), np.arange(3), np.zeros((3, 1), bool), None, None, None,
                                        None, None, multi_rounds=1, max_rounds=1) is None
    ActiveSetTable.clear_shared()
    F, _, status, _ = TrajectoryQP(mech).solve(W, tau, eps)
    ref = TendonForceQP(mech)
    cost_ref = np.array([ref.solve(W[k], tau[k], *eps[k]).cost for k in range(0, len(W), 10)])
    np.testing.assert_allclose(mech.muscle_cost(F[::10]), cost_ref, rtol=1e-6, atol=1e-12)
    assert compiled.rounds_status() == "numpy (no C compiler found)"
    exp = load_experiment("pinch", {"trajectory.duration_s": "0.12", "trajectory.move_end_s": "0.1"})
    summary = write_results(run_pipeline(exp), tmp_path / "run", video=False, figures=False, frames=False)
    assert summary["solver"]["active_set_rounds"] == "numpy (no C compiler found)"
