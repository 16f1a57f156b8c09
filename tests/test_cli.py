"""The `sphjet` console script: scenes, show, run, and its errors."""

import json
import tomllib

import meshio


def test_scenes_lists_names_and_descriptions(run_cli):
    r = run_cli("scenes")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    names = [line.split()[0] for line in lines]
    assert "dam-break-2d" in names and "taylor-green-2d" in names
    assert all(len(line.split()) > 1 for line in lines)


def test_show_prints_the_full_scene_with_defaults(run_cli):
    r = run_cli("show", "dam-break-2d", "--set", "dx=0.005")
    assert r.returncode == 0, r.stderr
    scene = tomllib.loads(r.stdout)
    assert scene["dx"] == 0.005
    # Defaults are filled in.
    assert scene["time"]["cfl"] == 0.25
    assert scene["terms"]["xsph"]["epsilon"] == 0.3
    assert scene["eos"]["gamma"] == 7.0


def test_show_output_runs_as_a_scene_file(run_cli, tmp_path):
    text = run_cli("show", "taylor-green-2d", "--set", "dx=0.1").stdout
    path = tmp_path / "tg.toml"
    path.write_text(text)
    r = run_cli("run", str(path), "--max-steps", "3", "--out", str(tmp_path / "o"))
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["n_steps"] == 3


def test_run_defaults_output_folder_to_out_scene(run_cli, tmp_path):
    r = run_cli("run", "taylor-green-2d", "--set", "dx=0.1", "--max-steps", "2", "--threads", "1")
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "out" / "taylor-green-2d" / "summary.json").read_text())
    assert summary["threads"] == 1 and summary["n_steps"] == 2
    # Not a terminal: one summary line, no progress bar.
    assert len(r.stderr.strip().splitlines()) == 1


def test_blow_up_stops_with_step_time_particle_and_keeps_frames(run_cli, tmp_path):
    out = tmp_path / "o"
    # Gravity 1e5 m/s² drives the column through the floor within a few hundred steps.
    r = run_cli(
        "run", "dam-break-2d", "--out", str(out), "--set", "gravity=[0, -1e5]",
        "--set", 'block.0.initial="uniform"', "--set", "output_interval=5e-5",
    )  # fmt: skip
    assert r.returncode != 0
    err = r.stderr.strip().splitlines()
    # The error is the last line; before it, only the lines about checkpointing the last good state.
    assert err[-1].startswith("sphjet: error: step ")
    assert "t = " in err[-1] and "particle " in err[-1]
    assert all("checkpoint" in line for line in err[:-1]), err
    assert "panicked" not in r.stderr and "Traceback" not in r.stderr
    frames = sorted((out / "frames").glob("*.vtu"))
    assert len(frames) >= 2
    for f in frames:
        assert meshio.read(f).points.shape[0] > 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"].startswith("failed: step ")
