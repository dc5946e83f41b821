"""Generated docs are current: each carries its provenance, made from the code and data
of this checkout (mjfinger.study.docgen). Cheap: hashes, nothing is regenerated here."""

import re
import shutil

import pytest

from mjfinger.study import docgen
from mjfinger.study.docgen import GENERATED, REPO


@pytest.mark.parametrize("doc", list(GENERATED))
def test_a_committed_generated_doc_is_made_from_the_current_code_and_data(doc):
    prov = docgen.provenance(REPO / doc)
    assert prov is not None, f"{doc} has no provenance line; regenerate it: `{GENERATED[doc]}`"
    assert prov["command"] == GENERATED[doc]
    assert re.fullmatch(r"\d{4}-\d{2}-\d{2}", prov["date"]) and prov["mjfinger"]
    assert prov["inputs_sha256"] == docgen.inputs_hash(), (
        f"{doc} is stale (made from other code or data); regenerate it: `{GENERATED[doc]}` "
        "(or every stale doc: `python -m mjfinger.docgen --write`)")
    for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", (REPO / doc).read_text()):
        assert (REPO / doc).parent.joinpath(image).is_file(), f"{doc} shows {image}, which is not there"


def test_every_generated_doc_is_listed():
    """A doc that says it is generated is one docgen checks (none escapes the staleness test)."""
    for path in sorted((REPO / "docs").glob("*.md")):
        says = "do not edit by hand" in path.read_text() or docgen.provenance(path) is not None
        assert says == (f"docs/{path.name}" in GENERATED), path.name


def _tree(tmp_path):
    root = tmp_path / "repo"
    for sub in ("mjfinger", "models", "experiments"):
        shutil.copytree(REPO / sub, root / sub, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def test_the_inputs_hash_sees_code_and_data_but_not_docstrings_or_comments(tmp_path):
    """The hash moves with what decides a number (a constant in code, a parameter, a model)
    and not with prose (a docstring, a comment, blank lines)."""
    root = _tree(tmp_path)
    h0 = docgen.inputs_hash(root)
    assert h0 == docgen.inputs_hash(REPO)
    mod = root / "mjfinger" / "dynamics" / "capability.py"
    src = mod.read_text()
    mod.write_text(src.replace('"""What the finger can do:', '"""What the finger - reworded - can do:', 1)
                   .replace("T = TENDON_INDEX\n", "T = TENDON_INDEX  # a comment\n\n", 1))
    assert docgen.inputs_hash(root) == h0
    mod.write_text(src.replace("rel_tol: float = 1e-7", "rel_tol: float = 1e-6", 1))
    assert docgen.inputs_hash(root) != h0
    mod.write_text(src)
    params = root / "mjfinger" / "data" / "parameters.toml"
    params.write_text(params.read_text() + "\n# appended\n")
    assert docgen.inputs_hash(root) != h0


def test_a_quick_scorecard_never_writes_the_doc(capsys):
    """--quick (and any resized study) prints; with --write it is refused with one error
    line, and docs/reproduction.md is untouched."""
    from mjfinger.study.scorecard import main

    doc = REPO / "docs" / "reproduction.md"
    before = doc.read_bytes()
    for argv in (["--quick", "--write"], ["--write", "--samples", "3"], ["--write", "--json"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: --write: docs/reproduction.md is the full study")
    assert main(["--bogus"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "--bogus" in err[0]
    assert doc.read_bytes() == before


def test_a_generator_writes_atomically_with_provenance_and_never_through_a_link(tmp_path, capsys):
    from mjfinger.study.moment_arms import main

    out = tmp_path / "ma.md"
    assert main(["--write", "--out", str(out)]) == 0
    text = out.read_text()
    assert text.startswith("# Moment arms") and text.splitlines()[1].startswith("<!-- generated: ")
    assert docgen.provenance(out)["inputs_sha256"] == docgen.inputs_hash()
    assert (tmp_path / "ma.moment_arms.png").stat().st_size > 10000  # a report of its own names its figure after itself
    assert "](ma.moment_arms.png)" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ma.md", "ma.moment_arms.png"]  # no temporary left
    victim = tmp_path / "victim.md"
    victim.write_text("mine")
    link = tmp_path / "link.md"
    link.symlink_to(victim)
    capsys.readouterr()
    assert main(["--write", "--out", str(link)]) == 2
    assert victim.read_text() == "mine" and "symbolic link" in capsys.readouterr().err
    assert main([]) == 0  # no --write: the markdown on stdout, nothing written
    assert capsys.readouterr().out.startswith("# Moment arms")


@pytest.mark.parametrize("samples", ["0", "-3"])
def test_a_scorecard_without_calibration_samples_is_refused(capsys, samples):
    from mjfinger.study.scorecard import main

    assert main(["--quick", "--json", "--samples", samples]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: --samples {samples}: expected a positive number")


def test_out_without_write_is_refused_not_ignored(tmp_path, capsys):
    """--out without --write printed the report and wrote nothing, exit 0."""
    from mjfinger.study.moment_arms import main

    assert main(["--out", str(tmp_path / "ma.md")]) == 2
    assert "a report is written only with --write" in capsys.readouterr().err
    assert not (tmp_path / "ma.md").exists()


def test_the_readme_counts_shown_and_suspected_causes_as_the_study_does():
    """The README's count of failing findings with their cause shown and only suspected
    is docs/reproduction.md's (generated by the study): the two cannot drift apart."""
    import re

    from mjfinger.study.docgen import REPO

    study = re.search(r"Of the (\d+) findings that fail under either, \*\*(\d+) have their cause shown\*\*",
                      (REPO / "docs" / "reproduction.md").read_text())
    readme = re.search(r"of the (\d+) findings that fail under a literal reading, (\d+) have their cause shown",
                       (REPO / "README.md").read_text().replace("\n", " "))
    assert study and readme, "the count sentence is missing"
    assert readme.groups() == study.groups()
