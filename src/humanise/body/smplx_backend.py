"""Optional body backend: SMPL-X (or SMPL / SMPL+H) from the user's own model files.

The model files are licence-gated, so we never ship them: put ``SMPLX_NEUTRAL.npz`` (or
``SMPLX_MALE.npz`` / ``SMPLX_FEMALE.npz``) in the folder named by ``$HUMANISE_SMPLX_DIR``
(directly or in a ``smplx/`` subfolder). We read the ``.npz`` with ``allow_pickle=False`` and
pose it with our own linear blend skinning (the same formulas as the ``smplx`` package), so
nothing a user hands us is unpickled; ``.pkl`` model files are refused.

SMPL-family files are y-up and face +z; we turn them into the canonical frame (z-up, facing
-y) by ``Y_UP_TO_Z_UP``, a +90 degree rotation about x, so both backends share one rest frame.

Only the 22 body joints are driven; jaw, eyes and fingers stay at zero rotation. The proxy is
a fixed subset of 1,024 vertices (farthest-point sampled) and has no faces.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np
import torch
from jaxtyping import Float
from torch import Tensor

from humanise.body import skeleton
from humanise.body.kinematics import forward_kinematics, linear_blend_skinning, skinning_transforms
from humanise.body.skeleton import JOINT_NAMES, NUM_JOINTS, PARENTS
from humanise.body.types import BodyOutput, LevelOfDetail, Rig
from humanise.errors import UserError
from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.geometry.sampling import farthest_point_sampling

ENV_VAR = "HUMANISE_SMPLX_DIR"
NUM_MARKERS = 67
NUM_PROXY_VERTICES = 1024
Y_UP_TO_Z_UP = np.array(skeleton.Y_UP_TO_Z_UP)
_REQUIRED_KEYS = ("v_template", "f", "shapedirs", "posedirs", "J_regressor", "weights",
                  "kintree_table")


def find_model_file(gender: str = "neutral", model_dir: str | Path | None = None) -> Path:
    """The SMPL-X ``.npz`` for ``gender``, or a ``UserError`` that says where to put it."""
    folder = model_dir or os.environ.get(ENV_VAR)
    name = f"SMPLX_{gender.upper()}.npz"
    if not folder:
        raise UserError(f"SMPL-X model files not found: set {ENV_VAR} to a folder holding {name} "
                        "(download it from smpl-x.is.tue.mpg.de after accepting its licence)")
    folder = Path(folder).expanduser()
    for candidate in (folder / name, folder / "smplx" / name):
        if candidate.is_file():
            return candidate
    pickled = [p for p in (folder / name.replace(".npz", ".pkl"),
                           folder / "smplx" / name.replace(".npz", ".pkl")) if p.exists()]
    if pickled:
        raise UserError(f"only the .npz SMPL-X files are read (we never unpickle model files); "
                        f"found {pickled[0].name}, put {name} beside it", folder)
    raise UserError(f"SMPL-X model files not found: put {name} in this folder ({ENV_VAR}) "
                    "or in its smplx/ subfolder", folder)


def read_model_file(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an SMPL-family ``.npz``, checked; object arrays are never unpickled."""
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in _REQUIRED_KEYS if k not in data.files]
            if missing:
                raise UserError(f"not an SMPL-X model file: missing {', '.join(missing)}", path)
            arrays = {k: np.asarray(data[k]) for k in _REQUIRED_KEYS}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as error:
        raise UserError(f"cannot read SMPL-X model file ({error})", path) from None
    vertices = arrays["v_template"].shape[0]
    joints = arrays["J_regressor"].shape[0]
    if (arrays["weights"].shape != (vertices, joints) or joints < NUM_JOINTS
            or arrays["posedirs"].shape[:2] != (vertices, 3)
            or arrays["shapedirs"].shape[:2] != (vertices, 3)):
        raise UserError("inconsistent SMPL-X model arrays (shapes do not match)", path)
    rotation = Y_UP_TO_Z_UP
    arrays["v_template"] = arrays["v_template"].astype(np.float64) @ rotation.T
    for key in ("shapedirs", "posedirs"):
        arrays[key] = np.einsum("ij,vjl->vil", rotation, arrays[key].astype(np.float64))
    return arrays


