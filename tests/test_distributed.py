"""Data-parallel training (training/distributed.py): two processes end with identical networks,
and only rank 0 writes the checkpoint."""

import torch

from footfall.task.config import TaskConfig
from footfall.training.distributed import spawn
from footfall.training.ppo_config import PPOConfig


def _train_and_dump(rank, run_dir, out_dir):
    import signal

    import footfall.training.train as T

    sigint_at_start = signal.getsignal(signal.SIGINT)
    written = []
    real_save = T.save_atomic
    T.save_atomic = lambda obj, path: (written.append(str(path)), real_save(obj, path))
    trainer = T.Trainer(TaskConfig(num_envs=32, seed=4), PPOConfig(num_steps_per_env=8, num_mini_batches=2),
                        run_dir, rank=rank)
    trainer.learn(2, log=lambda _: None)
    torch.save({"actor": trainer.alg.actor.state_dict(), "critic": trainer.alg.critic.state_dict(),
                "written": written, "num_envs": trainer.env.num_envs,
                "sigint_ignored_at_start": sigint_at_start == signal.SIG_IGN}, out_dir / f"rank{rank.rank}.pt")


def test_two_processes_keep_identical_networks_and_write_one_checkpoint(tmp_path):
    run_dir = tmp_path / "run"
    spawn(_train_and_dump, 2, run_dir, tmp_path)
    r0, r1 = (torch.load(tmp_path / f"rank{r}.pt") for r in (0, 1))
    assert r0["num_envs"] == r1["num_envs"] == 16  # the run's 32 environments, shared out
    # a Ctrl-C during their start-up (imports) is no traceback in each: they take it once ready to save
    assert r0["sigint_ignored_at_start"] and r1["sigint_ignored_at_start"]
    for net in ("actor", "critic"):
        assert r0[net].keys() == r1[net].keys()
        for key in r0[net]:
            torch.testing.assert_close(r0[net][key], r1[net][key], rtol=0, atol=0, msg=f"{net}.{key}")
    assert any("normalizer" in k for k in r0["actor"]), "the observation normaliser is compared too"
    assert r1["written"] == [] and r0["written"] == [str(run_dir / "checkpoint.pt")]
    ckpt = torch.load(run_dir / "checkpoint.pt", weights_only=False)
    assert ckpt["meta"]["samples"] == 2 * 32 * 8 and ckpt["meta"]["procs"] == 2
    assert ckpt["meta"]["task"]["num_envs"] == 32
