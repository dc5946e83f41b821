"""What a sweep reuses between frames and between cases, each against the full path it
replaces, with no tolerance where the reuse claims to be exact:

- a repeated state (a rest or a hold: v = a = 0) is recorded once and copied: every
  array of the motion record equal bit for bit to one mj_inverse per frame;
- a repeated frame problem is solved once: the active set's certified optimum to round-off,
  Clarabel's bit for bit;
- a compiled template copied per case: the model each case simulates equal, byte for
  byte as MuJoCo's own binary, to one compiled afresh from its XML, whatever case used
  the template before it;
- the factorised active sets of one band stiffness reused at another: the same bits as
  from an empty table."""

import numpy as np
import pytest

from mjfinger.config.experiment import load_experiment
from mjfinger.core.repeats import repeat_runs
from mjfinger.dynamics import analysis_model, pipeline
from mjfinger.dynamics.analysis_model import build_analysis_finger, install_load, model_binary
from mjfinger.dynamics.inverse import distinct_states, record_motion
from mjfinger.dynamics.reactions import ReactionSolver
from mjfinger.io.trajectory import Kinematics, euler_consistent_derivatives
from mjfinger.model.contact import make_load

RECORD = ("qfrc_inverse", "passive", "ten_length", "ten_J", "point", "point_J", "point_Jr")


def _used_path_entries(num: np.ndarray, P: int) -> np.ndarray:
    """(T, P) bool: of P path points a frame, those MuJoCo wrote at each frame: the tendons'
    points one after another, ten_wrapnum of each (num (T, ntendon)). Past them mjData keeps
    what an earlier frame left there, which no computation reads."""
    return np.arange(P)[None] < num.sum(axis=1, keepdims=True)


@pytest.mark.parametrize("target,overrides", [
    ("pinch", {}),  # the plate: the rest before the move and the hold repeat one state each
    ("disc", {}),  # a prescribed force (the rotational Jacobian too)
    ("pinch", {"model.joint.passive": "exponential"}),  # passive moments recorded
])
def test_a_repeated_state_is_recorded_once_and_copied_bit_for_bit(target, overrides):
    exp = load_experiment(target, overrides)
    setup = pipeline._RunSetup(exp)
    kin = euler_consistent_derivatives(exp.trajectory)
    found = distinct_states(kin)
    if target == "pinch":  # the reuse is engaged: most of the pinch's frames repeat a state
        assert found is not None and len(found[0]) < 0.5 * len(kin.t)
    once = record_motion(setup.finger, kin, setup.load, ReactionSolver(setup.finger))
    each = record_motion(setup.finger, kin, setup.load, ReactionSolver(setup.finger), deduplicate=False)
    for name in RECORD:
        a, b = getattr(once, name), getattr(each, name)
        assert (a is None) == (b is None), name
        if a is not None:
            assert a.shape == b.shape and np.array_equal(a, b), name
    assert each.paths.index is None and (once.paths.index is not None) == (found is not None)
    frames = lambda name: once.paths.of_frames(getattr(once.paths, name))  # the paths stay one row per state
    for name in ("num", "acc", "pulls"):
        assert np.array_equal(frames(name), getattr(each.paths, name)), name
    used = _used_path_entries(each.paths.num, each.paths.obj.shape[1])
    assert np.array_equal(frames("obj")[used], each.paths.obj[used])
    assert np.array_equal(frames("pts")[used], each.paths.pts[used])
    # and the joint reactions from them, for any forces: the same bits
    F = np.random.default_rng(0).uniform(0, 20, (len(kin.t), 11))
    tip = np.random.default_rng(1).normal(0, 2, (len(kin.t), 3))
    solver = ReactionSolver(setup.finger)
    assert np.array_equal(solver.reactions_from_record(once.paths, F, tip), solver.reactions_from_record(each.paths, F, tip))


def test_distinct_states_tells_every_repeat_and_only_repeats():
    t = np.arange(7) * 0.01
    q = np.array([[0, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, -0.0], [0, 0, 0, 1e-300],
                  [0, 0, 0, 1e-300]], float)
    zero = np.zeros_like(q)
    first, index = distinct_states(Kinematics(t, q, zero, zero, 0.01))
    # a repeat of the frame before is merged; -0.0 and a subnormal differ in their bits from 0:
    # computed on their own, never merged; a state seen again later (frame 2 as frame 0) is
    # computed again (only runs are merged)
    assert np.array_equal(first, [0, 1, 2, 4, 5]) and np.array_equal(index, [0, 1, 2, 2, 3, 4, 4])
    assert np.array_equal(q[first][index], q)
    v = zero.copy()
    v[3, 0] = 1.0  # the same posture at another speed is another state
    assert np.array_equal(distinct_states(Kinematics(t, q, v, zero, 0.01))[0], [0, 1, 2, 3, 4, 5])
    assert distinct_states(Kinematics(t, np.arange(28.0).reshape(7, 4), zero, zero, 0.01)) is None
    nan = np.full((3, 2), np.nan)  # the same NaN bits repeat; a NaN is never equal to a number
    assert np.array_equal(repeat_runs(nan)[1], [0, 0, 0]) and repeat_runs(np.array([[np.nan], [0.0]])) is None


