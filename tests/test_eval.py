"""Evaluation suite: each metric on hand-made data, then tiny versions of each experiment end to end."""

import json

import numpy as np
import pytest

from footfall.robot.spec import load_robot
from footfall.experiments import cot, duration, gaps, push, rough, steps, tiles, velocity
from footfall.evaluation import trials as trials_module
from footfall.experiments import EXPERIMENTS, protocol_for
from footfall.experiments.run import run_experiment
from footfall.evaluation.metrics import (cost_of_transport, impulses_in_disk, joint_energy,
                                          success_rate, velocity_tracking)

BRUCE = load_robot("bruce")


# --- metrics on hand-made trajectories ----------------------------------------------------------

def test_velocity_tracking_of_a_known_series():
    s = velocity_tracking(np.array([0.45, 0.55, 0.50, 0.40]), 0.5)
    assert s["mae_mps"] == pytest.approx((0.05 + 0.05 + 0.0 + 0.1) / 4)
    assert s["mean_mps"] == pytest.approx(0.475)
    assert s["std_mps"] == pytest.approx(np.std([0.45, 0.55, 0.50, 0.40]))
    assert velocity_tracking(np.array([]), 0.5)["mae_mps"] is None


def test_cost_of_transport_of_a_known_torque_velocity_trace():
    # one joint: 2 N m at +3 rad/s for 0.5 s, then 2 N m at -3 rad/s (braking) for 0.5 s; another idle
    dt, t = 0.01, 100
    tau = np.zeros((t, 1, 2))
    tau[:, 0, 0] = 2.0
    w = np.zeros((t, 1, 2))
    w[:50, 0, 0], w[50:, 0, 0] = 3.0, -3.0
    work, tau_sq = joint_energy(tau, w, dt)
    assert work[0] == pytest.approx(6.0)  # |6 W| for 1 s: braking is paid for, not recovered
    assert tau_sq[0] == pytest.approx(4.0)  # 4 N^2 m^2 for 1 s
    c = cost_of_transport(work[0], tau_sq[0], mass_kg=2.0, distance_m=1.5, winding_resistance_ohm=0.1225,
                          torque_constant_nm_per_a=0.35)
    assert c["mechanical_j_per_kg_m"] == pytest.approx(6.0 / 3.0)
    assert c["copper_loss_j"] == pytest.approx(0.1225 * 4.0 / 0.35 ** 2)  # R I^2 t with I = 2 / 0.35 A
    assert c["electrical_j_per_kg_m"] == pytest.approx((6.0 + 4.0) / 3.0)
    assert cost_of_transport(1.0, 1.0, 2.0, 0.0, 0.2, 0.35)["mechanical_j_per_kg_m"] is None


def test_impulses_are_uniform_over_the_disk():
    pts = impulses_in_disk(np.random.default_rng(0), 40000, 7.0)
    r = np.linalg.norm(pts, axis=1)
    assert r.max() <= 7.0
    assert (r < 3.5).mean() == pytest.approx(0.25, abs=0.01)  # area fraction of the inner half radius
    np.testing.assert_allclose(pts.mean(0), 0.0, atol=0.05)
    assert success_rate(np.array([True, False, False, False])) == 0.75


def test_push_trials_are_seeded_and_cover_the_gait_cycle():
    cfg = protocol_for("push", BRUCE, push.Config(pushes=200, max_impulses_ns=(7.0, 5.0), seed=3))
    a, b = push.trials(cfg), push.trials(cfg)
    assert a == b and set(a) == {"7", "5"}
    times = np.array([t.push_time_s for t in a["7"][0]])
    assert times.min() >= 0 and times.max() < 2 * cfg.step_duration_s and times.std() > 0.1
    assert push.trials(protocol_for("push", BRUCE, push.Config(pushes=200, seed=4)))["7"] != a["7"]


# --- tiny experiments end to end ------------------------------------------------------------------

