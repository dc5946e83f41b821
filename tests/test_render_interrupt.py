"""Ctrl-C during the video: the terminal's SIGINT reaches ffmpeg (same process group) as
well as Python, and mediapy's writer then fails with RuntimeError or a broken pipe. The
command must still end as interrupted (exit 130), not as an internal error, and leave no
video behind. These tests kill the real ffmpeg child the way the terminal does."""

import os
import signal
import time

import numpy as np
import pytest
from proc_helpers import children

from mjfinger.output import render

FRAME = np.zeros((64, 64, 3), dtype=np.uint8)


@pytest.fixture(autouse=True)
def sigint_as_a_terminal_gives_it():
    """SIGINT handled here, so the ffmpeg these tests start (exec'd) gets its default: a
    suite started with SIGINT ignored (nohup, a script's &) would else hand the ignore on."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def _kill_ffmpeg(sig: int) -> None:
    kids = children(os.getpid())
    assert kids, "ffmpeg should be running while frames are written"
    for pid in kids:
        os.kill(pid, sig)
    for _ in range(100):  # let it die, so the writer sees a dead pipe
        if not children(os.getpid()):
            break
        time.sleep(0.01)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ffmpeg_killed_by_the_signal_and_python_interrupted_gives_keyboardinterrupt(tmp_path, sig):
    """Both get the signal: Python's KeyboardInterrupt must come out, not the writer's error on closing."""
    def frames():
        for k in range(50):
            if k == 5:
                _kill_ffmpeg(sig)
                raise KeyboardInterrupt
            yield FRAME

    with pytest.raises(KeyboardInterrupt):
        render.write_video(frames(), tmp_path / "video.mp4")
    assert list(tmp_path.iterdir()) == []


def test_ffmpeg_killed_before_python_sees_the_signal_gives_keyboardinterrupt(tmp_path):
    """The pipe breaks before Python's handler runs: the write failure is still the interrupt."""
    def frames():
        for k in range(200):
            if k == 5:
                _kill_ffmpeg(signal.SIGINT)
            yield FRAME

    with pytest.raises(KeyboardInterrupt):
        render.write_video(frames(), tmp_path / "video.mp4")
    assert list(tmp_path.iterdir()) == []


def test_a_video_still_writes_when_nothing_interrupts(tmp_path):
    render.write_video(iter([FRAME] * 10), tmp_path / "video.mp4")
    assert [p.name for p in tmp_path.iterdir()] == ["video.mp4"]
    assert (tmp_path / "video.mp4").stat().st_size > 0
