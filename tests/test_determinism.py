"""Two runs with the same seed and the same thread count write the same checkpoint, bit for bit
(docs/training.md, "Determinism")."""

import torch

from footfall.task.config import TaskConfig
from footfall.training.ppo_config import PPOConfig
from footfall.training.train import CHECKPOINT, Trainer

TINY = PPOConfig(num_steps_per_env=8, num_mini_batches=2, num_learning_epochs=2, save_interval=1)


def _train(run_dir, seed: int) -> dict:
    Trainer(TaskConfig(num_envs=8, num_threads=1, seed=seed), TINY, run_dir).learn(2, log=lambda _: None)
    return torch.load(run_dir / CHECKPOINT, map_location="cpu", weights_only=True)


def _tensors(ckpt: dict) -> dict[str, torch.Tensor]:
    out = {}

    def walk(value, path):
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, f"{path}.{k}")
        elif isinstance(value, torch.Tensor):
            out[path] = value
    for key in ("actor_state_dict", "critic_state_dict", "optimizer_state_dict", "curriculum"):
        walk(ckpt[key], key)
    return out


def test_the_same_seed_gives_the_same_checkpoint_and_another_seed_another(tmp_path):
    a, b, c = (_tensors(_train(tmp_path / name, seed)) for name, seed in (("a", 1), ("b", 1), ("c", 2)))
    assert a.keys() == b.keys() and len(a) > 20
    assert [k for k in a if not torch.equal(a[k], b[k])] == []
    assert any(not torch.equal(a[k], c[k]) for k in a)
