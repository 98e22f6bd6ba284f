"""Markers and joints for batches of sequences: one body shape per clip, many frames.

The training loss poses the body model's markers for every frame of a batch (``B`` clips of
``T`` frames, one shape per clip). ``SequenceMarkers`` splits that work in two:

- ``prepare(betas)`` computes, once per clip, everything that depends on the shape only
  (a ``SequenceRig``);
- ``rig_markers(rig, trans, rotations)`` (or calling the object) poses the markers and the
  22 canonical joints for all ``B x T`` frames from local rotation *matrices*, so a model
  that predicts 6D rotations needs no axis-angle round trip.

The results equal ``BodyModel.forward(..., lod="markers")`` on the flattened batch with each
clip's betas repeated ``T`` times, and are differentiable in ``trans``, ``rotations`` and the
betas given to ``prepare``.

anny (see ``humanise.body.kinematics`` for the notation). Only the 30 driven bones
(``AnnyBody._driven``) have non-identity local rotations. Any other bone ``b`` inherits the
world rotation of its nearest driven ancestor-or-self ``d``, and its position is
``w_b = w_d + G_d (q_b - q_d)``. So a marker influence of bone ``b`` maps the rest vertex
``v`` to ``G_b A_b (v - h_b) + w_b = G_d l + w_d`` with the per-clip constant
``l = A_b (v - h_b) + q_b - q_d``. Forward kinematics therefore runs over the driven bones
only (one batched product per depth level), and skinning is one matrix product per clip:
``markers[t, m] = sum_d [G_d | w_d] @ S[d, :, m]`` where the ``4 x M`` block ``S[d]`` holds
the weighted offsets ``sum_k w_k l_k`` (rows 0-2) and the weights ``sum_k w_k`` (row 3) of
the influences that bone ``d`` drives. The canonical joints are heads of driven bones.

Other backends (SMPL-X) use a generic path: ``BodyModel.forward`` on the flattened batch with
repeated betas, the rotations turned into axis-angle first. That round trip is the identity on
rotation matrices, so values and gradients (for rotations parametrised on SO(3), e.g. from 6D)
are those of the direct path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from jaxtyping import Float
from torch import Tensor

from humanise.body.skeleton import NUM_JOINTS
from humanise.body.types import BodyModel
from humanise.geometry.rotations import axis_angle_to_matrix, matrix_to_axis_angle


@dataclass(frozen=True)
class SequenceRig:
    """Per-clip rest quantities from ``SequenceMarkers.prepare`` (batch ``B`` clips, or 1 to
    share one shape across the batch).

    Attributes:
        betas: ``[B, S]`` the shapes it was prepared for.
        root: ``[B, 3]`` the rest pelvis joint (anny only, else ``None``).
        offsets: ``[B, D, 3]`` rest offset of each driven bone from its driven parent,
            in the level order of ``SequenceMarkers`` (anny only).
        skin: ``[B, D * 4, M]`` the skinning matrix ``S`` of the module docstring (anny only).
    """

    betas: Float[Tensor, "B S"]
    root: Float[Tensor, "B 3"] | None = None
    offsets: Float[Tensor, "B D 3"] | None = None
    skin: Float[Tensor, "B K M"] | None = None

    @property
    def batch_size(self) -> int:
        return int(self.betas.shape[0])


class SequenceMarkers:
    """Differentiable markers-and-joints forward for ``[B, T]`` batches; see the module doc.

    ``rotations[..., 0, :, :]`` is the global orientation and ``rotations[..., j, :, :]``
    the local rotation of canonical joint ``j`` (what ``axis_angle_to_matrix`` makes of
    ``global_orient`` and ``body_pose``).
    """

    def __init__(self, model: BodyModel) -> None:
        self.model = model
        self.dtype = model.dtype
        self.device = model.device
        self.num_markers = len(model.marker_vertex_ids)
        self.exact_anny = model.backend == "anny" and hasattr(model, "_driven")
        if self.exact_anny:
            self._set_up_anny(model)

    # ------------------------------------------------------------------ anny set-up
    def _set_up_anny(self, model: Any) -> None:
        full = model._full
        all_parents = [int(p) for p in full.bone_parents]
        driven_bones = [bone for _, bone in model._driven]
        driven_joints = [joint for joint, _ in model._driven]
        is_driven = set(driven_bones)

        def driven_ancestor(bone: int) -> int:
            """Nearest driven ancestor-or-self (the root is driven)."""
            while bone not in is_driven:
                bone = all_parents[bone]
            return bone

        parent_bone = {b: (-1 if b == 0 else driven_ancestor(all_parents[b])) for b in driven_bones}
        if parent_bone[driven_bones[0]] != -1 or driven_bones[0] != 0:
            raise RuntimeError("anny's root bone must be the first driven bone")
        depth: dict[int, int] = {}
        for bone in sorted(driven_bones):  # anny's bone order puts parents first
            depth[bone] = 0 if parent_bone[bone] < 0 else depth[parent_bone[bone]] + 1
        # Driven bones ordered by depth (stable), so each level is a contiguous slice whose
        # parents all lie in the previous level.
        order = sorted(range(len(driven_bones)), key=lambda i: depth[driven_bones[i]])
        self._bones = [driven_bones[i] for i in order]
        self._parent_bones = [parent_bone[b] for b in self._bones]
        position = {bone: i for i, bone in enumerate(self._bones)}
        levels: list[tuple[int, int, Tensor | None]] = []  # (start, stop, parent index)
        start = 1
        prev_start, prev_stop = 0, 1
        while start < len(self._bones):
            stop = start
            while stop < len(self._bones) and depth[self._bones[stop]] == depth[self._bones[start]]:
                stop += 1
            local = [position[self._parent_bones[i]] - prev_start for i in range(start, stop)]
            # no gather when the previous level maps one to one, or one parent broadcasts
            same = local == list(range(prev_stop - prev_start)) or (
                prev_stop - prev_start == 1)
            index = None if same else torch.as_tensor(local, device=self.device)
            levels.append((start, stop, index))
            prev_start, prev_stop, start = start, stop, stop
        self._levels = levels
        self._bone_index = torch.as_tensor(self._bones, device=self.device)
        self._parent_index = torch.as_tensor([max(p, 0) for p in self._parent_bones],
                                             device=self.device)
        self._rotation_joint = torch.as_tensor([driven_joints[i] for i in order],
                                               device=self.device)
        self._joint_slot = torch.as_tensor([position[b] for b in model._joint_bone],
                                           device=self.device)

        # marker influences (m, k) of non-zero weight: bone, its driven ancestor, weight
        vertex_ids = torch.as_tensor(np.asarray(model.marker_vertex_ids), device=full.device)
        weights = full.vertex_bone_weights[vertex_ids]
        bones = full.vertex_bone_indices[vertex_ids]
        marker, slot = torch.nonzero(weights > 0, as_tuple=True)
        influence_bones = bones[marker, slot].tolist()
        self._vertex_ids = vertex_ids.to(self.device)
        self._influence_marker = marker.to(self.device)
        self._influence_bone = torch.as_tensor(influence_bones, device=self.device)
        self._influence_driver = torch.as_tensor(
            [driven_ancestor(b) for b in influence_bones], device=self.device)
        self._influence_slot = torch.as_tensor(
            [position[driven_ancestor(b)] for b in influence_bones], device=self.device)
        self._influence_weight = weights[marker, slot].to(device=self.device, dtype=self.dtype)

    # ------------------------------------------------------------------ per clip
    def prepare(self, betas: Float[Tensor, "B S"] | None = None) -> SequenceRig:
        """The rest quantities of ``B`` clips (``betas=None``: one clip of the default shape,
        shared by every clip of the batch). Differentiable in ``betas``."""
        model = self.model
        if betas is None:
            betas = model.default_betas(1)
        if betas.ndim != 2 or betas.shape[1] != model.num_betas:
            raise ValueError(f"expected betas [B, {model.num_betas}], got {tuple(betas.shape)}")
        if not self.exact_anny:
            return SequenceRig(betas=betas)
        anny_model: Any = model
        rest = anny_model._rest_bones(betas)
        heads, rest_to_ref, joints = rest["heads"], rest["rest_to_ref"], rest["reference_joints"]
        batch = betas.shape[0]

        driven = joints[:, self._bone_index]  # [B, D, 3]
        offsets = driven - joints[:, self._parent_index]
        offsets = torch.cat([joints.new_zeros((batch, 1, 3)), offsets[:, 1:]], dim=1)

        # l = A_b (v - h_b) + q_b - q_d, for every influence (m, k) with weight > 0
        full = anny_model._full
        coeffs = rest["coeffs"]
        rest_vertices = full.template_vertices[self._vertex_ids][None] + torch.einsum(
            "cpd,bc->bpd", full.blendshapes[:, self._vertex_ids], coeffs)  # [B, M, 3]
        bone, marker = self._influence_bone, self._influence_marker
        local = rest_vertices[:, marker] - heads[:, bone]
        if rest_to_ref is not None:
            local = (rest_to_ref[:, bone] @ local[..., None])[..., 0]
        local = local + joints[:, bone] - joints[:, self._influence_driver]
        weight = self._influence_weight
        rows = torch.cat([local * weight[:, None], weight[None, :, None].expand(batch, -1, 1)],
                         dim=-1)  # [B, P, 4]
        num_slots, num_markers = len(self._bones), self.num_markers
        target = self._influence_slot * num_markers + marker
        skin = rows.new_zeros((batch, num_slots * num_markers, 4)).index_add(1, target, rows)
        skin = skin.reshape(batch, num_slots, num_markers, 4).transpose(2, 3)
        skin = skin.reshape(batch, num_slots * 4, num_markers)
        return SequenceRig(betas=betas, root=joints[:, 0], offsets=offsets, skin=skin)

    # ------------------------------------------------------------------ per frame
    def __call__(
        self,
        rig: SequenceRig,
        trans: Float[Tensor, "B T 3"],
        rotations: Float[Tensor, "B T 22 3 3"],
    ) -> tuple[Float[Tensor, "B T M 3"], Float[Tensor, "B T 22 3"]]:
        """Markers ``[B, T, M, 3]`` and joints ``[B, T, 22, 3]`` of every frame."""
        if trans.ndim != 3 or trans.shape[-1] != 3:
            raise ValueError(f"expected trans [B, T, 3], got {tuple(trans.shape)}")
        batch, frames = trans.shape[:2]
        if rotations.shape != (batch, frames, NUM_JOINTS, 3, 3):
            raise ValueError(f"expected rotations [{batch}, {frames}, {NUM_JOINTS}, 3, 3], "
                             f"got {tuple(rotations.shape)}")
        if rig.batch_size not in (1, batch):
            raise ValueError(f"the rig has {rig.batch_size} clips, the batch {batch}")
        if not self.exact_anny:
            return self._generic(rig, trans, rotations)
        assert rig.root is not None and rig.offsets is not None and rig.skin is not None

        local = rotations.index_select(2, self._rotation_joint)  # [B, T, D, 3, 3]
        offsets = rig.offsets[:, None, :, :, None]  # [B, 1, D, 3, 1]
        rot = local[:, :, :1]
        pos = (rig.root[:, None] + trans)[:, :, None]
        world_rot, world_pos = [rot], [pos]
        for start, stop, index in self._levels:
            if index is not None:
                rot, pos = rot.index_select(2, index), pos.index_select(2, index)
            pos = pos + (rot @ offsets[:, :, start:stop])[..., 0]
            rot = rot @ local[:, :, start:stop]
            world_rot.append(rot)
            world_pos.append(pos)
        positions = torch.cat(world_pos, dim=2)  # [B, T, D, 3]
        joints = positions.index_select(2, self._joint_slot)

        # [G_d | w_d] for all d, as [B, T * 3, D * 4], times the per-clip skin [B, D * 4, M]
        posed = torch.cat([torch.cat(world_rot, dim=2), positions[..., None]], dim=-1)
        posed = posed.permute(0, 1, 3, 2, 4).reshape(batch, frames * 3, -1)
        skin = rig.skin.expand(batch, -1, -1)
        markers = torch.bmm(posed, skin).reshape(batch, frames, 3, -1).transpose(2, 3)
        return markers, joints

    def from_axis_angle(
        self,
        rig: SequenceRig,
        trans: Float[Tensor, "B T 3"],
        global_orient: Float[Tensor, "B T 3"],
        body_pose: Float[Tensor, "B T 21 3"],
    ) -> tuple[Float[Tensor, "B T M 3"], Float[Tensor, "B T 22 3"]]:
        """``self(rig, trans, rotations)`` from axis-angle, like ``BodyModel.forward``."""
        rotations = axis_angle_to_matrix(torch.cat([global_orient[:, :, None], body_pose], 2))
        return self(rig, trans, rotations)

    def _generic(
        self, rig: SequenceRig, trans: Tensor, rotations: Tensor
    ) -> tuple[Tensor, Tensor]:
        batch, frames = trans.shape[:2]
        axis_angle = matrix_to_axis_angle(rotations.reshape(batch * frames, NUM_JOINTS, 3, 3))
        betas = rig.betas.expand(batch, -1).repeat_interleave(frames, dim=0)
        out = self.model.forward(trans.reshape(batch * frames, 3), axis_angle[:, 0],
                                 axis_angle[:, 1:], betas, lod="markers")
        return (out.markers.reshape(batch, frames, -1, 3),
                out.joints.reshape(batch, frames, NUM_JOINTS, 3))


__all__ = ["SequenceMarkers", "SequenceRig"]
