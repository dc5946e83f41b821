"""Every command the docs name runs, as a user runs it, in a smoke form.

The README's command table, its examples and quick start, and every `mjfinger ...`,
`python -m mjfinger.<module>` and `python experiments|benchmarks|models/<script>.py` named in
README.md, docs/*.md, models/README.md and benchmarks/README.md are collected by family
(the command and subcommand). Each family must have a smoke form below (small inputs, a
short trial, `--samples N` for a sweep, `--no-video` where the video is not the point)
and each README example line is run literally or by its smoke form, in a temporary copy
of the repository (so that generators and refits write there, not here), asserting exit
0 and the files the docs promise. A command a doc names and that does not run fails
here, not for a user.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mjfinger.cli import build_parser
from mjfinger.study.docgen import REPO

DOCS = ["README.md", *sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").glob("*.md")), "models/README.md",
        "benchmarks/README.md"]
FAMILY = re.compile(r"\bmjfinger(?: --debug)? (?P<sub>[a-z][a-z-]+)|\bpython3? -m mjfinger\.(?P<mod>[a-z_]+(?:\.[a-z_]+)?)"
                    r"|\bpython3? (?P<script>(?:experiments|benchmarks|models)/[a-z_]+\.py)")

SHORT = "--set trajectory.duration_s=0.06 --set trajectory.move_start_s=0.01 --set trajectory.move_end_s=0.05"


# the README's quick start and examples: line -> the smoke form run for it (None: run as written)
README_LINES = {
    "bash install.sh && mjfinger run pinch --out results/pinch": "mjfinger run pinch --out results/pinch --no-video",
    "bash install.sh --test && ruff check . && python3 -m pytest -q": "CI",  # .ci/run runs it: not again from inside
    "mjfinger run pinch-strong --out results/strong --no-video": None,
    "mjfinger run pinch --out results/k0 --set model.K_N_per_m=0 --set load.direction=pad_normal":
        "mjfinger run pinch --out results/k0 --set model.K_N_per_m=0 --set load.direction=pad_normal --no-video",
    "mjfinger run examples/my_trial.csv --out results/trial --set hand.palm_elevation_deg=40":
        "mjfinger run examples/my_trial.csv --out results/trial --set hand.palm_elevation_deg=40 --no-video",
    "mjfinger run pinch --out results/minmax --no-video --set solver.cost=minmax   # another criterion (docs/interface.md)":
        "mjfinger run pinch --out results/minmax --no-video --set solver.cost=minmax",
    "mjfinger run pinch --out results/physio --no-video --set model.preset=physiological   # passive structures (docs/model.md)":
        "mjfinger run pinch --out results/physio --no-video --set model.preset=physiological",
    "mjfinger replay results/pinch": None,
    "mjfinger replay results/pinch --open-loop": None,
    "mjfinger batch uncertainty --out results/unc --jobs 2 && python -m mjfinger.sensitivity results/unc":
        "mjfinger batch uncertainty --out results/unc --jobs 2 --samples 4 && python -m mjfinger.sensitivity results/unc",
    "mjfinger batch experiments/sweep_uncertainty_200.toml --out results/unc200 --jobs 2   # a rank-correlation screen":
        "mjfinger batch experiments/sweep_uncertainty_200.toml --out results/unc200 --jobs 2 --samples 4",
    "mjfinger batch experiments/sweep_sobol.toml --out results/sobol --jobs 2 && python -m mjfinger.sensitivity results/sobol"
    "   # Sobol indices of 4096 lean cases":
        "mjfinger batch experiments/sweep_sobol.toml --out results/sobol --jobs 2 --samples 2 "
        "&& python -m mjfinger.sensitivity results/sobol --write --out results/sobol.md",
}

# family -> smoke commands, each with the files it must leave (in the copy); run in order
# after the README lines, so results/pinch and the batches exist
SMOKE: list[tuple[str, str, list[str]]] = [
    ("mjfinger run", f"mjfinger run pinch --out results/short {SHORT}", ["results/short/video.mp4", "results/short/frames.csv"]),
    ("mjfinger run", "mjfinger run disc --out results/disc --no-video", ["results/disc/summary.json"]),
    ("mjfinger run", "mjfinger run pinch --out results/subject --no-video --set hand.length_mm=205",
     ["results/subject/model.xml"]),
    ("mjfinger run", "mjfinger run pinch --out results/hill --no-video --set model.muscles=hill", ["results/hill/frames.csv"]),
    ("mjfinger replay", "mjfinger replay results/hill --open-loop-muscles", ["results/hill/replay.csv"]),
    ("mjfinger replay", "mjfinger replay results/strong --engine python", ["results/strong/replay.png"]),
    ("mjfinger render", "mjfinger render results/short --out results/short_again.mp4 --size 1280x720 --colour-max 10",
     ["results/short_again.mp4"]),
    ("mjfinger export", "mjfinger export opensim results/pinch", ["results/pinch/opensim/index_finger.osim"]),
    ("mjfinger moment-arms", "mjfinger moment-arms --posture -5,0,50,20 --source mujoco --json", []),
    ("mjfinger capability", "mjfinger capability --posture 30,0,45,20 --direction -1,0,-0.5 --json", []),
    ("mjfinger capability", "mjfinger capability --posture 45,0,45,10 --out results/cap",
     ["results/cap/capability.json", "results/cap/capability.png"]),
    ("mjfinger batch", "mjfinger batch uncertainty --out results/unc_dask --jobs 1 --engine dask --samples 2",
     ["results/unc_dask/cases.csv"]),
    ("python -m mjfinger.sensitivity", "python -m mjfinger.sensitivity results/unc --write --out results/unc.md",
     ["results/unc.md", "results/unc.sensitivity.png"]),
    ("python -m mjfinger.scorecard", "python -m mjfinger.scorecard --quick --samples 1 --json > results/score.json",
     ["results/score.json"]),
    ("python -m mjfinger.scorecard", "python -m mjfinger.scorecard --readings --write", ["docs/readings.md"]),
    ("python -m mjfinger.study.moment_arms", "python -m mjfinger.study.moment_arms --write", ["docs/moment_arms.md", "docs/moment_arms.png"]),
    ("python -m mjfinger.study.capability_doc", "python -m mjfinger.study.capability_doc --write", ["docs/capability.md", "docs/capability.png"]),
    ("python -m mjfinger.study.validation", "python -m mjfinger.study.validation --write", ["docs/validation.md"]),
    ("python -m mjfinger.study.transfers_doc", "python -m mjfinger.study.transfers_doc --write", ["docs/transfers.md", "docs/transfers.png"]),
    ("python experiments/forward_validation.py", "python experiments/forward_validation.py --write",
     ["docs/forward_validation.md"]),
    ("python -m mjfinger.docgen", "python -m mjfinger.docgen", []),  # every generated doc current (exit 0)
    ("mjfinger docs", "mjfinger docs capability reproduction", []),
    ("python benchmarks/bench_pipeline.py", "python benchmarks/bench_pipeline.py", []),
    ("python benchmarks/bench_sweep.py", "python benchmarks/bench_sweep.py --cases 3 --repeat 1", []),
    ("python benchmarks/bench_memory.py", "python benchmarks/bench_memory.py --durations 0.3,0.6", []),
    ("python benchmarks/bench_peers.py", "python benchmarks/bench_peers.py --duration 0.25", []),
    ("python benchmarks/bench_threads.py", "python benchmarks/bench_threads.py --seconds 2.5 --repeat 1", []),
    ("python benchmarks/report.py", "python benchmarks/report.py --write", ["benchmarks/README.md"]),
    ("python models/engine_check.py", "python models/engine_check.py save results/grid.npz && python models/engine_check.py "
     "compare results/grid.npz results/grid.npz --json results/engine.json", ["results/engine.json"]),
    ("mjfinger bench", "mjfinger bench --compare benchmarks/results-2026-12-17.json", []),
    ("mjfinger fit-tendons", "mjfinger fit-tendons --check", []),
    ("mjfinger fit-tendons", "mjfinger fit-tendons --check --moment-arm-data measured", []),
    # the evidence routes miss targets they are held to (docs/moment_arms.md): the check says so with exit 3
    ("mjfinger fit-tendons", "mjfinger fit-tendons --check --moment-arm-data evidence > results/evidence_check.json "
     "|| test $? -eq 3", ["results/evidence_check.json"]),
    ("python models/myohand_arms.py", "python models/myohand_arms.py > results/myohand.toml", ["results/myohand.toml"]),
    # last: it rewrites the copy's models
    ("mjfinger fit-tendons", "mjfinger fit-tendons --only UI.mp_flex --starts 1", ["models/index_finger.xml"]),
]


def _code(text: str) -> list[str]:
    """The code of a markdown text: its `spans` and its indented lines."""
    spans = re.findall(r"`([^`\n]+)`", text)
    blocks = [line[4:] for line in text.splitlines() if line.startswith("    ") and line.strip()]
    return spans + blocks


def documented_families() -> dict[str, str]:
    """{family: the first doc naming it} over DOCS."""
    subs = set(next(a for a in build_parser()._actions if hasattr(a, "choices") and a.choices).choices)
    found: dict[str, str] = {}
    for doc in DOCS:
        for code in _code((REPO / doc).read_text()):
            for m in FAMILY.finditer(code):
                if m["sub"] and m["sub"] in subs:
                    fam = f"mjfinger {m['sub']}"
                elif m["mod"]:
                    fam = f"python -m mjfinger.{m['mod']}"
                elif m["script"]:
                    fam = f"python {m['script']}"
                else:
                    continue
                found.setdefault(fam, doc)
    return found


def readme_lines() -> list[str]:
    text = (REPO / "README.md").read_text()
    quick = text.split("<!-- ci:commands -->")[1]
    examples = []
    for line in text.split("\nExamples:\n", 1)[1].lstrip("\n").splitlines():  # the indented block after "Examples:"
        if not line.startswith("    "):
            break
        examples.append(line[4:])
    return [line[4:] for line in quick.splitlines() if line.startswith("    ")] + examples


def test_every_documented_command_has_a_smoke_form():
    fams = documented_families()
    missing = {f: doc for f, doc in fams.items() if f not in {s[0] for s in SMOKE}}
    assert not missing, f"documented commands with no smoke form in this test: {missing}"
    assert {"mjfinger run", "mjfinger capability", "python -m mjfinger.scorecard"} <= set(fams)  # the parser sees them
    lines = readme_lines()
    assert len(lines) >= 8
    assert set(lines) == set(README_LINES), "the README's quick start or examples changed: give each line its smoke form"


@pytest.fixture(scope="module")
def copy(tmp_path_factory):
    """A copy of the repository's tracked files; commands run there with it first on the path."""
    root = tmp_path_factory.mktemp("repo")
    files = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout.split(b"\0")
    for f in filter(None, files):
        src = REPO / f.decode()
        if src.is_file():
            (root / f.decode()).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, root / f.decode())
    return root


def _sh(root: Path, command: str) -> None:
    env = {**os.environ, "PYTHONPATH": str(root), "MPLBACKEND": "Agg"}
    bindir = str(Path(sys.executable).parent)
    env["PATH"] = bindir + os.pathsep + env.get("PATH", "")  # `mjfinger` and `python` of this environment
    p = subprocess.run(["bash", "-euo", "pipefail", "-c", command.replace("python ", f"{sys.executable} ")],
                       cwd=root, env=env, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, f"`{command}` exited {p.returncode}:\n{p.stderr[-3000:]}"
    assert "Traceback" not in p.stderr, f"`{command}`:\n{p.stderr[-3000:]}"


def test_every_documented_command_runs(copy):
    for line in readme_lines():
        form = README_LINES[line] or line
        if form != "CI":
            _sh(copy, form)
    for family, command, files in SMOKE:
        _sh(copy, command)
        for f in files:
            assert (copy / f).is_file() and (copy / f).stat().st_size > 0, f"`{command}` ({family}) did not write {f}"
    assert (copy / "results/pinch/replay.csv").is_file()  # the README's replay example