class SmplxBody(torch.nn.Module):
    """``BodyModel`` for SMPL-family model files; see the module docstring."""

    backend = "smplx"
    joint_names = JOINT_NAMES
    parents = PARENTS
    v_template: Tensor
    shapedirs: Tensor
    posedirs: Tensor
    J_regressor: Tensor
    bone_indices: Tensor
    bone_weights: Tensor

    def __init__(self, device: str | torch.device = "cpu", dtype: torch.dtype = torch.float32,
                 gender: str = "neutral", num_betas: int = 10,
                 model_path: str | Path | None = None) -> None:
        super().__init__()
        path = Path(model_path) if model_path else find_model_file(gender)
        arrays = read_model_file(path)
        self.dtype, self.device = dtype, torch.device(device)

        def tensor(array: np.ndarray) -> Tensor:
            return torch.as_tensor(np.asarray(array, dtype=np.float64), device=device).to(dtype)

        self.num_betas = min(num_betas, arrays["shapedirs"].shape[2])
        self.beta_names = tuple(f"beta{i}" for i in range(self.num_betas))
        self.register_buffer("v_template", tensor(arrays["v_template"]), persistent=False)
        self.register_buffer("shapedirs", tensor(arrays["shapedirs"][:, :, : self.num_betas]),
                             persistent=False)
        posedirs = arrays["posedirs"]
        self.register_buffer("posedirs", tensor(posedirs.reshape(-1, posedirs.shape[2]).T),
                             persistent=False)
        self.register_buffer("J_regressor", tensor(arrays["J_regressor"]), persistent=False)
        weights = arrays["weights"]
        self.model_parents = [-1] + [int(p) for p in arrays["kintree_table"][0, 1:]]
        if tuple(self.model_parents[:NUM_JOINTS]) != PARENTS:
            raise UserError("the first 22 joints are not SMPL's body skeleton", path)
        self.num_model_joints = len(self.model_parents)
        # sparse influences (at most 4 bones a vertex in SMPL-X) for the subset skinning
        k = int(min(8, weights.shape[1]))
        order = np.argsort(-weights, axis=1)[:, :k]
        self.register_buffer("bone_indices", torch.as_tensor(order, device=device),
                             persistent=False)
        self.register_buffer("bone_weights", tensor(np.take_along_axis(weights, order, 1)),
                             persistent=False)
        self.faces = np.asarray(arrays["f"], dtype=np.int64)
        self.num_vertices = int(arrays["v_template"].shape[0])

        rest = arrays["v_template"].astype(np.float64)
        start = int(np.argmax(rest[:, 2]))  # top of the head
        self.marker_vertex_ids = farthest_point_sampling(
            rest, min(NUM_MARKERS, len(rest)), start)
        self.proxy_vertex_ids = farthest_point_sampling(
            rest, min(NUM_PROXY_VERTICES, len(rest)), start)
        self.proxy_faces = np.zeros((0, 3), dtype=np.int64)
        self.num_proxy_vertices = len(self.proxy_vertex_ids)

    def default_betas(self, batch_size: int = 1) -> Float[Tensor, "B S"]:
        return torch.zeros(batch_size, self.num_betas, dtype=self.dtype, device=self.device)

    def _shaped(self, betas: Tensor) -> tuple[Tensor, Tensor]:
        vertices = self.v_template + torch.einsum("bl,vdl->bvd", betas, self.shapedirs)
        joints = torch.einsum("jv,bvd->bjd", self.J_regressor, vertices)
        return vertices, joints

    def rest_joints(self, betas: Tensor | None = None) -> Float[Tensor, "B 22 3"]:
        betas = self.default_betas(1) if betas is None else betas
        return self._shaped(betas)[1][:, :NUM_JOINTS]

    @torch.no_grad()
    def rig(self, betas: Tensor | None = None) -> Rig:
        """Every joint of the model file (the hands and face keep their rest rotation),
        the shaped mesh and its skin weights; without the pose correctives, which no
        skinned-mesh format carries."""
        betas = self.default_betas(1) if betas is None else betas[:1]
        vertices, joints = self._shaped(betas)
        joints64 = joints[0].double().cpu().numpy()
        inverse_bind = np.tile(np.eye(4), (len(joints64), 1, 1))
        inverse_bind[:, :3, 3] = -joints64
        weights = self.bone_weights.double().cpu().numpy()
        indices = np.where(weights > 0, self.bone_indices.cpu().numpy(), 0)
        names = tuple(JOINT_NAMES) + tuple(f"joint{j}" for j in
                                           range(NUM_JOINTS, self.num_model_joints))
        return Rig(bone_names=names, parents=tuple(self.model_parents),
                   reference_positions=joints64, inverse_bind=inverse_bind,
                   vertices=vertices[0].double().cpu().numpy(), faces=self.faces,
                   joint_indices=indices.astype(np.int64), joint_weights=weights,
                   driven=tuple((j,) for j in range(NUM_JOINTS)))

    def forward(
        self,
        trans: Float[Tensor, "B 3"],
        global_orient: Float[Tensor, "B 3"],
        body_pose: Float[Tensor, "B 21 3"],
        betas: Float[Tensor, "B S"] | None = None,
        lod: LevelOfDetail = "full",
    ) -> BodyOutput:
        batch = trans.shape[0]
        betas = self.default_betas(1) if betas is None else betas
        shaped, rest_joints = self._shaped(betas)
        local = torch.eye(3, dtype=self.dtype, device=self.device).repeat(
            batch, self.num_model_joints, 1, 1)
        local[:, :NUM_JOINTS] = axis_angle_to_matrix(torch.cat([global_orient[:, None],
                                                                body_pose], 1))
        rot, pos = forward_kinematics(self.model_parents, local,
                                      rest_joints[:, 0] + trans, rest_joints)
        transforms = skinning_transforms(rot, pos, None, rest_joints.expand(batch, -1, -1))
        pose_feature = (local[:, 1:] - torch.eye(3, dtype=self.dtype, device=self.device)
                        ).reshape(batch, -1)
        offsets = (pose_feature @ self.posedirs).reshape(batch, -1, 3)

        def posed(ids: np.ndarray | None) -> Tensor:
            sel = slice(None) if ids is None else torch.as_tensor(ids, device=self.device)
            rest_v = shaped[:, sel] + offsets[:, sel]
            return linear_blend_skinning(rest_v, transforms, self.bone_indices[sel],
                                         self.bone_weights[sel])

        markers = posed(self.marker_vertex_ids)
        if lod == "markers":
            vertices = markers.new_zeros((batch, 0, 3))
        else:
            vertices = posed(None if lod == "full" else self.proxy_vertex_ids)
        return BodyOutput(vertices=vertices, joints=pos[:, :NUM_JOINTS], markers=markers, lod=lod)
