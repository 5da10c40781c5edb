"""Batched rotation helpers (torch). Quaternions are (w, x, y, z), shape (N, 4)."""

from __future__ import annotations

import math

import torch
from torch import Tensor


def wrap_angle(a: Tensor) -> Tensor:
    """Wrap to [-pi, pi)."""
    return torch.remainder(a + math.pi, 2 * math.pi) - math.pi


def quat_rotate_inverse(q: Tensor, v: Tensor) -> Tensor:
    """Rotate world vectors v (N, 3) into the frame of q (N, 4)."""
    w, u = q[:, :1], q[:, 1:]
    t = 2.0 * torch.cross(u, v, dim=-1)
    return v - w * t + torch.cross(u, t, dim=-1)


def quat_rotate(q: Tensor, v: Tensor) -> Tensor:
    """Rotate vectors v (N, 3) given in the frame of q (N, 4) into the world."""
    conj = torch.cat([q[:, :1], -q[:, 1:]], -1)
    return quat_rotate_inverse(conj, v)


def yaw_of(q: Tensor) -> Tensor:
    """Heading (yaw about world z) of q (N, 4), rad."""
    w, x, y, z = q.unbind(-1)
    return torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def heading_rotation(yaw: Tensor) -> Tensor:
    """(N, 2, 2) rotation matrices R(yaw) taking heading-frame xy vectors to the world."""
    c, s = torch.cos(yaw), torch.sin(yaw)
    return torch.stack([torch.stack([c, -s], -1), torch.stack([s, c], -1)], -2)


def from_heading_frame(vec_xy: Tensor, yaw: Tensor) -> Tensor:
    """Heading-frame vectors (N, 2) -> world (N, 2): R(yaw) v."""
    return (heading_rotation(yaw) @ vec_xy.unsqueeze(-1)).squeeze(-1)


def to_heading_frame(vec_xy: Tensor, yaw: Tensor) -> Tensor:
    """World vectors (N, 2) -> heading frame (N, 2): R(yaw)^T v."""
    return (heading_rotation(yaw).transpose(-1, -2) @ vec_xy.unsqueeze(-1)).squeeze(-1)
