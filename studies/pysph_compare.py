"""The peers: PySPH's `cube` benchmark and DualSPHysics' dam break beside sphjet's step.

Neither peer is installed here, so ``python3 -m studies.performance`` compares today's sphjet
figure with each peer's stored figure (``PEERS``: the figure, where and when it was measured,
and sphjet's own figure measured beside it then). With a PySPH interpreter it measures the
PySPH side again, each PySPH run followed by the sphjet run of the same thread count:

    python3 -m studies.performance --pysph /tmp/pysph-venv/bin/python

PySPH's side runs, per thread count T,

    OMP_NUM_THREADS=T python -m pysph.examples.cube --openmp --disable-output \\
        --tf 1.0 --max-steps STEPS --np 1e5 -d <tmpdir>

and takes particle-steps per second from PySPH's own "Run took" timer less its initial
acceleration evaluation (profile_info.csv). sphjet's side is
`perf_step --scene benches/scenes/pysph-cube-3d.toml` (the same 47^3 = 103 823 particles,
cubic spline, h = 1.5 dx, c0 = 10 m/s, alpha = 0.5, XSPH 0.5, and through the CFL number the
same 1e-4 s step). One untimed 1-step PySPH run first fills its compiled-code cache.

Installing PySPH 1.0b2 (Python 3.11, gcc 12; about 10 minutes on one core):

    python3.11 -m venv /tmp/pysph-venv
    /tmp/pysph-venv/bin/pip install -U pip cython numpy mako setuptools wheel
    MAX_JOBS=1 /tmp/pysph-venv/bin/pip install --no-build-isolation cyarray
    /tmp/pysph-venv/bin/pip install --no-build-isolation compyle beaker pytools
    MAX_JOBS=1 /tmp/pysph-venv/bin/pip install --no-build-isolation pysph==1.0b2

(PySPH's build needs `cyarray` installed first: without it Cython stops at
"'cyarray/carray.pxd' not found".)
"""

from __future__ import annotations

import csv
import os
import re
import shutil
import subprocess
import tempfile
import time

CUBE_SCENE = "benches/scenes/pysph-cube-3d.toml"
CUBE_PARTICLES = 103_823
DAM_SCENE = "benches/scenes/dualsphysics-dambreak-3d.toml"
DAM_PARTICLES = 140_608

# Stored peer figures. `measured`: the commit (and its date) whose report first recorded the
# figure, found with `git log -S` on the performance page; `sphjet_then`: sphjet's figure from
# the same runs (for DualSPHysics, per fluid particle: 1.86-2.22e6 over all 140 608 particles
# x 46 200 / 140 608), so their ratio was measured side by side.
PEERS = [
    {
        "peer": "PySPH 1.0b2",
        "case": "its cube example: 103 823 particles falling freely, WCSPH, cubic spline, h = 1.5 dx, OpenMP",
        "scene": CUBE_SCENE,
        "per": "particle",
        "measured": {"commit": "f8d0114", "date": "2026-12-12", "cpu": "2-core Intel Xeon (AVX-512, KVM)",
                     "command": "python3 studies/pysph_compare.py --steps 20 --threads 1,2 --repeat 3 (and --repeat 2)"},
        "source": "Measured in this project, each PySPH run followed by sphjet's of the same thread count",
        "figures": [
            {"threads": 1, "peer_pps": [2.41e5, 2.52e5], "sphjet_then": [1.064e6, 1.023e6]},
            {"threads": 2, "peer_pps": [4.68e5, 4.82e5], "sphjet_then": [1.861e6, 1.909e6]},
        ],
    },
    {
        "peer": "DualSPHysics",
        "case": "its CaseDambreak: 68 885 particles, 46 750 of them fluid",
        "scene": DAM_SCENE,
        "per": "fluid particle",
        "measured": {"commit": "11f013f", "date": "2026-12-12", "cpu": "not recorded", "command": None},
        "source": "Not measured in this project: the figure the project's performance issue quoted, "
                  "4.5e5 particle-steps/s over all 68 885 particles, so 3.05e5 per fluid particle "
                  "(x 46 750 / 68 885)",
        "figures": [
            {"threads": 2, "peer_pps": [3.05e5], "sphjet_then": [6.11e5, 6.83e5, 7.03e5, 7.29e5],
             "then": {"commit": "f8d0114", "date": "2026-12-12", "cpu": "2-core Intel Xeon (AVX-512, KVM)"}},
        ],
    },
]


def run_cube(python: str, steps: int, threads: int, np_: float = 1e5) -> dict:
    """One run of PySPH's cube example: particles, run time and particle-steps per second
    (``pps``: the steps after PySPH's initial acceleration evaluation)."""
    out_dir = tempfile.mkdtemp(prefix="pysph_cube_")
    try:
        cmd = [python, "-m", "pysph.examples.cube", "--openmp", "--disable-output", "--tf", "1.0",
               "--max-steps", str(steps), "--np", repr(float(np_)), "-d", out_dir]
        env = dict(os.environ, OMP_NUM_THREADS=str(threads))
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, env=env, cwd=out_dir, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        text = proc.stdout + proc.stderr
        if proc.returncode != 0:
            raise RuntimeError(f"PySPH run failed ({proc.returncode}): {' '.join(cmd)}\n{text[-2000:]}")
        log_path = os.path.join(out_dir, "cube.log")
        log = open(log_path).read() if os.path.exists(log_path) else ""
        m = re.search(r"Number of particles:\s*(\d+)", text) or re.search(r"fluid:\s*(\d+)", text + log)
        if not m:
            raise RuntimeError("no particle count in PySPH's output:\n" + text[-2000:])
        n = int(m.group(1))
        mm = re.search(r"Run took:\s*([0-9.eE+-]+)\s*secs", log + text)
        run_s = float(mm.group(1)) if mm else wall
        init_s = 0.0
        prof_path = os.path.join(out_dir, "profile_info.csv")
        if os.path.exists(prof_path):
            with open(prof_path) as f:
                for row in csv.DictReader(f):
                    if row["function"] == "Integrator.initial_acceleration":
                        init_s = float(row["time"])
        loop_s = max(run_s - init_s, 1e-12)
        return {"threads": threads, "steps": steps, "particles": n, "run_s": run_s, "initial_accel_s": init_s,
                "pps": n * steps / loop_s, "wall_s": wall,
                "command": f"OMP_NUM_THREADS={threads} " + " ".join(cmd[:-2])}
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)


def side_by_side(python: str, sphjet_run, threads: list[int], steps: int = 20, repeat: int = 2) -> list[dict]:
    """PySPH's cube and sphjet's (``sphjet_run(threads)`` returns perf_step's line), run
    alternately ``repeat`` times per thread count; the faster of each side is kept."""
    run_cube(python, 1, threads[0])  # fills PySPH's compiled-code cache
    rows = []
    for t in threads:
        peer, ours = [], []
        for _ in range(repeat):
            peer.append(run_cube(python, steps, t))
            ours.append(sphjet_run(t))
        p = max(peer, key=lambda r: r["pps"])
        s = max(ours, key=lambda r: r["particle_steps_per_second"])
        rows.append({"threads": t, "peer": p, "sphjet": s, "ratio": s["particle_steps_per_second"] / p["pps"]})
    return rows
