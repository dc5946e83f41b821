"""Lost muscles and tendon transfers: `model.lost`, `model.palsy`, `model.transfer`.

A lost muscle carries no force in any solve (its upper bound is 0 whatever
model.max_activation says); F_max stays its PCSA's, so its activation reads 0.

A transfer DONOR:RECIPIENT moves the donor muscle onto the recipient's distal route and
insertion: in the MJCF the donor's tendon runs from its own origin site to the
recipient's path and along it (transferred_xml), its own distal path removed; the
recipient's muscle is lost. In the tendon-force problem the donor takes the
recipient's place (its moment arms, its share of the extensor mechanism of eq. 14),
with the donor's PCSA: the problem is solved in *role* space, where column r holds the
muscle that plays tendon r's part (Lesion.roles, a permutation that swaps each donor
with its recipient), and mapped back to the muscles after.

The bands (TE, ES, RB, UB) are set by eq. (14) and have no muscle of their own: they
are neither lost nor donors nor recipients.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from mjfinger import MUSCLES, TENDONS
from mjfinger.core.errors import UserError

T = {t: i for i, t in enumerate(TENDONS)}
BANDS = tuple(t for t in TENDONS if t not in MUSCLES)

# the muscles of the index finger each nerve supplies (model.palsy), with the source read
PALSIES: dict[str, tuple[tuple[str, ...], str]] = {
    "ulnar": (("RI", "UI"), "the interossei, radial (first dorsal) and ulnar (first palmar), are supplied by the deep "
                            "branch of the ulnar nerve (Gray's Anatomy, 42nd ed., hand; Brand & Hollister, Clinical "
                            "Mechanics of the Hand, 3rd ed., ch. 10)"),
    "median_low": (("LU",), "the index (first) lumbrical is supplied by the median nerve in the palm: a lesion at the "
                            "wrist takes it (Gray's Anatomy, 42nd ed.)"),
    "median_high": (("FDS", "FDP", "LU"), "a lesion above the elbow adds FDS and the index FDP (its anterior "
                                          "interosseous branch) to the lumbrical (Gray's Anatomy, 42nd ed.)"),
    "radial": (("EC", "EI"), "extensor digitorum (EC) and extensor indicis (EI) are supplied by the posterior "
                             "interosseous branch of the radial nerve (Gray's Anatomy, 42nd ed.)"),
}


@dataclasses.dataclass(frozen=True)
class Lesion:
    """lost: the muscles with no force (model.lost, the palsy's, the transfers'
    recipients); transfers: (donor, recipient) pairs; roles (11,) int: role column r is
    played by tendon roles[r] (an involution: each donor swapped with its recipient), or
    None without a transfer."""

    lost: frozenset[str] = frozenset()
    transfers: tuple[tuple[str, str], ...] = ()

    @property
    def roles(self) -> np.ndarray | None:
        """The transfers' permutation (11,) int: role column r is played by tendon roles[r]; None without a transfer."""
        if not self.transfers:
            return None
        perm = np.arange(len(TENDONS))
        for donor, recipient in self.transfers:
            perm[T[donor]], perm[T[recipient]] = T[recipient], T[donor]
        return perm

    @property
    def intact(self) -> bool:
        """Whether no muscle is lost and none transferred."""
        return not self.lost and not self.transfers

    def describe(self) -> str:
        """One line for a reader: 'intact', or what is lost and moved."""
        parts = []
        if self.lost:
            parts.append("lost " + ", ".join(m for m in MUSCLES if m in self.lost))
        parts += [f"{d} transferred to {r}'s insertion" for d, r in self.transfers]
        return "; ".join(parts) or "intact"


def _muscle(name: str, key: str) -> str:
    if name in BANDS:
        raise UserError(f"{key}: {name} is a band of the extensor mechanism, set by eq. (14); it has no muscle of its own "
                        f"(expected one of {', '.join(MUSCLES)})")
    if name not in MUSCLES:
        raise UserError(f"{key}: {name!r} is not a muscle; expected one of {', '.join(MUSCLES)}")
    return name


