"""The sensitivity report on a synthetic batch: a parameter that drives an output is
found, one that does not is not listed."""

import numpy as np
import pytest
from file_helpers import set_csv_cell

from mjfinger import TENDONS
from mjfinger.study.sensitivity import analyse, screen_report


def test_report_finds_the_driver_and_not_the_bystander(tmp_path):
    rng = np.random.default_rng(0)
    n = 60
    plan = {"keys": ["model.K_N_per_m", "hand.palm_elevation_deg"], "target": "pinch", "mode": "uncertainty",
            "seed": 0, "sweep": "synthetic.toml"}
    rows = []
    for _ in range(n):
        K, g = rng.uniform(0, 2000), rng.uniform(30, 70)
        r = {"model.K_N_per_m": repr(K), "hand.palm_elevation_deg": repr(g), "status": "ok"}
        for t in TENDONS:
            r[f"peak_F_{t}_N"] = repr(1.0 + rng.normal(0, 0.1))
        r["peak_F_TE_N"] = repr(0.001 * K + rng.normal(0, 0.05))  # driven by K only
        r["finding_six_fold"] = "1" if K > 1000 else "0"
        rows.append(r)
    a = analyse(plan, rows)
    i_k, i_g = a["keys"].index("model.K_N_per_m"), a["keys"].index("hand.palm_elevation_deg")
    j = a["outputs"].index("peak_F_TE_N")
    assert a["rho"][i_k, j] > 0.95 and abs(a["rho"][i_g, j]) < 0.4
    lo, hi = a["halves"]["model.K_N_per_m"]["finding_six_fold"]  # holds in the upper half of K only
    assert hi - lo > 0.5
    text = screen_report(a, plan, tmp_path / "sensitivity.png")
    assert "| model.K_N_per_m | peak_F_TE_N |" in text
    assert "| hand.palm_elevation_deg | peak_F_TE_N |" not in text
    assert f"1/sqrt(n - 1) = {1 / np.sqrt(n - 1):.2f}" in text
    assert (tmp_path / "sensitivity.png").exists()


def test_sobol_indices_of_the_ishigami_function():
    """The analysis wiring against an analytic reference: the Ishigami function
    (a = 7, b = 0.1) has S1 = 0.314, 0.442, 0 and ST = 0.558, 0.442, 0.244. With N = 1024
    base samples the estimates are within ~0.05 (the bootstrap intervals say so too)."""
    from mjfinger.study.batch import salib_sample
    from mjfinger.study.sensitivity import salib_analyse

    keys = ["x1", "x2", "x3"]
    ranges = {k: [-np.pi, np.pi] for k in keys}
    X = salib_sample("sobol", keys, ranges, 1024, 0, "test")
    y = np.sin(X[:, 0]) + 7 * np.sin(X[:, 1]) ** 2 + 0.1 * X[:, 2] ** 4 * np.sin(X[:, 0])
    rows = [{"case": f"case{i}", "status": "ok", **{k: repr(float(X[i, j])) for j, k in enumerate(keys)},
             **{f"peak_F_{t}_N": repr(float(y[i])) for t in TENDONS}} for i in range(len(X))]
    a = salib_analyse({"keys": keys, "mode": "sobol", "samples": 1024, "ranges": ranges}, rows)
    s = a["outputs"]["peak_F_TE_N"]
    for k, s1, st in zip(keys, (0.314, 0.442, 0.0), (0.558, 0.442, 0.244)):
        assert abs(s[k]["S1"] - s1) < 0.05 and abs(s[k]["ST"] - st) < 0.05, (k, s[k])
    # the bootstrap intervals are seeded: a regenerated report is the same report
    again = salib_analyse({"keys": keys, "mode": "sobol", "samples": 1024, "ranges": ranges}, rows)["outputs"]["peak_F_TE_N"]
    assert again == s


