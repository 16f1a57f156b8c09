"""The two viscous operators (`terms.viscous_form`: `morris`, `monaghan-cleary`) on the finest
rung of every capillary validation case, side by side (docs/model.md, "The viscous operator on
the capillary cases").

    python3 -m studies.viscous_forms [--records DIR] [--reuse-only | --records-only]

Each (case, operator) record is looked up in --records (``CASE-FORM.json``, the case runner's
record), else taken from the full validation run in docs/reports/validation/results.json when the case's
own scene uses that operator; a record run with another kernel or h/Δx than the scene's is
stale and not used. Else the case is run (about 25 minutes for all fourteen on 2 cores) and saved
to --records. Writes docs/reports/validation/viscous-forms.json and rewrites the table between the
markers in docs/model.md (--records-only: from viscous-forms.json alone). The drops' measures are refitted from each record's mode-2 series
(``capillary.drop_fit``), so records from before the exact-mode reference read the same way.
"""

from __future__ import annotations

import functools
import json
import math
import sys
from pathlib import Path

from sphjet import Simulation
from sphjet.validation import capillary

from .pages import table_study

ROOT = Path(__file__).resolve().parent.parent
OUT_JSON = ROOT / "docs" / "reports" / "validation" / "viscous-forms.json"
MODEL_MD = ROOT / "docs" / "model.md"
BEGIN, END = "<!-- viscous-forms: begin -->", "<!-- viscous-forms: end -->"
FORMS = ("morris", "monaghan-cleary")
# case → (runner, its arguments before the resolution, the finest rung, the scene).
CASES = {
    "laplace-2d": (capillary.laplace, (2,), 40, "laplace-2d"),
    "laplace-3d": (capillary.laplace, (3,), 16, "laplace-3d"),
    "drop-oscillation-2d": (capillary.drop_oscillation, (2,), 40, "drop-oscillation-2d"),
    "drop-oscillation-3d": (capillary.drop_oscillation, (3,), 16, "drop-oscillation-3d"),
    "rayleigh-plateau-kr0.5": (capillary.rayleigh_plateau, (0.5,), 9, "rayleigh-plateau-3d"),
    "rayleigh-plateau-kr0.7": (capillary.rayleigh_plateau, (0.7,), 9, "rayleigh-plateau-3d"),
    "sheet-retraction-2d": (capillary.sheet_retraction, (), 18, "sheet-retraction-2d"),
}


@functools.cache
def scene_parameters(scene):
    """A built-in scene's resolved parameters, built once per scene."""
    return Simulation.from_scene(scene).parameters


def scene_form(scene):
    """The operator a built-in scene uses."""
    return "monaghan-cleary" if "monaghan_cleary_form" in scene_parameters(scene)["terms"] else "morris"


def scene_kernel(scene):
    """(kernel, h/Δx) of a built-in scene."""
    prm = scene_parameters(scene)
    return prm["kernel"], prm["h_over_dx"]


def same_kernel(r, scene):
    """Whether a record was run with the scene's kernel and h/Δx (a record from before a scene
    changed them is stale)."""
    s = r.get("settings", {})
    return (s.get("kernel"), s.get("h_over_dx")) == scene_kernel(scene)


def get_record(case, form, records, full_run, reuse_only):
    runner, args, res, scene = CASES[case]
    path = records / f"{case}-{form}.json"
    if path.exists():
        r = json.loads(path.read_text())
        if same_kernel(r, scene):
            return r
    if scene_form(scene) == form:
        for r in full_run:
            if r["case"] == case and r["resolution"] == res and same_kernel(r, scene):
                return r
    if reuse_only:
        raise SystemExit(f"viscous_forms: no record for {case} with {form} (--reuse-only)")
    print(f"running {case} at {res} with {form}", flush=True)
    r = runner(*args, res, overrides={"terms.viscous_form": form})
    records.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(r, default=float))
    return r


