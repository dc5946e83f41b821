"""Figures of the fingertip's feasible force set (mjfinger capability, docs/capability.md,
docs/transfers.md): the polytope in 3-D, its sections through the origin in the world
planes with the largest force along each anatomical direction marked, and a lesion's
sets beside the intact finger's."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mjfinger.output.plots import finish_figure, pyplot, wrap_title


def _section_polygon(normals: np.ndarray, offsets: np.ndarray, i: int, j: int) -> np.ndarray | None:
    """The section of the polytope {f: normals f <= offsets} by the plane through the
    origin spanned by world axes i and j: its vertices (K, 2) in order, or None where the
    plane misses the set (a lesioned set need not hold the origin)."""
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    A = normals[:, [i, j]]
    norms = np.linalg.norm(A, axis=1)
    keep = norms > 1e-12
    if np.any(~keep & (offsets < -1e-9)):  # a facet parallel to the plane that excludes it
        return None
    A, b, norms = A[keep], offsets[keep], norms[keep]
    res = linprog([0, 0, -1], A_ub=np.column_stack([A, norms]), b_ub=b, bounds=[(None, None)] * 2 + [(0, None)],
                  method="highs")
    if res.status != 0 or res.x[2] <= 1e-9:
        return None
    pts = HalfspaceIntersection(np.column_stack([A, -b]), res.x[:2]).intersections
    hull = ConvexHull(pts)
    return pts[hull.vertices]


def _facet_polygons(V: np.ndarray, facets, normals) -> list[np.ndarray]:
    polys = []
    for facet, nrm in zip(facets, normals):
        pts = V[facet]
        c = pts.mean(axis=0)
        u = pts[0] - c
        u /= np.linalg.norm(u) + 1e-12
        w = np.cross(np.array(nrm), u)
        polys.append(pts[np.argsort(np.arctan2((pts - c) @ w, (pts - c) @ u))])
    return polys


def capability_figure(rep: dict, path) -> None:
    """The polytope in 3-D and its sections through the origin in the three world planes;
    with a lesion (mjfinger.study.lesions), the intact finger's set beside it (grey, dashed)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = pyplot()
    lesion = rep.get("lesion")
    intact = lesion["intact"] if lesion and lesion.get("intact") else None
    sets = []  # (vertices, facets, normals, offsets, face colour, label)
    if intact:
        sets.append((np.array(intact["vertices_N"]), intact["facets"], np.array(intact["facet_normals"]),
                     np.array(intact["facet_offsets_N"]), (0.6, 0.6, 0.6, 0.15), "intact"))
    if rep.get("vertices_N"):
        sets.append((np.array(rep["vertices_N"]), rep["facets"], np.array(rep["facet_normals"]),
                     np.array(rep["facet_offsets_N"]), (0.3, 0.55, 0.85, 0.35), "lesioned" if lesion else "feasible set"))
    fig = plt.figure(figsize=(10, 9))
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    for V, facets, normals, _, colour, _ in sets:
        ax.add_collection3d(Poly3DCollection(_facet_polygons(V, facets, normals), facecolor=colour, edgecolor="k",
                                             linewidths=0.3))
    allV = np.vstack([s_[0] for s_ in sets])
    lo, hi = allV.min(axis=0), allV.max(axis=0)
    half = float(np.max(hi - lo)) / 2 * 1.05  # equal scales: the shape is not distorted
    mid = (lo + hi) / 2
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    for axis in "xyz":
        getattr(ax, f"set_{axis}label")(f"{axis} [N]", fontsize=8, labelpad=2)
    ax.tick_params(labelsize=7, pad=0)
    if lesion:
        kept = lesion["volume_ratio"]
        ax.set_title(f"{lesion['description']}\nvolume kept {100 * kept:.1f}% (grey, dashed: intact)" if kept is not None
                     else lesion["description"], fontsize=8)
    else:
        ax.set_title(f"feasible force set\n{rep['n_vertices']} vertices, volume {rep['volume_N3']:.3g} N^3", fontsize=9)
    for k, (i, j, name) in enumerate(((0, 2, "y = 0 (sagittal)"), (0, 1, "z = 0 (horizontal)"),
                                      (1, 2, "x = 0 (across the finger)"))):
        a = fig.add_subplot(2, 2, k + 2)
        for _, _, normals, offsets, colour, label in sets:
            poly = _section_polygon(normals, offsets, i, j)
            if poly is None:
                continue
            closed = np.vstack([poly, poly[:1]])
            if label == "intact":
                a.plot(closed[:, 0], closed[:, 1], "--", color="0.4", lw=0.9)
            else:
                a.fill(poly[:, 0], poly[:, 1], color=colour, edgecolor="k", lw=0.8)
        a.plot(0, 0, "k+")
        _mark_directions(a, rep.get("directions") or {}, i, j)
        a.set_aspect("equal", adjustable="datalim")
        a.set_xlabel(f"{'xyz'[i]} [N] ({AXIS_WORDS[i]})", fontsize=9)
        a.set_ylabel(f"{'xyz'[j]} [N] ({AXIS_WORDS[j]})", fontsize=9)
        a.set_title(f"section {name}", fontsize=9)
        a.tick_params(labelsize=8)
        a.grid(alpha=0.3)
    fig.suptitle(wrap_title(f"force OF the fingertip the finger can produce at "
                            f"{', '.join(f'{k} {v:.0f}' for k, v in rep['posture_deg'].items())} deg ({rep['source']} "
                            "moment arms); arrows: the largest force along each anatomical direction in the section's plane",
                            fig), fontsize=10)
    finish_figure(fig, Path(path))


