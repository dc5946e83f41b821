"""What a finding's check returns: conditions with signed margins, and a verdict whose
status is holds, fails, untestable (a condition on no frame) or pinned (the quantity
sits at a bound of the optimisation). The findings themselves: mjfinger.study.findings."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np


@dataclasses.dataclass(frozen=True)
class Condition:
    """One comparison: `value` `op` `threshold` (op '>=' or '<='), in `unit`. The margin
    is signed (>= 0: the condition holds) and relative to max(|threshold|, floor)."""

    name: str
    value: float
    op: str
    threshold: float
    unit: str = ""
    floor: float = 1e-9

    @property
    def margin(self) -> float:
        """The signed margin in `unit` (>= 0: the condition holds); -inf for a value that is not finite."""
        if not np.isfinite(self.value):
            return float("-inf")
        return self.value - self.threshold if self.op == ">=" else self.threshold - self.value

    @property
    def relative(self) -> float:
        """The margin relative to max(|threshold|, floor)."""
        return self.margin / max(abs(self.threshold), self.floor)

    @property
    def holds(self) -> bool:
        """Whether the margin is >= 0."""
        return bool(self.margin >= 0)


@dataclasses.dataclass(frozen=True)
class Verdict:
    """What a run gives for a finding: a text with the numbers, and its conditions.
    It holds when every condition does; its margin is that of the binding condition
    (the smallest relative margin)."""

    text: str
    conditions: tuple[Condition, ...]
    pinned: str = ""  # the value the finding is about sits at a bound of the optimisation: why (then not a pass)

    @property
    def status(self) -> str:
        """'holds', 'fails' or 'untestable': a condition on no frame (its value is undefined,
        never a pass), or a quantity pinned at a bound (its behaviour is the bound's, not the
        model's; `pinned` says why)."""
        if any(not np.isfinite(c.value) for c in self.conditions) or self.pinned:
            return "untestable"
        return "holds" if all(c.holds for c in self.conditions) else "fails"

    @property
    def holds(self) -> bool:
        """Whether the status is 'holds': every condition holds, none is undefined, nothing is pinned."""
        return self.status == "holds"

    @property
    def binding(self) -> Condition:
        """The condition with the smallest relative margin: it decides the verdict's margin."""
        return min(self.conditions, key=lambda c: c.relative)

    @property
    def margin(self) -> float:
        """Relative margin of the binding condition (>= 0 holds)."""
        return float(self.binding.relative)

    def margin_text(self) -> str:
        """The binding condition for a reader, 'name value op threshold unit: margin +m unit (+r%)', or 'name: not defined'."""
        b = self.binding
        if not np.isfinite(b.margin):
            return f"{b.name}: not defined"
        return f"{b.name} {b.value:.3g} {b.op} {b.threshold:.3g}{(' ' + b.unit) if b.unit else ''}: margin {b.margin:+.3g}{(' ' + b.unit) if b.unit else ''} ({100 * b.relative:+.0f}%)"


@dataclasses.dataclass(frozen=True)
class Finding:
    """key; experiment ('pinch', 'pinch-strong', 'disc', 'force-sweep', or 'pinch-contrast':
    the pinch beside its contrast runs, mjfinger.study.stated_causes); paper: the
    sentence, verbatim; text: a short name; criterion and reason: how the words became
    numbers; check(frames) -> Verdict; mechanism(frames) -> a sentence with numbers
    on what decides the verdict (None where the verdict speaks for itself)."""

    key: str
    experiment: str
    paper: str
    text: str
    criterion: str
    reason: str
    check: Callable[[dict], Verdict]
    mechanism: Callable[[dict], str] | None = None


def _cond(name, value, op, threshold, unit="", floor=1e-9):
    return Condition(name, float(value), op, float(threshold), unit, floor)
