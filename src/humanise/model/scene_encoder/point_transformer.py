"""Point Transformer (Zhao et al., ICCV 2021): the paper's scene encoder.

Each stage is a transition down followed by ``cfg.blocks[i]`` Point Transformer blocks:

- transition down, stride 1: linear + BatchNorm + ReLU per point; stride s > 1: farthest
  point sampling to ``N // s`` points, then for each the MLP of ``[p_j - p_i, x_j]`` over
  its ``k`` nearest input points, max-pooled;
- block: linear -> vector self-attention -> linear, with a residual, where the attention
  of point i over its k nearest neighbours j is
  ``y_i = sum_j softmax_j(gamma(phi(x_i) - psi(x_j) + delta_ij)) * (alpha(x_j) + delta_ij)``,
  ``delta_ij = theta(p_i - p_j)`` an MLP of the offset; the softmax runs over the
  neighbours, per channel group (the weights are shared by ``GROUPS`` channel groups).

BatchNorm normalises over every point (and neighbour) of the batch, so it works for a batch
of one; in eval mode it uses its running statistics and the network is deterministic.
"""

from __future__ import annotations

import math

import torch
from jaxtyping import Float, Int
from torch import Tensor, nn

from humanise.model.config import SceneEncoderConfig
from humanise.model.scene_encoder.ops import farthest_point_sample, gather_points, knn
from humanise.model.scene_encoder.tokens import SceneTokens
from humanise.model.scene_points import feature_count

GROUPS = 8
"""Channel groups that share one attention weight (the reference's ``share_planes``);
a stage whose width is not a multiple of 8 uses their greatest common divisor."""


class PointNorm(nn.BatchNorm1d):
    """BatchNorm over the last dimension of a ``[..., C]`` tensor (every leading index is
    one sample of the statistics)."""

    def forward(self, x: Tensor) -> Tensor:
        return super().forward(x.reshape(-1, x.shape[-1])).reshape(x.shape)


def linear_bn_relu(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(c_in, c_out, bias=False), PointNorm(c_out),
                         nn.ReLU(inplace=True))


def group(xyz: Float[Tensor, "B N 3"], feats: Float[Tensor, "B N C"],
          centres: Float[Tensor, "B M 3"], idx: Int[Tensor, "B M K"]
          ) -> Float[Tensor, "B M K 3+C"]:
    """``[p_j - p_i, x_j]`` for each centre i and its neighbours j = ``idx[b, i]``."""
    offsets = gather_points(xyz, idx) - centres.unsqueeze(2)
    return torch.cat([offsets, gather_points(feats, idx)], dim=-1)


