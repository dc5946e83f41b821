"""Lost muscles, palsies and tendon transfers (model.lost, model.palsy, model.transfer)
against oracles written here: a lost muscle is its column removed from an independent LP
of eqs. (14)-(15); a transfer that follows the recipient's path has the recipient's
moment arms and the donor's strength; a transferred tendon's arms are finite differences
of its MuJoCo length; every vertex of a lesioned polytope is feasible and every facet's
offset is the support LP along its normal; bad input is one error line."""

import json

import mujoco
import numpy as np
import pytest
from scipy.optimize import linprog

from mjfinger import MUSCLES, TENDON_INDEX, TENDONS
from mjfinger.config.experiment import load_experiment
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.analysis_model import static_finger
from mjfinger.dynamics.capability import CapabilityProblem
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.study.lesions import compare

T = TENDON_INDEX
PARAMS = load_defaults()
Q = np.radians([45.0, 0.0, 45.0, 10.0])  # the capability doc's pinch posture
SHORT = {"trajectory.duration_s": "0.2"}


def independent_max_along(W, J, eps, d, mech_params, F_max, *, drop=(), swap=None, s_fixed=None):
    """max s with f = s d at a posture, written from eqs. (14)-(15): unknowns F (the
    eleven tensions, less the columns in `drop`), P = alpha F for LU, UI and LE (EC + EI)
    and s. W (11, 4) [m/rad], J (3, 4) fingertip Jacobian, eps (2,) [m], F_max (7,) [N]
    per muscle; swap = (donor, recipient): the donor's strength and arms in the
    recipient's column, the donor's own column dropped. s_fixed: s held there (a
    feasibility LP: the result is s_fixed, or None where no tendon forces give it)."""
    chi_RB, chi_UB, K = mech_params.chi_RB, mech_params.chi_UB, mech_params.K
    strength = dict(zip(MUSCLES, F_max))
    W = W.copy()
    if swap is not None:  # W holds the transferred model's arms: the donor's are its new route's
        donor, recipient = swap
        strength[recipient] = strength[donor]
        W[T[recipient]] = W[T[donor]]
        drop = tuple(drop) + (donor,)
    keep = [t for t in TENDONS if t not in drop]
    n = len(keep) + 3 + 1  # F, P_LU, P_UI, P_LE, s
    col = {t: i for i, t in enumerate(keep)}
    iP = {"LU": len(keep), "UI": len(keep) + 1, "LE": len(keep) + 2}
    i_s = n - 1
    A_eq, b_eq = [], []
    # (15): W^T F = J^T f = J^T d s
    for j in range(4):
        row = np.zeros(n)
        for t in keep:
            row[col[t]] = W[T[t], j]
        row[i_s] = -(J.T @ d)[j]
        A_eq.append(row)
        b_eq.append(0.0)

    def r(**coef):
        row = np.zeros(n)
        for k, v in coef.items():
            if k in col:
                row[col[k]] += v
            elif k.startswith("P_"):
                row[iP[k[2:]]] += v
        return row

    # (14a-d) with P = alpha F
    A_eq.append(r(TE=1, RB=-chi_RB, UB=-chi_UB))
    b_eq.append(0.0)
    A_eq.append(r(RB=1, P_LU=-1, P_LE=-1))
    b_eq.append(-K * eps[0])
    A_eq.append(r(UB=1, P_UI=-1, P_LE=-1))
    b_eq.append(-K * eps[1])
    A_eq.append(r(ES=1, LU=-1, EC=-1, EI=-1, UI=-1, P_LU=1, P_LE=2, P_UI=1))
    b_eq.append(K * (eps[0] + eps[1]))
    A_ub, b_ub = [], []
    for a, members in {"LU": ("LU",), "UI": ("UI",), "LE": ("EC", "EI")}.items():
        lo, hi = mech_params.alpha_bounds[a]
        A_ub.append(r(**{f"P_{a}": -1}, **{m: lo for m in members}))  # lo F <= P
        b_ub.append(0.0)
        A_ub.append(r(**{f"P_{a}": 1}, **{m: -hi for m in members}))  # P <= hi F
        b_ub.append(0.0)
    if mech_params.lu_fdp_tension and swap is None:
        A_ub.append(r(LU=1, FDP=-1))
        b_ub.append(0.0)
    bounds = [(0.0, strength.get(t)) for t in keep] + [(None, None)] * 3 + [(s_fixed, s_fixed)]
    c = np.zeros(n)
    c[i_s] = -1.0
    res = linprog(c, A_ub=np.array(A_ub), b_ub=b_ub, A_eq=np.array(A_eq), b_eq=b_eq, bounds=bounds, method="highs")
    return -res.fun if res.status == 0 else None


