"""The body markers of the loss: per-clip body shapes, every frame posed."""

from __future__ import annotations

import torch
from torch import Tensor

from humanise.model.losses import MarkersFn
from humanise.model.representation import MotionRepresentation


def markers_function(representation: MotionRepresentation, device: torch.device,
                     backend: str = "anny") -> MarkersFn:
    from humanise import body
    from humanise.body.markers import SequenceMarkers

    posed = SequenceMarkers(body.load(backend, device=device))

    def markers(betas: Tensor, trans: Tensor, rotations: Tensor) -> Tensor:
        return posed(posed.prepare(betas), trans, rotations)[0]

    return markers
