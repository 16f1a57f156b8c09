"""sphjet.atomic.atomic_write: a file is written whole or not at all, and it is the one place
in the package that renames a temporary file over a result."""

import os
import re
from pathlib import Path

import numpy as np
import pytest

from sphjet.atomic import atomic_write

PACKAGE = Path(__file__).resolve().parent.parent / "python" / "sphjet"


def test_text_bytes_and_a_writer_land_whole(tmp_path):
    assert atomic_write(tmp_path / "a.json", '{"é": 1}') == tmp_path / "a.json"
    assert (tmp_path / "a.json").read_text(encoding="utf-8") == '{"é": 1}'
    atomic_write(tmp_path / "b.bin", b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    # A writer is handed a temporary path with the same suffix: np.save adds none to it.
    rows = np.arange(6.0).reshape(2, 3)
    atomic_write(tmp_path / "c.npy", lambda tmp: np.save(tmp, rows))
    np.testing.assert_array_equal(np.load(tmp_path / "c.npy"), rows)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.bin", "c.npy"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "summary.json"
    path.write_text("old")

    def half(tmp):
        tmp.write_text("half-writ")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(path, half)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]
    with pytest.raises(TypeError, match="data: expected str, bytes or a callable"):
        atomic_write(path, 3)
    assert path.read_text() == "old" and len(list(tmp_path.iterdir())) == 1


def test_a_reader_sees_the_old_file_until_the_rename(tmp_path):
    path = tmp_path / "r.txt"
    path.write_text("old")
    seen = []
    atomic_write(path, lambda tmp: (tmp.write_text("new"), seen.append(path.read_text())))
    assert seen == ["old"] and path.read_text() == "new"


def test_no_other_module_renames_files_by_hand():
    # validation/report.py (the validation page's writer) leaves the package in issue 38.
    allowed = {"atomic.py", os.path.join("validation", "report.py")}
    found = {
        str(p.relative_to(PACKAGE))
        for p in PACKAGE.rglob("*.py")
        if re.search(r"\bos\.(replace|rename)\(|\btmp\w*\.(replace|rename)\(", p.read_text())
    }
    assert found <= allowed, found - allowed
