"""`footfall eval goal`: the end pose against the goal, measured from the touchdowns."""

import math

import pytest

from footfall.cli import main
from footfall.experiments import goal
from footfall.robot.spec import load_robot

BRUCE = load_robot("bruce")


def test_the_end_pose_is_the_midpoint_and_mean_heading_of_each_foots_latest_touchdown():
    # foot 0 (right) lands twice, the left once; headings either side of pi average to pi, not 0
    touchdowns = [[0, 0.0, -0.1, 0.0, -0.1], [1, 1.0, 0.2, 1.0, 0.1], [0, 1.0, -0.2, 1.0, -0.1]]
    yaws = [[0.0, 0.0], [math.pi - 0.1, math.pi], [-math.pi + 0.3, math.pi]]
    mid, target, yaw, target_yaw = goal.final_pose(touchdowns, yaws)
    assert mid.tolist() == pytest.approx([1.0, 0.0])
    assert target.tolist() == pytest.approx([1.0, 0.0])
    assert abs(math.remainder(yaw - (math.pi + 0.1), 2 * math.pi)) < 1e-9
    assert abs(math.remainder(target_yaw - math.pi, 2 * math.pi)) < 1e-9
    assert goal.final_pose(touchdowns[:1], yaws[:1]) is None  # one foot has not landed


def test_the_summary_errors_are_against_the_goals_footholds_and_a_fall_has_none():
    cfg = goal.Config(goals_x_m=(1.0, 2.0), goals_y_m=(0.0, 0.0), goals_yaw_rad=(0.0, 0.0), step_duration_s=0.25)
    ok = {"fell": False, "fall_time_s": None, "touchdowns": [[0, 1.03, -0.07, 1.0, -0.07], [1, 1.03, 0.07, 1.0, 0.07]],
          "touchdown_yaw_rad": [[0.05, 0.0], [0.15, 0.0]]}
    fell = {"fell": True, "fall_time_s": 1.5, "touchdowns": [], "touchdown_yaw_rad": []}
    s = goal.summarize(cfg, {"(1, 0, 0)": [ok], "(2, 0, 0)": [fell]}, BRUCE)
    assert s["falls"] == 1 and s["goals"] == 2
    assert s["position_error_mean_m"] == pytest.approx(0.03)
    assert s["heading_error_mean_rad"] == pytest.approx(0.1)
    assert s["per_goal"][1]["position_error_m"] is None


def test_each_goals_plan_ends_with_the_feet_about_the_goal():
    cfg = goal.Config(goals_x_m=(1.5, -1.0), goals_y_m=(-0.5, 0.0), goals_yaw_rad=(0.5, math.pi), step_duration_s=0.25)
    for (x, y, yaw), (trials, spec) in zip(goal.goals(cfg), goal.trials(cfg, BRUCE).values()):
        a, b = spec.plan.footsteps[-2:]
        assert ((a.x_m + b.x_m) / 2, (a.y_m + b.y_m) / 2) == pytest.approx((x, y), abs=1e-3)
        assert a.yaw_rad == b.yaw_rad and abs(math.remainder(a.yaw_rad - yaw, 2 * math.pi)) < 1e-3
        assert spec.seconds == pytest.approx(spec.plan.duration_s + cfg.stop_s)


def test_goals_of_unequal_lengths_are_one_line_and_exit_2(tmp_path, capsys, no_simulator):
    assert main(["eval", "goal", "--policy", "ls", "--goals-x-m", "1", "2", "--goals-y-m", "0", "--goals-yaw-rad", "0",
                 "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "one value per goal" in err[0]
    assert not (tmp_path / "out").exists()
