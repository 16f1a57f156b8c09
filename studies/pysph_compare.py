#!/usr/bin/env python3
"""Time PySPH's `cube` benchmark (pysph/examples/cube.py, PySPH 1.0b2) and the same case in
sphjet (benches/scenes/pysph-cube-3d.toml, through examples/perf_step), side by side, and
print particle-steps per second and their ratio.

Standalone helper, not part of the test suite. Uses only the standard library; it
launches the PySPH interpreter of a separate venv (default /tmp/pysph-venv/bin/python).

    python3 studies/pysph_compare.py [--steps 20] [--threads 1,2] [--np 1e5] [--repeat R]
                                     [--python /tmp/pysph-venv/bin/python] [--json out.json]

The sphjet side (build it first: cargo build --release --example perf_step) runs
    target/release/examples/perf_step --scene benches/scenes/pysph-cube-3d.toml
        --steps STEPS --warmup 1 --threads T
right after each PySPH run of the same T (same lattice, h/dx, kernel, c0, alpha, XSPH and,
through the CFL number, the same 1e-4 s step; sphjet's integrator is its own
kick-drift-kick, one evaluation per step like PySPH's PEC). Only the default --np 1e5 has a
matching sphjet scene.

For each thread count T it runs

    OMP_NUM_THREADS=T python -m pysph.examples.cube --openmp --disable-output \
        --tf 1.0 --max-steps STEPS --np NP -d <tmpdir>

(`--tf 1.0` lifts the example's own tf = 5e-4, i.e. 5 steps, so `--max-steps` decides),
reads the particle count ("Number of particles:"), PySPH's own "Setup took"/"Run took"
timers from <tmpdir>/cube.log, and the per-function profile <tmpdir>/profile_info.csv.
It prints, per T:
  * run_s       : PySPH's "Run took" (the solver loop: 1 initial acceleration evaluation
                  + STEPS steps, no setup / JIT compile, no output since --disable-output),
  * step_s      : (run_s - Integrator.initial_acceleration) / STEPS, the steady cost per step,
  * pps         : particles * STEPS / (run_s - initial_acceleration)  [particle-steps/s],
  * pps_run     : particles * STEPS / run_s (including the initial evaluation),
  * wall_s      : wall time of the whole process (Python start-up, setup, run).
A first call of PySPH with a new equation set compiles generated Cython code (~15 s,
cached under ~/.pysph/source); that lands in "Setup took", not in run_s. The script
does one untimed 1-step warm-up run first so the cache is filled (--no-warmup skips it).

How PySPH was installed (2 CPU cores, Debian 12, gcc 12.2, Python 3.11.7; every command
below worked, in this order):

    python3.11 -m venv /tmp/pysph-venv
    /tmp/pysph-venv/bin/pip install -U pip                      # -> pip 26.3
    /tmp/pysph-venv/bin/pip install cython numpy mako setuptools wheel
        # -> Cython 3.3.2, NumPy 2.4.6, setuptools 65.5.0 (venv default), wheel 0.48.0,
        #    Mako 1.4.3
    MAX_JOBS=1 /tmp/pysph-venv/bin/pip install --no-build-isolation cyarray      # -> 1.2
    /tmp/pysph-venv/bin/pip install --no-build-isolation compyle beaker pytools
        # -> compyle 0.9.1, Beaker 1.14.1, pytools 2026.1.1
    MAX_JOBS=1 /tmp/pysph-venv/bin/pip install --no-build-isolation pysph==1.0b2
        # -> PySPH 1.0b2, built with OpenMP ("Using OpenMP.", -fopenmp), under 10 min on 1 core

Why the earlier attempt failed: the Cython "CompileError: pysph/base/box_sort_nnps.pyx"
was not a Cython/NumPy version problem. The first error above the traceback is
    pysph/base/nnps_base.pxd:13:0: 'cyarray/carray.pxd' not found
(from `from cyarray.carray cimport UIntArray, IntArray, DoubleArray, LongArray`), followed
by dozens of "'UIntArray' is not a type identifier" etc. PySPH 1.0b2's build needs the
separate `cyarray` package (listed in its pyproject build-requires together with
Beaker, compyle>=0.8, mako, numpy>=2.0,<3, pytools), which --no-build-isolation does
not pull in. Installing cyarray first fixes it; no patch to the sdist and no
Cython/NumPy/setuptools downgrade is needed. (Avoid `pip download --no-binary :all:`
without --no-build-isolation: it tries to build numpy, cmake, ninja... from source.)

The cube case (pysph/examples/cube.py, all defaults except what this script passes):
  * Geometry: a block of fluid falling freely under gravity in empty space. No walls,
    no solid/boundary particles, no periodicity, free surface on all 6 faces.
  * Particles: dx = np**(-1/3) with np = 1e5 by default (--np changes it), so
    dx = 0.021544347; positions numpy.mgrid[0:1:dx]^3, i.e. x_i = i*dx, i = 0..46
    (47 per axis, last at 0.99017), N = 47**3 = 103823 particles. Simple cubic lattice.
  * h = hdx*dx with hdx = 1.5 -> h = 0.032316520 (constant; no update_h);
    kernel CubicSpline (M4) in 3D, sigma = 1/(pi h^3), support 2h (= 3 dx); symmetric
    h_ij = (h_i + h_j)/2. Neighbour search: linked-list cells ('ll'), rebuilt each step.
  * m = rho0*dx^3 = 0.01 (dx^3 = 1/np exactly), rho = rho0 = 1000 initially, v = 0.
  * Scheme: WCSPHScheme(['fluid'], [], dim=3, rho0=1000, c0=10, hdx=1.5, gz=-9.81,
    gamma=7, alpha=0.5, beta=0.0); defaults kept: no tensile correction, no
    Hughes-Graham correction, no delta-SPH, no summation density, nu = 0 (no laminar
    viscosity), XSPH eps = 0.5. Equations, in order:
      Group 0: TaitEOS  p = B((rho/rho0)^7 - 1), B = rho0 c0^2/7 = 14285.714,
               p0 = 0, cs = c0 (rho/rho0)^3
      Group 1 (sources = fluid):
        ContinuityEquation  drho_a/dt = sum_b m_b v_ab . grad_a W_ab
        MomentumEquation    dv_a/dt = -sum_b m_b (p_a/rho_a^2 + p_b/rho_b^2 + Pi_ab)
                            grad_a W_ab + g, g = (0, 0, -9.81);
                            Pi_ab = -alpha cbar_ab mu_ab / rhobar_ab if v_ab.x_ab < 0 else 0,
                            mu_ab = h_ij v_ab.x_ab / (r_ab^2 + 0.01 h_ij^2),
                            cbar = (cs_a+cs_b)/2, rhobar = (rho_a+rho_b)/2, alpha = 0.5
        XSPHCorrection      dx_a/dt = v_a - 0.5 sum_b m_b v_ab W_ab / rhobar_ab
  * Integrator: PECIntegrator + WCSPHStep (predict x, v, rho to t+dt/2 with the previous
    accelerations, evaluate, correct from t to t+dt): one acceleration evaluation per
    step, plus one initial evaluation before the first step.
  * dt = 1e-4 fixed (no adaptive stepping; 0.3*h/c0 would be 9.7e-4), tf = 5e-4
    -> 5 steps by default. Double precision, Cython backend; with --openmp the pair loop
    is a prange with schedule dynamic,64.

Measured on this 2-core machine (shared with another benchmark, so noisy), N = 103823,
OMP_NUM_THREADS=1 --openmp: 20 steps "Run took" 10.47 s (initial evaluation 0.46 s)
-> 0.50 s/step, about 2.1e5 particle-steps/s; 5 steps: 2.99 s.
"""
import argparse
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

