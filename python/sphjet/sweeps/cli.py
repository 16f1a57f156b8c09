"""``sphjet sweep SWEEP.toml``: argument parsing, then ``sphjet.sweeps.api.sweep``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .api import sweep
from .spec import SweepError

#: The exit status after Ctrl-C (128 + SIGINT), as `sphjet run`'s.
INTERRUPTED = 130


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="sphjet sweep",
        description="Run every combination of a sweep file's overrides as Dask tasks, on a local cluster or an existing "
        "one; write DIR/results.csv and DIR/results.parquet (one row per run) and the run folders DIR/runs/NAME/.",
        epilog="A rerun into the same --out skips the runs that completed and resumes the interrupted ones from their "
        "checkpoints. Exit status: 0 when every run completed, 1 when some failed (their rows say why), 2 for a bad "
        "sweep file or option, 130 after Ctrl-C (the running runs checkpoint and stop; rerun to complete the sweep).",
    )
    ap.add_argument("sweep", metavar="SWEEP.toml", help="the sweep file (scene, [set], [grid], [[case]], collect)")
    ap.add_argument("--out", metavar="DIR", default=None, help="output folder (default out/<the sweep file's name>)")
    ap.add_argument("--workers", type=int, default=None, metavar="N", help="worker processes of the local cluster (default: cores / threads per run)")
    ap.add_argument("--threads-per-run", type=int, default=None, metavar="N", help="threads of each run (default: cores / workers, 1 when neither is given)")
    ap.add_argument("--scheduler", metavar="ADDRESS", default=None, help="an existing Dask scheduler (tcp://HOST:PORT) whose workers have sphjet installed")
    ap.add_argument("--retries", type=int, default=2, metavar="N", help="times a run is retried after its worker died or its process was killed (default 2)")
    return ap


def main(argv: list[str]) -> int:
    args = parser().parse_args(argv)
    out = args.out or str(Path("out") / Path(args.sweep).stem)
    try:
        df = sweep(
            args.sweep,
            out=out,
            workers=args.workers,
            threads_per_run=args.threads_per_run,
            scheduler=args.scheduler,
            retries=args.retries,
        )
    except (SweepError, ValueError) as e:
        print(f"sphjet sweep: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"sphjet sweep: interrupted; the table so far is in {out}/results.csv; rerun the same command to complete the sweep", file=sys.stderr)
        return INTERRUPTED
    counts = df["status"].value_counts().to_dict()
    print(f"sphjet sweep: {len(df)} runs: " + ", ".join(f"{n} {s}" for s, n in counts.items()) + f"; {out}/results.csv")
    return 0 if counts.get("completed", 0) == len(df) else 1
