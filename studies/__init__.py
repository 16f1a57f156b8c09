"""The laboratory wing: studies and report generators, run from the repository root as
``python3 -m studies.NAME`` (never shipped in the wheel). Each study is a sweep of runs plus
an analysis; the generated pages are docs/reports/*.md."""
