"""Run or reuse the runs of a study. A study is a sweep spec (the dict form of a sweep file,
``sphjet.sweeps.spec``: a scene, shared overrides, named ``[[case]]`` runs) plus an analysis
of the runs' folders; this module is the first half.

Each run has its folder ``out/NAME``. What is done with it is what a sweep does
(``sphjet.sweeps.folder.plan``): a completed run of the same scene and overrides is reused, an
interrupted one resumes from its checkpoint, anything else is run afresh, one after the
other in a process of its own (``python -m sphjet.sweeps``, the sweep's run process, which
post-processes as ``sphjet run`` does). With ``reuse_only`` nothing is run: a run that is not
there is None.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from sphjet.sweeps.folder import plan
from sphjet.sweeps.spec import load, toml_value


def jobs(spec: dict, out: Path, threads: int | None = None) -> list[dict]:
    """The sweep's runs as the jobs its run process takes, one folder each under ``out``."""
    sw = load(spec)
    threads = threads or os.cpu_count() or 1
    return [
        {
            "name": run.name,
            "folder": str(Path(out) / run.name),
            "scene": sw.scene,
            "scene_text": sw.scene_text,
            "overrides": [[k, toml_value(v)] for k, v in sw.overrides(run).items()],
            "threads": threads,
        }
        for run in sw.runs
    ]


def command(job: dict) -> str:
    """The ``sphjet run`` command line of a job, as a record states it."""
    sets = " ".join(f"--set {k}={v}" for k, v in job["overrides"])
    return f"sphjet run {job['scene']} --out {job['folder']} {sets}".rstrip()


def summary(folder: Path) -> dict | None:
    try:
        return json.loads((Path(folder) / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def run_or_reuse(spec: dict, out: str | Path, *, reuse_only: bool = False, threads: int | None = None) -> dict[str, dict | None]:
    """Each run's summary by name (None for a run not made): reused, resumed or run."""
    out = Path(out)
    found = {}
    for job in jobs(spec, out, threads):
        folder = Path(job["folder"])
        what = plan(folder, job)
        if what != "skip":
            if reuse_only:
                print(f"not run (--reuse-only): {job['name']}", flush=True)
                found[job["name"]] = None
                continue
            print(f"$ {command(job)} ({what})", flush=True)
            folder.mkdir(parents=True, exist_ok=True)
            subprocess.run([sys.executable, "-m", "sphjet.sweeps", json.dumps({**job, "parent": os.getpid()})], check=False)
        else:
            print(f"reusing {folder}", flush=True)
        found[job["name"]] = summary(folder)
    return found


def run_one(scene: str, name: str, overrides: dict, out: str | Path, *, reuse_only: bool = False) -> tuple[dict | None, str]:
    """One run of ``scene`` (a built-in name or a TOML path) into ``out/name``: its summary (or
    None) and its command line."""
    spec = {"scene": scene, "case": [{"name": name, **overrides}]}
    job = jobs(spec, Path(out))[0]
    return run_or_reuse(spec, out, reuse_only=reuse_only)[name], command(job)