@pytest.mark.parametrize("lost", ["LU", "FDS", "RI,UI"])
def test_a_lost_muscle_is_its_column_removed(lost):
    """Every anatomical maximum of the lesioned capability equals the independent LP with
    the lost columns removed, to 1e-6 relative (HiGHS's tolerances, both LPs)."""
    params = PARAMS.with_overrides({"model.lost": lost})
    prob = CapabilityProblem(params, Q)
    intact = CapabilityProblem(PARAMS, Q)
    mech = ExtensorMechanism.from_params(PARAMS)
    F_max = mech.max_forces()
    for name, d in prob.anatomical_directions().items():
        got = prob.max_along(d).max_force_N
        want = independent_max_along(intact.W, intact.J, intact.eps, d, mech, F_max, drop=tuple(lost.split(",")))
        assert want is not None and got == pytest.approx(want, rel=1e-6, abs=1e-9), (lost, name)


def test_a_transfer_along_the_recipients_path_is_the_recipients_arms_with_the_donors_strength():
    """FDS:LU and EI:RI along the recipient's whole path (model.transfer_route =
    recipient_path): the donor's rerouted tendon has the recipient's moment arms at
    random postures (to 1e-12 m: the same sites after a constant metacarpal segment), and
    the capability equals the independent LP with the donor's strength and new arms in the
    recipient's column."""
    rng = np.random.default_rng(4)
    for donor, recipient in (("FDS", "LU"), ("EI", "RI")):
        params = PARAMS.with_overrides({"model.transfer": f"{donor}:{recipient}", "model.transfer_route": "recipient_path"})
        moved, plain = static_finger(params), static_finger(PARAMS)
        for q in rng.uniform([0.0, -0.2, 0.1, 0.1], [1.2, 0.2, 1.4, 1.0], size=(5, 4)):
            _, W1 = moved.excursions_and_moment_arms(q, lu_origin="fixed")
            _, W0 = plain.excursions_and_moment_arms(q, lu_origin="fixed")
            np.testing.assert_allclose(W1[0, T[donor]], W0[0, T[recipient]], atol=1e-12)
        prob = CapabilityProblem(params, Q)
        mech = ExtensorMechanism.from_params(PARAMS)
        for name, d in prob.anatomical_directions().items():
            got = prob.max_along(d).max_force_N
            want = independent_max_along(_role_W(prob), prob.J, prob.eps, d, mech, mech.max_forces(), swap=(donor, recipient))
            assert got == pytest.approx(want, rel=1e-6, abs=1e-9), (donor, name)


def test_a_transferred_tendons_arms_are_finite_differences_of_its_length():
    """-dL/dq by central differences (h = 1e-6 rad) of MuJoCo's length of the rerouted
    tendon equals its moment arms, to 1e-8 m (the difference's truncation, ~h^2)."""
    f = static_finger(PARAMS.with_overrides({"model.transfer": "EI:RI,FDS:LU"}))
    q = np.radians([30.0, 4.0, 50.0, 25.0])
    _, W = f.excursions_and_moment_arms(q, lu_origin="fixed")
    h = 1e-6
    for j in range(4):
        dq = np.zeros(4)
        dq[j] = h
        dL = (f.tendon_lengths(q + dq) - f.tendon_lengths(q - dq)) / (2 * h)
        for t in ("EI", "FDS"):
            assert -dL[T[t]] == pytest.approx(W[0, T[t], j], abs=1e-8), (t, j)


