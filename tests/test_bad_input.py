"""Every bad input is refused with one clear line naming the field (ValueError / OSError in
Python, a non-zero exit status from the CLI), never a panic."""

import os

import numpy as np
import pytest

import sphjet

TG = sphjet.show_scene("taylor-green-2d", {"dx": 0.1})


def scene_with(replace_old, replace_new):
    assert replace_old in TG, replace_old
    return TG.replace(replace_old, replace_new, 1)


CASES = [
    # (description, scene text or None, overrides, expected field in the message)
    ("misspelt top-level key", None, {"dxx": 0.1}, "unknown field `dxx`"),
    ("misspelt nested key", None, {"fluid.viscosty": 1.0}, "fluid"),
    ("wrong type", None, {"dx": "abc"}, "dx"),
    ("zero dx", None, {"dx": 0.0}, "dx: expected a positive finite number"),
    ("negative dx", None, {"dx": -0.1}, "dx: expected a positive finite number"),
    ("NaN dx", None, {"dx": float("nan")}, "dx: expected a positive finite number"),
    ("infinite dx", None, {"dx": float("inf")}, "dx: expected a positive finite number"),
    ("non-positive h_over_dx", None, {"h_over_dx": 0.0}, "h_over_dx"),
    ("negative rho0", None, {"rho0": -1.0}, "fluid.rho0"),
    ("NaN viscosity", None, {"viscosity": float("nan")}, "fluid.viscosity"),
    ("unknown kernel", None, {"kernel": "gaussian"}, "kernel"),
    ("cfl above one", None, {"cfl": 2.0}, "time.cfl"),
    ("wrong vector length", None, {"gravity": [0.0, 1.0, 2.0]}, "gravity: expected 2 components"),
    ("non-finite gravity", None, {"gravity": [0.0, float("inf")]}, "gravity: expected finite"),
    ("no reference speed", scene_with("v_ref = 1.0\n", ""), None, "eos.v_ref"),
    ("empty scene", "", None, "empty"),
    ("no fluid", None, {"block": []}, "block"),
    ("fluid outside the domain", None, {"block.0.max": [2.0, 1.0]}, "block.0.min"),
    ("periodic axis too short", None, {"dx": 0.25}, "domain"),
    ("TOML syntax error", "name = \n", None, "line 1"),
]


@pytest.mark.parametrize("desc,text,overrides,expected", CASES, ids=[c[0] for c in CASES])
def test_bad_scene_raises_value_error_naming_the_field(desc, text, overrides, expected):
    with pytest.raises(ValueError) as info:
        if text is None:
            sphjet.Simulation.from_toml(TG, overrides)
        else:
            sphjet.Simulation.from_toml(text, overrides)
    msg = str(info.value)
    assert expected in msg
    assert "\n" not in msg


def test_fluid_overlapping_a_wall_is_refused():
    text = sphjet.show_scene("dam-break-2d", {"dx": 0.01, "block.0.min": [-0.02, -0.02]})
    with pytest.raises(ValueError, match="overlaps a wall"):
        sphjet.Simulation.from_toml(text)


def test_missing_scene_file_is_an_os_error(tmp_path):
    with pytest.raises(OSError, match="nope.toml"):
        sphjet.Simulation.from_scene(tmp_path / "nope.toml")


def test_unknown_scene_name_lists_the_builtins():
    with pytest.raises(ValueError, match="built-in: dam-break-2d"):
        sphjet.Simulation.from_scene("dam-brake")


def test_unwritable_output_folder_is_an_os_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    with pytest.raises(OSError):
        sim.run(t_end=0.01, out=blocker / "sub")
    if os.geteuid() != 0:  # root can write anywhere; the read-only case only bites others
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        with pytest.raises(OSError, match="not writable"):
            sim.run(t_end=0.01, out=ro)


def test_bad_override_values_are_value_errors():
    with pytest.raises(ValueError, match="^dx: expected a bool, number, string, list or dict, got <object"):
        sphjet.Simulation.from_scene("taylor-green-2d", {"dx": object()})
    with pytest.raises(ValueError) as e:
        sphjet.Simulation.from_scene("taylor-green-2d", {"gravity": [0.0, object()]})
    assert str(e.value).startswith("gravity: expected") and "ValueError" not in str(e.value)


def test_a_dict_override_is_a_table():
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1, "terms.xsph": {"enabled": True, "epsilon": 0.1}})
    assert "epsilon = 0.1" in sim.scene_toml
    with pytest.raises(ValueError) as e:
        sphjet.Simulation.from_scene("taylor-green-2d", {"dx": {"a": 1}})
    assert "sequence" not in str(e.value) and str(e.value).startswith("dx: ")


