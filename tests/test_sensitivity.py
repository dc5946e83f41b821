"""The sensitivity report on a synthetic batch: a parameter that drives an output is
found, one that does not is not listed."""

import numpy as np

from mjfinger import TENDONS
from mjfinger.sensitivity import analyse, write_report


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
    out = tmp_path / "sensitivity.md"
    write_report(a, plan, out)
    text = out.read_text()
    assert "| model.K_N_per_m | peak_F_TE_N |" in text
    assert "| hand.palm_elevation_deg | peak_F_TE_N |" not in text
    assert f"1/sqrt(n - 1) = {1 / np.sqrt(n - 1):.2f}" in text
    assert (tmp_path / "sensitivity.png").exists()
