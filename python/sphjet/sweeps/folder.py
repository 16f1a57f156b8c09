"""What a sweep's run folder holds besides the run's own files, shared by the run process
(``child``) and the task that waits for it (``task``): the lock, what the sweep asked, the
log, and what a new attempt does with the folder it finds."""

from __future__ import annotations

import json
from pathlib import Path

from ..atomic import atomic_write

#: The lock that one live run holds on its folder.
LOCK_FILE = ".sweep.lock"
#: What the sweep asked of this folder (scene and overrides), to tell a completed run of the
#: same settings from another's.
JOB_FILE = "sweep-run.json"
#: The exit status of a run that stopped at a step boundary with its checkpoint (the CLI's).
INTERRUPTED = 130
#: The run's log (the run process's stdout and stderr).
LOG_FILE = "sweep.log"


def _read_json(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


#: What makes two runs the same run: a run is reused or resumed only when these agree.
SETTINGS = ("scene", "scene_text", "overrides")


def same_settings(a: dict, b: dict) -> bool:
    return all(a.get(k) == b.get(k) for k in SETTINGS)


def same_job(folder: Path, job: dict) -> bool:
    old = _read_json(folder / JOB_FILE)
    return old is not None and same_settings(old, job)


def write_job(folder: Path, job: dict) -> None:
    atomic_write(folder / JOB_FILE, json.dumps({k: job[k] for k in ("name", "scene", "scene_text", "overrides")}, indent=1))


def plan(folder: Path, job: dict) -> str:
    """"skip", "resume" or "new", from what the folder holds."""
    if not same_job(folder, job):
        return "new"
    summary = _read_json(folder / "summary.json") or {}
    status = summary.get("status")
    if status == "completed":
        return "skip"
    if (folder / "checkpoint.sphjet").exists() and not str(status).startswith("failed"):
        return "resume"
    return "new"
