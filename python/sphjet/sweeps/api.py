"""``sphjet.sweep``: the runs of a sweep file as Dask tasks, and their results table.

The client keeps, under ``out``: ``sweep.json`` (what was asked: the scene, the shared
overrides, each run's name and overrides),
``summaries/NAME.json`` (each finished run's summary, as its task returned it, so that the table
is whole even when the workers do not share this machine's files), ``results.csv`` and
``results.parquet``. The run folders are ``out/runs/NAME/`` on the worker that ran them (the
same path on this machine when the workers share its file system, as a LocalCluster does).
"""

from __future__ import annotations

import json
import math
import sys
from os import PathLike
from pathlib import Path
from typing import Any

from ..atomic import atomic_write
from ..extras import MissingExtra

try:
    import pandas as pd
    import pyarrow  # noqa: F401 (results.parquet)
    from distributed import Client
except ImportError as e:
    raise MissingExtra("sweeps", e.name) from e

from . import engine
from .folder import same_settings
from .spec import Sweep, flatten, load, toml_value
from .task import run_job

#: Columns of the results table before the overrides and the collected values.
FIRST_COLUMNS = ["name"]
STATUS_COLUMNS = ["status", "error", "wall_seconds", "skipped", "host"]


def _job(sw: Sweep, run, out: Path, threads: int) -> dict:
    return {
        "name": run.name,
        "folder": str(out / "runs" / run.name),
        "scene": sw.scene,
        "scene_text": sw.scene_text,
        "overrides": [[k, toml_value(v)] for k, v in sw.overrides(run).items()],
        "threads": threads,
    }


def scalars(summary: dict | None) -> dict[str, Any]:
    """Every scalar (number, string, boolean, None) of a summary, by dotted path."""
    if not summary:
        return {}
    return {k: v for k, v in flatten(summary).items() if v is None or isinstance(v, (bool, int, float, str))}


def lookup(summary: dict | None, path: str) -> Any:
    """The value at a dotted path; a number in the path indexes a list (``jets.radii.2.radius``).
    None where the summary has no such value; a list or table comes back as JSON text."""
    node: Any = summary
    for part in path.split("."):
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return None
    return json.dumps(node) if isinstance(node, (list, dict)) else node


def collected(summary: dict | None, paths: tuple[str, ...]) -> dict[str, Any]:
    """The values at ``paths`` (every scalar outside lists when empty); None where absent."""
    if not paths:
        return scalars(summary)
    return {p: lookup(summary, p) for p in paths}


def table(sw: Sweep, results: dict[str, dict]) -> pd.DataFrame:
    """One row per run, in the sweep's order: name, overrides, status, error, wall time,
    whether it was reused from an earlier sweep, the worker's host, the collected values."""
    keys = sw.keys()
    rows = []
    for run in sw.runs:
        r = results.get(run.name) or {"status": "interrupted", "error": "not run", "wall_seconds": None, "skipped": False, "host": None}
        row = {"name": run.name}
        row.update({k: run.overrides.get(k) for k in keys})
        summary = r.get("summary")
        wall = (summary or {}).get("wall_seconds_total") if r["status"] == "completed" else None
        row.update(
            status=r["status"],
            error=r.get("error"),
            wall_seconds=wall if wall is not None else r.get("wall_seconds"),
            skipped=bool(r.get("skipped")),
            host=r.get("host"),
        )
        for k, v in collected(summary if r["status"] == "completed" else None, sw.collect).items():
            row[k if k not in row else f"summary.{k}"] = v
        rows.append(row)
    df = pd.DataFrame(rows)
    for col in df.columns:
        values = [v for v in df[col] if v is not None]
        if values and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            df[col] = pd.to_numeric(df[col])
        elif any(isinstance(v, (list, tuple, dict)) for v in values):  # a parquet column holds one type
            df[col] = [None if v is None else toml_value(v) for v in df[col]]
    return df


def write_tables(df: pd.DataFrame, out: Path) -> None:
    """results.csv and results.parquet, each written whole or not at all."""
    atomic_write(out / "results.csv", lambda p: df.to_csv(p, index=False))
    atomic_write(out / "results.parquet", lambda p: df.to_parquet(p, index=False))


