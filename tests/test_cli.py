"""The `sphjet` console script: scenes, show, run, and its errors."""

import json
import shutil
import tomllib
import xml.etree.ElementTree as ET

import meshio
import pytest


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


def test_show_is_a_complete_template_that_gives_the_same_run(run_cli, tmp_path):
    # Every key appears: unset optional ones as commented lines that say what unset means.
    text = run_cli("show", "dam-break-2d", "--set", "dx=0.02").stdout
    assert "\n# min_pair_fraction = ...  # unset: " in text
    assert "\n# reference_speed = ...  # unset: " in text
    assert "\n# [[nozzle]]  # none: " in text
    (tmp_path / "shown.toml").write_text(text)
    for scene, out in (("dam-break-2d", "a"), (str(tmp_path / "shown.toml"), "b")):
        r = run_cli("run", scene, "--set", "dx=0.02", "--max-steps", "10", "--threads", "1", "--out", str(tmp_path / out))
        assert r.returncode == 0, r.stderr
    a, b = tmp_path / "a", tmp_path / "b"
    frames = sorted(p.name for p in (a / "frames").iterdir())
    assert frames and frames == sorted(p.name for p in (b / "frames").iterdir())
    for name in frames:
        assert (a / "frames" / name).read_bytes() == (b / "frames" / name).read_bytes(), name
    assert (a / "gauges.csv").read_bytes() == (b / "gauges.csv").read_bytes()
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sa["diagnostics"] == sb["diagnostics"] and sa["n_steps"] == sb["n_steps"] == 10
    assert (a / "scene.toml").read_text() == (b / "scene.toml").read_text() == text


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


TG_QUICK = ["taylor-green-2d", "--set", "dx=0.1", "--threads", "1"]
DAM_SHORT = ["dam-break-2d", "--set", "dx=0.02", "--set", "output_interval=0.0025", "--threads", "1"]


def one_error_line(r, *expected):
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    for e in expected:
        assert e in lines[0], lines[0]
    return lines[0]


def test_a_rejected_scene_writes_nothing(run_cli, tmp_path):
    run_dir = tmp_path / "done"
    assert run_cli("run", *DAM_SHORT, "--max-steps", "3", "--out", str(run_dir)).returncode == 0
    copy = tmp_path / "copy"
    shutil.copytree(run_dir, copy)
    before = {p.relative_to(copy): p.read_bytes() for p in copy.rglob("*") if p.is_file()}
    # The overlap is found while building the scene; --force must not remove anything either.
    # Without --force the folder is refused (before the build); with it, the scene is.
    for extra, why in (([], "holds another run"), (["--force"], "overlaps a wall")):
        r = run_cli("run", str(copy / "scene.toml"), "--out", str(copy), "--set", "block.0.min=[-0.03,-0.03]", *extra)
        one_error_line(r, why)
        after = {p.relative_to(copy): p.read_bytes() for p in copy.rglob("*") if p.is_file()}
        assert after == before, "a rejected run changed the folder"
    r = run_cli("run", *DAM_SHORT, "--set", "block.0.min=[-0.03,-0.03]", "--out", str(tmp_path / "new"))
    one_error_line(r, "overlaps a wall")
    assert not (tmp_path / "new").exists()


def test_a_new_run_into_a_run_folder_is_refused_unless_forced(run_cli, tmp_path):
    out = tmp_path / "o"
    assert run_cli("run", *DAM_SHORT, "--t-end", "0.02", "--out", str(out)).returncode == 0
    n_old = len(list((out / "frames").glob("*.vtu")))
    assert n_old >= 8
    (out / "notes.txt").write_text("mine")
    # What a jets run's post-processing leaves (a dam break writes none of it) is the old run's too.
    jets_files = ("views.png", "views.gif", "spray.png", "drops.npy", "surface.pvd")
    for name in jets_files:
        (out / name).write_text("old")
    line = one_error_line(run_cli("run", *DAM_SHORT, "--t-end", "0.005", "--out", str(out)), "--out: ", str(out), "--force")
    assert f"--resume {out}" in line
    assert len(list((out / "frames").glob("*.vtu"))) == n_old
    r = run_cli("run", *DAM_SHORT, "--t-end", "0.005", "--out", str(out), "--force")
    assert r.returncode == 0, r.stderr
    frames = sorted(p.name for p in (out / "frames").glob("*.vtu"))
    listed = [e.get("file") for e in ET.parse(out / "run.pvd").getroot().iter("DataSet")]
    assert [f"frames/{f}" for f in frames] == listed and len(frames) == 3
    assert json.loads((out / "summary.json").read_text())["t_end"] == 0.005
    assert (out / "notes.txt").read_text() == "mine"
    assert [name for name in jets_files if (out / name).exists()] == []
    # The default folder (out/<scene>) is guarded the same way.
    assert run_cli("run", *TG_QUICK, "--max-steps", "1").returncode == 0
    one_error_line(run_cli("run", *TG_QUICK, "--max-steps", "1"), "out/taylor-green-2d holds another run")
    assert "--force" in run_cli("run", "--help").stdout


