"""`footfall eval turn`: the yaw-rate measurement on hand-made yaw traces, the summary, bad protocols
in one line, yaw rates beyond the trained range only where the experiment says so, and a tiny run."""

import json
import math

import numpy as np
import pytest
import torch

from footfall.cli import main
from footfall.controller.policy import load_policy
from footfall.errors import CommandError
from footfall.evaluation.rollout import check_commands
from footfall.evaluation.trials import RunSpec, Trial, check_trial_commands
from footfall.experiments import protocol_for, turn
from footfall.experiments.run import run_experiment
from footfall.policies import resolve
from footfall.robot.spec import load_robot

BRUCE = load_robot("bruce")
DT = 0.02


def _wrapped(yaw):
    return (np.asarray(yaw) + math.pi) % (2 * math.pi) - math.pi


@pytest.mark.parametrize("omega", [1.3, -0.8, 0.0])
def test_the_mean_yaw_rate_unwraps_the_yaw_across_pi(omega):
    t = np.arange(301) * DT  # 6 s: 1.3 rad/s from 3 rad crosses +pi, -0.8 rad/s from -3 rad crosses -pi
    start = 3.0 if omega > 0 else -3.0
    wobble = 0.05 * np.sin(2 * math.pi * t / 0.5)  # the gait's yaw sway, whole strides of 0.5 s
    yaw = _wrapped(start + omega * t + wobble)
    assert np.abs(np.diff(yaw)).max() > math.pi or omega == 0.0  # the trace does jump
    assert turn.mean_yaw_rate(yaw.tolist(), DT) == pytest.approx(omega, abs=1e-3)
    assert turn.mean_yaw_rate([0.1], DT) is None


def _result(omega_measured: float, fell: bool = False) -> dict:
    yaw = _wrapped(omega_measured * np.arange(250) * DT)
    return {"fell": fell, "fall_time_s": 1.0 if fell else None, "base_yaw_rad": yaw.tolist(), "dt_s": DT}


def test_the_summary_gives_each_yaw_rates_error_and_the_mean_as_a_fraction_of_the_range():
    cfg = protocol_for("turn", BRUCE, turn.Config(omegas_radps=(-1.0, 0.0, 1.0), speeds_mps=(0.0, 0.2)))
    results = {"-1": [_result(-0.5), _result(-0.9)], "0": [_result(0.1), _result(-0.1)],
               "1": [_result(0.0, fell=True), _result(0.7)]}
    trained = {"yaw_rate_radps": [0.0, 0.0]}
    s = turn.summarize(cfg, results, BRUCE, trained)
    rows = {(r["speed_mps"], r["omega_radps"]): r for r in s["per_omega"]}
    assert rows[0.0, -1.0]["measured_radps"] == pytest.approx(-0.5, abs=1e-6)
    assert rows[0.0, -1.0]["error_radps"] == pytest.approx(0.5, abs=1e-6)
    assert rows[0.0, 1.0]["fell"] and rows[0.0, 1.0]["measured_radps"] is None and rows[0.0, 1.0]["error_radps"] is None
    assert [rows[0.2, w]["trained"] for w in (-1.0, 0.0, 1.0)] == [False, True, False]
    by_speed = {r["speed_mps"]: r for r in s["per_speed"]}
    assert by_speed[0.0]["mean_error_radps"] == pytest.approx((0.5 + 0.1) / 2, abs=1e-6)
    assert by_speed[0.0]["falls"] == 1 and by_speed[0.0]["measured"] == 2 and by_speed[0.0]["trials"] == 3
    assert by_speed[0.2]["error_fraction_of_range"] == pytest.approx((0.1 + 0.1 + 0.3) / 3 / 2.0, abs=1e-6)
    assert s["mean_error_radps"] == pytest.approx((0.5 + 0.1 + 0.1 + 0.1 + 0.3) / 5, abs=1e-6)
    assert s["range_radps"] == 2.0 and s["falls"] == 1 and s["trained_yaw_rate_radps"] == [0.0, 0.0]
    assert turn.summarize(cfg, results, BRUCE)["per_omega"][0]["trained"] is None  # no ranges given


@pytest.mark.parametrize("flags, message", [
    (["--omegas-radps", "5"], "--omegas-radps 5.0: must be in [-4.0, 4.0]"),
    (["--omegas-radps", "0.5", "0.5"], "--omegas-radps: each value once"),
    (["--seconds", "0"], "--seconds 0.0: must be >= 0.1"),
    (["--speeds-mps", "1.5"], "v_x = 1.5 is outside the trained range [-0.3, 0.7]"),
    (["--beyond-trained-range", "false"], "yaw rate = -1.5 is outside the trained range [0, 0] (it was trained "
                                          "without turning)"),
    (["--policy", "lipm"], "yaw rate = -1.5: LIPM plans no turns; turning needs an LS policy"),
])
def test_bad_protocols_are_one_line_exit_2_and_write_nothing(flags, message, tmp_path, capsys):
    assert main(["eval", "turn", "--sim", "mujoco", "--out", str(tmp_path / "out"), *flags]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("footfall eval: error: ") and message in err, err
    assert not (tmp_path / "out").exists()


def test_a_yaw_rate_beyond_the_trained_range_runs_only_where_the_spec_says_so():
    policy = load_policy(resolve("ls"))
    trials = [Trial(0.2, 0.0, 0.25)]
    with pytest.raises(CommandError, match=r"yaw rate = 0.5 is outside the trained range \[0, 0\]"):
        check_trial_commands(policy, trials, RunSpec(1.0, yaw_rate_radps=0.5))
    check_trial_commands(policy, trials, RunSpec(1.0, yaw_rate_radps=0.5, untrained_yaw_rate=True))
    check_trial_commands(policy, trials, RunSpec(1.0, yaw_rate_radps=0.0))  # no turn: trained
    with pytest.raises(CommandError, match="yaw rate = 0.5 is outside"):  # play's and the rollout's check as before
        check_commands(policy, torch.zeros(1, 2), torch.tensor([0.25]), torch.tensor([0.5]))


def test_a_tiny_turn_in_mujoco_measures_each_yaw_rate_and_records_the_trained_range(tmp_path, one_thread):
    cfg = turn.Config(omegas_radps=(-0.5, 0.5), speeds_mps=(0.2,), seconds=1.0, settle_s=0.5)
    run_experiment("turn", "ls", "mujoco", cfg, tmp_path, show_progress=False)
    written = json.loads((tmp_path / "turn.json").read_text())
    s = written["summary"]
    assert written["trained_ranges"]["yaw_rate_radps"] == [0.0, 0.0] and s["trained_yaw_rate_radps"] == [0.0, 0.0]
    assert [(r["omega_radps"], r["trained"]) for r in s["per_omega"]] == [(-0.5, False), (0.5, False)]
    for r in s["per_omega"]:
        assert r["fell"] or (abs(r["measured_radps"]) < 4.0 and r["error_radps"] == pytest.approx(
            abs(r["measured_radps"] - r["omega_radps"]), abs=1e-5))
    assert len(written["results"]["0.5"][0]["base_yaw_rad"]) == 51  # 1 s at 50 Hz, from the end of settling
    assert s["range_radps"] == 1.0 and s["per_speed"][0]["trials"] == 2
    assert s["mean_error_radps"] is None or s["error_fraction_of_range"] == pytest.approx(s["mean_error_radps"])
    assert (tmp_path / "turn.png").stat().st_size > 10_000
    again = turn.summarize(protocol_for("turn", BRUCE, cfg), written["results"], BRUCE, written["trained_ranges"])
    assert json.loads(json.dumps(again)) == s  # the record is self-contained