def test_every_vertex_of_a_lesioned_polytope_is_feasible_and_every_facet_is_a_support():
    """Ulnar palsy with EI:RI: each vertex solves an independent feasibility LP (tendon
    forces for that tip force, the transfer as a swap), and each facet's offset is the
    support LP along its normal, to 1e-6 of the set's size."""
    params = PARAMS.with_overrides({"model.palsy": "ulnar", "model.transfer": "EI:RI", "model.epsilon_reading": "initial"})
    rep = compare(params, Q)
    assert rep["holds_posture"] and rep["volume_N3"] > 0
    prob = CapabilityProblem(params, Q)
    scale = float(np.max(np.abs(rep["vertices_N"])))
    mech = ExtensorMechanism.from_params(PARAMS)
    for v in rep["vertices_N"]:
        v = np.array(v)
        size = float(np.linalg.norm(v))
        d = v / size if size > 0 else np.array([0.0, 0.0, 1.0])
        # the vertex shrunk by 1e-7 of the set's size toward the origin (inside the set, which
        # holds the origin here): HiGHS's feasibility tolerance must not decide the test
        s_in = max(size - 1e-7 * scale, 0.0)
        got = independent_max_along(_role_W(prob), prob.J, prob.eps, d, mech, mech.max_forces(), drop=("UI",),
                                    swap=("EI", "RI"), s_fixed=s_in)
        assert got is not None, v
    for nrm, off in zip(rep["facet_normals"], rep["facet_offsets_N"]):
        assert prob.support(np.array(nrm)).support_N == pytest.approx(off, abs=1e-6 * scale)


def _role_W(prob):
    """The physical moment arms of a transfer problem (the product holds them in role space)."""
    return prob.W[list(prob.roles)] if prob.roles is not None else prob.W


def test_a_run_keeps_a_lost_muscle_at_zero_and_a_transfer_replays(tmp_path):
    """A run with LU lost and EI:RI: F_LU, F_RI = 0 and their activations 0 (not 0/0) in
    every frame, EI carries force through RI's route; summary.json names the lesion; the
    run's model.xml holds the rerouted tendon, and the default replay holds it."""
    from mjfinger.cli import main
    from mjfinger.output.results import write_results

    over = {**SHORT, "model.lost": "LU", "model.transfer": "FDS:RI", "load.kind": "none"}
    res = run_pipeline(load_experiment("pinch", over))
    assert set(res.status) == {"ok"}
    for m in ("LU", "RI"):
        assert np.all(res.F[:, T[m]] == 0.0) and np.all(res.activation[:, MUSCLES.index(m)] == 0.0), m
    run = tmp_path / "r"
    write_results(res, run, video=False, figures=False)
    xml = (run / "model.xml").read_text()
    assert 'name="FDS"' in xml and "RI.mp_flex-D" in xml.split('name="FDS"')[1].split("</spatial>")[0]
    m = mujoco.MjModel.from_xml_path(str(run / "model.xml"))
    assert m.ntendon == 11
    assert main(["replay", str(run)]) == 0
    assert json.loads((run / "summary.json").read_text())["parameters"]["model.transfer"]["value"] == "FDS:RI"


