"""Loading the MJCF finger, name lookups, and MuJoCo's tendon lengths and moment arms.

This is the one place where MuJoCo's sparse tendon Jacobian (`data.ten_J`) is
densified. Conventions as in mjfinger.model.excursion: E = -(L(q) - L(0)) [m], positive =
shortening; W = dE/dq = -dL/dq [m/rad], positive = flexes/adducts.
"""

from __future__ import annotations

import contextlib
import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from mjfinger import JOINTS, TENDONS
from mjfinger.core.assets import MODELS_DIR
from mjfinger.core.errors import UserError
from mjfinger.io.outdir import read_marker, write_file_atomic
from mjfinger.model.mjcf_builder import hand_quat

MODEL_FILES = {
    "mujoco": MODELS_DIR / "index_finger.xml",
    "fixed": MODELS_DIR / "index_finger_fixed.xml",
    # the spatial routes refitted to model.moment_arm_data = measured (mjfinger.model.measured_arms)
    "mujoco_measured": MODELS_DIR / "index_finger_measured.xml",
    # ... and to model.moment_arm_data = evidence (mjfinger.model.moment_arm_data)
    "mujoco_evidence": MODELS_DIR / "index_finger_evidence.xml",
}


def spatial_key(moment_arm_data: str) -> str:
    """The MODEL_FILES key of the spatial routes fitted to a model.moment_arm_data choice."""
    return "mujoco" if moment_arm_data == "table2" else f"mujoco_{moment_arm_data}"


def spatial_model(params) -> str:
    """The MODEL_FILES key of the spatial model a run uses: the routes fitted to Table 2,
    or those fitted to the run's model.moment_arm_data (measured, evidence)."""
    return spatial_key(params.value("model.moment_arm_data"))


FINGERPRINT_FILE = MODELS_DIR / "fingerprint.json"
# Reference postures of the engine fingerprint [deg] (mp_flex, mp_add, pip, dip): the
# straight finger, the corners of the range of motion and a pinch-like posture, so that
# every wrap and side site of every tendon is exercised.
FINGERPRINT_POSTURES_DEG = ((0, 0, 0, 0), (45, 0, 50, 20), (90, 0, 100, 70), (0, -15, 0, 0), (0, 15, 0, 0),
                            (90, 15, 100, 70), (30, -10, 80, 40))
# Tendon lengths must agree to 1 micrometre: MuJoCo 4.0.x releases agree to round-off
# (1e-12 m), while MuJoCo 3.x moves UI by ~4 cm (a wrap's side site applied differently).
FINGERPRINT_TOL_M = 1e-6
_checked: set[tuple[str, float]] = set()


def tendon_length_fingerprint(model: mujoco.MjModel) -> np.ndarray:
    """Tendon lengths [m] of the eleven tendons at FINGERPRINT_POSTURES_DEG, shape (P, 11)."""
    finger = Finger(model)
    return np.array([finger.tendon_lengths(np.radians(q)) for q in FINGERPRINT_POSTURES_DEG])


def write_fingerprint() -> None:
    """Record the running engine's tendon lengths of each model file (after a refit)."""
    out = {"comment": "Tendon lengths [m] at reference postures, computed by `mjfinger fit-tendons` under the MuJoCo "
                      "version named; every model load compares them with the running engine (mjfinger.model.finger).",
           "mujoco_version": mujoco.__version__, "postures_deg": [list(q) for q in FINGERPRINT_POSTURES_DEG],
           "tendons": list(TENDONS), "tolerance_m": FINGERPRINT_TOL_M, "lengths_m": {}}
    for source, path in MODEL_FILES.items():
        if path.exists():  # the measured/evidence routes exist once `fit-tendons --moment-arm-data ...` has run
            out["lengths_m"][source] = tendon_length_fingerprint(mujoco.MjModel.from_xml_path(str(path))).tolist()
    text = json.dumps(out, indent=1)
    # one posture per line: readable diffs after a refit
    write_file_atomic(FINGERPRINT_FILE, _one_row_per_line(text) + "\n")


