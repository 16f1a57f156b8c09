"""`sphjet validate --quick`: the two coarsest rungs of every validation ladder, each case's
error held under a bound that a broken term would exceed. Each bound states the quick run's
measured value (2-core machine, engine as of this test) and what it is there to catch; the
full ladder and the issue's own bounds at the finest resolution are in docs/reports/validation.md.
Also: the run's report.md, the options that write nothing, and the packaged reference data. (The
repository's page writer is studies/validation_page.py, tested in studies/tests.)"""

import json
import subprocess
import sys

import numpy as np
import pytest

from sphjet import validation
from sphjet.validation import cli, exact, references


REQUIRED = {
    "case", "resolution", "n_particles", "n_steps", "wall_seconds", "particle_steps_per_second",
    "threads", "error_name", "error", "errors", "settings",
}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate")
    assert validation.main(["--quick", "--out", str(out)]) == 0
    records = json.loads((out / "results.json").read_text())
    summary = json.loads((out / "summary.json").read_text())
    return out, records, summary


def finer(records, case):
    """The finer of the two quick rungs of a case."""
    recs = sorted((r for r in records if r["case"] == case), key=lambda r: r["resolution"])
    assert len(recs) == 2, f"{case}: expected the two coarsest resolutions, got {[r['resolution'] for r in recs]}"
    return recs


@pytest.mark.slow
def test_quick_run_writes_records_plots_and_orders(quick):
    out, records, summary = quick
    assert {r["case"] for r in records} == set(validation.CASES)
    for r in records:
        assert REQUIRED <= set(r), REQUIRED - set(r)
        assert r["n_steps"] > 0 and r["wall_seconds"] > 0 and r["threads"] >= 1
        assert np.isfinite(r["error"])
        s = r["settings"]
        assert {"kernel", "h_over_dx", "p0_factor", "terms"} <= set(s)
    for name, s in summary["cases"].items():
        assert np.isfinite(s["order"])
        assert (out / f"{name}-speed-error.png").stat().st_size > 0
    # Ladders refine by at least 1.5.
    for name, case in validation.CASES.items():
        assert len(case.ladder) >= 3 and all(b / a >= 1.5 for a, b in zip(case.ladder, case.ladder[1:])), name


@pytest.mark.slow
def test_report_of_the_quick_run(quick):
    out, records, summary = quick
    lines = (out / "report.md").read_text().splitlines()
    # One row per case, in registry order: its measure, finest resolution, error, bound, verdict, figures.
    rows = [ln for ln in lines if ln.startswith("| ") and not ln.startswith("| case ")]
    assert [r.split(" | ")[0][2:] for r in rows] == list(validation.CASES)
    for row, (name, s) in zip(rows, summary["cases"].items()):
        cells = row.strip("| ").split(" | ")
        assert cells[2] == str(s["resolutions"][-1]) and cells[3] == f"{s['finest_error']:.3g}" and cells[4] == f"≤ {s['bound']:g}"
        assert cells[5] == ("met" if s["bound_met_at_finest"] else "NOT met")
        assert f"{name}-speed-error.png" in cells[6] and all((out / f).exists() for f in cells[6].split(", "))
    # --report-only rewrites the same report from the stored run.
    text = (out / "report.md").read_text()
    (out / "report.md").unlink()
    assert validation.main(["--report-only", "--out", str(out)]) == 0
    assert (out / "report.md").read_text() == text


def test_report_only_needs_a_run_and_docs_is_gone(tmp_path, capsys):
    assert validation.main(["--report-only", "--out", str(tmp_path), "--docs", str(tmp_path / "docs")]) == 2
    assert "studies.validation_page" in capsys.readouterr().err
    assert validation.main(["--report-only", "--out", str(tmp_path)]) == 2
    assert "results.json" in capsys.readouterr().err
    assert not (tmp_path / "docs").exists()
    assert validation.main(["hydrostatic", "--update", "--out", str(tmp_path)]) == 2
    assert "--update: needs a previous full run in --out" in capsys.readouterr().err


def test_packaged_reference_data_keeps_its_sources(monkeypatch):
    monkeypatch.delenv(references.DATA_DIR_ENV, raising=False)
    refs = validation.dam_references()
    assert set(refs) == set(references.DAM_BREAK_FILES)
    assert "Koshizuka & Oka 1996" in refs["K&O 1996"]["comment"]
    assert "Martin & Moyce 1952" in refs["M&M 1952 a=2.25in"]["comment"]
    assert refs["K&O 1996"]["T"][0] == 0.0 and refs["K&O 1996"]["x"][0] == pytest.approx(1.0)
    assert all(np.all(np.diff(r["T"]) > 0) for r in refs.values())


