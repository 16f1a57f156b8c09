"""The example sweep of docs/sweeps.md: its table (markdown, on stdout) and plot, from the
results of `sphjet sweep examples/jets_speed_resolution.toml --out DIR`.

    python3 examples/sweeps_example.py DIR docs/sweeps/jets_speed_resolution.png
"""

import sys
from pathlib import Path

import pandas as pd

from sphjet.plots import sweep_plot

COLUMNS = {
    "jet_speed": "V (m/s)",
    "dx": "Δx (mm)",
    "n_particles": "particles (end)",
    "n_steps": "steps",
    "wall_seconds": "wall (s)",
    "jets.sheet_speed_over_jet_speed": "sheet speed / V",
    "jets.radii.0.max_rel_dev_hasson_peck_30deg": "H&P dev. 3 d",
    "jets.radii.2.max_rel_dev_hasson_peck_30deg": "H&P dev. 5 d",
    "jets.radii.2.outflux_over_inflow": "outflux / inflow, 5 d",
    "jets.radii.2.spray.sheet_view_deg": "spray angle, sheet view (°)",
    "jets.radii.2.spray.edge_view_deg": "edge view (°)",
}


def main(out: str, png: str) -> None:
    df = pd.read_parquet(Path(out) / "results.parquet")
    t = df[list(COLUMNS)].copy()
    t["dx"] = t["dx"] * 1e3
    print("| " + " | ".join(COLUMNS.values()) + " |")
    print("|" + "---|" * len(COLUMNS))
    for _, r in t.iterrows():
        cells = [str(int(r[c])) if c in ("n_particles", "n_steps") else f"{r[c]:.3g}" for c in COLUMNS]
        print("| " + " | ".join(cells) + " |")
    df["Δx (mm)"] = df["dx"] * 1e3
    sweep_plot(df, "jet_speed", "jets.radii.2.max_rel_dev_hasson_peck_30deg", png, hue="Δx (mm)",
               title="Impinging jets: deviation from Hasson & Peck at 5 d", xlabel="jet speed V (m/s)",
               ylabel="largest |h/h_HP − 1| within 30° of the sheet axis")


if __name__ == "__main__":
    main(*sys.argv[1:3])
