"""Where each setting acts: the one registry that lets a run refuse a key that would do nothing.

Every parameter of mjfinger/data/parameters.toml and every key an experiment file may
set is declared here with the condition under which it acts (an explicit opt-in: a key
that is not declared is refused, and tests/test_effects.py fails on a parameter added to
parameters.toml without a declaration). A key set by the user whose condition does not
hold in the run is refused with the reason (exit 2), instead of running without it.
"""

from __future__ import annotations

from mjfinger.model.scaling import SEGMENTS as SCALED_SEGMENTS

# ----------------------------------------------------------------------------
# Parameters (mjfinger/data/parameters.toml): prefix -> scope, first match wins
# ----------------------------------------------------------------------------
# run       acts in every run
# scaled    a segment length that scales the compiled model at run time (mjfinger.model.scaling)
# compiled  compiled into models/index_finger.xml by `mjfinger fit-tendons`: a run cannot change it
# analytic  acts only through the analytic excursion model (model.moment_arm_source = analytic)
# hill      a Hill-muscle constant (model.muscles = hill)
# mot       read with an OpenSim .mot/.sto trajectory (its coordinates, its ExternalLoads)
# springs   the rest posture of a joint's passive spring: acts only with that joint's stiffness > 0 (or as the
#           relaxed posture of model.epsilon_reading = relaxed)
# passive   a number of the nonlinear passive joint curves: acts only with model.joint.passive = exponential
# collateral a number of the MP collateral ligaments: acts only with model.joint.collateral = ligaments
PARAMETER_SCOPES: tuple[tuple[str, str], ...] = (
    *((f"segment.{s}.length", "scaled") for s in SCALED_SEGMENTS),
    ("segment.", "compiled"),
    ("range_deg.", "compiled"),
    ("anatomy.", "compiled"),  # the soft-tissue envelope the routes are fitted inside (mjfinger.fitting.anatomy)
    ("excursion.", "analytic"),
    ("model.beta_RB", "analytic"),
    ("model.beta_UB", "analytic"),
    ("model.hood_excursion", "analytic"),
    ("model.fibre_length_mm.", "hill"),
    ("model.muscle.specific_tension_Pa", "run"),  # every muscle's strength (activations, caps, capability)
    ("model.muscle.", "hill"),
    ("model.joint.rest_deg.", "springs"),
    *((f"model.joint.passive_{g}", "passive") for g in ("lower_deg", "upper_deg", "stiffness_Nm_per_rad",
                                                        "curvature_per_rad", "knots")),
    ("model.joint.ligament.", "collateral"),
    ("trajectory.column_map", "mot"),
    ("load.external_loads", "mot"),
    ("load.emg", "run"),
    ("model.", "run"),
    ("hand.", "run"),
    ("load.force_scale", "run"),
    ("solver.", "run"),
    ("output.", "run"),
)

# ----------------------------------------------------------------------------
# Experiment keys (not in parameters.toml): read by one trajectory kind or load kind
# ----------------------------------------------------------------------------
EXPERIMENT_KEYS = ("experiment.name", "trajectory.kind", "load.kind", "load.direction")
TRAJECTORY_KEYS: dict[str, tuple[str, ...]] = {  # trajectory.kind -> the keys its generator reads
    "pinch": ("trajectory.dt_s", "trajectory.duration_s", "trajectory.move_start_s", "trajectory.move_end_s",
              "trajectory.start_deg.mp_flex", "trajectory.start_deg.pip", "trajectory.end_deg.mp_flex",
              "trajectory.end_deg.pip", "trajectory.mp_add_deg", "trajectory.dip_deg"),
    "disc": ("trajectory.dt_s", "trajectory.duration_s", "trajectory.move_start_s", "trajectory.move_end_s",
             *(f"trajectory.{e}_deg.{j}" for e in ("start", "end") for j in ("mp_flex", "mp_add", "pip", "dip"))),
    "csv": ("trajectory.file",),
}
LOAD_KEYS: dict[str, tuple[str, ...]] = {  # load.kind -> the keys mjfinger.model.contact.make_load reads
    "none": (),
    "plate": ("load.stiffness_N_per_m", "load.damping_Ns_per_m", "load.target_force_N", "load.direction"),
    "finger_frame": ("load.tangential_N", "load.normal_N"),
}


UNREAD = "is not a setting mjfinger reads"

# the criteria solved twice for a unique answer (mjfinger.dynamics.criteria, `tie_break`; a
# layer above this one: tests/test_criteria.py checks the two agree)
TIE_BREAK_CRITERIA = ("minmax", "force1")  # experiment_key_reason's answer for a key no kind reads


def is_experiment_key(key: str) -> bool:
    """Whether `key` is a setting some trajectory kind or load kind reads (not a parameter)."""
    return (key in EXPERIMENT_KEYS or any(key in keys for keys in TRAJECTORY_KEYS.values())
            or any(key in keys for keys in LOAD_KEYS.values()))


def parameter_scope(key: str) -> str | None:
    """The scope of a parameters.toml key (PARAMETER_SCOPES), None if it is not declared."""
    for prefix, scope in PARAMETER_SCOPES:
        if key == prefix or (prefix.endswith(".") and key.startswith(prefix)) or key.startswith(prefix + "."):
            return scope
    return None


