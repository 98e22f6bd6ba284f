"""Scene-language fusion (paper section 4.1): one self-attention layer over
[scene tokens; word tokens], or the paper's ablation, plain concatenation."""

from __future__ import annotations

import torch
from jaxtyping import Bool, Float
from torch import Tensor, nn


def mlp(*widths: int, final_activation: bool = False) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(widths[:-1], widths[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if i < len(widths) - 2 or final_activation:
            layers.append(nn.GELU())
    return nn.Sequential(*layers)


class Fused:
    """What fusion returns: the updated scene tokens, the pooled scene feature, the
    language feature and the [CLS]-to-scene attention (None for concatenation)."""

    def __init__(self, scene_tokens: Tensor, scene: Tensor, language: Tensor,
                 attention: Tensor | None) -> None:
        self.scene_tokens = scene_tokens  # [B, S, W]
        self.scene = scene  # [B, W]
        self.language = language  # [B, W]
        self.attention = attention  # [B, S] or None


class SelfAttentionFusion(nn.Module):
    def __init__(self, width: int, heads: int, dropout: float) -> None:
        super().__init__()
        self.attention = nn.MultiheadAttention(width, heads, dropout=dropout, batch_first=True)
        self.norm1 = nn.LayerNorm(width)
        self.feed_forward = mlp(width, 2 * width, width)
        self.norm2 = nn.LayerNorm(width)
        self.dropout = nn.Dropout(dropout)
        self.pool = mlp(width + 3, width, width)

    def forward(self, scene: Float[Tensor, "B S W"], scene_xyz: Float[Tensor, "B S 3"],
                words: Float[Tensor, "B L W"], word_mask: Bool[Tensor, "B L"]) -> Fused:
        tokens = torch.cat([scene, words], dim=1)
        pad = torch.cat([torch.zeros_like(scene[..., 0], dtype=torch.bool), ~word_mask], 1)
        update, weights = self.attention(tokens, tokens, tokens, key_padding_mask=pad,
                                         need_weights=True, average_attn_weights=True)
        tokens = self.norm1(tokens + self.dropout(update))
        tokens = self.norm2(tokens + self.dropout(self.feed_forward(tokens)))
        count = scene.shape[1]
        scene_tokens, cls = tokens[:, :count], tokens[:, count]
        pooled = self.pool(torch.cat([scene_tokens, scene_xyz], -1)).max(dim=1).values
        # [CLS]'s attention on the scene tokens, renormalised over them (it also attends
        # to the words)
        on_scene = weights[:, count, :count]
        return Fused(scene_tokens, pooled, cls,
                     on_scene / on_scene.sum(-1, keepdim=True).clamp(min=1e-12))


class ConcatFusion(nn.Module):
    """No interaction: max-pooled scene tokens (with positions) beside the [CLS] feature."""

    def __init__(self, width: int, heads: int, dropout: float) -> None:
        super().__init__()
        self.pool = mlp(width + 3, width, width)

    def forward(self, scene: Float[Tensor, "B S W"], scene_xyz: Float[Tensor, "B S 3"],
                words: Float[Tensor, "B L W"], word_mask: Bool[Tensor, "B L"]) -> Fused:
        pooled = self.pool(torch.cat([scene, scene_xyz], -1)).max(dim=1).values
        return Fused(scene, pooled, words[:, 0], None)


FUSIONS: dict[str, type[nn.Module]] = {"self_attention": SelfAttentionFusion,
                                       "concat": ConcatFusion}
