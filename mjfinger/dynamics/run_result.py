"""What a run gives: RunResult, for one chunk of frames (iter_pipeline, mjfinger.dynamics.pipeline)
or the whole run (join_chunks), the one schema output and study read."""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

from mjfinger.config.experiment import Experiment
from mjfinger.dynamics.inverse import InverseResult
from mjfinger.dynamics.muscles import MuscleArchitecture
from mjfinger.io.trajectory import Kinematics
from mjfinger.model.contact import PlateFixture


@dataclasses.dataclass(kw_only=True)
class RunResult:
    """One chunk of a run (iter_pipeline) or the whole of it: kinematics, inverse dynamics, moment arms, tendon forces,
    alphas, reserves and joint reactions of its T frames."""

    experiment: Experiment
    kin: Kinematics
    inverse: InverseResult
    E: np.ndarray  # excursions [m] (T, 11), of the moment-arm source in use
    W: np.ndarray  # moment arms used in the solve [m/rad] (T, 11, 4)
    F: np.ndarray  # tendon forces [N] (T, 11)
    alpha: np.ndarray  # (T, 3) LU, UI, LE
    reserve: np.ndarray  # (T, 4) [N m]
    status: list[str]
    reactions: np.ndarray  # (T, 3) magnitudes MP, PIP, DIP [N]
    eps: np.ndarray  # (T, 2) eps_RB, eps_UB [m]
    residuals: dict[str, float]
    seconds: dict[str, float]
    model_xml: str
    fixture: PlateFixture | None
    model_mjb: bytes = b""
    solver_info: dict = dataclasses.field(default_factory=dict)
    first_frame: int = 0  # index of kin.t[0] in the run (iter_pipeline's chunks)
    activation: np.ndarray | None = None  # (T, 7), MUSCLES order: F / F_max, or with model.muscles = hill the Hill activation
    excitation: np.ndarray | None = None  # (T, 7) the excitations that give `activation` (model.muscles = hill)
    muscles: MuscleArchitecture | None = None  # the Hill muscles of the run's model (model.muscles = hill)
    capability: np.ndarray | None = None  # (T, 2): largest force along the load [N], the task's share (output.capability)
    motion_digest: str = ""  # sha256 of what the inverse-dynamics pass depends on (_RunSetup.motion): equal = the same pass
    frames_text: str | None = None  # the chunk's frames.csv rows, formatted by a chunk worker (iter_pipeline), else None


def combined_digest(digests: list[str]) -> str:
    """One digest for a run's chunks (its own digest for a one-chunk run)."""
    return digests[0] if len(digests) == 1 else hashlib.sha256("|".join(digests).encode()).hexdigest()


def join_chunks(chunks: list[RunResult]) -> RunResult:
    """One RunResult from consecutive chunks of iter_pipeline."""
    c0 = chunks[0]
    if len(chunks) == 1:
        res = c0
    else:
        cat = lambda get: np.concatenate([get(c) for c in chunks])
        kin = Kinematics(cat(lambda c: c.kin.t), cat(lambda c: c.kin.q), cat(lambda c: c.kin.v), cat(lambda c: c.kin.a), c0.kin.h)
        fields = {f.name: cat(lambda c, f=f: getattr(c.inverse, f.name)) for f in dataclasses.fields(InverseResult)}
        seconds: dict[str, float] = {}
        info: dict[str, int] = {}
        for c in chunks:
            for k, v in c.seconds.items():
                seconds[k] = seconds.get(k, 0.0) + v
            for k, v in c.solver_info.items():
                info[k] = info.get(k, 0) + v if k != "active_sets" else v
        res = RunResult(experiment=c0.experiment, kin=kin, inverse=InverseResult(**fields), E=cat(lambda c: c.E),
                        W=cat(lambda c: c.W), F=cat(lambda c: c.F), alpha=cat(lambda c: c.alpha),
                        reserve=cat(lambda c: c.reserve), status=[s for c in chunks for s in c.status],
                        reactions=cat(lambda c: c.reactions), eps=cat(lambda c: c.eps),
                        residuals={k: max(c.residuals[k] for c in chunks) for k in c0.residuals}, seconds=seconds,
                        model_xml=c0.model_xml, fixture=c0.fixture, model_mjb=c0.model_mjb, solver_info=info,
                        activation=cat(lambda c: c.activation),
                        capability=None if c0.capability is None else cat(lambda c: c.capability),
                        excitation=None if c0.excitation is None else cat(lambda c: c.excitation), muscles=c0.muscles,
                        motion_digest=combined_digest([c.motion_digest for c in chunks]))
    res.residuals = dict(res.residuals)
    res.residuals["torque_max_relative"] = res.residuals["torque_max_Nm"] / max(res.residuals["tau_max_Nm"], 1e-12)
    return res