def _previous(out: Path, job: dict) -> dict | None:
    """A completed result of the same job from an earlier sweep into ``out``."""
    try:
        saved = json.loads((out / "summaries" / f"{job['name']}.json").read_text())
    except (OSError, ValueError):
        return None
    res = saved.get("result", {})
    return res if res.get("status") == "completed" and same_settings(saved.get("job", {}), job) else None


def sweep(
    spec: str | PathLike | dict,
    out: str | PathLike = "out/sweep",
    client: Client | None = None,
    *,
    workers: int | None = None,
    threads_per_run: int | None = None,
    scheduler: str | None = None,
    retries: int = 2,
    progress: bool = True,
) -> pd.DataFrame:
    """Run a sweep (a sweep TOML path or the same as a dict) and return its results table
    (also written to ``out/results.csv`` and ``out/results.parquet``).

    With ``client`` the runs go to its cluster; else to the scheduler at ``scheduler``; else
    to a new LocalCluster of ``workers`` processes, each run with ``threads_per_run`` threads
    (workers × threads = the cores by default). Runs completed by an earlier sweep into
    ``out`` with the same settings are reused, interrupted ones resume from their checkpoint.
    A run that fails is a row with status "failed" and its error line. Ctrl-C stops the
    running runs at a step boundary with a checkpoint, writes the table and raises
    KeyboardInterrupt."""
    sw = load(spec)
    if not isinstance(retries, int) or isinstance(retries, bool) or retries < 0:
        raise ValueError(f"retries: expected a whole number >= 0, got {retries!r}")
    if (client is not None or scheduler is not None) and workers is not None:
        raise ValueError("workers: the cluster of client= or scheduler= has its own workers; give workers only for a local cluster")
    lay = engine.layout(workers, threads_per_run)
    out = Path(out).resolve()
    (out / "summaries").mkdir(parents=True, exist_ok=True)
    atomic_write(out / "sweep.json", json.dumps({"scene": sw.scene, "set": sw.shared, "runs": [{"name": r.name, "overrides": r.overrides} for r in sw.runs], "collect": list(sw.collect)}, indent=1, default=str))

    jobs = {r.name: _job(sw, r, out, lay.threads_per_run) for r in sw.runs}
    results: dict[str, dict] = {}
    for name, job in jobs.items():
        prev = _previous(out, job)
        if prev is not None:
            results[name] = {**prev, "skipped": True}
    todo = [(n, (j,)) for n, j in jobs.items() if n not in results]
    log = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else (lambda s: None)
    if results:
        log(f"sweep: {len(results)} of {len(jobs)} runs already completed in {out} (skipped)")

    def on_result(name, res):
        results[name] = res
        if res["status"] == "completed":
            atomic_write(out / "summaries" / f"{name}.json", json.dumps({"job": jobs[name], "result": res}, indent=1))
        write_tables(table(sw, results), out)
        if res["status"] == "failed":
            log(f"sweep: {name} failed: {res['error']}")
        return res["status"] == "failed"

    def on_error(name, exc):
        stopped = isinstance(exc, KeyboardInterrupt)
        status = "interrupted" if stopped else "failed"
        results[name] = {"status": status, "error": f"{type(exc).__name__}: {exc}".splitlines()[0], "wall_seconds": None, "host": None}
        if not stopped:
            log(f"sweep: {name} failed: {results[name]['error']}")

    completed = True
    if todo:
        where = scheduler or ("the given client" if client is not None else f"a local cluster of {lay.workers} workers")
        log(f"sweep: {len(todo)} runs of {sw.scene} on {where}, {lay.threads_per_run} thread(s) per run; results in {out}")
        with engine.open_client(scheduler, lay, retries, client) as c:
            completed = engine.run_tasks(
                c, run_job, todo, retries=retries, label="sweep", on_result=on_result, on_error=on_error, stoppable=True, progress=progress
            )
    df = table(sw, results)
    write_tables(df, out)
    if not completed:
        raise KeyboardInterrupt("sweep stopped; rerun it to complete it")
    return df
