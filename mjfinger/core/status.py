"""Frame statuses: what became of each frame's tendon-force solve (frames.csv `status`)."""

from __future__ import annotations

import enum


class FrameStatus(enum.StrEnum):
    """The `status` word of a frame. A StrEnum: it is written, read and compared as its
    word ('ok' == FrameStatus.OK)."""

    OK = "ok"
    RESERVE = "reserve"
    INFEASIBLE = "infeasible"
    INACCURATE = "inaccurate"
    FAILED = "failed"
    NONFINITE = "nonfinite"
    OVERLOAD = "overload"
    PASSIVE = "passive"
    EMG_INFEASIBLE = "emg_infeasible"

    @property
    def message(self) -> str:
        """What the status means, one sentence for a reader."""
        return _MESSAGES[self]

    @property
    def remedy(self) -> str:
        """What to rerun with (the CLI's advice for a run with frames of this status)."""
        if self is FrameStatus.OVERLOAD:
            return "--set model.max_activation=1 --set solver.reserves=true (docs/troubleshooting.md)"
        if self is FrameStatus.EMG_INFEASIBLE:
            return "a wider --set solver.emg_tolerance=X, or --set solver.reserves=true"
        return "--set solver.reserves=true"

    @property
    def solved(self) -> bool:
        """Whether the frame has tendon forces that meet its joint moments."""
        return self in (FrameStatus.OK, FrameStatus.RESERVE)


_MESSAGES = {
    FrameStatus.OK: "solved by the muscles alone; the optimum is certified by the KKT conditions",
    FrameStatus.RESERVE: "solved with reserve moments (solver.reserves = true): the muscles alone cannot meet the joint moments",
    FrameStatus.INFEASIBLE: "no tendon forces within the bounds meet the joint moments (try solver.reserves = true)",
    FrameStatus.INACCURATE: "the solver stopped at a point it could not certify as the optimum",
    FrameStatus.FAILED: "the solver failed (iteration limit or numerical trouble)",
    FrameStatus.NONFINITE: "a force, moment or reaction of the frame is not finite (NaN or inf): the input is out of the model's range",
    FrameStatus.OVERLOAD: "the optimum needs a muscle activation above 1 (F > PCSA x specific tension): stronger than the muscles; "
                          "bound it with model.max_activation = 1",
    FrameStatus.PASSIVE: "model.muscles = hill: a muscle's passive force at this fibre length exceeds the tendon force of the "
                         "optimum (it would need an activation below 0); the optimisation of eq. (17) knows no passive muscle force",
    FrameStatus.EMG_INFEASIBLE: "no tendon forces meet the joint moments with each listed muscle's activation within its EMG "
                                "+- solver.emg_tolerance (load.emg), though forces without those bounds do: the EMG and the "
                                "motion disagree at this frame (normalisation, delay, or too narrow a tolerance)",
}

SOLVED = frozenset({FrameStatus.OK, FrameStatus.RESERVE})
