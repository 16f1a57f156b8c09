"""Sweeps on Dask (issue 19): the sweep file, a LocalCluster of 2 worker processes running a
grid of short dam-break runs, reruns that skip or resume, a failed run among good ones, a
worker killed mid-run, Ctrl-C, and a scheduler started on its own."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from distributed import Client, LocalCluster

import sphjet
from sphjet.sweeps import SweepError, load
from sphjet.sweeps.spec import MAX_NAME, run_name

SCENE = "dam-break-2d"
QUICK = {"t_end": 0.1}
COLLECT = ["diagnostics.kinetic_energy", "n_steps", "n_particles"]


def grid_spec(**grid):
    return {"scene": SCENE, "set": QUICK, "grid": grid, "collect": COLLECT}


# ----------------------------------------------------------------------------- the sweep file


def test_grid_is_a_cartesian_product_then_the_cases(tmp_path):
    sw = load({"scene": SCENE, "grid": {"dx": [0.01, 0.02], "eos": {"p0_factor": [10, 100]}}, "case": [{"name": "fine", "dx": 0.005}, {"cfl": 0.2}]})
    assert [r.overrides for r in sw.runs] == [
        {"dx": 0.01, "eos.p0_factor": 10},
        {"dx": 0.01, "eos.p0_factor": 100},
        {"dx": 0.02, "eos.p0_factor": 10},
        {"dx": 0.02, "eos.p0_factor": 100},
        {"dx": 0.005},
        {"cfl": 0.2},
    ]
    assert [r.name for r in sw.runs] == [
        "dx=0.01_eos.p0_factor=10",
        "dx=0.01_eos.p0_factor=100",
        "dx=0.02_eos.p0_factor=10",
        "dx=0.02_eos.p0_factor=100",
        "fine",
        "cfl=0.2",
    ]
    assert sw.keys() == ["dx", "eos.p0_factor", "cfl"]


def test_run_names_are_stable_portable_and_bounded():
    assert run_name({"dx": 0.01, "kernel": "wendland c2"}) == "dx=0.01_kernel=wendland-c2"
    long = {f"terms.artificial_stress.key{i}": 0.123456789 for i in range(8)}
    name = run_name(long)
    assert len(name) <= MAX_NAME and name == run_name(dict(long))
    assert name != run_name({**long, "terms.artificial_stress.key0": 0.1234567891})


def test_a_scene_file_is_read_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "my.toml").write_text(sphjet.show_scene(SCENE))
    (tmp_path / "s.toml").write_text('scene = "my.toml"\n[grid]\ndx = [0.01]\n')
    sw = load(tmp_path / "s.toml")
    assert sw.scene_text == (tmp_path / "my.toml").read_text()


@pytest.mark.parametrize(
    "spec, field",
    [
        ({}, "scene"),
        ({"scene": SCENE, "grid": {"dx": 0.01}}, "grid.dx"),
        ({"scene": SCENE, "grid": {"dx": []}}, "grid.dx"),
        ({"scene": SCENE, "set": {"dx": float("nan")}}, "set.dx"),
        ({"scene": SCENE, "case": [{"name": "a b"}]}, "case[0].name"),
        ({"scene": SCENE, "case": [{"dx": 0.01}, {"dx": 0.01}]}, "same name"),
        ({"scene": SCENE, "collect": "n_steps"}, "collect"),
        ({"scene": SCENE, "grids": {}}, "unknown key `grids`"),
        ({"scene": "missing.toml"}, "scene: cannot read"),
    ],
)
def test_a_bad_sweep_file_is_refused_naming_the_field(spec, field):
    with pytest.raises(SweepError, match=field.replace("[", r"\[").replace("]", r"\]")):
        load(spec)


def test_the_cli_refuses_a_bad_sweep_file_before_starting_a_cluster(run_cli, tmp_path):
    (tmp_path / "bad.toml").write_text('scene = "dam-break-2d"\n[grid]\ndx = 0.01\n')
    r = run_cli("sweep", "bad.toml", "--out", "o")
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().splitlines() == ["sphjet sweep: grid.dx: expected a non-empty list of values, got 0.01"]
    assert not (tmp_path / "o").exists()


# ----------------------------------------------------------------------------- on a LocalCluster


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of 2 single-threaded worker processes."""
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as c:
        yield c


