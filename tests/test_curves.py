"""`footfall curves`: each run's own planner's walking-bar limit, an x axis in samples or in
minutes at a benched rate (never a run's own clock), and a one-line caption."""

import json
import shutil
from pathlib import Path

import pytest

from footfall.evaluation.walking_bar import BAR_VELOCITY_MAE_MPS
from footfall.training.curves import caption, draw_curves, read_run

CHECKPOINTS = Path(__file__).parent.parent / "checkpoints"
VELOCITY_PANEL = 4  # PANELS' "bar/velocity_mae_mps"


def _run(tmp_path, name, checkpoint):
    """A run folder: a committed checkpoint and four progress rows, the bar checked at 2 and 4;
    its clock runs at 1000 samples/s, nothing like a benched rate."""
    run = tmp_path / name
    run.mkdir()
    shutil.copyfile(CHECKPOINTS / checkpoint / "checkpoint.pt", run / "checkpoint.pt")
    rows = [{"iteration": k, "samples": 1e6 * k, "wall_clock_s": 1000.0 * k, "mean_reward": k} for k in (1, 2, 3, 4)]
    rows[1].update({"bar/velocity_mae_mps": 0.2, "bar/passed": 0.0})
    rows[3].update({"bar/velocity_mae_mps": 0.08, "bar/passed": 1.0})
    (run / "progress.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    return read_run(run)


def _limits(fig):
    ax = fig.axes[VELOCITY_PANEL]
    return sorted(line.get_ydata()[0] for line in ax.get_lines() if line.get_label().startswith("bar limit"))


def test_the_lipm_figure_draws_lipms_bar_limit_and_not_lss(tmp_path):
    lipm = _run(tmp_path, "lipm_s0", "lipm")
    assert lipm.planner == "lipm" and lipm.limits["bar/velocity_mae_mps"] == pytest.approx(0.10)
    assert _limits(draw_curves({"lipm_s0": lipm})) == [pytest.approx(BAR_VELOCITY_MAE_MPS["lipm"])]
    ls = _run(tmp_path, "ls_s0", "ls")
    assert _limits(draw_curves({"ls_s0": ls, "lipm_s0": lipm})) == [pytest.approx(0.05), pytest.approx(0.10)]
    text = caption({"lipm_s0": lipm})
    assert "\n" not in text and "velocity MAE LIPM 0.1 m/s" in text and "samples [M]" in text


def test_another_robots_limits_are_its_scaled_ones_to_three_figures(tmp_path, berkeley):
    ls = _run(tmp_path, "bh_ls", "berkeley_humanoid/ls_seed_1")
    scaled = BAR_VELOCITY_MAE_MPS["ls"] * berkeley.scale.speed_ratio
    assert _limits(draw_curves({"bh_ls": ls})) == [pytest.approx(scaled)]
    assert f"velocity MAE LS {scaled:.3g} m/s" in caption({"bh_ls": ls}) and f"{scaled:.3g}" == "0.0521"


def test_the_x_axis_is_samples_or_minutes_at_the_benched_rate(tmp_path):
    lipm = _run(tmp_path, "lipm_s0", "lipm")
    fig = draw_curves({"lipm_s0": lipm}, samples_per_s=8100.0)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "minutes at 8100 samples/s"
    reward = next(line for line in ax.get_lines() if line.get_label() == "lipm_s0")
    assert list(reward.get_xdata()) == pytest.approx([1e6 * k / 8100 / 60 for k in (1, 2, 3, 4)])
    bar = next(line for line in ax.get_lines() if line.get_label().startswith("lipm_s0: walking bar at"))
    assert bar.get_label() == f"lipm_s0: walking bar at {4e6 / 8100 / 60:.1f} min"
    assert draw_curves({"lipm_s0": lipm}).axes[0].get_xlabel() == "samples [M]"
