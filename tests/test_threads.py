"""A long trial's chunks on several workers (processes forked from the run, on Linux):
the frames are the same, byte for byte, as on one (every chunk-dependent quantity
checked, with the workers formatting the rows or the parent: the 'initial' epsilon reading,
which refers to the run's first frame; the Hill excitations, which need the next chunk's
first frame; a prescribed tip force)."""

import pytest

from mjfinger.cli import main
from mjfinger.config.experiment import load_experiment
from mjfinger.dynamics import pipeline
from mjfinger.dynamics.pipeline import iter_pipeline
from mjfinger.output.results import write_results


@pytest.mark.parametrize("target,overrides", [
    ("pinch", {}),
    ("pinch", {"model.epsilon_reading": "initial"}),
    ("pinch", {"model.muscles": "hill"}),
    ("disc", {"load.force_scale": "2"}),
])
def test_threads_give_the_same_frames_byte_for_byte(tmp_path, target, overrides):
    exp = load_experiment(target, overrides)
    texts = []
    for threads in (1, 2, 3):
        pipeline._MOTION_CACHE.clear()  # every run computes its own passes
        out = tmp_path / f"t{threads}"
        chunks = iter_pipeline(exp, chunk_frames=157, threads=threads, format_frames=threads == 3)  # 3: workers format
        write_results(chunks, out, video=False, figures=False)
        texts.append((out / "frames.csv").read_bytes())
    assert texts[0] == texts[1] == texts[2]


def test_chunks_come_back_in_order():
    exp = load_experiment("pinch", {"trajectory.duration_s": "0.3"})
    firsts = [c.first_frame for c in iter_pipeline(exp, chunk_frames=50, threads=2)]
    assert firsts == list(range(0, len(exp.trajectory), 50))


@pytest.mark.parametrize("value,fragment", [("0", "expected 1 to 64 threads"), ("65", "expected 1 to 64 threads"),
                                            ("4_5", "is not a whole number"), ("two", "is not a whole number")])
def test_threads_option_is_checked_before_any_work(tmp_path, capsys, value, fragment):
    code = main(["run", "pinch", "--out", str(tmp_path / "r"), "--no-video", "--threads", value])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and fragment in lines[0], lines
    assert not (tmp_path / "r").exists()
