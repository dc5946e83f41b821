"""Off-screen video of a run: the finger, the fixture, tendons coloured by force.

One `mujoco.Renderer` is reused for every frame, shadows and reflections are off
(they dominate the cost of software rendering). The time and the phase are written
on each frame. The OpenGL backend is MuJoCo's `MUJOCO_GL` (mjfinger sets EGL by
default, which runs on a GPU or on Mesa's software EGL); when EGL cannot start,
rendering is retried once in a child process with OSMesa, and when neither works the
run goes on without a video and says so.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import signal
import subprocess
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path

import mujoco
import numpy as np

from mjfinger import JOINTS, TENDONS
from mjfinger.core.errors import UserError
from mjfinger.core.progress import StageProgress
from mjfinger.io.frames import column_block, count_frames, read_run_frames
from mjfinger.io.outdir import atomic_path, read_json, refuse_foreign, write_file_atomic
from mjfinger.model.contact import PlateFixture
from mjfinger.model.finger import check_self_contained, load_run_model
from mjfinger.model.lesions import TRANSFER_RGBA
from mjfinger.output.plots import PLOT_MAX_POINTS, phases
from mjfinger.output.video_overlay import (
    NOTE_RGB,
    TEXT_RGB,
    LabelLayout,
    VideoStyle,
    bone_segments,
    colour_bar,
    draw_labels,
    draw_lines,
    label_sites,
    mp_link_turn,
    project,
)

VIDEO_FPS = 30
MIN_FRAMES = 150
DEFAULT_STYLE = VideoStyle()  # 640x480, the colour scale from the run's largest force
WIDTH, HEIGHT = DEFAULT_STYLE.width, DEFAULT_STYLE.height
GREY = np.array([0.75, 0.75, 0.75, 0.35])


class NoGLError(RuntimeError):
    """No OpenGL context could be created."""


COLORMAP = "plasma"  # perceptual: force reads as brightness too
SILENT_N = 0.05  # below this a tendon is drawn thin and grey
TENDON_WIDTH_M = 0.0011  # drawn radius of a tendon carrying force (the model's own is 0.5 mm)
ARROW_M_PER_N = 0.03  # tip-force arrow length per newton of the largest force, at most 3 cm
ARROW_RADIUS_M = 0.0018  # drawn radius of the load arrow
ARROW_RGBA = (0.05, 0.75, 0.15, 1.0)
ARROW_IN_FRONT_M = 0.03  # the load arrow drawn this much nearer the camera: in front of the plate and the disc
TRIAD_ORIGIN_M = np.array([0.0, 0.0, -0.045])  # below the MP joint (the world origin), clear of the finger
TRIAD_LENGTH_M = 0.015
TRIAD_RGBA = ((0.85, 0.15, 0.1, 1.0), (0.1, 0.55, 0.6, 1.0), (0.15, 0.3, 0.9, 1.0))  # y teal: green is the load's
DISC_RGBA = (0.55, 0.7, 0.9, 0.22)  # faint: the load arrow inside it stays visible (it is drawn first, opaque)


TRANSFER_RGBA_VIDEO = np.array([float(v) for v in TRANSFER_RGBA.split()], dtype=np.float32)


def force_colour(s: np.ndarray) -> np.ndarray:
    """RGBA of force fractions s in [0, 1] (..., 4) on the colour map."""
    from matplotlib import colormaps

    return colormaps[COLORMAP](np.clip(s, 0.0, 1.0))


def tendon_colours(F: np.ndarray, F_ref: float) -> np.ndarray:
    """RGBA per tendon (11, 4): translucent grey while silent, else the colour map from
    0 to F_ref newtons (the colour bar of the video)."""
    F = np.asarray(F, dtype=float)
    s = np.clip(np.where(np.isfinite(F), F, 0.0) / max(F_ref, 1e-9), 0.0, 1.0)
    rgba = force_colour(s)
    rgba[~(F >= SILENT_N)] = GREY  # NaN too: no force known
    return rgba


def _frame_along(z: np.ndarray) -> np.ndarray:
    """A rotation matrix (3, 3) whose third column is the unit vector z."""
    z = z / np.linalg.norm(z)
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _add_arrow(scene, start: np.ndarray, end: np.ndarray, rgba, radius: float = ARROW_RADIUS_M) -> None:
    """A force arrow from start to end [m] (world) of shaft radius `radius` [m] in an mjvScene."""
    length = float(np.linalg.norm(end - start))
    if scene.ngeom >= scene.maxgeom or length < 1e-6:
        return
    R = _frame_along(end - start)  # an arrow geom points along its local z from pos; it is drawn size[2] / 2 long (measured)
    mujoco.mjv_initGeom(scene.geoms[scene.ngeom], int(mujoco.mjtGeom.mjGEOM_ARROW),
                        np.array([radius, radius, 2 * length]),
                        np.asarray(start, dtype=float), R.ravel(), np.asarray(rgba, dtype=np.float32))
    scene.ngeom += 1


def toward_camera(points: np.ndarray, camera_pos: np.ndarray, nearer_m: float, reference: np.ndarray) -> tuple:
    """Points (n, 3) [m] moved toward the camera by a scaling about the camera's centre,
    so that `reference` comes nearer_m closer: every point keeps its place in the
    picture, and a length scaled by the returned factor keeps its drawn size. This puts
    the load arrow in front of the plate (or disc) it comes through."""
    factor = 1.0 - nearer_m / max(float(np.linalg.norm(reference - camera_pos)), 2 * nearer_m)
    return camera_pos + factor * (np.asarray(points) - camera_pos), factor


def _add_disc(scene, centre: np.ndarray, axis: np.ndarray, radius: float, rgba) -> None:
    """A disc (flat cylinder, 4 mm thick) of `radius` [m] about `axis` through `centre`."""
    if scene.ngeom >= scene.maxgeom:
        return
    R = _frame_along(axis)  # a cylinder is symmetric about z: the other axes do not matter
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, int(mujoco.mjtGeom.mjGEOM_CYLINDER), np.array([radius, 0.002, 0.0]), centre, R.ravel(),
                        np.asarray(rgba, dtype=np.float32))
    scene.ngeom += 1


def fixture_model(summary: dict):
    """The experiment's fixture as its own MJCF model (dm_control.mjcf), or None: a plate
    whose top face is the spring-dashpot surface (its normal the plate's local +z)."""
    from dm_control import mjcf

    fx = summary.get("fixture")
    if fx is None:
        return None
    plate = mjcf.RootElement(model="fixture")
    plate.worldbody.add("geom", name="plate", type="box", size=[0.02, 0.015, 0.002], pos=[0, 0, -0.002],
                        rgba=[0.55, 0.7, 0.9, 0.8], contype=0, conaffinity=0)
    return plate


def scene_model(model_xml: str, summary: dict, style: VideoStyle = DEFAULT_STYLE) -> mujoco.MjModel:
    """The run's model plus what a viewer needs - sky, light, camera - and the fixture
    attached where the run placed it (built with dm_control's mjcf)."""
    from dm_control import mjcf

    scene = mjcf.from_xml_string(model_xml)
    vis = scene.visual
    vis.quality.shadowsize = 0
    # tendon segments are drawn as capsules: coarse tessellation and light MSAA keep a
    # software-rendered frame at ~10-15 ms instead of ~90 ms
    vis.quality.numslices, vis.quality.numstacks, vis.quality.offsamples = 12, 6, 2
    vis.get_children("global").offwidth, vis.get_children("global").offheight = style.width, style.height
    vis.headlight.ambient, vis.headlight.diffuse = [0.35, 0.35, 0.35], [0.65, 0.65, 0.65]
    scene.asset.add("texture", name="sky", type="skybox", builtin="gradient", rgb1=[1.0, 1.0, 1.0],
                    rgb2=[0.82, 0.87, 0.93], width=64, height=64)
    scene.worldbody.add("light", pos=[0.05, -0.3, 0.3], dir=[-0.1, 0.7, -0.7], castshadow=False, diffuse=[0.4, 0.4, 0.4])
    # looks along +y at the sagittal plane (camera -z = world +y, camera y = world z)
    scene.worldbody.add("camera", name="video", pos=[0.04, -0.24, -0.01], quat=[0.70710678, 0.70710678, 0.0, 0.0], fovy=34)
    plate = fixture_model(summary)
    if plate is not None:
        fx = PlateFixture.from_summary(summary.get("fixture"), "summary.json")
        quat = np.zeros(4)
        mujoco.mju_quatZ2Vec(quat, fx.normal)  # plate +z along the fixture normal
        frame = scene.attach(plate)
        frame.pos, frame.quat = list(fx.point), list(quat)
    return mujoco.MjModel.from_xml_string(scene.to_xml_string(), scene.get_assets())


def main_motion_view(model: mujoco.MjModel, q: np.ndarray) -> str:
    """Point the video camera at the run's main motion and say which view it is. The side
    view (along the flexion axes, the model's own camera) unless MP ab/adduction moves
    the most (the disc rotation): then the camera looks along the ab/adduction axis from
    distal, where that motion is in the picture's plane. q: the frames' angles [rad] (T, 4)."""
    span = np.ptp(q, axis=0)
    if span[JOINTS.index("mp_add")] <= max(span[JOINTS.index(j)] for j in ("mp_flex", "pip", "dip")):
        return "side view (along the flexion axes)"
    d = mujoco.MjData(model)
    d.qpos[[model.jnt_qposadr[model.joint(j).id] for j in JOINTS]] = q[0]
    mujoco.mj_kinematics(model, d)
    axis = d.xaxis[model.joint("mp_add").id].copy()
    mp, tip = d.xanchor[model.joint("mp_flex").id], d.site_xpos[model.site("fingertip").id]
    axis *= np.sign(axis @ (tip - mp)) or 1.0  # pointing distally
    lookat = 0.5 * (mp + tip)
    z_cam = axis  # the camera looks along -z: from distal back along the axis
    x_cam = np.cross([0.0, 0.0, 1.0], z_cam)
    x_cam = x_cam / np.linalg.norm(x_cam) if np.linalg.norm(x_cam) > 1e-6 else np.array([0.0, 1.0, 0.0])
    y_cam = np.cross(z_cam, x_cam)
    cam = model.camera("video").id
    model.cam_pos[cam] = lookat + CLOSE_VIEW_M * z_cam
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x_cam, y_cam, z_cam]).ravel())
    model.cam_quat[cam] = quat
    return "view from distal along the MP ab/adduction axis"


