"""solver.cost and EMG-informed bounds end to end: the method x criterion table and its
document, each criterion's run, what each criterion minimises against the paper's
answer, the minmax tie-break, EMG bounds (held, checked by a second solver, infeasible
frames told apart) and bad input. The optimum of each criterion against scipy's SLSQP on
the bilinear problem is tests/test_criteria_oracle.py."""

import json

import numpy as np
import pytest

from mjfinger import MUSCLES, TENDON_INDEX
from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics.criteria import CRITERIA
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.dynamics.solvers import METHODS, TABLE, table_markdown
from mjfinger.io.frames import read_frames
from mjfinger.output.results import write_results

SHORT = {"trajectory.duration_s": "0.2"}  # 401 frames of the pinch: light and loaded frames both
M_COLS = [TENDON_INDEX[m] for m in MUSCLES]


def _run(overrides, tmp_path=None, name="r"):
    res = run_pipeline(load_experiment("pinch", {**SHORT, **overrides}))
    if tmp_path is not None:
        write_results(res, tmp_path / name, video=False, figures=False)
    return res


@pytest.fixture(scope="module")
def paper_run():
    return _run({})


def test_the_settings_check_knows_which_criteria_break_ties():
    from mjfinger.config.effects import TIE_BREAK_CRITERIA

    assert set(TIE_BREAK_CRITERIA) == {name for name, c in CRITERIA.items() if c.tie_break}


def test_the_table_covers_every_pair_and_the_document_prints_it():
    """Every (method, criterion) either names its solver or refuses with one line; the
    table in docs/interface.md is the registry's (table_markdown)."""
    from pathlib import Path

    for m in METHODS:
        for c in CRITERIA:
            e = TABLE[(m, c)]
            assert (e.make is not None) != bool(e.refusal), (m, c)
    assert TABLE[("paper_slsqp", "paper")].make is not None
    assert all(TABLE[("paper_slsqp", c)].make is None for c in CRITERIA if c != "paper")
    doc = (Path(__file__).parents[1] / "docs" / "interface.md").read_text()
    assert table_markdown() in doc


@pytest.mark.parametrize("name", [c for c in CRITERIA if c != "paper"])
def test_each_criterion_is_lowest_for_its_own_answer(paper_run, name):
    """Every frame solved, and, frame by frame, the criterion's own answer costs no more
    (by that criterion) than the paper's answer, a feasible point of the same constraints
    (1e-6 relative: the solvers' tolerances); and some frame costs strictly less (1e-3):
    the criterion is a different choice, not eq. (17) renamed. Activations are F / F_max."""
    res = _run({"solver.cost": name})
    assert set(res.status) == {"ok"}
    mech = ExtensorMechanism.from_params(res.experiment.params)
    crit = CRITERIA[name]
    mine, theirs = crit.value(res.F, mech), crit.value(paper_run.F, mech)
    assert np.all(mine <= theirs * (1 + 1e-6) + 1e-12)
    assert np.any(mine < theirs * (1 - 1e-3))
    np.testing.assert_allclose(res.activation, res.F[:, M_COLS] / mech.max_forces(), rtol=1e-12)