CASES = [
    {},
    {"model.com_fraction.distal": "0.6", "model.pad.radius_mm": "7.5", "hand.length_mm": "200"},  # the body, the size
    {"model.joint.passive": "exponential", "model.joint.collateral": "ligaments"},  # a rebuilt text
    {"model.muscles": "hill"},  # muscles compiled in
    {"model.K_N_per_m": "900", "hand.palm_elevation_deg": "30", "model.joint.damping_Nms_per_rad": "0.02"},
]


def _built(overrides, save_xml: bool):
    exp = load_experiment("pinch", overrides)
    finger = build_analysis_finger(exp.params, exp.trajectory.dt)
    _, fixture = make_load(exp.params, finger, exp.trajectory)
    install_load(finger, fixture, save_xml=save_xml)
    return model_binary(finger.model), finger.model_xml


def test_a_template_copied_per_case_is_the_model_compiled_afresh():
    fresh = {}
    for i, case in enumerate(CASES):
        analysis_model._TEMPLATES.clear()  # nothing to copy: compiled from the XML
        fresh[i] = _built(case, save_xml=True)
    for i, case in list(enumerate(CASES)) * 2:  # each after every other case used (and patched copies of) the templates
        assert _built(case, save_xml=True) == fresh[i], CASES[i]
    assert len(analysis_model._TEMPLATES) >= 3  # the cases shared the templates of their texts
    for i, case in enumerate(CASES):  # and a case that saves no text: the same model
        binary, text = _built(case, save_xml=False)
        assert binary == fresh[i][0] and text == ""


@pytest.mark.parametrize("target,overrides", [
    ("pinch", {}),
    ("pinch", {"model.K_N_per_m": "84", "load.force_scale": "3"}),
    ("pinch", {"solver.reserves": "true", "load.force_scale": "20"}),  # reserves where the muscles cannot
    ("disc", {}),
])
def test_a_repeated_problem_gets_the_optimum_of_the_full_path(target, overrides, monkeypatch):
    """The active set solves each distinct frame problem once. The certified optimum of a
    frame is one point; reached from another starting set it may differ in round-off, within
    the solver's own certificate (TrajectoryQP.TOL = 1e-10 N per N of the frame's largest
    force, at least 1 N): held to 1e-10 N, tighter than that certificate for any frame, with
    the same status at every frame (measured: at most 2.3e-13 N over 31 cases)."""
    from mjfinger.dynamics import solvers
    exp = load_experiment(target, overrides)
    once = pipeline.run_pipeline(exp, model_text=False)
    monkeypatch.setattr(solvers, "FRAME_INDEPENDENT", ())  # every frame solved, as before the reuse
    each = pipeline.run_pipeline(exp, model_text=False)
    assert [str(s) for s in once.status] == [str(s) for s in each.status]
    assert np.nanmax(np.abs(once.F - each.F)) <= 1e-10
    assert np.nanmax(np.abs(once.alpha - each.alpha)) <= 1e-10
    assert np.nanmax(np.abs(once.reserve - each.reserve)) <= 1e-10
    if target == "pinch":  # the reuse is engaged
        found = repeat_runs(once.W, once.inverse.tau, once.eps)
        assert found is not None and len(found[0]) < 0.6 * len(once.F)


def test_clarabel_gives_a_repeated_problem_the_same_bits(monkeypatch):
    """Clarabel solves each frame on its own, from nothing: a repeated problem's answer is
    the same bits."""
    from mjfinger.dynamics import solvers
    exp = load_experiment("pinch", {"trajectory.duration_s": "0.25", "solver.cost": "minmax"})
    once = pipeline.run_pipeline(exp, model_text=False)
    assert repeat_runs(once.W, once.inverse.tau, once.eps) is not None  # the reuse is engaged
    monkeypatch.setattr(solvers, "FRAME_INDEPENDENT", ())
    each = pipeline.run_pipeline(exp, model_text=False)
    assert np.array_equal(once.F, each.F) and np.array_equal(once.alpha, each.alpha)


def test_the_active_sets_of_another_band_stiffness_are_reused_bit_for_bit():
    """The factorised active sets do not depend on K (only their constant part U0 does, and
    it is kept at K = 1): a case with another K finds the sets a first case factorised, and
    its forces are the same bits as from an empty table."""
    from mjfinger.dynamics.active_sets import ActiveSetTable
    from mjfinger.dynamics.tendon_qp import TrajectoryQP

    def problem(K):
        exp = load_experiment("pinch", {"model.K_N_per_m": K})
        setup = pipeline._RunSetup(exp)
        kc, inv, E, W, eps, forces, motion = setup.solve(0, len(exp.trajectory), {})
        return setup.mech, W, inv.tau, eps

    first, second = problem("300"), problem("4500")
    ActiveSetTable.clear_shared()
    cold = TrajectoryQP(second[0]).solve(*second[1:])
    factorised = len(ActiveSetTable._shared[TrajectoryQP(second[0])._key].index)
    ActiveSetTable.clear_shared()
    TrajectoryQP(first[0]).solve(*first[1:])  # the first case fills the table
    qp = TrajectoryQP(second[0])
    assert qp._table is ActiveSetTable._shared[TrajectoryQP(first[0])._key]  # one table for both K
    before = len(qp._table.index)
    warm = qp.solve(*second[1:])
    assert len(qp._table.index) - before < factorised  # sets were found, not factorised again
    for a, b in zip(cold[:2], warm[:2]):
        assert np.array_equal(a, b)
    assert [str(s) for s in cold[2]] == [str(s) for s in warm[2]]