CLOSE_VIEW_M = 0.16  # camera distance of the view along the ab/adduction axis [m]


DISC_RADIUS_M = 0.025  # the reconstructed disc (the paper's Figure 4 was lost)


def video_frame_count(t: np.ndarray) -> int:
    """How many frames the video of a run with time stamps t [s] has (slow motion below MIN_FRAMES)."""
    return max(int(round(float(t[-1] - t[0]) * VIDEO_FPS)) + 1, MIN_FRAMES)


def render_frames(model: mujoco.MjModel, t: np.ndarray, q: np.ndarray, F: np.ndarray, phase_of: list[str],
                  tip_force: np.ndarray | None = None, disc: bool = False, *, notes: tuple[str, ...] = (),
                  style: VideoStyle = DEFAULT_STYLE, tick=None) -> Iterator[np.ndarray]:
    """Frames (H, W, 3) uint8, one at a time, at VIDEO_FPS from the recorded motion
    q [rad] (T, 4): memory is one frame, whatever the length of the video. Tendons are
    drawn thick, coloured by force (the colour bar, 0 to style.colour_max_N or the run's
    largest force) and labelled; tip_force [N] (T, 3), the external force on the
    fingertip, is drawn as an arrow into the pad, in front of the fixture; disc: the
    reconstructed disc of the disc rotation, rolling with the pad."""
    from PIL import Image, ImageDraw

    d = mujoco.MjData(model)
    qadr = [model.jnt_qposadr[model.joint(j).id] for j in JOINTS]
    tid = [model.tendon(tn).id for tn in TENDONS]
    # at least MIN_FRAMES frames: short trials play in slow motion (factor on screen)
    duration = float(t[-1] - t[0])
    n_frames = video_frame_count(t)
    times = np.linspace(t[0], t[-1], n_frames)
    slow = (n_frames / VIDEO_FPS) / max(duration, 1e-9)
    idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    F_run = float(np.nanmax(F)) if np.any(np.isfinite(F)) else 1.0
    F_ref = style.colour_max_N or F_run
    scale_note = (f"colour scale fixed at 0-{F_ref:g} N (render --colour-max); forces above it drawn at its top"
                  if style.colour_max_N else
                  f"colour scale 0-{F_ref:.1f} N: this run's largest force (render --colour-max N fixes it)")
    tip = np.zeros((len(t), 3)) if tip_force is None else np.nan_to_num(np.asarray(tip_force, dtype=float))
    f_max = float(np.max(np.linalg.norm(tip, axis=1))) if len(tip) else 0.0
    arrow_scale = ARROW_M_PER_N * (1.0 if f_max <= 1.0 else 1.0 / f_max)  # at most 3 cm
    pad = model.geom("fingertip_pad").id
    distal = model.body("distal").id
    cam = model.camera("video").id
    widths = model.tendon_width.copy()
    # a transferred tendon keeps its model colour (magenta, mjfinger.model.lesions) while slack
    moved_cols = [i for i, tn in enumerate(TENDONS) if np.allclose(model.tendon_rgba[tid[i]], TRANSFER_RGBA_VIDEO)]
    moved = [tid[i] for i in moved_cols]
    anchor_sites = label_sites(model)
    layout = LabelLayout(style)
    top_notes = (*notes, scale_note)
    bottom_notes = ("triad: world x red (the way the hand points), y teal (radial), z blue (up); "
                    "red dot: the fingertip site, where the load acts", *filter(None, [mp_link_turn(model)]))
    opt = mujoco.MjvOption()
    opt.flags[mujoco.mjtVisFlag.mjVIS_TENDON] = True
    for g in range(6):
        opt.geomgroup[g] = 1 if g in (0, 1, 2) else 0
    try:
        renderer = mujoco.Renderer(model, height=style.height, width=style.width)
    except Exception as exc:  # EGL/OSMesa missing or failing
        raise NoGLError(str(exc)) from exc
    try:
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        for k in idx:
            d.qpos[qadr] = q[k]
            mujoco.mj_kinematics(model, d)
            mujoco.mj_comPos(model, d)
            mujoco.mj_tendon(model, d)
            mujoco.mj_camlight(model, d)  # camera frames (else the camera sits at the origin)
            model.tendon_rgba[tid] = tendon_colours(F[k], F_ref)
            model.tendon_rgba[moved] = np.where(np.nan_to_num(F[k][moved_cols])[:, None] >= SILENT_N,
                                                model.tendon_rgba[moved], TRANSFER_RGBA_VIDEO)
            model.tendon_width[tid] = np.where(np.nan_to_num(F[k]) >= SILENT_N, TENDON_WIDTH_M, widths[tid])
            renderer.update_scene(d, camera="video", scene_option=opt)
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
            f = tip[k]
            if np.linalg.norm(f) > 1e-6:  # the force on the finger, arriving where it enters the pad
                end = d.geom_xpos[pad] - model.geom_size[pad][0] * f / np.linalg.norm(f)
                (start, end), factor = toward_camera(np.array([end - f * arrow_scale, end]), d.cam_xpos[cam],
                                                     ARROW_IN_FRONT_M, end)
                _add_arrow(renderer.scene, start, end, ARROW_RGBA, ARROW_RADIUS_M * factor)
            for axis in range(3):  # the world axes triad (docs/interface.md: z up, y radial, x the way the hand points)
                _add_arrow(renderer.scene, TRIAD_ORIGIN_M, TRIAD_ORIGIN_M + TRIAD_LENGTH_M * np.eye(3)[axis], TRIAD_RGBA[axis])
            if disc:
                zd = d.xmat[distal].reshape(3, 3)[:, 2]
                xd = d.xmat[distal].reshape(3, 3)[:, 0]
                contact = d.geom_xpos[pad] - model.geom_size[pad][0] * zd
                _add_disc(renderer.scene, contact - DISC_RADIUS_M * zd, xd, DISC_RADIUS_M, DISC_RGBA)
            img = Image.fromarray(renderer.render())
            draw = ImageDraw.Draw(img)
            speed = f"   (slow motion x{slow:.0f})" if slow > 1.5 else ""
            margin = style.px(10)
            note = f"green arrow: fingertip load {np.linalg.norm(f):.2f} N (scale {100 * arrow_scale:.1f} cm/N)"
            if disc:
                note += "; disc reconstructed (the paper's Fig. 4 was lost)"
            text = draw_lines(img, [f"t = {t[k] * 1e3:6.1f} ms   {phase_of[k]}{speed}"], (margin, style.px(8)), style,
                              TEXT_RGB)
            text += draw_lines(img, list(top_notes), (margin, text[-1][3] + style.px(3)), style, NOTE_RGB)
            text += draw_lines(img, [*bottom_notes, note], (margin, style.height - style.px(6)), style, NOTE_RGB,
                               upward=True)
            text.append(colour_bar(draw, style, F_ref, force_colour, fixed=style.colour_max_N is not None))
            anchors = dict(zip(anchor_sites, project(model, d, cam, d.site_xpos[list(anchor_sites.values())], style)))
            draw_labels(draw, style, anchors, layout.place(draw, anchors, bone_segments(model, d, cam, style), text))
            if tick is not None:
                tick()
            yield np.asarray(img)
    finally:
        renderer.close()


