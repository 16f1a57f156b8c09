"""The Dask task of one sweep run, executed on a worker: start the run's process
(``python -m sphjet.sweeps``, ``child``), wait for it while watching the sweep's stop event, and return its
outcome and summary to the client (which may not share the worker's files).

A run that completes, fails (a bad override, a blow-up) or is interrupted is a result, not an
exception: Dask's retries are kept for what a retry can mend, a run process killed by a signal
(an out-of-memory kill, say). A worker that dies is rescheduled by the scheduler, and the new
task resumes the run from its checkpoint when the folder is reachable from the new worker.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from distributed import Event

from .folder import INTERRUPTED, LOG_FILE

#: How often (s) a waiting task looks at the sweep's stop event.
POLL_SECONDS = 0.5
#: A run that has not stopped this long (s) after SIGINT gets it again (it may have arrived
#: before the run had its handler).
RESIGNAL_SECONDS = 5.0


class RunKilled(RuntimeError):
    """The run process was killed by a signal: retried by Dask."""


def _stop_requested(event) -> bool:
    try:
        return event is not None and event.is_set()
    except Exception:  # the scheduler is gone: the client stopped the sweep
        return True


def _error_line(log: Path) -> str:
    """The last error line the run printed (its one-line `sphjet: error: ...`)."""
    try:
        lines = log.read_text(errors="replace").splitlines()
    except OSError:
        return "no log"
    errors = [ln for ln in lines if "error" in ln.lower()]
    return (errors or lines or ["no output"])[-1].strip()


def _read_summary(folder: Path):
    try:
        return json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def run_job(job: dict, stop_event: str | None = None) -> dict:
    """Run one sweep job (see ``sphjet.sweeps.engine.jobs``); returns
    ``{name, status, error, wall_seconds, summary, host, folder, skipped}``."""
    event = Event(stop_event) if stop_event is not None else None
    result = {"name": job["name"], "host": socket.gethostname(), "folder": job["folder"], "summary": None, "error": None, "skipped": False}
    if _stop_requested(event):
        return {**result, "status": "interrupted", "error": "not started (the sweep was stopped)", "wall_seconds": 0.0}
    folder = Path(job["folder"])
    folder.mkdir(parents=True, exist_ok=True)
    log_path = folder / LOG_FILE
    started = time.perf_counter()
    with open(log_path, "ab") as log:
        log.write(f"--- {time.strftime('%Y-%m-%d %H:%M:%S')} on {result['host']}\n".encode())
        log.flush()
        proc = subprocess.Popen(
            [sys.executable, "-m", "sphjet.sweeps", json.dumps({**job, "parent": os.getpid()})],
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
        )
        stopping, signalled = False, 0.0
        while True:
            try:
                rc = proc.wait(timeout=POLL_SECONDS)
                break
            except subprocess.TimeoutExpired:
                pass
            stopping = stopping or _stop_requested(event)
            if stopping and time.perf_counter() - signalled > RESIGNAL_SECONDS:
                proc.send_signal(signal.SIGINT)  # stop at a step boundary, checkpoint, exit 130
                signalled = time.perf_counter()
    wall = time.perf_counter() - started
    if rc < 0 and not stopping:
        raise RunKilled(f"run {job['name']}: its process was killed by signal {-rc} ({_error_line(log_path)})")
    summary = _read_summary(folder)
    plan_line = next((ln for ln in reversed(log_path.read_text(errors="replace").splitlines()) if ln.startswith(f"sphjet sweep: {job['name']}:")), "")
    skipped = plan_line.endswith(": skip")
    if rc == 0 and summary is not None and summary.get("status") == "completed":
        return {**result, "status": "completed", "summary": summary, "wall_seconds": 0.0 if skipped else wall, "skipped": skipped}
    if rc == INTERRUPTED or rc < 0:
        return {**result, "status": "interrupted", "error": "stopped; resumes from its checkpoint on a rerun", "summary": summary, "wall_seconds": wall}
    return {**result, "status": "failed", "error": _error_line(log_path), "summary": summary, "wall_seconds": wall}