def lesion_of(params) -> Lesion:
    """The Lesion of model.lost, model.palsy and model.transfer, checked (one error line)."""
    lost_text = str(params.value("model.lost")).strip()
    lost = []
    for name in filter(None, (s.strip() for s in lost_text.split(","))) if lost_text else ():
        lost.append(_muscle(name, "model.lost"))
    palsy = params.value("model.palsy")
    if palsy != "none":
        if palsy not in PALSIES:
            raise UserError(f"model.palsy = {palsy!r}; expected none or one of {', '.join(PALSIES)}")
        lost += list(PALSIES[palsy][0])
    transfers = []
    text = str(params.value("model.transfer")).strip()
    if text:
        for pair in (s.strip() for s in text.split(",")):
            m = re.fullmatch(r"\s*([A-Za-z]+)\s*:\s*([A-Za-z]+)\s*", pair)
            if not m:
                raise UserError(f"model.transfer: {pair!r}; expected DONOR:RECIPIENT[,DONOR:RECIPIENT...] with muscles "
                                f"({', '.join(MUSCLES)}), e.g. EI:RI")
            donor, recipient = _muscle(m[1], "model.transfer"), _muscle(m[2], "model.transfer")
            if donor == recipient:
                raise UserError(f"model.transfer: {pair}: a muscle cannot be transferred to itself")
            if donor in lost:
                raise UserError(f"model.transfer: {pair}: the donor {donor} is already lost "
                                f"(model.lost{' or model.palsy = ' + palsy if palsy != 'none' else ''}); a lost muscle "
                                "cannot be transferred")
            for d, r in transfers:
                if r == recipient:
                    raise UserError(f"model.transfer: {recipient} is the recipient of two transfers ({d}:{r}, {pair})")
                if d == donor:
                    raise UserError(f"model.transfer: {donor} is the donor of two transfers ({d}:{r}, {pair})")
                if donor == r or recipient == d:
                    raise UserError(f"model.transfer: {d}:{r} and {pair} chain one transfer into another; give each "
                                    "muscle one part")
            transfers.append((donor, recipient))
        if params.value("model.moment_arm_source") != "mujoco":
            raise UserError(f"model.transfer needs model.moment_arm_source = mujoco: a transferred tendon's moment arms "
                            f"come from its routed path, and the {params.value('model.moment_arm_source')} source has no "
                            "routes")
        lu_lost = "LU" in lost or any(r == "LU" for _, r in transfers)
        if params.value("model.lu_origin") == "fdp" and not lu_lost and any(d == "FDP" for d, _ in transfers):
            raise UserError("model.transfer: FDP as a donor while the lumbrical rides its tendon (model.lu_origin = fdp): "
                            "the lumbrical's origin would move with the new route; lose LU as well (model.lost=LU) or set "
                            "model.lu_origin=fixed")
    return Lesion(frozenset(lost) | {r for _, r in transfers}, tuple(transfers))


TRANSFER_ROUTES = ("from_donor", "recipient_path")  # model.transfer_route (transferred_xml)
TRANSFER_RGBA = "1 0.1 0.9 1"  # a transferred tendon's colour in the model and the video (magenta)


def transferred_xml(xml: str, lesion: Lesion, route: str = "from_donor") -> str:
    """The MJCF text with each donor's spatial tendon rerouted onto the recipient's path to
    its insertion, drawn in TRANSFER_RGBA; the tendon keeps its name and place (TENDONS
    order). route (model.transfer_route): 'from_donor' - from the donor's own first site
    (its origin, in the metacarpal) straight into the recipient's first crossing (its wrap
    and on), as a rerouted tendon approaches from where it comes: it passes the anatomy
    checks the recipient's route passes; 'recipient_path' - from the donor's origin to the
    recipient's origin site and along its whole path: the recipient's moment arms exactly
    (a constant metacarpal segment ahead), though the recipient's origin (an intrinsic's,
    in the palm) lies outside the finger's envelope."""
    if route not in TRANSFER_ROUTES:
        raise UserError(f"model.transfer_route = {route!r}; expected one of {', '.join(TRANSFER_ROUTES)}")
    for donor, recipient in lesion.transfers:
        spans = {}
        for name in (donor, recipient):
            m = re.search(rf'<spatial name="{name}"[^>]*>(.*?)</spatial>', xml, flags=re.S)
            if m is None:
                raise UserError(f"model.transfer: the model has no spatial tendon {name} to route")
            spans[name] = m
        origin = re.search(r'<site site="[^"]+"\s*/>', spans[donor][1])
        body = spans[recipient][1]
        if route == "from_donor":  # the recipient's origin site left out: the donor's origin takes its place
            first = re.search(r'<site site="[^"]+"\s*/>', body)
            body = body[: first.start()] + body[first.end():]
        new_inner = "\n      " + origin[0] + body
        head = re.sub(r'rgba="[^"]*"', f'rgba="{TRANSFER_RGBA}"', spans[donor][0][: spans[donor][0].index(">") + 1])
        xml = xml[: spans[donor].start()] + head + new_inner + "</spatial>" + xml[spans[donor].end():]
    return xml
