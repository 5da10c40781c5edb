"""Batched rotation helpers (torch). Quaternions are (w, x, y, z), shape (N, 4)."""

from __future__ import annotations

import math

import torch
from torch import Tensor


def wrap_angle(a: Tensor) -> Tensor:
    """Wrap to [-pi, pi)."""
    return torch.remainder(a + math.pi, 2 * math.pi) - math.pi


def quat_rotate_inverse(q: Tensor, v: Tensor) -> Tensor:
    """Rotate world vectors v (..., 3) into the frame of q (..., 4); the leading dimensions
    broadcast, so (N, 1, 4) rotates (N, K, 3) in one call."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * torch.linalg.cross(u, v)
    return v - w * t + torch.linalg.cross(u, t)


def quat_rotate(q: Tensor, v: Tensor) -> Tensor:
    """Rotate vectors v (N, 3) given in the frame of q (N, 4) into the world."""
    conj = torch.cat([q[:, :1], -q[:, 1:]], -1)
    return quat_rotate_inverse(conj, v)


def yaw_of(q: Tensor) -> Tensor:
    """Heading (yaw about world z) of q (N, 4), rad."""
    w, x, y, z = q.unbind(-1)
    return torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def _rotate_xy(vec_xy: Tensor, yaw: Tensor) -> Tensor:
    """R(yaw) v for (N, 2) vectors, as the complex product v e^{i yaw}: a third of the torch
    operations of building (N, 2, 2) matrices, which matters at a few per control step."""
    turn = torch.polar(torch.ones_like(yaw), yaw)
    # a fresh contiguous copy: a complex view needs an even storage offset, which a slice may lack
    return torch.view_as_real(torch.view_as_complex(vec_xy.clone(memory_format=torch.contiguous_format)) * turn)


def from_heading_frame(vec_xy: Tensor, yaw: Tensor) -> Tensor:
    """Heading-frame vectors (N, 2) -> world (N, 2): R(yaw) v."""
    return _rotate_xy(vec_xy, yaw)


def to_heading_frame(vec_xy: Tensor, yaw: Tensor) -> Tensor:
    """World vectors (N, 2) -> heading frame (N, 2): R(yaw)^T v."""
    return _rotate_xy(vec_xy, -yaw)

