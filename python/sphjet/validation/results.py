"""The files of a validation run: JSON written atomically (numpy values converted), the run
folder read back (``--update``, ``--report-only``), and the console table of a run."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..atomic import atomic_write


def _json_default(o):
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def write_json(path: Path, obj, default=_json_default) -> None:
    """obj as JSON in path, through a temporary file and a rename (never half-written)."""
    atomic_write(path, json.dumps(obj, indent=1, default=default, allow_nan=True))


def print_table(records, summaries, file=None):
    """The runs and the per-case summaries as a plain-text table."""
    file = file or sys.stdout
    head = f"{'case':16s} {'res':>4s} {'N':>7s} {'steps':>8s} {'wall s':>8s} {'p-steps/s':>10s} {'thr':>3s}  error"
    print(head, file=file)
    print("-" * len(head), file=file)
    for r in records:
        print(
            f"{r['case']:16s} {r['resolution']:4d} {r['n_particles']:7d} {r['n_steps']:8d} {r['wall_seconds']:8.2f} "
            f"{r['particle_steps_per_second']:10.3g} {r['threads']:3d}  {r['error']:.4g}",
            file=file,
        )
    print(file=file)
    for s in summaries.values():
        met = "met" if s["bound_met_at_finest"] else "NOT met"
        print(
            f"{s['case']:16s} order {s['order']:+.2f}  finest error {s['finest_error']:.4g}  bound {s['bound']:g} ({met})  "
            f"[{s['error_name']}]",
            file=file,
        )


def read_json(path: Path, default=...):
    """The JSON in path; ``default`` (when given) if the file does not exist."""
    path = Path(path)
    if default is not ... and not path.exists():
        return default
    return json.loads(path.read_text())


def load_run(out: Path) -> dict:
    """records, summary, stability, claims of a run folder (the last two None when not run).
    Raises OSError or ValueError, naming the file, when results.json or summary.json is
    missing or unreadable."""
    out = Path(out)
    loaded = {}
    for key, name, default in [("records", "results.json", ...), ("summary", "summary.json", ...), ("stability", "stability.json", None), ("claims", "claims.json", None)]:
        try:
            loaded[key] = read_json(out / name, default)
        except ValueError as e:
            raise ValueError(f"{out / name}: not valid JSON ({e})") from e
    return loaded
