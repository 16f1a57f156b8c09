"""The README as a first page: short, a picture first, every code fence closed, every relative
link pointing at a file of the repository. Parsed with markdown-it-py (CommonMark with tables),
as GitHub renders it; nothing is built or run."""

from __future__ import annotations

import re
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
from markdown_it import MarkdownIt

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_LINES = 200
FENCE_LINE = re.compile(r"^ {0,3}(`{3,}|~{3,})")


def parse(text: str):
    return MarkdownIt("commonmark").enable("table").parse(text)


def fence_problems(text: str) -> list[str]:
    """Each fence must end on a closing marker line of its own, and every line that looks like a
    fence marker must open or close one: a marker line inside another block, or a block that
    runs to the end of the file, means a fence swallowed what follows it."""
    lines = text.splitlines()
    problems = []
    bounds = set()
    for tok in parse(text):
        if tok.type != "fence":
            continue
        start, end = tok.map
        last = lines[end - 1].strip() if end - 1 > start else ""
        if not (last and set(last) == {tok.markup[0]} and len(last) >= len(tok.markup)):
            problems.append(f"README.md:{start + 1}: the fence opened here is not closed")
        bounds.update({start, end - 1})
    for i, line in enumerate(lines):
        if FENCE_LINE.match(line) and i not in bounds:
            problems.append(f"README.md:{i + 1}: a fence marker inside another block: {line.strip()[:40]}")
    return problems


def relative_targets(text: str) -> list[str]:
    targets = []
    for tok in parse(text):
        for child in tok.children or []:
            if child.type == "link_open":
                targets.append(child.attrs.get("href", ""))
            elif child.type == "image":
                targets.append(child.attrs.get("src", ""))
    out = []
    for t in targets:
        parts = urlsplit(t)
        if parts.scheme or parts.netloc or not parts.path:  # http(s), mailto, #anchors
            continue
        out.append(unquote(parts.path))
    return out


@pytest.fixture(scope="module")
def text() -> str:
    return README.read_text(encoding="utf-8")


def test_readme_is_short(text):
    n = len(text.splitlines())
    assert n <= MAX_LINES, f"README.md has {n} lines (at most {MAX_LINES})"


def test_readme_opens_with_a_picture(text):
    tokens = parse(text)
    assert tokens[0].type == "heading_open" and tokens[0].tag == "h1", "README.md must open with its title"
    after_title = next(i for i, t in enumerate(tokens) if t.type == "heading_close") + 1
    first = tokens[after_title : after_title + 3]
    assert [t.type for t in first] == ["paragraph_open", "inline", "paragraph_close"], (
        f"the first block after the title is {first[0].type}, not a picture"
    )
    children = [c for c in first[1].children if not (c.type == "text" and not c.content.strip())]
    assert children and children[0].type == "image", "the first block after the title must be an image"


def test_every_code_fence_is_closed(text):
    assert fence_problems(text) == []


def test_fence_check_catches_a_swallowed_heading():
    # The shape of the README's old fault: a fence whose closing line carries text does not
    # close, and the next section's heading becomes code.
    broken = "# t\n\n```python\nx = 1\n``` and more\n\n## Next\n\ntext\n"
    assert fence_problems(broken)
    assert fence_problems("# t\n\n```sh\necho\n```\n\n## Next\n") == []


def test_every_relative_link_exists(text):
    targets = relative_targets(text)
    assert targets, "README.md links nowhere"
    missing = [t for t in targets if not (ROOT / t).exists()]
    assert missing == [], f"README.md links to files that do not exist: {missing}"


def test_the_main_job_is_one_command(text):
    fences = [t.content for t in parse(text) if t.type == "fence"]
    assert any("pip install . && sphjet run" in f for f in fences)
