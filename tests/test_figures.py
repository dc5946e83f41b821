"""Figures a reader can use: no text leaves the canvas, no legend lies over a curve, and
a figure is large enough to print. The check (mjfinger.output.plots.layout_problems) is
run on every figure the suite draws (tests/conftest.py sets MJFINGER_STRICT_FIGURES);
here it is shown to catch what it is for, and the run and sweep figures are opened."""

import numpy as np
import pytest

from mjfinger.output import plots


def test_the_layout_check_finds_a_cut_title_and_a_covered_curve():
    plt = plots.pyplot()
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1], [0, 1], label="a curve")
    ax.set_title("a title far too long for a four-inch figure, as a long experiment name would make it")
    problems = plots.layout_problems(fig)
    assert any("leaves the" in p for p in problems)
    ax.set_title("short")
    x = np.linspace(0, 1, 50)
    ax.plot(x, np.full_like(x, 0.95), label="a curve under the legend")
    ax.legend(loc="upper left")
    assert any("covers the curve" in p for p in plots.layout_problems(fig))
    plt.close(fig)


def test_wrapped_titles_and_outside_legends_pass_the_check(tmp_path):
    plt = plots.pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 4))
    for k in range(11):
        ax.plot([0, 1], [k, k + 1], label=f"tendon {k}")
    plots.legend_outside(ax, [("free motion", 0.0, 0.5), ("rest", 0.5, 1.0)])
    ax.set_title(plots.wrap_title("replay (feedback u = M (w^2 e + 2 w de/dt), w = 2 pi 60 Hz): angle error RMS "
                                  "1.8e-08 deg, max 7.1e-08 deg, and more words to make it long", fig))
    plots.finish_figure(fig, tmp_path / "f.png")  # strict in the suite: raises on a problem
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "free motion" in labels and "rest" in labels  # the phase shading has a key


def test_strict_mode_refuses_a_bad_figure(tmp_path, monkeypatch):
    monkeypatch.setenv(plots.STRICT_LAYOUT_ENV, "1")
    plt = plots.pyplot()
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.set_title("x" * 200)
    with pytest.raises(plots.FigureLayoutError):
        plots.finish_figure(fig, tmp_path / "bad.png")
    assert not (tmp_path / "bad.png").exists()


def test_run_and_sweep_figures_are_print_sized(tmp_path):
    from PIL import Image

    from mjfinger.config.experiment import load_experiment
    from mjfinger.dynamics.pipeline import run_pipeline
    from mjfinger.output.results import write_results

    out = tmp_path / "pinch"
    write_results(run_pipeline(load_experiment("pinch")), out, video=False)
    for name in ("inputs", "excursions", "tendon_forces", "joint_moments", "alphas", "joint_forces"):
        w, h = Image.open(out / f"{name}.png").size
        assert w >= 1200 and h >= 500, (name, w, h)  # 8.5 in at 150 dpi: a full-width print figure
    cases = [{"k": v} for v in (1.0, 2.0, 3.0)]
    records = {i: {"status": "ok", "peaks": {"FDP": 1.0 + i, "FDS": 0.5 * i}} for i in range(3)}
    path = plots.write_sweep_figure(tmp_path, ["k"], cases, records)
    w, h = Image.open(path).size
    assert w >= 1200 and h >= 650, (w, h)


@pytest.mark.parametrize("overrides", [{}, {"model.muscles": "hill"}])
def test_figures_drawn_by_forked_workers_are_the_same_files(tmp_path, overrides):
    """write_run_figures(workers=3) on Linux forks two workers and draws a share itself:
    the same figures, byte for byte, in the same order, as one process (the Hill run has
    the seventh, muscles.png)."""
    import sys

    from mjfinger.config.experiment import load_experiment
    from mjfinger.dynamics.pipeline import run_pipeline
    from mjfinger.output.results import write_results

    run = tmp_path / "run"
    write_results(run_pipeline(load_experiment("pinch", overrides)), run, video=False, figures=False)
    (tmp_path / "one").mkdir()
    (tmp_path / "three").mkdir()
    one = plots.write_run_figures(run / "frames.csv", tmp_path / "one", title="pinch")
    three = plots.write_run_figures(run / "frames.csv", tmp_path / "three", title="pinch", workers=3)
    assert [p.name for p in one] == [p.name for p in three] and len(one) == 6 + bool(overrides)
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(one, three))
    assert sys.platform.startswith("linux")  # where the workers are forked (elsewhere one process draws them all)


