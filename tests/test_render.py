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
