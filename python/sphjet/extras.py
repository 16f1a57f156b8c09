"""The optional parts of sphjet (pyproject.toml's extras) and the error raised when the one a
command needs is not installed: one line that names the pip command."""

from __future__ import annotations

#: What each extra is for, as the error names it.
EXTRAS = {
    "sweeps": "sweeps (sphjet sweep, sphjet.sweep, sphjet validate --workers/--scheduler)",
    "surface": "surface reconstruction (sphjet surface, sphjet run --surface, [output] surface, sphjet.surface)",
}


class MissingExtra(ImportError):
    """A module of an extra is not installed; the message says which and how to get it."""

    def __init__(self, extra: str, module: str | None):
        super().__init__(
            f"{EXTRAS[extra]} need {module or 'a module'}, which is not installed: pip install 'sphjet[{extra}]'",
            name=module,
        )
        self.extra = extra
