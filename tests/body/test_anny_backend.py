"""anny-specific facts: heights from the phenotype, equality with anny's own forward pass,
the proxy on the full surface, and the cache layout."""

from __future__ import annotations

import json

import anny
import numpy as np
import pytest
import torch
import trimesh

from humanise import body
from humanise.body.anny_backend import ANNY_BONES
from humanise.cache import cache_dir
from humanise.geometry.rotations import axis_angle_to_matrix


def test_default_height_is_annys_average_adult(anny_model):
    # anny's default phenotype (all 0.5) is an adult of about 1.625 m
    assert 1.60 < body.rest_height(anny_model) < 1.65


def test_height_follows_the_height_phenotype(anny_model):
    index = anny_model.beta_names.index("height")
    heights = []
    for value in (0.2, 0.5, 0.8):
        betas = anny_model.default_betas(1)
        betas[0, index] = value
        heights.append(body.rest_height(anny_model, betas))
    assert heights[0] < heights[1] < heights[2]
    assert 1.2 < heights[0] and heights[2] < 2.1


def test_matches_annys_own_forward_pass(anny_model):
    """Our kinematics (world-aligned local rotations, pelvis-centred global rotation) must
    reproduce anny's 'local-ref' forward pass with the same rotations on the mapped bones."""
    g = torch.Generator().manual_seed(11)
    batch = 3
    trans, orient = torch.randn(batch, 3, generator=g), torch.randn(batch, 3, generator=g)
    pose = 0.5 * torch.randn(batch, 21, 3, generator=g)
    betas = torch.rand(batch, anny_model.num_betas, generator=g) * 0.6 + 0.2
    ours = anny_model.forward(trans, orient, pose, betas)

    reference_model = anny.Anny().to(torch.float32)
    labels = list(reference_model.bone_labels)
    delta = torch.eye(4).repeat(batch, len(labels), 1, 1)
    rotations = axis_angle_to_matrix(torch.cat([orient[:, None], pose], 1))
    for j, name in enumerate(body.JOINT_NAMES):
        for bone in ANNY_BONES[name]:
            delta[:, labels.index(bone), :3, :3] = rotations[:, j]
    delta[:, 0, :3, 3] = anny_model.rest_joints(betas)[:, 0] + trans
    reference = reference_model(pose_parameters=delta, phenotype_kwargs=betas,
                                pose_parameterization="local-ref")
    torch.testing.assert_close(ours.vertices, reference["vertices"], atol=2e-5, rtol=0)
    heads = reference["bone_poses"][:, [labels.index(ANNY_BONES[n][0])
                                        for n in body.JOINT_NAMES], :3, 3]
    torch.testing.assert_close(ours.joints, heads, atol=2e-5, rtol=0)


@pytest.mark.parametrize("seed", [0, 1])
def test_proxy_lies_on_the_full_surface(anny_model, seed):
    g = torch.Generator().manual_seed(seed)
    args = (torch.zeros(1, 3), 0.3 * torch.randn(1, 3, generator=g),
            0.4 * torch.randn(1, 21, 3, generator=g))
    full = anny_model.forward(*args, lod="full").vertices[0].numpy()
    proxy = anny_model.forward(*args, lod="proxy").vertices[0].numpy()
    mesh = trimesh.Trimesh(full, anny_model.faces, process=False)
    _, distance, _ = trimesh.proximity.closest_point(mesh, proxy)
    assert np.percentile(distance, 95) < 0.01
    assert distance.max() < 0.03
    assert len(anny_model.proxy_faces) > 0 and anny_model.proxy_faces.max() < len(proxy)


def test_cache_keeps_only_the_compact_files(anny_model):
    anny_cache = cache_dir("anny")
    ready = list(anny_cache.glob("READY-anny-*.json"))
    assert len(ready) == 1
    kept = json.loads(ready[0].read_text())["files"]
    assert len(kept) == 2 and all("build_compact_model_data" in f for f in kept)
    files = [p for p in anny_cache.rglob("*.safetensors")]
    assert sorted(str(p.relative_to(anny_cache)) for p in files) == sorted(kept)
    assert sum(p.stat().st_size for p in files) < 80e6
