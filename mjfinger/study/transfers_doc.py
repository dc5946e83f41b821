"""docs/transfers.md: what a nerve palsy takes from the index finger and what a tendon
transfer gives back, generated.

`python -m mjfinger.study.transfers_doc --write` (or `mjfinger docs transfers --write`)
regenerates the doc and its figure; without --write it prints the markdown.
"""

from __future__ import annotations

import sys

import numpy as np

from mjfinger import JOINTS, MUSCLES, TENDON_INDEX
from mjfinger.core.params import load_defaults
from mjfinger.dynamics.capability import CapabilityProblem
from mjfinger.dynamics.extensor import ExtensorMechanism
from mjfinger.fitting.anatomy import anatomy_report
from mjfinger.model.lesions import PALSIES, lesion_of
from mjfinger.output.capability_plots import lesion_sections_figure
from mjfinger.study import docgen
from mjfinger.study.lesions import compare, lost_one_each, robust_fraction, robustness_rows

POSTURES_DEG = {  # the capability doc's tapping posture, and a flexed one
    "tapping (MP 45, PIP 45, DIP 10)": [45.0, 0.0, 45.0, 10.0],
    "flexed (MP 60, PIP 80, DIP 40)": [60.0, 0.0, 80.0, 40.0],
}
TRANSFERS = {  # label -> (overrides, what it is for)
    "ulnar palsy + EI:RI": ({"model.palsy": "ulnar", "model.transfer": "EI:RI"},
                            "EI to the first dorsal interosseous's insertion, for abduction after an ulnar palsy"),
    "ulnar palsy + FDS:LU": ({"model.palsy": "ulnar", "model.transfer": "FDS:LU"},
                             "FDS into the intrinsic pathway at the lumbrical's insertion (lasso-type), for MP flexion "
                             "and IP extension after an ulnar palsy (the lumbrical's own muscle is the recipient's, lost)"),
    "median (low) palsy + FDS:LU": ({"model.palsy": "median_low", "model.transfer": "FDS:LU"},
                                    "FDS to the lumbrical's insertion after a low median palsy"),
}
KVC_QUOTE = ("\"In computer-controlled cadaveric index fingers, we find that only a small subset (<5%) of feasible "
             "forces is robust to loss of any one muscle.\"")


def _n(x, unit: str = "") -> str:
    return "none" if x is None else f"{x:.3g}{unit}"


def _pct(x) -> str:
    """A fraction kept; '<0' where the lesioned maximum is negative (the line meets the set
    only beyond the origin: the finger must push the other way to hold the posture)."""
    if x is None:
        return "-"
    return "<0" if x < -1e-9 else f"{100 * max(x, 0.0):.1f}%"


def _direction_table(L: dict) -> list[str]:
    rows = ["| direction | intact [N] | lesioned [N] | kept |", "|---|---|---|---|"]
    for name, r in L["directions"].items():
        rows.append(f"| {name} | {r['intact_N']:.2f} | {_n(r['lesioned_N'])} | {_pct(r['ratio'])} |")
    return rows


def _cannot(L: dict) -> str:
    moves = L["cannot_move"]
    if moves == "every joint":
        return "no tendon forces hold the posture at all"
    if not moves:
        return "every joint can still be turned both ways"
    return "; ".join(f"{m['joint']} {'+' if m['direction'] > 0 else '-'} (largest {m['largest_Nm']:.2g} N m)" for m in moves)


def _mechanism(params, q, overrides: dict) -> str:
    """The transfer in numbers: the donor's arms on its new route beside the recipient's
    own, and its strength beside the recipient's."""
    les = lesion_of(params.with_overrides(overrides))
    intact_prob = CapabilityProblem(params, q)
    moved = CapabilityProblem(params.with_overrides(overrides), q)
    anatomy = anatomy_report(moved.finger.model, params, points=3)["per_tendon"]  # the rerouted paths over the range
    F_max = ExtensorMechanism.from_params(params).max_forces()
    out = []
    for donor, recipient in les.transfers:
        col = TENDON_INDEX[recipient]  # role space: the recipient's column holds the donor on its new route
        arms = ", ".join(f"{j} {1e3 * moved.W[col, k]:.2f}" for k, j in enumerate(JOINTS))
        own = ", ".join(f"{j} {1e3 * intact_prob.W[col, k]:.2f}" for k, j in enumerate(JOINTS))
        out.append(f"{donor} on {recipient}'s route: moment arms [mm] {arms} (the recipient's, as the paper composes "
                   f"them: {own}); strength {F_max[MUSCLES.index(donor)]:.0f} N where {recipient} had "
                   f"{F_max[MUSCLES.index(recipient)]:.0f} N. The model keeps the donor's whole strength on its new route: "
                   "what a transfer loses in reality (adhesions, the donor's excursion against the recipient's, its "
                   "tension setting) it does not know. Its route (model.transfer_route = "
                   f"{params.value('model.transfer_route')}), over 81 postures of the range of motion "
                   "(mjfinger.fitting.anatomy): "
                   f"{anatomy[donor]['beyond_table2_demand_mm']:.2f} mm outside the finger beyond what Table 2 demands, "
                   f"{anatomy[donor]['inside_bone_beyond_table2_demand_mm']:.2f} mm inside a bone beyond it, "
                   f"{anatomy[donor]['backtrack_mm']:.2f} mm back toward the wrist (the route targets: 0.5 mm each)")
    return "; ".join(out)


