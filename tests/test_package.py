"""The package's surface: its version, what ``import sphjet`` offers, the API reference's stub,
and the core without the ``sweeps`` extra (dask, distributed, pandas, pyarrow)."""

import ast
import importlib.metadata
import json
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest

import sphjet
from sphjet import _core

ROOT = Path(__file__).resolve().parent.parent
STUB = ROOT / "python" / "sphjet" / "_core.pyi"
EXTRA_MODULES = ("dask", "distributed", "pandas", "pyarrow")


def test_the_version_is_cargo_toml_s():
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text())["package"]["version"]
    assert sphjet.__version__ == _core.__version__ == cargo
    assert [int(p) for p in cargo.split(".")] >= [0, 1, 0]


def test_the_installed_metadata_has_the_same_version():
    dist = importlib.metadata.distribution("sphjet")
    if Path(dist.locate_file("sphjet/__init__.py")).resolve() != Path(sphjet.__file__).resolve():
        pytest.skip("sphjet is imported from a source tree, not from the installed distribution")
    assert importlib.metadata.version("sphjet") == sphjet.__version__


def test_version_flag_prints_the_name_and_version(run_cli):
    for flag in ("--version", "-V"):
        r = run_cli(flag)
        assert r.returncode == 0, r.stderr
        assert r.stdout == f"sphjet {sphjet.__version__}\n"


def test_the_public_names_are_exported_and_documented():
    for name in ("CROSSING_COLUMNS", "Kind", "lattice_shear_moduli", "Simulation", "__version__"):
        assert name in sphjet.__all__ and hasattr(sphjet, name), name
    assert sphjet.CROSSING_COLUMNS == _core.CROSSING_COLUMNS and "radius" in sphjet.CROSSING_COLUMNS
    c44, cp = sphjet.lattice_shear_moduli("cubic", 1.3, 3)
    assert abs(c44 - 0.059) < 5e-4 and abs(cp - 0.091) < 5e-4
    assert "shear moduli" in sphjet.lattice_shear_moduli.__doc__
    for name in ("CROSSING_COLUMNS", "Kind", "lattice_shear_moduli"):
        assert name in sphjet.__doc__, name


def test_kind_has_the_engine_s_values():
    assert {k.name: k.value for k in sphjet.Kind} == _core.KINDS == {"FLUID": 0, "WALL": 1, "INLET": 2}
    # Walls stay put while the fluid moves; nozzle buffer particles move at the jet speed.
    dam = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.02})

    def by_id(a):  # the arrays are in cell order; ids are 0..N-1
        out = np.empty_like(a)
        out[dam.ids] = a
        return out

    x0, kind = by_id(dam.positions), by_id(dam.kind)
    assert set(np.unique(kind)) == {sphjet.Kind.FLUID, sphjet.Kind.WALL}
    dam.step(20)
    moved = np.linalg.norm(by_id(dam.positions) - x0, axis=1)
    assert np.all(moved[kind == sphjet.Kind.WALL] == 0) and np.any(moved[kind == sphjet.Kind.FLUID] > 0)
    jets = sphjet.Simulation.from_scene("impinging-jets", {"dx": 0.0005})
    inlet = jets.kind == sphjet.Kind.INLET
    assert inlet.any()
    speed = jets.nozzles()[0]["speed"]
    assert np.allclose(np.linalg.norm(jets.velocities[inlet], axis=1), speed, rtol=1e-12)


def _stub_class(name):
    tree = ast.parse(STUB.read_text())
    return next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == name)


def test_the_stub_documents_every_public_member_of_simulation():
    # The stub is the API reference's source: every public method and property of the
    # compiled class is in it, each with a docstring (setters share their getter's).
    cls = _stub_class("Simulation")
    documented, listed = set(), set()
    for node in cls.body:
        if isinstance(node, ast.FunctionDef):
            listed.add(node.name)
            setter = any(isinstance(d, ast.Attribute) and d.attr == "setter" for d in node.decorator_list)
            if ast.get_docstring(node) or setter:
                documented.add(node.name)
    public = {n for n in dir(_core.Simulation) if not n.startswith("_")}
    assert public <= listed, f"not in the stub: {public - listed}"
    assert listed - {"__init__"} <= documented | {"__init__"}, f"no docstring: {listed - documented}"
    assert ast.get_docstring(cls)
    tree = ast.parse(STUB.read_text())
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    public_functions = {n for n in dir(_core) if not n.startswith("_") and callable(getattr(_core, n)) and not isinstance(getattr(_core, n), type)}
    assert public_functions == set(functions), public_functions ^ set(functions)
    assert all(ast.get_docstring(f) for f in functions.values())


