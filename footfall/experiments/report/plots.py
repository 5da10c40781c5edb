"""The report's figure across policies: success on rough ground per level (figure 7)."""

from __future__ import annotations

from pathlib import Path

from footfall.experiments.report.entries import SIMS
from footfall.io import save_figure_atomic


def plot_rough_comparison(runs: dict, path: Path) -> Path | None:
    """Figure 7: success per roughness level, LIPM beside LS, in both simulators."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    colors = {"LIPM": "tab:orange", "LS": "tab:blue", "LS trained on rough ground": "tab:green",
              "LS trained with pushes on rough ground": "tab:purple"}
    series = [(label, sim) for label in colors for sim in SIMS if (label, sim, "rough") in runs]
    if not series:
        return None
    levels = [r["amplitude_m"] for r in runs[(series[0][0], series[0][1], "rough")]["summary"]["per_level"]]
    fig, ax = plt.subplots(figsize=(7, 3.8), constrained_layout=True)
    width = 0.8 / len(series)
    for k, (label, sim) in enumerate(series):
        rates = [r["success_rate"] for r in runs[(label, sim, "rough")]["summary"]["per_level"]]
        ax.bar(np.arange(len(levels)) + (k - (len(series) - 1) / 2) * width, rates, width,
               color=colors[label], hatch="" if sim == "pybullet" else "//",
               edgecolor="white", label=f"{label} ({sim})")
    ax.set_xticks(range(len(levels)), [f"+-{100 * a:g}" for a in levels])
    ax.set(xlabel="roughness amplitude [cm]", ylabel="success rate", ylim=(0, 1.05), title="blind walking on rough ground")
    ax.legend(fontsize=8, ncol=2)
    save_figure_atomic(fig, path, dpi=110)
    plt.close(fig)
    return path
