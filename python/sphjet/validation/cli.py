"""``sphjet validate`` (and ``python -m sphjet.validation``): argument parsing, the full or
partial run, ``--update`` (rerun some cases into a previous full run) and ``--report-only``
(rewrite report.md from the run in --out). Everything goes under ``--out``: results.json and
the other records, the figures, report.md. The repository's page docs/reports/validation.md is
written by ``python3 -m studies.validation_page`` in a checkout."""

from __future__ import annotations

import argparse
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from .cases import CASES, case_summary, run_case
from .claims import run_claims
from .measures import machine, threads
from .plots import case_plots, stability_plots
from .report import write_report
from .results import load_run, print_table, write_json
from .stability import STABILITY_SCENES, run_stability


#: Where the repository's page went (the removed --docs option says so).
DOCS_MOVED = (
    "every run writes report.md into --out; the repository's docs/reports/validation.md is written from a checkout by "
    "`python3 -m studies.validation_page` (or `--report-only` from its stored run)"
)


def _log(s):
    print(s, flush=True)


def _write_report(out, summary) -> None:
    path = write_report(out, summary["cases"], summary.get("plots", {}), summary["info"])
    _log(f"sphjet validate: wrote {path}")


def _previous_run(out: Path, flag: str, what: str):
    """The run stored in out, or None after a one-line error naming --out."""
    try:
        return load_run(out)
    except (OSError, ValueError) as e:
        print(f"sphjet validate {flag}: needs {what} in --out {out} ({e})", file=sys.stderr)
        return None


def update(args) -> int:
    """Rerun args.cases and merge them into the full run stored in args.out."""
    out = Path(args.out)
    run = _previous_run(out, "--update", "a previous full run")
    if run is None:
        return 2
    if run["stability"] is None or run["claims"] is None:
        print(f"sphjet validate --update: --out {out} holds no full run (stability.json or claims.json missing)", file=sys.stderr)
        return 2
    # `stability:SCENE` reruns that scene's rows of the stability matrix.
    stab_scenes = [c.split(":", 1)[1] for c in args.cases if c.startswith("stability:")]
    cases = [c for c in args.cases if not c.startswith("stability:")]
    bad = [c for c in cases if c not in CASES] + [s for s in stab_scenes if s not in STABILITY_SCENES]
    if not args.cases or args.quick or bad:
        print(
            "sphjet validate --update: name the CASEs to rerun (full ladders; --quick is not allowed), "
            f"or stability:SCENE with SCENE one of {', '.join(STABILITY_SCENES)}" + (f"; unknown: {', '.join(bad)}" if bad else ""),
            file=sys.stderr,
        )
        return 2
    t_start = time.perf_counter()
    info, plots = run["summary"]["info"], run["summary"].get("plots", {})
    _log(f"sphjet validate --update: {', '.join(args.cases)}; {machine()['cpu']}, {threads()} threads")
    with _runs(args) as runs:
        new = [r for _, recs in runs.cases(cases, quick=False) for r in recs]
        if stab_scenes:
            _log("stability matrix:")
            rerun = runs.stability(scenes=stab_scenes)
    if stab_scenes:
        stability = [r for r in run["stability"] if r["scene"] not in stab_scenes] + rerun
        stability.sort(key=lambda r: STABILITY_SCENES.index(r["scene"]))
        write_json(out / "stability.json", stability)
        run["stability"] = stability
        plots["stability"] = stability_plots(stability, run["claims"], out)
    records = [r for r in run["records"] if r["case"] not in cases] + new
    order = {n: i for i, n in enumerate(CASES)}
    records.sort(key=lambda r: order.get(r["case"], len(order)))
    write_json(out / "results.json", records)
    summaries = {}
    for name in dict.fromkeys(r["case"] for r in records):
        recs = [r for r in records if r["case"] == name]
        summaries[name] = case_summary(name, recs)
        if name in cases:
            plots[name] = case_plots(name, recs, summaries[name], out)
    # A rerun of the same cases replaces the earlier note: only the latest numbers are shown.
    updated = [u for u in info.get("updated", []) if u["cases"] != list(args.cases)]
    updated.append({"cases": list(args.cases), "wall_seconds": time.perf_counter() - t_start, "date": time.strftime("%Y-%m-%d")})
    info["updated"] = updated
    run["records"], run["summary"] = records, {"info": info, "cases": summaries, "plots": plots}
    write_json(out / "summary.json", run["summary"])
    print_table(records, summaries)
    _write_report(out, run["summary"])
    return _status(args, {name: summaries[name] for name in cases if name in summaries})


def report_only(args) -> int:
    """Rewrite report.md from the run already in --out; nothing is rerun."""
    out = Path(args.out)
    run = _previous_run(out, "--report-only", "a run")
    if run is None:
        return 2
    _write_report(out, run["summary"])
    return 0


class Serial:
    """The rungs one after another in this process."""

    def cases(self, names, quick):
        """(case, records) as each case's ladder ends."""
        for name in names:
            _log(f"{name}:")
            yield name, run_case(name, quick=quick, log=_log)

    def stability(self, quick=False, scenes=STABILITY_SCENES):
        return run_stability(quick=quick, log=_log, scenes=scenes)