def test_a_sobol_sweep_runs_lean_and_is_analysed(tmp_path):
    from mjfinger.study.batch import run_batch
    from mjfinger.study.sensitivity import main

    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "sobol"\nsamples = 2\nfigures = false\noutputs = "summary"\n'
                     '[random]\n"model.K_N_per_m" = [0.0, 5000.0]\n"load.stiffness_N_per_m" = [300.0, 3000.0]\n'
                     '[set]\n"trajectory.duration_s" = 0.12\n"trajectory.move_end_s" = 0.1\n')
    counts = run_batch(str(sweep), tmp_path / "b", jobs=2)
    assert counts == {"cases": 8, "ok": 8, "failed": 0, "ran": 8}  # N (D + 2) = 2 x 4
    case = tmp_path / "b" / "case0000"
    assert (case / "summary.json").exists() and not (case / "frames.csv").exists()  # lean
    header = (tmp_path / "b" / "cases.csv").read_text().split("\n", 1)[0]
    assert "margin_fds_silent" in header
    assert main([str(tmp_path / "b"), "--write", "--out", str(tmp_path / "sens.md")]) == 0
    text = (tmp_path / "sens.md").read_text()
    assert "Sobol' indices" in text and "model.K_N_per_m" in text
    assert (tmp_path / "sens.sensitivity.png").exists() and text.splitlines()[1].startswith("<!-- generated: ")