def test_sweep_influence_ranks_a_known_linear_sweep():
    """Peaks made linear in the parameters by hand: FDP = 3 a + 0.5 b, EC = -2 b, c has
    no effect. The effect across each range is |slope| x range, the largest over the
    muscles: b's is EC's 2 x ~4 N, a's FDP's 3 x ~2 N, c's 0: b, a, c."""
    rng = np.random.default_rng(3)
    cases = [{"a": float(x), "b": float(y), "c": float(z)} for x, y, z in
             zip(rng.uniform(0, 2, 30), rng.uniform(1, 5, 30), rng.uniform(-1, 1, 30))]
    records = {i: {"status": "ok", "peaks": {"FDP": 3 * c["a"] + 0.5 * c["b"], "EC": 10 - 2 * c["b"], "FDS": 1.0}}
               for i, c in enumerate(cases)}
    ranked = plots.sweep_influence(["a", "b", "c"], cases, list(records), records)
    spans = {k: np.ptp([c[k] for c in cases]) for k in "abc"}
    assert [r[0] for r in ranked] == ["b", "a", "c"]
    (kb, eb, mb), (ka, ea, ma), (kc, ec, _) = ranked
    assert mb == "EC" and ma == "FDP"
    np.testing.assert_allclose([eb, ea], [2 * spans["b"], 3 * spans["a"]], rtol=1e-9)  # exact data: a least-squares fit is exact
    assert ec < 1e-9


def test_phase_shading_leaves_no_gap():
    """Each phase is shaded up to the next phase's first frame: the spans tile the run."""
    plt = plots.pyplot()
    fig, ax = plt.subplots()
    ph = [("rest", 0.0, 0.049), ("free motion", 0.05, 0.174), ("force without motion", 0.175, 0.4)]
    plots._shade(ax, ph)
    spans = sorted((p.get_x(), p.get_x() + p.get_width()) for p in ax.patches)  # axvspan: a Rectangle in data x
    assert spans[0][0] == 0.0 and spans[-1][1] == 0.4
    np.testing.assert_allclose([a[1] for a in spans[:-1]], [b[0] for b in spans[1:]], rtol=0, atol=1e-15)
    plt.close(fig)


def test_capability_sections_mark_the_directions_in_their_plane(tmp_path):
    """The sagittal section (y = 0) carries the palmar, dorsal, distal and proximal arrows
    at a flexed posture with no ab/adduction, and the x = 0 section the radial and ulnar;
    each arrow is as long as that row's max_force_N."""
    from mjfinger import capability
    from mjfinger.output import capability_plots

    rep = capability([45, 0, 45, 10])
    plt = plots.pyplot()
    fig, axes = plt.subplots(1, 2)
    capability_plots._mark_directions(axes[0], rep["directions"], 0, 2)
    capability_plots._mark_directions(axes[1], rep["directions"], 1, 2)
    named = [{t.get_text().split()[0]: t for t in ax.texts if t.get_text()} for ax in axes]
    assert set(named[0]) == {"palmar", "dorsal", "distal", "proximal"} and set(named[1]) == {"radial", "ulnar"}
    assert "= pad_normal" in named[0]["palmar"].get_text()  # the same direction at a level pad
    for ax, (i, j) in zip(axes, ((0, 2), (1, 2))):
        for arrow in (t for t in ax.texts if not t.get_text()):
            length = np.hypot(*np.subtract(arrow.xy, (0, 0)))
            assert any(np.isclose(length, r["max_force_N"] * np.hypot(r["direction_world"][i], r["direction_world"][j]),
                                  rtol=1e-9) for r in rep["directions"].values())
    plt.close(fig)
