"""PPO hyper-parameters (rsl_rl), as the LIPM baseline unless noted."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from footfall.controller.observations import obs_dim
from footfall.training.precision import PRECISIONS
from footfall.validation import FRACTION, NON_NEGATIVE, POSITIVE, at_least, one_of


@dataclass
class PPOConfig:
    num_steps_per_env: int = 24
    """16 (with 750 iterations, the same 12.3 M samples) takes LS to the walking bar on 0.87x the
    samples at 0.99x the rate, but LIPM on more, and LIPM's bar then flickers on drift
    (docs/notes/2026-12-18-steps-per-environment.md)."""
    max_iterations: int = 500
    """The shipped policies' budget: 12.3 M samples at 1024 x 24; `footfall train` on its defaults
    reproduces them (docs/training.md)."""
    save_interval: int = 25
    """Iterations between checkpoints (written atomically)."""
    hidden_dims: tuple[int, ...] = (256, 256, 256)
    """The actor's hidden layers (the paper's 3 x 256)."""
    critic_hidden_dims: tuple[int, ...] = (256, 256, 256)
    """The critic's (the paper sizes only the policy). It runs only in training, on a third of the
    update's rows: 3 x 128 makes the fp32 update 23 % cheaper, and LS reaches the walking bar on 8 %
    more samples with it, but LIPM learns more slowly (one seed in three passes within the budget)."""
    activation: str = "elu"
    init_noise_std: float = 0.3
    """Baseline 1.0. At 0.3 (x 0.25 rad action scale) the smoothness penalty of the exploration noise
    leaves about 1 step in 7 with a positive reward at the start (at 0.5: 1 in 80), so the clipped
    reward carries a learning signal from the first iteration."""
    learning_rate: float = 1e-3
    schedule: str = "adaptive"
    desired_kl: float = 0.02
    """rsl_rl's adaptive learning rate holds each update's KL divergence between the old and the new
    policy near this target. legged_gym's 0.01 brings the rate to about 4e-4 by iteration 225; at
    0.02 it sits at 1e-3 to 5e-3 while the gait forms, and both planners first pass the walking bar
    on 0.53x-0.54x the samples. Fewer update passes per sample (2 epochs, a swapped mirror) cut as much learning as
    they saved; a longer stride per pass does not."""
    walking_desired_kl: float = 0.01
    """The KL target from the first checkpoint that passes the walking bar on (`--check-every`), and
    from the start when fine-tuning a policy that passed it. At 0.02 throughout, half of LIPM's
    checks after its first pass failed; back at 0.01 the gait is refined rather than moved, and every
    later check of both planners passed. 0 keeps `desired_kl`."""
    num_learning_epochs: int = 3
    """Baseline 5. With the position hold, 3 reach the walking bar on about as few samples, and the
    update, most of an iteration in fp32, costs 40 % less; 2 are a third cheaper again, but with 4
    mini-batches or 8 LS had not passed at 9.2 M samples, where 3 pass at 6.8-8.6 M
    (docs/notes/2026-12-18-fp32-update-levers.md)."""
    num_mini_batches: int = 4
    clip_param: float = 0.2
    entropy_coef: float = 0.01
    gamma: float = 0.99
    lam: float = 0.95
    value_loss_coef: float = 1.0
    max_grad_norm: float = 1.0
    mixed_precision: str = "auto"
    """bf16 autocast in the PPO update (rsl_rl's `use_mixed_precision`): "auto" takes it only where bf16
    is native and measured faster (training/precision.py), "true" or "false" force it. Native, it
    makes the update 2.4-3.8x faster and learns as much per sample; emulated (AVX2), 20x slower."""
    compile_mode: str = ""
    """torch.compile mode for actor and critic ("default", ...); empty: not compiled."""
    symmetry_augmentation: bool = True
    """Append each mini-batch's left-right mirror image (controller/symmetry.py) to it: the update costs
    2x, the samples to the walking bar fall by more (docs/notes/2026-12-13-lipm-from-scratch.md)."""
    symmetry_critic: bool = False
    """With the augmentation, the critic learns from the mirrored half too (rsl_rl's way); false: from
    the original half only, its values repeated for the mirror (training/symmetry_update.py), which
    takes 30 % off the fp32 update."""
    symmetry_loss_coef: float = 0.0
    """Weight of rsl_rl's mirror loss (the policy disagreeing with its mirror image); 0: off."""

    DOMAINS: ClassVar = {
        "num_steps_per_env": (at_least(1),), "max_iterations": (at_least(1),), "save_interval": (at_least(1),),
        "hidden_dims": (at_least(1),), "critic_hidden_dims": (at_least(1),), "init_noise_std": (POSITIVE,),
        "learning_rate": (POSITIVE,),
        "activation": (one_of("elu", "selu", "relu", "crelu", "lrelu", "tanh", "sigmoid", "softplus", "gelu",
                              "swish", "mish", "identity"),),  # rsl_rl's resolve_nn_activation
        "schedule": (one_of("adaptive", "fixed"),), "desired_kl": (POSITIVE,),
        "walking_desired_kl": (NON_NEGATIVE,), "num_learning_epochs": (at_least(1),),
        "num_mini_batches": (at_least(1),), "clip_param": (POSITIVE,), "entropy_coef": (NON_NEGATIVE,),
        "gamma": (FRACTION,), "lam": (FRACTION,), "value_loss_coef": (NON_NEGATIVE,), "max_grad_norm": (POSITIVE,),
        "compile_mode": (one_of("", "default", "reduce-overhead", "max-autotune", "max-autotune-no-cudagraphs"),),
        "symmetry_loss_coef": (NON_NEGATIVE,), "mixed_precision": (one_of(*PRECISIONS),),
    }

    def update_shapes(self, num_joints: int, num_envs: int) -> dict:
        """The update's network shapes, as `precision.update_samples_per_s` and `choose_precision` take
        them: `batch` is the rows of one mini-batch of `num_envs` environments, after symmetry
        augmentation."""
        batch = num_envs * self.num_steps_per_env // self.num_mini_batches * (2 if self.symmetry_augmentation else 1)
        return {"obs_dim": obs_dim(num_joints), "act_dim": num_joints, "hidden_dims": self.hidden_dims,
                "batch": batch, "critic_hidden_dims": self.critic_hidden_dims}

    def rsl_rl_dict(self, mixed_precision: bool) -> dict:
        """The runner-style configuration dict rsl_rl's PPO.construct_algorithm reads, with the
        update's precision as chosen for the machine (training/precision.py)."""
        mlp = {"class_name": "MLPModel", "activation": self.activation, "obs_normalization": True}
        return {
            "num_steps_per_env": self.num_steps_per_env,
            "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
            "multi_gpu": None,
            "algorithm": {
                "class_name": "PPO", "learning_rate": self.learning_rate, "schedule": self.schedule,
                "desired_kl": self.desired_kl, "num_learning_epochs": self.num_learning_epochs,
                "num_mini_batches": self.num_mini_batches, "clip_param": self.clip_param,
                "entropy_coef": self.entropy_coef, "gamma": self.gamma, "lam": self.lam,
                "value_loss_coef": self.value_loss_coef, "max_grad_norm": self.max_grad_norm,
                "use_clipped_value_loss": True, "use_mixed_precision": mixed_precision,
                "symmetry_cfg": self._symmetry_cfg(),
            },
            "actor": {**mlp, "hidden_dims": list(self.hidden_dims),
                      "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": self.init_noise_std,
                                           "std_type": "scalar"}},
            "critic": {**mlp, "hidden_dims": list(self.critic_hidden_dims)},
            "torch_compile_mode": self.compile_mode or None,
        }

    def _symmetry_cfg(self) -> dict | None:
        if not (self.symmetry_augmentation or self.symmetry_loss_coef > 0):
            return None
        from footfall.controller.symmetry import augment_with_mirror

        return {"data_augmentation_func": augment_with_mirror, "use_data_augmentation": self.symmetry_augmentation,
                "use_mirror_loss": self.symmetry_loss_coef > 0, "mirror_loss_coeff": self.symmetry_loss_coef}
