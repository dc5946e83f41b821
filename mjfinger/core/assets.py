"""Where mjfinger's files are: the models, the built-in experiments, the docs.

In a source checkout (the package beside a pyproject.toml) they are the checkout's
top-level models/ and experiments/, which the project edits and refits. In an installed
wheel or sdist they are package data inside the package (mjfinger/models,
mjfinger/experiments: pyproject.toml maps those packages onto the top-level folders),
so that every command runs from any folder. One definition; every module asks here.
"""

from __future__ import annotations

import os
from pathlib import Path

from mjfinger.core.errors import UserError

PACKAGE_DIR = Path(__file__).resolve().parent.parent  # mjfinger/ (this file is mjfinger/core/assets.py)
_ROOT = PACKAGE_DIR.parent
SOURCE_ROOT: Path | None = _ROOT if (_ROOT / "pyproject.toml").is_file() and (_ROOT / "models").is_dir() else None
"""The source checkout this package runs from, or None for an installed package."""

MODELS_DIR = (SOURCE_ROOT or PACKAGE_DIR) / "models"
EXPERIMENTS_DIR = (SOURCE_ROOT or PACKAGE_DIR) / "experiments"
DATA_DIR = PACKAGE_DIR / "data"


def cache_dir() -> Path:
    """mjfinger's folder in the user's cache ($XDG_CACHE_HOME or ~/.cache): what can be
    rebuilt at any time (code digests, the compiled inverse-dynamics loop). Never
    created here; a user may delete it."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")  # (never raises)
    return Path(base) / "mjfinger"


def source_root(what: str) -> Path:
    """The source checkout, for a command that writes the project's own files (a refit,
    a generated doc); a clear error in an installed package."""
    if SOURCE_ROOT is None:
        raise UserError(f"{what} writes the files of a source checkout of mjfinger (models/, docs/); this mjfinger is "
                        f"installed at {PACKAGE_DIR}: clone the repository and run it there")
    return SOURCE_ROOT