def _one_row_per_line(text: str) -> str:
    return re.sub(r"\[\s*([^\[\]]*?)\s*\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text)


def check_engine(model: mujoco.MjModel, source: str) -> None:
    """Refuse to go on when the running MuJoCo computes other tendon lengths for the model
    file of `source` than the engine its routes were fitted under (models/fingerprint.json)."""
    path = model_path(source)
    key = (str(path), path.stat().st_mtime)
    if key in _checked:
        return
    try:
        stored = json.loads(FINGERPRINT_FILE.read_text())
        ref = np.array(stored["lengths_m"][source], dtype=float)
        tol = stored["tolerance_m"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{FINGERPRINT_FILE}: missing or unreadable engine fingerprint ({exc}); "
                        "reinstall mjfinger or run `mjfinger fit-tendons`") from None
    # strict: a null, a string or a loosened tolerance would switch the check off unseen
    if ref.shape != (len(FINGERPRINT_POSTURES_DEG), len(TENDONS)) or not np.all(np.isfinite(ref)):
        raise UserError(f"{FINGERPRINT_FILE}: lengths_m.{source} must be {len(FINGERPRINT_POSTURES_DEG)} x {len(TENDONS)} "
                        "finite lengths [m]; reinstall mjfinger or run `mjfinger fit-tendons`")
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 0 < tol <= FINGERPRINT_TOL_M:
        raise UserError(f"{FINGERPRINT_FILE}: tolerance_m = {tol!r}; expected a number in (0, {FINGERPRINT_TOL_M:g}] m "
                        "(the engine check may not be loosened)")
    now = tendon_length_fingerprint(model)
    if now.shape != ref.shape or not np.all(np.isfinite(now)):
        raise UserError(f"{path}: tendon lengths under MuJoCo {mujoco.__version__} do not match {FINGERPRINT_FILE}")
    diff = np.abs(now - ref)
    if diff.max() > float(tol):
        p, t = np.unravel_index(np.argmax(diff), diff.shape)
        raise UserError(f"{path}: MuJoCo {mujoco.__version__} gives tendon {TENDONS[t]} a length {diff[p, t] * 1e3:.3f} mm "
                        f"different at posture {FINGERPRINT_POSTURES_DEG[p]} deg from the engine its routes were fitted "
                        f"under (MuJoCo {stored.get('mujoco_version', '?')}); install a matching mujoco (see "
                        "pyproject.toml) or refit with `mjfinger fit-tendons`")
    _checked.add(key)


def load_model(source: str = "mujoco") -> mujoco.MjModel:
    """The compiled model file of `source`, checked against the engine fingerprint."""
    model = mujoco.MjModel.from_xml_path(str(model_path(source)))
    check_engine(model, source)
    return model


def check_self_contained(xml: str, where: str | Path) -> None:
    """Refuse a run folder's model.xml that reaches outside itself: an <include> or an
    asset `file` (mesh, texture, ...) could read any file on the machine. mjfinger's
    models have neither."""
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise UserError(f"{where}: not a valid MJCF file ({exc})") from None
    for el in root.iter():
        if el.tag == "include":
            raise UserError(f"{where}: has <include file={el.get('file')!r}>; a run folder's model must be self-contained")
        for attr in ("file", "filename", "meshdir", "texturedir", "assetdir"):
            if el.get(attr):
                raise UserError(f"{where}: <{el.tag} {attr}={el.get(attr)!r}> reads a file; a run folder's model must be "
                                "self-contained")


def load_run_model(run_dir: Path) -> mujoco.MjModel:
    """The model a run simulated: model.mjb (every double exact) or else model.xml,
    which must be self-contained (check_self_contained)."""
    run_dir = Path(run_dir)
    mjb, xml = run_dir / "model.mjb", run_dir / "model.xml"
    for f in (mjb, xml):
        if f.is_symlink():
            raise UserError(f"{f}: is a symbolic link; expected the file `mjfinger run` wrote")
    f = xml
    try:
        from_xml = None
        if xml.exists():
            text = xml.read_text()
            check_self_contained(text, xml)
            from_xml = mujoco.MjModel.from_xml_string(text)
        if not mjb.exists():
            if from_xml is None:
                raise UserError(f"{run_dir}: no model.mjb or model.xml; expected a folder written by `mjfinger run`")
            if "model.mjb" in ((read_marker(run_dir) or {}).get("files") or []):  # the run wrote it: it was removed
                raise UserError(f"{mjb}: missing, though the run wrote it (the folder's manifest lists it); model.xml "
                                "is not exact to the last bit, and an open-loop replay amplifies that - restore it or "
                                "rerun `mjfinger run`")
            return from_xml
        f = mjb
        with mujoco_warnings():  # a damaged file's warning is the error below, not a MUJOCO_LOG.TXT in the user's folder
            model = mujoco.MjModel.from_binary_path(str(mjb))
    except (ValueError, OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{f}: cannot be loaded ({str(exc).splitlines()[0][:140]})") from None
    if from_xml is not None:  # the exact model is used; the readable one must be the same model
        differs = _model_difference(model, from_xml)
        if differs:
            raise UserError(f"{xml}: is not the model in {mjb.name} ({differs}); one of the two was edited after the run - "
                            "rerun `mjfinger run` (model.mjb, the exact model, is what replay and export use)")
    try:
        check_elements(model)
    except UserError as exc:
        raise UserError(f"{f}: {exc}; expected the model `mjfinger run` wrote") from None
    return model


# What a run's model.xml must share with its model.mjb: the geometry, inertia, joints,
# tendon routes and actuators; mj_saveLastXML writes ~7 significant digits
_MODEL_FIELDS = ("body_pos", "body_quat", "body_mass", "body_inertia", "body_ipos", "jnt_range", "jnt_axis", "geom_size",
                 "geom_pos", "site_pos", "wrap_prm", "tendon_range", "actuator_gear", "actuator_ctrlrange",
                 "actuator_gainprm", "dof_damping", "jnt_stiffness")


def _model_difference(a: mujoco.MjModel, b: mujoco.MjModel) -> str:
    """'' when two compilations are the same model to the precision of the XML, else what differs."""
    for n in ("nq", "nv", "nbody", "njnt", "ngeom", "nsite", "ntendon", "nwrap", "nu"):
        if getattr(a, n) != getattr(b, n):
            return f"{n} {getattr(a, n)} against {getattr(b, n)}"
    if not np.isclose(a.opt.timestep, b.opt.timestep, rtol=1e-6, atol=0):
        return f"timestep {a.opt.timestep:g} against {b.opt.timestep:g} s"
    for field in _MODEL_FIELDS:
        x, y = np.asarray(getattr(a, field)), np.asarray(getattr(b, field))
        if x.shape != y.shape or not np.allclose(x, y, rtol=1e-5, atol=1e-7, equal_nan=True):
            return f"{field} differs"
    return ""


@contextlib.contextmanager
def mujoco_warnings():
    """Collect MuJoCo's warning messages (yields the list they are appended to) instead of
    letting MuJoCo write them to MUJOCO_LOG.TXT in the user's working folder; the previous
    handler is restored on exit. The callers still judge by mjData.warning's counters."""
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)


REQUIRED_ELEMENTS = {"joint": JOINTS, "tendon": TENDONS, "actuator": TENDONS,
                     "body": ("hand", "proximal", "middle", "distal"), "geom": ("fingertip_pad",), "site": ("fingertip",)}
"""The named elements every mjfinger finger model has, looked up by MuJoCo's named access
(model.body("distal").id ...) throughout the package."""


def has_element(model: mujoco.MjModel, kind: str, name: str) -> bool:
    """Whether the model has an element of that kind ('body', 'actuator', ...) and name."""
    try:
        getattr(model, kind)(name)
    except KeyError:
        return False
    return True


def check_elements(model: mujoco.MjModel) -> None:
    """UserError naming the first of REQUIRED_ELEMENTS the model lacks (a foreign or damaged
    model), so that the named lookups that follow cannot fail."""
    for kind, names in REQUIRED_ELEMENTS.items():
        for name in names:
            if not has_element(model, kind, name):
                raise UserError(f"model lacks the {kind} {name!r}")


def model_path(source: str) -> Path:
    """The MJCF file of a moment-arm source ('mujoco' spatial tendons, 'fixed' coupling)."""
    if source not in MODEL_FILES:
        raise UserError(f"moment-arm source {source!r} has no MJCF model; expected one of {', '.join(MODEL_FILES)}")
    path = MODEL_FILES[source]
    if not path.exists():
        raise UserError(f"{path}: model file missing; run `mjfinger fit-tendons` to generate it")
    return path


class Finger:
    """A compiled finger model with everything looked up by name.

    Attributes: model, data (mujoco; `data` an mjData of this model, or a new one), qadr/dofadr (qpos/dof address per joint, in
    ``JOINTS`` order), tendon_ids, actuator_ids (in ``TENDONS`` order), L0: tendon
    lengths of the straight finger [m] (11,), the reference of every excursion.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData | None = None):
        self.model = model
        self.data = mujoco.MjData(model) if data is None else data
        m = model
        check_elements(m)
        jid = [m.joint(j).id for j in JOINTS]
        self.qadr = np.array([m.jnt_qposadr[i] for i in jid])
        self.dofadr = np.array([m.jnt_dofadr[i] for i in jid])
        self.tendon_ids = np.array([m.tendon(t).id for t in TENDONS])
        self.actuator_ids = np.array([m.actuator(t).id for t in TENDONS])
        self.L0 = self.tendon_lengths(np.zeros(4))
        self.source_xml: str | None = None  # the MJCF text it was compiled from, where kept (the analysis model)
        self.muscles = None  # mjfinger.dynamics.muscles.MuscleArchitecture when the model has Hill muscles (model.muscles = hill)

    @classmethod
    def load(cls, source: str = "mujoco", *, palm_elevation_deg: float | None = None,
             gravity_mps2: float | None = None) -> Finger:
        """Load models/index_finger.xml ('mujoco') or its fixed-tendon variant ('fixed')."""
        model = load_model(source)
        return cls(configure(model, palm_elevation_deg=palm_elevation_deg, gravity_mps2=gravity_mps2))

    # ------------------------------------------------------------------
    def set_posture(self, q: np.ndarray) -> None:
        """Set the four joint angles [rad] (other qpos untouched) and update kinematics and tendons."""
        d = self.data
        d.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)
        mujoco.mj_tendon(self.model, d)

    def tendon_jacobian(self) -> np.ndarray:
        """dL/dq [m/rad] of the eleven tendons at the current state, shape (11, 4)."""
        J = dense_tendon_jacobians(self.model, self.data.ten_J[None])[0]
        return J[np.ix_(self.tendon_ids, self.dofadr)]

    def tendon_lengths(self, q: np.ndarray) -> np.ndarray:
        """Tendon lengths L(q) [m], shape (11,)."""
        self.set_posture(q)
        return self.data.ten_length[self.tendon_ids].copy()

    def excursions_and_moment_arms(self, q: np.ndarray, *, lu_origin: str = "fdp") -> tuple[np.ndarray, np.ndarray]:
        """E [m] (T, 11) and W [m/rad] (T, 11, 4) from MuJoCo at postures q [rad] (T, 4).

        The LU path in the MJCF is the lumbrical's own (eq. 4i without -E_FDP): with
        ``lu_origin='fdp'`` (the paper's reading) FDP's excursion is subtracted here,
        because the LU origin travels with the FDP tendon.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        E = np.zeros((len(q), len(TENDONS)))
        W = np.zeros((len(q), len(TENDONS), 4))
        for i, qi in enumerate(q):
            L = self.tendon_lengths(qi)
            E[i] = -(L - self.L0)
            W[i] = -self.tendon_jacobian()
        if lu_origin == "fdp":
            lu, fdp = TENDONS.index("LU"), TENDONS.index("FDP")
            E[:, lu] -= E[:, fdp]
            W[:, lu] -= W[:, fdp]
        return E, W


def dense_tendon_jacobians(m: mujoco.MjModel, ten_J: np.ndarray) -> np.ndarray:
    """Sparse `data.ten_J` values of T states, shape (T, nnz), to dense dL/dq, shape
    (T, ntendon, nv). The one place MuJoCo 4's sparse tendon Jacobian is densified; its
    pattern (ten_J_rownnz/rowadr/colind) is a property of the model, the same in every
    state, so many frames are densified in one vectorised scatter."""
    if not hasattr(m, "ten_J_rownnz"):  # MuJoCo 3: data.ten_J is already dense
        return np.asarray(ten_J).reshape(len(ten_J), m.ntendon, m.nv)
    rows = np.repeat(np.arange(m.ntendon), m.ten_J_rownnz)
    idx = np.concatenate([np.arange(a, a + c) for a, c in zip(m.ten_J_rowadr, m.ten_J_rownnz)]) if m.ntendon else np.zeros(0, int)
    J = np.zeros((len(ten_J), m.ntendon, m.nv))
    J[:, rows, m.ten_J_colind[idx]] = np.asarray(ten_J)[:, idx]
    return J


def configure(model: mujoco.MjModel, *, palm_elevation_deg: float | None = None,
              gravity_mps2: float | None = None) -> mujoco.MjModel:
    """Set the palm elevation (orientation of the fixed `hand` body) and gravity in place."""
    if palm_elevation_deg is not None:
        hid = model.body("hand").id
        model.body_quat[hid] = hand_quat(math.radians(palm_elevation_deg))
    if gravity_mps2 is not None:
        model.opt.gravity[:] = (0.0, 0.0, -gravity_mps2)
    return model


def tendon_excursions_and_moment_arms(q: np.ndarray, *, source: str = "mujoco", lu_origin: str = "fdp") -> tuple[np.ndarray, np.ndarray]:
    """E [m] and W [m/rad] of the MJCF model (`source` 'mujoco' or 'fixed') at one posture
    q [rad] (4,) -> (11,), (11, 4); or T postures (T, 4) -> (T, 11), (T, 11, 4)."""
    finger = Finger.load(source)
    q = np.asarray(q, dtype=float)
    E, W = finger.excursions_and_moment_arms(q, lu_origin=lu_origin)
    return (E[0], W[0]) if q.ndim == 1 else (E, W)
