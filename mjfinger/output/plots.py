"""Figures of a run: pure functions of frames.csv. One colour per tendon everywhere.

inputs.png (paper Fig. 3), excursions.png (Fig. 5), tendon_forces.png (Figs. 6, 9, 10),
alphas.png (Fig. 7), joint_forces.png (Fig. 8); phases shaded when they can be told
from the data (free motion, motion with external force, force without motion).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mjfinger import JOINTS, MUSCLES, TENDONS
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
    seen = set()
    for name, a, b in ph:
        ax.axvspan(a, b, color=PHASE_COLOURS.get(name, "#f4f4f4"), zorder=0,
                   label=name if legend and name not in seen else None)
        seen.add(name)


def _colour(t):
    return TENDON_RGBA[t]


FIGURE_FORMATS = ("png", "svg", "pdf")


def write_run_figures(frames_csv: Path, out_dir: Path, *, title: str = "", fmt: str = "png") -> list[Path]:
    """The run's figures in out_dir as fmt (png, or svg / pdf for papers: vector, no dpi)."""
    plt = pyplot()
    if fmt not in FIGURE_FORMATS:
        raise ValueError(f"figure format {fmt!r}: expected one of {FIGURE_FORMATS}")
    n = count_frames(Path(frames_csv))
    stride = max(1, -(-n // PLOT_MAX_POINTS))
    fr = read_frames(Path(frames_csv), stride=stride)
    if stride > 1:
        title = f"{title} (every {stride}th of {n} frames)".strip()
    t = fr["t_s"]
    ph = phases(fr)
    out_dir = Path(out_dir)
    paths = []

    def save(fig, name):
        fig.tight_layout()
        p = out_dir / Path(name).with_suffix("." + fmt)
        fig.savefig(p, dpi=110) if fmt == "png" else fig.savefig(p)
        plt.close(fig)
        paths.append(p)

    # inputs (Fig. 3)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    _shade(a1, ph, legend=True)
    for j, ls in zip(JOINTS, ["-", ":", "--", "-."]):
        a1.plot(t, fr[f"{j}_deg"], ls, color="k", label=j)
    a1.set_ylabel("joint angle [deg]")
    a1.legend(fontsize=8, ncol=3)
    a1.set_title(f"{title}: inputs" if title else "inputs")
    _shade(a2, ph)
    fmag = np.sqrt(fr["tip_fx_N"] ** 2 + fr["tip_fy_N"] ** 2 + fr["tip_fz_N"] ** 2)
    a2.plot(t, fmag, color="k", label="|F| tip")
    for c, ls in zip(("tip_fx_N", "tip_fy_N", "tip_fz_N"), (":", "-.", "--")):
        a2.plot(t, fr[c], ls, color="0.4", lw=1, label=c.replace("_N", ""))
    a2.set_ylabel("fingertip force [N]")
    a2.set_xlabel("time [s]")
    a2.legend(fontsize=8, ncol=4)
    save(fig, "inputs.png")

    # excursions (Fig. 5)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    _shade(ax, ph)
    for tn in TENDONS:
        ax.plot(t, fr[f"E_{tn}_mm"], color=_colour(tn), label=tn)
    ax.set_ylabel("excursion [mm] (+ = shortening)")
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=8, ncol=6)
    ax.set_title(f"{title}: tendon excursions")
    save(fig, "excursions.png")

    # tendon forces (Figs. 6, 9, 10)
    fig, axes = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True)
    groups = [("extrinsic muscles", ("FDS", "FDP", "EC", "EI")), ("intrinsics and bands", ("RI", "UI", "LU", "ES", "TE", "RB", "UB"))]
    for ax, (name, ts) in zip(axes, groups):
        _shade(ax, ph)
        for tn in ts:
            ax.plot(t, fr[f"F_{tn}_N"], color=_colour(tn), label=tn, ls="--" if tn == "UB" else "-")
        ax.set_ylabel("tension [N]")
        ax.set_title(name, fontsize=9)
        ax.legend(fontsize=8, ncol=4)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{title}: tendon forces" if title else "tendon forces")
    save(fig, "tendon_forces.png")

    # alphas (Fig. 7)
    fig, ax = plt.subplots(figsize=(7, 3.8))
    _shade(ax, ph)
    for a, c in zip(("LU", "UI", "LE"), (_colour("LU"), _colour("UI"), _colour("EC"))):
        ax.plot(t, fr[f"alpha_{a}"], color=c, label=f"alpha_{a}")
    ax.set_ylabel("alpha [-]")
    ax.set_xlabel("time [s]")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=8)
    ax.set_title(f"{title}: alpha coefficients (eq. 14)")
    save(fig, "alphas.png")

    # joint forces (Fig. 8)
    fig, ax = plt.subplots(figsize=(7, 3.8))
    _shade(ax, ph)
    for r, ls in zip(("MP", "PIP", "DIP"), ("-", "--", ":")):
        ax.plot(t, fr[f"reaction_{r}_N"], ls, color="k", label=r)
    ax.set_ylabel("joint reaction force [N]")
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=8)
    ax.set_title(f"{title}: joint forces")
    save(fig, "joint_forces.png")

    # muscles (model.muscles = hill): activation, and the excitation that reaches it
    if np.any(np.isfinite(fr[f"u_{MUSCLES[0]}"])):
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        for ax, col, label in ((a1, "a", "activation a [-]"), (a2, "u", "excitation u [-]")):
            _shade(ax, ph)
            for mu in MUSCLES:
                ax.plot(t, fr[f"{col}_{mu}"], color=_colour(mu), label=mu)
            ax.set_ylabel(label)
            ax.legend(fontsize=8, ncol=7)
        a2.axhspan(0, 1, color="0.9", zorder=0, label="realisable 0..1")
        a2.set_xlabel("time [s]")
        a1.set_title(f"{title}: Hill muscles (outside the grey band: faster than the activation dynamics allow)"
                     if title else "Hill muscles", fontsize=9)
        save(fig, "muscles.png")
    return paths


