"""Editing the files a test damages on purpose."""

from collections.abc import Callable
from pathlib import Path


def set_csv_cell(path: Path, line: int, column: str, value: str | Callable[[str], str]) -> None:
    """Set one cell of a comma-separated file: `line` its line number (1 = the header),
    `column` a header name, `value` the new text or a function of the old text."""
    lines = Path(path).read_text().splitlines()
    col = lines[0].split(",").index(column)
    cells = lines[line - 1].split(",")
    cells[col] = value(cells[col]) if callable(value) else value
    lines[line - 1] = ",".join(cells)
    Path(path).write_text("\n".join(lines) + "\n")
