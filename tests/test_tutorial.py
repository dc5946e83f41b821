"""examples/tutorial.ipynb runs from top to bottom as a user runs it (nbclient, its own
kernel, in the examples folder): a trial of one's own, its forces, a video frame (or the
line saying rendering is unavailable), capability intact and with a palsy."""

from pathlib import Path

import pytest

nbclient = pytest.importorskip("nbclient")
nbformat = pytest.importorskip("nbformat")

NOTEBOOK = Path(__file__).parents[1] / "examples" / "tutorial.ipynb"


def test_the_tutorial_notebook_runs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    assert "solved" in text and "intact" in text
    assert ("video.mp4" in text) or ("rendering is unavailable" in text)
