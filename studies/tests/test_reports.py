"""The report generators: the pieces that decide what the reports say (which runs are
measured, exponents, the chain's verdicts, the viscous operators' table cells, the ensembles'
verdicts and the reuse of their members), on synthetic records. Run from the repository root
with `python3 -m pytest -q studies/tests`."""

import pytest

from studies import default_ensemble, spray_report, viscous_forms


@pytest.fixture(scope="module")
def report():
    return spray_report


def test_a_late_failure_is_measured_and_an_early_one_is_not(report):
    assert report.measurable({"status": "completed", "time": 0.01, "t_end": 0.02})
    assert report.measurable({"status": "failed: step 9", "time": 0.0195, "t_end": 0.02})
    assert not report.measurable({"status": "failed: step 9", "time": 0.01, "t_end": 0.02})
    assert not report.measurable({"status": "interrupted", "time": 0.02, "t_end": 0.02})


def test_exponent_of_a_measure_that_follows_dx(report):
    assert report.exponent(2.0, 1.0, 2.0) == pytest.approx(1.0)
    assert report.exponent(1.0, 1.0, 1.5) == pytest.approx(0.0)
    assert report.exponent(None, 1.0, 2.0) is None and report.exponent(1.0, 0.0, 2.0) is None


def chain_record(dx, closed, frames, beyond, length=10.0, width=3.0):
    return {
        "dx": dx, "n_particles": 100, "wall_seconds": 1.0, "beyond": beyond, "picture": f"spray/c{dx}.png",
        "closed_sheet": {
            "jet_radius_over_dx": 0.0025 / dx, "frames": frames,
            "closure_over_Rj": {"mean": length if closed else None, "std": 0.5 if closed else None, "frames_closed": closed},
            "link_width_over_Rj": {"mean": width if closed else None, "std": 0.1 if closed else None},
        },
    }


def test_chain_section_reports_lengths_over_d_and_says_when_the_link_does_not_close(report):
    text = "\n".join(report.chain_section([chain_record(0.0005, 2, 20, 8), chain_record(0.0004, 0, 20, 0)]))
    assert "| 0.5 | 5 | 100 | 1 s | 5.00 ± 0.25 | 2/20 | 1.50 ± 0.05 | 8 |" in text  # over R_j halved: over d
    assert "closes in 0 of 20 frames" in text
    assert "At R_j/Δx = 5 single particles" in text and "R_j/Δx = 6.25 single" not in text
    assert "![fluid chain, dx = 0.4 mm](spray/c0.0004.png)" in text
    # A steady closed link gets no such verdict.
    steady = "\n".join(report.chain_section([chain_record(0.0004, 18, 20, 0)]))
    assert "closes in" not in steady and "single particles" not in steady


# studies/viscous_forms.py: the table of the two viscous operators (docs/model.md).
@pytest.fixture(scope="module")
def forms():
    return viscous_forms


def test_viscous_forms_cells_say_how_each_run_ended(forms):
    blown = {"status": "blew up", "t_end": 0.0239, "laplace_pressure_error": float("nan"), "capillary_number": float("nan")}
    assert forms.cell("laplace-2d", blown) == "no Δp; blew up at 23.9 ms"
    ok = {"status": "ok", "t_end": 0.03, "laplace_pressure_error": 0.007, "capillary_number": 0.0096}
    assert forms.cell("laplace-3d", ok) == "Δp 0.7 %, Ca 0.0096"
    rp = {"status": "ok", "t_end": 0.025, "growth_rate": 263.4, "growth_rate_error": 0.0053, "pinch_off_time": 0.0165}
    assert forms.cell("rayleigh-plateau-kr0.7", rp) == "s 263 /s (0.5 %), pinch-off 16.5 ms"


def test_viscous_forms_refits_a_drop_from_its_series(forms):
    """A synthetic damped cosine at the exact mode's ω and γ reads back as zero error."""
    import numpy as np

    from sphjet.validation import exact

    mode = exact.viscous_drop_mode(2, 0.0728, 1000.0, 2e-5, 1e-3, 2)
    t = np.arange(151) * 2e-4
    q = 1e-8 * np.exp(mode.real * t) * np.cos(mode.imag * t)
    rec = {"status": "ok", "t_end": 0.03, "moment": {"t": t.tolist(), "q": q.tolist()}, "r_eq_m": 1e-3}
    m = forms.measures("drop-oscillation-2d", rec)
    assert m["frequency"] < 2e-3 and m["damping rate"] < 0.02, m