DEFAULT_PYTHON = "/tmp/pysph-venv/bin/python"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SPHJET_EXE = os.path.join(ROOT, "target", "release", "examples", "perf_step")
SPHJET_SCENE = os.path.join(ROOT, "benches", "scenes", "pysph-cube-3d.toml")


def run_sphjet(steps, threads):
    cmd = [SPHJET_EXE, "--scene", SPHJET_SCENE, "--steps", str(steps), "--warmup", "1", "--threads", str(threads)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    d = json.loads(out.strip().splitlines()[-1])
    d["command"] = " ".join(cmd)
    return d


def run_cube(python, steps, threads, np_, extra=()):
    out_dir = tempfile.mkdtemp(prefix="pysph_cube_")
    try:
        cmd = [python, "-m", "pysph.examples.cube", "--openmp", "--disable-output",
               "--tf", "1.0", "--max-steps", str(steps), "--np", repr(float(np_)),
               "-d", out_dir] + list(extra)
        env = dict(os.environ, OMP_NUM_THREADS=str(threads))
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, env=env, cwd=out_dir, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        text = proc.stdout + proc.stderr
        if proc.returncode != 0:
            sys.exit("PySPH run failed (rc=%d): %s\n%s" % (proc.returncode, " ".join(cmd), text[-4000:]))
        log_path = os.path.join(out_dir, "cube.log")
        log = open(log_path).read() if os.path.exists(log_path) else ""
        m = re.search(r"Number of particles:\s*(\d+)", text) or re.search(r"fluid:\s*(\d+)", text + log)
        if not m:
            sys.exit("could not read the particle count from PySPH output:\n" + text[-4000:])
        n = int(m.group(1))

        def timer(name):
            mm = re.search(name + r" took:\s*([0-9.eE+-]+)\s*secs", log + text)
            return float(mm.group(1)) if mm else None

        setup_s, run_s = timer("Setup"), timer("Run")
        prof = {}
        prof_path = os.path.join(out_dir, "profile_info.csv")
        if os.path.exists(prof_path):
            with open(prof_path) as f:
                for row in csv.DictReader(f):
                    prof[row["function"]] = (int(row["calls"]), float(row["time"]))
        init_s = prof.get("Integrator.initial_acceleration", (0, 0.0))[1]
        accel_calls = prof.get("acceleration_eval_0", (None, None))[0]
        if run_s is None:
            run_s = wall  # fall back to the process wall time
        loop_s = max(run_s - init_s, 1e-12)
        return {
            "threads": threads, "steps": steps, "steps_profiled": accel_calls,
            "particles": n, "wall_s": wall, "setup_s": setup_s, "run_s": run_s,
            "initial_accel_s": init_s, "step_s": loop_s / steps,
            "pps": n * steps / loop_s, "pps_run": n * steps / run_s,
            "command": "OMP_NUM_THREADS=%d " % threads + " ".join(cmd),
        }
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--python", default=DEFAULT_PYTHON, help="PySPH venv interpreter")
    ap.add_argument("--steps", type=int, default=20, help="time steps per run (default 20)")
    ap.add_argument("--threads", default="1", help="comma-separated OMP_NUM_THREADS list (default 1)")
    ap.add_argument("--np", type=float, default=1e5, help="target particle count --np (default 1e5 -> 103823)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per thread count; the fastest is kept")
    ap.add_argument("--no-warmup", action="store_true", help="skip the 1-step JIT-compile warm-up run")
    ap.add_argument("--json", help="also write the results to this JSON file")
    args, extra = ap.parse_known_args()  # unknown args are passed on to cube.py

    if not os.path.exists(args.python):
        sys.exit("no PySPH interpreter at %s (see the docstring for how to install it)" % args.python)
    threads = [int(t) for t in args.threads.split(",") if t]
    if not args.no_warmup:
        run_cube(args.python, 1, threads[0], args.np, extra)

    if not os.path.exists(SPHJET_EXE):
        sys.exit(f"{SPHJET_EXE} missing: cargo build --release --example perf_step")
    results, ours = [], []
    for t in threads:
        runs, mine = [], []
        # Interleaved, so both see the same machine state; the fastest of each is kept.
        for _ in range(args.repeat):
            runs.append(run_cube(args.python, args.steps, t, args.np, extra))
            mine.append(run_sphjet(args.steps, t))
        results.append(min(runs, key=lambda r: r["run_s"]))
        ours.append(min(mine, key=lambda r: r["seconds"]))

    print("PySPH 1.0b2 cube (WCSPH, CubicSpline, h/dx=1.5, c0=10, alpha=0.5, dt=1e-4, PEC, --openmp)")
    print("| threads | particles | steps | run_s | init_accel_s | s/step | particle-steps/s | incl. init | wall_s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in results:
        print("| %d | %d | %d | %.3f | %.3f | %.4f | %.4g | %.4g | %.2f |" % (
            r["threads"], r["particles"], r["steps"], r["run_s"], r["initial_accel_s"],
            r["step_s"], r["pps"], r["pps_run"], r["wall_s"]))
    print()
    print("sphjet, same case (benches/scenes/pysph-cube-3d.toml)")
    print("| threads | particles | steps | s/step | particle-steps/s | CPU ns/particle-step | sphjet / PySPH |")
    print("|---|---|---|---|---|---|---|")
    for r, d in zip(results, ours):
        print("| %d | %d | %d | %.4f | %.4g | %.0f | %.2f |" % (
            d["threads"], d["n"], d["steps"], d["seconds"] / d["steps"], d["particle_steps_per_second"],
            d["cpu_ns_per_particle_step"], d["particle_steps_per_second"] / r["pps"]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"pysph": results, "sphjet": ours}, f, indent=2)


if __name__ == "__main__":
    main()