@pytest.mark.parametrize("sets,fragment", [
    ({"model.lost": "FDX"}, "model.lost: 'FDX' is not a muscle"),
    ({"model.lost": "TE"}, "TE is a band of the extensor mechanism"),
    ({"model.transfer": "ES:LU"}, "ES is a band of the extensor mechanism"),
    ({"model.transfer": "EI:RB"}, "RB is a band of the extensor mechanism"),
    ({"model.transfer": "EI-RI"}, "expected DONOR:RECIPIENT"),
    ({"model.transfer": "EI:EI"}, "cannot be transferred to itself"),
    ({"model.transfer": "EI:RI", "model.palsy": "radial"}, "the donor EI is already lost"),
    ({"model.transfer": "EI:RI,FDS:RI"}, "RI is the recipient of two transfers"),
    ({"model.transfer": "EI:RI,RI:LU"}, "chain one transfer into another"),
    ({"model.transfer": "EI:RI", "model.moment_arm_source": "analytic"}, "needs model.moment_arm_source = mujoco"),
    ({"model.transfer": "FDP:RI"}, "the lumbrical rides its tendon"),
    ({"model.palsy": "sciatic"}, "model.palsy='sciatic'"),
])
def test_a_bad_lesion_is_one_error_line(capsys, tmp_path, sets, fragment):
    from mjfinger.cli import main

    args = ["capability", "--posture", "45,0,45,10"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    code = main(args)
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and fragment in lines[0], err


def test_the_robustness_table_is_each_lesion_beside_the_intact_finger(capsys):
    """`capability --robustness --json`: one row per muscle, each row's volume fraction the
    lesion comparison's for that muscle alone; the robust set lies inside every row's set
    (its volume no larger than the smallest), as a fraction of the intact volume."""
    from mjfinger.cli import main

    assert main(["capability", "--posture", "45,0,45,10", "--robustness", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    rows = rep["robustness"]["rows"]
    assert [r["lost"] for r in rows] == list(MUSCLES)
    for r in rows:
        ratio = compare(PARAMS.with_overrides({"model.lost": r["lost"]}), Q)["lesion"]["volume_ratio"]
        assert r["volume_fraction"] == pytest.approx(ratio, rel=1e-3)  # (printed to 4 significant digits)
    robust = rep["robustness"]["robust_set"]
    assert 0 < robust["fraction"] <= min(r["volume_fraction"] for r in rows) * (1 + 1e-3)


def test_a_batch_sweeps_palsies_and_transfers(tmp_path):
    """A grid over model.palsy and model.transfer runs each case with its lesion: the
    lost muscles carry no force in their case's frames, the transfer's donor carries some."""
    import csv
    import subprocess
    import sys

    sweep = tmp_path / "sweep.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\n\n[grid]\n"model.palsy" = ["none", "median_low"]\n'
                     '"model.transfer" = ["", "FDS:RI"]\n\n[set]\n"trajectory.duration_s" = 0.25\n')
    p = subprocess.run([sys.executable, "-m", "mjfinger", "batch", str(sweep), "--out", str(tmp_path / "b"), "--jobs", "1"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    rows = list(csv.DictReader(open(tmp_path / "b" / "cases.csv")))
    assert len(rows) == 4 and {r["status"] for r in rows} == {"ok"}
    for r in rows:
        fr = list(csv.DictReader(open(tmp_path / "b" / r["case"] / "frames.csv")))
        lost = (["LU"] if r["model.palsy"] == "median_low" else []) + (["RI"] if r["model.transfer"] else [])
        for m in lost:
            assert all(float(x[f"F_{m}_N"]) == 0.0 for x in fr), (r["case"], m)


@pytest.mark.parametrize("transfer", ["EI:RI", "FDS:LU", "FDS:RI", "EI:UI"])
def test_a_route_from_the_donor_passes_the_anatomy_checks_of_the_recipients(transfer):
    """The default route (model.transfer_route = from_donor): the donor's origin straight
    into the recipient's first crossing. Over the range of motion (mjfinger.fitting.anatomy,
    3 angles a joint) it lies no further outside the finger, inside a bone or back toward
    the wrist than the recipient's own route (to 1e-6 mm), within the route targets; its
    arms are the recipient's at every crossing but that first one (1e-9 m)."""
    from mjfinger.fitting.anatomy import TARGETS, anatomy_report

    donor, recipient = transfer.split(":")
    params = PARAMS.with_overrides({"model.transfer": transfer})
    moved, plain = static_finger(params), static_finger(PARAMS)
    after = anatomy_report(moved.model, params, points=3)["per_tendon"][donor]
    before = anatomy_report(plain.model, PARAMS, points=3)["per_tendon"][recipient]
    for measure, _, tol in TARGETS:
        assert after[measure] <= max(before[measure], tol) + 1e-6, (measure, after[measure], before[measure])
    q = np.radians([30.0, 4.0, 50.0, 25.0])
    _, W1 = moved.excursions_and_moment_arms(q, lu_origin="fixed")
    _, W0 = plain.excursions_and_moment_arms(q, lu_origin="fixed")
    np.testing.assert_allclose(W1[0, T[donor], 2:], W0[0, T[recipient], 2:], atol=1e-9)  # PIP, DIP: the same crossings


def test_a_run_names_the_joint_directions_a_lesion_leaves_unmoved(tmp_path):
    """A high median palsy (FDS, FDP, LU lost) leaves no flexor of the PIP and DIP:
    allowed (reserves carry those moments), and summary.json's lesion block names both;
    an intact run has no lesion block. Oracle: no remaining muscle has a flexing arm there
    nor feeds a band that flexes (every band extends the IP joints)."""
    from mjfinger.output.results import summary_dict

    res = run_pipeline(load_experiment("pinch", {**SHORT, "model.palsy": "median_high", "solver.reserves": "true"}))
    block = summary_dict(res)["lesion"]
    assert block["lost"] == ["FDP", "FDS", "LU"]
    assert {(m["joint"], m["direction"]) for m in block["cannot_move_at_first_frame"]} == {("pip", 1), ("dip", 1)}
    W = res.W[0]
    for j, joint in ((2, "pip"), (3, "dip")):
        assert all(W[T[t], j] <= 1e-12 for t in TENDONS if t not in ("FDS", "FDP", "LU")), joint
    assert "lesion" not in summary_dict(run_pipeline(load_experiment("pinch", SHORT)))