def write_video(frames: Iterable[np.ndarray], path: Path) -> None:
    """Stream frames (H, W, 3) uint8 to ffmpeg (mediapy.VideoWriter): nothing is held
    but the frame being encoded. Written beside `path` and renamed when complete, so a
    killed render never leaves a truncated video that looks valid."""
    import imageio_ffmpeg
    import mediapy


    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    frames = iter(frames)
    first = next(frames)  # the renderer starts (or fails: NoGLError) before ffmpeg does
    with atomic_path(path) as tmp, _interruptible(mediapy.VideoWriter(str(tmp), shape=first.shape[:2], fps=VIDEO_FPS)) as writer:
        writer.add_image(first)
        for frame in frames:
            writer.add_image(frame)


@contextlib.contextmanager
def _interruptible(writer) -> Iterator:
    """mediapy's VideoWriter, entered, with Ctrl-C kept a Ctrl-C: ffmpeg is in the
    terminal's process group, so the same SIGINT (or a scheduler's SIGTERM) kills it too
    and its writer then raises RuntimeError, or the pipe breaks, which would hide the
    interrupt behind an 'internal error'. Any failure while ffmpeg lies killed by a
    signal is the interrupt (KeyboardInterrupt), and the video is abandoned."""
    writer.__enter__()
    proc = writer._proc  # mediapy's ffmpeg process: its exit status tells a kill from a failure

    def killed() -> bool:  # by the signal, or ffmpeg's own exit on one ("Exiting normally, received signal": 255)
        return proc is not None and (proc.poll() or 0) in (-signal.SIGINT, -signal.SIGTERM, 255)

    try:
        yield writer
    except BaseException as exc:
        with contextlib.suppress(Exception):
            writer.close()  # ffmpeg may already be gone: closing only reaps it
        if not isinstance(exc, KeyboardInterrupt) and killed():
            raise KeyboardInterrupt from exc
        raise
    try:
        writer.close()
    except (RuntimeError, OSError):
        if killed():
            raise KeyboardInterrupt from None
        raise


