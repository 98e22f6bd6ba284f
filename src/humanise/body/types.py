"""The body model interface that every backend implements."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
import torch
from jaxtyping import Float
from torch import Tensor

LevelOfDetail = Literal["full", "proxy", "markers"]


@dataclass(frozen=True)
class BodyOutput:
    """What ``BodyModel.forward`` returns; the fields are the same for every level of detail.

    Attributes:
        vertices: ``[B, V, 3]`` posed vertices of the full mesh (``lod="full"``), of the
            low-resolution proxy (``lod="proxy"``), or ``[B, 0, 3]`` for ``lod="markers"``.
        joints: ``[B, 22, 3]`` the canonical joints (``humanise.body.JOINT_NAMES``).
        markers: ``[B, M, 3]`` the sparse surface markers (``BodyModel.marker_vertex_ids``).
        lod: which mesh ``vertices`` holds.
    """

    vertices: Float[Tensor, "B V 3"]
    joints: Float[Tensor, "B 22 3"]
    markers: Float[Tensor, "B M 3"]
    lod: LevelOfDetail


@dataclass(frozen=True)
class Rig:
    """A body shape as a skinned mesh for animation tools (glTF export), z-up, metres.

    Posing it the glTF way gives the backend's own mesh (without SMPL-X's pose correctives):
    each bone ``b`` has a local rotation (the identity unless it is one of ``driven[j]``,
    which take canonical joint ``j``'s rotation) and the local translation
    ``reference_positions[b] - reference_positions[parents[b]]`` (the root: its reference
    position plus the motion's ``trans``); its world matrix ``M_b`` times
    ``inverse_bind[b]`` is its skinning matrix, applied to ``vertices`` with the weights.
    """

    bone_names: tuple[str, ...]
    parents: tuple[int, ...]
    """Each bone's parent (-1: the root); parents precede their children."""
    reference_positions: Float[np.ndarray, "N 3"]
    """Bone heads in the pose whose rotations are all identity (the canonical rest)."""
    inverse_bind: Float[np.ndarray, "N 4 4"]
    vertices: Float[np.ndarray, "V 3"]
    """The mesh in bind space (what the inverse bind matrices map from)."""
    faces: np.ndarray
    """``[F, 3]`` vertex indices."""
    joint_indices: np.ndarray
    """``[V, K]`` bones of each vertex's influences (0 where the weight is 0)."""
    joint_weights: Float[np.ndarray, "V K"]
    driven: tuple[tuple[int, ...], ...]
    """Per canonical joint (``JOINT_NAMES`` order), the bones that take its rotation; the
    first one's head is the joint."""


@runtime_checkable
class BodyModel(Protocol):
    """A differentiable, batched body model on the canonical 22-joint skeleton.

    Units are metres; the body frame is z-up, facing -y (see ``humanise.body.skeleton``).
    ``trans`` moves the whole body; ``global_orient`` rotates it about the rest-pose pelvis
    joint, so the posed pelvis is at ``rest_joints(betas)[:, 0] + trans`` (SMPL's convention).
    """

    backend: str
    joint_names: tuple[str, ...]
    parents: tuple[int, ...]
    num_betas: int
    beta_names: tuple[str, ...]
    faces: np.ndarray  # [F, 3] int64, indices into the full mesh's vertices
    proxy_faces: np.ndarray  # [F_p, 3] int64, indices into the proxy's vertices
    marker_vertex_ids: np.ndarray  # [M] int64, indices into the full mesh's vertices
    num_vertices: int
    num_proxy_vertices: int
    dtype: torch.dtype
    device: torch.device

    def default_betas(self, batch_size: int = 1) -> Float[Tensor, "B S"]:
        """The backend's average body shape, ``[B, num_betas]``."""
        ...

    def rest_joints(self, betas: Float[Tensor, "B S"] | None = None) -> Float[Tensor, "B 22 3"]:
        """Joint positions in the rest pose (all rotations zero, no translation)."""
        ...

    def forward(
        self,
        trans: Float[Tensor, "B 3"],
        global_orient: Float[Tensor, "B 3"],
        body_pose: Float[Tensor, "B 21 3"],
        betas: Float[Tensor, "B S"] | None = None,
        lod: LevelOfDetail = "full",
    ) -> BodyOutput:
        """Pose the body. Rotations are axis-angle; ``betas`` default to the average shape
        and may have batch size 1 to share one shape across the batch."""
        ...

    def rig(self, betas: Float[Tensor, "1 S"] | None = None) -> Rig:
        """The body of shape ``betas`` (default: the average) as a skinned mesh."""
        ...
