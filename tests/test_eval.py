"""Evaluation suite: each metric on hand-made data, then tiny versions of each experiment end to end."""

import json

import numpy as np
import pytest

from footfall.robot.spec import load_robot
from footfall.experiments import cot, duration, gaps, push, rough, steps, tiles, velocity
from footfall.evaluation import trials as trials_module
from footfall.experiments import BEYOND_PAPER, EVALUATIONS, EXPERIMENTS, goal, protocol_for, stones, turn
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


BEYOND_HEADING = "## Beyond the paper: footsteps as the command"


def _title(name: str) -> str:
    return EVALUATIONS[name].report_section(protocol_for(name, BRUCE)).title


def _report_sections(text: str) -> dict[tuple[str, str], str]:
    """The README's text of each (robot, experiment): BRUCE's sections of the paper's experiments in
    their order, then those beyond the paper under their heading (where any ran), then each other
    robot's subsections."""
    from footfall.experiments.report import entries

    robots = {robot: text.index(f"## Another robot: {robot}") for robot in entries.robots_of()[1:]}
    end = min(robots.values(), default=len(text))
    positions = [text.index(f"\n## {_title(n)}\n") for n in EXPERIMENTS]
    assert positions == sorted(positions)
    beyond = text.find(BEYOND_HEADING)
    sections = {(BRUCE.name, n): text[p:q] for n, p, q in
                zip(EXPERIMENTS, positions, positions[1:] + [beyond if beyond >= 0 else end])}
    if beyond >= 0:
        starts = [text.index(f"\n### {_title(n)}\n", beyond) for n in BEYOND_PAPER]
        assert positions[-1] < beyond < starts[0] and starts == sorted(starts) and starts[-1] < end
        sections |= {(BRUCE.name, n): text[p:q] for n, p, q in zip(BEYOND_PAPER, starts, starts[1:] + [end])}
    for robot, start in robots.items():  # another robot's section: a subsection per experiment it runs
        part = text[start:]
        starts = [part.index(f"### {_title(n)}") for n in entries.ROBOT_EXPERIMENTS]
        sections |= {(robot, n): part[p:q] for n, p, q in zip(entries.ROBOT_EXPERIMENTS, starts, starts[1:] + [None])}
    return sections


def _assert_every_run_is_a_column(runs: dict, text: str) -> None:
    """Every policy the report ran shows in that experiment's table of that simulator."""
    from footfall.experiments.report import entries

    sections = _report_sections(text)
    for label, sim, name in runs:
        if not EVALUATIONS[name].report_section(protocol_for(name, BRUCE)).rows:
            continue
        entry = next(e for e in entries.ENTRIES if e.label == label)
        assert entries.column(entry.policy, entry.regulator) in _header(sections[entry.robot, name], sim), (
            label, sim, name)


def _header(section: str, sim: str) -> list[str]:
    """The columns of a section's table of that simulator."""
    from footfall.experiments.report.entries import SIM_NAMES

    table = section.split(f"\n{SIM_NAMES[sim]}:\n")[1]
    return [c.strip() for c in next(line for line in table.splitlines() if line.startswith("| metric |")).strip(
        "|").split("|")]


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
    assert all(isinstance(EVALUATIONS[n].report_section(protocol_for(n, BRUCE)), Section)
               for n in (*EXPERIMENTS, *BEYOND_PAPER))
    velocity_rows = _report_sections(text)[BRUCE.name, "velocity"]
    mae = runs[("LS", "pybullet", "velocity")]["summary"]["mae_mps"]
    assert "| MAE [m/s] | " in velocity_rows and f"{mae:.4f}" in velocity_rows.split("| MAE [m/s] |")[1].split("\n")[0]
    _assert_every_run_is_a_column(runs, text)


def test_the_committed_report_renders_from_its_json_and_is_not_overwritten(capsys, report_robots):
    """report/README.md is what its JSON files and studies render to (`footfall report --out report --render
    --force`), and `footfall report` refuses to write into it without --force."""
    from pathlib import Path

    from footfall.cli import main
    from footfall.experiments.report import markdown, runs as report_runs

    root = Path(__file__).parent.parent / "report"
    runs = report_runs.stored_runs(root)
    text = markdown.render_markdown(runs, report_runs.ran_quick(runs),
                                    sum(d.get("wall_clock_s", 0.0) for d in runs.values()), root,
                                    report_runs.read_study(root / "study"), report_runs.stale_columns(root),
                                    report_runs.read_study(root / "study_long", report_runs.BUDGET_FLAG))
    assert text == (root / "README.md").read_text()
    single_seed = text.split("ranks nothing on its own")[1]
    assert not any(word in single_seed for word in (" better", "worse", "improves", "agrees with"))
    assert report_runs.committed_report(root)
    assert main(["report", "--out", str(root), "--render"]) == 2
    assert "holds a committed report" in capsys.readouterr().err


