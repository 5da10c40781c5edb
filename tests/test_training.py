"""Training smoke test, checkpoints, resume and the policy loader's guards."""

import dataclasses
import json
import math
import os
import signal

import pytest
import torch

from footfall.controller.observations import obs_dim
from footfall.controller.policy import load_policy, read_checkpoint
from footfall.errors import PolicyError
from footfall.task.config import TaskConfig
from footfall.training.ppo_config import PPOConfig
from footfall.training.train import CHECKPOINT, Trainer
from footfall.robot.spec import load_robot

from conftest import bruce_ls

BRUCE = load_robot("bruce")

TINY = PPOConfig(num_steps_per_env=8, num_mini_batches=2, num_learning_epochs=2, save_interval=1)


def _task(planner="ls"):
    return TaskConfig(planner=planner, num_envs=8, num_threads=1)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    run = tmp_path_factory.mktemp("run")
    trainer = Trainer(_task(), TINY, run, command="pytest")
    lines = []
    last = trainer.learn(3, log=lines.append)
    return run, trainer, last, lines


def test_smoke_training_has_finite_losses_and_a_progress_line(trained):
    run, trainer, last, lines = trained
    assert last["iteration"] == 3 and last["samples"] == 3 * 8 * 8
    losses = {k: v for k, v in last.items() if k.startswith("loss/")}
    assert losses and all(math.isfinite(v) for v in losses.values())
    assert len(lines) == 3 and "samples/s" in lines[-1] and "ETA" in lines[-1]
    assert (run / "progress.jsonl").read_text().count("\n") == 3
    assert any((run / "tb").iterdir())


def test_checkpoint_reloads_to_the_same_actions(trained):
    run, trainer, _, _ = trained
    obs = torch.randn(16, obs_dim(BRUCE.num_joints))
    trainer.alg.eval_mode()
    with torch.no_grad():
        expected = trainer.alg.get_policy()(trainer.env.get_observations().__class__(
            {"policy": obs}, batch_size=[16]))
    policy = load_policy(run / CHECKPOINT)
    torch.testing.assert_close(policy.act(obs), expected)
    meta = policy.meta
    assert meta["task"]["planner"] == "ls" and meta["iterations"] == 3 and meta["command"] == "pytest"
    assert meta["task"]["controller"]["control_dt_s"] == pytest.approx(0.02)
    assert len(meta["task"]["physics"]["kp_nm_per_rad"]) == 10
    # every setting once: the task's, none copied beside it
    assert not {"planner", "planner_config", "command_ranges", "physics", "control_dt_s"} & set(meta)


def test_resume_continues_the_iteration_count(trained):
    run, _, _, _ = trained
    again = Trainer(_task(), TINY, run, resume=True, command="pytest resume")
    last = again.learn(1, log=lambda _: None)
    assert last["iteration"] == 4 and read_checkpoint(run / CHECKPOINT)["meta"]["iterations"] == 4


def test_a_resumed_run_goes_on_at_the_levels_its_curricula_reached(tmp_path):
    """Terrain lanes and push levels are per robot and live in the checkpoint: a resume that
    started every robot at level 0 again would retrain the easy levels (as runs did before)."""
    from footfall.task.config import PushCurriculum, TerrainCurriculum

    task = TaskConfig(num_envs=4, num_threads=1, terrain=TerrainCurriculum(levels=3),
                      push_curriculum=PushCurriculum(levels=4))
    first = Trainer(task, TINY, tmp_path, command="pytest")
    first.env.terrain_level[:] = torch.tensor([0, 1, 2, 2])
    first.env.push_level[:] = torch.tensor([3, 0, 1, 2])
    first.save()
    again = Trainer(task, TINY, tmp_path, resume=True, command="pytest resume")
    assert again.env.terrain_level.tolist() == [0, 1, 2, 2] and again.env.push_level.tolist() == [3, 0, 1, 2]
    start_y = again.env.sim.state().base_pos[:, 1]  # each robot reset onto its own lane's start pad
    assert start_y[2] - start_y[0] == pytest.approx(2 * again.env.cfg.terrain.lane_width_m, abs=0.05)


