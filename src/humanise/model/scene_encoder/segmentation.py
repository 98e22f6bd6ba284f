"""A per-point NYU40 segmentation head for pre-training a scene encoder.

Feature propagation climbs back from the coarsest of ``SceneTokens.levels`` to the input
points, U-Net style: at each finer level, the coarser features are interpolated onto its
points (3-NN inverse distance), concatenated with the level's own features (the skip) and
mixed by linear + BatchNorm + ReLU to the level's width. When the first stage already
downsamples, a last interpolation reaches the input points. A two-layer classifier then
gives logits over the 41 NYU40 classes (0: unlabelled, which the loss ignores).
"""

from __future__ import annotations

import torch
from jaxtyping import Float
from torch import Tensor, nn

from humanise.model.config import SceneEncoderConfig
from humanise.model.scene_encoder.ops import interpolate
from humanise.model.scene_encoder.point_transformer import linear_bn_relu

NUM_CLASSES = 41
"""NYU40 classes and the unlabelled class 0 (``humanise.scene.labels``)."""


class SegmentationHead(nn.Module):
    """Per-point logits from the levels of a scene encoder built from the same config."""

    def __init__(self, cfg: SceneEncoderConfig, num_classes: int = NUM_CLASSES):
        super().__init__()
        planes = cfg.planes
        self.first_stride = cfg.strides[0]
        # up[i] brings level i + 1 down to level i (finest first)
        self.up = nn.ModuleList(linear_bn_relu(planes[i + 1] + planes[i], planes[i])
                                for i in range(len(planes) - 1))
        self.classifier = nn.Sequential(linear_bn_relu(planes[0], planes[0]),
                                        nn.Linear(planes[0], num_classes))

    def forward(self, levels: list[tuple[Tensor, Tensor]], xyz: Float[Tensor, "B N 3"]
                ) -> Float[Tensor, "B N K"]:
        """``levels`` of ``SceneTokens`` for the input points ``xyz``; ``K`` classes."""
        if len(levels) != len(self.up) + 1:
            raise ValueError(f"expected {len(self.up) + 1} levels, got {len(levels)}")
        points, feats = levels[-1]
        for i in range(len(levels) - 2, -1, -1):
            finer_xyz, finer_feats = levels[i]
            lifted = interpolate(finer_xyz, points, feats)
            feats = self.up[i](torch.cat([lifted, finer_feats], dim=-1))
            points = finer_xyz
        if self.first_stride != 1:
            feats = interpolate(xyz, points, feats)
        return self.classifier(feats)
