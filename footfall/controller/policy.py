"""Trained policies on disk: one checkpoint file holds the weights, the observation normaliser and
the metadata needed to run them (planner, observation layout, rates, gains, command ranges).

Checkpoints are written atomically (footfall.io), so an interrupted save never leaves a broken file.
"""

from __future__ import annotations

import dataclasses
import json
import pickle
from dataclasses import dataclass
from pathlib import Path

import torch
from rsl_rl.models import MLPModel
from tensordict import TensorDict
from torch.torch_version import TorchVersion

from footfall.controller.controller import CommandRanges, ControllerConfig
from footfall.controller.observations import LAYOUT_ID, OBS_DIM
from footfall.errors import ConfigError, PolicyError
from footfall.io import write_atomic
from footfall.planners import PLANNERS, planner_config_class, planner_reading
from footfall.robot import constants as C
from footfall.sim.physics import PhysicsConfig
from footfall.validation import check_config

FORMAT = "footfall-checkpoint-v1"


def save_atomic(obj: dict, path: Path) -> None:
    write_atomic(path, lambda tmp: torch.save(obj, tmp))


def read_checkpoint(path: str | Path) -> dict:
    """Load a checkpoint and check it matches this code's observation layout and actions."""
    path = Path(path)
    if not path.is_file():
        raise PolicyError(f"checkpoint not found: {path}")
    try:
        # weights_only: tensors and plain data, never code from the file. TorchVersion is the one
        # class earlier checkpoints hold (their meta["torch"]); it is a str.
        with torch.serialization.safe_globals([TorchVersion]):
            ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        if "unsupported global" in str(err).lower():  # torch's words for a class it would not build
            raise PolicyError(f"refused {path}: it holds Python objects, not only tensors and data "
                              f"(footfall writes no such file; loading it could run its code)") from None
        raise PolicyError(f"cannot read checkpoint {path}: {type(err).__name__}") from None
    except Exception as err:  # torch raises many types for a damaged file
        raise PolicyError(f"cannot read checkpoint {path}: {type(err).__name__}") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT or not isinstance(ckpt.get("meta"), dict):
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

    def controller_config(self) -> ControllerConfig:
        """The control rate, action scaling and command ranges the policy was trained with."""
        m, r = self.meta, self.meta["command_ranges"]
        ranges = CommandRanges(tuple(r["vx_mps"]), tuple(r["vy_mps"]), tuple(r["step_duration_s"]))
        return ControllerConfig(control_dt_s=m["control_dt_s"], action_scale_rad=m["action_scale_rad"],
                                action_clip=m["action_clip"], ranges=ranges)

    def planner_config(self, overrides: dict | None = None):
        """The planner's config as trained (`meta["planner_config"]`; policies from before it was
        recorded used the defaults and `meta["ls_regulator"]`), with `overrides` (field -> value)
        replaced: an evaluation's explicit choice, never written back into the metadata."""
        cls = planner_config_class(self.planner)
        recorded = self.meta.get("planner_config")
        if recorded is None:
            recorded = {"regulator": self.meta["ls_regulator"]} if self.planner == "ls" else {}
        recorded = {"hold_position": False, **recorded}  # policies from before the hold trained without it
        cfg = cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in recorded.items()})
        return dataclasses.replace(cfg, **(overrides or {}))

    def physics_config(self) -> PhysicsConfig:
        """Simulation settings and PD gains of training."""
        return PhysicsConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in self.meta["physics"].items()})

    @torch.inference_mode()
    def act(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)


def training_cost(meta: dict) -> dict:
    """Iterations, samples and wall-clock seconds of a policy's whole training: its own run plus
    the runs it was fine-tuned from (`init_from`, recursively)."""
    total = {k: meta.get(k, 0) for k in ("iterations", "samples", "wall_clock_s")}
    parent = meta.get("init_from")
    if parent:
        for k, v in training_cost(parent).items():
            total[k] += v
    return total


def load_policy(path: str | Path) -> Policy:
    return policy_from_checkpoint(read_checkpoint(path), path)


def policy_from_checkpoint(ckpt: dict, source: str | Path) -> Policy:
    """The deterministic policy of a checkpoint dict (read from disk, or a training run's current
    state); `source` names it in errors."""
    meta = ckpt["meta"]
    if meta.get("planner") not in PLANNERS:
        raise PolicyError(f"{source}: unknown planner {meta.get('planner')!r} in its metadata")
    try:
        actor = build_actor(meta["ppo"]["hidden_dims"], meta["ppo"]["activation"], meta["ppo"]["init_noise_std"])
        actor.load_state_dict(ckpt["actor_state_dict"])
    except (RuntimeError, KeyError, TypeError, ValueError) as err:
        raise PolicyError(f"{source}: weights do not match the recorded network ({type(err).__name__})") from None
    if meta.get("planner_reading") != planner_reading(meta["planner"]):
        raise PolicyError(f"{source} was trained on another reading of the {meta['planner']} planner "
                          f"({meta.get('planner_reading', 'an earlier one')}); this footfall implements "
                          f"{planner_reading(meta['planner'])!r}")
    policy = Policy(net=actor.as_jit().eval(), meta=meta)  # normaliser + MLP, no distribution
    try:
        check_config(policy.controller_config())
        check_config(policy.physics_config(), "physics.")
        check_config(policy.planner_config(), f"{policy.planner}.")
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise PolicyError(f"{source}: metadata does not match this version of footfall ({err!r})") from None
    except ConfigError as err:
        raise PolicyError(f"{source}: metadata out of range: {err}") from None
    return policy


def export_policy(checkpoint: str | Path, out_dir: str | Path, onnx: bool = False) -> list[Path]:
    """Write what inference needs (actor weights, normaliser, metadata) as out_dir/policy.pt, the
    metadata as out_dir/policy.json for people and tools, and with `onnx` out_dir/policy.onnx: the
    deterministic actor with the observation normaliser folded in, input "obs" (B, OBS_DIM) in
    the layout of controller/observations.py, output "actions" (B, 10), what a robot's C++
    controller loads. Returns the paths written."""
    ckpt = read_checkpoint(checkpoint)
    out_dir = Path(out_dir)
    path = out_dir / "policy.pt"
    save_atomic({"format": FORMAT, "meta": ckpt["meta"], "actor_state_dict": ckpt["actor_state_dict"]}, path)
    written = [path]
    if onnx:
        written.append(_export_onnx(ckpt, out_dir / "policy.onnx"))
    meta_path = out_dir / "policy.json"
    write_atomic(meta_path, lambda tmp: Path(tmp).write_text(json.dumps(ckpt["meta"], indent=2, default=str) + "\n"))
    load_policy(path)
    return written + [meta_path]


def _export_onnx(ckpt: dict, path: Path) -> Path:
    import warnings

    meta = ckpt["meta"]
    actor = build_actor(meta["ppo"]["hidden_dims"], meta["ppo"]["activation"], meta["ppo"]["init_noise_std"])
    actor.load_state_dict(ckpt["actor_state_dict"])
    module = actor.as_onnx(verbose=False).eval()  # rsl_rl: normaliser + MLP + deterministic output

    def write(tmp):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # the TorchScript exporter: no onnxscript needed
            torch.onnx.export(module, (torch.zeros(1, OBS_DIM),), tmp, input_names=["obs"], output_names=["actions"],
                              dynamic_axes={"obs": {0: "batch"}, "actions": {0: "batch"}}, dynamo=False)
    return write_atomic(path, write)