@pytest.mark.parametrize(
    "convert",
    [lambda v: v.astype(np.float32), lambda v: v.tolist(), lambda v: np.zeros(v.shape, dtype=int)],
    ids=["float32", "list", "int"],
)
def test_velocities_take_any_real_array(convert):
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    v = sim.velocities
    sim.velocities = convert(v)
    np.testing.assert_allclose(sim.velocities, np.asarray(convert(v), dtype=np.float64))


@pytest.mark.parametrize(
    "bad",
    [lambda v: v + 0j, lambda v: v.astype(object), lambda v: v.astype(str), lambda v: v[:, :1], lambda v: "fast"],
    ids=["complex", "object", "strings", "wrong shape", "text"],
)
def test_velocities_refuse_non_real_arrays_with_a_value_error(bad):
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    n = sim.n_particles
    with pytest.raises(ValueError, match=rf"^velocities: expected a real array of shape \({n}, 2\)"):
        sim.velocities = bad(sim.velocities)


@pytest.mark.parametrize(
    "args,expected",
    [
        (["run", "dam-brake"], "scene: no built-in scene"),
        (["run", "dam-break-2d", "--set", "dxx=1"], "unknown field `dxx`"),
        (["run", "dam-break-2d", "--set", "dx"], "--set: expected KEY=VALUE"),
        (["run", "dam-break-2d", "--set", "dx=-1"], "dx: expected a positive finite number"),
        (["run", "/nonexistent/scene.toml"], "/nonexistent/scene.toml"),
        (["run", "dam-break-2d", "--threads", "0"], "--threads"),
        (["show", "dam-break-2d", "--set", "time.cfl=abc"], "time.cfl"),
        (["run", "dam-break-2d", "--checkpoint-every", "-1"], "--checkpoint-every: expected a time >= 0 s"),
        (["run", "--resume", "/nonexistent/run"], "/nonexistent/run/checkpoint.sphjet"),
        (["run", "dam-break-2d", "--set", "guards.density_band=0"], "guards.density_band"),
        (["run", "dam-break-2d", "--set", "dx=abc"], 'dx: expected a number, got the text "abc"'),
        (["run", "dam-break-2d", "--t-end", "nan"], "--t-end: expected a positive time in s, got NaN"),
        (["run", "dam-break-2d", "--t-end", "-1"], "--t-end: expected a positive time in s, got -1"),
        (["run", "dam-break-2d", "--max-steps", "-1"], "--max-steps: expected a step count >= 0, got -1"),
        (["run", "dam-break-2d", "--threads", "-2"], "--threads: expected 1 to"),
        (["run", "dam-break-2d", "--threads", "1000"], "--threads: expected 1 to"),
        (["run", "--resume", "/nonexistent/run", "--t-end", "-1"], "--t-end: expected a positive time"),
        (["run", "dam-break-2d", "--set", "gravity=[0,-9.81"], "gravity: expected a list such as [0.0, -9.81]"),
        (["run", "dam-break-2d", "--set", "dx=1e300"], "1e300"),
        (["run", "dam-break-2d", "--set", "walls.layers=2.5"], "walls.layers: expected a whole number >= 0, got 2.5"),
        (["run", "dam-break-2d", "--set", "terms=3"], "terms: expected a table, got 3"),
        (["show", "dam-break-2d", "--set", "block.0.velocity=x"], "block.0.velocity: expected a list"),
    ],
)
def test_cli_refuses_bad_input_with_one_line(run_cli, args, expected):
    r = run_cli(*args)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert expected in lines[0]
    assert "panicked" not in r.stderr and "Traceback" not in r.stderr
    # The user's words, not Rust's: no type names, no escaped line breaks, no 301-digit numbers.
    for word in ("f64", "usize", "u64", "struct ", "sequence", "\\n"):
        assert word not in lines[0], lines[0]
    assert not any(len(tok) > 24 and tok.strip(".,").isdigit() for tok in lines[0].split()), lines[0]


def test_cli_unwritable_output_folder(run_cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run_cli("run", "taylor-green-2d", "--set", "dx=0.1", "--out", str(blocker / "sub"))
    assert r.returncode != 0
    assert len(r.stderr.strip().splitlines()) == 1 and str(blocker) in r.stderr


@pytest.mark.parametrize(
    "args, field",
    [(("quintic", 1.3, 3), "kernel"), (("cubic", 1.3, 4), "dim"), (("cubic", float("nan"), 3), "h_over_dx"), (("cubic", -1.0, 2), "h_over_dx")],
)
def test_lattice_shear_moduli_names_the_bad_argument(args, field):
    with pytest.raises(ValueError, match=field):
        sphjet._core.lattice_shear_moduli(*args)
