"""Trained policies on disk: one checkpoint file holds the weights, the observation normaliser and
the metadata needed to run them (planner, observation layout, rates, gains, command ranges).

Checkpoints are written atomically (temporary file, then rename), so an interrupted save never
leaves a broken file behind.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import torch
from rsl_rl.models import MLPModel
from tensordict import TensorDict

from footfall.controller.observations import LAYOUT_ID, OBS_DIM
from footfall.robot import constants as C

FORMAT = "footfall-checkpoint-v1"


class PolicyError(Exception):
    """A checkpoint that cannot be used: missing, corrupt, or built for other code."""


def save_atomic(obj: dict, path: Path) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        torch.save(obj, tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def read_checkpoint(path: str | Path) -> dict:
    """Load a checkpoint and check it matches this code's observation layout and actions."""
    path = Path(path)
    if not path.is_file():
        raise PolicyError(f"checkpoint not found: {path}")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # torch raises many types for a damaged file
        raise PolicyError(f"cannot read checkpoint {path}: {type(err).__name__}") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT or "meta" not in ckpt:
        raise PolicyError(f"{path} is not a footfall checkpoint")
    meta = ckpt["meta"]
    if meta.get("obs_layout") != LAYOUT_ID:
        raise PolicyError(f"{path} was trained with another observation layout ({meta.get('obs_layout', '?')[:40]}...)")
    if meta.get("joints") != list(C.LEG_JOINTS):
        raise PolicyError(f"{path} was trained for other joints")
    return ckpt


def build_actor(hidden_dims, activation: str, init_std: float | None = None) -> MLPModel:
    obs = TensorDict({"policy": torch.zeros(1, OBS_DIM)}, batch_size=[1])
    dist = None if init_std is None else {"class_name": "GaussianDistribution", "init_std": init_std,
                                          "std_type": "scalar"}
    return MLPModel(obs, {"actor": ["policy"]}, "actor", C.NUM_JOINTS, list(hidden_dims), activation,
                    obs_normalization=True, distribution_cfg=dist)


@dataclass
class Policy:
    """A trained policy: `act(obs (N, OBS_DIM)) -> actions (N, 10)`, deterministic."""

    net: torch.nn.Module
    meta: dict

    @property
    def planner(self) -> str:
        return self.meta["planner"]

    @torch.inference_mode()
    def act(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)


def load_policy(path: str | Path) -> Policy:
    ckpt = read_checkpoint(path)
    meta = ckpt["meta"]
    actor = build_actor(meta["ppo"]["hidden_dims"], meta["ppo"]["activation"], meta["ppo"]["init_noise_std"])
    try:
        actor.load_state_dict(ckpt["actor_state_dict"])
    except (RuntimeError, KeyError) as err:
        raise PolicyError(f"{path}: weights do not match the recorded network ({type(err).__name__})") from None
    net = actor.as_jit().eval()  # normaliser + MLP, no distribution
    return Policy(net=net, meta=meta)