AXIS_WORDS = ("+ the way the hand points", "+ radial", "+ up")  # the world axes (docs/interface.md)
DIRECTION_RGB = {"palmar": "#b2182b", "dorsal": "#2166ac", "distal": "#1b7837", "proximal": "#762a83",
                 "radial": "#e08214", "ulnar": "#35978f", "pad_normal": "#4d4d4d"}


def _mark_directions(a, directions: dict, i: int, j: int, *, in_plane: float = 0.05) -> None:
    """Arrows from the origin along each named direction that lies in the section's plane
    (its out-of-plane component under `in_plane`), as long as its largest force, labelled
    with its name and force beside its middle (inside the section); a direction equal to
    one drawn (pad_normal at a level pad) is named with it."""
    drawn: list[tuple[np.ndarray, object]] = []
    for name, row in directions.items():
        d = np.asarray(row.get("direction_world", (0, 0, 0)), dtype=float)
        force = row.get("max_force_N")
        if force is None or not np.isfinite(force) or abs(d[3 - i - j]) > in_plane:
            continue
        tip = force * d[[i, j]]
        same = next((t for v, t in drawn if np.allclose(v, d, atol=1e-3)), None)
        if same is not None:
            same.set_text(f"{same.get_text()} = {name}")
            continue
        a.annotate("", xy=tip, xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", color=DIRECTION_RGB.get(name, "k"),
                                                               lw=1.4, shrinkA=0, shrinkB=0))
        n = np.array([-tip[1], tip[0]]) / max(float(np.linalg.norm(tip)), 1e-12)  # beside the arrow's middle
        text = a.annotate(f"{name} {force:.1f} N", xy=0.5 * tip, xytext=8 * n, textcoords="offset points", fontsize=8,
                          color=DIRECTION_RGB.get(name, "k"), ha="left" if n[0] >= 0 else "right",
                          va="bottom" if n[1] >= 0 else "top")
        drawn.append((d, text))


def lesion_sections_figure(cases: dict[str, dict], path) -> None:
    """One column per lesion (mjfinger.study.lesions.compare reports): the sections of the
    feasible force set through the origin in the world planes y = 0 (top) and x = 0
    (bottom), the intact set dashed, the lesioned one filled."""
    plt = pyplot()
    n = len(cases)
    fig, axes = plt.subplots(2, n, figsize=(2.4 * n, 5.2), squeeze=False)
    for c, (name, rep) in enumerate(cases.items()):
        intact = rep["lesion"]["intact"]
        for r, (i, j, plane) in enumerate(((0, 2, "y = 0"), (1, 2, "x = 0"))):
            a = axes[r][c]
            poly = _section_polygon(np.array(intact["facet_normals"]), np.array(intact["facet_offsets_N"]), i, j)
            closed = np.vstack([poly, poly[:1]])
            a.plot(closed[:, 0], closed[:, 1], "--", color="0.4", lw=0.8)
            if rep.get("facet_normals"):
                poly = _section_polygon(np.array(rep["facet_normals"]), np.array(rep["facet_offsets_N"]), i, j)
                if poly is not None:
                    a.fill(poly[:, 0], poly[:, 1], color=(0.3, 0.55, 0.85, 0.45), edgecolor="k", lw=0.6)
            a.plot(0, 0, "k+")
            a.set_aspect("equal")
            a.tick_params(labelsize=7)
            a.set_xlabel("xyz"[i] + " [N]", fontsize=7)
            if c == 0:
                a.set_ylabel(f"{plane}: " + "xyz"[j] + " [N]", fontsize=7)
            if r == 0:
                a.set_title(name.replace(" + ", "\n+ "), fontsize=7)
            a.grid(alpha=0.3)
    fig.suptitle("feasible fingertip force sets: intact (dashed) and lesioned (filled)", fontsize=9)
    finish_figure(fig, Path(path))
