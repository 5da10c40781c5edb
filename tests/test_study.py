"""`footfall study`: seeds, intervals, readings only where the test of a difference finds one, and
resumability."""

import hashlib
import json

import pytest
import torch

from footfall.cli import main
from footfall.experiments.section import RATE, Row
from footfall.experiments.statistics import positive
from footfall.experiments.study.comparison import direction
from footfall.experiments.study.config import CONFIGURATIONS, DEFAULT_CONFIGURATIONS, check_definition
from footfall.experiments.study.stability import stability

TINY = ("--num-envs 4 --ppo.num-steps-per-env 4 --ppo.num-mini-batches 1 --ppo.num-learning-epochs 1 "
        "--check-every 0")


def test_a_direction_is_read_only_where_the_test_finds_one():
    mae = Row("MAE", lambda s: s["v"], better="lower")
    runs = lambda *vs: [{"v": v} for v in vs]  # noqa: E731
    assert direction(mae, runs(0.010, 0.011, 0.012), runs(0.030, 0.031, 0.029))[0] == 1  # a is better
    assert direction(mae, runs(0.030, 0.031, 0.029), runs(0.010, 0.011, 0.012))[0] == -1
    assert direction(mae, runs(0.010, 0.030, 0.020), runs(0.025, 0.015, 0.035))[0] == 0  # no difference found
    assert direction(mae, runs(0.010), runs(0.030)) == (0, None)  # one seed: no test
    assert direction(mae, runs(0.010, 0.010, 0.010), runs(0.010, 0.010, 0.010)) == (0, None)  # no spread: no test
    # one side without spread: Welch's t has the other's
    assert direction(mae, runs(0.010, 0.010, 0.010), runs(0.030, 0.031, 0.029))[0] == 1
    # intervals that overlap may still differ: 0.0078-0.0128 against 0.0105-0.0173, ratio 0.74 [0.59, 0.93]
    a, b = runs(0.00905, 0.0100, 0.01105), runs(0.01221, 0.0135, 0.01492)
    assert mae.interval(a).high > mae.interval(b).low and direction(mae, a, b)[0] == 1
    success = Row("success", lambda s: s["v"], ".2f", better="higher", domain=RATE, trials=lambda s: 20)
    assert direction(success, runs(0.9, 0.95, 0.9), runs(0.2, 0.25, 0.2))[0] == 1
    assert direction(success, runs(0.9, 0.9, 0.9), runs(0.85, 0.9, 0.85))[0] == 0  # one side's spread decides nothing
    i = positive([1.0, 2.0, 3.0])
    assert mae.cell(runs(1.0, 2.0, 3.0)) == f"{i.estimate:.4f} [{i.low:.4f}, {i.high:.4f}]"


def test_a_study_trains_every_seed_evaluates_it_and_resumes(tmp_path, capsys):
    out = tmp_path / "study"
    args = ["study", "--out", str(out), "--define", f"tiny=--planner ls {TINY}", "--configurations", "tiny",
            "--keep-training-state", "--seeds", "0-1", "--iterations", "2", "--experiments", "velocity", "--quick",
            "--workers", "1"]
    assert main(args) == 0
    data = json.loads((out / "study.json").read_text())
    seeds = data["configurations"]["tiny"]["seeds"]
    assert sorted(seeds) == ["0", "1"]
    assert all(s["samples"] == 2 * 4 * 4 and s["summaries"]["velocity"] is not None for s in seeds.values())
    readme = (out / "README.md").read_text()
    assert "| MAE [m/s] | t on the log |" in readme and "| tiny |" in readme and (out / "study.png").is_file()
    assert "## Stability analysis beside the measured tracking" in readme
    # where the runs come from, each run's own record: a study gathered over sessions mixes commits and CPUs
    from footfall.io import git_commit
    assert (f"its runs trained at commit {git_commit()} (2 runs) on CPUs of torch capability "
            f"{torch.backends.cpu.get_cpu_capability()} (2 runs)") in readme
    (out / "README.md").unlink()
    assert main(["study", "--out", str(out), "--render"]) == 0  # the tables from study.json alone
    assert (out / "README.md").read_text() == readme
    from footfall.experiments.report import markdown, runs
    section = "\n".join(markdown._study_section(runs.read_study(out)))  # `footfall report --study`
    assert "tiny: 2 seeds each" in section and "[study/README.md](study/README.md)" in section
    velocity = out / "tiny" / "seed_0" / "eval_pybullet" / "velocity.json"
    stamp = velocity.stat().st_mtime_ns
    log = (out / "tiny" / "seed_0" / "train.log").read_text()

    capsys.readouterr()
    assert main(args) == 0  # everything is done: nothing runs again
    assert velocity.stat().st_mtime_ns == stamp
    assert (out / "tiny" / "seed_0" / "train.log").read_text() == log
    assert "all 2 runs at 2 iterations" in capsys.readouterr().out

    assert main(args[:-7] + ["--iterations", "3", "--experiments", "velocity", "--quick", "--workers", "1"]) == 0
    seeds = json.loads((out / "study.json").read_text())["configurations"]["tiny"]["seeds"]
    assert all(s["samples"] == 3 * 4 * 4 for s in seeds.values())  # resumed to the larger budget
    assert velocity.stat().st_mtime_ns != stamp  # a new checkpoint is evaluated again


