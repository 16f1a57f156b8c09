"""docs/reports/jets.md from the jets studies' records in docs/reports/jets/ (results.json,
symmetry.json, default_candidates.json, default_ensemble.json, sigma.json): nothing is run.

    python3 -m studies.jets_page

Each study (``studies.jets_report``, ``symmetry_study``, ``default_candidates``,
``default_ensemble``, ``sigma_study``) makes its runs and writes its record; this module turns
the records into the page, each section dated by the commit that last changed its record.
"""

from __future__ import annotations

import json

from . import default_candidates, default_ensemble, jets_report, sigma_study, symmetry_study
from .header import ROOT, last_change, report_header
from .jets_common import JETS, where
from .pages import write_page

COMMAND = "python3 -m studies.jets_page"
PAGE = ROOT / "docs" / "reports" / "jets.md"
# The sections after the first, each from its study's record, in the page's order.
SECTIONS = [
    (symmetry_study.OUT_JSON, symmetry_study.render),
    (default_candidates.OUT_JSON, default_candidates.render),
    (default_ensemble.OUT_JSON, default_ensemble.render),
    (sigma_study.OUT_JSON, sigma_study.render),
]


def page() -> str:
    res = json.loads(jets_report.OUT_JSON.read_text())
    lines = ["# Impinging jets: the seed paper reproduced", ""]
    records = [jets_report.OUT_JSON] + [path for path, _ in SECTIONS if path.exists()]
    dates = "; ".join(f"{p.name} at {last_change(p)}" for p in records)
    lines += report_header(COMMAND, measured=f"the last commit of each record in {JETS.relative_to(ROOT)}/ ({dates}), on {where(res)}")
    lines += jets_report.render(res, last_change(jets_report.OUT_JSON))
    for path, render in SECTIONS:
        if path.exists():
            lines += render(json.loads(path.read_text()), last_change(path))
    return "\n".join(lines) + "\n"


def main(argv=None):
    write_page(PAGE, page())
    print(f"wrote {PAGE}")


if __name__ == "__main__":
    main()
