"""Left-right symmetry in the PPO update at the cost it needs (rsl_rl's extension, trimmed).

rsl_rl's `Symmetry` with data augmentation doubles every mini-batch for the actor and the critic,
then runs the actor once more over the doubled batch for a mirror loss that is only logged when
its weight is 0. On a CPU without native bf16 that is 2.5 actor-and-critic passes per sample
where one pass learns the policy's symmetry. Here:
- the logging-only pass is skipped (the learning is unchanged to the bit);
- the mirror loss, when on, reuses the means the PPO loss has just computed;
- with `mirror_critic` off, the critic learns from the original half only and its values are
  repeated for the mirrored half: by symmetry the mirrored state has the same value, which the
  rollouts of both feet already teach it, and the critic's share of the update halves.
"""

from __future__ import annotations

import types

import torch
from rsl_rl.extensions import Symmetry
from torch import Tensor

from footfall.controller.symmetry import mirror_action, mirror_observation


class LeanSymmetry(Symmetry):
    def __init__(self, base: Symmetry, critic: torch.nn.Module, mirror_critic: bool):
        super().__init__(base.env, base.data_augmentation_func, base.use_data_augmentation, base.use_mirror_loss,
                         base.mirror_loss_coeff)
        self._critic_halves = False
        if base.use_data_augmentation and not mirror_critic:
            self._wrap_critic(critic)

    def _wrap_critic(self, critic: torch.nn.Module) -> None:
        forward, owner = critic.forward, self

        def original_half(_self, obs, *args, **kwargs):
            if not owner._critic_halves:
                return forward(obs, *args, **kwargs)
            owner._critic_halves = False
            n = obs.batch_size[0] // 2
            return forward(obs[:n], *args, **kwargs).repeat(2, 1)

        critic.forward = types.MethodType(original_half, critic)  # the state dict stays the critic's own

    def augment_batch(self, batch, original_batch_size: int) -> None:
        super().augment_batch(batch, original_batch_size)
        self._critic_halves = self.use_data_augmentation  # the next critic call is this mini-batch's

    def compute_loss(self, actor, batch, original_batch_size: int) -> Tensor:
        if not self.use_mirror_loss:
            return torch.zeros((), device=actor.output_mean.device)
        means = actor.output_mean
        if self.use_data_augmentation:  # the actor's last pass covered both halves
            own, mirrored = means[:original_batch_size], means[original_batch_size:]
        else:
            robot = self.env.robot
            own, mirrored = means, actor(batch.observations.apply(lambda o: mirror_observation(o, robot)))
        return torch.nn.functional.mse_loss(mirrored, mirror_action(own, self.env.robot).detach())