def test_the_minmax_answer_is_the_least_eq17_among_its_optima(paper_run):
    """The largest activation is the minimum (no frame of the paper's answer has a
    smaller one), and among the points with that largest activation the answer has the
    least eq. (17) cost: scipy's SLSQP on the convex problem in (F, P = alpha F) started
    from the answer, with max F / F_max bounded by the answer's, lowers it by no more than
    1e-6 relative (the tie tolerance is 1e-7)."""
    from scipy.optimize import minimize

    from mjfinger.dynamics.qp_problem import frame_bounds, qp_matrices

    res = _run({"solver.cost": "minmax"})
    mech = ExtensorMechanism.from_params(res.experiment.params)
    Fmax = mech.max_forces()
    t_mm = np.max(res.F[:, M_COLS] / Fmax, axis=1)
    assert np.all(t_mm <= np.max(paper_run.F[:, M_COLS] / Fmax, axis=1) * (1 + 1e-7))
    qm = qp_matrices(mech)
    w = CRITERIA["paper"].muscle_weights(mech)
    for k in range(0, len(res.F), 40):
        A, l, u = frame_bounds(qm, res.W[k], res.inverse.tau[k], res.eps[k], mech.K)
        P = res.alpha[k] * np.array([res.F[k, TENDON_INDEX["LU"]], res.F[k, TENDON_INDEX["UI"]],
                                     res.F[k, TENDON_INDEX["EC"]] + res.F[k, TENDON_INDEX["EI"]]])
        x0 = np.concatenate([res.F[k], P])
        eq = np.isfinite(l) & (l == u)
        cons = [{"type": "eq", "fun": lambda x, A=A[eq], b=l[eq]: A @ x - b},
                {"type": "ineq", "fun": lambda x, A=A[~eq], u=u[~eq]: np.where(np.isfinite(u), u - A @ x, 0.0)},
                {"type": "ineq", "fun": lambda x, A=A[~eq], l=l[~eq]: np.where(np.isfinite(l), A @ x - l, 0.0)},
                {"type": "ineq", "fun": lambda x, t=t_mm[k]: t * (1 + 1e-9) - x[M_COLS] / Fmax}]
        cost = lambda x: float(np.sum(w * x[M_COLS] ** 2))
        r = minimize(cost, x0, method="SLSQP", constraints=cons, options={"ftol": 1e-15, "maxiter": 500})
        ok = all(np.all(c["fun"](r.x) >= -1e-8) if c["type"] == "ineq" else np.all(np.abs(c["fun"](r.x)) < 1e-8) for c in cons)
        if ok:
            assert cost(x0) <= r.fun * (1 + 1e-6) + 1e-12, k


def _emg_file(path, t, columns):
    with open(path, "w") as f:
        f.write("t_s," + ",".join(columns) + "\n")
        for k in range(len(t)):
            f.write(f"{t[k]:.9f}," + ",".join(f"{columns[c][k]:.9f}" for c in columns) + "\n")
    return path


def test_emg_bounds_hold_and_a_second_solver_agrees(paper_run, tmp_path):
    """EMG for FDP at twice the paper's activation and for FDS at the paper's, tolerance 0.002:
    every frame solved with those muscles' activations inside EMG +- tolerance (1e-9: the
    bounds are put exactly onto), the answer moved off the paper's; OSQP with the same
    bounds (solver.method = osqp, a second solver) gives the same forces within 1e-4 N."""
    t = paper_run.kin.t
    a = paper_run.activation
    emg = {"FDP": np.clip(2 * a[:, MUSCLES.index("FDP")], 0, 1), "FDS": a[:, MUSCLES.index("FDS")]}
    f = _emg_file(tmp_path / "emg.csv", t, emg)
    over = {"load.emg": str(f), "solver.emg_tolerance": "0.002"}
    res = _run(over, tmp_path, "emg")
    assert set(res.status) == {"ok"}
    for m, e in emg.items():
        got = res.activation[:, MUSCLES.index(m)]
        assert np.all(np.abs(got - e) <= 0.002 + 1e-9), m
    assert np.max(np.abs(res.F - paper_run.F)) > 0.1  # the bounds act
    summary = json.loads((tmp_path / "emg" / "summary.json").read_text())
    assert summary["solver"]["emg"]["muscles"] == ["FDS", "FDP"] and summary["solver"]["name"] == "clarabel"
    other = _run({**over, "solver.method": "osqp"})
    assert set(other.status) == {"ok"}
    assert np.max(np.abs(other.F - res.F)) < 1e-4


def test_frames_the_emg_makes_infeasible_have_their_own_status(paper_run, tmp_path):
    """EMG that silences FDP (0 +- 0.001) while the pinch needs it: no frame solves, and
    each is 'emg_infeasible' (it solves without the bounds), counted in summary.json; with
    reserves the same frames are solved with reserve moments."""
    t = paper_run.kin.t
    f = _emg_file(tmp_path / "emg.csv", t, {"FDP": np.zeros(len(t))})
    over = {"load.emg": str(f), "solver.emg_tolerance": "0.001"}
    res = _run(over, tmp_path, "bad")
    assert set(res.status) == {"emg_infeasible"}
    summary = json.loads((tmp_path / "bad" / "summary.json").read_text())
    assert summary["solver"]["status_counts"] == {"emg_infeasible": len(t)}
    assert summary["solver"]["emg"]["infeasible_frames"] == len(t)
    frames = read_frames(tmp_path / "bad" / "frames.csv")
    assert set(frames["status"]) == {"emg_infeasible"}
    res = _run({**over, "solver.reserves": "true"})
    assert set(res.status) == {"reserve"}
    assert np.all(res.F[:, TENDON_INDEX["FDP"]] <= 0.001 * ExtensorMechanism.from_params(res.experiment.params).max_forces()[MUSCLES.index("FDP")] + 1e-9)


