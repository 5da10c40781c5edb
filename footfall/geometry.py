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
    """Rotate body-frame vectors v (N, 3) into the world by q (N, 4)."""
    w, u = q[:, :1], q[:, 1:]
    t = 2.0 * torch.cross(u, v, dim=-1)
    return v + w * t + torch.cross(u, t, dim=-1)


def yaw_of(q: Tensor) -> Tensor:
    """Heading (yaw about world z) of q (N, 4), rad."""
    w, x, y, z = q.unbind(-1)
    return torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def yaw_quat(yaw: Tensor) -> Tensor:
    """Quaternion (N, 4) of a pure rotation about z."""
    h = 0.5 * yaw
    zeros = torch.zeros_like(h)
    return torch.stack([torch.cos(h), zeros, zeros, torch.sin(h)], dim=-1)


def rotate_z(v_xy: Tensor, yaw: Tensor) -> Tensor:
    """Rotate planar vectors (N, 2) by yaw (N,) about z."""
    c, s = torch.cos(yaw), torch.sin(yaw)
    return torch.stack([c * v_xy[:, 0] - s * v_xy[:, 1], s * v_xy[:, 0] + c * v_xy[:, 1]], dim=-1)
