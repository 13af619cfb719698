"""The duty study's figures: the winding temperature against time, the energy per cycle."""

from __future__ import annotations

import csv
from pathlib import Path


def write_figures(out: Path, result: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_dir = out / "figures"
    fig_dir.mkdir(exist_ok=True)
    curve = out / "temperatures.csv"
    if result.get("heating") and curve.is_file():
        with curve.open() as f:
            rows = list(csv.DictReader(f))
        t = [float(r["time_s"]) / 60.0 for r in rows]
        fig, ax = plt.subplots(figsize=(7, 4))
        for key, label in (("winding_K", "winding"), ("magnet_K", "magnet (rotor)"), ("housing_K", "housing")):
            ax.plot(t, [float(r[key]) - 273.15 for r in rows], label=label)
        up = result["heating"]["updates"]
        ax.plot([u["time"] / 60.0 for u in up], [u["temperature.winding"] - 273.15 for u in up], "k.",
                label="full-model cycle runs")
        ax.set_xlabel("time [min]")
        ax.set_ylabel("temperature [°C]")
        ax.set_title(f"{result['name']}: cycle-averaged heating")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(fig_dir / "winding_temperature.png", dpi=120)
        plt.close(fig)
    rows = result.get("energy") or []
    if rows:
        parts = ("mechanical", "copper", "iron", "inverter", "friction", "damping")
        fig, ax = plt.subplots(figsize=(8, 4))
        x = range(len(rows))
        bottom_pos = [0.0] * len(rows)
        bottom_neg = [0.0] * len(rows)
        for part in parts:
            vals = [r["energy"][part] for r in rows]
            bottoms = [bp if v >= 0 else bn for v, bp, bn in zip(vals, bottom_pos, bottom_neg)]
            ax.bar(x, vals, bottom=bottoms, label=part)
            bottom_pos = [bp + max(v, 0.0) for v, bp in zip(vals, bottom_pos)]
            bottom_neg = [bn + min(v, 0.0) for v, bn in zip(vals, bottom_neg)]
        ax.plot(list(x), [r["energy"]["electrical"] for r in rows], "kD", label="electrical input")
        ax.set_xticks(list(x), [r["scenario"] for r in rows], rotation=20)
        ax.set_ylabel("energy per cycle [J]")
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(fig_dir / "energy_per_cycle.png", dpi=120)
        plt.close(fig)
