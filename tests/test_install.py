"""mjfinger installs like any Python package: a wheel (non-editable) runs the main job
from any folder, its models and built-in experiments read as package data, and the
commands that rewrite a source checkout's files refuse clearly."""

import json
import subprocess
import sys

import pytest

from mjfinger.core.assets import SOURCE_ROOT


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The wheel built from this checkout, installed (without its dependencies, which this
    environment has) into a folder of its own."""
    if SOURCE_ROOT is None:
        pytest.skip("needs a source checkout to build the wheel from")
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp / "dist"), str(SOURCE_ROOT)],
                   check=True, capture_output=True, timeout=600)
    wheel = next((tmp / "dist").glob("mjfinger-*.whl"))
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(tmp / "site"), str(wheel)],
                   check=True, capture_output=True, timeout=600)
    return tmp / "site"


def run(site, cwd, *args):
    env = {"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg", "HOME": str(cwd)}
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def test_the_wheel_runs_the_main_job_from_another_folder(site, tmp_path):
    p = run(site, tmp_path, "-c", "import mjfinger, mjfinger.core.assets as a; print(mjfinger.__file__); print(a.MODELS_DIR)")
    assert p.returncode == 0, p.stderr
    where, models = p.stdout.split()
    assert where.startswith(str(site)) and models.startswith(str(site))  # not this checkout
    p = run(site, tmp_path, "-m", "mjfinger", "run", "pinch", "--out", "r", "--no-video")
    assert p.returncode == 0, p.stderr
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["solver"]["failed_frames"] == 0 and summary["trajectory"]["frames"] == 801
    for args in (("moment-arms", "--posture", "45,0,50,20", "--json"),
                 ("capability", "--posture", "45,0,45,10", "--direction", "0,0,-1", "--json"),
                 ("batch", "uncertainty", "--out", "b", "--samples", "2"),
                 ("fit-tendons", "--check")):
        p = run(site, tmp_path, "-m", "mjfinger", *args)
        assert p.returncode == 0, (args, p.stderr)


def test_the_wheel_refuses_to_rewrite_what_belongs_to_a_checkout(site, tmp_path):
    for args in (("-m", "mjfinger", "fit-tendons", "--only", "UI.mp_flex"), ("-m", "mjfinger.study.capability_doc", "--write")):
        p = run(site, tmp_path, *args)
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(lines) == 1 and lines[0].startswith("error:") and "source checkout" in lines[0], p.stderr
    p = run(site, tmp_path, "-m", "mjfinger.study.capability_doc", "--write", "--out", "cap.md")  # elsewhere: fine
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "cap.md").read_text().startswith("# What the finger can do")