def alone(overrides, out):
    """The same run done alone, in this process: its summary."""
    sim = sphjet.Simulation.from_scene(SCENE, overrides)
    sim.run(out=out)
    return json.loads((Path(out) / "summary.json").read_text())


@pytest.mark.slow
def test_a_2x2_grid_gives_4_completed_rows_and_a_rerun_skips_them(client, tmp_path, capsys):
    spec = grid_spec(dx=[0.01, 0.008], p0_factor=[50, 100])
    df = sphjet.sweep(spec, out=tmp_path, client=client)
    assert list(df["status"]) == ["completed"] * 4
    assert list(df["dx"]) == [0.01, 0.01, 0.008, 0.008] and list(df["p0_factor"]) == [50, 100, 50, 100]
    assert df["diagnostics.kinetic_energy"].notna().all() and (df["n_steps"] > 0).all()
    assert not df["skipped"].any()
    # The tables on disk are the returned one.
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "results.parquet"), df)
    assert list(pd.read_csv(tmp_path / "results.csv")["name"]) == list(df["name"])
    # Each row is its run's summary, and the run done alone gives the same values.
    ref = alone({"dx": 0.008, "p0_factor": 100, **QUICK}, tmp_path / "alone")
    row = df[df["name"] == "dx=0.008_p0_factor=100"].iloc[0]
    assert row["diagnostics.kinetic_energy"] == ref["diagnostics"]["kinetic_energy"] and row["n_steps"] == ref["n_steps"]
    capsys.readouterr()

    again = sphjet.sweep(spec, out=tmp_path, client=client)
    assert "4 of 4 runs already completed" in capsys.readouterr().err
    assert again["skipped"].all()
    pd.testing.assert_frame_equal(again.drop(columns="skipped"), df.drop(columns="skipped"))


def test_a_bad_override_is_one_failed_row_and_the_others_complete(client, tmp_path):
    df = sphjet.sweep(grid_spec(dx=[0.01, -1.0, 0.012]), out=tmp_path, client=client)
    assert list(df["status"]) == ["completed", "failed", "completed"]
    assert df["error"].iloc[1] == "sphjet: error: dx: expected a positive finite number, got -1"
    assert df["error"].iloc[[0, 2]].isna().all()
    assert df["diagnostics.kinetic_energy"].iloc[[0, 2]].notna().all() and pd.isna(df["diagnostics.kinetic_energy"].iloc[1])


@pytest.mark.slow
def test_a_worker_killed_mid_run_still_ends_with_every_run_completed_and_identical(client, tmp_path):
    # Runs of several seconds each (0.6 s of flow at dx = 5 mm), checkpointed every 0.02 s.
    spec = {"scene": SCENE, "set": {"t_end": 0.6, "dx": 0.005}, "grid": {"p0_factor": [50, 100]}, "collect": COLLECT}
    out = tmp_path / "sweep"
    box = {}
    t = threading.Thread(target=lambda: box.update(df=sphjet.sweep(spec, out=out, client=client, progress=False)))
    t.start()
    # Wait until both runs have checkpointed, then kill the worker running the first one.
    folder = out / "runs" / "p0_factor=50"
    deadline = time.time() + 120
    while not (folder / "checkpoint.sphjet").exists() and time.time() < deadline:
        time.sleep(0.1)
    assert (folder / "checkpoint.sphjet").exists()
    pids = client.run(os.getpid)
    busy = [addr for addr, keys in client.processing().items() if any("p0_factor=50" in str(k) for k in keys)]
    assert busy, client.processing()
    os.kill(pids[busy[0]], signal.SIGKILL)
    t.join(timeout=300)
    assert not t.is_alive()
    df = box["df"]
    assert list(df["status"]) == ["completed", "completed"], df[["status", "error"]]
    log = (folder / "sweep.log").read_text()
    assert "p0_factor=50: resume" in log, log
    for name, p0 in (("p0_factor=50", 50), ("p0_factor=100", 100)):
        ref = alone({"t_end": 0.6, "dx": 0.005, "p0_factor": p0}, tmp_path / f"alone-{p0}")
        got = json.loads((out / "runs" / name / "summary.json").read_text())
        assert got["diagnostics"] == ref["diagnostics"], name
        row = df[df["name"] == name].iloc[0]
        assert row["diagnostics.kinetic_energy"] == ref["diagnostics"]["kinetic_energy"]


