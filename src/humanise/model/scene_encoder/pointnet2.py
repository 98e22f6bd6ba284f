"""PointNet++ set-abstraction encoder (Qi et al., NeurIPS 2017): the paper's ablation.

One set abstraction per stage of the config: farthest point sampling to ``N // stride``
centres (every point for stride 1), the ``k`` nearest input points of each centre (kNN
rather than a ball query, so that every centre has ``k`` neighbours and the sizes match the
Point Transformer's), a shared three-layer MLP of ``[p_j - p_i, x_j]`` and a max-pool over
the neighbours. Same interface, token count and width as the Point Transformer for the same
config; ``cfg.blocks`` is not used.
"""

from __future__ import annotations

from jaxtyping import Float
from torch import Tensor, nn

from humanise.model.config import SceneEncoderConfig
from humanise.model.scene_encoder.ops import farthest_point_sample, gather_points, knn
from humanise.model.scene_encoder.point_transformer import group, linear_bn_relu, run_stages
from humanise.model.scene_encoder.tokens import SceneTokens
from humanise.model.scene_points import feature_count

MLP_LAYERS = 3
"""Shared-MLP layers per set abstraction (PointNet++'s SSG encoders use three)."""


class SetAbstraction(nn.Module):
    def __init__(self, c_in: int, c_out: int, stride: int, neighbours: int):
        super().__init__()
        self.stride = stride
        self.neighbours = neighbours
        layers = [linear_bn_relu(3 + c_in, c_out)]
        layers += [linear_bn_relu(c_out, c_out) for _ in range(MLP_LAYERS - 1)]
        self.mlp = nn.Sequential(*layers)

    def forward(self, xyz: Float[Tensor, "B N 3"], feats: Float[Tensor, "B N C"]
                ) -> tuple[Tensor, Tensor, Tensor | None]:
        """``(centres [B, M, 3], feats [B, M, C_out], chosen [B, M] or None)``."""
        chosen = None
        centres = xyz
        if self.stride > 1:
            chosen = farthest_point_sample(xyz, max(1, xyz.shape[1] // self.stride))
            centres = gather_points(xyz, chosen)
        idx = knn(centres, xyz, min(self.neighbours, xyz.shape[1]))
        return centres, self.mlp(group(xyz, feats, centres, idx)).amax(dim=2), chosen


class PointNet2Encoder(nn.Module):
    """The PointNet++ encoder of ``cfg`` (see the module docstring)."""

    def __init__(self, cfg: SceneEncoderConfig):
        super().__init__()
        self.in_channels = feature_count(cfg.use_color)
        self.width = cfg.width
        widths = (self.in_channels, *cfg.planes)
        self.stages = nn.ModuleList(
            SetAbstraction(widths[i], widths[i + 1], cfg.strides[i], cfg.neighbours[i])
            for i in range(len(cfg.planes)))

    def forward(self, xyz: Float[Tensor, "B N 3"], features: Float[Tensor, "B N C"]
                ) -> SceneTokens:
        return run_stages(self.stages, xyz, features, self.in_channels)