def _render_here(run_dir: Path, out: Path, summary: dict, *, style: VideoStyle, show_progress: bool = False) -> None:

    # a video shows VIDEO_FPS frames a second: long runs are read at a stride
    n = count_frames(run_dir / "frames.csv")
    fr = read_run_frames(run_dir, "render", stride=max(1, -(-n // PLOT_MAX_POINTS)))
    t = fr["t_s"]
    q = np.radians(column_block(fr, "q_deg"))
    F = column_block(fr, "F")
    label = np.empty(len(t), dtype=object)
    for name, a, b in phases(fr):
        label[(t >= a) & (t <= b)] = name

    xml_path = run_dir / "model.xml"
    if xml_path.is_symlink():
        raise UserError(f"{xml_path}: is a symbolic link; expected the file `mjfinger run` wrote")
    load_run_model(run_dir)  # model.xml (drawn here) is the model.mjb the run simulated
    xml = xml_path.read_text()
    check_self_contained(xml, xml_path)
    try:
        model = scene_model(xml, summary, style)
    except (ValueError, KeyError, TypeError) as exc:
        raise UserError(f"render: {xml_path} or its summary.json cannot be turned into a scene ({str(exc)[:120]})") from None
    tip = column_block(fr, "tip")
    params = summary.get("parameters", {}) if isinstance(summary, dict) else {}
    disc = params.get("load.kind", {}).get("value") == "finger_frame"
    value = lambda key: (params.get(key) or {}).get("value", "?") if isinstance(params.get(key), dict) else "?"
    # the MP hinge order of the model drawn (mjfinger.model.routing.MP_HINGE_ORDERS): which hinge the link carries
    first = "flexion" if model.body(model.joint("mp_flex").bodyid[0]).name == "mp_link" else "ab/adduction"
    notes = (main_motion_view(model, q),
             f"moment arms: source = {value('model.moment_arm_source')}, data = {value('model.moment_arm_data')}, "
             f"MP: {first} first",
             f"thin grey tendon: slack (under {SILENT_N:g} N); each label's dot: where that tendon's own route ends")
    transfer = str(value("model.transfer") or "").strip("? ")
    lost = ", ".join(filter(None, (str(value("model.lost")).strip("? "),
                                   "" if value("model.palsy") in ("none", "?") else f"{value('model.palsy')} palsy")))
    if transfer:  # the rerouted tendons: magenta while slack (mjfinger.model.lesions.TRANSFER_RGBA)
        notes += (f"transfer {transfer.replace(':', ' onto ')}'s route (magenta while slack)",)
    if lost:
        notes += (f"lost: {lost} (no force)",)
    frames = functools.partial(render_frames, model, t, q, F, list(label), tip_force=tip, disc=disc, notes=notes,
                               style=style)
    if not show_progress:
        write_video(frames(), out)
        return
    with StageProgress("video", video_frame_count(t), "frame") as bar:
        write_video(frames(tick=bar.update), out)


VIDEO_SUFFIXES = (".mp4",)


def check_video_path(out: Path | str, *, force: bool = False) -> Path:
    """The video file to write, checked before any work: an .mp4 in an existing folder,
    not a symlink, and not a file of the user's unless `force` (`render --force`: the
    user names a file to replace) (UserError otherwise)."""
    out = Path(out)
    if out.suffix.lower() not in VIDEO_SUFFIXES:
        raise UserError(f"--out {out}: expected a file ending {' or '.join(VIDEO_SUFFIXES)} (H.264 video)")
    if out.is_symlink() or (out.exists() and not out.is_file()):
        raise UserError(f"--out {out}: exists and is not a plain file")
    if not out.parent.is_dir():
        raise UserError(f"--out {out}: folder {out.parent} does not exist")
    if not force:
        refuse_foreign([out], "render", way_out="move it away, choose another path, or pass --force to replace it")
    return out


def render_run(run_dir: Path, out: Path, *, summary: dict | None = None, show_progress: bool = False,
               force: bool = False, style: VideoStyle = DEFAULT_STYLE) -> str:
    """Write `out` (mp4) for the run in run_dir, drawn as `style` says (size, colour
    scale); returns a one-line report naming the file. Never raises for a missing GL
    backend: the report says the video was skipped and why."""
    run_dir, out = Path(run_dir), check_video_path(out, force=force)
    if summary is None:
        summary = read_json(run_dir / "summary.json", "summary.json")
    backend = os.environ.get("MUJOCO_GL", "")
    try:
        _render_here(run_dir, out, summary, style=style, show_progress=show_progress)
        return f"{out.name} written ({backend or 'default GL'})"
    except NoGLError as exc:
        first = f"{backend or 'default GL'} unavailable ({str(exc).splitlines()[0][:120]})"
    if backend != "osmesa" and os.environ.get("MJFINGER_NO_GL_FALLBACK") != "1":
        env = dict(os.environ, MUJOCO_GL="osmesa", PYOPENGL_PLATFORM="osmesa", MJFINGER_NO_GL_FALLBACK="1")
        summary_file = run_dir / ".render-summary.json"
        write_file_atomic(summary_file, json.dumps(summary))
        try:
            drawn = ["--size", f"{style.width}x{style.height}"]
            if style.colour_max_N is not None:
                drawn += ["--colour-max", repr(style.colour_max_N)]
            p = subprocess.run([sys.executable, "-m", "mjfinger", "render", str(run_dir), "--out", str(out),
                                "--summary", str(summary_file), *drawn], env=env, capture_output=True, text=True,
                               timeout=600)
        finally:
            summary_file.unlink(missing_ok=True)
        if p.returncode == 0 and out.exists():
            return f"{out.name} written (osmesa; {first})"
        first += f"; osmesa: {(p.stderr.strip().splitlines() or ['failed'])[-1][:160]}"
    msg = f"warning: no video: {first}. Install EGL or OSMesa (bash install.sh) or pass --no-video"
    print(msg, file=sys.stderr)
    return msg
