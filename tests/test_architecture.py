"""docs/architecture.md is the directory listing of the package: one line per module and
data file, each listed once, none missing, none that is not there."""

import re

from mjfinger.assets import PACKAGE_DIR
from mjfinger.docgen import REPO


def test_the_architecture_doc_lists_every_module_once():
    text = (REPO / "docs" / "architecture.md").read_text()
    listed = re.findall(r"^- `(mjfinger/[^`]+)`: \S", text, re.M)
    assert len(listed) == len(set(listed)), "a module listed twice"
    tree = {p.relative_to(PACKAGE_DIR.parent).as_posix() for p in PACKAGE_DIR.glob("*.py")}
    tree |= {p.relative_to(PACKAGE_DIR.parent).as_posix() for p in (PACKAGE_DIR / "data").glob("*.toml")}
    assert set(listed) == tree, {"not listed": sorted(tree - set(listed)), "not in the tree": sorted(set(listed) - tree)}
