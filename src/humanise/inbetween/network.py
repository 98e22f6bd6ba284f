"""RouteNet and PoseNet (after Wang et al. 2021, "Synthesizing long-term 3D human motion and
interaction in 3D scenes"), each a conditional VAE, in the start frame of
``humanise.inbetween.frames``.

- **RouteNet** decodes the route (pelvis and heading per frame) from the start body, the
  end body, the room's height map and a latent code; it predicts a residual over the
  straight line (and the even turn) from start to end, scaled by ``sin(pi s)``, so the
  route begins and ends exactly at the given pelvis and heading.
- **PoseNet** decodes the 22 local rotations per frame on that route, from the same
  condition, the route's own velocities, the height map under the pelvis at each frame and
  a latent code of its own; a per-joint residual rotation over the slerp from the start
  pose to the end pose, scaled the same way, so the first and last poses are the given.

Their posteriors (sequence encoders over the true route and poses) exist for training only; sampling
draws the codes from N(0, I), the mean code (zeros) gives the most likely motion.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, NamedTuple

import torch
import torch.nn.functional as F
from jaxtyping import Float
from torch import Tensor, nn

from humanise.geometry.rotations import axis_angle_to_matrix, matrix_to_rotation_6d
from humanise.inbetween.frames import phase_features, slerp, window, wrap
from humanise.inbetween.scene_grid import CELL_M, CHANNELS, GRID

NUM_ROTATIONS = 22
POSE_WIDTH = NUM_ROTATIONS * 6
START_WIDTH = 1 + POSE_WIDTH  # pelvis height, 22 rotations in 6D
END_WIDTH = 3 + 2 + POSE_WIDTH  # pelvis, heading (cos, sin), 22 rotations
PHASE_WIDTH = 6
ROUTE_WIDTH = 5  # pelvis x, y, z, cos and sin of the heading
HEADS = 4


@dataclass(frozen=True)
class InbetweenConfig:
    hidden: int = 128
    layers: int = 2
    route_latent: int = 16
    pose_latent: int = 32
    scene_width: int = 64
    local_width: int = 32

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> InbetweenConfig:
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in values.items() if k in names})


@dataclass
class Request:
    """A batch of in-betweening requests in their start frames."""

    start_pelvis: Float[Tensor, "B 3"]
    start_rotations: Float[Tensor, "B 22 3 3"]
    """Root (heading taken out) and body rotations of the start."""
    end_pelvis: Float[Tensor, "B 3"]
    end_heading: Float[Tensor, " B"]
    end_rotations: Float[Tensor, "B 22 3 3"]
    grid: Float[Tensor, "B 5 G G"]
    grid_centre: Float[Tensor, "B 2"]
    frames: int


class RouteInputs(NamedTuple):
    features: Tensor
    """``[B, T, F]`` per frame: phase, the straight line and even turn, the map under the
    line, the condition."""
    line: Tensor
    turn: Tensor


class PoseInputs(NamedTuple):
    features: Tensor
    """``[B, T, F]`` per frame: phase, the route, its velocity, the map under it, the slerp
    (6D), the condition."""
    between: Tensor
    """``[B, T, 22, 3, 3]`` the slerp from the start pose to the end pose."""


class SceneEncoder(nn.Module):
    """Height map -> a local feature map (16 x 16 cells of 0.4 m) and a global code."""

    def __init__(self, config: InbetweenConfig) -> None:
        super().__init__()
        width = config.local_width
        self.local = nn.Sequential(
            nn.Conv2d(CHANNELS, width, 3, padding=1), nn.GELU(),
            nn.Conv2d(width, width, 3, stride=2, padding=1), nn.GELU())
        self.deeper = nn.Sequential(
            nn.Conv2d(width, 2 * width, 3, stride=2, padding=1), nn.GELU(),
            nn.Conv2d(2 * width, 2 * width, 3, stride=2, padding=1), nn.GELU())
        self.out = nn.Linear(2 * width * (GRID // 8) ** 2, config.scene_width)

    def forward(self, grid: Tensor) -> tuple[Tensor, Tensor]:
        local = self.local(grid)
        return local, self.out(self.deeper(local).flatten(1))


def sample_map(maps: Float[Tensor, "B C X Y"], where: Float[Tensor, "B N 2"],
               padding: str = "zeros") -> Float[Tensor, "B N C"]:
    """Bilinear values of maps whose first axis is x at positions ``where`` (x, y scaled to
    [-1, 1] over the map); grid_sample reads its "x" along the last axis, so the two swap."""
    swapped = torch.stack([where[..., 1], where[..., 0]], -1)[:, :, None]
    values = F.grid_sample(maps, swapped, padding_mode=padding, align_corners=False)
    return values[..., 0].transpose(1, 2)


def sample_local(local: Float[Tensor, "B C H W"], centre: Float[Tensor, "B 2"],
                 xy: Float[Tensor, "B T 2"]) -> Float[Tensor, "B T C"]:
    """The feature map under start-frame positions ``xy`` (bilinear; zeros outside)."""
    half = GRID * CELL_M / 2
    return sample_map(local, (xy - centre[:, None]) / half)


class _Sequence(nn.Module):
    """Per-frame inputs -> transformer encoder layers over the frames -> per-frame outputs.

    Every frame sees the whole clip both ways, as a bidirectional GRU's would; self-attention
    runs over all frames at once, which on a CPU trains several times faster than a GRU's
    frame-by-frame recurrence (the frames' order is in their phase features)."""

    def __init__(self, width: int, hidden: int, layers: int, out: int) -> None:
        super().__init__()
        self.inp = nn.Linear(width, hidden)
        layer = nn.TransformerEncoderLayer(hidden, HEADS, 2 * hidden, dropout=0.0,
                                           activation="gelu", batch_first=True,
                                           norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.out = nn.Linear(hidden, out)

    def forward(self, x: Tensor) -> Tensor:
        return self.out(self.encoder(self.inp(x)))


class _Posterior(nn.Module):
    def __init__(self, width: int, hidden: int, latent: int) -> None:
        super().__init__()
        self.seq = _Sequence(width, hidden, 1, 2 * latent)

    def forward(self, x: Tensor) -> tuple[Tensor, Tensor]:
        mean, log_var = self.seq(x).mean(1).chunk(2, -1)
        return mean, log_var.clamp(-10.0, 5.0)


class InbetweenNet(nn.Module):
    def __init__(self, config: InbetweenConfig) -> None:
        super().__init__()
        self.config = config
        h = config.hidden
        self.scene = SceneEncoder(config)
        self.condition = nn.Sequential(
            nn.Linear(START_WIDTH + END_WIDTH + config.scene_width, h), nn.GELU(),
            nn.Linear(h, h))
        route_in = PHASE_WIDTH + ROUTE_WIDTH + config.local_width + h
        self.route_net = _Sequence(route_in + config.route_latent, h, config.layers, 4)
        self.route_posterior = _Posterior(route_in + ROUTE_WIDTH, h, config.route_latent)
        pose_in = PHASE_WIDTH + ROUTE_WIDTH + 4 + config.local_width + POSE_WIDTH + h
        self.pose_net = _Sequence(pose_in + config.pose_latent, h, config.layers,
                                  3 * NUM_ROTATIONS)
        self.pose_posterior = _Posterior(pose_in + POSE_WIDTH, h, config.pose_latent)
        # a residual of zero to begin with: the untrained nets give the interpolation
        for seq in (self.route_net, self.pose_net):
            nn.init.zeros_(seq.out.weight)
            nn.init.zeros_(seq.out.bias)

    def decode(self, request: Request, route_code: Tensor, pose_code: Tensor
               ) -> tuple[Tensor, Tensor, Tensor]:
        """(pelvis [B, T, 3], heading [B, T], rotations [B, T, 22, 3, 3]) for the codes:
        RouteNet's route, then PoseNet's poses on it."""
        condition, local = self.encode_condition(request)
        pelvis, heading = self.route(self.route_inputs(request, condition, local), route_code)
        on_route = self.pose_inputs(request, condition, local, pelvis, heading)
        return pelvis, heading, self.poses(on_route, pose_code)

    def codes(self, batch: int, generator: torch.Generator | None = None
              ) -> tuple[Tensor, Tensor]:
        """Latent codes from N(0, I); without a generator, the mean codes (zeros)."""
        sizes = (self.config.route_latent, self.config.pose_latent)
        if generator is None:
            return torch.zeros(batch, sizes[0]), torch.zeros(batch, sizes[1])
        return (torch.randn(batch, sizes[0], generator=generator),
                torch.randn(batch, sizes[1], generator=generator))

    # ----------------------------------------------------------------- condition
    def encode_condition(self, request: Request) -> tuple[Tensor, Tensor]:
        """(condition [B, H], local scene map)."""
        local, scene = self.scene(request.grid)
        start = torch.cat([request.start_pelvis[:, 2:],
                           _six(request.start_rotations)], -1)
        end = torch.cat([request.end_pelvis, torch.cos(request.end_heading)[:, None],
                         torch.sin(request.end_heading)[:, None],
                         _six(request.end_rotations)], -1)
        return self.condition(torch.cat([start, end, scene], -1)), local

    # ----------------------------------------------------------------- route
    def route_inputs(self, request: Request, condition: Tensor, local: Tensor
                     ) -> RouteInputs:
        """RouteNet's per-frame inputs (its posterior's too), computed once a request."""
        frames, batch = request.frames, len(condition)
        share = torch.linspace(0.0, 1.0, frames, device=condition.device)
        line = (request.start_pelvis[:, None]
                + share[None, :, None] * (request.end_pelvis - request.start_pelvis)[:, None])
        turn = share[None] * wrap(request.end_heading)[:, None]
        base = torch.cat([line, torch.cos(turn)[..., None], torch.sin(turn)[..., None]], -1)
        phase = phase_features(frames, condition.device).expand(batch, -1, -1)
        under = sample_local(local, request.grid_centre, line[..., :2])
        features = torch.cat([phase, base, under,
                              condition[:, None].expand(-1, frames, -1)], -1)
        return RouteInputs(features, line, turn)

    def route(self, given: RouteInputs, code: Tensor
              ) -> tuple[Float[Tensor, "B T 3"], Float[Tensor, "B T"]]:
        """(pelvis, heading) per frame for latent ``code``."""
        frames = given.features.shape[1]
        residual = self.route_net(torch.cat(
            [given.features, code[:, None].expand(-1, frames, -1)], -1))
        residual = residual * window(frames, code.device)[None, :, None]
        return given.line + residual[..., :3], given.turn + residual[..., 3]

    def route_code(self, given: RouteInputs, pelvis: Tensor, yaw: Tensor
                   ) -> tuple[Tensor, Tensor]:
        return self.route_posterior(torch.cat([given.features, _route(pelvis, yaw)], -1))

    # ----------------------------------------------------------------- poses
    def pose_inputs(self, request: Request, condition: Tensor, local: Tensor,
                    pelvis: Tensor, yaw: Tensor) -> PoseInputs:
        """PoseNet's per-frame inputs on a route (its posterior's too)."""
        frames, batch = request.frames, len(condition)
        share = torch.linspace(0.0, 1.0, frames, device=condition.device)
        between = slerp(request.start_rotations[:, None].expand(-1, frames, -1, -1, -1),
                        request.end_rotations[:, None].expand(-1, frames, -1, -1, -1),
                        share[None, :, None].expand(batch, -1, NUM_ROTATIONS))
        # the ends exactly as given (a slerp through a half turn is not, in float32)
        between = torch.cat([request.start_rotations[:, None], between[:, 1:-1],
                             request.end_rotations[:, None]], 1)[:, :frames]
        phase = phase_features(frames, condition.device).expand(batch, -1, -1)
        under = sample_local(local, request.grid_centre, pelvis[..., :2])
        features = torch.cat([phase, _route(pelvis, yaw), _velocity(pelvis, yaw), under,
                              _six(between), condition[:, None].expand(-1, frames, -1)], -1)
        return PoseInputs(features, between)

    def poses(self, given: PoseInputs, code: Tensor) -> Float[Tensor, "B T 22 3 3"]:
        """Root (heading taken out) and body rotations per frame on the route."""
        frames = given.features.shape[1]
        residual = self.pose_net(torch.cat(
            [given.features, code[:, None].expand(-1, frames, -1)], -1))
        scale = window(frames, code.device)[None, :, None, None]
        turn = residual.unflatten(-1, (NUM_ROTATIONS, 3)) * scale
        return given.between @ axis_angle_to_matrix(turn)

    def pose_code(self, given: PoseInputs, rotations: Tensor) -> tuple[Tensor, Tensor]:
        return self.pose_posterior(torch.cat([given.features, _six(rotations)], -1))


def _six(rotations: Tensor) -> Tensor:
    """22 rotations as one 6D row each: ``[..., 22, 3, 3]`` -> ``[..., 132]``."""
    return matrix_to_rotation_6d(rotations).flatten(-2)


def _route(pelvis: Tensor, yaw: Tensor) -> Tensor:
    return torch.cat([pelvis, torch.cos(yaw)[..., None], torch.sin(yaw)[..., None]], -1)


def _velocity(pelvis: Tensor, yaw: Tensor) -> Tensor:
    """Per frame: the pelvis velocity in the body's heading frame (forward, left, up; per
    frame) and the turn rate; the last frame repeats the one before."""
    step = pelvis[:, 1:] - pelvis[:, :-1]
    c, s = torch.cos(yaw[:, :-1]), torch.sin(yaw[:, :-1])
    forward = c * step[..., 0] + s * step[..., 1]
    left = -s * step[..., 0] + c * step[..., 1]
    turn = wrap(yaw[:, 1:] - yaw[:, :-1])
    rows = torch.stack([forward, left, step[..., 2], turn], -1) * 30.0
    return torch.cat([rows, rows[:, -1:]], 1)
