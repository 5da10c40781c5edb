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

from footfall.controller.controller import ControllerConfig
from footfall.controller.observations import layout_id, obs_dim
from footfall.controller.policy_meta import PolicyMeta
from footfall.errors import ConfigError, PolicyError, RobotError
from footfall.io import write_atomic
from footfall.planners import PLANNERS, planner_config_class, planner_reading
from footfall.robot.spec import ROBOTS_DIR, RobotSpec, load_robot
from footfall.sim.physics import PhysicsConfig
from footfall.validation import check_config

FORMAT = "footfall-checkpoint-v1"


def save_atomic(obj: dict, path: Path) -> None:
    write_atomic(path, lambda tmp: torch.save(obj, tmp))


def read_checkpoint(path: str | Path) -> dict:
    """Load a checkpoint file (its robot is checked by `checkpoint_robot`)."""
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
    return ckpt


def robot_record(robot: RobotSpec) -> dict:
    """What a checkpoint records of its robot: the name, where its description was (a shipped robot
    by its name, so that the record holds on every install), and its hash."""
    folder = robot.description_path.parent
    shipped = folder.parent == ROBOTS_DIR
    return {"name": robot.name, "description": robot.name if shipped else str(folder), "digest": robot.digest}


def checkpoint_robot(meta: dict, source: str | Path, robot: RobotSpec | None = None) -> RobotSpec:
    """The robot a checkpoint was trained for, checked against `robot` when one is given (default:
    its recorded description, the shipped one of its name first). Checkpoints from before robots
    were recorded are BRUCE as described today."""
    record = meta.get("robot") or {"name": "bruce"}
    if robot is None:
        try:
            robot = load_robot(record["name"])
        except RobotError:
            try:
                robot = load_robot(record.get("description", record["name"]))
            except RobotError as err:  # no such description, or its model is not found: say which
                raise PolicyError(f"{source} was trained for robot {record['name']!r}, which cannot be loaded: "
                                  f"{err}") from None
    if robot.name != record["name"]:
        raise PolicyError(f"{source} was trained for robot {record['name']!r}, not {robot.name!r}")
    if record.get("digest", robot.digest) not in (robot.digest, *robot.supersedes):
        raise PolicyError(f"{source} was trained on another description of {robot.name} (hash "
                          f"{record['digest'][:12]}, now {robot.digest[:12]}): its model or robot.toml changed")
    if meta.get("joints") != list(robot.joint_names):
        raise PolicyError(f"{source} was trained for other joints than {robot.name}'s")
    if meta.get("obs_layout") != layout_id(robot.num_joints):
        raise PolicyError(f"{source} was trained with another observation layout ({meta.get('obs_layout', '?')[:40]}...)")
    return robot


def build_actor(robot: RobotSpec, hidden_dims, activation: str, init_std: float | None = None) -> MLPModel:
    obs = TensorDict({"policy": torch.zeros(1, obs_dim(robot.num_joints))}, batch_size=[1])
    dist = None if init_std is None else {"class_name": "GaussianDistribution", "init_std": init_std,
                                          "std_type": "scalar"}
    return MLPModel(obs, {"actor": ["policy"]}, "actor", robot.num_joints, list(hidden_dims), activation,
                    obs_normalization=True, distribution_cfg=dist)


@dataclass
class Policy:
    """A trained policy: `act(obs (N, obs_dim)) -> actions (N, J)`, deterministic, for `robot`.
    `meta` is the checkpoint's metadata (run records included), `record` its settings, typed."""

    net: torch.nn.Module
    meta: dict
    robot: RobotSpec
    record: PolicyMeta
    source: Path | None = None  # the checkpoint file it was loaded from (worker processes load it again)

    @property
    def planner(self) -> str:
        return self.record.planner

    @property
    def control_dt_s(self) -> float:
        return self.record.controller.control_dt_s

    def controller_config(self) -> ControllerConfig:
        """The control rate, action scaling and command ranges the policy was trained with."""
        return self.record.controller

    def planner_config(self, overrides: dict | None = None):
        """The planner's config as trained, with `overrides` (field -> value) replaced: an
        evaluation's explicit choice, never written back into the metadata."""
        cls = planner_config_class(self.planner)
        recorded = dict(self.record.planner_config)
        if "hold_position" in {f.name for f in dataclasses.fields(cls)}:
            recorded.setdefault("hold_position", False)  # policies from before the hold trained without it
        cfg = cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in recorded.items()})
        # a field recorded since the policy was trained keeps its default then: the robot's
        return dataclasses.replace(cfg, **(overrides or {})).for_robot(self.robot)

    def physics_config(self) -> PhysicsConfig:
        """Simulation settings and PD gains of training."""
        recorded = dict(self.record.physics)
        if isinstance(recorded.get("armature_kgm2"), float):  # one figure for every joint, before descriptions
            recorded["armature_kgm2"] = (recorded["armature_kgm2"],) * self.robot.num_joints
        return PhysicsConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in recorded.items()})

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


