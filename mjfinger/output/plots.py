"""Figures of a run: pure functions of frames.csv. One colour per tendon everywhere.

inputs.png (paper Fig. 3), excursions.png (Fig. 5), tendon_forces.png (Figs. 6, 9, 10),
joint_moments.png (the moments the tendons carry), alphas.png (Fig. 7), joint_forces.png
(Fig. 8); phases shaded when they can be told from the data (free motion, motion with
external force, force without motion).
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import sys
import textwrap
from pathlib import Path

import numpy as np

from mjfinger import JOINTS, MUSCLES, TENDONS
from mjfinger.core.children import raise_if_interrupted, submit_held, worker_start
from mjfinger.io.frames import column_block, count_frames, read_frames
from mjfinger.io.outdir import atomic_path
from mjfinger.model.mjcf_builder import TENDON_RGBA

PHASE_COLOURS = {"free motion": "#e8f0fa", "motion with force": "#fdf0dc", "force without motion": "#e9f6e9",
                 "rest": "#f4f4f4", "motion": "#e8f0fa"}


PLOT_MAX_POINTS = 20000  # longer runs are drawn from every k-th frame


def pyplot():
    """matplotlib.pyplot on the file backend (Agg), imported when a figure is drawn: a
    second of start-up that commands drawing nothing do not pay."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


STRICT_LAYOUT_ENV = "MJFINGER_STRICT_FIGURES"
"""Set to 1 (the test suite does, for itself and the commands it runs): a figure whose
text leaves the canvas or whose legend covers a curve raises FigureLayoutError; without
it such a figure is saved with a warning line (a run is never lost to a figure)."""


class FigureLayoutError(RuntimeError):
    """A figure with text outside its canvas or a legend over its data (a bug of mjfinger)."""


def _drawn_texts(fig) -> list:
    """The texts a reader sees: figure texts, titles, axis labels, the tick labels of ticks
    inside the view, legend entries (not the tick labels matplotlib keeps off the view)."""
    texts = list(fig.texts)
    for ax in fig.axes:
        texts += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label]
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks():
                if lo - 1e-12 * max(1.0, abs(hi)) <= tick.get_loc() <= hi + 1e-12 * max(1.0, abs(hi)):
                    texts += [tick.label1, tick.label2]
        if ax.get_legend() is not None:
            texts += list(ax.get_legend().get_texts())
    return [t for t in texts if t.get_visible() and str(t.get_text()).strip()]


def layout_problems(fig) -> list[str]:
    """What a reader would see wrong in a drawn figure: a text (title, label, legend entry)
    reaching outside the canvas, or a legend lying over a point of a curve. The figure is
    laid out, not rasterised (draw_without_rendering: the text extents are the renderer's
    own), so the check costs no extra render of the figure that is then saved."""
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    W, H = fig.bbox.width, fig.bbox.height
    out = []
    for text in _drawn_texts(fig):
        bb = text.get_window_extent(renderer)
        if bb.x0 < -1 or bb.y0 < -1 or bb.x1 > W + 1 or bb.y1 > H + 1:
            out.append(f"text {str(text.get_text())[:50]!r} leaves the {W:.0f}x{H:.0f} px canvas")
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None:
            continue
        box = legend.get_window_extent(renderer)
        for line in ax.get_lines():
            x, y = (np.asarray(v, dtype=float) for v in line.get_data())
            if not len(x):
                continue
            xy = ax.transData.transform(np.column_stack([x, y]))
            inside = (xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1)
            if np.any(inside):
                out.append(f"the legend of {ax.get_title() or ax.get_ylabel()!r} covers the curve {line.get_label()!r}")
                break
    return out


def wrap_title(text: str, fig, fontsize: float = 10.0) -> str:
    """A title broken into lines that fit the figure's width (about 0.55 em per character)."""
    width = max(20, int(fig.get_figwidth() * 72 / (0.62 * fontsize)) - 6)
    return "\n".join(textwrap.wrap(text, width)) if len(text) > width else text


