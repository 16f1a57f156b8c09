"""Writing generated pages: a whole page, or the generated part of a hand-written one (between
two marker lines)."""

from __future__ import annotations

import os
from pathlib import Path


def write_page(path: Path, text: str) -> None:
    """``path`` holds ``text``, written whole or not at all."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def rewrite_between_markers(path, begin, end, lines):
    """Replace what lies between the lines ``begin`` and ``end`` of the text file ``path`` with
    ``lines`` (the generated part of a hand-written page, e.g. docs/model.md's tables). A page
    without both markers is an error naming them, and is left as it was."""
    path = Path(path)
    text = path.read_text()
    if begin not in text or end not in text:
        raise ValueError(f"{path} lacks the markers {begin} ... {end}")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(head + begin + "\n" + "\n".join(lines) + "\n" + end + tail)
