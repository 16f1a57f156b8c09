"""Checkpoints, restart, interrupts, killed writes and blow-up checkpoints (issue 6)."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest

import sphjet

# A dam break that takes a few seconds on 2 cores: long enough to interrupt, short enough to repeat.
DAM = ["dam-break-2d", "--set", "dx=0.005", "--set", "t_end=0.08", "--set", "output_interval=0.005"]


def state(sim):
    order = np.argsort(sim.ids)
    return sim.ids[order], sim.positions[order], sim.velocities[order], sim.density[order]


def assert_same_state(a, b):
    assert a.n_steps == b.n_steps
    assert a.time == b.time
    for x, y in zip(state(a), state(b)):
        np.testing.assert_array_equal(x, y)


def test_save_and_load_continue_bit_identically(tmp_path):
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.01, "xsph": True})
    sim.step(40)
    path = tmp_path / "c.sphjet"
    sim.save(path)
    sim.step(40)
    resumed = sphjet.Simulation.load(path)
    assert isinstance(resumed, sphjet.Simulation)
    assert resumed.n_steps == 40
    assert resumed.scene_toml == sim.scene_toml
    resumed.step(40)
    assert_same_state(sim, resumed)
    # Same particle order too, not only the same particles.
    np.testing.assert_array_equal(sim.ids, resumed.ids)
    np.testing.assert_array_equal(sim.positions, resumed.positions)


def test_bad_checkpoints_raise_value_errors(tmp_path):
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.02})
    path = tmp_path / "c.sphjet"
    sim.save(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])
    with pytest.raises(ValueError, match="truncated"):
        sphjet.Simulation.load(path)
    with pytest.raises(OSError, match="missing.sphjet"):
        sphjet.Simulation.load(tmp_path / "missing.sphjet")
    path.write_bytes(data)
    with pytest.raises(ValueError, match="holds its own scene"):
        sphjet.Simulation("dam-break-2d", checkpoint=str(path))
    with pytest.raises(OSError, match="x.sphjet"):
        sim.save(tmp_path / "no" / "such" / "x.sphjet")


def start_cli(tmp_path, *args):
    exe = shutil.which("sphjet")
    cmd = [exe, *args] if exe else [sys.executable, "-m", "sphjet.cli", *args]
    return subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(path: Path, proc, timeout=120.0):
    t0 = time.monotonic()
    while not path.exists():
        if proc.poll() is not None:
            raise AssertionError(f"run ended before {path.name} appeared: {proc.communicate()}")
        if time.monotonic() - t0 > timeout:
            proc.kill()
            raise AssertionError(f"{path} did not appear in {timeout} s")
        time.sleep(0.02)


def final_state(out: Path):
    return sphjet.Simulation.load(out / "checkpoint.sphjet")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 130)])
def test_signal_checkpoints_and_resume_matches_an_unstopped_run(tmp_path, run_cli, sig, code):
    stopped = tmp_path / "stopped"
    proc = start_cli(tmp_path, "run", *DAM, "--out", str(stopped))
    # Wait for the second frame so the signal lands mid-run.
    wait_for(stopped / "frames" / "frame_00002.vtu", proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "Traceback" not in err and "panicked" not in err
    assert "resume with: sphjet run --resume" in err
    summary = json.loads((stopped / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    at_stop = final_state(stopped)
    assert at_stop.n_steps == summary["n_steps"] and 0 < at_stop.time < 0.08

    r = run_cli("run", "--resume", str(stopped))
    assert r.returncode == 0, r.stderr
    assert json.loads((stopped / "summary.json").read_text())["status"] == "completed"

    straight = tmp_path / "straight"
    r = run_cli("run", *DAM, "--out", str(straight))
    assert r.returncode == 0, r.stderr
    assert_same_state(final_state(stopped), final_state(straight))
    # The resumed folder's frame series is the unstopped one's, frame for frame.
    names = lambda d: sorted(p.name for p in (d / "frames").glob("*.vtu"))  # noqa: E731
    assert names(stopped) == names(straight)
    times = lambda d: [e.get("timestep") for e in ET.parse(d / "run.pvd").getroot().iter("DataSet")]  # noqa: E731
    assert times(stopped) == times(straight)
    last = names(straight)[-1]
    a, b = meshio.read(stopped / "frames" / last), meshio.read(straight / "frames" / last)
    np.testing.assert_array_equal(a.points, b.points)


def test_kill_9_never_leaves_a_truncated_file_under_a_valid_name(tmp_path, run_cli):
    out = tmp_path / "o"
    args = ["run", *DAM, "--set", "output_interval=0.0005", "--checkpoint-every", "0.0005", "--out", str(out)]
    kills = 0
    for delay in [0.3, 0.7, 1.1, 1.6, 2.2]:
        proc = start_cli(tmp_path, *args)
        wait_for(out / "frames" / "frame_00001.vtu", proc)
        time.sleep(delay)
        if proc.poll() is None:
            proc.kill()
            kills += 1
        proc.communicate(timeout=60)
        # Every file under a valid name is complete.
        for f in (out / "frames").glob("*.vtu"):
            assert meshio.read(f).points.shape[0] > 0, f
        ET.parse(out / "run.pvd")
        if (out / "checkpoint.sphjet").exists():
            sphjet.Simulation.load(out / "checkpoint.sphjet")
        if (out / "summary.json").exists():
            json.loads((out / "summary.json").read_text())
        shutil.rmtree(out)
    assert kills >= 3, "the runs ended before they could be killed; make the case longer"


def test_blow_up_checkpoints_the_last_good_state(tmp_path, run_cli):
    out = tmp_path / "o"
    # Starting at uniform density, gravity 1e5 m/s² compresses the column past the density band.
    r = run_cli(
        "run", "dam-break-2d", "--set", "dx=0.01", "--set", "gravity=[0, -1e5]",
        "--set", 'block.0.initial="uniform"', "--out", str(out),
    )  # fmt: skip
    assert r.returncode == 1
    err = r.stderr.strip().splitlines()
    assert err[-1].startswith("sphjet: error: step ")
    failed_step = int(err[-1].split("step ")[1].split(",")[0])
    good = sphjet.Simulation.load(out / "checkpoint.sphjet")
    assert good.n_steps == failed_step - 1
    # The saved state is the one just before the fault: one more step fails the same way.
    with pytest.raises(sphjet.SimulationError) as e:
        good.step()
    assert str(e.value) == err[-1].removeprefix("sphjet: error: ")


def test_python_run_with_out_checkpoints_the_last_good_state(tmp_path):
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.01, "gravity": [0, -1e5], "block.0.initial": "uniform"})
    with pytest.raises(sphjet.SimulationError) as e:
        sim.run(out=tmp_path / "o", checkpoint_every=0.0)
    failed_step = int(str(e.value).split("step ")[1].split(",")[0])
    good = sphjet.Simulation.load(tmp_path / "o" / "checkpoint.sphjet")
    assert good.n_steps == failed_step - 1
    with pytest.raises(sphjet.SimulationError):
        good.step()


def test_a_python_state_changed_at_step_0_is_the_replay_origin(tmp_path):
    scene = {"dx": 0.01, "gravity": [0, -1e5], "block.0.initial": "uniform"}

    def changed():
        sim = sphjet.Simulation.from_scene("dam-break-2d", scene)
        sim.velocities = sim.velocities + [0.5, 0.0]
        return sim

    with pytest.raises(sphjet.SimulationError) as e:
        changed().run(out=tmp_path / "o", checkpoint_every=0.0)
    failed_step = int(str(e.value).split("step ")[1].split(",")[0])
    good = sphjet.Simulation.load(tmp_path / "o" / "checkpoint.sphjet")
    assert good.n_steps == failed_step - 1
    # The saved state continues the changed start, not the scene's.
    again = changed()
    again.step(failed_step - 1)
    assert_same_state(good, again)


def test_python_run_checkpoints_at_frames_and_at_the_end(tmp_path):
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.02, "t_end": 0.02, "output_interval": 0.01})
    sim.run(out=tmp_path / "o")
    end = sphjet.Simulation.load(tmp_path / "o" / "checkpoint.sphjet")
    assert_same_state(sim, end)
    with pytest.raises(ValueError, match="checkpoint_every"):
        sim.run(out=tmp_path / "o", checkpoint_every=-1.0)


def test_full_disk_is_one_clear_error_and_the_last_checkpoint_survives(tmp_path):
    """A file-size limit (RLIMIT_FSIZE, with SIGXFSZ ignored) makes writes past it fail as a
    full disk would, without root. The jets' particle count grows, so later checkpoints outgrow
    the limit while the first ones fit."""
    import resource

    limit = 120_000

    def limit_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)

    out = tmp_path / "o"
    exe = shutil.which("sphjet")
    # The full domain and the paper's outflow, whose growing particle count outgrows the limit.
    args = ["run", "impinging-jets", "--set", "dx=0.0005", "--t-end", "0.004", "--set", "output_interval=0.0005",
            "--set", "symmetry=none", "--set", "outflow_radius=0.06"]
    cmd = [exe, *args] if exe else [sys.executable, "-m", "sphjet.cli", *args]
    r = subprocess.run(
        [*cmd, "--out", str(out)], cwd=tmp_path, capture_output=True, text=True, timeout=300, preexec_fn=limit_files
    )
    assert r.returncode == 1, r.stderr
    err = r.stderr.strip().splitlines()
    error = [line for line in err if line.startswith("sphjet: error: ")]
    assert len(error) == 1, err
    assert "File too large" in error[0] and str(out) in error[0], error[0]
    assert "panicked" not in r.stderr and "Traceback" not in r.stderr
    good = sphjet.Simulation.load(out / "checkpoint.sphjet")
    assert 0 < good.time < 0.004
    assert (out / "checkpoint.sphjet").stat().st_size <= limit
    leftovers = [p.name for p in out.rglob("*") if ".tmp-" in p.name]
    assert leftovers == []


JETS = ["impinging-jets", "--set", "dx=0.0005", "--t-end", "0.005", "--threads", "2"]


def test_sigint_during_post_processing_exits_130_and_leaves_the_run_complete(tmp_path):
    out = tmp_path / "jets"
    proc = start_cli(tmp_path, "run", *JETS, "--out", str(out))
    # summary.json is the run's last file before the post-processing (views.png, views.gif).
    wait_for(out / "summary.json", proc, timeout=300)
    time.sleep(0.3)
    assert proc.poll() is None, "the post-processing ended before the signal"
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert time.monotonic() - sent < 2.0
    assert "panicked" not in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert final_state(out).time == summary["time"]
    assert not (out / "views.gif").exists()


def test_sigint_during_the_run_skips_the_post_processing(tmp_path):
    out = tmp_path / "jets"
    proc = start_cli(tmp_path, "run", *JETS, "--out", str(out))
    wait_for(out / "frames" / "frame_00001.vtu", proc, timeout=300)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    assert "jets" not in json.loads((out / "summary.json").read_text())
    assert not (out / "views.png").exists() and "sphjet: jets" not in err


def test_write_vtu_follows_the_umask(tmp_path):
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    old = os.umask(0o027)
    try:
        sim.write_vtu(tmp_path / "f.vtu")
        sim.run(max_steps=1, out=tmp_path / "o")
    finally:
        os.umask(old)
    assert (tmp_path / "f.vtu").stat().st_mode & 0o777 == 0o666 & ~0o027
    for f in ["frames/frame_00000.vtu", "summary.json", "checkpoint.sphjet", "run.pvd"]:
        assert (tmp_path / "o" / f).stat().st_mode & 0o777 == 0o640, f