def legend_outside(ax, phases_shown=None, **kw):
    """The axes' legend to the right of its plot area (never over a curve), with a key to
    the phase shading when phases_shown lists the (name, start, end) spans drawn."""
    from matplotlib.patches import Patch

    handles, labels = ax.get_legend_handles_labels()
    names = [] if phases_shown is None else list(dict.fromkeys(name for name, _, _ in phases_shown))
    handles += [Patch(color=PHASE_COLOURS.get(n, "#f4f4f4"), label=n) for n in names if n not in labels]
    labels += [n for n in names if n not in labels]
    return ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False,
                     fontsize=kw.pop("fontsize", 8), borderaxespad=0.0, **kw)


def finish_figure(fig, path: Path, *, dpi: int = 150, tight: bool = True, rect=None) -> Path:
    """Lay the figure out (tight_layout within rect, unless tight=False: the caller placed
    the axes), check it (layout_problems), save it atomically and close it."""
    plt = pyplot()
    if Path(path).suffix == ".png":
        fig.set_dpi(dpi)  # laid out and checked at the resolution it is saved at (text widths differ)
    if tight:
        fig.tight_layout(**({"rect": rect} if rect is not None else {}))
    problems = layout_problems(fig)
    if problems:
        if os.environ.get(STRICT_LAYOUT_ENV) == "1":
            plt.close(fig)
            raise FigureLayoutError(f"{Path(path).name}: " + "; ".join(problems))

        print(f"warning: {Path(path).name}: " + "; ".join(problems), file=sys.stderr)
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, format=Path(path).suffix.lstrip(".") or "png", **({"dpi": dpi} if Path(path).suffix == ".png" else {}))
    plt.close(fig)
    return Path(path)


def phases(fr: dict[str, np.ndarray], *, force_tol: float = 1e-3, speed_tol_deg_s: float = 1.0) -> list[tuple[str, float, float]]:
    """Contiguous phases from the data: moving or not, loaded or not."""
    t = fr["t_s"]
    q = column_block(fr, "q_deg")
    speed = np.max(np.abs(np.gradient(q, t, axis=0)), axis=1)
    loaded = np.sqrt(fr["tip_fx_N"] ** 2 + fr["tip_fy_N"] ** 2 + fr["tip_fz_N"] ** 2) > force_tol
    moving = speed > speed_tol_deg_s
    label = np.where(moving & ~loaded, "free motion", np.where(moving & loaded, "motion with force",
                                                               np.where(loaded, "force without motion", "rest")))
    out, start = [], 0
    for i in range(1, len(t) + 1):
        if i == len(t) or label[i] != label[start]:
            out.append((str(label[start]), float(t[start]), float(t[i - 1])))
            start = i
    return out


def _shade(ax, ph, legend=False):
    """Shade each phase from its first frame to the next phase's first frame (no white
    gap of one frame interval between them)."""
    seen = set()
    for k, (name, a, b) in enumerate(ph):
        end = ph[k + 1][1] if k + 1 < len(ph) else b
        ax.axvspan(a, end, color=PHASE_COLOURS.get(name, "#f4f4f4"), zorder=0, lw=0,
                   label=name if legend and name not in seen else None)
        seen.add(name)


def _colour(t):
    return TENDON_RGBA[t]


# Line styles that tell apart the tendons drawn in near colours: the second of each pair
# (FDS/FDP, EC/EI, RI/UI, RB/UB) dashed, and ES and LU, which run beside the bands, dash-dotted.
TENDON_LINESTYLES = {"FDS": "-", "FDP": "--", "EC": "-", "EI": "--", "RI": "-", "UI": "--", "LU": "-.",
                     "ES": "-.", "TE": "-", "RB": "-", "UB": "--"}
AXIS_COLOURS = {"x": "#d9261a", "y": "#1a8c99", "z": "#2645e6"}  # the video's triad: x red, y teal, z blue


FIGURE_FORMATS = ("png", "svg", "pdf")


