"""Faults end in one line and lose nothing: two writers on one folder, a killed training process,
a full disk, memory exhausted, Ctrl-C during start-up, and a world whose model keeps failing."""

import errno
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import torch

from footfall.cli import main
from footfall.errors import RunError
from footfall.io import LOCK_FILE, append_line, sole_writer, write_atomic
from footfall.task.config import TaskConfig
from footfall.training.ppo_config import PPOConfig
from footfall.training.train import CHECKPOINT, Trainer

# a few seconds of training: 4 robots, 4 steps, one epoch, a checkpoint every iteration
TRAIN = ["--num-envs", "4", "--num-threads", "1", "--check-every", "0", "--ppo.num-steps-per-env", "4",
         "--ppo.num-mini-batches", "1", "--ppo.num-learning-epochs", "1", "--ppo.save-interval", "1",
         "--ppo.mixed-precision", "false"]


@pytest.fixture
def handlers():
    """`footfall train` installs its SIGINT and SIGTERM handlers for the process: put pytest's back."""
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for s, handler in saved.items():
        signal.signal(s, handler)


def _files(root):
    return {p: p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    run = tmp_path_factory.mktemp("faults") / "run"
    Trainer(TaskConfig(num_envs=4, num_threads=1), PPOConfig(num_steps_per_env=4, num_mini_batches=1,
                                                            num_learning_epochs=1), run).learn(1, log=lambda _: None)
    return run


def test_a_second_writer_is_refused_naming_the_holder_and_a_dead_holder_holds_nothing(run_dir, tmp_path, capsys):
    study, report = tmp_path / "study", tmp_path / "report"
    code = ("import sys, time; from footfall.io import sole_writer\n"
            "with sole_writer(sys.argv[1], '--run-dir'), sole_writer(sys.argv[2], '--out'), "
            "sole_writer(sys.argv[3], '--out'):\n    print('held', flush=True); time.sleep(60)")
    holder = subprocess.Popen([sys.executable, "-c", code, str(run_dir), str(study), str(report)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        before = _files(run_dir)
        for argv, held in ((["train", "--run-dir", str(run_dir), "--resume", *TRAIN], f"--run-dir {run_dir}"),
                           (["study", "--out", str(study)], f"--out {study}"),
                           (["report", "--resume", "--out", str(report)], f"--out {report}")):
            assert main(argv) == 2
            assert f"{held}: in use by process {holder.pid}" in _one_line(capsys)
        assert _files(run_dir) == before  # no progress row, no checkpoint touched
        assert [p.name for p in (*study.iterdir(), *report.iterdir())] == [LOCK_FILE, LOCK_FILE]
    finally:
        holder.kill()  # SIGKILL: no clean-up runs, its lock file stays behind
        holder.wait()
    assert (run_dir / LOCK_FILE).read_text().strip() == str(holder.pid)
    with sole_writer(run_dir, "--run-dir"):  # the OS released the dead holder's lock
        assert (run_dir / LOCK_FILE).read_text().strip() == str(os.getpid())
    assert not (run_dir / LOCK_FILE).exists()


def test_a_killed_training_process_ends_the_run_in_one_line_and_resume_goes_on(tmp_path, capsys, handlers):
    run = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "footfall.cli", "train", "--procs", "2", "--iterations", "1000",
                             "--run-dir", str(run), *TRAIN], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in proc.stdout:
        if line.startswith("it     2"):  # iteration 1 is saved
            break
    assert (run / LOCK_FILE).read_text().strip() == str(proc.pid)  # the run holds its directory
    workers = [p for p in map(int, filter(str.isdigit, os.listdir("/proc"))) if _parent(p) == proc.pid
               and "spawn_main" in _cmdline(p)]
    assert len(workers) == 2
    rank1 = max(workers, key=lambda pid: (_start_time(pid), pid))  # started second
    os.kill(rank1, signal.SIGKILL)
    killed = time.monotonic()
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - killed < 20  # rank 0 stopped, saved and left: no hang
    assert proc.returncode == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "process 1 of 2 was killed by SIGKILL" in lines[0]
    assert f"{run / CHECKPOINT} (iteration " in lines[0] and "--resume" in lines[0]
    from footfall.controller.policy import read_checkpoint
    saved = read_checkpoint(run / CHECKPOINT)["meta"]["iterations"]
    assert f"(iteration {saved})" in lines[0] and not (run / LOCK_FILE).exists()
    assert main(["train", "--run-dir", str(run), "--resume", "--iterations", "1", *TRAIN]) == 0
    assert read_checkpoint(run / CHECKPOINT)["meta"]["iterations"] == saved + 1


def _stat(pid):
    with open(f"/proc/{pid}/stat") as f:
        return f.read().rsplit(")", 1)[1].split()


def _parent(pid):
    try:
        return int(_stat(pid)[1])
    except OSError:
        return None


def _start_time(pid):
    return int(_stat(pid)[19])


def _cmdline(pid):
    try:
        with open(f"/proc/{pid}/cmdline") as f:
            return f.read()
    except OSError:
        return ""


def _enospc(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_disk_at_a_checkpoint_is_one_line_and_keeps_the_last_one(run_dir, tmp_path, capsys, handlers,
                                                                       monkeypatch):
    import shutil
    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    before = _files(run)
    real_save = torch.save

    def half_then_full(obj, path, *args, **kwargs):
        real_save(obj, path, *args, **kwargs)
        with open(path, "r+b") as f:
            f.truncate(1000)  # what fitted
        _enospc()

    monkeypatch.setattr(torch, "save", half_then_full)
    assert main(["train", "--run-dir", str(run), "--resume", "--iterations", "3", *TRAIN]) == 1
    line = _one_line(capsys)
    size = (run_dir / CHECKPOINT).stat().st_size  # the earlier checkpoint's: about this one's
    assert f"no space left on the disk for {run / CHECKPOINT}: it needs about {size / 2**20:.1f} MiB" in line
    assert "as it was" in line
    def kept(files):  # TensorBoard opens an event file of its own each run
        return {p: b for p, b in files.items() if "tb" not in p.relative_to(run).parts}
    assert kept(_files(run)) == kept(before)  # the checkpoint and the progress rows as they were, no .tmp


def test_a_writer_in_cpp_that_meets_a_full_disk_is_the_same_error(tmp_path, monkeypatch):
    """torch's zip writer reports a short write as its own RuntimeError ("unexpected pos"): the
    disk itself is asked whether it is full."""
    path = tmp_path / "checkpoint.pt"
    path.write_bytes(b"the earlier one")

    def short_write(tmp):
        with open(tmp, "wb") as f:
            f.write(b"x" * 5000)
        raise RuntimeError("[enforce fail at inline_container.cc:672] . unexpected pos 4992 vs 4915")

    monkeypatch.setattr(os, "posix_fallocate", _enospc)
    with pytest.raises(RunError, match=r"needs more than the 4\.9 KiB that fitted"):
        write_atomic(path, short_write)
    assert path.read_bytes() == b"the earlier one" and list(tmp_path.iterdir()) == [path]
    monkeypatch.undo()  # with room on the disk, the writer's own error is a bug: its traceback stays
    with pytest.raises(RuntimeError, match="unexpected pos"):
        write_atomic(path, short_write)


def test_a_row_cut_short_by_a_full_disk_is_taken_back(tmp_path):
    path = tmp_path / "progress.jsonl"
    path.write_text('{"iteration": 1}\n')

    class HalfFull:  # writes half the row, then the disk is full
        def __init__(self, f):
            self.f, self.name = f, f.name

        def fileno(self):
            return self.f.fileno()

        def write(self, data):
            self.f.write(bytes(data[: len(data) // 2]))
            _enospc()

    with open(path, "ab", buffering=0) as f:
        with pytest.raises(RunError, match=f"for {path}: it needs 17 B"):
            append_line(HalfFull(f), '{"iteration": 2}\n')
        append_line(f, '{"iteration": 3}\n')
    assert path.read_text() == '{"iteration": 1}\n{"iteration": 3}\n'


@pytest.mark.parametrize("error", [MemoryError("std::bad_alloc"),
                                   RuntimeError("[enforce fail at alloc_cpu.cpp:117] . DefaultCPUAllocator: "
                                                "can't allocate memory: you tried to allocate 80000000000 bytes")])
def test_memory_running_out_is_one_line(tmp_path, capsys, handlers, monkeypatch, error):
    from footfall.task.env import WalkingEnv

    def exhausted(*args, **kwargs):
        raise error

    monkeypatch.setattr(WalkingEnv, "__init__", exhausted)
    assert main(["train", "--run-dir", str(tmp_path / "run"), *TRAIN]) == 1
    assert "footfall train: error: out of memory" in _one_line(capsys)
    assert not (tmp_path / "run").exists()  # the folder made for the run went with its lock


def test_ctrl_c_while_the_commands_are_imported_is_one_line(capsys, monkeypatch):
    import footfall.commands.train

    def interrupted(sub):
        raise KeyboardInterrupt

    monkeypatch.setattr(footfall.commands.train, "add_parser", interrupted)
    try:
        code = main(["train"])
    except KeyboardInterrupt:
        pytest.fail("Ctrl-C during start-up escaped as a traceback")
    assert code == 130
    assert _one_line(capsys) == "footfall: interrupted"


def test_a_world_whose_model_keeps_failing_is_named_once_and_taken_out(tmp_path):
    trainer = Trainer(TaskConfig(num_envs=4, num_threads=1), PPOConfig(num_steps_per_env=8, num_mini_batches=1,
                                                                      num_learning_epochs=1), tmp_path / "run")
    sim = trainer.env.sim
    sim._friction[1, :, 0] = np.nan  # a randomised friction gone bad, for good
    sim.batch.set_const()
    lines = []
    last = trainer.learn(2, log=lines.append)
    faults = [line for line in lines if "taken out" in line]
    assert faults == ["world 1 taken out of training: its simulation fails again right after every reset; "
                      "its model's geom_friction is not finite"]
    assert last["metrics/nonfinite_resets"] == 0  # the second iteration no longer resets it
    assert trainer.env.retired.tolist() == [False, True, False, False]