def test_python_run_out_follows_the_same_rule(tmp_path):
    import sphjet

    out = tmp_path / "o"
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    sim.run(max_steps=2, out=out)
    with pytest.raises(ValueError, match="holds another run") as e:
        sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1}).run(max_steps=1, out=out)
    assert "force=True" in str(e.value)
    sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1}).run(max_steps=1, out=out, force=True)
    assert json.loads((out / "summary.json").read_text())["n_steps"] == 1


def test_a_run_failing_in_its_first_steps_writes_a_failed_summary(run_cli, tmp_path):
    out = tmp_path / "o"
    # The hydrostatic start under this gravity breaks the density guard at step 0, while the
    # scene is built: a rejected run, with no folder.
    one_error_line(run_cli("run", *DAM_SHORT, "--set", "gravity=[0,-1e12]", "--out", str(out)), "step 0, ")
    assert not out.exists()
    uniform = ["--set", 'block.0.initial="uniform"', "--set", "gravity=[0,-1e9]"]
    r = run_cli("run", *DAM_SHORT, *uniform, "--out", str(out))
    assert r.returncode == 1
    assert r.stderr.strip().splitlines()[-1].startswith("sphjet: error: step ")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"].startswith("failed: step ") and summary["n_steps"] <= 10


def test_resume_checks_the_end_time_and_counts_all_wall_time(run_cli, tmp_path):
    out = tmp_path / "o"
    assert run_cli("run", *DAM_SHORT, "--t-end", "0.005", "--out", str(out)).returncode == 0
    first = json.loads((out / "summary.json").read_text())
    assert first["wall_seconds_total"] == pytest.approx(first["wall_seconds"], rel=0.05, abs=0.05)
    one_error_line(run_cli("run", "--resume", str(out)), "--resume: ", "already reached its t_end", "--t-end T")
    one_error_line(run_cli("run", "--resume", str(out), "--t-end", "0.004"), "--t-end: ", "got 4e-3 s", "t = 5e-3 s")
    one_error_line(run_cli("run", "--resume", str(out), "--t-end", "0.005"), "--t-end: ")
    assert json.loads((out / "summary.json").read_text()) == first, "a refused resume left the summary alone"
    # --resume takes the checkpoint file as well as its folder.
    r = run_cli("run", "--resume", str(out / "checkpoint.sphjet"), "--t-end", "0.01")
    assert r.returncode == 0, r.stderr
    second = json.loads((out / "summary.json").read_text())
    assert second["time"] == 0.01 and second["t_end"] == 0.01
    assert second["wall_seconds_total"] > second["wall_seconds"]
    assert second["wall_seconds_total"] >= first["wall_seconds_total"] + second["wall_seconds"] - 0.05


def test_a_checkpoint_or_binary_file_given_as_a_scene_says_what_it_is(run_cli, tmp_path):
    out = tmp_path / "o"
    assert run_cli("run", *TG_QUICK, "--max-steps", "1", "--out", str(out)).returncode == 0
    one_error_line(run_cli("run", str(out / "checkpoint.sphjet")), "is a checkpoint", "--resume")
    blob = tmp_path / "blob.toml"
    blob.write_bytes(b"\xff\xfe\x00binary")
    one_error_line(run_cli("run", str(blob)), "scene: ", "is not UTF-8 text")


def test_help_lists_validate_and_sweep(run_cli):
    r = run_cli("--help")
    assert r.returncode == 0 and "validate" in r.stdout and "sweep" in r.stdout
    r = run_cli("help", "validate")
    assert r.returncode == 0 and "--quick" in r.stdout and "sphjet validate" in r.stdout
    r = run_cli("help", "sweep")
    assert r.returncode == 0 and "--scheduler" in r.stdout and "sphjet sweep" in r.stdout
    r = run_cli("sweep", "--help")
    assert r.returncode == 0 and "--threads-per-run" in r.stdout


def test_cli_main_returns_the_run_folder_it_created_or_resumed(tmp_path, capsys):
    # No process global: the folder comes back with the status, whatever the run's outcome,
    # and None when no folder was made (another command, or a scene refused before any write).
    from sphjet import _core

    out = tmp_path / "tg"
    run = ["sphjet", "run", "taylor-green-2d", "--set", "dx=0.1", "--t-end", "0.01", "--out", str(out)]
    assert _core.cli_main(run) == (0, out)
    assert _core.cli_main(["sphjet", "scenes"]) == (0, None)
    assert _core.cli_main([*run[:-1], str(tmp_path / "bad"), "--set", "nope=1"]) == (1, None)
    assert not (tmp_path / "bad").exists()
    assert _core.cli_main(["sphjet", "run", "--resume", str(out), "--t-end", "0.02"]) == (0, out)
    assert _core.cli_main(["sphjet", "--version"]) == (0, None)
