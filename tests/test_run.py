"""One run driver behind `sphjet run` and `Simulation.run(out=...)` (issue 15)."""

import json
import signal
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np

import sphjet

SCENE = {"dx": 0.02, "t_end": 0.02, "output_interval": 0.005}


def files(d: Path):
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


def keys(v, prefix=""):
    """Every key path of a JSON value, lists of objects by their first element's keys."""
    if isinstance(v, dict):
        return {k2 for k, x in v.items() for k2 in {prefix + k} | keys(x, prefix + k + ".")}
    if isinstance(v, list) and v and isinstance(v[0], dict):
        return keys(v[0], prefix + "[].")
    return set()


def pvd_times(d: Path):
    return [float(e.get("timestep")) for e in ET.parse(d / "run.pvd").getroot().iter("DataSet")]


def test_python_run_with_out_writes_the_folder_sphjet_run_writes(tmp_path, run_cli):
    cli = tmp_path / "cli"
    args = [a for k, v in SCENE.items() for a in ("--set", f"{k}={v}")]
    r = run_cli("run", "dam-break-2d", *args, "--out", str(cli))
    assert r.returncode == 0, r.stderr
    py = tmp_path / "py"
    sim = sphjet.Simulation.from_scene("dam-break-2d", SCENE)
    sim.run(out=py)

    assert files(py) == files(cli)
    assert {"scene.toml", "summary.json", "run.pvd", "checkpoint.sphjet", "frames/frame_00000.vtu"} <= set(files(py))
    a, b = (json.loads((d / "summary.json").read_text()) for d in (py, cli))
    assert keys(a) == keys(b)
    for k in ("status", "n_steps", "time", "t_end", "n_particles", "frames", "diagnostics"):
        assert a[k] == b[k], k
    assert (py / "scene.toml").read_text() == (cli / "scene.toml").read_text()
    assert pvd_times(py) == pvd_times(cli)


def test_python_run_t_end_argument_is_the_scene_copy_and_summary_end_time(tmp_path):
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.02})
    sim.run(t_end=0.004, out=tmp_path)
    assert json.loads((tmp_path / "summary.json").read_text())["t_end"] == 0.004
    # The checkpoint's scene is the scene copy (so `--resume` continues this run); the
    # simulation's own scene keeps its end time.
    copy = (tmp_path / "scene.toml").read_text()
    assert sphjet.Simulation.load(tmp_path / "checkpoint.sphjet").scene_toml == copy
    assert sim.scene_toml != copy
    assert sim.scene_toml == sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.02}).scene_toml
    again = sphjet.Simulation.from_scene(str(tmp_path / "scene.toml"))
    again.run()
    assert again.n_steps == sim.n_steps and again.time == sim.time


def test_probe_scene_writes_crossings_with_the_engine_columns(tmp_path):
    from sphjet.analysis import jets

    assert jets.CROSSING_COLUMNS == sphjet._core.CROSSING_COLUMNS
    assert jets.CROSSING_COLUMNS[0] == "time" and len(jets.CROSSING_COLUMNS) == 10
    assert jets.POST_IMPINGEMENT == sphjet._core.POST_IMPINGEMENT == 1
    sim = sphjet.Simulation.from_scene("impinging-jets", {"dx": 0.0005})
    sim.run(max_steps=3, out=tmp_path)
    rows = np.load(tmp_path / "crossings.npy")
    assert rows.shape[1] == len(sphjet._core.CROSSING_COLUMNS)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert tuple(summary["crossings_columns"]) == sphjet._core.CROSSING_COLUMNS
    # The post-processing hook ran, as after `sphjet run`.
    assert "jets" in summary and (tmp_path / "views.png").exists()


INTERRUPTED_RUN = textwrap.dedent(
    """
    import signal, sys
    import sphjet

    # Python's own SIGINT handler, whatever this process inherited (see test_api).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.005, "t_end": 0.08, "output_interval": 0.005})
    try:
        sim.run(out=sys.argv[1])
    except KeyboardInterrupt:
        print(sim.n_steps, repr(sim.time))
        sys.exit(130)
    """
)


def test_ctrl_c_in_python_run_leaves_a_closing_frame_and_a_loadable_checkpoint(tmp_path):
    out = tmp_path / "o"
    proc = subprocess.Popen(
        [sys.executable, "-c", INTERRUPTED_RUN, str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    t0 = time.monotonic()
    while not (out / "frames" / "frame_00002.vtu").exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < 120, "no second frame in 120 s"
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "resume with: sphjet run --resume" in err
    steps, stop_time = int(stdout.split()[0]), float(stdout.split()[1])
    assert 0 < stop_time < 0.08

    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["n_steps"] == steps
    # The closing frame, at the stop time, holds the stopped state.
    assert pvd_times(out)[-1] == stop_time
    at_stop = sphjet.Simulation.load(out / "checkpoint.sphjet")
    assert (at_stop.n_steps, at_stop.time) == (steps, stop_time)
    last = ET.parse(out / "run.pvd").getroot().findall(".//DataSet")[-1].get("file")
    frame = meshio.read(out / last)
    order = np.argsort(frame.point_data["id"].ravel())
    np.testing.assert_array_equal(frame.points[order, :2], at_stop.positions[np.argsort(at_stop.ids)])
    # The checkpoint continues.
    at_stop.run(max_steps=5)
    assert at_stop.n_steps == steps + 5 and at_stop.time > stop_time
