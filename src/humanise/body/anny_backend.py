"""The default body backend: anny (Apache-2.0 code, CC0 MakeHuman data, all on PyPI).

The canonical skeleton drives a subset of anny's 104 bones (``ANNY_BONES``); every other
bone keeps its reference pose. Shape parameters are anny's six phenotype values in [0, 1]
(0.5 is the average adult, about 1.63 m tall). The proxy is anny's decimated
``notoes_collapse10pc`` topology (1,229 vertices) posed by the same bones.

anny's first start builds about 830 MB of intermediate data; we build it in a staging
folder under the project cache and keep only the two compact files it loads afterwards.
"""

from __future__ import annotations

import contextlib
import fcntl
import importlib.metadata
import json
import logging
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from typing import Any

import numpy as np
import torch
from jaxtyping import Float
from torch import Tensor

from humanise.body.kinematics import forward_kinematics, linear_blend_skinning, skinning_transforms
from humanise.body.skeleton import JOINT_NAMES, PARENTS
from humanise.body.types import BodyOutput, LevelOfDetail, Rig
from humanise.cache import cache_dir
from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.geometry.sampling import farthest_point_sampling
from humanise.io_utils import write_text_atomic

logger = logging.getLogger(__name__)

AnnyModel = Any  # anny.Anny; its buffers are untyped module attributes

PROXY_TOPOLOGY = "notoes_collapse10pc"
NUM_MARKERS = 67

# Canonical joint -> the anny bones that take its rotation; the first one's head is the joint.
ANNY_BONES: dict[str, tuple[str, ...]] = {
    "pelvis": ("root",),
    "left_hip": ("upperleg01.L",),
    "right_hip": ("upperleg01.R",),
    "spine1": ("spine04",),
    "left_knee": ("lowerleg01.L",),
    "right_knee": ("lowerleg01.R",),
    "spine2": ("spine03",),
    "left_ankle": ("foot.L",),
    "right_ankle": ("foot.R",),
    "spine3": ("spine02",),
    # the foot joint bends the toes, all five together
    "left_foot": tuple(f"toe{i}-1.L" for i in (3, 1, 2, 4, 5)),
    "right_foot": tuple(f"toe{i}-1.R" for i in (3, 1, 2, 4, 5)),
    "neck": ("neck01",),
    "left_collar": ("clavicle.L",),
    "right_collar": ("clavicle.R",),
    "head": ("head",),
    "left_shoulder": ("upperarm01.L",),
    "right_shoulder": ("upperarm01.R",),
    "left_elbow": ("lowerarm01.L",),
    "right_elbow": ("lowerarm01.R",),
    "left_wrist": ("wrist.L",),
    "right_wrist": ("wrist.R",),
}

# Bones whose vertices make poor markers (small, fast-moving or inside the head).
_NO_MARKER_BONE_PREFIXES = ("finger", "metacarpal", "toe", "eye")


