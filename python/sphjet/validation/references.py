"""Experimental reference data shipped inside the package (``data/*.csv``): dam-break surge
fronts of Koshizuka & Oka (1996) and Martin & Moyce (1952). Each CSV keeps its source in a
``#`` comment header. ``$SPHJET_DATA_DIR``, when set, names a folder that replaces the
packaged one (same file names), e.g. to compare against other digitisations."""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

import numpy as np

DATA_DIR_ENV = "SPHJET_DATA_DIR"

# label in the results: file in data/
DAM_BREAK_FILES = {
    "K&O 1996": "dam_break_front_koshizuka_oka_1996.csv",
    "M&M 1952 a=1.125in": "dam_break_front_martin_moyce_1952_a1.125in.csv",
    "M&M 1952 a=2.25in": "dam_break_front_martin_moyce_1952_a2.25in.csv",
}


def parse_csv(text: str) -> tuple[str, np.ndarray]:
    """(header comment, array of rows) of a reference CSV: '#' comment lines, one header row,
    then numeric rows."""
    comment = []
    rows = []
    header_seen = False
    for line in text.splitlines():
        if line.startswith("#"):
            comment.append(line.lstrip("# ").strip())
        elif line.strip():
            if not header_seen:
                header_seen = True
                continue
            rows.append([float(v) for v in line.split(",")])
    return " ".join(comment), np.array(rows)


def read_reference(name: str) -> str:
    """The text of one reference file: from $SPHJET_DATA_DIR if set, else from the package."""
    override = os.environ.get(DATA_DIR_ENV)
    if override:
        path = Path(override) / name
        try:
            return path.read_text()
        except OSError as e:
            raise FileNotFoundError(f"{DATA_DIR_ENV}={override}: cannot read {name} ({e.strerror}); unset it to use the packaged data") from e
    return resources.files(__package__).joinpath("data", name).read_text()


def dam_references() -> dict:
    """{label: {"T": array, "x": array (x/L), "comment": source}} for the three front series."""
    refs = {}
    for key, name in DAM_BREAK_FILES.items():
        comment, a = parse_csv(read_reference(name))
        refs[key] = {"T": a[:, 0], "x": a[:, 1], "comment": comment}
    return refs