def load_policy(path: str | Path, robot: RobotSpec | None = None) -> Policy:
    """The policy in a checkpoint file, for its own robot or, when given, for `robot` (which must be
    the one it was trained for)."""
    return dataclasses.replace(policy_from_checkpoint(read_checkpoint(path), path, robot), source=Path(path))


def policy_from_checkpoint(ckpt: dict, source: str | Path, robot: RobotSpec | None = None) -> Policy:
    """The deterministic policy of a checkpoint dict (read from disk, or a training run's current
    state); `source` names it in errors."""
    meta = ckpt["meta"]
    robot = checkpoint_robot(meta, source, robot)
    try:
        record = PolicyMeta.read(meta)
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise PolicyError(f"{source}: metadata does not match this version of footfall ({err!r})") from None
    if record.planner not in PLANNERS:
        raise PolicyError(f"{source}: unknown planner {record.planner!r} in its metadata")
    try:
        actor = build_actor(robot, meta["ppo"]["hidden_dims"], meta["ppo"]["activation"], meta["ppo"]["init_noise_std"])
        actor.load_state_dict(ckpt["actor_state_dict"])
    except (RuntimeError, KeyError, TypeError, ValueError) as err:
        raise PolicyError(f"{source}: weights do not match the recorded network ({type(err).__name__})") from None
    if meta.get("planner_reading") != planner_reading(record.planner):
        raise PolicyError(f"{source} was trained on another reading of the {record.planner} planner "
                          f"({meta.get('planner_reading', 'an earlier one')}); this footfall implements "
                          f"{planner_reading(record.planner)!r}")
    policy = Policy(net=actor.as_jit().eval(), meta=meta, robot=robot, record=record)  # normaliser + MLP, no distribution
    try:
        check_config(policy.controller_config())
        check_config(policy.physics_config().for_robot(robot), "physics.")
        check_config(policy.planner_config(), f"{policy.planner}.")
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise PolicyError(f"{source}: metadata does not match this version of footfall ({err!r})") from None
    except ConfigError as err:
        raise PolicyError(f"{source}: metadata out of range: {err}") from None
    return policy


def export_policy(checkpoint: str | Path, out_dir: str | Path, onnx: bool = False) -> list[Path]:
    """Write what inference needs (actor weights, normaliser, metadata) as out_dir/policy.pt, the
    metadata as out_dir/policy.json for people and tools, and with `onnx` out_dir/policy.onnx: the
    deterministic actor with the observation normaliser folded in, input "obs" (B, obs_dim) in
    the layout of controller/observations.py, output "actions" (B, J), what a robot's C++
    controller loads. Returns the paths written."""
    ckpt = read_checkpoint(checkpoint)
    robot = checkpoint_robot(ckpt["meta"], checkpoint)
    out_dir = Path(out_dir)
    path = out_dir / "policy.pt"
    save_atomic({"format": FORMAT, "meta": ckpt["meta"], "actor_state_dict": ckpt["actor_state_dict"]}, path)
    written = [path]
    if onnx:
        written.append(_export_onnx(ckpt, robot, out_dir / "policy.onnx"))
    meta_path = out_dir / "policy.json"
    write_atomic(meta_path, lambda tmp: Path(tmp).write_text(json.dumps(ckpt["meta"], indent=2, default=str) + "\n"))
    load_policy(path)
    return written + [meta_path]


def _export_onnx(ckpt: dict, robot: RobotSpec, path: Path) -> Path:
    import warnings

    meta = ckpt["meta"]
    actor = build_actor(robot, meta["ppo"]["hidden_dims"], meta["ppo"]["activation"], meta["ppo"]["init_noise_std"])
    actor.load_state_dict(ckpt["actor_state_dict"])
    module = actor.as_onnx(verbose=False).eval()  # rsl_rl: normaliser + MLP + deterministic output

    def write(tmp):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # the TorchScript exporter: no onnxscript needed
            torch.onnx.export(module, (torch.zeros(1, obs_dim(robot.num_joints)),), tmp, input_names=["obs"], output_names=["actions"],
                              dynamic_axes={"obs": {0: "batch"}, "actions": {0: "batch"}}, dynamo=False)
    return write_atomic(path, write)