def build_report(figure_dir=None) -> str:
    """docs/transfers.md's markdown: the palsies, the transfers, each muscle lost in turn and the robust set beside Kutch &
    Valero-Cuevas (2011); with figure_dir, transfers.png drawn there."""
    params = load_defaults()
    label, q_deg = next(iter(POSTURES_DEG.items()))
    q = np.radians(q_deg)
    lines = ["# What survives a lesion, and what a transfer gives back", "",
             "Generated by `python -m mjfinger.study.transfers_doc --write`; do not edit by hand.", "",
             f"The feasible fingertip force set (`mjfinger capability`) at the {label} posture, MJCF moment arms, "
             "the paper's reading (literal band strain), muscle strength PCSA x specific tension, with lost muscles "
             "(`--set model.lost=...`, `--set model.palsy=...`) and tendon transfers (`--set model.transfer=DONOR:RECIPIENT`) "
             "beside the intact finger. Forces are the finger's on the environment, in the world frame of the model. "
             "'none': the lesioned set leaves out the zero force, so no force points that way at all (the finger must "
             "push to hold the posture: the bands' elastic force of eq. (14) needs muscles the lesion took); '<0': the "
             "line along the direction meets the set only beyond the origin (the finger must push the other way).", ""]
    cases = {}
    lines += ["## Nerve palsies", ""]
    for name, (muscles, source) in PALSIES.items():
        rep = compare(params.with_overrides({"model.palsy": name}), q)
        L = rep["lesion"]
        cases[f"{name} palsy"] = rep
        lines += [f"### {name}: {', '.join(muscles)} lost", "", f"Source: {source}.", "",
                  f"Volume kept: {_pct(L['volume_ratio'])} of {L['intact_volume_N3']:.3g} N^3. Joint directions no "
                  f"remaining muscle can turn: {_cannot(L)}.", ""] + _direction_table(L) + [""]
    lines += ["## Transfers", ""]
    for name, (over, why) in TRANSFERS.items():
        palsy = {k: v for k, v in over.items() if k != "model.transfer"}
        before = compare(params.with_overrides(palsy), q)["lesion"]
        rep = compare(params.with_overrides(over), q)
        L = rep["lesion"]
        cases[name] = rep
        lines += [f"### {name}", "", f"{why}. {_mechanism(params, q, over)}.", "",
                  f"Volume kept: {_pct(before['volume_ratio'])} with the palsy alone, {_pct(L['volume_ratio'])} after the "
                  f"transfer. Joint directions no muscle can turn after it: {_cannot(L)}.", ""] + _direction_table(L) + [""]
    lines += ["## Losing each muscle in turn", "",
              "Fraction of the intact set's volume and of each anatomical direction's largest force kept when one muscle "
              "is lost (0 where no force points that way any more).", ""]
    dirs = ("palmar", "dorsal", "radial", "ulnar", "distal", "proximal")
    lines += ["| posture | lost | volume kept | " + " | ".join(dirs) + " |", "|" + "---|" * (3 + len(dirs))]
    sets = {name: lost_one_each(params, np.radians(qd)) for name, qd in POSTURES_DEG.items()}  # each set once, for both tables
    for row in (r for name, (base, lost) in sets.items() for r in robustness_rows(name, base, lost)):
        lines.append(f"| {row['posture']} | {row['lost']} | {_pct(row['volume_fraction'])} | "
                     + " | ".join(_pct(row["directions"][d]) for d in dirs) + " |")
    lines += ["", "## Beside Kutch & Valero-Cuevas (2011)", "",
              f"Kutch & Valero-Cuevas (2011, J Biomech 44:1264-1270), abstract: {KVC_QUOTE} Their measure is the set of "
              "forces that stay feasible whichever one muscle is lost: here the intersection of the seven lost-one-muscle "
              "sets, as a fraction of the intact set's volume. Compared, not tuned: their sets are measured in cadaveric "
              "fingers, these are the paper's model.", "",
              "| posture | robust set [N^3] | intact set [N^3] | fraction |", "|---|---|---|---|"]
    for name, qd in POSTURES_DEG.items():
        r = robust_fraction(params, np.radians(qd), sets=sets[name])
        lines.append(f"| {name} | {r['volume_N3']:.3g} | {r['intact_volume_N3']:.3g} | {_pct(r['fraction'])}"
                     + (f" ({r['empty_because']})" if r["empty_because"] else "") + " |")
    if figure_dir is not None:
        lesion_sections_figure(cases, figure_dir / "transfers.png")
        lines += ["", "![The sets' sections through the origin: intact dashed, lesioned filled](transfers.png)"]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """`python -m mjfinger.study.transfers_doc [--write] [--out FILE.md]`: docs/transfers.md (mjfinger.study.docgen)."""
    ap = docgen.parser("python -m mjfinger.study.transfers_doc", "docs/transfers.md: palsies, transfers, robustness")
    return docgen.run(argv, ap, "docs/transfers.md", "python -m mjfinger.study.transfers_doc --write",
                      lambda args, figure_dir: build_report(figure_dir))


if __name__ == "__main__":
    sys.exit(main())