class TransitionDown(nn.Module):
    """A stage's entry: per-point linear (stride 1) or FPS + kNN grouping + max-pool."""

    def __init__(self, c_in: int, c_out: int, stride: int, neighbours: int):
        super().__init__()
        self.stride = stride
        self.neighbours = neighbours
        self.mlp = linear_bn_relu(c_in if stride == 1 else 3 + c_in, c_out)

    def forward(self, xyz: Float[Tensor, "B N 3"], feats: Float[Tensor, "B N C"]
                ) -> tuple[Tensor, Tensor, Tensor | None]:
        """``(xyz [B, M, 3], feats [B, M, C_out], chosen [B, M] or None)``: M = N // stride
        and ``chosen`` the sampled indices into N (None for stride 1)."""
        if self.stride == 1:
            return xyz, self.mlp(feats), None
        chosen = farthest_point_sample(xyz, max(1, xyz.shape[1] // self.stride))
        centres = gather_points(xyz, chosen)
        idx = knn(centres, xyz, min(self.neighbours, xyz.shape[1]))
        pooled = self.mlp(group(xyz, feats, centres, idx)).amax(dim=2)
        return centres, pooled, chosen


class PointTransformerLayer(nn.Module):
    """Vector self-attention over each point's kNN neighbourhood (paper eq. 3)."""

    def __init__(self, channels: int):
        super().__init__()
        self.groups = math.gcd(channels, GROUPS)
        weights = channels // self.groups
        self.channels = channels
        self.phi = nn.Linear(channels, channels)
        self.psi_alpha = nn.Linear(channels, 2 * channels)  # psi and alpha, gathered at once
        # no bias on delta's last layer: the BatchNorm of gamma removes a constant from the
        # relation and alpha's bias already adds one to the value (and a [B, N, K, C] bias
        # costs a pass over the largest tensor of the network)
        self.theta = nn.Sequential(nn.Linear(3, 3), PointNorm(3), nn.ReLU(inplace=True),
                                   nn.Linear(3, channels, bias=False))
        self.gamma = nn.Sequential(PointNorm(channels), nn.ReLU(inplace=True),
                                   nn.Linear(channels, weights), PointNorm(weights),
                                   nn.ReLU(inplace=True), nn.Linear(weights, weights))

    def forward(self, x: Float[Tensor, "B N C"], idx: Int[Tensor, "B N K"],
                offsets: Float[Tensor, "B N K 3"]) -> Float[Tensor, "B N C"]:
        """``idx``: each point's neighbours; ``offsets``: ``p_i - p_j`` for them. The output
        does not depend on the order of a point's neighbours."""
        b, n, k = idx.shape
        delta = self.theta(offsets)  # [B, N, K, C]
        psi, alpha = gather_points(self.psi_alpha(x), idx).split(self.channels, dim=-1)
        relation = (delta - psi).add_(self.phi(x).unsqueeze(2))  # in place on a new tensor
        weight = self.gamma(relation).softmax(dim=2)  # [B, N, K, C / groups]
        value = (alpha + delta).view(b, n, k, self.groups, -1)
        return (value * weight.unsqueeze(3)).sum(dim=2).reshape(b, n, -1)


class PointTransformerBlock(nn.Module):
    """linear + BN + ReLU -> vector attention + BN + ReLU -> linear + BN, residual, ReLU."""

    def __init__(self, channels: int):
        super().__init__()
        self.linear_in = linear_bn_relu(channels, channels)
        self.attention = PointTransformerLayer(channels)
        self.norm = PointNorm(channels)
        self.linear_out = nn.Sequential(nn.Linear(channels, channels, bias=False),
                                        PointNorm(channels))

    def forward(self, x: Float[Tensor, "B N C"], idx: Int[Tensor, "B N K"],
                offsets: Float[Tensor, "B N K 3"]) -> Float[Tensor, "B N C"]:
        y = torch.relu_(self.norm(self.attention(self.linear_in(x), idx, offsets)))
        return torch.relu_(x + self.linear_out(y))


class PointTransformerStage(nn.Module):
    def __init__(self, c_in: int, c_out: int, stride: int, neighbours: int, blocks: int):
        super().__init__()
        self.neighbours = neighbours
        self.down = TransitionDown(c_in, c_out, stride, neighbours)
        self.blocks = nn.ModuleList(PointTransformerBlock(c_out) for _ in range(blocks))

    def forward(self, xyz: Tensor, feats: Tensor) -> tuple[Tensor, Tensor, Tensor | None]:
        xyz, feats, chosen = self.down(xyz, feats)
        if len(self.blocks):
            idx = knn(xyz, xyz, min(self.neighbours, xyz.shape[1]))
            offsets = xyz.unsqueeze(2) - gather_points(xyz, idx)  # p_i - p_j
            for block in self.blocks:
                feats = block(feats, idx, offsets)
        return xyz, feats, chosen


class PointTransformerEncoder(nn.Module):
    """The Point Transformer encoder of ``cfg`` (see the module docstring)."""

    def __init__(self, cfg: SceneEncoderConfig):
        super().__init__()
        self.in_channels = feature_count(cfg.use_color)
        self.width = cfg.width
        widths = (self.in_channels, *cfg.planes)
        self.stages = nn.ModuleList(
            PointTransformerStage(widths[i], widths[i + 1], cfg.strides[i], cfg.neighbours[i],
                                  cfg.blocks[i])
            for i in range(len(cfg.planes)))

    def forward(self, xyz: Float[Tensor, "B N 3"], features: Float[Tensor, "B N C"]
                ) -> SceneTokens:
        return run_stages(self.stages, xyz, features, self.in_channels)


def run_stages(stages: nn.ModuleList, xyz: Tensor, features: Tensor, in_channels: int
               ) -> SceneTokens:
    """Run stages that each map ``(xyz, feats)`` to ``(xyz, feats, chosen indices or
    None)``, keeping track of where each output point is in the input."""
    if xyz.dim() != 3 or xyz.shape[-1] != 3:
        raise ValueError(f"xyz must be [B, N, 3], got {list(xyz.shape)}")
    if features.shape[:2] != xyz.shape[:2] or features.shape[-1] != in_channels:
        raise ValueError(f"features must be [B, N, {in_channels}] for xyz "
                         f"{list(xyz.shape)}, got {list(features.shape)}")
    b, n, _ = xyz.shape
    index = torch.arange(n, device=xyz.device).expand(b, n)
    levels = []
    feats = features
    for stage in stages:
        xyz, feats, chosen = stage(xyz, feats)
        if chosen is not None:
            index = torch.gather(index, 1, chosen)
        levels.append((xyz, feats))
    return SceneTokens(tokens=feats, xyz=xyz, index=index, levels=levels)