PLANS = "LS trained on footstep plans"


def _beyond_paper_summary(name: str, cfg, skill: float, trained: tuple[float, float]) -> dict:
    """A made-up summary of an experiment beyond the paper, from its own summarize where that needs
    no simulator: a policy that turns `skill` of the commanded yaw rate (falling at the fastest where
    skill < 0.6), stops 1 - skill m off each goal, and passes stones with gaps up to 10 skill cm."""
    if name == "turn":
        t = np.arange(int(cfg.seconds / 0.02) + 1) * 0.02
        results = {turn._key(o): [{"fell": skill < 0.6 and abs(o) >= 1.0, "fall_time_s": 1.0, "dt_s": 0.02,
                                   "base_yaw_rad": np.angle(np.exp(1j * skill * o * t)).tolist()}
                                  for _ in cfg.speeds_mps] for o in cfg.omegas_radps}
        return turn.summarize(cfg, results, BRUCE, {"yaw_rate_radps": trained})
    if name == "goal":
        e = 1.0 - skill
        results = {goal._key(g): [{"fell": False, "fall_time_s": None, "touchdown_yaw_rad": [[g[2], g[2]]] * 2,
                                   "touchdowns": [[foot, g[0] + e, g[1], g[0], g[1]] for foot in (0, 1)]}]
                   for g in goal.goals(cfg)}
        return goal.summarize(cfg, results, BRUCE)
    cells = [{"gap_m": g, "size_m": z, "trials": cfg.trials, "success_rate": float(g <= 0.1 * skill), "fell": 0,
              "centre_error_mean_m": 0.02} for z in cfg.sizes_m for g in cfg.gaps_m]  # stones.summarize's
    return {"per_cell": cells, "success_rate": float(np.mean([c["success_rate"] for c in cells])),
            "widest_gap_by_size": [{"size_m": z, "widest_gap_m": stones.widest_passed(cells, z, 0.5)}
                                   for z in cfg.sizes_m]}


def _report_with_beyond_paper(out) -> dict:
    """A finished report folder: copies of the committed report's JSON files, ls_plans' velocity and
    steps as copies of ls's, and made-up runs of the experiments beyond the paper for ls and
    ls_plans in both simulators. Returns their summaries, keyed (label, sim, experiment)."""
    import dataclasses
    import shutil
    from pathlib import Path

    from footfall.experiments.report.entries import SIMS, dir_name
    from footfall.experiments.report.freshness import SHIPPED_DIR, file_sha256

    root = Path(__file__).parent.parent / "report"
    for path in root.glob("*/*.json"):
        (out / path.parent.name).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, out / path.parent.name / path.name)
    made = {}
    for sim in SIMS:
        ls = {name: json.loads((root / dir_name("ls", False, sim) / f"{name}.json").read_text())
              for name in ("velocity", "steps")}
        (out / dir_name("ls_plans", False, sim)).mkdir(exist_ok=True)
        for name, data in ls.items():
            (out / dir_name("ls_plans", False, sim) / f"{name}.json").write_text(json.dumps(
                {**data, "policy": "ls_plans", "policy_sha256": file_sha256(SHIPPED_DIR / "ls_plans" / "policy.pt")}))
        for label, policy, skill, trained in (("LS", "ls", 0.5, (0.0, 0.0)), (PLANS, "ls_plans", 0.9, (-1.5, 1.5))):
            skill += 0.05 * (sim == "mujoco")
            for name in BEYOND_PAPER:
                cfg = protocol_for(name, BRUCE)
                made[(label, sim, name)] = _beyond_paper_summary(name, cfg, skill, trained)
                data = {**{k: ls["velocity"][k] for k in ("robot", "git_commit", "policy_meta", "control_dt_s")},
                        "experiment": name, "policy": policy, "sim": sim, "interrupted": False, "wall_clock_s": 1.0,
                        "policy_sha256": file_sha256(SHIPPED_DIR / policy / "policy.pt"),
                        "protocol": dataclasses.asdict(cfg), "summary": made[(label, sim, name)]}
                if name == "turn":
                    data["trained_ranges"] = {"yaw_rate_radps": trained}
                (out / dir_name(policy, False, sim) / f"{name}.json").write_text(json.dumps(data))
    return made