def test_workers_that_cannot_import_sphjet_are_one_clear_error_not_a_wait(tmp_path):
    # Worker processes inherit this process's sys.path when they start: a broken sphjet put
    # first on it is the one they import (as a source tree without its engine would be).
    broken = tmp_path / "broken" / "sphjet"
    broken.mkdir(parents=True)
    (broken / "__init__.py").write_text('raise ImportError("this sphjet has no engine")\n')
    sys.path.insert(0, str(broken.parent))
    try:
        cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0")
    finally:
        sys.path.remove(str(broken.parent))
    with cluster, Client(cluster) as c:
        with pytest.raises(SweepError, match=r"^workers: a worker cannot import sphjet\.sweeps\.task \(ImportError: this sphjet has no engine\)"):
            sphjet.sweep(grid_spec(dx=[0.01]), out=tmp_path / "o", client=c, progress=False)
        # The worker is still there for a good task.
        assert c.submit(sum, [1, 2]).result(timeout=30) == 3


# ----------------------------------------------------------------------------- the command


def sweep_file(tmp_path, t_end):
    path = tmp_path / "sweep.toml"
    path.write_text(f'scene = "{SCENE}"\ncollect = {json.dumps(COLLECT)}\n[set]\nt_end = {t_end}\n[grid]\ndx = [0.005, 0.006]\n')
    return path


def sphjet_cmd(*args):
    return [sys.executable, "-m", "sphjet.cli", *args]


@pytest.mark.slow
@pytest.mark.parametrize("to", ["group", "client"])
def test_ctrl_c_stops_cleanly_with_checkpoints_and_a_rerun_completes(tmp_path, to):
    spec = sweep_file(tmp_path, 0.6)
    out = tmp_path / "out"
    # Ctrl-C at a terminal signals the whole process group (the client, the workers, the
    # runs); `kill -INT PID` only the client, which then stops the runs through a Dask Event.
    proc = subprocess.Popen(sphjet_cmd("sweep", str(spec), "--out", str(out), "--workers", "2"), cwd=tmp_path, stderr=subprocess.PIPE, text=True, start_new_session=True)
    folders = [out / "runs" / "dx=0.005", out / "runs" / "dx=0.006"]
    deadline = time.time() + 120
    while not all((f / "checkpoint.sphjet").exists() for f in folders) and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    if to == "group":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    assert "interrupted" in err
    df = pd.read_csv(out / "results.csv")
    assert list(df["status"]) == ["interrupted", "interrupted"], err
    for f in folders:
        sim = sphjet.Simulation.load(f / "checkpoint.sphjet")
        assert 0 < sim.time < 0.6
        assert json.loads((f / "summary.json").read_text())["status"] == "interrupted"

    r = subprocess.run(sphjet_cmd("sweep", str(spec), "--out", str(out), "--workers", "2"), cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out / "results.csv")
    assert list(df["status"]) == ["completed", "completed"]
    for f in folders:
        assert ": resume" in (f / "sweep.log").read_text()


