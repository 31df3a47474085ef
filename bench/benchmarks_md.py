"""The one writer of BENCHMARKS.md sections: each benchmark owns the text between its two markers."""
from __future__ import annotations

from pathlib import Path

PATH = Path(__file__).resolve().parents[1] / "BENCHMARKS.md"
HEADER = "# Benchmarks\n\nEvery figure here is measured by the script named in its section.\n"


def markers(name: str) -> tuple[str, str]:
    """``<!-- name:begin -->`` and ``<!-- name:end -->``."""
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def write_section(name: str, text: str, path: Path = PATH) -> Path:
    """Replace the section ``name`` (``text`` holds its markers) in BENCHMARKS.md, or append it."""
    begin, end = markers(name)
    if not (text.startswith(begin) and text.rstrip().endswith(end)):
        raise ValueError(f"the text of section {name} must start with {begin} and end with {end}")
    old = path.read_text() if path.exists() else HEADER
    if begin in old:
        head, rest = old.split(begin, 1)
        new = head + text + rest.split(end, 1)[1]
    else:
        new = old.rstrip() + "\n\n" + text + "\n"
    path.write_text(new)
    return path