def test_a_new_run_refuses_to_overwrite_and_resume_refuses_the_other_planner(trained):
    run, _, _, _ = trained
    before = (run / CHECKPOINT).read_bytes()
    with pytest.raises(PolicyError, match="--resume"):
        Trainer(_task(), TINY, run)
    with pytest.raises(PolicyError, match="planner"):
        Trainer(_task("lipm"), TINY, run, resume=True)
    regulated = TaskConfig(planner="ls", num_envs=8, num_threads=1, planners={"ls": bruce_ls(regulator=True)})
    with pytest.raises(PolicyError, match="task.ls.regulator"):
        Trainer(regulated, TINY, run, resume=True)
    assert (run / CHECKPOINT).read_bytes() == before


def test_loader_rejects_missing_corrupt_and_foreign_files(tmp_path, trained):
    with pytest.raises(PolicyError, match="not found"):
        load_policy(tmp_path / "nope.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"\x00garbage")
    with pytest.raises(PolicyError, match="cannot read"):
        load_policy(bad)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": 1}, foreign)
    with pytest.raises(PolicyError, match="not a footfall checkpoint"):
        load_policy(foreign)
    run = trained[0]
    ckpt = torch.load(run / CHECKPOINT, weights_only=False)
    ckpt["meta"]["obs_layout"] = "footfall-obs-v0:other"
    other = tmp_path / "other_layout.pt"
    torch.save(ckpt, other)
    with pytest.raises(PolicyError, match="observation layout"):
        load_policy(other)


def test_ctrl_c_saves_a_checkpoint_before_leaving(tmp_path):
    trainer = Trainer(_task(), TINY, tmp_path / "run")
    calls = []

    def interrupt_on_second(line):
        calls.append(line)
        if len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        trainer.learn(10, log=interrupt_on_second)
    assert read_checkpoint(tmp_path / "run" / CHECKPOINT)["meta"]["iterations"] == 2


def test_a_kill_during_the_bookkeeping_is_delivered_after_it(tmp_path):
    """A SIGTERM that lands while an iteration's row, TensorBoard scalars and checkpoint are written
    waits for them (raised inside TensorBoard's queue lock it made the writer's close hang)."""
    from footfall.commands.stopping import _interrupt

    trainer = Trainer(_task(), TINY, tmp_path / "run")
    sent = []

    def terminate_once(line):
        if not sent:
            sent.append(line)
            os.kill(os.getpid(), signal.SIGTERM)

    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        with pytest.raises(KeyboardInterrupt):
            trainer.learn(10, log=terminate_once)
    finally:
        signal.signal(signal.SIGTERM, previous)
    rows = (tmp_path / "run" / "progress.jsonl").read_text().splitlines()
    assert [json.loads(r)["iteration"] for r in rows] == [1]
    assert read_checkpoint(tmp_path / "run" / CHECKPOINT)["meta"]["iterations"] == 1


def test_a_save_removes_the_temporary_files_of_killed_saves(trained):
    run, trainer = trained[0], trained[1]
    stale = run / f".{CHECKPOINT}.k1ll3d.tmp"
    stale.write_bytes(b"half a checkpoint")
    trainer.save()
    assert not stale.exists() and not list(run.glob(".*.tmp"))
    read_checkpoint(run / CHECKPOINT)


def test_walking_bar_verdicts_on_a_hand_made_report():
    from footfall.evaluation.walking_bar import COMMANDS, bar_commands, walking_bar
    from footfall.robot.scaling import Scale

    def row(command, **kw):
        name, vx, vy, step_duration_s = command
        base = {"command": name, "vx_mps": vx, "vy_mps": vy, "step_duration_s": step_duration_s, "fell": False,
                "fall_time_s": None, "step_vx_mae_mps": 0.01, "footstep_error_mean_m": 0.01, "drift_m": 0.05}
        return {**base, **kw}

    good = {"planner": "ls", "results": [row(c) for c in COMMANDS]}
    assert all(c["passed"] for c in walking_bar(good))
    bad = {"planner": "ls", "results": [row(c) for c in COMMANDS]}
    bad["results"][2] = row(COMMANDS[2], step_vx_mae_mps=0.07)  # fine for LIPM (0.10), not for LS (0.05)
    bad["results"][3] = row(COMMANDS[3], footstep_error_mean_m=0.021)
    failed = {c["criterion"] for c in walking_bar(bad) if not c["passed"]}
    assert failed == {"step velocity MAE at 0.5 m/s, T_d 0.25 s [m/s]", "footstep error at 0.6 m/s [m]"}
    bad["planner"] = "lipm"
    assert {c["criterion"] for c in walking_bar(bad) if not c["passed"]} == {"footstep error at 0.6 m/s [m]"}
    # Legs 1.21x BRUCE's: the speeds are 1.1x, and the criteria name the commands the robot walked.
    scaled = {"planner": "ls", "leg_length_ratio": 1.21, "results": [row(c) for c in bar_commands(Scale(1.21))]}
    assert {c["criterion"] for c in walking_bar(scaled)} >= {"step velocity MAE at 0.55 m/s, T_d 0.275 s [m/s]",
                                                            "footstep error at 0.66 m/s [m]"}


def _progress_row(**changes):
    """A progress row as `Trainer.learn` writes it, made by hand."""
    row = {"iteration": 1, "samples": 64, "wall_clock_s": 2.0, "samples_per_s": 3200.0, "mean_reward": 1.5,
           "mean_episode_length_s": 4.25, "metrics/velocity_error_mps": 0.2, "metrics/footstep_error_m": 0.03,
           "metrics/falls": 2.0}
    return {**row, **changes}


def _progress_line(row):
    from types import SimpleNamespace
    return Trainer._progress_line(SimpleNamespace(_first_iteration=0, _first_wall=0.0), row, 10)


def test_the_progress_line_prints_a_dash_and_why_where_no_episode_has_ended():
    line = _progress_line(_progress_row())
    assert "reward    1.50 | ep len  4.25 s | vel err 0.200 m/s | step err 0.030 m | falls 2 |" in line
    nothing = _progress_row(mean_reward=float("nan"), mean_episode_length_s=float("nan"))
    del nothing["metrics/footstep_error_m"]  # no touchdown in the iteration: the env logs none
    line = _progress_line(nothing)
    assert "nan" not in line
    assert "reward - (no episode ended yet) | ep len - | " in line and line.count("no episode ended yet") == 1
    assert "step err - (no touchdown this iteration) |" in line
    assert math.isnan(nothing["mean_reward"])  # printing only: the row keeps its nan


def test_the_walking_bar_line_prints_a_dash_and_why_where_no_step_was_measured():
    from footfall.evaluation.walking_bar import COMMANDS, bar_figures, walking_bar

    def row(name, vx, vy, t_d, **kw):
        return {"command": name, "vx_mps": vx, "vy_mps": vy, "step_duration_s": t_d, "fell": False,
                "fall_time_s": None, "step_vx_mae_mps": 0.01, "footstep_error_mean_m": 0.01, "drift_m": 0.05, **kw}

    results = [row(*c) for c in COMMANDS]
    measured = _progress_row(**bar_figures(walking_bar({"planner": "ls", "results": results})), check_s=12.0)
    assert "walking bar: PASSED | falls 0/10 | vel MAE 0.010 m/s | step err 0.010 m | drift 0.05 m | check 12 s" \
        in _progress_line(measured)
    # vx0.6 fell before its first touchdown: no footstep error (walking_bar.bar_figures: nan)
    results[3] = row(*COMMANDS[3], fell=True, fall_time_s=0.5, footstep_error_mean_m=None)
    figures = bar_figures(walking_bar({"planner": "ls", "results": results}))
    assert math.isnan(figures["bar/footstep_error_m"])
    line = _progress_line(_progress_row(**figures, check_s=12.0))
    assert "nan" not in line
    assert "walking bar: not passed | falls 1/10 | vel MAE 0.010 m/s | step err - (no step measured under vx0.6) | " \
           "drift 0.05 m" in line


def test_export_keeps_only_what_inference_needs(trained, tmp_path):
    from footfall.controller.policy import export_policy

    run = trained[0]
    path = export_policy(run / CHECKPOINT, tmp_path / "ls")[0]
    slim = torch.load(path, weights_only=False)
    assert set(slim) == {"format", "meta", "actor_state_dict"}
    assert (tmp_path / "ls" / "policy.json").is_file()
    obs = torch.randn(4, obs_dim(BRUCE.num_joints))
    torch.testing.assert_close(load_policy(path).act(obs), load_policy(run / CHECKPOINT).act(obs))


def test_metadata_from_another_version_is_refused(trained, tmp_path):
    ckpt = torch.load(trained[0] / CHECKPOINT, weights_only=False)
    ckpt["meta"]["task"]["physics"]["warp_factor"] = 9
    odd = tmp_path / "odd.pt"
    torch.save(ckpt, odd)
    with pytest.raises(PolicyError, match="metadata does not match"):
        load_policy(odd)


def test_a_policy_trained_on_another_planner_reading_is_refused(trained, tmp_path):
    run = trained[0]
    ckpt = torch.load(run / CHECKPOINT, weights_only=False)
    ckpt["meta"]["planner_reading"] = "x from the neutral point"
    old = tmp_path / "old" / CHECKPOINT
    old.parent.mkdir()
    torch.save(ckpt, old)
    with pytest.raises(PolicyError, match="another reading of the ls planner"):
        load_policy(old)
    with pytest.raises(PolicyError, match="another reading.*--init-from"):
        Trainer(_task(), TINY, old.parent, resume=True)
    Trainer(_task(), TINY, tmp_path / "fine_tune", init_from=old)  # fine-tuning it is allowed


def test_init_from_copies_the_parent_networks_and_keeps_its_cost_on_record(trained, tmp_path):
    run, _, _, _ = trained
    parent = read_checkpoint(run / CHECKPOINT)
    child = Trainer(_task("lipm"), TINY, tmp_path / "child", command="pytest", init_from=run / CHECKPOINT)
    for key, value in child.alg.save()["actor_state_dict"].items():
        torch.testing.assert_close(value, parent["actor_state_dict"][key])
    assert child.meta["iterations"] == 0 and child.meta["task"]["planner"] == "lipm"
    assert child.meta["init_from"]["samples"] == parent["meta"]["samples"] > 0
    child.learn(1, log=lambda _: None)
    resumed = Trainer(_task("lipm"), TINY, tmp_path / "child", resume=True)
    assert resumed.meta["init_from"]["planner"] == "ls"
    with pytest.raises(PolicyError, match="only one"):
        Trainer(_task("lipm"), TINY, tmp_path / "child", resume=True, init_from=run / CHECKPOINT)
    with pytest.raises(PolicyError, match="another network"):
        Trainer(_task("lipm"), PPOConfig(hidden_dims=(64, 64)), tmp_path / "other", init_from=run / CHECKPOINT)
    with pytest.raises(PolicyError, match=r"another network \(critic_hidden_dims .256, 256, 256.\): fine-tune it "
                                          r"with --ppo.critic-hidden-dims 256 256 256"):
        Trainer(_task("lipm"), PPOConfig(critic_hidden_dims=(64, 64)), tmp_path / "other", init_from=run / CHECKPOINT)


def test_a_parent_from_before_the_critic_had_its_own_size_is_read_as_having_the_actors(tmp_path):
    """Checkpoints written before `critic_hidden_dims` existed had a critic the actor's size: with
    another critic, fine-tuning one is refused with the flag that fits it, and resuming one names
    the change."""
    wide = PPOConfig(num_steps_per_env=8, num_mini_batches=2, num_learning_epochs=1, critic_hidden_dims=(256, 256, 256))
    Trainer(_task(), wide, tmp_path / "parent").learn(1, log=lambda _: None)
    ckpt = torch.load(tmp_path / "parent" / CHECKPOINT, weights_only=False)
    del ckpt["meta"]["ppo"]["critic_hidden_dims"]
    old = tmp_path / "old" / CHECKPOINT
    old.parent.mkdir()
    torch.save(ckpt, old)
    narrow = dataclasses.replace(wide, critic_hidden_dims=(128, 128, 128))
    with pytest.raises(PolicyError, match="fine-tune it with --ppo.critic-hidden-dims 256 256 256"):
        Trainer(_task(), narrow, tmp_path / "refused", init_from=old)
    with pytest.raises(PolicyError, match="these differ: ppo.critic_hidden_dims$"):
        Trainer(_task(), narrow, old.parent, resume=True)
    child = Trainer(_task(), wide, tmp_path / "child", init_from=old)
    torch.testing.assert_close(child.alg.critic.state_dict(), ckpt["critic_state_dict"])
    Trainer(_task(), wide, old.parent, resume=True).learn(1, log=lambda _: None)


def test_the_critic_has_its_own_size_and_the_policy_keeps_the_actors(tmp_path):
    trainer = Trainer(_task(), PPOConfig(num_steps_per_env=8, num_mini_batches=2, critic_hidden_dims=(32, 16)),
                      tmp_path / "run")
    widths = lambda net: [m.out_features for m in net.modules() if isinstance(m, torch.nn.Linear)]  # noqa: E731
    assert widths(trainer.alg.critic) == [32, 16, 1] and widths(trainer.alg.actor) == [256, 256, 256, BRUCE.num_joints]
    trainer.learn(1, log=lambda _: None)
    assert widths(load_policy(tmp_path / "run" / CHECKPOINT).net) == [256, 256, 256, BRUCE.num_joints]


def test_check_every_logs_the_bar_and_until_bar_stops_at_the_first_pass(tmp_path, monkeypatch):
    """The walking bar's verdict is stubbed (a tiny run never walks): it fails the first check and
    passes the second. The run stops there, keeps that checkpoint, and keeps the checks' cost
    out of the training time."""
    import json

    import footfall.evaluation.walking_bar as check
    from footfall.training.curves import first_bar_pass, read_progress, time_to_walk_table
    from footfall.training.train import BAR_CHECKPOINT

    verdicts = iter([False, True, True])
    real_bar, real_run = check.walking_bar, check.run_check

    def stubbed_bar(report):
        passed = next(verdicts)
        return [dict(c, passed=passed) for c in real_bar(report)]

    monkeypatch.setattr(check, "walking_bar", stubbed_bar)
    monkeypatch.setattr(check, "run_check", lambda policy: real_run(policy, seconds=1.0, settle_s=0.5))
    lines, kl_targets = [], []
    ppo = dataclasses.replace(TINY, walking_desired_kl=0.004)
    trainer = Trainer(_task(), ppo, tmp_path, check_every=2, until_bar=True)
    last = trainer.learn(10, log=lambda line: (lines.append(line), kl_targets.append(trainer.alg.desired_kl)))
    assert last["iteration"] == 4  # checks at 2 (fails) and 4 (passes), then it stops
    # the update's KL target drops once it walks, and stays dropped when the run is resumed or fine-tuned
    assert kl_targets[:3] == [ppo.desired_kl] * 3 and kl_targets[-1] == 0.004
    for later in (Trainer(_task(), ppo, tmp_path, resume=True),
                  Trainer(_task(), ppo, tmp_path / "tune", init_from=tmp_path / CHECKPOINT)):
        assert later.alg.desired_kl == 0.004
        # its episodes do not restart in lock-step, and its recorded settings stay the run's
        assert later.env.episode_length_buf.unique().numel() > 1 and not later.meta["task"]["random_episode_start"]
    rows = [json.loads(line) for line in (tmp_path / "progress.jsonl").read_text().splitlines()]
    assert [("bar/passed" in r) for r in rows] == [False, True, False, True]
    assert rows[1]["bar/passed"] == 0.0 and rows[3]["bar/passed"] == 1.0
    assert {"bar/velocity_mae_mps", "bar/footstep_error_m", "bar/stand_drift_m", "bar/falls"} <= set(rows[3])
    meta = read_checkpoint(tmp_path / BAR_CHECKPOINT)["meta"]
    assert meta["walking_bar"]["iterations"] == 4 and meta["walking_bar"]["samples"] == 4 * 8 * 8
    assert meta["check_wall_clock_s"] == pytest.approx(rows[1]["check_s"] + rows[3]["check_s"])
    assert meta["wall_clock_s"] == pytest.approx(rows[3]["wall_clock_s"], abs=0.01)  # checks not included
    assert sum(line.startswith("walking bar passed at iteration 4") for line in lines) == 1
    runs = {"run": read_progress(tmp_path)}
    assert first_bar_pass(runs["run"])["iteration"] == 4
    assert "passed" in time_to_walk_table(runs).splitlines()[1]



def test_the_planner_config_travels_with_the_policy_and_evaluation_overrides_leave_it_alone(trained):
    run = trained[0]
    policy = load_policy(run / CHECKPOINT)
    assert policy.planner_config() == bruce_ls(regulator=False)  # the task's default, recorded
    before = dict(policy.meta)
    assert policy.planner_config({"regulator": True, "w_min_m": 0.05}) == bruce_ls(regulator=True, w_min_m=0.05)
    assert policy.meta == before and policy.planner_config() == bruce_ls(regulator=False)


def _as_before_the_record(meta: dict) -> dict:
    """The metadata as training wrote it before its typed record: copies beside the task."""
    task, controller = meta["task"], meta["task"]["controller"]
    return {**meta, "planner": task["planner"], "planner_config": task[task["planner"]], "physics": task["physics"],
            "command_ranges": controller["ranges"],
            **{k: controller[k] for k in ("control_dt_s", "action_scale_rad", "action_clip")}}


def test_a_policy_from_before_planner_configs_gets_the_defaults_and_its_regulator_flag(trained):
    ckpt = read_checkpoint(trained[0] / CHECKPOINT)
    ckpt["meta"] = _as_before_the_record(ckpt["meta"])
    del ckpt["meta"]["planner_config"]
    ckpt["meta"]["ls_regulator"] = True
    from footfall.controller.policy import policy_from_checkpoint
    assert policy_from_checkpoint(ckpt, "legacy").planner_config() == bruce_ls(regulator=True, hold_position=False)


def test_a_policy_from_before_the_position_hold_runs_without_it(trained):
    ckpt = read_checkpoint(trained[0] / CHECKPOINT)
    assert ckpt["meta"]["task"]["ls"]["hold_position"] is True  # recorded by today's training
    del ckpt["meta"]["task"]["ls"]["hold_position"]
    from footfall.controller.policy import policy_from_checkpoint
    assert policy_from_checkpoint(ckpt, "before").planner_config().hold_position is False


def test_the_precision_choice_is_on_record_in_the_metadata_and_the_progress_rows(trained):
    run, trainer = trained[0], trained[1]
    meta = read_checkpoint(run / CHECKPOINT)["meta"]
    assert meta["ppo"]["mixed_precision"] == "auto"
    assert meta["precision"]["mixed_precision"] == trainer.precision.mixed_precision
    assert meta["precision"]["reason"].startswith("update in ")
    rows = [json.loads(line) for line in (run / "progress.jsonl").read_text().splitlines()][:3]  # the fixture's own
    assert len(rows) == 3 and all(r["mixed_precision"] == trainer.precision.mixed_precision for r in rows)


def test_the_onnx_export_acts_like_the_torch_policy_in_onnx_runtime(trained, tmp_path):
    """What a robot's C++ controller would load: the normaliser is inside the graph, so raw
    observations go in (any batch size) and the deterministic actions come out."""
    ort = pytest.importorskip("onnxruntime")
    from footfall.controller.policy import export_policy

    run = trained[0]
    onnx_path = export_policy(run / CHECKPOINT, tmp_path / "ls", onnx=True)[1]
    assert onnx_path.name == "policy.onnx"
    session = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    obs = 3.0 * torch.randn(7, obs_dim(BRUCE.num_joints), generator=torch.Generator().manual_seed(0))
    (actions,) = session.run(["actions"], {"obs": obs.numpy()})
    expected = load_policy(run / CHECKPOINT).act(obs)
    torch.testing.assert_close(torch.from_numpy(actions), expected, atol=1e-5, rtol=1e-4)
    # the normaliser is not the identity here, so the comparison covers it
    ckpt = read_checkpoint(run / CHECKPOINT)
    mean = ckpt["actor_state_dict"]["obs_normalizer._mean"]
    assert float(mean.abs().max()) > 1e-3


def test_a_run_from_before_a_field_existed_resumes_at_that_fields_default_only(trained, tmp_path):
    """Fields are added with defaults that keep what the code did before: a checkpoint without
    one resumes when the field is at its default, and is refused when it is not."""
    ckpt = torch.load(trained[0] / CHECKPOINT, weights_only=False)
    del ckpt["meta"]["task"]["ls"]["regulator_reading"]
    old = tmp_path / "older" / CHECKPOINT
    old.parent.mkdir()
    torch.save(ckpt, old)
    Trainer(_task(), TINY, old.parent, resume=True)
    hip = TaskConfig(planner="ls", num_envs=8, num_threads=1,
                     planners={"ls": bruce_ls(regulator=False, regulator_reading="hip")})
    with pytest.raises(PolicyError, match="task.ls.regulator_reading"):
        Trainer(hip, TINY, old.parent, resume=True)
