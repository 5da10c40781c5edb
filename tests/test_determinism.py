"""Two runs with the same seed, the same thread count and the same update precision write the same
checkpoint, bit for bit (docs/training.md, "Determinism"). The precision is fixed here: "auto" on a
CPU with native bf16 times both and takes the faster, and at this tiny size they are close enough
for the choice to flip from one run to the next."""

import dataclasses

import pytest
import torch

from footfall.training.precision import cpu_has_native_bf16

from footfall.task.config import TaskConfig
from footfall.training.ppo_config import PPOConfig
from footfall.training.train import CHECKPOINT, Trainer

TINY = PPOConfig(num_steps_per_env=8, num_mini_batches=2, num_learning_epochs=2, save_interval=1,
                 mixed_precision="false")


def _train(run_dir, seed: int, ppo: PPOConfig = TINY) -> dict:
    Trainer(TaskConfig(num_envs=8, num_threads=1, seed=seed), ppo, run_dir).learn(2, log=lambda _: None)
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


@pytest.mark.parametrize("precision", ["false", "true"])
def test_the_same_seed_gives_the_same_checkpoint_and_another_seed_another(tmp_path, precision):
    if precision == "true" and not cpu_has_native_bf16(torch.backends.cpu.get_cpu_capability()):
        pytest.skip("the bf16 update is timed only where the CPU has native bf16")
    ppo = dataclasses.replace(TINY, mixed_precision=precision)
    a, b, c = (_tensors(_train(tmp_path / name, seed, ppo)) for name, seed in (("a", 1), ("b", 1), ("c", 2)))
    assert a.keys() == b.keys() and len(a) > 20
    assert [k for k in a if not torch.equal(a[k], b[k])] == []
    assert any(not torch.equal(a[k], c[k]) for k in a)
