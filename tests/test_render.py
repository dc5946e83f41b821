"""Off-screen video: frames, size, content, colours, and a missing GL backend."""

import numpy as np
import pytest

from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics.pipeline import run_pipeline
from mjfinger.output import render
from mjfinger.output.results import write_results


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("render") / "pinch"
    exp = load_experiment("pinch", {"trajectory.duration_s": "0.25"})
    summary = write_results(run_pipeline(exp), out, video=True)
    return out, summary


def test_video_decodes_with_expected_frames_and_is_not_blank(short_run):
    import imageio_ffmpeg
    import mediapy

    out, summary = short_run
    assert "written" in summary["video"], summary["video"]
    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    v = mediapy.read_video(str(out / "video.mp4"))
    duration = 0.25
    expected = max(int(round(duration * render.VIDEO_FPS)) + 1, render.MIN_FRAMES)
    assert v.shape == (expected, render.HEIGHT, render.WIDTH, 3)
    assert v.reshape(len(v), -1).std(axis=1).min() > 5.0  # every frame shows something
    assert np.abs(v[-1].astype(float) - v[0].astype(float)).mean() > 0.5  # the finger moved


def test_tendon_colour_follows_force():
    """Silent tendons grey; otherwise the colour map from 0 to the reference force (the
    colour bar), brighter with force, clipped at the reference."""
    c = render.tendon_colours(np.array([0.0, 0.5, 1.0, 2.0, np.nan]), F_ref=1.0)
    np.testing.assert_allclose(c[0], render.GREY)
    np.testing.assert_allclose(c[4], render.GREY)  # no force known: drawn as silent
    np.testing.assert_allclose(c[2], render.force_colour(np.array(1.0)))
    np.testing.assert_allclose(c[3], c[2])  # clipped at the reference force
    lum = c[:, :3] @ np.array([0.299, 0.587, 0.114])
    assert lum[1] < lum[2]  # brighter with force (plasma is monotonic in luminance)


def test_missing_gl_warns_and_run_completes(tmp_path, monkeypatch, capsys):
    def no_gl(*a, **k):
        raise RuntimeError("no OpenGL platform library")

    monkeypatch.setattr(render.mujoco, "Renderer", no_gl)
    monkeypatch.setenv("MJFINGER_NO_GL_FALLBACK", "1")
    out = tmp_path / "novideo"
    exp = load_experiment("pinch", {"trajectory.duration_s": "0.2"})
    summary = write_results(run_pipeline(exp), out, video=True)
    assert (out / "frames.csv").exists() and not (out / "video.mp4").exists()
    assert summary["video"].startswith("warning: no video")
    assert "warning: no video" in capsys.readouterr().err


def _green(frame: np.ndarray) -> int:
    """Pixels of the load arrow's green (far greener than red and blue: no tendon colour,
    bone, pad, disc or sky is)."""
    f = frame.astype(int)
    return int(np.sum((f[..., 1] - np.maximum(f[..., 0], f[..., 2])) > 60))


@pytest.fixture(scope="module")
def disc_scene(tmp_path_factory):
    """The disc rotation, its rotation in 0.3 s, its scene and what render_frames needs."""
    from mjfinger.io.frames import column_block, read_run_frames
    from mjfinger.io.outdir import read_json

    out = tmp_path_factory.mktemp("render") / "disc"
    write_results(run_pipeline(load_experiment("disc", {"trajectory.duration_s": "0.3", "trajectory.move_start_s": "0.02", "trajectory.move_end_s": "0.28"})), out, video=False)
    summary = read_json(out / "summary.json", "summary.json")
    fr = read_run_frames(out, "test")
    model = render.scene_model((out / "model.xml").read_text(), summary)
    q = np.radians(column_block(fr, "q_deg"))
    return model, fr, q


def test_the_disc_load_arrow_is_visible_through_the_disc(disc_scene):
    """The arrow lies inside the translucent disc; drawn opaque under a faint disc it keeps
    most of its green: compared with the same frame without the disc, at least half."""
    from mjfinger.io.frames import column_block

    model, fr, q = disc_scene
    t, F, tip = fr["t_s"], column_block(fr, "F"), column_block(fr, "tip")
    label = ["load"] * len(t)
    with_disc = next(iter(render.render_frames(model, t, q, F, label, tip_force=tip, disc=True)))
    without = next(iter(render.render_frames(model, t, q, F, label, tip_force=tip, disc=False)))
    no_arrow = next(iter(render.render_frames(model, t, q, F, label, tip_force=0 * tip, disc=True)))
    assert _green(without) > 300  # the arrow is there, a few hundred pixels
    assert _green(no_arrow) < 20  # and nothing else is that green
    assert _green(with_disc) >= 0.5 * _green(without)


