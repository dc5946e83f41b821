"""The Python front door (mjfinger.run, mjfinger.capability, mjfinger.moment_arms; docs/interface.md item 21):
its docstring examples run, and each function gives what the command gives."""

import doctest
import json
import subprocess
import sys

import numpy as np
import pytest

import mjfinger
from mjfinger import JOINTS, TENDONS


def test_the_docstring_examples_run():
    import mjfinger.api

    failures, tried = doctest.testmod(mjfinger.api, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert tried >= 6 and failures == 0


def test_import_mjfinger_stays_light():
    """`import mjfinger` loads neither the facade nor MuJoCo: the names come on first use."""
    code = "import sys, mjfinger; print('mjfinger.api' in sys.modules, 'mujoco' in sys.modules, callable(mjfinger.run))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False", "True"]


def test_run_returns_named_arrays_and_writes_only_when_asked(tmp_path):
    r = mjfinger.run("pinch", set={"trajectory.duration_s": 0.2})
    assert set(r.forces) == set(TENDONS) and set(r.moments) == set(JOINTS)
    assert r.t.shape == r.forces["FDP"].shape == r.moments["pip"].shape == (401,)
    assert r.status == ["ok"] * 401 and r.summary["solver"]["frames"] == 401
    assert not any(tmp_path.iterdir())
    out = r.write(tmp_path / "r")
    assert (out / "frames.csv").exists() and not (out / "video.mp4").exists()
    from mjfinger.io.frames import read_frames

    fr = read_frames(out / "frames.csv")
    np.testing.assert_allclose(fr["F_FDP_N"], r.forces["FDP"], rtol=1e-9, atol=1e-9)  # frames.csv to 10 significant digits


def test_capability_and_moment_arms_are_the_commands_json(capsys):
    from mjfinger.cli import main

    assert main(["capability", "--posture", "45,0,45,10", "--direction", "palmar", "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    api = mjfinger.capability([45, 0, 45, 10], direction="palmar")
    assert api["max_force_N"] == cli["max_force_N"] and api["direction_name"] == "palmar"
    assert main(["moment-arms", "--posture", "45,0,45,10", "--source", "mujoco", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(mjfinger.moment_arms([45, 0, 45, 10])))


@pytest.mark.parametrize("name", ["palmar", "dorsal", "radial", "ulnar", "distal", "proximal", "pad_normal"])
def test_a_named_direction_is_its_row_of_the_table(name):
    """--direction NAME gives the same max_force_N as that row of the anatomical table."""
    whole = mjfinger.capability([45, 0, 45, 10])
    assert mjfinger.capability([45, 0, 45, 10], direction=name)["max_force_N"] == whole["directions"][name]["max_force_N"]


def test_bad_api_input_is_a_user_error():
    from mjfinger.core.errors import UserError

    with pytest.raises(UserError, match="4 finite angles"):
        mjfinger.capability([45, 0, 45])
    with pytest.raises(UserError, match="expected x,y,z"):
        mjfinger.capability([45, 0, 45, 10], direction="north")
