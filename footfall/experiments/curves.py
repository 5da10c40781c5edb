"""`footfall curves RUN_DIR ...`: training curves from `progress.jsonl`, against samples and wall-clock."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

PANELS = (
    ("mean_reward", "mean episode reward"),
    ("mean_episode_length_s", "mean episode length [s]"),
    ("metrics/velocity_error_mps", "velocity error [m/s]"),
    ("metrics/footstep_error_m", "footstep error [m]"),
)


def read_progress(run_dir: str | Path) -> list[dict]:
    """A run's progress rows. A run fine-tuned from another (`--init-from`) is shifted by its
    parents' samples and wall-clock time, so that curves show each policy's whole training cost."""
    path = Path(run_dir) / "progress.jsonl"
    if not path.is_file():
        raise FileNotFoundError(f"no progress.jsonl in {run_dir}")
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    ckpt = Path(run_dir) / "checkpoint.pt"
    if ckpt.is_file():
        import torch

        from footfall.controller.policy import training_cost

        parent = torch.load(ckpt, map_location="cpu", weights_only=False).get("meta", {}).get("init_from")
        if parent:
            cost = training_cost(parent)
            for r in rows:
                r["samples"] += cost["samples"]
                r["wall_clock_s"] += cost["wall_clock_s"]
    return rows


def plot_curves(runs: dict[str, list[dict]], out: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(PANELS), figsize=(4 * len(PANELS), 6.5), constrained_layout=True)
    for label, rows in runs.items():
        samples = [r["samples"] / 1e6 for r in rows]
        minutes = [r["wall_clock_s"] / 60 for r in rows]
        for col, (key, title) in enumerate(PANELS):
            values = [r.get(key, float("nan")) for r in rows]
            axes[0, col].plot(samples, values, label=label, lw=1)
            axes[1, col].plot(minutes, values, label=label, lw=1)
            axes[0, col].set_title(title)
            axes[0, col].set_xlabel("samples [M]")
            axes[1, col].set_xlabel("wall-clock [min]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 0].legend()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _main(args: argparse.Namespace) -> int:
    from footfall.cli import UsageError

    try:
        runs = {Path(d).name: read_progress(d) for d in args.run_dirs}
    except FileNotFoundError as err:
        raise UsageError(str(err)) from None
    print(f"wrote {plot_curves(runs, args.out)}")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("curves", help="plot training curves of one or more runs",
                       description="Mean reward, episode length, velocity and footstep errors against samples "
                                   "and wall-clock time, from each run's progress.jsonl.")
    p.add_argument("run_dirs", nargs="+", help="run directories written by `footfall train`")
    p.add_argument("--out", default="training_curves.png", help="PNG to write (default: training_curves.png)")
    p.set_defaults(func=_main)