TINY = {
    "velocity": velocity.Config(steps=6, settle_s=1.0, profile_times_s=(0.0, 1.0), profile_vx_mps=(0.2, 0.4),
                                profile_seconds=2.0),
    "steps": steps.Config(steps=6, settle_s=1.0),
    "duration": duration.Config(step_durations_s=(0.2, 0.4), seconds=2.0, settle_s=1.0),
    "cot": cot.Config(steps=8, settle_s=1.0),
    "push": push.Config(pushes=3, max_impulses_ns=(0.0, 20.0), recover_s=1.5, settle_s=1.0),
    "tiles": tiles.Config(start_s=1.0, tiles=2, width_px=32, height_px=32),
    "rough": rough.Config(amplitudes_m=(0.0, 0.03), trials=2, seconds=1.5, settle_s=0.5),
    "gaps": gaps.Config(widths_m=(0.1,), trials=2, seconds=3.0, settle_s=0.5),
}


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_each_experiment_writes_its_json_and_figure(name, tmp_path):
    run_experiment(name, "ls", "mujoco", TINY[name], tmp_path, show_progress=False)
    written = json.loads((tmp_path / f"{name}.json").read_text())
    import imageio.v2 as imageio
    if name == "tiles":
        assert imageio.imread(tmp_path / "tiles.png").shape == (32, 2 * 32, 3)  # two tiles side by side
    else:
        # the record is self-contained: its summary follows from its own protocol and raw trials
        module = EXPERIMENTS[name]
        again = module.summarize(module.Config(**{k: tuple(v) if isinstance(v, list) else v
                                                  for k, v in written["protocol"].items()
                                                  if not isinstance(v, dict)}), written["results"],
                                 BRUCE)
        assert json.loads(json.dumps(again)) == written["summary"]
        image = imageio.imread(tmp_path / f"{name}.png")
        assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] >= 500 * getattr(module, "PANELS", 1)
        assert image[..., :3].std() > 5  # something is drawn
    assert written["git_commit"] and not written["interrupted"] and written["experiment"] == name


def test_physics_of_the_tiny_experiments(tmp_path):
    s = run_experiment("velocity", "ls", "mujoco", TINY["velocity"], tmp_path, show_progress=False)["summary"]
    assert s["mae_mps"] < 0.1 and not s["fell"]
    s = run_experiment("cot", "ls", "mujoco", TINY["cot"], tmp_path, show_progress=False)["summary"]
    # walking machines span a dimensionless mechanical cost E / (m g d) of 0.05-1.6 (Collins et al.
    # 2005: the Cornell passive-dynamic biped 0.055, ASIMO 1.6); a wrong integral leaves that range
    assert s["mean_speed_mps"] > 0.4 and 0.05 < s["mechanical_dimensionless"] < 1.6
    data = run_experiment("push", "ls", "mujoco", TINY["push"], tmp_path, show_progress=False)
    rates = data["summary"]["per_impulse"]
    assert rates["0"]["success_rate"] == 1.0  # no push: stays up
    assert rates["20"]["success_rate"] < 1.0  # 20 N s is 4.3 m/s on a 4.6 kg robot: it goes over


def test_a_resumed_run_keeps_only_finished_results_of_the_same_experiment(tmp_path):
    path = tmp_path / "steps.json"
    run_experiment("steps", "ls", "mujoco", TINY["steps"], tmp_path, show_progress=False)
    stamp = path.stat().st_mtime_ns
    run_experiment("steps", "ls", "mujoco", TINY["steps"], tmp_path, show_progress=False, reuse=True)
    assert path.stat().st_mtime_ns == stamp  # the same experiment: kept
    for changed in ({"cfg": steps.Config(steps=7, settle_s=1.0)}, {"policy_ref": "lipm"},
                    {"planner_overrides": {"ls": {"regulator": True}}}):
        args = {"policy_ref": "ls", "cfg": TINY["steps"]} | changed
        run_experiment("steps", args.pop("policy_ref"), "mujoco", out_dir=tmp_path, show_progress=False,
                       reuse=True, **args)
        assert path.stat().st_mtime_ns != stamp, changed  # another protocol, policy or planner: run again
        stamp = path.stat().st_mtime_ns


