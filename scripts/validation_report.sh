#!/usr/bin/env bash
# The full validation (about 18 min on 2 cores) into out/validation, then docs/reports/validation.md
# and docs/reports/validation/ of this repository regenerated from it. Extra arguments go to
# `sphjet validate` (e.g. `scripts/validation_report.sh hydrostatic --update` to rerun one case
# into a previous full run, or `--report-only` to rewrite the page from out/validation).
set -euo pipefail
cd "$(dirname "$0")/.."
exec sphjet validate --out out/validation --docs docs/reports "$@"
