"""`footfall study`'s runs: seed by seed, budget by budget, continued from another study, kept lean when
finished, and bad options refused before anything is written."""

import hashlib
import json
from pathlib import Path

import pytest
import torch

from footfall.cli import main

TINY = ("--num-envs 4 --ppo.num-steps-per-env 4 --ppo.num-mini-batches 1 --ppo.num-learning-epochs 1 "
        "--check-every 0")


def test_seeds_train_seed_by_seed_and_a_finished_run_keeps_its_policy_alone(tmp_path, capsys):
    out = tmp_path / "study"
    args = ["study", "--out", str(out), "--define", f"a=--planner ls {TINY}", "--define", f"b=--planner lipm {TINY}",
            "--configurations", "a", "b", "--seeds", "3,0", "--iterations", "2", "--experiments", "velocity",
            "--quick", "--workers", "1"]
    assert main(args) == 0
    started = [line.split(":")[0] for line in capsys.readouterr().out.splitlines() if "from scratch" in line]
    assert started == ["training a seed 3", "training b seed 3", "training a seed 0", "training b seed 0"]
    run = out / "a" / "seed_3"
    ckpt = torch.load(run / "checkpoint.pt", weights_only=True)
    assert set(ckpt) == {"format", "meta", "actor_state_dict"}  # no critic, no optimiser
    assert ckpt["meta"]["ppo"]["mixed_precision"] == "false"  # every seed's update in fp32, whatever the CPU
    assert (run / "progress.jsonl.gz").is_file() and not (run / "progress.jsonl").exists()
    velocity = json.loads((run / "eval_pybullet" / "velocity.json").read_text())
    assert velocity["policy_sha256"] == hashlib.sha256((run / "checkpoint.pt").read_bytes()).hexdigest()
    assert main(["curves", str(run), "--out", str(tmp_path / "curves.png")]) == 0  # reads the compressed log
    # more training for a run that kept no training state: one line before anything is written
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    assert main(args[:-7] + ["--iterations", "3", "--experiments", "velocity", "--quick"]) == 2
    assert "kept lean at 2 iterations" in capsys.readouterr().err
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before


def test_a_longer_budget_goes_on_from_another_study_and_evaluates_at_each_budget(tmp_path):
    first, longer = tmp_path / "first", tmp_path / "longer"
    common = ["--define", f"tiny=--planner ls {TINY}", "--configurations", "tiny", "--seeds", "0-1",
              "--experiments", "velocity", "--quick", "--workers", "1"]
    assert main(["study", "--out", str(first), "--keep-training-state", "--iterations", "2", *common]) == 0
    assert main(["study", "--out", str(longer), "--iterations", "4", "--evaluate-at", "2", "3",
                 "--continue-from", str(first), *common]) == 0
    data = json.loads((longer / "study.json").read_text())
    assert data["budgets"] == [2, 3, 4] and data["continued_from"] == str(first)
    seed = data["configurations"]["tiny"]["seeds"]["0"]
    assert seed["samples"] == 4 * 4 * 4 and set(seed["at_iterations"]) == {"2", "3"}
    ours = json.loads((longer / "tiny" / "seed_0" / "iteration_2" / "eval_pybullet" / "velocity.json").read_text())
    theirs = json.loads((first / "tiny" / "seed_0" / "eval_pybullet" / "velocity.json").read_text())
    assert ours["summary"] == theirs["summary"] == seed["at_iterations"]["2"]["velocity"]  # counted, not run again
    at_3 = torch.load(longer / "tiny" / "seed_0" / "iteration_3" / "checkpoint.pt", weights_only=True)
    assert at_3["meta"]["iterations"] == 3 and "optimizer_state_dict" not in at_3
    assert torch.load(first / "tiny" / "seed_0" / "checkpoint.pt", weights_only=True)["meta"]["iterations"] == 2