def test_data_dir_override_names_the_variable(tmp_path, monkeypatch):
    monkeypatch.setenv(references.DATA_DIR_ENV, str(tmp_path))
    with pytest.raises(FileNotFoundError, match=f"{references.DATA_DIR_ENV}=.*dam_break_front_koshizuka_oka_1996.csv"):
        validation.dam_references()
    for name in references.DAM_BREAK_FILES.values():
        (tmp_path / name).write_text("# test copy\nT,x\n0.5,1.5\n")
    assert validation.dam_references()["K&O 1996"]["x"].tolist() == [1.5]


def test_python_dash_m_runs_the_same_command(tmp_path):
    r = subprocess.run([sys.executable, "-m", "sphjet.validation", "no-such-case"], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode == 2
    assert "unknown case no-such-case" in r.stderr


@pytest.mark.slow
def test_poiseuille(quick):
    # Measured: 1.04 % (max over t = 0.0225 ... steady) at 20 across, order 1.8 from 10 to 20.
    # A viscous term off by a factor 2 or walls moved by Δx/2 (5 % of u_max at 20 across)
    # exceed 2 %; an order below 1 means the discretisation has lost consistency.
    coarse, fine = finer(quick[1], "poiseuille")
    assert fine["error"] <= 0.02, fine["errors"]
    assert quick[2]["cases"]["poiseuille"]["order"] >= 1.0


@pytest.mark.slow
def test_couette(quick):
    # Measured: 0.93 % at 20 across, order 2.0. A moving wall that did not drag the fluid
    # (no-slip velocity 2 v_w − v_f lost) would be ~100 % off; viscosity off by 2: > 20 %.
    coarse, fine = finer(quick[1], "couette")
    assert fine["error"] <= 0.02, fine["errors"]
    assert quick[2]["cases"]["couette"]["order"] >= 1.0


@pytest.mark.slow
def test_taylor_green_decay(quick):
    # With the scene's particle shifting and δ-SPH, measured at 50²: KE error 0.44 % at t = 2
    # and 0.5 % at t = 0.1. Without shifting the vortex is lost (KE error 99.7 % at t = 2); a
    # viscous term off by a factor 2 misses by 12 % at t = 0.1, a missing one by 15 %. (A lost
    # convective correction of the shift is caught by tests/shifting.rs, not here: at 50² it
    # moves this error only from 0.44 % to 0.88 %.)
    coarse, fine = finer(quick[1], "taylor-green")
    assert fine["errors"]["KE at t=0.1"] <= 0.02, fine["errors"]
    assert fine["errors"]["KE at t=2"] <= 0.01, fine["errors"]


@pytest.mark.slow
def test_hydrostatic(quick):
    # Measured: RMS pressure error 0.61 % of ρ0 g H at 20 across (t = 1 s), max speed 0.1 % of
    # sqrt(gH). The 1 % bound holds at this rung; dropping the g·Σρ x W term of the wall
    # pressure or a wrong EOS constant costs several per cent and sets the water moving.
    coarse, fine = finer(quick[1], "hydrostatic")
    assert fine["error"] <= 0.01, fine["errors"]
    assert fine["errors"]["max speed / sqrt(gH)"] <= 0.01, fine["errors"]


@pytest.mark.slow
def test_dam_break_front(quick):
    # Measured: 13 % ahead of Koshizuka & Oka at worst (T ≤ 2.5) at 20 across; the computed
    # front converges ahead of both experiments (docs/reports/validation.md: the 5 % bound is
    # NOT met). 20 % catches a front that does not move (no gravity: x/L stays 1 against K&O's
    # 2.615 at T = 2.3, 62 %) or a collapse driven by a wrong pressure scale (the front
    # speed follows sqrt(g H) only when pressure balances gravity).
    coarse, fine = finer(quick[1], "dam-break")
    assert fine["error"] <= 0.20, fine["errors"]
    assert fine["errors"]["M&M 1952 a=2.25in"] <= 0.20, fine["errors"]


@pytest.mark.slow
def test_power_law_shear_thinning(quick):
    # Measured: 2.2 % at 20 across (n = 0.5, steady at t = 2 s), order 1.9. The shear-rate
    # convention without the ½ (the paper's) would scale u by 2^0.5: 41 %; a Newtonian fluid
    # instead of the power law: far more. 4 % leaves room for the 20-across discretisation.
    coarse, fine = finer(quick[1], "power-law-n0.5")
    assert fine["error"] <= 0.04, fine["errors"]


@pytest.mark.slow
def test_power_law_shear_thickening(quick):
    # Measured: 0.81 % at 20 across (n = 1.5). The paper's shear-rate convention would scale u
    # by 2^(-1/6): 11 %. The issue's own bound, 2 %, already holds at this rung.
    coarse, fine = finer(quick[1], "power-law-n1.5")
    assert fine["error"] <= 0.02, fine["errors"]


@pytest.mark.slow
def test_laplace_pressure_2d(quick):
    # Measured: 2.8 % at R = 15 Δx (the drop started as a square, pressure averaged over
    # 20-30 ms), 4.1 % at 10. A surface delta left unnormalised (the colour gradient's ½)
    # halves Δp (50 % off); σ applied twice doubles it.
    coarse, fine = finer(quick[1], "laplace-2d")
    assert fine["status"] == "ok" and fine["error"] <= 0.06, fine["errors"]
    assert fine["errors"]["capillary number"] <= 0.01, fine["errors"]
    assert fine["error"] < coarse["error"]


@pytest.mark.slow
def test_laplace_pressure_3d(quick):
    # Measured with the scene's Wendland C2 at h = 1.75 Δx: 11.3 % at R = 6 Δx, 56 % at 4
    # (docs/reports/validation.md: 5.4 % at 10, 3.1 % at 16). 30 % still catches the factor 2 of a
    # missing delta normalisation or of a curvature taken as 1/R instead of 2/R.
    coarse, fine = finer(quick[1], "laplace-3d")
    assert fine["status"] == "ok" and fine["error"] <= 0.30, fine["errors"]
    assert fine["error"] < coarse["error"]


@pytest.mark.slow
def test_drop_oscillation_2d(quick):
    # Measured against the viscous drop's exact mode (649.5 rad/s, 68.4 /s): ω within 0.9 % at
    # R = 15 Δx, 0.4 % at 10; σ off by a factor 2 moves ω by 41 %, ρ taken as 2ρ0 by 29 %. The
    # decay rate at 15 is 0.58 of the exact one with Monaghan-Cleary's operator (the scene's);
    # Morris's dissipates half of a pure strain and gave 0.14, which the 0.5 bound catches.
    coarse, fine = finer(quick[1], "drop-oscillation-2d")
    assert fine["status"] == "ok" and fine["error"] <= 0.05, fine["errors"]
    assert coarse["status"] == "ok" and coarse["error"] <= 0.06, coarse["errors"]
    assert fine["errors"]["damping rate"] <= 0.5, fine["errors"]


@pytest.mark.slow
def test_drop_oscillation_3d(quick):
    # Measured with the scene's Wendland C2 at h = 1.75 Δx: ω 2.7 % above the exact mode's at
    # R = 6 Δx (4.2 % at 4, a drop of 273 particles; with the cubic spline at 1.3 Δx, whose
    # lattice is stiffer under the drop's pressure, 8.2 %, docs/model.md). 6 % still catches σ
    # off by a factor 1.3 (ω 14 % off) or the 3-D frequency taken with 2-D's n(n²−1) (13 %).
    coarse, fine = finer(quick[1], "drop-oscillation-3d")
    assert fine["status"] == "ok" and fine["error"] <= 0.06, fine["errors"]


@pytest.mark.slow
def test_rayleigh_plateau_growth_and_pinch_off(quick):
    # Measured at R = 6 Δx with Monaghan-Cleary's operator (the scene's): at kR = 0.7 s within
    # 0.5 % of Rayleigh's rate, pinch-off at 16.5 ms, the largest piece 0.98 of one wavelength's
    # volume. s ∝ sqrt(σ): σ off by a factor 1.3 would move s by 14 %; a column without
    # surface tension does not grow at all. At kR = 0.5 the rate is 57 % low at this rung (the
    # start-up transient of the cut lattice's surface, docs/model.md; 0.5 % at R = 9 Δx), so
    # only its pinch-off (17 ms) is held.
    coarse, fine = finer(quick[1], "rayleigh-plateau-kr0.7")
    assert fine["error"] <= 0.08, fine["errors"]
    assert fine["pinch_off_time"] is not None
    assert 0.8 <= fine["main_drop_over_wavelength_volume"] <= 1.0, fine["pieces_over_wavelength_volume"]
    coarse, fine = finer(quick[1], "rayleigh-plateau-kr0.5")
    assert fine["pinch_off_time"] is not None and fine["growth_rate"] > 0, fine["errors"]


@pytest.mark.slow
def test_sheet_retraction_2d(quick):
    # Measured: the rims' centroids retract at 0.922 and 0.935 of sqrt(2σ/(ρe)) at e = 8 and
    # 12 Δx (tips 0.80-0.84). V ∝ sqrt(σ): σ off by a factor 1.5 would move the speed by 22 %; a
    # rim that does not form (the surface force off) leaves it near zero.
    coarse, fine = finer(quick[1], "sheet-retraction-2d")
    assert fine["status"] == "ok" and fine["error"] <= 0.10, fine["errors"]
    assert coarse["status"] == "ok" and coarse["error"] <= 0.12, coarse["errors"]
    assert fine["tip_speed"] < fine["speed"], (fine["tip_speed"], fine["speed"])


def test_validate_dispatch_from_the_console_script(run_cli):
    r = run_cli("validate", "no-such-case")
    assert r.returncode == 2
    assert "unknown case" in r.stderr


def test_convergence_order_is_the_least_squares_slope():
    res = [10, 20, 40]
    assert validation.convergence_order(res, [1e-2 * (10 / r) ** 2 for r in res]) == pytest.approx(2.0)
    assert validation.convergence_order(res, [0.1, 0.1, 0.1]) == pytest.approx(0.0, abs=1e-12)


def test_reference_solutions():
    # Morris et al. (1997): u/u_max mid-channel at the four compared times.
    mid = [validation.poiseuille_series(np.array([5e-4]), t)[0] / validation.U_MAX for t in validation.CHANNEL_TIMES]
    assert mid == pytest.approx([0.1786, 0.3388, 0.6600, 0.8880], abs=1e-4)
    # Couette: linear at steady state, the plates' speeds at the walls.
    y = np.array([0.0, 2.5e-4, 1e-3])
    assert validation.couette_series(y, 10.0) == pytest.approx(validation.V0_COUETTE * y / 1e-3, abs=1e-12)
    # Power law: the chosen consistency puts the centreline at u_max for both indices.
    for n in (0.5, 1.5):
        k = validation.power_law_consistency(n)
        assert validation.power_law_exact(np.array([5e-4]), n, k)[0] == pytest.approx(validation.U_MAX, rel=1e-12)


def test_viscous_drop_mode():
    """The exact normal mode of a viscous drop, the drop cases' damping reference, against its
    limits: Lamb's rate and Rayleigh's frequency at small ν, with a deficit ∝ sqrt(ν) (the
    vortical boundary layer); in 3-D the creeping relaxation −20σ/(19μR) of mode 2 at large ν
    (Rallison 1984's inviscid-exterior limit)."""
    from scipy.optimize import brentq

    sigma, rho, radius = 0.0728, 1000.0, 1e-3
    for dim in (2, 3):
        deficit = {}
        for nu in (1e-8, 1e-6):
            s = exact.viscous_drop_mode(2, sigma, rho, nu, radius, dim)
            lamb = exact.lamb_damping(2, nu, radius, dim)
            assert s.imag == pytest.approx(exact.rayleigh_frequency(2, sigma, rho, radius, dim), rel=1e-3)
            deficit[nu] = 1 + s.real / lamb
            assert 0 < deficit[nu] < 0.05
        assert deficit[1e-6] / deficit[1e-8] == pytest.approx(10.0, rel=0.05)
    # The drop cases' viscosity, as docs/reports/validation.md quotes it.
    s2 = exact.viscous_drop_mode(2, sigma, rho, 2e-5, radius, 2)
    s3 = exact.viscous_drop_mode(2, sigma, rho, 2e-5, radius, 3)
    assert -s2.real / exact.lamb_damping(2, 2e-5, radius, 2) == pytest.approx(0.855, abs=1e-3)
    assert -s3.real / exact.lamb_damping(2, 2e-5, radius, 3) == pytest.approx(0.842, abs=1e-3)
    nu = 1.0
    creeping = -20 * sigma / (19 * rho * nu * radius)
    root = brentq(lambda x: exact._drop_mode_determinant(complex(x, 0), 2, sigma, rho, nu, radius, 3).real,
                  1.5 * creeping, 0.5 * creeping, xtol=1e-15)
    assert root == pytest.approx(creeping, rel=1e-4)


@pytest.mark.slow
def test_strict_turns_a_missed_bound_into_exit_status_1(quick, capsys):
    """Without --strict a missed bound is reported and the status is 0; with it, 1, naming the case."""
    _, _, summary = quick
    summaries = summary["cases"]
    missed = [n for n, s in summaries.items() if not s["bound_met_at_finest"]]
    met = {n: s for n, s in summaries.items() if s["bound_met_at_finest"]}
    assert missed, "the quick run meets every bound; this test needs one it misses (the dam-break front)"
    args = cli.parser().parse_args(["--quick", "--strict"])
    assert cli._status(args, summaries) == 1
    assert ", ".join(missed) in capsys.readouterr().err
    assert cli._status(args, met) == 0
    assert cli._status(cli.parser().parse_args(["--quick"]), summaries) == 0
    assert "Exit status" in cli.parser().format_help()