def ineffective_reason(key: str, moment_arm_source: str, muscles: str = "hill", trajectory: str = "mot",
                       params=None) -> str | None:
    """Why overriding the parameter `key` would have no effect (None if it acts), for this
    moment-arm source, model.muscles setting and trajectory kind ('mot' for an OpenSim
    motion file, else anything). `params` (a ParameterSet), when given, decides the
    conditions that depend on other values (a spring's rest posture needs its stiffness).
    The defaults are where every key acts."""
    scope = parameter_scope(key)
    if scope is None and is_experiment_key(key):
        return None  # read by its trajectory or load kind: experiment_key_reason's business
    if scope is None:
        return "is not declared in mjfinger.config.effects (a parameter must say where it acts)"
    if scope == "hill" and muscles != "hill":
        return f"sets the Hill muscles, but model.muscles = {muscles}; add --set model.muscles=hill or drop it"
    if scope == "mot" and trajectory != "mot":
        return "is read with an OpenSim .mot/.sto trajectory; this run reads no such file"
    if scope == "compiled":
        return ("is compiled into models/index_finger.xml; change mjfinger/data/parameters.toml and run "
                "`mjfinger fit-tendons` to rebuild the model")
    if scope == "analytic" and moment_arm_source != "analytic":
        return (f"acts only through the analytic excursion model, but model.moment_arm_source = {moment_arm_source} "
                "(whose routing is fitted to the defaults); add --set model.moment_arm_source=analytic")
    if key == "solver.reserve_weight" and params is not None and not params.value("solver.reserves"):
        return "weights the reserve moments, but solver.reserves = false; set --set solver.reserves=true as well or drop it"
    if key == "solver.tie_tolerance" and params is not None and params.value("solver.cost") not in TIE_BREAK_CRITERIA:
        return (f"bounds the tie-break of a criterion with many optima ({' or '.join(TIE_BREAK_CRITERIA)}), but "
                f"solver.cost = {params.value('solver.cost')}; drop it")
    if key == "model.transfer_route" and params is not None and not params.value("model.transfer"):
        return "routes a transferred tendon, but model.transfer is empty; drop it"
    if key.startswith("model.muscle.transfer_posture_deg.") and params is not None and not params.value("model.transfer"):
        return "sets the posture a transferred muscle's tension is set at, but model.transfer is empty; drop it"
    if key == "solver.emg_tolerance" and params is not None and not params.value("load.emg"):
        return "bounds the activations to the EMG of load.emg, but load.emg is empty; set --set load.emg=FILE.csv or drop it"
    if scope == "passive" and params is not None and params.value("model.joint.passive") == "none":
        return ("shapes the nonlinear passive joint moments, but model.joint.passive = none; add --set "
                "model.joint.passive=exponential or drop it")
    if scope == "collateral" and params is not None and params.value("model.joint.collateral") == "none":
        return ("shapes the MP collateral ligaments, but model.joint.collateral = none; add --set "
                "model.joint.collateral=ligaments or drop it")
    if scope == "springs" and params is not None and params.value("model.epsilon_reading") != "relaxed":
        joint = key.rsplit(".", 1)[1]
        stiffness = f"model.joint.stiffness_Nm_per_rad.{joint}"
        if stiffness in params and not params.value(stiffness) > 0:
            return (f"is the rest posture of the {joint} joint's passive spring, but {stiffness} = 0 (no spring, no "
                    f"moment); set {stiffness} as well or drop it")
    return None


# `mjfinger capability` solves a static posture (no trajectory, no load, no gravity: the
# fingertip force is the unknown) by linear programmes: these keys have nothing to act on
CAPABILITY_IDLE = ("load.", "trajectory.", "solver.reserves", "solver.method", "solver.cost", "solver.emg_tolerance",
                   "solver.alpha_pull", "solver.reserve_weight", "solver.tie_tolerance", "output.", "hand.gravity_mps2")


def capability_reason(key: str, moment_arm_source: str, muscles: str) -> str | None:
    """Why `--set key` would do nothing in `mjfinger capability` (None if it acts)."""
    if any(key == p or (p.endswith(".") and key.startswith(p)) for p in CAPABILITY_IDLE):
        return ("does not act in `mjfinger capability`: a static posture's largest fingertip forces (no trajectory, "
                "no load, no gravity, no reserves; its figure is capability.png)")
    return ineffective_reason(key, moment_arm_source, muscles, trajectory="")


def experiment_key_reason(key: str, trajectory_kind: str | None, load_kind: str | None,
                          prescribed_force: bool = False) -> str | None:
    """Why the experiment key `key` (one that parameters.toml does not hold) would have no
    effect in this experiment (None if it acts): each is read by one trajectory kind or
    load kind. prescribed_force: the trajectory file gives the fingertip force, so no
    load.* key but load.force_scale acts."""
    if key in ("experiment.name", "trajectory.kind"):
        return None
    if key.startswith("load.") and prescribed_force:
        return "sets the fixture's load, but the trajectory file prescribes the fingertip force (its tip_f* columns)"
    if key == "load.kind":
        return None
    if key.startswith("trajectory."):
        kinds = [k for k, keys in TRAJECTORY_KEYS.items() if key in keys]
        if trajectory_kind in kinds:
            return None
        if kinds:
            return (f"is read only with trajectory.kind = {' or '.join(kinds)}, but this experiment's trajectory.kind = "
                    f"{trajectory_kind}")
    if key.startswith("load."):
        kinds = [k for k, keys in LOAD_KEYS.items() if key in keys]
        if (load_kind or "none") in kinds:
            return None
        if kinds:
            return f"is read only with load.kind = {' or '.join(kinds)}, but this experiment's load.kind = {load_kind or 'none'}"
    return UNREAD