SWEEP_MAX_PANELS = 9  # the first swept keys shown; the rest are in cases.csv


def write_sweep_figure(out_dir: Path, keys: list[str], cases: list[dict], records: dict[int, dict]) -> Path | None:
    """DIR/sweep.png of a batch: the peak force of each muscle tendon against each swept
    parameter, one panel per parameter (a line through the cases of a one-parameter grid,
    points otherwise); failed cases marked on the axis. None when no case succeeded or no
    swept value is a number."""
    plt = pyplot()
    ok = [i for i, r in records.items() if r.get("status") == "ok"]
    num_keys = [k for k in keys if all(_is_number(cases[i].get(k)) for i in records)]
    if not ok or not num_keys:
        return None
    shown = num_keys[:SWEEP_MAX_PANELS]
    cols = min(3, len(shown))
    rows = -(-len(shown) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    line = len(keys) == 1
    for ax, key in zip(axes.flat, shown):
        x = np.array([float(cases[i][key]) for i in ok])
        order = np.argsort(x)
        for mu in MUSCLES:
            y = np.array([float(records[i]["peaks"].get(mu, np.nan)) for i in ok])
            if line:
                ax.plot(x[order], y[order], "-o", ms=3, color=_colour(mu), label=mu)
            else:
                ax.scatter(x, y, s=6, color=_colour(mu), label=mu)
        bad = [float(cases[i][key]) for i, r in records.items() if r.get("status") != "ok"]
        if bad:
            ax.plot(bad, np.zeros(len(bad)), "x", color="k", label="failed case")
        ax.set_xlabel(key, fontsize=8)
        ax.set_ylabel("peak tension [N]", fontsize=8)
    for ax in list(axes.flat)[len(shown):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, ncol=2)
    more = f"; {len(num_keys) - len(shown)} more parameters in cases.csv" if len(num_keys) > len(shown) else ""
    fig.suptitle(f"sweep: peak muscle tendon forces over {len(ok)} of {len(cases)} cases{more}", fontsize=10)
    fig.tight_layout()

    path = Path(out_dir) / "sweep.png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
    return path


def _is_number(v) -> bool:
    try:
        return np.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def capability_figure(rep: dict, path) -> None:
    """The polytope in 3-D and its sections through the origin in the three world planes."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = pyplot()

    V = np.array(rep["vertices_N"])
    fig = plt.figure(figsize=(12, 4.2))
    ax = fig.add_subplot(1, 4, 1, projection="3d")
    polys = []
    for facet, nrm in zip(rep["facets"], rep["facet_normals"]):
        pts = V[facet]
        c = pts.mean(axis=0)
        n = np.array(nrm)
        u = pts[0] - c
        u /= np.linalg.norm(u) + 1e-12
        w = np.cross(n, u)
        order = np.argsort(np.arctan2((pts - c) @ w, (pts - c) @ u))
        polys.append(pts[order])
    ax.add_collection3d(Poly3DCollection(polys, facecolor=(0.3, 0.55, 0.85, 0.35), edgecolor="k", linewidths=0.3))
    lo, hi = V.min(axis=0), V.max(axis=0)
    half = float(np.max(hi - lo)) / 2 * 1.05  # equal scales: the shape is not distorted
    mid = (lo + hi) / 2
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_xlabel("x [N]")
    ax.set_ylabel("y [N]")
    ax.set_zlabel("z [N]")
    ax.set_title(f"feasible force set\n{rep['n_vertices']} vertices, volume {rep['volume_N3']:.3g} N^3", fontsize=9)
    normals, offsets = np.array(rep["facet_normals"]), np.array(rep["facet_offsets_N"])
    for k, (i, j, name) in enumerate(((0, 1, "z = 0"), (0, 2, "y = 0"), (1, 2, "x = 0"))):
        a = fig.add_subplot(1, 4, k + 2)
        th = np.linspace(0, 2 * np.pi, 721)
        rad = []
        for t in th:  # the section's boundary: the largest r along each in-plane ray
            d = np.zeros(3)
            d[i], d[j] = np.cos(t), np.sin(t)
            den = normals @ d
            with np.errstate(divide="ignore"):
                r = np.where(den > 1e-12, offsets / den, np.inf)
            rad.append(float(np.min(r)))
        rad = np.array(rad)
        a.fill(rad * np.cos(th), rad * np.sin(th), color=(0.3, 0.55, 0.85, 0.35), edgecolor="k", lw=0.8)
        a.plot(0, 0, "k+")
        a.set_aspect("equal")
        a.set_xlabel("xyz"[i] + " [N]")
        a.set_ylabel("xyz"[j] + " [N]")
        a.set_title(f"section {name}", fontsize=9)
        a.grid(alpha=0.3)
    fig.suptitle(f"fingertip force capability at {', '.join(f'{k} {v:.0f}' for k, v in rep['posture_deg'].items())} deg "
                 f"({rep['source']} moment arms)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
