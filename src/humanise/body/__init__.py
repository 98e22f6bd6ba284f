"""Body models on the canonical 22-joint skeleton.

``load(backend)`` returns a ``BodyModel``: ``anny`` (default, open licence, ships with the
package) or ``smplx`` (the user's own SMPL-X model files, see ``humanise.body.smplx_backend``).
"""

from __future__ import annotations

import functools

import torch

from humanise.body.skeleton import JOINT_NAMES, NUM_BODY_JOINTS, NUM_JOINTS, PARENTS
from humanise.body.types import BodyModel, BodyOutput, LevelOfDetail
from humanise.errors import UserError

BACKENDS = ("anny", "smplx")


def load(
    backend: str = "anny", device: str | torch.device = "cpu", dtype: torch.dtype = torch.float32
) -> BodyModel:
    """Load a body model. Models are cached per (backend, device, dtype) in the process."""
    if backend not in BACKENDS:
        raise UserError(f"unknown body backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    return _load_cached(backend, str(torch.device(device)), dtype)


@functools.lru_cache(maxsize=8)
def _load_cached(backend: str, device: str, dtype: torch.dtype) -> BodyModel:
    if backend == "anny":
        from humanise.body.anny_backend import AnnyBody

        return AnnyBody(device=device, dtype=dtype)
    from humanise.body.smplx_backend import SmplxBody

    return SmplxBody(device=device, dtype=dtype)


def rest_height(model: BodyModel, betas: torch.Tensor | None = None) -> float:
    """Standing height in metres: the vertical extent of the rest-pose mesh."""
    batch = 1
    zeros = torch.zeros(batch, 3, dtype=model.dtype, device=model.device)
    with torch.no_grad():
        out = model.forward(zeros, zeros, torch.zeros(batch, NUM_BODY_JOINTS, 3, dtype=model.dtype,
                                                      device=model.device), betas)
    z = out.vertices[0, :, 2]
    return float(z.max() - z.min())


__all__ = [
    "BACKENDS",
    "JOINT_NAMES",
    "NUM_BODY_JOINTS",
    "NUM_JOINTS",
    "PARENTS",
    "BodyModel",
    "BodyOutput",
    "LevelOfDetail",
    "load",
    "rest_height",
]