def test_the_report_shows_the_experiments_beyond_the_paper_for_ls_and_ls_plans(tmp_path, report_robots):
    """After the paper's experiments, under their heading: a section each for ls and ls_plans in both
    simulators, side by side in the figures, without a paper column (the paper has no figures);
    the paper's claims and our numbers beside the paper's read as they did without them."""
    from footfall.experiments.report import markdown, runs as report_runs

    made = _report_with_beyond_paper(tmp_path)
    runs = report_runs.stored_runs(tmp_path)
    text = markdown.render_markdown(runs, report_runs.ran_quick(runs), 60.0, tmp_path)
    _assert_every_run_is_a_column(runs, text)
    sections = _report_sections(text)
    lead = text.split(BEYOND_HEADING)[1].split("\n### ")[0]
    assert "`ls` never trained on turns or plans" in lead and "yaw rates -1.5 to 1.5 rad/s" in lead
    for name in BEYOND_PAPER:
        section = sections[BRUCE.name, name]
        assert all(_header(section, sim) == ["metric", "ls", "ls_plans"] for sim in ("pybullet", "mujoco")), name
        assert f"![LS, PyBullet](ls_pybullet/{name}.png) ![{PLANS}, PyBullet](ls_plans_pybullet/{name}.png)" in section
    v = protocol_for("turn", BRUCE).speeds_mps[-1]
    metric = f"mean yaw-rate error at {v:g} m/s [rad/s]"
    row = next(line for line in sections[BRUCE.name, "turn"].split("\nMuJoCo:\n")[1].splitlines()
               if line.startswith(f"| {metric} |"))
    errors = [next(r for r in made[(label, "mujoco", "turn")]["per_speed"] if r["speed_mps"] == v)["mean_error_radps"]
              for label in ("LS", PLANS)]
    assert errors[0] != errors[1] and row == f"| {metric} | {errors[0]:.3f} | {errors[1]:.3f} |"
    without = {k: d for k, d in runs.items() if k[0] != PLANS and k[2] not in BEYOND_PAPER}
    before = markdown.render_markdown(without, report_runs.ran_quick(without), 60.0, tmp_path)

    def papers_part(t):
        return t.split("## This report")[0], t.split("## Our numbers")[1].split(f"\n## {_title('velocity')}\n")[0]
    assert BEYOND_HEADING not in before and papers_part(text) == papers_part(before)


def test_an_experiment_beyond_the_paper_without_its_finished_json_is_named(tmp_path):
    import re

    from footfall.errors import UsageError
    from footfall.experiments.report.runs import stored_runs

    _report_with_beyond_paper(tmp_path)
    (tmp_path / "ls_plans_mujoco" / "goal.json").unlink()
    unfinished = tmp_path / "ls_pybullet" / "turn.json"
    unfinished.write_text(json.dumps({**json.loads(unfinished.read_text()), "summary": None}))
    with pytest.raises(UsageError, match=re.escape(f"2 experiments have no finished JSON (first: {unfinished})")):
        stored_runs(tmp_path)


def test_a_report_of_quick_protocols_beyond_the_paper_ran_quick():
    import dataclasses

    from footfall.experiments.report.runs import ran_quick

    def run(name, quick):
        return {"protocol": json.loads(json.dumps(dataclasses.asdict(protocol_for(name, BRUCE, quick=quick))))}
    assert ran_quick({("LS", "pybullet", name): run(name, True) for name in ("velocity", *BEYOND_PAPER)})
    assert not ran_quick({("LS", "pybullet", "velocity"): run("velocity", True),
                          ("LS", "mujoco", "turn"): run("turn", False)})


def test_the_report_runs_the_experiments_beyond_the_paper_for_ls_and_ls_plans(tmp_path, monkeypatch, report_robots):
    """`footfall report` runs stones, turn and goal with their protocols for ls and ls_plans in both
    simulators, into their columns' folders, and for no other column."""
    from pathlib import Path

    from footfall.experiments.report import runs as report_runs

    ran = []

    def run_experiment(name, policy, sim, cfg, out_dir, *args, **kwargs):
        ran.append((name, policy, sim, cfg, Path(out_dir).name))
        return {"interrupted": False}
    monkeypatch.setattr(report_runs, "run_experiment", run_experiment)
    monkeypatch.setattr(report_runs, "_write", lambda out, *args: out / "README.md")
    report_runs.run_report(tmp_path, quick=True, log=lambda *args: None)
    beyond = [(name, policy, sim, folder) for name, policy, sim, _, folder in ran if name in BEYOND_PAPER]
    assert beyond == [(name, policy, sim, f"{policy}_{sim}") for policy in ("ls", "ls_plans")
                      for sim in ("pybullet", "mujoco") for name in BEYOND_PAPER]
    assert all(cfg == protocol_for(name, BRUCE, quick=True) for name, _, _, cfg, _ in ran if name in BEYOND_PAPER)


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
