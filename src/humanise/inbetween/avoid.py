"""Routes around the furniture: the optimisation after RouteNet (as Wang et al. 2021 follow
their nets with one against the scene).

RouteNet learned from synthesised clips whose own starts and ends rarely have furniture
between them, so given two bodies with a table between, its route goes through the
table. ``avoid`` moves each route's pelvis sideways (across the line from start to end), by a
smooth offset that vanishes at both ends (``sin(pi s)`` times a cubic B-spline of
``KNOTS`` knots), to keep the pelvis at least ``CLEARANCE_M`` from anything between 5 cm
and 1 m above the floor (furniture at leg and hip level, and walls; a blurred copy of them
gives a slope out from inside), and turns the heading by as much as the offset turns the
path. Sideways only: free to slide along the path, the optimum would rush through.
Obstacles within ``FREE_M`` of the start and end pelvis do not count: those bodies may sit
on, lean on or reach into them. PoseNet then decodes the poses on the new route, so the
steps follow the detour.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from scipy import ndimage
from torch import Tensor

from humanise.inbetween.frames import window, wrap
from humanise.inbetween.network import sample_map
from humanise.inbetween.scene_grid import RASTER_M, SceneRaster

CLEARANCE_M = 0.3
FREE_M = 0.6
BLUR_M = 0.3
MIN_ROUTE_M = 0.3
"""Routes shorter than this from start to end are left as they are."""
KNOTS = 8
STEPS = 80
MIN_SPEED = 0.005
"""Metres per frame below which a path's direction says nothing (standing still)."""


def obstacle_fields(raster: SceneRaster, free: np.ndarray) -> tuple[Tensor, Tensor]:
    """Per raster cell: the distance (m) to the nearest obstacle (0 inside one) and the
    obstacles blurred by ``BLUR_M`` (a slope that leads out of them from anywhere inside);
    obstacle cells within ``FREE_M`` of the world positions ``free [N, 2]`` cleared."""
    obstacle = (raster.raster[0] > 0) | (raster.raster[1] > 0)
    xs = raster.origin[0] + (np.arange(obstacle.shape[0]) + 0.5) * RASTER_M
    ys = raster.origin[1] + (np.arange(obstacle.shape[1]) + 0.5) * RASTER_M
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    for x, y in free:
        obstacle &= (gx - x) ** 2 + (gy - y) ** 2 > FREE_M ** 2
    if not obstacle.any():
        return torch.full(obstacle.shape, 1e3), torch.zeros(obstacle.shape)
    distance = ndimage.distance_transform_edt(~obstacle) * RASTER_M
    blurred = ndimage.gaussian_filter(obstacle.astype(np.float64), BLUR_M / RASTER_M)
    return (torch.as_tensor(distance, dtype=torch.float32),
            torch.as_tensor(blurred, dtype=torch.float32))


def _lookup(field: Tensor, origin: np.ndarray, xy: Tensor) -> Tensor:
    """Bilinear ``field`` (a raster whose first axis is x) at world ``xy [..., 2]``."""
    extent = torch.tensor(field.shape, dtype=xy.dtype) * RASTER_M
    where = 2 * (xy - torch.as_tensor(origin, dtype=xy.dtype)) / extent - 1
    values = sample_map(field[None, None], where.reshape(1, -1, 2), padding="border")
    return values.reshape(xy.shape[:-1])


def _basis(frames: int, knots: int) -> Tensor:
    """``[T, K]`` uniform cubic B-spline weights of ``knots`` control points over the clip."""
    s = torch.linspace(0, 1, frames)[:, None] * (knots - 3)
    centre = torch.arange(knots, dtype=torch.float32)[None] - 1
    u = (s - centre).abs()
    near = (u < 1) * (2 / 3 - u ** 2 + u ** 3 / 2)
    far = ((u >= 1) & (u < 2)) * (2 - u) ** 3 / 6
    return near + far


def avoid(world_pelvis: Tensor, heading: Tensor, raster: SceneRaster
          ) -> tuple[Tensor, Tensor, dict[str, float]]:
    """Routes ``[K, T, 3]`` (world pelvis) and headings ``[K, T]`` (start frame) moved
    sideways to keep clear of the furniture; with what the optimisation did."""
    frames = world_pelvis.shape[1]
    ends = torch.cat([world_pelvis[:, 0, :2], world_pelvis[:, -1, :2]]).numpy()
    distance, blurred = obstacle_fields(raster, ends)
    origin = raster.origin
    along = world_pelvis[:, -1, :2] - world_pelvis[:, 0, :2]
    length = along.norm(dim=-1, keepdim=True)
    # sideways: across the line from start to end; a body that stays put is left alone
    side = torch.stack([-along[:, 1], along[:, 0]], -1) / length.clamp_min(1e-6)
    side = side * (length > MIN_ROUTE_M)
    scale = window(frames)[None, :, None]
    basis = _basis(frames, KNOTS)
    # a small seeded start off the line: an obstacle dead ahead pushes neither way
    start = 0.02 * torch.randn(len(world_pelvis), KNOTS, generator=torch.Generator().manual_seed(0))
    control = start.clone().requires_grad_(True)
    optimiser = torch.optim.Adam([control], lr=0.03)

    def shortfall(xy: Tensor) -> Tensor:
        return F.relu(CLEARANCE_M - _lookup(distance, origin, xy))

    before = float(shortfall(world_pelvis[..., :2]).mean())
    for _ in range(STEPS):
        offset = scale * (control @ basis.T)[..., None] * side[:, None]
        moved = world_pelvis[..., :2] + offset
        bend = (offset[:, 2:] - 2 * offset[:, 1:-1] + offset[:, :-2]).pow(2).sum(-1)
        loss = (100 * shortfall(moved).pow(2).mean() + 10 * _lookup(blurred, origin, moved).mean()
                + 1e3 * bend.mean() + 0.05 * offset.pow(2).mean())
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    with torch.no_grad():
        offset = scale * (control @ basis.T)[..., None] * side[:, None]
        moved = torch.cat([world_pelvis[..., :2] + offset, world_pelvis[..., 2:]], -1)
        after = float(shortfall(moved[..., :2]).mean())
        turned = heading + _turn(world_pelvis, moved) * window(frames)[None]
    return moved, turned, {"short_of_clearance_m_before": round(before, 4),
                           "short_of_clearance_m_after": round(after, 4),
                           "largest_offset_m": round(float(offset.norm(dim=-1).max()), 4)}


def _turn(before: Tensor, after: Tensor) -> Tensor:
    """Per frame, how much the path's direction turned (radians; 0 where it stands still),
    in either frame alike (a turn does not depend on the frame's yaw)."""
    def direction(path: Tensor) -> tuple[Tensor, Tensor]:
        step = torch.cat([path[:, 1:2] - path[:, :1], (path[:, 2:] - path[:, :-2]) / 2,
                          path[:, -1:] - path[:, -2:-1]], 1)[..., :2]
        return torch.atan2(step[..., 1], step[..., 0]), step.norm(dim=-1)

    old, old_speed = direction(before)
    new, new_speed = direction(after)
    moving = (old_speed > MIN_SPEED) & (new_speed > MIN_SPEED)
    return torch.where(moving, wrap(new - old), torch.zeros_like(old))

