"""BRUCE's left-right mirror symmetry, for rsl_rl's symmetry extension (data augmentation and/or a
mirror loss).

The mirror is the reflection of the world across its x-z plane (y -> -y), which maps a robot onto
its mirror image: the right leg onto the left leg, right stance onto left stance. In observation
terms: world velocities and base-frame polar vectors flip their y component, headings and yaws
change sign, base-frame angular velocity (a pseudovector) keeps only its y component's sign,
right and left feet and step targets swap, the gait phase moves by half a cycle (sin and cos
change sign), and the legs swap with hip yaw and hip roll negated (the nominal pose has hip roll
+-0.0154 rad). Actions are joint offsets, mirrored as joint positions.
"""

from __future__ import annotations

import torch
from torch import Tensor

from footfall.controller.observations import TERMS
from footfall.robot import constants as C

_NEGATED_JOINTS = ("hip_yaw", "hip_roll")


def _joint_mirror() -> tuple[Tensor, Tensor]:
    """(index, sign) with mirrored[:, k] = sign[k] * joints[:, index[k]]."""
    names = list(C.LEG_JOINTS)
    other = {"_r": "_l", "_l": "_r"}
    index = torch.tensor([names.index(n[:-2] + other[n[-2:]]) for n in names])
    sign = torch.tensor([-1.0 if n.startswith(_NEGATED_JOINTS) else 1.0 for n in names])
    return index, sign


def _observation_mirror() -> tuple[Tensor, Tensor]:
    """(index, sign) over the observation layout, built term by term from TERMS."""
    per_term_sign = {
        "base_height": [1.0],
        "base_lin_vel_world": [1.0, -1.0, 1.0],
        "base_heading": [-1.0],
        "base_ang_vel": [-1.0, 1.0, -1.0],
        "projected_gravity": [1.0, -1.0, 1.0],
        "right_foot": [1.0, -1.0, 1.0, -1.0],
        "left_foot": [1.0, -1.0, 1.0, -1.0],
        "right_step_target": [1.0, -1.0, 1.0, -1.0],
        "left_step_target": [1.0, -1.0, 1.0, -1.0],
        "velocity_command": [1.0, -1.0, 1.0],
        "step_duration_command": [1.0],
        "phase_sin_cos": [-1.0, -1.0],
    }
    swapped = {"right_foot": "left_foot", "left_foot": "right_foot",
               "right_step_target": "left_step_target", "left_step_target": "right_step_target"}
    start, offset = {}, 0
    for t in TERMS:
        start[t.name] = offset
        offset += t.dim
    joint_index, joint_sign = _joint_mirror()
    index, sign = [], []
    for t in TERMS:
        if t.name in ("joint_pos", "joint_vel"):
            index += (start[t.name] + joint_index).tolist()
            sign += joint_sign.tolist()
            continue
        source = start[swapped.get(t.name, t.name)]
        index += list(range(source, source + t.dim))
        sign += per_term_sign[t.name]
    return torch.tensor(index), torch.tensor(sign)


_OBS_INDEX, _OBS_SIGN = _observation_mirror()
_ACT_INDEX, _ACT_SIGN = _joint_mirror()


def mirror_observation(obs: Tensor) -> Tensor:
    """(N, OBS_DIM) -> the observation of the mirrored robot, (N, OBS_DIM)."""
    return obs[:, _OBS_INDEX.to(obs.device)] * _OBS_SIGN.to(obs.device, obs.dtype)


def mirror_action(actions: Tensor) -> Tensor:
    """(N, 10) joint offsets -> the mirrored robot's, (N, 10)."""
    return actions[:, _ACT_INDEX.to(actions.device)] * _ACT_SIGN.to(actions.device, actions.dtype)


def augment_with_mirror(env=None, obs=None, actions=None):
    """rsl_rl's `data_augmentation_func`: each batch followed by its mirror image (2N rows).
    `obs` is a TensorDict of observation groups, all in our layout."""
    if obs is not None:
        obs = torch.cat([obs, obs.apply(mirror_observation)], dim=0)
    if actions is not None:
        actions = torch.cat([actions, mirror_action(actions)], dim=0)
    return obs, actions

