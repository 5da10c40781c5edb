"""Height-map perception: a grid of ground heights around the robot, in its heading frame.

The grid is sampled by ray casts in the simulator (`backend.ground_heights`), batched in MuJoCo,
when a foot becomes the swing foot; uniform noise of +-noise_m models a depth sensor.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from footfall.geometry import from_heading_frame


class HeightMapError(ValueError):
    """A height-map setting that makes no sense."""


@dataclass(frozen=True)
class HeightMapConfig:
    length_m: float = 1.2  # along the heading
    width_m: float = 0.6
    forward_offset_m: float = 0.4  # grid centre ahead of the base
    resolution_m: float = 0.02
    noise_m: float = 0.0

    def __post_init__(self):
        if self.resolution_m <= 0:
            raise HeightMapError(f"height-map resolution must be positive, got {self.resolution_m} m")
        if self.length_m < self.resolution_m or self.width_m < self.resolution_m:
            raise HeightMapError("the height map must be at least one cell long and wide")
        if self.noise_m < 0:
            raise HeightMapError(f"height-map noise must be non-negative, got {self.noise_m} m")

    @property
    def shape(self) -> tuple[int, int]:
        """(cells along the heading, cells across)."""
        return int(round(self.length_m / self.resolution_m)) + 1, int(round(self.width_m / self.resolution_m)) + 1


@dataclass
class HeightMap:
    """Heights (M, nx, ny) at grid points; point (i, j) sits at origin_h + (i, j) * resolution in
    the heading frame of `heading` around `center_xy`. World frame, m."""

    heights_m: Tensor  # (M, nx, ny)
    center_xy: Tensor  # (M, 2) the base position it was taken around
    heading: Tensor  # (M,) rad
    cfg: HeightMapConfig

    @property
    def origin_h(self) -> tuple[float, float]:
        return self.cfg.forward_offset_m - self.cfg.length_m / 2, -self.cfg.width_m / 2

    def lookup(self, points_xy: Tensor) -> Tensor:
        """Height (M, P) at world points (M, P, 2): the nearest grid point; NaN outside the map."""
        rel = points_xy - self.center_xy[:, None]
        c, s = torch.cos(self.heading)[:, None], torch.sin(self.heading)[:, None]
        hx, hy = c * rel[..., 0] + s * rel[..., 1], -s * rel[..., 0] + c * rel[..., 1]
        nx, ny = self.cfg.shape
        i = torch.round((hx - self.origin_h[0]) / self.cfg.resolution_m).long()
        j = torch.round((hy - self.origin_h[1]) / self.cfg.resolution_m).long()
        inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        rows = torch.arange(len(points_xy), device=points_xy.device)[:, None].expand_as(i)
        z = self.heights_m[rows, i.clamp(0, nx - 1), j.clamp(0, ny - 1)]
        return torch.where(inside, z, torch.full_like(z, float("nan")))


def grid_points(cfg: HeightMapConfig, center_xy: Tensor, heading: Tensor) -> Tensor:
    """World points (M, nx * ny, 2) of the grid around center_xy (M, 2) in heading (M,)."""
    nx, ny = cfg.shape
    ox, oy = cfg.forward_offset_m - cfg.length_m / 2, -cfg.width_m / 2
    gx = ox + cfg.resolution_m * torch.arange(nx, dtype=center_xy.dtype, device=center_xy.device)
    gy = oy + cfg.resolution_m * torch.arange(ny, dtype=center_xy.dtype, device=center_xy.device)
    local = torch.stack(torch.meshgrid(gx, gy, indexing="ij"), -1).reshape(1, -1, 2).expand(len(center_xy), -1, -1)
    rotated = from_heading_frame(local.reshape(-1, 2), heading.repeat_interleave(nx * ny)).reshape(-1, nx * ny, 2)
    return center_xy[:, None] + rotated


def sense(ground_heights, ids: Tensor, center_xy: Tensor, heading: Tensor, cfg: HeightMapConfig,
          generator: torch.Generator | None = None) -> HeightMap:
    """Cast the grid's rays for robots ids: ground_heights(points (M, K, 2), ids) -> (M, K)."""
    nx, ny = cfg.shape
    z = ground_heights(grid_points(cfg, center_xy, heading), ids).reshape(-1, nx, ny)
    if cfg.noise_m > 0:
        z = z + cfg.noise_m * (2 * torch.rand(z.shape, generator=generator, device=z.device) - 1)
    return HeightMap(z, center_xy, heading, cfg)
