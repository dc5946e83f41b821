"""What survives a lesion: the feasible fingertip force set of a model with lost or
transferred muscles (model.lost, model.palsy, model.transfer) beside the intact one.

`mjfinger capability` with a lesion adds a `lesion` block to its JSON (the volume
ratio, each anatomical direction's largest force before and after, the joint
directions no muscle can move any more) and draws both sets in one figure;
`robustness` loses each muscle in turn at a set of postures (the fraction of the
volume kept, the direction maxima). docs/transfers.md is generated from both
(mjfinger.study.transfers_doc).
"""

from __future__ import annotations

import numpy as np

from mjfinger import JOINTS, MUSCLES
from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet
from mjfinger.dynamics.capability import CapabilityProblem, cannot_move, report
from mjfinger.model.lesions import lesion_of

LESION_KEYS = ("model.lost", "model.palsy", "model.transfer")


def intact(params: ParameterSet) -> ParameterSet:
    """params without lost or transferred muscles."""
    return params.with_overrides({"model.lost": "", "model.palsy": "none", "model.transfer": ""}, origin="intact")


def capability_or_none(params: ParameterSet, q: np.ndarray, source: str | None = None) -> tuple[dict, CapabilityProblem | None]:
    """The capability report at q [rad] (4,), or, where no tendon forces hold the posture
    at all (a lesion can take the muscles that the bands' elastic forces of eq. 14 need),
    {'holds_posture': False, 'volume_N3': 0, 'directions': every maximum 0}."""
    try:
        problem = CapabilityProblem(params, q, source=source)
        problem.support(np.array([0.0, 0.0, 1.0]))  # an empty feasible set is an LP failure here
        return {**report(problem, direction=None), "holds_posture": True}, problem
    except UserError as exc:
        names = ("palmar", "dorsal", "radial", "ulnar", "distal", "proximal", "pad_normal")
        return {"holds_posture": False, "why": str(exc), "volume_N3": 0.0,
                "directions": {n: {"max_force_N": 0.0, "binding": []} for n in names}}, None


def compare(params: ParameterSet, q: np.ndarray, source: str | None = None) -> dict:
    """The lesioned model's capability report at q with a 'lesion' block beside the intact one."""
    lesion = lesion_of(params)
    rep, problem = capability_or_none(params, q, source)
    base, _ = capability_or_none(intact(params), q, source)
    dirs = {}
    for name, d in base["directions"].items():
        before, after = d["max_force_N"], rep["directions"][name]["max_force_N"]
        dirs[name] = {"intact_N": before, "lesioned_N": after,
                      "ratio": after / before if before and after is not None else None}
    rep["lesion"] = {"description": lesion.describe(), "lost": sorted(lesion.lost), "transfers": [list(t) for t in lesion.transfers],
                     "holds_posture": rep["holds_posture"], "intact_volume_N3": base["volume_N3"],
                     "volume_ratio": rep["volume_N3"] / base["volume_N3"] if base["volume_N3"] > 0 else None,
                     "directions": dirs, "cannot_move": cannot_move(problem) if problem is not None else "every joint",
                     "intact": {k: base[k] for k in ("vertices_N", "facets", "facet_normals", "facet_offsets_N") if k in base}}
    return rep


def lost_one_each(params: ParameterSet, q: np.ndarray, source: str | None = None) -> tuple[dict, dict[str, dict]]:
    """The intact finger's capability at q [rad] (4,) and, per muscle, the capability with
    that muscle alone lost (capability_or_none reports): what robustness and
    robust_fraction both read."""
    base_params = intact(params)
    base, _ = capability_or_none(base_params, q, source)
    return base, {m: capability_or_none(base_params.with_overrides({"model.lost": m}, origin="robustness"), q, source)[0]
                  for m in MUSCLES}