@contextmanager
def _runs(args):
    """Serial, or the rungs as Dask tasks with --workers/--scheduler."""
    if args.workers is None and args.scheduler is None:
        yield Serial()
        return
    from .parallel import runner

    with runner(args.workers, args.scheduler, _log) as r:
        yield r


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="sphjet validate",
        description="Speed against error on analytic and experimental cases; stability on hard cases.",
        epilog="Writes under --out: results.json (one record per run), summary.json, the figures (PNG) and report.md "
        "(one row per case: its measure, the error at the finest resolution, the bound, the verdict, the figures). "
        "Exit status: 0 when every run finished (a bound that is not met is reported as 'NOT met' and is "
        "still 0, since some bounds are known not to be met); 1 with --strict when a case "
        "misses its bound at its finest resolution; 2 for a usage error.",
    )
    ap.add_argument("cases", nargs="*", metavar="CASE", help=f"cases to run (default: all): {', '.join(CASES)}")
    ap.add_argument("--quick", action="store_true", help="the two coarsest resolutions of each ladder")
    ap.add_argument("--stability", action="store_true", help="run the stability matrix and the two paper claims (part of the full run)")
    ap.add_argument("--out", default="out/validation", help="output folder (default out/validation)")
    ap.add_argument("--docs", metavar="DIR", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--workers", type=int, default=None, metavar="N", help="run the rungs as Dask tasks on a local cluster of N worker processes (errors unchanged; wall times are of runs sharing the machine)")
    ap.add_argument("--scheduler", metavar="ADDRESS", default=None, help="run the rungs as Dask tasks on the existing scheduler at ADDRESS (tcp://HOST:PORT)")
    ap.add_argument("--strict", action="store_true", help="exit with status 1 when a case misses its bound at its finest resolution")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument(
        "--update",
        action="store_true",
        help="rerun only the named CASEs (or stability:SCENE) and merge them into the previous full run in --out (its other "
        "cases, stability and claims are kept)",
    )
    mode.add_argument("--report-only", action="store_true", help="run nothing: rewrite report.md from the results already in --out")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.workers is not None and (args.workers < 1 or args.scheduler is not None):
        print("sphjet validate --workers: expected a whole number >= 1, and not with --scheduler (its cluster has its own workers)", file=sys.stderr)
        return 2
    if args.docs is not None:
        print(f"sphjet validate --docs: removed; {DOCS_MOVED}", file=sys.stderr)
        return 2
    if args.update:
        return update(args)
    if args.report_only:
        return report_only(args)
    unknown = [c for c in args.cases if c not in CASES]
    if unknown:
        print(f"sphjet validate: unknown case {', '.join(unknown)}; expected one of {', '.join(CASES)}", file=sys.stderr)
        return 2
    # No CASE and no flag: the full report (every case, the stability section, the claims).
    # `--stability` alone: only the stability section; with CASEs or --quick: added to them.
    full = not args.cases and not args.quick and not args.stability
    stability_only = args.stability and not args.cases and not args.quick
    names = [] if stability_only else (args.cases or list(CASES))
    do_stability = args.stability or full
    if args.workers is not None or args.scheduler is not None:
        # Dask comes with the sweeps extra: without it, one line before anything is written.
        from . import parallel  # noqa: F401
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    info = {"command": "sphjet validate " + " ".join(argv if argv is not None else sys.argv[1:]), "machine": machine()}
    _log(f"sphjet validate: {info['machine']['cpu']}, {info['machine']['cores']} cores, {threads()} threads")
    records, summaries = [], {}
    stability = claims = None
    with _runs(args) as runs:
        for name, recs in runs.cases(names, quick=args.quick):
            records += recs
            summaries[name] = case_summary(name, recs)
            write_json(out / "results.json", records)
        if do_stability:
            _log("stability matrix:")
            stability = runs.stability(quick=args.quick)
            write_json(out / "stability.json", stability)
    plots = {name: case_plots(name, [r for r in records if r["case"] == name], summaries[name], out) for name in summaries}
    if do_stability:
        if not args.quick:
            claims = run_claims(out / "runs", log=_log)
            write_json(out / "claims.json", claims)
        plots["stability"] = stability_plots(stability, claims, out)
    info["total_wall_seconds"] = time.perf_counter() - t_start
    summary = {"info": info, "cases": summaries, "plots": plots}
    write_json(out / "summary.json", summary)
    if records:
        print_table(records, summaries)
    _log(f"sphjet validate: wrote {out / 'results.json'} ({len(records)} runs) in {info['total_wall_seconds']:.0f} s")
    _write_report(out, summary)
    return _status(args, summaries)


def _status(args, summaries) -> int:
    """0, or 1 under --strict when a case missed its bound at its finest resolution (named on stderr)."""
    missed = [name for name, s in summaries.items() if not s["bound_met_at_finest"]]
    if args.strict and missed:
        print(f"sphjet validate: bound NOT met at the finest resolution: {', '.join(missed)} (--strict)", file=sys.stderr)
        return 1
    return 0
