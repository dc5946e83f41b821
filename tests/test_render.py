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
