"""Which solver answers which criterion: the table of solver.method x solver.cost, and
a run's tendon-force solve with its second tries (reserves, the EMG-bounds check).

TABLE maps (method, criterion) to an Entry: the solver that answers it, or the one
error line that refuses the pair. It is built from each criterion's form
(mjfinger.dynamics.criteria), so a new criterion gets its row without an edit here;
docs/interface.md prints it (tests/test_criteria.py checks the two agree).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet
from mjfinger.core.repeats import repeat_runs
from mjfinger.core.status import FrameStatus
from mjfinger.dynamics.conic import ConicTendonForces
from mjfinger.dynamics.criteria import CRITERIA, MUSCLE_TENDON_COLUMNS, Cost
from mjfinger.dynamics.extensor import N_F, ExtensorMechanism, TendonForces
from mjfinger.dynamics.paper_slsqp import PaperSequential
from mjfinger.dynamics.tendon_qp import TendonForceQP, TrajectoryQP

METHODS = ("active_set", "osqp", "clarabel", "paper_slsqp")


@dataclasses.dataclass(frozen=True)
class Entry:
    """One cell of the table: `solver` names what answers (for a reader), `make(mech,
    cost, reserves)` builds it, `bounds` whether it takes per-frame force bounds (EMG),
    `reserves` whether it takes reserve moments; `refusal` (make None) is the error."""

    solver: str
    name: str = ""  # the solver that answers: active_set | osqp | clarabel | paper_slsqp
    make: Callable | None = None
    bounds: bool = True
    reserves: bool = True
    refusal: str = ""


def _conic(note: str = "") -> Entry:
    return Entry("Clarabel, frame by frame" + note, "clarabel",
                 lambda mech, cost, reserves: ConicTendonForces(mech, cost, reserves=reserves))


def _entry(method: str, name: str) -> Entry:
    crit = CRITERIA[name]
    if method == "active_set":
        if crit.quadratic:
            return Entry("batched active-set solves of the QP, each frame KKT-certified (OSQP for a frame not certified); "
                         "Clarabel with load.emg",
                         "active_set", lambda mech, cost, reserves: TrajectoryQP(mech, cost, reserves=reserves), bounds=False)
        return _conic(" (the active set's fast path is for quadratic criteria)")
    if method == "osqp":
        if crit.quadratic:
            return Entry("OSQP on every frame (warm-started, eps 1e-9, polished)", "osqp", lambda mech, cost, reserves: TendonForceQP(mech, cost, reserves=reserves))
        return Entry("", refusal=f"solver.method = osqp solves quadratic criteria; solver.cost = {name} is {crit.form} "
                                 "(expected solver.method = active_set or clarabel)")
    if method == "clarabel":
        return _conic()
    if name == "paper":
        return Entry("SLSQP on the bilinear problem, frame after frame (a local optimum)", "paper_slsqp",
                     lambda mech, cost, reserves: PaperSequential(mech), bounds=False, reserves=False)
    return Entry("", refusal=f"solver.method = paper_slsqp solves the paper's eq. (17) as printed; it takes no "
                             f"solver.cost = {name} (expected solver.cost = paper, or solver.method = active_set)")


TABLE: dict[tuple[str, str], Entry] = {(m, c): _entry(m, c) for m in METHODS for c in CRITERIA}


def table_markdown() -> str:
    """TABLE as a Markdown table, one row per criterion (docs/interface.md)."""
    head = "| solver.cost | criterion | " + " | ".join(f"`{m}`" for m in METHODS) + " |"
    lines = [head, "|" + "---|" * (2 + len(METHODS))]
    for name, crit in CRITERIA.items():
        cells = [TABLE[(m, name)].solver or "refused" for m in METHODS]
        lines.append(f"| `{name}` | {crit.formula} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def emg_force_bounds(mech: ExtensorMechanism, emg: np.ndarray, tolerance: float) -> np.ndarray:
    """Per-frame force bounds [N] (T, 2, 11) from normalised EMG (T, 7) in MUSCLES order
    (NaN: a muscle the file does not list): each listed muscle's activation F / F_max
    within its EMG +- tolerance (below by 0, above by the constant upper bound)."""
    T_ = len(emg)
    Fmax = mech.max_forces()
    lower = np.zeros((T_, N_F))
    upper = np.broadcast_to(mech.upper_forces(), (T_, N_F)).copy()
    listed = ~np.isnan(emg)
    lo = np.maximum(0.0, emg - tolerance) * Fmax
    hi = (emg + tolerance) * Fmax
    cols = np.array(MUSCLE_TENDON_COLUMNS)
    lower[:, cols] = np.where(listed, lo, 0.0)
    upper[:, cols] = np.where(listed, np.minimum(hi, upper[:, cols]), upper[:, cols])
    return np.stack([lower, upper], axis=1)


def resolve(params: ParameterSet, *, emg: bool = False) -> Entry:
    """The Entry that answers a run's (solver.method, solver.cost), with EMG bounds or
    not; one error line for a pair the table refuses, or options its solver does not take."""
    method, name = params.value("solver.method"), params.value("solver.cost")
    if name not in CRITERIA:
        raise UserError(f"solver.cost = {name!r}: expected one of {', '.join(CRITERIA)}")
    entry = TABLE[(method, name)]
    if entry.make is None:
        raise UserError(entry.refusal)
    if params.value("solver.reserves") and not entry.reserves:
        raise UserError(f"solver.method = {method} solves the paper's problem as printed: it takes no solver.reserves")
    if emg and not entry.bounds:
        if not entry.reserves:  # paper_slsqp
            raise UserError(f"solver.method = {method} solves the paper's problem as printed: it takes no load.emg")
        entry = _conic(" (EMG bounds change every frame)")
    return entry


FRAME_INDEPENDENT = ("active_set", "clarabel")  # solvers whose answer at a frame is that frame's optimum alone


class ForceSolver:
    """A run's tendon-force solve: the table's solver for (solver.method, solver.cost),
    reserves for the frames the muscles cannot do alone (solver.reserves), and, with EMG
    bounds, the frames those bounds make infeasible told apart ('emg_infeasible').

    A frame-independent solver (FRAME_INDEPENDENT: the optimum of each frame's own problem,
    no warm start from the frame before) solves a run of frames that repeat one problem bit
    for bit once (mjfinger.core.repeats), and each frame of the run gets that answer: the
    active set's certified optimum is the same one from any start, to round-off, and
    Clarabel's the same bits. The solver's counts (osqp_frames, rounds) are then of the
    problems solved."""

    def __init__(self, params: ParameterSet, mech: ExtensorMechanism, *, emg: bool = False):
        self.entry = entry = resolve(params, emg=emg)
        reserves = bool(params.value("solver.reserves"))
        self.cost, self.mech = Cost.from_params(params), mech
        self.solver = entry.make(mech, self.cost, False)
        self.solver_reserve = entry.make(mech, self.cost, True) if reserves else None

    def solve_frames(self, W: np.ndarray, tau: np.ndarray, eps: np.ndarray, force_bounds: np.ndarray | None = None) -> TendonForces:
        """W (T, 11, 4) [m/rad], tau (T, 4) [N m], eps (T, 2) [m], force_bounds [N]
        (T, 2, 11) or None -> TendonForces. The muscles alone first; reserves only for
        the frames that fail; a frame that still fails with force_bounds is solved
        without them, and is 'emg_infeasible' where that succeeds."""
        if self.entry.name in FRAME_INDEPENDENT and (found := repeat_runs(W, tau, eps, force_bounds)) is not None:
            first, index = found
            once = self._solve(W[first], tau[first], eps[first], None if force_bounds is None else force_bounds[first])
            return TendonForces(once.F[index], once.alpha[index], once.reserve[index],
                                [once.status[k] for k in index.tolist()], once.info)
        return self._solve(W, tau, eps, force_bounds)

    def _solve(self, W: np.ndarray, tau: np.ndarray, eps: np.ndarray, force_bounds: np.ndarray | None) -> TendonForces:
        kw = {} if force_bounds is None else {"force_bounds": force_bounds}
        forces = self.solver.solve_frames(W, tau, eps, **kw)
        redo = np.array([k for k, s_ in enumerate(forces.status) if s_ != FrameStatus.OK], dtype=int)
        if self.solver_reserve is not None and len(redo):
            kw = {} if force_bounds is None else {"force_bounds": force_bounds[redo]}
            forces.replace(redo, self.solver_reserve.solve_frames(W[redo], tau[redo], eps[redo], **kw))
        if force_bounds is not None:
            failed = np.array([k for k, s_ in enumerate(forces.status) if not s_.solved], dtype=int)
            if len(failed):
                free = self.solver.solve_frames(W[failed], tau[failed], eps[failed])
                for j, k in enumerate(failed.tolist()):
                    if free.status[j].solved:
                        forces.status[k] = FrameStatus.EMG_INFEASIBLE
        return forces
