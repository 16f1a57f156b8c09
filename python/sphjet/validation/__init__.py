"""Validation (issue 3): speed against error on analytic and experimental cases, and
stability on hard cases.

    sphjet validate [CASE...] [--quick] [--stability] [--out DIR] [--strict]
                    [--update | --report-only]

Modules, bottom up (each imports only modules listed before it; tests/test_imports.py checks):

- ``exact``: the cases' constants and exact solutions;
- ``measures``: machine, wall clock, settings, records, error norms, convergence order, disorder;
- ``references``: the experimental data shipped in ``data/`` (read with importlib.resources);
- ``results``: the run folder's JSON files and the console table;
- ``capillary``: the surface-tension cases (Laplace, drops, Rayleigh-Plateau, sheet retraction);
- ``cases``: the accuracy cases and their registry ``CASES`` (name → ``Case``);
- ``stability``: the stability matrix; ``claims``: the seed paper's two claims;
- ``parallel``: the rungs as Dask tasks (``--workers``, ``--scheduler``);
- ``plots``: the figures; ``report``: the run's report.md; ``cli``: ``main``.

The repository's page docs/reports/validation.md is not written here: its writer is
studies/validation_page.py (``python3 -m studies.validation_page``), outside the package.

A ladder of at least three resolutions (ratio 2) gives the observed convergence order, the
least-squares slope of −log(error) against log(resolution); ``--quick`` runs the two coarsest
rungs of every ladder.
"""

from __future__ import annotations

from .cases import CASES, Case, case_summary, dam_break, hydrostatic, power_law, run_case, taylor_green
from .cli import main
from .exact import (
    CHANNEL_TIMES,
    U_MAX,
    V0_COUETTE,
    couette_series,
    poiseuille_series,
    power_law_consistency,
    power_law_exact,
)
from .measures import convergence_order
from .references import dam_references

__all__ = [
    "CASES",
    "CHANNEL_TIMES",
    "Case",
    "U_MAX",
    "V0_COUETTE",
    "case_summary",
    "convergence_order",
    "couette_series",
    "dam_break",
    "dam_references",
    "hydrostatic",
    "main",
    "poiseuille_series",
    "power_law",
    "power_law_consistency",
    "power_law_exact",
    "run_case",
    "taylor_green",
]