def measures(case, r):
    """The figures the table shows, from one record."""
    out = {"status": r.get("status", "ok"), "n_steps": r.get("n_steps"), "t_end": r.get("t_end")}
    if r.get("status", "ok") != "ok":
        out["message"] = r.get("message")
    if case.startswith("laplace"):
        out["laplace_pressure_error"] = r["error"]
        out["capillary_number"] = r["errors"]["capillary number"]
    elif case.startswith("drop"):
        dim = 2 if case.endswith("2d") else 3
        prm = scene_parameters(CASES[case][3])
        fit = capillary.drop_fit(
            r["moment"]["t"], r["moment"]["q"], prm["surface_tension"], prm["rho0"], prm["viscosity"] / prm["rho0"], r["r_eq_m"], dim
        )
        out.update(fit["errors"])
        out.update({k: fit[k] for k in ("omega", "omega_exact", "damping_rate", "damping_rate_exact")})
    elif case.startswith("rayleigh"):
        out["growth_rate_error"] = r["error"]
        out["growth_rate"] = r["growth_rate"]
        out["growth_rate_rayleigh"] = r["growth_rate_rayleigh"]
        out["pinch_off_time"] = r.get("pinch_off_time")
    else:
        out["retraction_speed_error"] = r["error"]
    return out


def pct(x):
    return "–" if x is None or not math.isfinite(x) else f"{100 * x:.1f} %"


def cell(case, m):
    """One table cell: the case's figures and how the run ended."""
    if case.startswith("laplace"):
        text = f"Δp {pct(m['laplace_pressure_error'])}, Ca {m['capillary_number']:.2g}" if math.isfinite(m["laplace_pressure_error"]) else "no Δp"
    elif case.startswith("drop"):
        text = f"ω {m['omega']:.0f} ({pct(m['frequency'])}), γ {m['damping_rate']:.0f} /s ({pct(m['damping rate'])})"
    elif case.startswith("rayleigh"):
        t_p = m["pinch_off_time"]
        text = f"s {m['growth_rate']:.0f} /s ({pct(m['growth_rate_error'])}), " + (f"pinch-off {1e3 * t_p:.1f} ms" if t_p else "no pinch-off")
    else:
        text = f"V {pct(m['retraction_speed_error'])}"
    if m["status"] != "ok":
        text += f"; blew up at {1e3 * m['t_end']:.1f} ms"
    return text


def render(res):
    lines = [
        "| case (finest rung) | kernel, h/Δx | reference | Morris | Monaghan–Cleary | the case's scene uses |",
        "|---|---|---|---|---|---|",
    ]
    refs = {
        "laplace": "Δp = σ/R (2σ/R in 3-D); capillary number Ca = μ max\\|u\\|/σ",
        "drop": "the viscous drop's exact mode n = 2: ω, γ",
        "rayleigh": "Rayleigh's growth rate s",
        "sheet": "Taylor–Culick speed",
    }
    for case, (_, _, rung, _) in CASES.items():
        row = res[case]
        ref = next(v for k, v in refs.items() if case.startswith(k))
        kernel, h = row["kernel"]
        lines.append(f"| {case} ({rung}) | {kernel}, {h:g} | {ref} | {cell(case, row['morris'])} | {cell(case, row['monaghan-cleary'])} | {row['scene_form']} |")
    return lines


def measure(records, reuse_only):
    """Every (case, operator), run or read from ``records`` or the stored full run; writes OUT_JSON."""
    full_run = json.loads((ROOT / "docs" / "reports" / "validation" / "results.json").read_text())
    res = {}
    for case, (_, _, _, scene) in CASES.items():
        res[case] = {form: measures(case, get_record(case, form, records, full_run, reuse_only)) for form in FORMS}
        res[case]["scene_form"] = scene_form(scene)
        res[case]["kernel"] = scene_kernel(scene)
    OUT_JSON.write_text(json.dumps(res, indent=1, default=float) + "\n")
    return res


def main(argv=None):
    table_study(argv, name="viscous_forms", doc=__doc__, records=ROOT / "out" / "viscous-forms", out_json=OUT_JSON,
                measure=measure, render=render, page=MODEL_MD, begin=BEGIN, end=END)


if __name__ == "__main__":
    sys.exit(main())
