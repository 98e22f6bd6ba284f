"""Body models on the canonical 22-joint skeleton.

``load(backend)`` returns a ``BodyModel``: ``anny`` (default, open licence, ships with the
package) or ``smplx`` (the user's own SMPL-X model files, see ``humanise.body.smplx_backend``).
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any

from humanise.body.skeleton import JOINT_NAMES, NUM_BODY_JOINTS, NUM_JOINTS, PARENTS
from humanise.errors import UserError

if TYPE_CHECKING:
    import torch

    from humanise.body.types import BodyModel, BodyOutput, LevelOfDetail

BACKENDS = ("anny", "smplx")


def __getattr__(name: str) -> Any:
    # torch loads only when a model is used: the skeleton tables (and the synthesis
    # workers, which need only them) stay light
    if name in ("BodyModel", "BodyOutput", "LevelOfDetail"):
        from humanise.body import types

        return getattr(types, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def check_backend(backend: str) -> None:
    """A one-line error for a body backend we do not have (before loading anything)."""
    if backend not in BACKENDS:
        raise UserError(f"unknown body backend {backend!r}; choose one of {', '.join(BACKENDS)}")


def load(
    backend: str = "anny", device: str | torch.device = "cpu", dtype: torch.dtype | None = None
) -> BodyModel:
    """Load a body model (float32 unless ``dtype``). Models are cached per (backend, device,
    dtype) in the process."""
    import torch

    check_backend(backend)
    return _load_cached(backend, str(torch.device(device)), dtype or torch.float32)


@functools.lru_cache(maxsize=8)
def _load_cached(backend: str, device: str, dtype: torch.dtype) -> BodyModel:
    if backend == "anny":
        from humanise.body.anny_backend import AnnyBody

        return AnnyBody(device=device, dtype=dtype)
    from humanise.body.smplx_backend import SmplxBody

    return SmplxBody(device=device, dtype=dtype)


def rest_height(model: BodyModel, betas: torch.Tensor | None = None) -> float:
    """Standing height in metres: the vertical extent of the rest-pose mesh."""
    import torch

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
    "check_backend",
    "load",
    "rest_height",
]
