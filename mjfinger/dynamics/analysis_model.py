"""The analysis model: one recipe for the finger as every stage computes with it.

`build_analysis_finger` is the model a run simulates (routes or measured routes,
subject scaling, optional Hill muscles, palm elevation and gravity, body parameters,
limits and contacts off, Euler at the frame interval); `static_finger` is the same
finger for static questions (capability: no gravity, no integrator). Both go through
`apply_body_parameters` and `palm_elevation_from_horizontal`, so they cannot drift apart.
"""

from __future__ import annotations

import collections
import copy
import hashlib
import os
import tempfile
import threading
from pathlib import Path

import mujoco
import numpy as np

from mjfinger import JOINTS
from mjfinger.core.errors import UserError
from mjfinger.core.params import ParameterSet
from mjfinger.dynamics.inverse import disable_limits
from mjfinger.dynamics.muscles import MuscleArchitecture, with_muscles
from mjfinger.model.contact import PlateFixture, set_load_elements, with_load_elements
from mjfinger.model.finger import Finger, check_engine, configure, load_model, model_path, spatial_model
from mjfinger.model.lesions import lesion_of, transferred_xml
from mjfinger.model.mjcf_builder import com_position, pad_geometry
from mjfinger.model.passive import passive_curves, set_ligament_slack, with_collateral_ligaments, with_passive_tendons
from mjfinger.model.scaling import check_scalable, scale_to_subject


def build_analysis_finger(params: ParameterSet, h: float, source: str = "mujoco") -> Finger:
    """The finger as simulated: palm elevation and gravity from params, joint limits off,
    Euler integrator with timestep = frame interval h (so replay reproduces the
    Euler-consistent derivatives of mjfinger.io.trajectory)."""
    key = spatial_model(params) if source == "mujoco" else source  # the measured routes where asked for
    xml = model_path(key).read_text()
    check_scalable(params)  # before any compile: a size the source cannot take is an input error
    lesion = lesion_of(params)
    curves = passive_curves(params)
    ligaments = params.value("model.joint.collateral") != "none"
    rebuilt = bool(lesion.transfers and source == "mujoco") or bool(curves) or ligaments
    if rebuilt:
        # the engine check is of the committed routes; the transfers then reroute the donors,
        # and the passive joint curves add their dead-band springs (mjfinger.model.passive)
        check_engine(compiled_template(xml), key)
        if lesion.transfers and source == "mujoco":
            xml = transferred_xml(xml, lesion, params.value("model.transfer_route"))
        xml = with_collateral_ligaments(with_passive_tendons(xml, curves), params)

    def compiled(text: str) -> mujoco.MjModel:
        # the load as MuJoCo elements (inert until the run's load is known: install_load);
        # a subject's size scales the compiled model (mjfinger.model.scaling), no refit
        text = with_load_elements(text)
        model = compiled_template(text)
        if not rebuilt:
            check_engine(model, key)
        scale_to_subject(model, params)
        set_ligament_slack(model, params)  # slack lengths of the scaled finger
        return model

    arch = None
    if params.value("model.muscles") == "hill":
        if source != "mujoco" or params.value("model.moment_arm_source") != "mujoco" or \
                params.value("model.force_transmission") != "paper":
            raise UserError("model.muscles = hill needs model.moment_arm_source = mujoco and model.force_transmission = "
                            "paper: the muscles' fibre lengths and velocities come from the MJCF tendons")
        arch = MuscleArchitecture.from_params(params, compiled(xml))
        xml = with_muscles(xml, arch)
    model = compiled(xml)
    configure(model, palm_elevation_deg=palm_elevation_from_horizontal(params), gravity_mps2=params.si("hand.gravity_mps2"))
    data = mujoco.MjData(model)  # one mjData for mj_setConst and the run (its size does not change)
    apply_body_parameters(model, params, data)
    disable_limits(model)
    # no MuJoCo contacts or constraints take part (the load is an explicit force)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    model.opt.timestep = h
    model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_EULER)
    finger = Finger(model, data)
    finger.muscles = arch
    finger.source_xml = with_load_elements(xml)  # what the model was compiled from (install_load saves it as text)
    set_load_elements(model, None)  # the pad-centre site on the pad as moved by apply_body_parameters
    # the exact model simulated is saved by install_load once the load is known (mj_saveLastXML
    # copies the compiled values - palm elevation, timestep, flags - back into source_xml)
    finger.model_xml = None
    return finger


TEMPLATES_KEPT = 8  # compiled templates kept per process (a sweep's cases share one or a few texts)
_TEMPLATES: collections.OrderedDict[str, mujoco.MjModel] = collections.OrderedDict()
_TEMPLATES_LOCK = threading.Lock()