def run_figure_count(res) -> int:
    """How many figures write_run_figures draws for a run (res: a RunResult): six, and the
    muscles' with model.muscles = hill."""
    return 7 if res.muscles is not None else 6


def _inputs_figure(plt, t, fr, ph, named):
    """inputs (Fig. 3): joint angles and the fingertip force."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8.5, 5.5), sharex=True)
    _shade(a1, ph)
    for j, ls in zip(JOINTS, ["-", ":", "--", "-."]):
        a1.plot(t, fr[f"{j}_deg"], ls, color="k", label=j)
    a1.set_ylabel("joint angle [deg]")
    legend_outside(a1, ph)
    a1.set_title(wrap_title(named("inputs"), fig))
    _shade(a2, ph)
    fmag = np.sqrt(fr["tip_fx_N"] ** 2 + fr["tip_fy_N"] ** 2 + fr["tip_fz_N"] ** 2)
    a2.plot(t, fmag, color="0.75", lw=4, label="|F| tip", zorder=1)  # wide and pale: a component on it stays seen
    for c, ls, what in zip(("x", "y", "z"), ("-", "--", "-."), ("distal", "radial", "up")):
        a2.plot(t, fr[f"tip_f{c}_N"], ls, color=AXIS_COLOURS[c], lw=1.3, label=f"tip_f{c} (+ {what})", zorder=2)
    a2.set_ylabel("force ON the fingertip [N]\n(world: z up, y radial)")
    a2.set_xlabel("time [s]")
    legend_outside(a2)
    return fig


def _excursions_figure(plt, t, fr, ph, named):
    """excursions (Fig. 5), and below them the extensor mechanism's bands and TE against
    ES: within a few millimetres of ES's, they would be one line on the upper scale."""
    fig, (ax, rel) = plt.subplots(2, 1, figsize=(8.5, 6.5), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    _shade(ax, ph)
    for tn in TENDONS:
        ax.plot(t, fr[f"E_{tn}_mm"], TENDON_LINESTYLES[tn], color=_colour(tn), label=tn)
    ax.set_ylabel("excursion [mm]\n(+ = shortening)")
    legend_outside(ax, ph)
    ax.set_title(wrap_title(named("tendon excursions"), fig))
    _shade(rel, ph)
    for tn in ("RB", "UB", "TE"):
        rel.plot(t, fr[f"E_{tn}_mm"] - fr["E_ES_mm"], TENDON_LINESTYLES[tn], color=_colour(tn), label=f"{tn} - ES")
    rel.set_ylabel("against ES [mm]")
    rel.set_xlabel("time [s]")
    legend_outside(rel)
    return fig


def _forces_figure(plt, t, fr, ph, named):
    """tendon forces (Figs. 6, 9, 10)."""
    fig, axes = plt.subplots(2, 1, figsize=(8.5, 6.5), sharex=True)
    groups = [("extrinsic muscles", ("FDS", "FDP", "EC", "EI")), ("intrinsics and bands", ("RI", "UI", "LU", "ES", "TE", "RB", "UB"))]
    for k, (ax, (name, ts)) in enumerate(zip(axes, groups)):
        _shade(ax, ph)
        for tn in ts:
            ax.plot(t, fr[f"F_{tn}_N"], TENDON_LINESTYLES[tn], color=_colour(tn), label=tn)
        ax.set_ylabel("tension [N]")
        ax.set_title(name, fontsize=9)
        legend_outside(ax, ph if k == 0 else None)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(wrap_title(named("tendon forces"), fig))
    return fig


def _alphas_figure(plt, t, fr, ph, named):
    """alphas (Fig. 7)."""
    fig, ax = plt.subplots(figsize=(8.5, 3.8))
    _shade(ax, ph)
    for a, c in zip(("LU", "UI", "LE"), (_colour("LU"), _colour("UI"), _colour("EC"))):
        ax.plot(t, fr[f"alpha_{a}"], color=c, label=f"alpha_{a}")
    ax.set_ylabel("alpha [-]")
    ax.set_xlabel("time [s]")
    ax.set_ylim(-0.05, 1.05)
    legend_outside(ax, ph)
    ax.set_title(wrap_title(named("alpha coefficients (eq. 14)"), fig))
    return fig


def _joint_forces_figure(plt, t, fr, ph, named):
    """joint forces (Fig. 8)."""
    fig, ax = plt.subplots(figsize=(8.5, 3.8))
    _shade(ax, ph)
    for r, ls in zip(("MP", "PIP", "DIP"), ("-", "--", ":")):
        ax.plot(t, fr[f"reaction_{r}_N"], ls, color="k", label=r)
    ax.set_ylabel("joint reaction force [N]")
    ax.set_xlabel("time [s]")
    legend_outside(ax, ph)
    ax.set_title(wrap_title(named("joint forces"), fig))
    return fig


def _joint_moments_figure(plt, t, fr, ph, named):
    """joint moments: the net moment at each joint that the tendons carry (tau, the
    inverse dynamics with the fingertip load), one panel per joint."""
    fig, axes = plt.subplots(4, 1, figsize=(8.5, 7.5), sharex=True)
    words = {"mp_flex": "MP flexion", "mp_add": "MP adduction", "pip": "PIP flexion", "dip": "DIP flexion"}
    for k, (ax, j) in enumerate(zip(axes, JOINTS)):
        _shade(ax, ph)
        ax.axhline(0.0, color="0.6", lw=0.8, zorder=1)
        ax.plot(t, fr[f"tau_{j}_Nm"], color="k", label=f"{j}: + {words[j]}")
        ax.set_ylabel("[N m]")
        legend_outside(ax, ph if k == 0 else None)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(wrap_title(named("joint moments the tendons carry (inverse dynamics)"), fig))
    return fig


def _muscles_figure(plt, t, fr, ph, named):
    """muscles (model.muscles = hill): activation, and the excitation that reaches it."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8.5, 6), sharex=True)
    a2.axhspan(0, 1, color="0.9", zorder=0, label="realisable 0..1")
    for ax, col, label in ((a1, "a", "activation a [-]"), (a2, "u", "excitation u [-]")):
        _shade(ax, ph)
        for mu in MUSCLES:
            ax.plot(t, fr[f"{col}_{mu}"], TENDON_LINESTYLES[mu], color=_colour(mu), label=mu)
        ax.set_ylabel(label)
        legend_outside(ax, ph if ax is a1 else None)
    a2.set_xlabel("time [s]")
    a1.set_title(wrap_title(named("Hill muscles (outside the grey band: faster than the activation dynamics allow)"),
                            fig, 9), fontsize=9)
    return fig


RUN_FIGURES = (("inputs", _inputs_figure), ("excursions", _excursions_figure), ("tendon_forces", _forces_figure),
               ("joint_moments", _joint_moments_figure), ("alphas", _alphas_figure),
               ("joint_forces", _joint_forces_figure), ("muscles", _muscles_figure))
_FIGURE_JOB: dict = {}  # what forked figure workers inherit (write_run_figures)


def _draw_figures(names: list[str]) -> list[Path]:
    """Draw and save the named run figures from _FIGURE_JOB (in this process or a forked one)."""
    job = _FIGURE_JOB
    plt, draw = pyplot(), dict(RUN_FIGURES)
    out = []
    for name in names:
        fig = draw[name](plt, job["t"], job["fr"], job["ph"], job["named"])
        out.append(finish_figure(fig, job["out_dir"] / f"{name}.{job['fmt']}"))
    return out


def write_run_figures(frames_csv: Path, out_dir: Path, *, title: str = "", fmt: str = "png", tick=None,
                      workers: int = 1) -> list[Path]:
    """The run's figures in out_dir as fmt (png, or svg / pdf for papers: vector, no dpi).
    Legends stand to the right of the curves with a key to the phase shading; long titles
    wrap; every figure is checked by finish_figure before it is saved. workers > 1 (on
    Linux): the figures are drawn by that many processes forked from this one (matplotlib
    holds the GIL; each figure is about a second), the same files."""
    if fmt not in FIGURE_FORMATS:
        raise ValueError(f"figure format {fmt!r}: expected one of {FIGURE_FORMATS}")
    pyplot()  # imported (a second) before any worker is forked: they inherit it
    n = count_frames(Path(frames_csv))
    stride = max(1, -(-n // PLOT_MAX_POINTS))
    fr = read_frames(Path(frames_csv), stride=stride)
    if stride > 1:
        title = f"{title} (every {stride}th of {n} frames)".strip()
    names = [name for name, _ in RUN_FIGURES if name != "muscles" or np.any(np.isfinite(fr[f"u_{MUSCLES[0]}"]))]
    _FIGURE_JOB.update(t=fr["t_s"], fr=fr, ph=phases(fr), out_dir=Path(out_dir), fmt=fmt,
                       named=lambda what: f"{title}: {what}" if title else what)
    workers = min(workers, len(names)) if sys.platform.startswith("linux") else 1
    try:
        if workers <= 1:
            paths = []
            for name in names:
                paths += _draw_figures([name])
                if tick is not None:
                    tick()
            return paths
        groups = [names[k::workers] for k in range(workers)]  # round-robin: the heavy figures spread
        with cf.ProcessPoolExecutor(max_workers=workers - 1, mp_context=multiprocessing.get_context("fork"),
                                    initializer=worker_start) as pool:  # (Ctrl-C is the parent's: no worker traceback)
            futures = [submit_held(pool, _draw_figures, g) for g in groups[1:]]
            raise_if_interrupted()  # an interrupt that landed in the fork's hooks was dropped there
            mine = _draw_figures(groups[0])  # this process draws a share too
            done = {0: mine}
            for k, fut in enumerate(futures, start=1):
                done[k] = fut.result()
        if tick is not None:
            for _ in names:
                tick()
        by_name = {p.stem: p for paths in done.values() for p in paths}
        return [by_name[name] for name in names]
    finally:
        _FIGURE_JOB.clear()


def write_replay_figure(res, path: Path) -> Path:
    """replay.png: prescribed and replayed joint angles and fingertip force (res: a
    mjfinger.dynamics.replay.ReplayResult)."""
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8.5, 5.5), sharex=True)
    for i, (j, ls) in enumerate(zip(JOINTS, ["-", ":", "--", "-."])):
        a1.plot(res.t, np.degrees(res.q_ref[:, i]), ls, color="0.6", lw=3, label=f"{j} prescribed")
        a1.plot(res.t, np.degrees(res.q[:, i]), ls, color="k", lw=1, label=f"{j} replayed")
    a1.set_ylabel("joint angle [deg]")
    legend_outside(a1, fontsize=7)
    mt = res.metrics
    a1.set_title(wrap_title(f"replay ({mt['mode']}): angle error RMS {mt['rms_deg']:.2g} deg, max {mt['max_deg']:.2g} deg",
                            fig), fontsize=10)
    a2.plot(res.t, np.linalg.norm(res.tip_force_ref, axis=1), color="0.6", lw=3, label="|F| inverse run")
    a2.plot(res.t, np.linalg.norm(res.tip_force, axis=1), color="k", lw=1, label="|F| replayed")
    a2.set_ylabel("force ON the fingertip [N]\n(world: z up, y radial)")
    a2.set_xlabel("time [s]")
    legend_outside(a2)
    return finish_figure(fig, path)


SWEEP_MAX_PANELS = 15  # the most influential swept keys shown; any more are named in the title and in cases.csv


def sweep_influence(keys: list[str], cases: list[dict], ok: list[int], records: dict[int, dict]) -> list[tuple]:
    """The swept numeric parameters ranked by influence on the peak muscle forces:
    [(key, effect_N, muscle)], largest first. effect_N is the change in a muscle's peak
    tension across the parameter's sampled range that a linear least-squares fit of the
    peaks on all the parameters together gives (|slope| x range, the largest over the
    muscles, named); with fewer cases than parameters + 2, each parameter is fitted
    alone. A parameter that does not vary has effect 0."""
    X = np.array([[float(cases[i][k]) for k in keys] for i in ok])
    span = np.ptp(X, axis=0) if len(ok) else np.zeros(len(keys))
    varies = span > 0
    effects = np.zeros((len(keys), len(MUSCLES)))
    Y = np.array([[float(records[i]["peaks"].get(mu, np.nan)) for mu in MUSCLES] for i in ok])
    for m in range(len(MUSCLES)):
        y = Y[:, m]
        good = np.isfinite(y)
        cols = np.flatnonzero(varies)
        if good.sum() >= len(cols) + 2:
            A = np.column_stack([X[good][:, cols], np.ones(good.sum())])
            beta = np.linalg.lstsq(A, y[good], rcond=None)[0][:-1]
            effects[cols, m] = np.abs(beta) * span[cols]
        else:
            for c in cols:
                if good.sum() >= 2:
                    slope = np.polyfit(X[good, c], y[good], 1)[0]
                    effects[c, m] = abs(slope) * span[c]
    best = effects.argmax(axis=1)
    ranked = [(k, float(effects[n, best[n]]), MUSCLES[best[n]]) for n, k in enumerate(keys)]
    return sorted(ranked, key=lambda r: -r[1])


def write_sweep_figure(out_dir: Path, keys: list[str], cases: list[dict], records: dict[int, dict]) -> Path | None:
    """DIR/sweep.png of a batch: the peak force of each muscle tendon against each swept
    parameter, one panel per parameter, ranked by influence (sweep_influence, said in each
    panel's title); a line through the cases of a one-parameter grid, points otherwise;
    failed cases marked on the axis. None when no case succeeded or no swept value is a
    number."""
    plt = pyplot()
    ok = [i for i, r in records.items() if r.get("status") == "ok"]
    num_keys = [k for k in keys if all(_is_number(cases[i].get(k)) for i in records)]
    if not ok or not num_keys:
        return None
    ranked = sweep_influence(num_keys, cases, ok, records)
    shown = ranked[:SWEEP_MAX_PANELS]
    cols = min(3, len(shown))
    rows = -(-len(shown) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(max(8.5, 3.6 * cols + 1.6), max(4.5, 3.0 * rows + 0.8)), squeeze=False)
    line = len(keys) == 1
    for rank, (ax, (key, effect, muscle)) in enumerate(zip(axes.flat, shown), start=1):
        x = np.array([float(cases[i][key]) for i in ok])
        order = np.argsort(x)
        for mu in MUSCLES:
            y = np.array([float(records[i]["peaks"].get(mu, np.nan)) for i in ok])
            if line:
                ax.plot(x[order], y[order], TENDON_LINESTYLES[mu], marker="o", ms=3, color=_colour(mu), label=mu)
            else:
                ax.scatter(x, y, s=6, color=_colour(mu), label=mu)
        bad = [float(cases[i][key]) for i, r in records.items() if r.get("status") != "ok"]
        if bad:
            ax.plot(bad, np.zeros(len(bad)), "x", color="k", label="failed case")
        ax.set_title(f"#{rank}: {effect:.2g} N over its range ({muscle})", fontsize=8)
        ax.set_xlabel(key, fontsize=8)
        ax.set_ylabel("peak tension [N]", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(shown):]:
        ax.axis("off")
    legend_outside(axes.flat[cols - 1], fontsize=7)
    left = [k for k, _, _ in ranked[SWEEP_MAX_PANELS:]]
    more = f"; not shown (least influence): {', '.join(left)}" if left else ""
    fig.suptitle(wrap_title(f"sweep: peak muscle tendon forces over {len(ok)} of {len(cases)} cases, the parameters "
                            f"ranked by influence (the change in a peak across the parameter's range, a linear fit "
                            f"on all of them){more}", fig), fontsize=10)
    return finish_figure(fig, Path(out_dir) / "sweep.png")


def _is_number(v) -> bool:
    try:
        return np.isfinite(float(v))
    except (TypeError, ValueError):
        return False
