"""Writing generated pages: a whole page, or the generated part of a hand-written one (between
two marker lines)."""

from __future__ import annotations

import argparse
import json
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


def table_study(argv, *, name, doc, records, out_json, measure, render, page, begin, end):
    """The command of a study whose figures are one table between the markers ``begin`` and
    ``end`` of a hand-written ``page``: ``measure(records_dir, reuse_only)`` makes (or reuses
    from ``--records``) the runs and writes ``out_json``; ``--records-only`` reads
    ``out_json`` instead. Returns what the table was rendered from."""
    ap = argparse.ArgumentParser(prog=f"python3 -m studies.{name}", description=doc.splitlines()[0])
    ap.add_argument("--records", default=str(records), help=f"the runs' own records (default {records})")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--reuse-only", action="store_true", help="run nothing: a missing record is an error")
    mode.add_argument("--records-only", action="store_true", help=f"rewrite the table from {Path(out_json).name} alone")
    a = ap.parse_args(argv)
    res = json.loads(Path(out_json).read_text()) if a.records_only else measure(Path(a.records), a.reuse_only)
    try:
        rewrite_between_markers(page, begin, end, render(res))
    except ValueError as e:
        raise SystemExit(f"{name}: {e}")
    print("\n".join(render(res)))
    return res