def compiled_template(text: str) -> mujoco.MjModel:
    """A fresh copy of the MJCF text compiled (mj_copyModel of a model compiled once per
    process and text): every array the same as from_xml_string's, without the compile (1 ms,
    the largest part of a lean case's set-up). The caller may change its copy at will."""
    key = hashlib.sha256(text.encode()).hexdigest()
    with _TEMPLATES_LOCK:
        model = _TEMPLATES.get(key)
        if model is not None:
            _TEMPLATES.move_to_end(key)
    if model is None:
        model = mujoco.MjModel.from_xml_string(text)
        with _TEMPLATES_LOCK:
            _TEMPLATES[key] = model
            while len(_TEMPLATES) > TEMPLATES_KEPT:
                _TEMPLATES.popitem(last=False)
    return copy.copy(model)  # (MjModel's copy is mj_copyModel: a deep copy)


def install_load(finger: Finger, fixture: PlateFixture | None, *, save_xml: bool = True) -> None:
    """Give the run model's load elements the run's fixture and save the model text again;
    save_xml=False leaves finger.model_xml '' (a run that writes no model files)."""
    set_load_elements(finger.model, fixture)
    if save_xml:
        # mj_saveLastXML writes the last MJCF parsed with this model's values: the model came
        # from a template, so its text is parsed again here, just before
        mujoco.MjModel.from_xml_string(finger.source_xml)
        finger.model_xml = saved_xml(finger.model)
    else:
        finger.model_xml = ""


def palm_elevation_from_horizontal(params: ParameterSet) -> float:
    """The palm's elevation above the horizontal [deg] (what the model's hand frame uses)
    from hand.palm_elevation_deg and its reading hand.palm_elevation_reference."""
    gamma = float(params.value("hand.palm_elevation_deg"))
    reference = params.value("hand.palm_elevation_reference")
    return gamma if reference == "horizontal" else 90.0 - gamma


def apply_body_parameters(model: mujoco.MjModel, params: ParameterSet, data: mujoco.MjData | None = None) -> None:
    """Set, in the compiled model, the numbers that are parameters but not routes: the
    fingertip pad (model.pad.*), the segment centres of mass (model.com_fraction.*),
    the joint damping (model.joint.damping_Nms_per_rad) and the passive joint springs
    (model.joint.stiffness_Nm_per_rad.*, about model.joint.rest_deg.*). data: an mjData of
    the model for mj_setConst (a new one if None)."""
    pad = model.geom("fingertip_pad").id
    tip = model.site("fingertip").id
    model.geom_pos[pad], model.geom_size[pad][0], model.site_pos[tip] = pad_geometry(params)
    for seg in ("proximal", "middle", "distal"):
        model.body_ipos[model.body(seg).id] = com_position(params, seg)
    b = float(params.si("model.joint.damping_Nms_per_rad"))
    for j in JOINTS:  # damping, and passive joint springs about the rest posture (0 = the paper's model)
        jid = model.joint(j).id
        model.dof_damping[model.jnt_dofadr[jid]] = b
        model.jnt_stiffness[jid] = float(params.si(f"model.joint.stiffness_Nm_per_rad.{j}"))
        model.qpos_spring[model.jnt_qposadr[jid]] = float(params.si(f"model.joint.rest_deg.{j}"))
    mujoco.mj_setConst(model, mujoco.MjData(model) if data is None else data)  # derived quantities after the body changes


def model_binary(model: mujoco.MjModel) -> bytes:
    """The compiled model as MuJoCo's binary (.mjb) bytes, written to memory."""
    buf = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    return buf.tobytes()


def saved_xml(model: mujoco.MjModel) -> str:
    """The model as MJCF text (mj_saveLastXML: the last XML loaded, with the model's current values), via a temporary file."""
    fd, name = tempfile.mkstemp(suffix=".xml")
    os.close(fd)
    path = Path(name)
    try:
        mujoco.mj_saveLastXML(str(path), model)
        return path.read_text()
    finally:
        path.unlink(missing_ok=True)


def static_finger(params: ParameterSet) -> Finger:
    """The finger for static questions (capability): the spatial routes with the fingertip
    site, scaled to the subject, the palm elevation of params, no gravity, and the same
    body parameters as the run's model (apply_body_parameters)."""
    model = load_model(spatial_model(params))  # (checked against the engine fingerprint)
    lesion, curves = lesion_of(params), passive_curves(params)
    if lesion.transfers or curves or params.value("model.joint.collateral") != "none":
        xml = model_path(spatial_model(params)).read_text()  # the donors rerouted (mjfinger.model.lesions), the
        if lesion.transfers:  # passive structures added (mjfinger.model.passive)
            xml = transferred_xml(xml, lesion, params.value("model.transfer_route"))
        model = mujoco.MjModel.from_xml_string(with_collateral_ligaments(with_passive_tendons(xml, curves), params))
    scale_to_subject(model, params)
    set_ligament_slack(model, params)
    configure(model, palm_elevation_deg=palm_elevation_from_horizontal(params), gravity_mps2=0.0)
    apply_body_parameters(model, params)
    return Finger(model)