def _refused(capsys, tmp_path, args, fragment):
    from mjfinger.cli import main

    code = main([a.replace("TMP", str(tmp_path)) for a in args])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and fragment in lines[0], err
    assert "Traceback" not in err


@pytest.mark.parametrize("emg,extra,fragment", [
    ("t_s,FDP,XYZ\n0,0.1,0.1\n1,0.1,0.1\n", [], "column 3: 'XYZ' is not a muscle"),
    ("time,FDP\n0,0.1\n1,0.1\n", [], "column 1: 'time'; expected t_s"),
    ("t_s,FDP,FDP\n0,0.1,0.1\n1,0.1,0.1\n", [], "FDP appears twice"),
    ("t_s,FDP\n0,0.1\n0.5,1.2\n1,0.1\n", [], "line 3, column 2 (FDP): 1.2 is outside [0, 1]"),
    ("t_s,FDP\n0,0.1\n0.5,-0.01\n1,0.1\n", [], "-0.01 is outside [0, 1]"),
    ("t_s,FDP\n0,0.1\n0.5,nan\n1,0.1\n", [], "expected a finite number"),
    ("t_s,FDP\n0,0.1\n0.1,0.1\n", [], "expected it to cover the trial's 0-0.2 s"),
    ("t_s,FDP\n0,0.1\n0.3,0.1\n0.2,0.1\n", [], "expected strictly increasing times"),
    ("t_s,FDP\n0,0.1\n1,0.1\n", ["--set", "solver.emg_tolerance=0"], "expected a tolerance on the activation in (0, 1]"),
    ("t_s,FDP\n0,0.1\n1,0.1\n", ["--set", "solver.emg_tolerance=1.5"], "outside its physical domain [0, 1]"),
    ("t_s,FDP\n0,0.1\n1,0.1\n", ["--set", "solver.method=paper_slsqp"], "it takes no load.emg"),
])
def test_a_bad_emg_file_or_tolerance_is_one_error_line(capsys, tmp_path, emg, extra, fragment):
    (tmp_path / "emg.csv").write_text(emg)
    _refused(capsys, tmp_path, ["run", "pinch", "--out", "TMP/r", "--no-video", "--set", "trajectory.duration_s=0.2",
                                "--set", "load.emg=TMP/emg.csv", *extra], fragment)
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("args,fragment", [
    (["--set", "solver.cost=cubic"], "solver.cost='cubic': expected one of paper, activation3, minmax, force1, force2"),
    (["--set", "solver.method=paper_slsqp", "--set", "solver.cost=minmax"], "it takes no solver.cost = minmax"),
    (["--set", "solver.method=osqp", "--set", "solver.cost=activation3"], "solver.method = osqp solves quadratic criteria"),
    (["--set", "solver.emg_tolerance=0.2"], "load.emg is empty"),
])
def test_a_bad_criterion_or_pair_is_one_error_line(capsys, tmp_path, args, fragment):
    _refused(capsys, tmp_path, ["run", "pinch", "--out", "TMP/r", "--no-video", *args], fragment)


def test_capability_refuses_the_criterion(capsys, tmp_path):
    """capability's linear programmes have no criterion: solver.cost does nothing there."""
    _refused(capsys, tmp_path, ["capability", "--posture", "45,0,45,10", "--set", "solver.cost=minmax"],
             "does not act in `mjfinger capability`")


@pytest.mark.parametrize("name", [n for n, c in CRITERIA.items() if c.tie_break])
def test_a_frame_that_asks_nothing_has_every_muscle_silent(name):
    """Without gravity and band strain (K = 0) the pinch's rest frames ask no moment: F = 0
    is the only optimum of every criterion. A criterion that breaks its ties by eq. (17)
    must not call them infeasible (its stage-one optimum, 0 to round-off, may come out
    a hair below 0, and a tie-break bound built from it would exclude F = 0)."""
    exp = load_experiment("pinch", {"hand.gravity_mps2": "0", "model.K_N_per_m": "0", "solver.cost": name})
    res = run_pipeline(exp, model_text=False)
    rest = np.all(res.inverse.tau == 0.0, axis=1)
    assert rest.sum() >= 50  # the rest before the move
    assert all(str(s) == "ok" for s in res.status), {str(s) for s in res.status}
    assert np.abs(res.F[rest]).max() <= 1e-9