def robustness_rows(label: str, base: dict, lost: dict[str, dict]) -> list[dict]:
    """The robustness rows of one posture from lost_one_each's (base, lost) (see robustness)."""
    rows = []
    for m, rep in lost.items():
        frac = {n: (rep["directions"][n]["max_force_N"] or 0.0) / d["max_force_N"] if d["max_force_N"] else None
                for n, d in base["directions"].items()}
        rows.append({"posture": label, "lost": m, "holds_posture": rep["holds_posture"],
                     "volume_fraction": rep["volume_N3"] / base["volume_N3"] if base["volume_N3"] > 0 else None,
                     "directions": frac})
    return rows


def robustness(params: ParameterSet, postures_deg: dict[str, list[float]], source: str | None = None) -> list[dict]:
    """Each muscle lost in turn at each posture: rows {'posture', 'lost', 'volume_fraction',
    'directions': {name: fraction of the intact maximum}} (0 where the posture cannot be
    held without the muscle)."""
    rows = []
    for label, q_deg in postures_deg.items():
        rows += robustness_rows(label, *lost_one_each(params, np.radians(q_deg), source))
    return rows


def with_robustness(rep: dict, params: ParameterSet, q: np.ndarray, source: str | None = None) -> dict:
    """rep with `robustness` {'rows': each muscle lost in turn (robustness), 'robust_set':
    robust_fraction} at the posture q [rad] (4,), of the intact finger: the seven
    lost-one-muscle sets computed once for both."""
    sets = lost_one_each(params, q, source)
    return {**rep, "robustness": {"rows": robustness_rows("posture", *sets),
                                  "robust_set": robust_fraction(params, q, source, sets=sets)}}


def report_text(rep: dict) -> str:
    """What `mjfinger capability` prints: the posture, the largest force along a direction
    or the feasible set and its anatomical maxima, and a lesion beside the intact finger."""
    lines = []
    if "posture_deg" in rep:
        p = rep["posture_deg"]
        lines.append(f"source: {rep['source']}, moment-arm data: {rep['moment_arm_data']}   posture (deg): "
                     + ", ".join(f"{j} {p[j]:g}" for j in JOINTS))
    if "direction_world" in rep:
        d = rep["direction_world"]
        name = f"{rep['direction_name']} " if rep.get("direction_name") else ""
        lines.append(f"largest force along {name}({d[0]:.3f}, {d[1]:.3f}, {d[2]:.3f}): {rep['max_force_N']:.2f} N; "
                     f"muscles at their strength: {', '.join(rep['binding']) or 'none'}")
        lines.append(f"(support value along it, max d.f with the force free to point anywhere: {rep['support_N']:.2f} N)")
        lines.append("tendon forces [N]: " + ", ".join(f"{t} {v:.1f}" for t, v in rep["tendon_forces_N"].items()))
        return "\n".join(lines)
    if rep.get("holds_posture", True):
        lines.append(f"feasible force set: {rep['n_vertices']} vertices, {rep['n_facets']} facets, volume "
                     f"{rep['volume_N3']:.4g} N^3 ({rep['lps']} LPs)")
        lines.append(f"  {'direction':<10} {'along [N]':>9} {'support [N]':>12}   at strength (along)")  # (none: see below)
        for name, r in rep["directions"].items():
            along = "     none" if r["max_force_N"] is None else f"{r['max_force_N']:9.2f}"
            lines.append(f"  {name:<10} {along} {r['support_N']:12.2f}   {', '.join(r['binding']) or 'none'}")
        lines.append("  along: the largest force pointing along the direction; support: max d.f with the force free "
                     "(the polytope's extent, not a force along d); pad_normal is the distal segment's palmar axis, "
                     "so it equals palmar")
    if "lesion" in rep:
        L = rep["lesion"]
        lines.append(f"lesion: {L['description']}")
        if not L["holds_posture"]:
            lines.append("  no tendon forces hold this posture with these muscles (" + rep.get("why", "") + ")")
        ratio = L["volume_ratio"]
        lines.append(f"  volume {rep['volume_N3']:.4g} N^3 of the intact {L['intact_volume_N3']:.4g} N^3"
                     + (f" ({100 * ratio:.1f}% kept)" if ratio is not None else ""))
        lines.append(f"  {'direction':<10} {'intact [N]':>10} {'lesioned [N]':>13}")
        for name, r in L["directions"].items():
            after = "none" if r["lesioned_N"] is None else f"{r['lesioned_N']:.2f}"
            lines.append(f"  {name:<10} {r['intact_N']:10.2f} {after:>13}")
        if any(r["lesioned_N"] is None for r in L["directions"].values()):
            lines.append("  none: the set leaves out the zero force (the finger must push to hold the posture: the bands' "
                         "elastic force of eq. 14 needs muscles the lesion took), so no force points that way")
        moves = L["cannot_move"]
        if moves == "every joint":
            lines.append("  no muscle combination holds the posture: no joint can be moved")
        for m in moves if isinstance(moves, list) else ():
            way = {("mp_flex", 1): "flexion", ("mp_flex", -1): "extension", ("mp_add", 1): "adduction",
                   ("mp_add", -1): "abduction"}.get((m["joint"], m["direction"]), "flexion" if m["direction"] > 0 else "extension")
            lines.append(f"  no muscle left can move {m['joint']} in {way} (largest moment {m['largest_Nm']:.2g} N m)")
    if "robustness" in rep:
        R = rep["robustness"]
        dirs = ("palmar", "dorsal", "radial", "ulnar", "distal", "proximal")
        lines.append("each muscle lost in turn (fraction of the intact finger's kept; <0: only the opposite way):")
        lines.append(f"  {'lost':<5} {'volume':>7} " + " ".join(f"{d:>8}" for d in dirs))
        pct = lambda x: "       -" if x is None else ("      <0" if x < -1e-9 else f"{100 * max(x, 0.0):7.1f}%")
        for row in R["rows"]:
            lines.append(f"  {row['lost']:<5} {pct(row['volume_fraction'])} " + " ".join(pct(row["directions"][d]) for d in dirs))
        r = R["robust_set"]
        lines.append(f"  feasible whichever muscle is lost: {r['volume_N3']:.3g} N^3, {100 * r['fraction']:.2f}% of the intact set"
                     + (f" ({r['empty_because']})" if r["empty_because"] else "")
                     + " (Kutch & Valero-Cuevas 2011: <5% in cadaveric index fingers)")
    return "\n".join(lines)


