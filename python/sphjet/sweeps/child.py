"""One run of a sweep, as its own process (``python -m sphjet.sweeps JOB_JSON``), started
by the task on a Dask worker (``sphjet.sweeps.task``).

It holds an exclusive lock on the run folder for its whole life, so that a retried task (after
a worker died) waits for the run it replaces to have stopped; then it decides from the folder
what to do: nothing (the run completed before, with the same scene and overrides), resume from
the checkpoint (an interrupted or killed run) or start afresh (``--force``), and runs
``sphjet run`` in this process, post-processing included.

On Linux it asks for SIGINT when its parent (the worker) dies: the run stops at its next step
boundary and checkpoints, as on Ctrl-C, and the retry resumes from there.
"""

from __future__ import annotations

import ctypes
import fcntl
import json
import os
import signal
import sys
from pathlib import Path

from ..cli import main as sphjet_main
from .folder import INTERRUPTED, LOCK_FILE, plan, write_job

PR_SET_PDEATHSIG = 1


def _signal_on_parent_death(parent: int) -> bool:
    """SIGINT when the parent dies (Linux); False when the parent is already gone."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGINT, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    return os.getppid() == parent


def run(job: dict) -> int:
    folder = Path(job["folder"])
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / LOCK_FILE, "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        what = plan(folder, job)
        print(f"sphjet sweep: {job['name']}: {what}", file=sys.stderr, flush=True)
        if what == "skip":
            return 0
        threads = ["--threads", str(job["threads"])]
        if what == "resume":
            return sphjet_main(["run", "--resume", str(folder), *threads])
        write_job(folder, job)
        scene = job["scene"]
        if job["scene_text"] is not None:
            scene = str(folder / "sweep-scene.toml")
            Path(scene).write_text(job["scene_text"])
        sets = [a for k, v in job["overrides"] for a in ("--set", f"{k}={v}")]
        return sphjet_main(["run", scene, "--out", str(folder), "--force", *threads, *sets])


def main(argv: list[str]) -> int:
    # The worker that started this process ignores SIGINT (sphjet.sweeps.engine); a run stops on it.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    job = json.loads(argv[0])
    if not _signal_on_parent_death(job["parent"]):
        return INTERRUPTED
    try:
        return run(job)
    except KeyboardInterrupt:  # while waiting for the lock, or before the run had started
        return INTERRUPTED
