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
    for name in ("inputs", "excursions", "tendon_forces", "alphas", "joint_forces"):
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
    the sixth, muscles.png)."""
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
    assert [p.name for p in one] == [p.name for p in three] and len(one) == 5 + bool(overrides)
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(one, three))
    assert sys.platform.startswith("linux")  # where the workers are forked (elsewhere one process draws them all)
