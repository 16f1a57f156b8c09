"""The wheel as a user gets it: built from the checkout, installed into a fresh virtual
environment outside it, and `sphjet validate dam-break --quick` run from a folder outside the
checkout with no path into it: the reference data must come from the installed package.
Slow (a release build when the target is cold, a venv, a short validation); CI runs it."""

import json
import os
import shutil
import site
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "python" / "sphjet" / "validation" / "data"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """One wheel for the module, built with maturin where it is installed, else through pip."""
    out = tmp_path_factory.mktemp("wheel")
    maturin = shutil.which("maturin")
    if maturin:
        cmd = [maturin, "build", "--release", "--quiet", "-o", str(out)]
    else:
        cmd = [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "-w", str(out)]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=3600)
    assert r.returncode == 0, f"{' '.join(cmd)} failed:\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}"
    (path,) = out.glob("sphjet-*.whl")
    return path


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory):
    """(python, sphjet console script, clean environment) of a fresh venv with the wheel."""
    venv = tmp_path_factory.mktemp("venv") / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=600)
    python = venv / "bin" / "python"
    # The wheel's dependencies (numpy, meshio, matplotlib) come from the environment running
    # the tests, appended to the new venv's path by a .pth file: --system-site-packages would
    # give the base interpreter's instead, which lack them when the tests run in a venv.
    site_dir = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], capture_output=True, text=True, check=True).stdout.strip())
    (site_dir / "_outer_environment.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    # --ignore-installed: the system site-packages (seen for numpy and meshio) may hold an
    # sphjet of the same version, which pip would otherwise take as already installed.
    subprocess.run(
        [str(python), "-m", "pip", "install", "--quiet", "--no-deps", "--ignore-installed", str(wheel)],
        check=True,
        timeout=600,
    )
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "SPHJET_DATA_DIR")}
    return python, venv / "bin" / "sphjet", env


def test_wheel_ships_the_reference_data(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    for csv in sorted(DATA.glob("*.csv")):
        member = f"sphjet/validation/data/{csv.name}"
        assert member in names, f"{member} missing from {wheel.name}"
        shipped = zipfile.ZipFile(wheel).read(member).decode()
        assert shipped == csv.read_text() and shipped.startswith("# "), csv.name
    assert len(list(DATA.glob("*.csv"))) == 3


def test_wheel_holds_the_package_not_the_laboratory(wheel):
    # The studies and the repository's page writers stay in the checkout (issue 38); the sweeps'
    # packages are an extra, not a requirement of `pip install sphjet`.
    names = zipfile.ZipFile(wheel).namelist()
    assert not [n for n in names if n.startswith("studies/") or "validation_page" in n or "/tests/" in n], names
    assert {n.split("/")[0] for n in names} <= {"sphjet", f"{wheel.name.split('-')[0]}-{wheel.name.split('-')[1]}.dist-info"}, names
    (meta,) = [n for n in names if n.endswith(".dist-info/METADATA")]
    requires = [line for line in zipfile.ZipFile(wheel).read(meta).decode().splitlines() if line.startswith("Requires-Dist:")]
    core = [r for r in requires if "extra ==" not in r]
    assert core and not [r for r in core if any(p in r for p in ("dask", "distributed", "pandas", "pyarrow"))], core
    assert any("dask" in r and "extra == 'sweeps'" in r.replace('"', "'") for r in requires), requires


def test_installed_package_is_the_wheel_not_the_checkout(installed, tmp_path):
    python, _, env = installed
    r = subprocess.run([str(python), "-c", "import sphjet.validation as v; print(v.__file__)"], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    location = Path(r.stdout.strip()).resolve()
    assert python.parent.parent.resolve() in location.parents and ROOT not in location.parents, location


def test_validate_dam_break_from_outside_the_checkout(installed, tmp_path):
    _, sphjet, env = installed
    r = subprocess.run([str(sphjet), "validate", "dam-break", "--quick", "--out", "out"], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=1200)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    records = json.loads((tmp_path / "out" / "results.json").read_text())
    assert [r["case"] for r in records] == ["dam-break", "dam-break"]
    assert [r["resolution"] for r in records] == [10, 20]
    for rec in records:
        assert set(rec["errors"]) == {"K&O 1996", "M&M 1952 a=1.125in", "M&M 1952 a=2.25in"}
        assert rec["compared"]["K&O 1996"] and 0 < rec["error"] < 1
    # Without --docs nothing is written outside --out.
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