def test_the_camera_shows_the_main_motion(disc_scene):
    """The disc rotation moves mainly in MP ab/adduction: the camera looks along that
    axis, so the fingertip's image moves by far more than in the side view."""
    model, fr, q = disc_scene
    import mujoco

    view = render.main_motion_view(model, q)
    assert "ab/adduction" in view
    d = mujoco.MjData(model)
    cam = model.camera("video").id

    def tip_in_picture(k):
        d.qpos[[model.jnt_qposadr[model.joint(j).id] for j in ("mp_flex", "mp_add", "pip", "dip")]] = q[k]
        mujoco.mj_kinematics(model, d)
        mujoco.mj_camlight(model, d)
        R = d.cam_xmat[cam].reshape(3, 3)
        p = R.T @ (d.site_xpos[model.site("fingertip").id] - d.cam_xpos[cam])
        return p[:2] / -p[2]  # image-plane position (focal length 1)

    lo, hi = int(np.argmin(q[:, 1])), int(np.argmax(q[:, 1]))
    moved = np.linalg.norm(tip_in_picture(hi) - tip_in_picture(lo))
    model.cam_pos[cam], model.cam_quat[cam] = [0.04, -0.24, -0.01], [0.70710678, 0.70710678, 0.0, 0.0]  # the side view
    moved_side = np.linalg.norm(tip_in_picture(hi) - tip_in_picture(lo))
    assert moved > 3 * moved_side


# --- what the video tells a reader: labels, colour scale, the arrow in front, the size ---

@pytest.fixture(scope="module")
def pinch_scene(short_run):
    """The short pinch run's scene (with its plate), frames and what render_frames needs."""
    from mjfinger.io.frames import column_block, read_run_frames
    from mjfinger.io.outdir import read_json

    out, _ = short_run
    summary = read_json(out / "summary.json", "summary.json")
    fr = read_run_frames(out, "test")
    return out, summary, fr, np.radians(column_block(fr, "q_deg"))


def test_projection_puts_the_fingertip_site_on_its_red_dot(pinch_scene):
    """video_overlay.project against MuJoCo's own picture: the fingertip site, drawn as a
    red dot by the renderer, lies where the pinhole projection says, within 3 px (the
    dot is 1 mm, ~3 px across at the camera's 0.24 m)."""
    import mujoco

    from mjfinger.output.video_overlay import VideoStyle, project

    out, summary, fr, q = pinch_scene
    model = render.scene_model((out / "model.xml").read_text(), {})  # no plate: nothing hides the dot
    style = VideoStyle()
    d = mujoco.MjData(model)
    d.qpos[[model.jnt_qposadr[model.joint(j).id] for j in ("mp_flex", "mp_add", "pip", "dip")]] = q[-1]
    mujoco.mj_forward(model, d)
    model.geom_rgba[model.geom("fingertip_pad").id][3] = 0.0  # the pad would cover the site
    opt = mujoco.MjvOption()
    opt.flags[mujoco.mjtVisFlag.mjVIS_TENDON] = False  # the default tendon colours hold red
    with mujoco.Renderer(model, height=style.height, width=style.width) as r:
        r.update_scene(d, camera="video", scene_option=opt)
        img = r.render().astype(int)
    red = np.argwhere((img[..., 0] > 180) & (img[..., 1] < 80) & (img[..., 2] < 80))
    assert len(red) > 2
    u, v = project(model, d, model.camera("video").id, d.site_xpos[model.site("fingertip").id], style)[0]
    np.testing.assert_allclose(red.mean(axis=0)[::-1], [u, v], atol=3.0)


def test_toward_camera_keeps_every_point_in_its_place(pinch_scene):
    """The load arrow drawn nearer the camera (in front of the plate) projects to the same
    pixels, and its shaft, scaled by the same factor, to the same width."""
    import mujoco

    from mjfinger.output.video_overlay import VideoStyle, project

    out, summary, fr, q = pinch_scene
    model = render.scene_model((out / "model.xml").read_text(), summary)
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    cam, style = model.camera("video").id, VideoStyle()
    pts = np.array([[0.05, 0.0, -0.03], [0.05, 0.0, 0.0], [0.02, 0.01, -0.01]])
    moved, factor = render.toward_camera(pts, d.cam_xpos[cam], 0.03, pts[1])
    np.testing.assert_allclose(project(model, d, cam, moved, style), project(model, d, cam, pts, style), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(moved[1] - d.cam_xpos[cam]), np.linalg.norm(pts[1] - d.cam_xpos[cam]) - 0.03)
    assert 0.8 < factor < 1.0


def test_the_plate_hides_none_of_the_load_arrow(pinch_scene):
    """Drawn in front of the plate, the arrow keeps its green whether the plate is there or
    not (within 5%: the plate's edge antialiasing)."""
    from mjfinger.io.frames import column_block

    out, summary, fr, q = pinch_scene
    t, F, tip = fr["t_s"], column_block(fr, "F"), column_block(fr, "tip")
    assert np.abs(tip).max() > 0.5  # the short pinch presses
    k = [int(np.argmax(np.linalg.norm(tip, axis=1)))]
    frames = {}
    for name, summ in (("plate", summary), ("none", {})):
        model = render.scene_model((out / "model.xml").read_text(), summ)
        frames[name] = next(iter(render.render_frames(model, t[k], q[k], F[k], ["load"], tip_force=tip[k])))
    assert _green(frames["none"]) > 300
    assert _green(frames["plate"]) >= 0.95 * _green(frames["none"])