def test_viscous_forms_skips_a_record_of_another_kernel(forms):
    # A record run before a scene changed its kernel or h/Δx is stale, and the table reruns it.
    kernel, h = forms.scene_kernel("laplace-3d")
    assert forms.same_kernel({"settings": {"kernel": kernel, "h_over_dx": h}}, "laplace-3d")
    other = "cubic" if kernel != "cubic" else "wendland2"
    assert not forms.same_kernel({"settings": {"kernel": other, "h_over_dx": h}}, "laplace-3d")
    assert not forms.same_kernel({"settings": {"kernel": kernel, "h_over_dx": h + 0.25}}, "laplace-3d")
    assert not forms.same_kernel({}, "laplace-3d")


def test_rewrite_between_markers_keeps_the_rest_and_refuses_a_page_without_them(tmp_path):
    from studies.pages import rewrite_between_markers

    page = tmp_path / "page.md"
    page.write_text("head\n<!-- t: begin -->\nold\n<!-- t: end -->\ntail\n")
    rewrite_between_markers(page, "<!-- t: begin -->", "<!-- t: end -->", ["| a |", "| b |"])
    assert page.read_text() == "head\n<!-- t: begin -->\n| a |\n| b |\n<!-- t: end -->\ntail\n"
    bare = tmp_path / "bare.md"
    bare.write_text("no markers\n")
    with pytest.raises(ValueError, match="lacks the markers"):
        rewrite_between_markers(bare, "<!-- t: begin -->", "<!-- t: end -->", ["x"])
    assert bare.read_text() == "no markers\n"


# studies/default_ensemble.py: the verdicts of the 0.15 mm comparison and the reuse of members.
@pytest.fixture(scope="module")
def ensemble():
    return default_ensemble


def test_welch_interval_is_students_for_equal_ensembles_and_widens_for_unequal_ones(ensemble):
    from scipy import stats as sps

    s = {"n": 4, "mean": 0.0, "sd": 2.0}
    half, df = ensemble.welch_interval(s, s)
    # Equal sizes and scatter: Student's two-sample interval, 2(n - 1) degrees of freedom.
    assert df == pytest.approx(6.0)
    assert half == pytest.approx(sps.t.ppf(0.975, 6) * (2.0 * (2 / 4) ** 0.5))
    # One ensemble much noisier: the degrees of freedom fall toward its own n - 1.
    half_u, df_u = ensemble.welch_interval({"n": 4, "mean": 0, "sd": 0.1}, {"n": 4, "mean": 0, "sd": 2.0})
    assert 3.0 <= df_u < 3.1
    # Relative: divided by the scale.
    assert ensemble.welch_interval(s, s, scale=-10.0)[0] == pytest.approx(half / 10)


def test_a_verdict_needs_the_whole_interval_on_one_side_of_the_bound(ensemble):
    assert ensemble.verdict(0.005, 0.01, 0.02) == "within"
    assert ensemble.verdict(-0.025, 0.009, 0.02) == "undecided"
    assert ensemble.verdict(-0.025, 0.004, 0.02) == "outside"
    assert ensemble.verdict(0.03, 0.011, 0.02) == "undecided"


def test_a_recorded_member_is_reused_only_for_the_same_command(ensemble, tmp_path):
    name, ov = "yz_dx0.15mm_10d", {"dx": 0.00015, "symmetry": "yz", "outflow_radius": 0.02, "t_end": 0.016}
    cmd = "sphjet run impinging-jets --out /elsewhere/x --set dx=0.00015 --set symmetry=yz --set outflow_radius=0.02 --set t_end=0.016 --set jet_speed=" + repr(4.7 * (1 + 2e-8 * 2))
    old = {"k": 2, "status": "completed", "command": cmd}
    assert ensemble.member(name, ov, 2, tmp_path, True, {(name, 2): old}) is old
    # Another k's speed, or another Δx: not the same run, and with --reuse-only nothing runs.
    assert ensemble.member(name, ov, -2, tmp_path, True, {(name, -2): old}) is None
    assert ensemble.member(name, {**ov, "dx": 0.0002}, 2, tmp_path, True, {(name, 2): old}) is None
    # A record from before the scene's defaults changed (issue 20) is the pinned full domain.
    legacy = {"k": 0, "status": "completed", "command": "sphjet run impinging-jets --out o --set dx=0.0002 --set t_end=0.016 --set jet_speed=4.7"}
    full = {"dx": 0.0002, "symmetry": "none", "outflow_radius": 0.06, "t_end": 0.016}
    assert ensemble.member("full", full, 0, tmp_path, True, {("full", 0): legacy}) is legacy
    assert ensemble.member("yz", {**full, "symmetry": "yz"}, 0, tmp_path, True, {("yz", 0): legacy}) is None