def test_push_in_pybullet_runs_in_worker_processes(tmp_path):
    cfg = protocol_for("push", BRUCE, push.Config(pushes=2, max_impulses_ns=(0.0,), recover_s=1.0, settle_s=0.5))
    results, interrupted = trials_module.run_trials("ls", "pybullet", push.trials(cfg)["0"][0],
                                                    push.trials(cfg)["0"][1], workers=2, chunk_size=1,
                                                    show_progress=False)
    assert not interrupted and all(r is not None and not r["fell"] for r in results)


def test_ctrl_c_keeps_the_finished_trials(tmp_path, monkeypatch):
    real, calls = trials_module.run_chunk, []

    def stop_on_second(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(trials_module, "run_chunk", stop_on_second)
    cfg = push.Config(pushes=4, max_impulses_ns=(1.0,), recover_s=1.0, settle_s=0.5)
    monkeypatch.setattr(trials_module, "default_workers", lambda: 1)
    real_run_trials = trials_module.run_trials
    monkeypatch.setattr("footfall.experiments.run.run_trials",
                        lambda *a, **k: real_run_trials(*a, **{**k, "chunk_size": 2}))
    data = run_experiment("push", "ls", "mujoco", cfg, tmp_path, show_progress=False)
    written = json.loads((tmp_path / "push.json").read_text())
    assert data["interrupted"] and written["interrupted"]
    runs = written["results"]["1"]
    assert [r is not None for r in runs] == [True, True, False, False]
    assert written["summary"]["per_impulse"]["1"]["trials"] == 2


def test_ctrl_c_in_the_worker_pool_keeps_the_finished_chunks_and_drops_the_pool(monkeypatch):
    from footfall.evaluation.trials import RunSpec, Trial, run_trials

    real_wait, calls = trials_module.wait, []

    def interrupt_on_second_wait(pending, timeout=None, return_when=None):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real_wait(pending, return_when=return_when)  # block until a chunk is back

    monkeypatch.setattr(trials_module, "wait", interrupt_on_second_wait)
    trials = [Trial(0.3, 0.0, 0.25) for _ in range(6)]
    results, interrupted = run_trials("ls", "pybullet", trials, RunSpec(0.2, 0.1), workers=2, chunk_size=1,
                                      show_progress=False)
    assert interrupted and trials_module._POOL is None  # the pool was cancelled, not left running
    finished = [r is not None for r in results]
    assert 1 <= sum(finished) < len(trials)
    assert all(not r["fell"] for r in results if r is not None)
    monkeypatch.setattr(trials_module, "wait", real_wait)
    again, interrupted = run_trials("ls", "pybullet", trials[:2], RunSpec(0.2, 0.1), workers=2, chunk_size=1,
                                    show_progress=False)
    assert not interrupted and all(r is not None for r in again)  # a fresh pool next time


def test_rerunning_an_experiment_gives_the_same_numbers(tmp_path):
    cfg = push.Config(pushes=4, max_impulses_ns=(6.0,), recover_s=1.0, settle_s=0.5)
    first = run_experiment("push", "ls", "pybullet", cfg, tmp_path / "a", workers=2, show_progress=False)
    again = run_experiment("push", "ls", "pybullet", cfg, tmp_path / "b", workers=2, show_progress=False)
    assert first["results"] == again["results"] and first["trials"] == again["trials"]


def test_a_simulation_that_goes_non_finite_is_a_failed_trial_in_pybullet():
    """PyBullet reports the bad state, resets the world like MuJoCo, and the rollout scores the
    robot as fallen (never as a success that ended at (nan, nan))."""
    import pybullet as pb
    import torch

    from footfall.controller.policy import load_policy
    from footfall.evaluation.rollout import make_sim, rollout
    from footfall.policies import resolve

    policy = load_policy(resolve("ls"))
    sim = make_sim("pybullet", 2, policy)

    def blow_up_robot_1(k, state, ctrl):
        if k == 10:
            pb.resetBaseVelocity(sim._robots[1], [float("nan"), 0, 0], [0, 0, 0], physicsClientId=sim._clients[1])
    log = rollout(policy, sim, torch.tensor([[0.3, 0.0]] * 2), torch.tensor([0.25, 0.25]), 1.0, settle_s=0.2,
                  on_step=blow_up_robot_1)
    assert list(log.sim_failed) == [False, True] and list(log.fell) == [False, True]
    assert log.fall_time_s[1] == pytest.approx(12 * log.dt_s)  # the step after the injection
    assert np.isfinite(log.final_xy).all() and torch.isfinite(sim.state().base_pos).all()  # reset home


def test_the_report_is_a_loop_over_the_experiments_sections(report_robots):
    """Rendered from the committed report's own JSON: one section per experiment, in the
    experiments' order, a cell that is the JSON's number, and every policy it ran as a column of
    that experiment's table."""
    from pathlib import Path

    from footfall.experiments.report import entries, markdown
    from footfall.experiments.section import Section

    root = Path(__file__).parent.parent / "report"
    runs = entries.read_runs(root)
    assert runs, "the committed report's JSON files"
    text = markdown.render_markdown(runs, False, 60.0, root)
    titles = [EXPERIMENTS[n].report_section(protocol_for(n, BRUCE)).title for n in EXPERIMENTS]
    assert all(isinstance(EXPERIMENTS[n].report_section(protocol_for(n, BRUCE)), Section) for n in EXPERIMENTS)
    positions = [text.index(f"## {t}") for t in titles]
    assert positions == sorted(positions)
    mae = runs[("LS", "pybullet", "velocity")]["summary"]["mae_mps"]
    velocity_rows = text[positions[0]:positions[1]]
    assert "| MAE [m/s] | " in velocity_rows and f"{mae:.4f}" in velocity_rows.split("| MAE [m/s] |")[1].split("\n")[0]
    robots = {robot: text.index(f"## Another robot: {robot}") for robot in entries.robots_of()[1:]}
    ends = positions[1:] + [min(robots.values(), default=len(text))]
    sections = {(BRUCE.name, n): text[p:q] for n, p, q in zip(EXPERIMENTS, positions, ends)}
    for robot, start in robots.items():  # another robot's section: a subsection per experiment it runs
        part = text[start:]
        starts = [part.index(f"### {EXPERIMENTS[n].report_section(protocol_for(n, BRUCE)).title}")
                  for n in entries.ROBOT_EXPERIMENTS]
        sections |= {(robot, n): part[p:q] for n, p, q in zip(entries.ROBOT_EXPERIMENTS, starts, starts[1:] + [None])}
    for label, sim, name in runs:  # every policy the report ran shows in that experiment's table of that simulator
        if not EXPERIMENTS[name].report_section(protocol_for(name, BRUCE)).rows:
            continue
        entry = next(e for e in entries.ENTRIES if e.label == label)
        table = sections[entry.robot, name].split(f"\n{entries.SIM_NAMES[sim]}:\n")[1]
        header = next(line for line in table.splitlines() if line.startswith("| metric |"))
        assert entries.column(entry.policy, entry.regulator) in [c.strip() for c in header.strip("|").split("|")], (
            label, sim, name)


def test_the_committed_report_renders_from_its_json_and_is_not_overwritten(capsys, report_robots):
    """report/README.md is what its JSON files render to (`footfall report --out report --render
    --force`), and `footfall report` refuses to write into it without --force."""
    from pathlib import Path

    from footfall.cli import main
    from footfall.experiments.report import markdown, runs as report_runs

    root = Path(__file__).parent.parent / "report"
    runs = report_runs.stored_runs(root)
    text = markdown.render_markdown(runs, report_runs.ran_quick(runs),
                                    sum(d.get("wall_clock_s", 0.0) for d in runs.values()), root,
                                    report_runs.read_study(root / "study"), report_runs.stale_columns(root))
    assert text == (root / "README.md").read_text()
    single_seed = text.split("ranks nothing on its own")[1]
    assert not any(word in single_seed for word in (" better", "worse", "improves", "agrees with"))
    assert report_runs.committed_report(root)
    assert main(["report", "--out", str(root), "--render"]) == 2
    assert "holds a committed report" in capsys.readouterr().err


def test_the_electrical_cost_grows_linearly_with_the_assumed_winding_resistance():
    """Copper loss is R (tau / k_t)^2: at R = 0 the electrical cost is the mechanical one, and each
    ohm adds integral tau^2 dt / k_t^2 / (m g d); power is energy over the walk's duration."""
    cfg = cot.Config(steps=40, step_duration_s=0.25, winding_resistance_sweep_ohm=(0.0, 0.5, 1.0))
    cfg = protocol_for("cot", BRUCE, cfg)
    s = cot.summarize(cfg, {"walk": [{"mech_work_j": 30.0, "torque_sq_integral": 8.0, "distance_m": 6.0,
                                      "fell": False}]}, BRUCE)
    rows = s["electrical_by_winding_resistance"]
    mgd = BRUCE.total_mass_kg * cot.GRAVITY * 6.0
    assert rows[0]["electrical_dimensionless"] == pytest.approx(s["mechanical_dimensionless"])
    per_ohm = 8.0 / cfg.torque_constant_nm_per_a ** 2 / mgd
    assert rows[2]["electrical_dimensionless"] - rows[1]["electrical_dimensionless"] == pytest.approx(0.5 * per_ohm)
    assert s["mechanical_power_w"] == pytest.approx(30.0 / 10.0)


def test_the_report_states_each_policys_whole_lineage_and_its_training_pushes():
    from footfall.experiments.report import markdown
    from footfall.experiments.run import _training_record

    child = {"samples": 2e6, "iterations": 80, "init_from": {"samples": 14.7e6, "init_from": None},
             "task": {"randomization": {"push_velocity_mps": 0.5, "push_interval_s": 2.5}}}
    record = _training_record(child)
    assert not record["from_scratch"] and record["lineage_samples"] == pytest.approx(16.7e6)
    assert (record["push_velocity_mps"], record["push_interval_s"]) == (0.5, 2.5)
    runs = {("LS", "pybullet", "velocity"): {"policy_meta": _training_record({**child, "init_from": None})},
            ("LIPM", "pybullet", "velocity"): {"policy_meta": record}}
    text = "\n".join(markdown._training_notes(runs))
    assert "LS from scratch, 2.0 M samples" in text and "LIPM fine-tuned, 16.7 M samples" in text
    assert "U[-0.5, 0.5] m/s to the base every 2.5 s" in text


def test_play_over_a_gap_draws_the_trench_and_plans_around_it(tmp_path):
    """`footfall play --gap-m`: the gaps experiment's course, the height map and gap-aware
    footsteps; the GIF shows the trench (dark pixels the flat floor does not have)."""
    import imageio.v2 as imageio

    from footfall.commands.play import play

    flat = play("ls", "mujoco", 0.5, 0.0, 0.25, 1.6, str(tmp_path / "flat.gif"), fps=2, log=lambda _: None)
    gap = play("ls", "mujoco", 0.5, 0.0, 0.25, 1.6, str(tmp_path / "gap.gif"), fps=2, gap_m=0.2, log=lambda _: None)
    dark = [(imageio.mimread(s["gif"])[-1][..., :3].max(-1) < 60).mean() for s in (flat, gap)]  # 1 m walked
    assert dark[1] > dark[0] + 0.01