def test_every_tendon_is_labelled_clear_of_the_text_and_of_each_other(pinch_scene):
    """Each tendon's label stands in the picture, at its own anchor (the end of its own
    crossings), clear of every other label and of the lines of text."""
    import mujoco
    from PIL import Image, ImageDraw

    from mjfinger import TENDONS
    from mjfinger.output.video_overlay import LabelLayout, VideoStyle, bone_segments, label_sites, project

    out, summary, fr, q = pinch_scene
    model = render.scene_model((out / "model.xml").read_text(), summary)
    sites = label_sites(model)
    assert sites["EC"] == model.site("EC.mp_flex-D").id and sites["UI"] == model.site("UI.mp_flex-D").id
    assert sites["RB"] == model.site("RB.dip-D").id and sites["FDP"] == model.site("FDP.dip-D").id
    assert len(set(sites.values())) == len(TENDONS)
    style = VideoStyle()
    d = mujoco.MjData(model)
    d.qpos[[model.jnt_qposadr[model.joint(j).id] for j in ("mp_flex", "mp_add", "pip", "dip")]] = q[-1]
    mujoco.mj_forward(model, d)
    cam = model.camera("video").id
    anchors = dict(zip(sites, project(model, d, cam, d.site_xpos[list(sites.values())], style)))
    text = [(0, 0, 420, 80), (0, 400, 640, 480)]
    draw = ImageDraw.Draw(Image.new("RGB", (style.width, style.height)))
    boxes = LabelLayout(style).place(draw, anchors, bone_segments(model, d, cam, style), text)
    assert set(boxes) == set(TENDONS)
    pad = style.px(3)
    for name, b in boxes.items():
        assert not any(a[0] - pad < b[2] and b[0] - pad < a[2] and a[1] - pad < b[3] and b[1] - pad < a[3]
                       for a in [*text, *(c for n, c in boxes.items() if n != name)]), name


def test_the_z_route_is_explained_with_the_arm_that_makes_it(pinch_scene):
    """UI's turn on the MP link is named on screen with its MP flexion arm, which agrees
    with `mjfinger.moment_arms` (ten_J, another path) at the straight finger."""
    import mjfinger
    from mjfinger.output.video_overlay import mp_link_turn, straight_arm

    out, summary, fr, q = pinch_scene
    model = render.scene_model((out / "model.xml").read_text(), summary)
    note = mp_link_turn(model)
    assert note.startswith("UI's Z at the MP") and "MP flexion wrap" in note
    arm_mm = mjfinger.moment_arms([0, 0, 0, 0], source="mujoco")["moment_arm_mm"]["UI"]["mp_flex"]
    # the run's model.xml holds its sites to 7 significant digits: 4e-5 mm from models/index_finger.xml
    np.testing.assert_allclose(1e3 * straight_arm(model, "UI", "mp_flex"), arm_mm, atol=1e-4)
    assert f"{arm_mm:.0f} mm arm" in note


def test_a_fixed_colour_scale_and_the_large_frame(pinch_scene):
    """--colour-max fixes the scale (a force above it drawn at the top colour), and the
    1280x720 frame comes out at that size."""
    from mjfinger.io.frames import column_block
    from mjfinger.output.video_overlay import VideoStyle

    out, summary, fr, q = pinch_scene
    c = render.tendon_colours(np.array([2.0, 9.0]), F_ref=3.0)
    np.testing.assert_allclose(c[1], render.force_colour(np.array(1.0)))
    model = render.scene_model((out / "model.xml").read_text(), summary, VideoStyle(1280, 720, 3.0))
    t, F, tip = fr["t_s"], column_block(fr, "F"), column_block(fr, "tip")
    frame = next(iter(render.render_frames(model, t[:1], q[:1], F[:1], ["rest"], tip_force=tip[:1],
                                           style=VideoStyle(1280, 720, 3.0))))
    assert frame.shape == (720, 1280, 3)


@pytest.mark.parametrize("args,fragment", [
    (["--size", "800x600"], "--size 800x600: expected one of 640x480, 1280x720"),
    (["--colour-max", "0"], "--colour-max 0: expected a force in N, a finite number > 0"),
    (["--colour-max", "nan"], "--colour-max nan: expected a force in N, a finite number > 0"),
    (["--colour-max", "ten"], "--colour-max ten: expected a force in N, a number > 0"),
])
def test_bad_video_options_are_one_error_line_before_any_work(short_run, tmp_path, args, fragment):
    import subprocess
    import sys

    out, _ = short_run
    target = tmp_path / "v.mp4"
    p = subprocess.run([sys.executable, "-m", "mjfinger", "render", str(out), "--out", str(target), *args],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stderr.strip().splitlines()[-1] == f"error: {fragment}", p.stderr
    assert not target.exists() and "Traceback" not in p.stderr