# A meta-path finder placed first: importing any of the extra's modules fails as it does when
# they are not installed (ModuleNotFoundError), and every attempt is recorded.
BLOCKER = textwrap.dedent(
    """
    import sys

    class Absent:
        tried = []

        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in {blocked!r}:
                Absent.tried.append(name)
                raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
            return None

    for m in [m for m in sys.modules if m.split(".")[0] in {blocked!r}]:
        del sys.modules[m]
    sys.meta_path.insert(0, Absent())
    """
)


def _python(code, cwd, blocked=()):
    script = BLOCKER.format(blocked=set(blocked)) + textwrap.dedent(code)
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, cwd=cwd)


def test_run_works_without_the_sweeps_extra_and_sweep_says_how_to_get_it(tmp_path):
    (tmp_path / "s.toml").write_text('scene = "taylor-green-2d"\n[grid]\ndx = [0.1, 0.05]\n')
    r = _python(
        f"""
        import json
        from sphjet.cli import main
        code = main(["run", "impinging-jets", "--set", "dx=0.0005", "--t-end", "0.002", "--out", "jets"])
        loaded = sorted(m for m in sys.modules if m.split(".")[0] in {EXTRA_MODULES!r} or m.startswith(("sphjet.validation", "sphjet.sweeps")))
        print(json.dumps({{"run": code, "loaded": loaded}}))
        print(json.dumps({{"sweep": main(["sweep", "s.toml", "--out", "sw"])}}))
        print(json.dumps({{"validate": main(["validate", "taylor-green", "--quick", "--workers", "1", "--out", "val"])}}))
        import sphjet
        try:
            sphjet.sweep("s.toml", out="sw2")
        except ImportError as e:
            print(json.dumps({{"api": type(e).__name__, "message": str(e)}}))
        """,
        tmp_path,
        blocked=EXTRA_MODULES,
    )
    lines = [json.loads(line) for line in r.stdout.splitlines() if line.startswith("{")]
    assert len(lines) == 4, r.stdout + r.stderr
    run, sweep, validate, api = lines
    assert run == {"run": 0, "loaded": []}, r.stderr
    summary = json.loads((tmp_path / "jets" / "summary.json").read_text())
    assert summary["status"] == "completed" and "jets" in summary and (tmp_path / "jets" / "views.png").exists()
    assert sweep == {"sweep": 1} and validate == {"validate": 1}
    assert not (tmp_path / "sw").exists() and not (tmp_path / "val").exists()
    hint = "pip install 'sphjet[sweeps]'"
    errors = [line for line in r.stderr.splitlines() if hint in line]
    assert len(errors) == 2 and all(line.startswith("sphjet: ") for line in errors), r.stderr
    assert api["api"] == "MissingExtra" and hint in api["message"] and "\n" not in api["message"]


def test_run_imports_neither_the_validation_suite_nor_the_extra(tmp_path):
    # With every module installed, `sphjet run` still loads neither (they cost seconds).
    r = _python(
        f"""
        import json
        from sphjet.cli import main
        code = main(["run", "taylor-green-2d", "--set", "dx=0.1", "--t-end", "0.01", "--out", "tg"])
        loaded = sorted(m for m in sys.modules if m.split(".")[0] in {EXTRA_MODULES!r} or m.startswith(("sphjet.validation", "sphjet.sweeps")))
        print(json.dumps({{"run": code, "loaded": loaded}}))
        """,
        tmp_path,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.splitlines()[-1]) == {"run": 0, "loaded": []}
    assert (tmp_path / "tg" / "summary.json").exists()