def robust_fraction(params: ParameterSet, q: np.ndarray, source: str | None = None,
                    sets: tuple[dict, dict[str, dict]] | None = None) -> dict:
    """The fingertip forces still feasible after the loss of ANY one muscle: the
    intersection of the seven lost-one-muscle sets, as a fraction of the intact set's
    volume (Kutch & Valero-Cuevas 2011's measure of robustness). {'fraction', 'volume_N3',
    'intact_volume_N3', 'empty_because'}. sets: lost_one_each's, when already computed."""
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    base, lost = sets if sets is not None else lost_one_each(params, q, source)
    halfspaces = []
    for m, rep in lost.items():
        if not rep["holds_posture"]:
            return {"fraction": 0.0, "volume_N3": 0.0, "intact_volume_N3": base["volume_N3"],
                    "empty_because": f"without {m} no tendon forces hold the posture"}
        halfspaces += [np.append(n, -o) for n, o in zip(rep["facet_normals"], rep["facet_offsets_N"])]
    H = np.array(halfspaces)  # n . f - offset <= 0
    # a point deepest inside every half-space (Chebyshev centre): max r, n . f + r |n| <= offset
    norms = np.linalg.norm(H[:, :3], axis=1)
    res = linprog([0, 0, 0, -1], A_ub=np.column_stack([H[:, :3], norms]), b_ub=-H[:, 3],
                  bounds=[(None, None)] * 3 + [(0, None)], method="highs")
    if res.status != 0 or res.x[3] <= 1e-9:
        return {"fraction": 0.0, "volume_N3": 0.0, "intact_volume_N3": base["volume_N3"],
                "empty_because": "the seven sets have no common interior"}
    inter = HalfspaceIntersection(H, res.x[:3])
    vol = float(ConvexHull(inter.intersections).volume)
    return {"fraction": vol / base["volume_N3"], "volume_N3": vol, "intact_volume_N3": base["volume_N3"], "empty_because": None}