@pytest.mark.parametrize("flags, words", [
    (["--seeds", "0,0"], "seed 0 is given twice"),
    (["--seeds", "0-2,1"], "seed 1 is given twice"),
    (["--seeds=-1,2"], "seeds are whole numbers >= 0"),
    (["--seeds", "5"], "at least two seeds"),
    (["--configurations", "lsx"], "--configurations lsx: not built in"),
    (["--iterations", "10", "--evaluate-at", "20"], "--evaluate-at 20: must be above 0 and below --iterations 10"),
    (["--iterations", "10", "--evaluate-at", "10"], "--evaluate-at 10: must be above 0 and below --iterations 10"),
    (["--iterations", "10", "--evaluate-at", "4", "4"], "--evaluate-at 4: given twice"),
    (["--continue-from", "nowhere"], "--continue-from nowhere: no study.json there"),
])
def test_bad_study_options_are_one_line_exit_2_and_nothing_written(tmp_path, capsys, flags, words):
    out = tmp_path / "study"
    with pytest.raises(SystemExit) as exit_:
        code = main(["study", "--out", str(out), *flags])
        raise SystemExit(code)
    err = capsys.readouterr().err.strip()
    assert exit_.value.code == 2 and words in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_a_budget_below_a_runs_own_iterations_is_refused_and_a_run_kept_lean_later_is_not_evaluated_again(
        tmp_path, capsys):
    """A run's evaluations name the checkpoint's sha256; keeping the run lean re-stamps them with the lean
    file's (the same actor), so the study reuses them."""
    from footfall.training.run_files import keep_lean

    out = tmp_path / "study"
    args = ["study", "--out", str(out), "--define", f"tiny=--planner ls {TINY}", "--configurations", "tiny",
            "--keep-training-state", "--seeds", "0-1", "--iterations", "3", "--experiments", "velocity", "--quick",
            "--workers", "1"]
    assert main(args) == 0
    capsys.readouterr()
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    assert main(args[:-7] + ["--iterations", "2", "--experiments", "velocity", "--quick"]) == 2
    assert "--iterations 2: below tiny seed 0's own 3 iterations" in capsys.readouterr().err
    assert main(args[:-7] + ["--iterations", "4", "--evaluate-at", "2", "--experiments", "velocity",
                             "--quick"]) == 2
    assert "--evaluate-at 2: below tiny seed 0's own 3 iterations" in capsys.readouterr().err
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before

    run = out / "tiny" / "seed_0"
    full = torch.load(run / "checkpoint.pt", weights_only=True)
    velocity = run / "eval_pybullet" / "velocity.json"
    assert keep_lean(run) and not keep_lean(run)
    lean = torch.load(run / "checkpoint.pt", weights_only=True)
    assert all(torch.equal(full["actor_state_dict"][k], v) for k, v in lean["actor_state_dict"].items())
    assert json.loads(velocity.read_text())["policy_sha256"] == hashlib.sha256(
        (run / "checkpoint.pt").read_bytes()).hexdigest()
    stamp = velocity.stat().st_mtime_ns
    assert main(args) == 0
    assert velocity.stat().st_mtime_ns == stamp  # reused, not run again


def _alive(pid: int) -> bool:
    try:
        state = open(f"/proc/{pid}/stat").read().split(")")[-1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


def _command_line(pid: str) -> str:
    """A process's command line; empty once it has gone (between listing /proc and reading it)."""
    try:
        return Path("/proc", pid, "cmdline").read_bytes().decode(errors="replace")
    except (FileNotFoundError, ProcessLookupError):
        return ""


def test_a_kill_stops_the_study_and_its_training_run_which_saves(tmp_path):
    """SIGTERM to the study's process alone (a batch scheduler, `kill`): its training run stops too,
    saving its checkpoint, and the study says how to go on, exit 130."""
    import subprocess
    import sys
    import time

    from footfall.controller.policy import read_checkpoint

    out = tmp_path / "study"
    proc = subprocess.Popen([sys.executable, "-m", "footfall.cli", "study", "--out", str(out), "--define",
                             f"a=--planner ls {TINY}", "--configurations", "a", "--seeds", "0,1",
                             "--iterations", "1000", "--experiments", "velocity", "--quick", "--workers", "1"],
                            stdout=subprocess.PIPE, text=True)
    log, end = out / "a" / "seed_0" / "train.log", time.monotonic() + 120
    while not (log.is_file() and any(line.startswith("it ") for line in log.read_text().splitlines())):
        assert time.monotonic() < end and proc.poll() is None, "the first run never reached its first iteration"
        time.sleep(0.5)
    child = next(int(p.name) for p in Path("/proc").iterdir() if p.name.isdigit() and _alive(int(p.name))
                 and str(out / "a" / "seed_0") in _command_line(p.name))
    proc.terminate()
    stdout = proc.communicate(timeout=120)[0]
    assert proc.returncode == 130 and "run the same command again to go on" in stdout
    assert not _alive(child)
    assert read_checkpoint(out / "a" / "seed_0" / "checkpoint.pt")["meta"]["iterations"] >= 1
