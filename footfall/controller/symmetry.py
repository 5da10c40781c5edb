"""A robot's left-right mirror symmetry, for rsl_rl's symmetry extension (data augmentation and/or
a mirror loss).

The mirror is the reflection of the world across its x-z plane (y -> -y), which maps a robot onto
its mirror image: the right leg onto the left leg, right stance onto left stance. In observation
terms: world velocities and base-frame polar vectors flip their y component, headings and yaws
change sign, base-frame angular velocity (a pseudovector) keeps only its y component's sign,
right and left feet and step targets swap, the gait phase moves by half a cycle (sin and cos
change sign), and the joints map as the robot description's mirror map says (counterparts swap,
yaw and roll joints change sign). Actions are joint offsets, mirrored as joint positions.
"""

from __future__ import annotations

import functools

import torch
from torch import Tensor

from footfall.controller.observations import terms
from footfall.robot.spec import RobotSpec

_TERM_SIGN = {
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
_SWAPPED = {"right_foot": "left_foot", "left_foot": "right_foot",
            "right_step_target": "left_step_target", "left_step_target": "right_step_target"}


@functools.lru_cache(maxsize=8)
def _joint_mirror(robot: RobotSpec) -> tuple[Tensor, Tensor]:
    """(index, sign) with mirrored[:, k] = sign[k] * joints[:, index[k]]."""
    return torch.tensor(robot.mirror_index), torch.tensor(robot.mirror_sign)


@functools.lru_cache(maxsize=8)
def _observation_mirror(robot: RobotSpec) -> tuple[Tensor, Tensor]:
    """(index, sign) over the observation layout, built term by term."""
    layout = terms(robot.num_joints)
    start, offset = {}, 0
    for t in layout:
        start[t.name] = offset
        offset += t.dim
    joint_index, joint_sign = _joint_mirror(robot)
    index, sign = [], []
    for t in layout:
        if t.name in ("joint_pos", "joint_vel"):
            index += (start[t.name] + joint_index).tolist()
            sign += joint_sign.tolist()
            continue
        source = start[_SWAPPED.get(t.name, t.name)]
        index += list(range(source, source + t.dim))
        sign += _TERM_SIGN[t.name]
    return torch.tensor(index), torch.tensor(sign)


def mirror_observation(obs: Tensor, robot: RobotSpec) -> Tensor:
    """(N, obs_dim) -> the observation of the mirrored robot, (N, obs_dim)."""
    index, sign = _observation_mirror(robot)
    return obs[:, index.to(obs.device)] * sign.to(obs.device, obs.dtype)


def mirror_action(actions: Tensor, robot: RobotSpec) -> Tensor:
    """(N, J) joint offsets -> the mirrored robot's, (N, J)."""
    index, sign = _joint_mirror(robot)
    return actions[:, index.to(actions.device)] * sign.to(actions.device, actions.dtype)


def augment_with_mirror(env=None, obs=None, actions=None):
    """rsl_rl's `data_augmentation_func`: each batch followed by its mirror image (2N rows).
    `obs` is a TensorDict of observation groups, all in our layout; `env` is the WalkingEnv."""
    robot = env.robot
    if obs is not None:
        obs = torch.cat([obs, obs.apply(lambda o: mirror_observation(o, robot))], dim=0)
    if actions is not None:
        actions = torch.cat([actions, mirror_action(actions, robot)], dim=0)
    return obs, actions
