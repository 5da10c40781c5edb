"""Bad input gives one line on stderr and a non-zero exit, and damages nothing."""

import pytest

from footfall.cli import main
from footfall.task.config import TaskConfig
from footfall.training.ppo_config import PPOConfig
from footfall.training.train import CHECKPOINT, Trainer


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    run = tmp_path_factory.mktemp("cli_run")
    Trainer(TaskConfig(num_envs=4, num_threads=1), PPOConfig(num_steps_per_env=4, num_mini_batches=1,
                                                            num_learning_epochs=1), run).learn(1, log=lambda _: None)
    return run


def _fails_with_one_line(capsys, argv, expected: str):
    with pytest.raises(SystemExit) as exc:
        code = main(argv)
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert expected in err[0]
    assert "Traceback" not in err[0]


@pytest.mark.parametrize("argv, expected", [
    (["fly"], "invalid choice"),
    (["train", "--planner", "zmp"], "invalid choice"),
    (["train", "--num-envs", "0"], "--num-envs must be positive"),
    (["train", "--num-envs", "-3"], "--num-envs must be positive"),
    (["train", "--controller.ranges.step-duration-s", "0.4", "0.2"], "step duration range"),
    (["train", "--controller.ranges.vx-mps", "-0.2", "5"], "vx range"),
    (["train", "--iterations", "0"], "--iterations must be positive"),
    (["train", "--ls-regulator", "maybe"], "expected true or false"),
    (["check", "/nonexistent/policy.pt"], "checkpoint not found"),
    (["check", "x.pt", "--seconds", "-1"], "--seconds"),
    (["bench", "--num-envs", "0"], "must be positive"),
    (["bench", "--num-envs", "7", "--procs", "2"], "split evenly"),
    (["train", "--check-every", "-1"], "--check-every"),
    (["train", "--check-every", "0", "--until-bar"], "--until-bar needs --check-every"),
    (["train", "--procs", "0"], "--procs"),
    (["train", "--num-envs", "7", "--procs", "2"], "does not split evenly"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, expected):
    _fails_with_one_line(capsys, argv, expected)


def test_corrupt_checkpoint_is_refused_and_left_alone(capsys, tmp_path):
    bad = tmp_path / "corrupt.pt"
    bad.write_bytes(b"PK\x03\x04 truncated")
    _fails_with_one_line(capsys, ["check", str(bad)], "cannot read checkpoint")
    assert bad.read_bytes() == b"PK\x03\x04 truncated"


def test_existing_run_is_not_overwritten_and_planner_mismatch_is_refused(capsys, run_dir):
    before = (run_dir / CHECKPOINT).read_bytes()
    _fails_with_one_line(capsys, ["train", "--run-dir", str(run_dir), "--num-envs", "4"], "--resume")
    _fails_with_one_line(capsys, ["train", "--run-dir", str(run_dir), "--resume", "--planner", "lipm",
                                  "--num-envs", "4"], "planner 'ls'")
    assert (run_dir / CHECKPOINT).read_bytes() == before


def test_check_prints_a_table_and_json(capsys, run_dir, tmp_path):
    out = tmp_path / "check.json"
    assert main(["check", str(run_dir / CHECKPOINT), "--seconds", "1", "--settle", "0.2", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "vx0.5_T0.40" in text and "step err" in text
    import json
    report = json.loads(out.read_text())
    assert len(report["results"]) == 10 and report["planner"] == "ls"


def test_every_config_field_is_a_flag(capsys):
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    help_text = capsys.readouterr().out
    for flag in ("--ppo.learning-rate", "--rewards.contact-schedule", "--randomization.friction",
                 "--physics.timestep-s", "--controller.ranges.step-duration-s", "--ls-regulator"):
        assert flag in help_text


def test_play_writes_a_gif_in_pybullet(capsys, run_dir, tmp_path):
    gif = tmp_path / "walk.gif"
    assert main(["play", "--policy", str(run_dir / CHECKPOINT), "--sim", "pybullet", "--seconds", "0.4",
                 "--fps", "10", "--gif", str(gif)]) == 0
    from PIL import Image
    with Image.open(gif) as im:
        assert im.n_frames == 4 and im.size == (480, 360)
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("argv, expected", [
    (["play", "--sim", "gazebo"], "invalid choice"),
    (["play", "--policy", "/no/such.pt"], "checkpoint not found"),
])
def test_play_bad_input(capsys, argv, expected):
    _fails_with_one_line(capsys, argv, expected)


def test_a_shipped_policy_missing_from_the_checkout_is_one_line(capsys, tmp_path, monkeypatch):
    import footfall.policies
    monkeypatch.setattr(footfall.policies, "_DIR", tmp_path)  # a checkout without policy files
    _fails_with_one_line(capsys, ["play", "--policy", "lipm"], "no shipped 'lipm' policy")
    _fails_with_one_line(capsys, ["check", "ls"], "no shipped 'ls' policy")


def test_play_refuses_a_command_outside_the_trained_range(capsys, run_dir):
    _fails_with_one_line(capsys, ["play", "--policy", str(run_dir / CHECKPOINT), "--vx", "1.5"],
                         "outside the trained range")
    _fails_with_one_line(capsys, ["play", "--policy", str(run_dir / CHECKPOINT), "--step-duration", "0.6"],
                         "outside the trained range")


def test_curves_plots_a_run(run_dir, tmp_path):
    out = tmp_path / "curves.png"
    assert main(["curves", str(run_dir), "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000


def test_sigterm_saves_a_checkpoint_like_ctrl_c(tmp_path):
    import subprocess
    import sys

    from footfall.controller.policy import read_checkpoint

    run = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "footfall.cli", "train", "--num-envs", "4", "--num-threads", "1",
                             "--iterations", "1000", "--run-dir", str(run), "--ppo.num-steps-per-env", "4",
                             "--ppo.save-interval", "1000"], stdout=subprocess.PIPE, text=True)
    for line in proc.stdout:
        if line.startswith("it "):
            break
    proc.terminate()
    out = proc.communicate(timeout=60)[0]
    assert proc.returncode == 130
    assert "interrupted: saved" in out
    assert read_checkpoint(run / "checkpoint.pt")["meta"]["iterations"] >= 1