def test_each_configuration_is_analysed_with_the_planner_its_flags_train():
    """The study's stability rows come from each configuration's own flags: on the kinematic walker
    (speed = step length / T_d) LS without the regulator lands at the command in one step, the
    stance-referenced regulator shrinks a speed error by ~0.70 per step at T_d = 0.25 s, and the
    hip reading, with no step length of its own, runs away (README, "The regulator")."""
    def kinematic(name):
        return stability(check_definition(name, CONFIGURATIONS[name]))["kinematic"]

    assert kinematic("ls")["factor"] == [0.0, 0.0, 0.0, 0.0]
    regulated = kinematic("ls_regulator")
    assert regulated["factor"][1] == pytest.approx(0.70, abs=0.02)
    assert all(abs(v - 0.5) < 1e-3 for v in regulated["speed_mps"])  # converges to the command
    assert all(abs(v) > 2.0 for v in kinematic("ls_regulator_hip")["speed_mps"])


def test_the_default_study_asks_the_paper_its_questions_as_the_paper_runs_them_and_on_the_defaults():
    """ls_paper: LS with the regulator, no position hold; lipm_paper: no position hold; the
    readings ask both planner pairs first."""
    from footfall.experiments.study.comparison import asked

    assert DEFAULT_CONFIGURATIONS == ("ls_paper", "lipm_paper", "ls", "lipm", "ls_regulator")
    assert CONFIGURATIONS["ls_paper"] == "--planner ls --ls.regulator true --ls.hold-position false"
    assert CONFIGURATIONS["lipm_paper"] == "--planner lipm --lipm.hold-position false"
    ls_paper = check_definition("ls_paper", CONFIGURATIONS["ls_paper"]).planner_config()
    lipm_paper = check_definition("lipm_paper", CONFIGURATIONS["lipm_paper"]).planner_config()
    assert ls_paper.regulator and not ls_paper.hold_position and not lipm_paper.hold_position
    assert check_definition("ls", CONFIGURATIONS["ls"]).planner_config().hold_position
    assert [q[:2] for q in asked(DEFAULT_CONFIGURATIONS)] == [("ls_paper", "lipm_paper"), ("ls", "lipm"),
                                                              ("ls_regulator", "ls")]


def test_a_configuration_with_a_bad_flag_fails_before_any_run(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(["study", "--out", str(out), "--define", "x=--planner ls --ls.kp -3 3", "--configurations", "x"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "footfall study: error: configuration 'x': --ls.kp -3.0 3.0: must be >= 0"
    assert not out.exists()


def test_the_committed_study_renders_from_its_json():
    """report/study/README.md is what its study.json renders to: the paper's questions answered
    first, the paper's figures beside ours, and a walker that runs away shown as diverging."""
    from pathlib import Path

    from footfall.experiments.study.config import config_from_data
    from footfall.experiments.study.markdown import render

    root = Path(__file__).parent.parent / "report" / "study"
    data = json.loads((root / "study.json").read_text())
    text = render(config_from_data(data), data, root)
    assert text == (root / "README.md").read_text(), "`footfall study --out report/study --render` redraws it"
    regulator = ("### LS with its Raibert-type regulator",) if "ls_regulator" in data["configurations"] else ()
    order = [text.index(h) for h in ("## The paper's claims", "### LS against LIPM on the defaults", *regulator,
                                     "### Every other pair", "## Training")]
    assert order == sorted(order)
    assert "| MAE [m/s] | t on the log |" in text and "| 0.0136 / 0.0767 |" in text
    lipm = next(line for line in text.splitlines() if line.startswith("| lipm | 0.48"))
    assert "diverges" in lipm and "e+" not in lipm

