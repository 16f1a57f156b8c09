"""The dam break's far-wall pressure gauges with and without delta-SPH: runs dam-break-2d both
ways (its built-in gauges, 20 and 60 mm above the floor), prints the noise of each signal and
writes docs/setup/dam-break-wall-pressure.png.

    python3 -m studies.dam_break_gauges [--out out/dam-gauges] [--docs docs]

Noise: the RMS of the signal minus its centred 11 ms moving average after the impact
(t > 0.3 s), in units of rho0 g H (H = 0.292 m, the column's height).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

import sphjet

RHO_G_H = 1000.0 * 9.81 * 0.292
GAUGES = ("wall_20mm", "wall_60mm")


def run(out: Path, delta: bool) -> pd.DataFrame:
    folder = out / ("delta-on" if delta else "delta-off")
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"terms.density_diffusion.enabled": delta})
    sim.run(out=folder, force=True)
    return pd.read_csv(folder / "gauges.csv")


def noise(table: pd.DataFrame, gauge: str) -> tuple[float, float, float]:
    """(RMS of the signal minus its 11-sample moving average, min, max) after t = 0.3 s, / rho0 g H."""
    p = table[f"{gauge}.pressure"]
    after = (table["time"] > 0.3) & p.notna()
    smooth = p.rolling(11, center=True).mean()
    rms = float(np.sqrt(np.nanmean((p[after] - smooth[after]) ** 2)))
    return rms / RHO_G_H, float(p[after].min()) / RHO_G_H, float(p[after].max()) / RHO_G_H


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/dam-gauges"))
    ap.add_argument("--docs", type=Path, default=None)
    args = ap.parse_args()
    tables = {delta: run(args.out, delta) for delta in (False, True)}
    for delta, table in tables.items():
        for g in GAUGES:
            rms, lo, hi = noise(table, g)
            print(f"delta-SPH {'on ' if delta else 'off'} {g}: noise {rms:.3f} rho0 g H RMS, range [{lo:.2f}, {hi:.2f}] rho0 g H")
    if args.docs is None:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(GAUGES), 1, figsize=(7, 5.5), sharex=True)
    scale = np.sqrt(9.81 / 0.292)
    for ax, g in zip(axes, GAUGES):
        for delta, table in tables.items():
            label = "delta-SPH, delta = 0.1 (default)" if delta else "no density diffusion"
            ax.plot(table["time"] * scale, table[f"{g}.pressure"] / RHO_G_H, lw=0.8, label=label, alpha=1.0 if delta else 0.6)
        ax.set_ylabel(f"{g}: p / (rho0 g H)")
        ax.set_ylim(-3, 5)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("t sqrt(g/H)")
    fig.suptitle("dam-break-2d (40 across), far-wall gauges every 1 ms")
    fig.tight_layout()
    path = args.docs / "setup" / "dam-break-wall-pressure.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
