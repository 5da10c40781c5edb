"""study.png: every ranked row of a study, one dot per seed and the estimate with its interval, per
configuration."""

from __future__ import annotations

from pathlib import Path

from footfall.experiments.section import COUNT
from footfall.experiments.study.comparison import sections
from footfall.experiments.study.config import StudyConfig
from footfall.io import save_figure_atomic


def plot(cfg: StudyConfig, data: dict, path: Path) -> Path:
    """Every ranked row: one dot per seed, the estimate and its interval, per configuration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(row, sec.per_config) for sec in sections(cfg, data) for row in sec.rows if row.better]
    cols = 4
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.4 * rows), constrained_layout=True, squeeze=False)
    for ax, (row, per_config) in zip(axes.flat, panels):
        for k, (name, summaries) in enumerate(per_config.items()):
            values = [v for v in (row.on_scale(s) for s in summaries) if v is not None]
            ax.plot([k] * len(values), values, "o", alpha=0.5, color=f"C{k}")
            if len(values) < len(summaries):  # seeds without a value: never passed the bar, or not evaluated
                ax.annotate(f"{len(values)}/{len(summaries)}", (k, 0.02), xycoords=("data", "axes fraction"),
                            ha="center", fontsize=7, color=f"C{k}")
            interval = row.interval(summaries)
            if interval is not None:
                est = interval.estimate
                ax.errorbar(k + 0.15, est, yerr=[[est - interval.low], [interval.high - est]], fmt="s",
                            color=f"C{k}", capsize=3)
        ax.set_xticks(range(len(per_config)), list(per_config), fontsize=7, rotation=20)
        ax.set_title(row.metric + (" (rate of the trials)" if row.domain == COUNT else ""), fontsize=8)
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    save_figure_atomic(fig, path, dpi=100)
    plt.close(fig)
    return path