def test_the_committed_sensitivity_doc_is_written_only_from_the_full_sweep(tmp_path, capsys):
    """docs/sensitivity.md is the full Sobol sweep's report: --write without --out refuses
    any other batch (exit 2, one error line) and leaves the doc as it was; without
    --write the report goes to stdout; a symlinked --out is refused, never followed."""
    from mjfinger.study.batch import run_batch
    from mjfinger.study.docgen import REPO
    from mjfinger.study.sensitivity import main

    sweep = tmp_path / "u.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "random"\nsamples = 4\nfigures = false\noutputs = "summary"\n'
                     '[random]\n"model.K_N_per_m" = [0.0, 5000.0]\n[set]\n"trajectory.duration_s" = 0.12\n'
                     '"trajectory.move_end_s" = 0.1\n')
    run_batch(str(sweep), tmp_path / "b", jobs=1)
    doc = REPO / "docs" / "sensitivity.md"
    before = doc.read_bytes()
    capsys.readouterr()
    assert main([str(tmp_path / "b"), "--write"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --write: docs/sensitivity.md is the analysis of the full")
    assert doc.read_bytes() == before
    assert main([str(tmp_path / "b")]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("# Sensitivity")
    assert "](sensitivity.png)" not in printed and "drawn with --write" in printed  # no link to a figure not drawn
    victim = tmp_path / "victim.txt"
    victim.write_text("mine")
    (tmp_path / "link.md").symlink_to(victim)
    assert main([str(tmp_path / "b"), "--write", "--out", str(tmp_path / "link.md")]) == 2
    assert victim.read_text() == "mine" and "symbolic link" in capsys.readouterr().err


def _damage(batch, how):
    if how == "truncated batch.json":
        (batch / "batch.json").write_text('{"keys": ["model.K_N_per_m"], "cases": [')
    elif how == "batch.json not an object":
        (batch / "batch.json").write_text("[1, 2]")
    elif how == "batch.json without keys":
        (batch / "batch.json").write_text('{"cases": []}')
    elif how == "cases.csv without status":
        lines = (batch / "cases.csv").read_text().splitlines()
        header = lines[0].split(",")
        i = header.index("status")
        (batch / "cases.csv").write_text("\n".join(",".join(c for j, c in enumerate(ln.split(",")) if j != i)
                                                   for ln in lines) + "\n")
    elif how == "a short row":
        lines = (batch / "cases.csv").read_text().splitlines()
        lines[2] = ",".join(lines[2].split(",")[:5])
        (batch / "cases.csv").write_text("\n".join(lines) + "\n")
    elif how == "a cell that is not a number":
        set_csv_cell(batch / "cases.csv", 2, "peak_F_FDP_N", "lots")
    elif how == "no cases.csv":
        (batch / "cases.csv").unlink()
    elif how == "a nan peak":
        set_csv_cell(batch / "cases.csv", 2, "peak_F_FDP_N", "nan")
    elif how == "a negative peak":
        set_csv_cell(batch / "cases.csv", 2, "peak_F_FDP_N", "-3.0")
    elif how == "a swept value no batch ran":
        set_csv_cell(batch / "cases.csv", 2, "model.K_N_per_m", "1e300")


@pytest.mark.parametrize("how,fragment", [
    ("truncated batch.json", "not a readable batch.json"), ("batch.json not an object", "expected a JSON object"),
    ("batch.json without keys", "no list of swept keys"), ("cases.csv without status", "no column 'status'"),
    ("a short row", "line 3 has fewer cells"), ("a cell that is not a number", "column 'peak_F_FDP_N': 'lots'"),
    ("no cases.csv", "no cases.csv/batch.json"),
    ("a nan peak", "'nan' is not finite"), ("a negative peak", "is a push"),
    ("a swept value no batch ran", "'1e300' is outside model.K_N_per_m's physical domain"),
])
def test_a_damaged_batch_folder_is_a_clear_error(tmp_path, capsys, how, fragment):
    from mjfinger.study.batch import run_batch
    from mjfinger.study.sensitivity import main

    sweep = tmp_path / "u.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "random"\nsamples = 4\nfigures = false\noutputs = "summary"\n'
                     '[random]\n"model.K_N_per_m" = [0.0, 5000.0]\n[set]\n"trajectory.duration_s" = 0.12\n'
                     '"trajectory.move_end_s" = 0.1\n')
    run_batch(str(sweep), tmp_path / "b", jobs=1)
    _damage(tmp_path / "b", how)
    capsys.readouterr()
    assert main([str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and fragment in err[0], err


def test_two_reports_in_one_folder_keep_their_own_figures(tmp_path, capsys):
    """--out a.md and --out b.md beside each other: each figure is named after its report
    (both were sensitivity.png: the second overwrote the first's, which then showed the
    other batch); each report links its own, and a rerun replaces its own."""
    from mjfinger.study.batch import run_batch
    from mjfinger.study.sensitivity import main

    sweep = tmp_path / "u.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "random"\nsamples = 4\nfigures = false\noutputs = "summary"\n'
                     '[random]\n"model.K_N_per_m" = [0.0, 5000.0]\n[set]\n"trajectory.duration_s" = 0.12\n'
                     '"trajectory.move_end_s" = 0.1\n')
    run_batch(str(sweep), tmp_path / "b", jobs=1)
    for name in ("a", "b", "a"):
        assert main([str(tmp_path / "b"), "--write", "--out", str(tmp_path / f"{name}.md")]) == 0
    for name in ("a", "b"):
        assert f"]({name}.sensitivity.png)" in (tmp_path / f"{name}.md").read_text()
        assert (tmp_path / f"{name}.sensitivity.png").stat().st_size > 1000
    assert not (tmp_path / "sensitivity.png").exists()


def test_a_batch_over_words_is_not_called_damaged(tmp_path, capsys):
    """A grid over load.direction (words) was refused as 'the file is damaged - rerun the
    batch', a loop: the batch is whole, its key just is not a number."""
    from mjfinger.study.batch import run_batch
    from mjfinger.study.sensitivity import main

    sweep = tmp_path / "w.toml"
    sweep.write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\noutputs = "summary"\n'
                     '[grid]\n"load.direction" = ["vertical", "pad_normal"]\n"load.force_scale" = [1.0, 2.0]\n'
                     '[set]\n"trajectory.duration_s" = 0.06\n"trajectory.move_start_s" = 0.01\n"trajectory.move_end_s" = 0.05\n')
    run_batch(str(sweep), tmp_path / "b", jobs=1)
    capsys.readouterr()
    assert main([str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "load.direction takes values that are not numbers" in err and "damaged" not in err