@contextlib.contextmanager
def _without_cuda_driver_warning() -> Iterator[None]:
    """Drop the line that warp's native code prints on stderr on machines without a CUDA
    driver (harmless: anny runs on the CPU); everything else printed there is kept."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as captured:
        os.dup2(captured.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            captured.seek(0)
            for line in captured.read().decode(errors="replace").splitlines(keepends=True):
                if "CUDA driver" not in line:
                    sys.stderr.write(line)


def _configure_caches() -> None:
    anny_cache = cache_dir("anny")
    os.environ.setdefault("ANNY_CACHE_DIR", str(anny_cache))
    warp_cache = cache_dir("warp")
    os.environ.setdefault("WARP_CACHE_PATH", str(warp_cache))
    with contextlib.suppress(ImportError):
        import warp

        # warp logs its banner and kernel loads on stdout, which would spoil --json output
        warp.config.log_level = warp.LOG_ERROR
        warp.config.kernel_cache_dir = str(warp_cache)


@contextlib.contextmanager
def _locked(path: os.PathLike[str] | str) -> Iterator[None]:
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _load_anny_models() -> tuple[AnnyModel, AnnyModel]:
    """The full and the proxy anny models, float64 on the CPU, building the cache once.

    The first build writes into a staging folder; only the compact files anny loads
    afterwards are moved into the cache, and a READY file records them last, so an
    interrupted build is simply redone.
    """
    _configure_caches()
    root = cache_dir()
    anny_cache = cache_dir("anny")
    ready = anny_cache / f"READY-anny-{importlib.metadata.version('anny')}.json"
    with _locked(root / "anny.lock"):
        if not ready.exists():
            logger.warning("building the anny body model cache under %s (once, about a minute)",
                           anny_cache)
        with _without_cuda_driver_warning():
            import anny
            import anny.paths

            if ready.exists():
                anny.paths.set_anny_cache_path(anny_cache)
                return anny.Anny(), anny.Anny(topology=PROXY_TOPOLOGY)
            staging = root / f"anny-build-{os.getpid()}"
            shutil.rmtree(staging, ignore_errors=True)
            try:
                anny.paths.set_anny_cache_path(staging)
                full, proxy = anny.Anny(), anny.Anny(topology=PROXY_TOPOLOGY)
                kept = []
                for built in sorted(staging.glob("v*/build_compact_model_data_*.safetensors")):
                    target = anny_cache / built.parent.name / built.name
                    target.parent.mkdir(parents=True, exist_ok=True)
                    os.replace(built, target)
                    kept.append(str(target.relative_to(anny_cache)))
                write_text_atomic(ready, json.dumps({"anny": anny.__version__, "files": kept}))
            finally:
                shutil.rmtree(staging, ignore_errors=True)
                anny.paths.set_anny_cache_path(anny_cache)
            return full, proxy


class AnnyBody(torch.nn.Module):
    """``BodyModel`` backed by anny. See the module docstring."""

    backend = "anny"
    joint_names = JOINT_NAMES
    parents = PARENTS

    def __init__(self, device: str | torch.device = "cpu", dtype: torch.dtype = torch.float32):
        super().__init__()
        full, proxy = _load_anny_models()
        self._full = full.to(device=device, dtype=dtype)
        self._proxy = proxy.to(device=device, dtype=dtype)
        self.dtype = dtype
        self.device = torch.device(device)
        self.beta_names = tuple(full.phenotype_labels)
        self.num_betas = len(self.beta_names)
        labels = list(full.bone_labels)
        if list(proxy.bone_labels) != labels:
            raise RuntimeError("anny's proxy topology has a different rig")
        bone_parents = [int(p) for p in full.bone_parents]
        ref = full.reference_bone_orientations
        self._reference_orientations = (
            None if ref is None else ref.to(device=device, dtype=dtype)
        )

        # Each canonical joint's anny bones; joint_bone[j] is the bone whose head is joint j.
        self._driven = [(j, labels.index(b)) for j, name in enumerate(JOINT_NAMES)
                        for b in ANNY_BONES[name]]
        self._joint_bone = [labels.index(ANNY_BONES[name][0]) for name in JOINT_NAMES]

        self.faces = full.faces.cpu().numpy().astype(np.int64)
        self.proxy_faces = proxy.faces.cpu().numpy().astype(np.int64)
        self.num_vertices = int(full.template_vertices.shape[0])
        self.num_proxy_vertices = int(proxy.template_vertices.shape[0])
        self.marker_vertex_ids = self._choose_markers(labels)

        # The markers and joints depend on a few bones only: pose just those (see kinematics).
        weights = full.vertex_bone_weights[self.marker_vertex_ids]
        # bone slots of zero weight may name any bone: point them at the root
        bone_ids = torch.where(weights > 0, full.vertex_bone_indices[self.marker_vertex_ids], 0)
        marker_bones = bone_ids[weights > 0]
        needed = sorted({0, *self._joint_bone, *(b for _, b in self._driven),
                         *marker_bones.tolist()})
        self._sparse = _BoneSubset(needed, bone_parents)
        self._all = _BoneSubset(list(range(len(labels))), bone_parents)
        self._marker_bone_indices = torch.as_tensor(
            self._sparse.position(bone_ids),
            device=device,
        )
        self._marker_bone_weights = weights.to(device=device, dtype=dtype)

    # ----------------------------------------------------------------- set-up helpers
    def _choose_markers(self, labels: list[str]) -> np.ndarray:
        """67 vertices spread over the body (farthest-point sampling on the rest mesh),
        avoiding fingers, toes and eyes. Deterministic: starts at the top of the head."""
        full = self._full
        with torch.no_grad():
            coeffs = self._coefficients(full, self.default_betas(1))
            rest = full.get_rest_vertices(coeffs)[0].double().cpu().numpy()
        bad_bones = [i for i, name in enumerate(labels)
                     if name.startswith(_NO_MARKER_BONE_PREFIXES)]
        weights = full.vertex_bone_weights.cpu().numpy()
        bones = full.vertex_bone_indices.cpu().numpy()
        on_bad = np.isin(bones, bad_bones) & (weights > 0)
        candidates = np.flatnonzero(~on_bad.any(axis=1))
        start = int(np.argmax(rest[candidates, 2]))
        chosen = farthest_point_sampling(rest[candidates], NUM_MARKERS, start_index=start)
        return candidates[chosen].astype(np.int64)

    @staticmethod
    def _coefficients(model: AnnyModel, betas: Tensor) -> Tensor:
        batch = betas.shape[0]
        empty = betas.new_zeros((batch, 0))
        return model._get_phenotype_blendshape_coefficients(  # pinned anny==0.6.2
            betas, empty.expand(batch, len(model.local_change_labels)),
            empty.expand(batch, len(model.facial_action_labels)),
        )

    # ----------------------------------------------------------------- BodyModel API
    def default_betas(self, batch_size: int = 1) -> Float[Tensor, "B 6"]:
        return torch.full((batch_size, self.num_betas), 0.5, dtype=self.dtype, device=self.device)

    def _rest_bones(self, betas: Tensor) -> dict[str, Tensor]:
        """Rest heads ``h``, rest-to-reference rotations ``A`` and reference joints ``q``."""
        full = self._full
        coeffs = self._coefficients(full, betas)
        rest = full._get_cached_rest_model(coeffs) if full.bone_orientation == "cached" \
            else full.get_rest_model(coeffs)
        poses = rest["rest_bone_poses"]
        heads, orient = poses[..., :3, 3], poses[..., :3, :3]
        ref = self._reference_orientations
        rest_to_ref = None if ref is None else ref @ orient.transpose(-1, -2)
        # q_c = q_p + A_p (h_c - h_p), with the root's A taken as I (anny's convention)
        return {"coeffs": coeffs, "heads": heads, "rest_to_ref": rest_to_ref,
                "reference_joints": _reference_heads(heads, rest_to_ref, self._all.parents)}

    def rest_joints(self, betas: Tensor | None = None) -> Float[Tensor, "B 22 3"]:
        betas = self.default_betas(1) if betas is None else betas
        return self._rest_bones(betas)["reference_joints"][:, self._joint_bone]

    @torch.no_grad()
    def rig(self, betas: Tensor | None = None) -> Rig:
        """All of anny's bones, its full mesh in anny's rest pose and its skin weights; the
        inverse bind matrices ``[A_b | -A_b h_b]`` carry the rest-to-reference turn of
        each bone (see ``humanise.body.kinematics``)."""
        betas = self.default_betas(1) if betas is None else betas[:1]
        rest = self._rest_bones(betas)
        full = self._full
        heads = rest["heads"][0].double()
        turn = (torch.eye(3, dtype=torch.float64).expand(len(heads), 3, 3)
                if rest["rest_to_ref"] is None else rest["rest_to_ref"][0].double())
        inverse_bind = torch.zeros(len(heads), 4, 4, dtype=torch.float64)
        inverse_bind[:, :3, :3] = turn
        inverse_bind[:, :3, 3] = -(turn @ heads[..., None])[..., 0]
        inverse_bind[:, 3, 3] = 1.0
        weights = full.vertex_bone_weights
        indices = torch.where(weights > 0, full.vertex_bone_indices, 0)
        driven = tuple(tuple(b for j2, b in self._driven if j2 == j)
                       for j in range(len(JOINT_NAMES)))
        return Rig(bone_names=tuple(full.bone_labels),
                   parents=tuple(int(p) for p in full.bone_parents),
                   reference_positions=rest["reference_joints"][0].double().cpu().numpy(),
                   inverse_bind=inverse_bind.cpu().numpy(),
                   vertices=full.get_rest_vertices(rest["coeffs"])[0].double().cpu().numpy(),
                   faces=self.faces, joint_indices=indices.cpu().numpy().astype(np.int64),
                   joint_weights=weights.double().cpu().numpy(), driven=driven)

    def forward(
        self,
        trans: Float[Tensor, "B 3"],
        global_orient: Float[Tensor, "B 3"],
        body_pose: Float[Tensor, "B 21 3"],
        betas: Float[Tensor, "B 6"] | None = None,
        lod: LevelOfDetail = "full",
    ) -> BodyOutput:
        batch = trans.shape[0]
        if body_pose.shape[-2:] != (21, 3) or global_orient.shape[-1] != 3:
            raise ValueError(f"expected body_pose [B, 21, 3], got {tuple(body_pose.shape)}")
        if betas is None:
            betas = self.default_betas(1)
        shared_shape = betas.shape[0] == 1 or (
            not betas.requires_grad and bool((betas == betas[:1]).all())
        )
        rest = self._rest_bones(betas[:1] if shared_shape else betas)

        subset = self._all if lod in ("full", "proxy") else self._sparse
        local = torch.eye(3, dtype=self.dtype, device=self.device).repeat(
            batch, len(subset.bones), 1, 1
        )
        rotations = axis_angle_to_matrix(torch.cat([global_orient[:, None], body_pose], 1))
        for joint, bone in self._driven:
            local[:, subset.position(bone)] = rotations[:, joint]
        reference = rest["reference_joints"][:, subset.bones]
        root_position = reference[:, 0] + trans
        world_rot, world_pos = forward_kinematics(subset.parents, local, root_position, reference)
        rest_to_ref = None if rest["rest_to_ref"] is None else rest["rest_to_ref"][:, subset.bones]
        transforms = skinning_transforms(world_rot, world_pos, rest_to_ref,
                                         rest["heads"][:, subset.bones])
        joints = world_pos[:, [subset.position(b) for b in self._joint_bone]]

        marker_rest = _rest_vertices(self._full, rest["coeffs"], self.marker_vertex_ids)
        marker_transforms = (transforms if subset is self._sparse
                             else transforms[:, self._sparse.bones])
        markers = linear_blend_skinning(marker_rest, marker_transforms,
                                        self._marker_bone_indices, self._marker_bone_weights)
        if lod == "markers":
            vertices = markers.new_zeros((batch, 0, 3))
        else:
            model = self._full if lod == "full" else self._proxy
            coeffs = rest["coeffs"] if lod == "full" else self._coefficients(
                model, betas[:1] if shared_shape else betas)
            rest_vertices = model.get_rest_vertices(coeffs).expand(batch, -1, -1)
            vertices = model.get_skinned_vertices(rest_vertices, transforms)
        return BodyOutput(vertices=vertices, joints=joints, markers=markers, lod=lod)


class _BoneSubset:
    """A subset of anny's bones (sorted, root first) with each bone's nearest kept ancestor.

    Dropping a bone whose local rotation is the identity leaves the kinematics unchanged:
    ``G`` passes through it and positions follow the reference joints (see kinematics).
    """

    def __init__(self, bones: list[int], all_parents: list[int]) -> None:
        self.bones = bones
        self._position = {bone: i for i, bone in enumerate(bones)}
        parents = []
        for bone in bones:
            ancestor = all_parents[bone]
            while ancestor >= 0 and ancestor not in self._position:
                ancestor = all_parents[ancestor]
            parents.append(-1 if ancestor < 0 else self._position[ancestor])
        self.parents = parents

    def position(self, bone: int | Tensor) -> int | np.ndarray:
        if isinstance(bone, Tensor):
            return np.vectorize(self._position.__getitem__)(bone.cpu().numpy())
        return self._position[bone]


def _reference_heads(heads: Tensor, rest_to_ref: Tensor | None, parents: list[int]) -> Tensor:
    if rest_to_ref is None:
        return heads
    offsets = heads[:, 1:] - heads[:, parents[1:]]
    A = rest_to_ref.clone()
    A[:, 0] = torch.eye(3, dtype=heads.dtype, device=heads.device)
    rotated = (A[:, parents[1:]] @ offsets[..., None])[..., 0]
    # accumulate along the tree: parents precede children in anny's bone order
    out = [heads[:, 0]]
    for bone in range(1, heads.shape[1]):
        out.append(out[parents[bone]] + rotated[:, bone - 1])
    return torch.stack(out, dim=1)


def _rest_vertices(model: AnnyModel, coeffs: Tensor, vertex_ids: np.ndarray) -> Tensor:
    idx = torch.as_tensor(vertex_ids, device=coeffs.device)
    return model.template_vertices[idx][None] + torch.einsum(
        "cpd,bc->bpd", model.blendshapes[:, idx], coeffs
    )
