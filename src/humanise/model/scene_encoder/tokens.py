"""What a scene encoder returns (its own module, so the encoders and their users import
it without going through the package)."""

from __future__ import annotations

from dataclasses import dataclass

from jaxtyping import Float, Int
from torch import Tensor


@dataclass
class SceneTokens:
    """The output of a scene encoder.

    Attributes:
        tokens: ``[B, S, D]`` features of the scene tokens (the last stage's output).
        xyz: ``[B, S, 3]`` their positions, a subset of the input points.
        index: ``[B, S]`` int64 index of each token's position in the input points (read a
            token's instance id or class through it).
        levels: per stage ``(xyz [B, N_l, 3], feats [B, N_l, C_l])``, finest first; the last
            one is ``(xyz, tokens)``. A segmentation decoder climbs back up through them.
    """

    tokens: Float[Tensor, "B S D"]
    xyz: Float[Tensor, "B S 3"]
    index: Int[Tensor, "B S"]
    levels: list[tuple[Tensor, Tensor]]
