"""Scene encoders: a scene's points to a few scene tokens (paper section 4.1).

``build_scene_encoder(cfg)`` returns the Point Transformer (Zhao et al. 2021, the paper's
encoder) or the PointNet++ set-abstraction encoder (the paper's ablation). Both take
``(xyz [B, N, 3], features [B, N, C])`` (``humanise.model.scene_points``: C =
``feature_count(cfg.use_color)``) and return ``SceneTokens`` with ``S = N //
prod(cfg.strides)`` tokens (``cfg.num_tokens`` for ``N = cfg.num_points``) of width
``D = cfg.width``.

Positions enter only as offsets between points (kNN neighbourhoods, relative xyz), never as
features, so shifting a scene in x and y shifts the token positions and leaves the token
features unchanged (up to float rounding): the training loop caches tokens on that. The
networks are deterministic: their farthest point sampling starts at index 0.
"""

from __future__ import annotations

from torch import nn

from humanise.model.config import SceneEncoderConfig
from humanise.model.scene_encoder.tokens import SceneTokens

__all__ = ["SceneTokens", "build_scene_encoder", "check_config"]


def build_scene_encoder(cfg: SceneEncoderConfig) -> nn.Module:
    """The encoder ``cfg.kind`` names, sized by ``cfg``, in training mode (as any new module).

    Raises:
        ValueError: an unknown kind, or per-stage fields of different lengths.
    """
    check_config(cfg)
    if cfg.kind == "point_transformer":
        from humanise.model.scene_encoder.point_transformer import PointTransformerEncoder

        return PointTransformerEncoder(cfg)
    if cfg.kind == "pointnet2":
        from humanise.model.scene_encoder.pointnet2 import PointNet2Encoder

        return PointNet2Encoder(cfg)
    raise ValueError(f"unknown scene encoder kind {cfg.kind!r}; "
                     "choose point_transformer or pointnet2")


def check_config(cfg: SceneEncoderConfig) -> None:
    """``ValueError`` unless the per-stage fields agree and every size is positive."""
    stages = len(cfg.planes)
    lengths = {"blocks": len(cfg.blocks), "strides": len(cfg.strides),
               "neighbours": len(cfg.neighbours)}
    if stages == 0 or any(length != stages for length in lengths.values()):
        raise ValueError(f"scene encoder: planes has {stages} stages but "
                         + ", ".join(f"{k} {v}" for k, v in lengths.items()))
    if min(cfg.planes) < 1 or min(cfg.strides) < 1 or min(cfg.neighbours) < 1 \
            or min(cfg.blocks) < 0:
        raise ValueError("scene encoder: planes, strides and neighbours must be positive "
                         "and blocks non-negative")
    if cfg.num_tokens < 1:
        raise ValueError(f"scene encoder: {cfg.num_points} points leave no token after "
                         f"strides {cfg.strides}")


__all__ = ["SceneTokens", "build_scene_encoder", "check_config"]
