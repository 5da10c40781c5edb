"""`footfall curves RUN_DIR ...`: training curves from `progress.jsonl`, against samples and wall-clock.

A dotted vertical line in a run's colour marks the first walking-bar check it passed
(`footfall train --check-every`)."""

from __future__ import annotations

import statistics
from pathlib import Path

from footfall.errors import UsageError
from footfall.evaluation.walking_bar import BAR_FOOTSTEP_ERROR_M, BAR_STAND_DRIFT_M, BAR_VELOCITY_MAE_MPS
from footfall.io import read_jsonl, save_figure_atomic


PANELS = (
    ("mean_reward", "mean episode reward"),
    ("mean_episode_length_s", "mean episode length [s]"),
    ("metrics/velocity_error_mps", "velocity error [m/s]"),
    ("metrics/footstep_error_m", "footstep error [m]"),
    ("bar/velocity_mae_mps", "walking bar: v MAE at 0.5 m/s [m/s]"),
    ("bar/footstep_error_m", "walking bar: footstep error [m]"),
    ("bar/stand_drift_m", "walking bar: drift in place [m]"),
)
# Each walking-bar criterion's limit (LS), drawn as a grey line on its panel.
_BAR_LIMITS = {"bar/velocity_mae_mps": BAR_VELOCITY_MAE_MPS["ls"], "bar/footstep_error_m": BAR_FOOTSTEP_ERROR_M,
               "bar/stand_drift_m": BAR_STAND_DRIFT_M}


def read_progress(run_dir: str | Path) -> list[dict]:
    """A run's progress rows. A run fine-tuned from another (`--init-from`) is shifted by its
    parents' samples and wall-clock time, so that curves show each policy's whole training cost."""
    path = Path(run_dir) / "progress.jsonl"
    if not path.is_file():
        raise UsageError(f"no progress.jsonl in {run_dir}")
    rows = [r for r in read_jsonl(path) if {"iteration", "samples", "wall_clock_s"} <= r.keys()]
    if not rows:
        raise UsageError(f"{path} holds no progress rows")
    ckpt = Path(run_dir) / "checkpoint.pt"
    if ckpt.is_file():
        from footfall.controller.policy import read_checkpoint, training_cost

        parent = read_checkpoint(ckpt)["meta"].get("init_from")
        if parent:
            cost = training_cost(parent)
            for r in rows:
                r["samples"] += cost["samples"]
                r["wall_clock_s"] += cost["wall_clock_s"]
    return rows


def first_bar_pass(rows: list[dict]) -> dict | None:
    """The progress row of the first walking-bar check passed, or None."""
    return next((r for r in rows if r.get("bar/passed") == 1.0), None)


def plot_curves(runs: dict[str, list[dict]], out: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(PANELS), figsize=(3.3 * len(PANELS), 6.5), constrained_layout=True)
    for label, rows in runs.items():
        samples = [r["samples"] / 1e6 for r in rows]
        minutes = [r["wall_clock_s"] / 60 for r in rows]
        bar = first_bar_pass(rows)
        for col, (key, title) in enumerate(PANELS):
            checked = [i for i, r in enumerate(rows) if key in r] if key.startswith("bar/") else range(len(rows))
            values = [rows[i].get(key, float("nan")) for i in checked]
            style = {"marker": ".", "ms": 3} if key.startswith("bar/") else {}
            line, = axes[0, col].plot([samples[i] for i in checked], values, label=label, lw=1, **style)
            axes[1, col].plot([minutes[i] for i in checked], values, label=label, lw=1, **style)
            if key in _BAR_LIMITS:
                for ax in axes[:, col]:
                    ax.axhline(_BAR_LIMITS[key], color="0.6", lw=0.8)
            if bar is not None:
                bar_label = f"{label}: walking bar at {bar['wall_clock_s'] / 60:.1f} min" if col == 0 else None
                axes[0, col].axvline(bar["samples"] / 1e6, color=line.get_color(), ls=":", label=bar_label)
                axes[1, col].axvline(bar["wall_clock_s"] / 60, color=line.get_color(), ls=":")
            axes[0, col].set_title(title)
            axes[0, col].set_xlabel("samples [M]")
            axes[1, col].set_xlabel("wall-clock [min]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    out = Path(out)
    save_figure_atomic(fig, out, dpi=110)
    plt.close(fig)
    return out


def time_to_walk_table(runs: dict[str, list[dict]]) -> str:
    """Per run: the first walking-bar pass (iteration, samples, training minutes) or how far it got
    without one; then the median over the runs that passed."""
    lines = [f"{'run':<28} {'walking bar':>12} {'iteration':>9} {'samples [M]':>11} {'training [min]':>14}"]
    passed = []
    for label, rows in runs.items():
        bar = first_bar_pass(rows)
        r = bar or rows[-1]
        checked = any("bar/passed" in row for row in rows)
        verdict = "passed" if bar else ("not yet" if checked else "not checked")
        lines.append(f"{label:<28} {verdict:>12} {r['iteration']:>9d} {r['samples'] / 1e6:>11.2f} "
                     f"{r['wall_clock_s'] / 60:>14.1f}")
        if bar:
            passed.append(bar)
    if passed:
        med = lambda key: statistics.median(b[key] for b in passed)  # noqa: E731
        lines.append(f"median of the {len(passed)} run(s) that passed: {med('samples') / 1e6:.2f} M samples, "
                     f"{med('wall_clock_s') / 60:.1f} training minutes")
    return "\n".join(lines)