@pytest.mark.slow
def test_a_separately_started_scheduler_gives_the_local_clusters_table(tmp_path):
    spec = sweep_file(tmp_path, 0.1)
    local = subprocess.run(sphjet_cmd("sweep", str(spec), "--out", str(tmp_path / "local"), "--workers", "2"), capture_output=True, text=True, timeout=300)
    assert local.returncode == 0, local.stderr
    # `dask scheduler` and `dask worker`, as modules of this Python (no PATH needed).
    scheduler = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    worker = [sys.executable, "-m", "distributed.cli.dask_worker"]
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([*scheduler, "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file)], stderr=subprocess.DEVNULL)]
    try:
        deadline = time.time() + 60
        while not sched_file.exists() and time.time() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        for _ in range(2):
            procs.append(subprocess.Popen([*worker, address, "--nthreads", "1", "--no-dashboard"], stderr=subprocess.DEVNULL))
        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
        remote = subprocess.run(sphjet_cmd("sweep", str(spec), "--out", str(tmp_path / "remote"), "--scheduler", address), capture_output=True, text=True, timeout=300)
        assert remote.returncode == 0, remote.stderr
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
    cols = ["name", "dx", "status", *COLLECT]
    a = pd.read_parquet(tmp_path / "local" / "results.parquet")[cols]
    b = pd.read_parquet(tmp_path / "remote" / "results.parquet")[cols]
    pd.testing.assert_frame_equal(a, b)


@pytest.mark.slow
def test_validate_on_workers_gives_the_serial_errors(tmp_path):
    args = ["validate", "poiseuille", "hydrostatic", "--quick"]
    serial = subprocess.run(sphjet_cmd(*args, "--out", str(tmp_path / "serial")), capture_output=True, text=True, timeout=300)
    dist = subprocess.run(sphjet_cmd(*args, "--out", str(tmp_path / "dist"), "--workers", "2"), capture_output=True, text=True, timeout=300)
    assert serial.returncode == 0 and dist.returncode == 0, serial.stderr + dist.stderr
    assert "local cluster of 2 workers" in dist.stdout
    a = json.loads((tmp_path / "serial" / "results.json").read_text())
    b = json.loads((tmp_path / "dist" / "results.json").read_text())
    assert [(r["case"], r["resolution"]) for r in a] == [(r["case"], r["resolution"]) for r in b]
    for x, y in zip(a, b):
        assert {k: v for k, v in x.items() if k not in ("wall_seconds", "particle_steps_per_second", "threads")} == {k: v for k, v in y.items() if k not in ("wall_seconds", "particle_steps_per_second", "threads")}
        assert y["threads"] == 1


def test_sweep_plot_draws_a_collected_value_against_a_swept_key(tmp_path):
    from sphjet.plots import sweep_plot

    df = pd.DataFrame({"dx": [0.01, 0.02, 0.01, 0.02], "p0_factor": [10, 10, 100, 100], "status": ["completed"] * 4, "n_steps": [5, 3, 9, 6]})
    path = sweep_plot(df, "dx", "n_steps", tmp_path / "p.png", hue="p0_factor")
    assert path.stat().st_size > 1000
    with pytest.raises(ValueError, match="no column `speed`"):
        sweep_plot(df, "speed", "n_steps", tmp_path / "q.png")


def test_collect_paths_walk_tables_and_list_indices():
    from sphjet.sweeps.api import collected

    summary = {"n_steps": 5, "jets": {"radii": [{"radius": 0.006}, {"radius": 0.008, "spray": {"edge_view_deg": 20.5}}]}, "dim": 3}
    got = collected(summary, ("n_steps", "jets.radii.1.spray.edge_view_deg", "jets.radii.7.radius", "jets.missing", "jets.radii.0"))
    assert got == {"n_steps": 5, "jets.radii.1.spray.edge_view_deg": 20.5, "jets.radii.7.radius": None, "jets.missing": None, "jets.radii.0": '{"radius": 0.006}'}
    assert collected(summary, ()) == {"n_steps": 5, "dim": 3}
