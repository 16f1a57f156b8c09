"""The step timer and how the step's cost scales: with threads and with size.

Builds and runs the Rust example `perf_step` (examples/perf_step.rs), which builds a scene
(or loads a checkpoint with `--resume`), takes warm-up steps, times the steps that follow and
prints one JSON line. Each run here adds the child's peak resident set (``ru_maxrss`` from
``os.wait4``) and the command that reproduces it. Used by ``python3 -m studies.performance``.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BOX = "benches/scenes/fluid-box-3d.toml"
BOX_SIDE = 0.3  # m, the periodic box's edge (its [domain])


def build(*, examples: tuple[str, ...] = ("perf_step",), bins: tuple[str, ...] = ("sphjet",)) -> dict[str, str]:
    """``cargo build --release`` of the given examples and binaries; their paths by name."""
    cmd = ["cargo", "build", "--release", "--message-format=json-render-diagnostics"]
    cmd += [a for e in examples for a in ("--example", e)] + [a for b in bins for a in ("--bin", b)]
    out = subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.PIPE, text=True).stdout
    exes = {}
    for line in out.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable"):
            exes[msg["target"]["name"]] = msg["executable"]
    missing = [n for n in (*examples, *bins) if n not in exes]
    if missing:
        raise RuntimeError(f"cargo build gave no executable for {missing}")
    return exes


def shown(cmd: list[str]) -> str:
    """A command as the page shows it: executables under the cargo target folder by their
    place in it (target/release/...), other paths relative to the repository."""
    def one(arg: str) -> str:
        if "/release/" in arg:
            return "target/release/" + arg.split("/release/", 1)[1]
        if arg.startswith(str(ROOT) + "/"):
            return arg[len(str(ROOT)) + 1:]
        return arg
    return shlex.join(one(a) for a in cmd)


def run_child(cmd: list[str], *, env: dict | None = None) -> tuple[str, int]:
    """Run ``cmd`` from the repository root; its stdout and its peak resident set in KiB.
    Raises with the command and the end of its stderr when it fails."""
    with tempfile.TemporaryFile(mode="w+") as err:
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=err, text=True, env=env)
        out = proc.stdout.read()
        proc.stdout.close()
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            err.seek(0)
            raise RuntimeError(f"{shown(cmd)} failed ({proc.returncode}): {err.read()[-2000:]}")
    return out, usage.ru_maxrss


def perf_step(exe: str, args: list[str]) -> dict:
    """One run of perf_step: its JSON line, plus ``max_rss_kb`` and ``command``."""
    cmd = [exe, *args]
    out, rss = run_child(cmd)
    d = json.loads(out.strip().splitlines()[-1])
    d["max_rss_kb"] = rss
    d["command"] = shown(cmd)
    return d


def steps_for(n: int, particle_steps: float, *, lo: int = 3, hi: int = 200) -> int:
    """Timed steps for about ``particle_steps`` particle-steps at ``n`` particles."""
    return max(lo, min(hi, int(particle_steps // max(n, 1))))


def box_dx(side: int) -> float:
    """Spacing of the periodic box with ``side`` particles per edge (side**3 particles)."""
    return BOX_SIDE / side


def throughput(exe: str, source: list[str], threads: int, particle_steps: float, n_hint: int) -> dict:
    """particle-steps per second of ``source`` (perf_step's scene arguments) on ``threads``."""
    steps = steps_for(n_hint, particle_steps)
    return perf_step(exe, [*source, "--steps", str(steps), "--warmup", "2", "--threads", str(threads)])


def speedup(exe: str, source: list[str], threads: tuple[int, int], pairs: int) -> dict:
    """Speed-up from threads[0] to threads[1] in one process (`perf_step --alternate`): steps
    alternate between the two pools, each adjacent pair gives t_a / t_b; median and quartiles."""
    a, b = threads
    return perf_step(exe, [*source, "--steps", str(pairs), "--warmup", "1", "--alternate", f"{a},{b}"])


def size_ratio(exe: str, side: int, against: int, threads: int, pairs: int) -> dict:
    """Cost per particle-step of the box at ``side`` over the box at ``against``, timed in one
    process (`perf_step --against-dx`: blocks of two steps alternate between the two sizes)."""
    return perf_step(exe, ["--scene", BOX, "--dx", repr(box_dx(side)), "--against-dx", repr(box_dx(against)),
                           "--steps", str(pairs), "--warmup", "1", "--threads", str(threads)])


def size_scaling(exe: str, sides: list[int], threads: list[int], particle_steps: float, pairs: int) -> list[dict]:
    """The periodic box (the same composition at every size) at each side and thread count:
    perf_step's line, with ``ratio`` (cost against the middle side, one process) at the most
    threads."""
    ref = sides[len(sides) // 2]
    rows = []
    for side in sides:
        for t in threads:
            d = throughput(exe, ["--scene", BOX, "--dx", repr(box_dx(side))], t, particle_steps, side ** 3)
            d["side"] = side
            if t == max(threads) and side != ref:
                d["ratio"] = size_ratio(exe, side, ref, t, pairs)
            rows.append(d)
    return rows
