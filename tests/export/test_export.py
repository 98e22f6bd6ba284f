"""Export to BVH, glTF and SMPL-X: each file, read back by an independent reader (our BVH
parser, a glTF reader written from the specification, trimesh, the AMASS importer), gives
the motion we exported."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch

from humanise.body.skeleton import JOINT_NAMES, Y_UP_TO_Z_UP
from humanise.cli.main import main
from humanise.motion import measures, save_motion
from humanise.motion.bvh import forward, import_bvh, read_bvh
from humanise.synth.actions import procedural
from tests.export.gltf_reader import accessor, posed_at, read_glb

C = np.array(Y_UP_TO_Z_UP)


@pytest.fixture(scope="module")
def sit(anny_model):
    """A procedural sit on the average body (a BVH re-import poses the average body)."""
    motion = procedural("sit", 2)
    return dataclasses.replace(motion, betas=anny_model.default_betas(1)[0].double().numpy())


def _joints(motion, model) -> np.ndarray:
    return measures.pose(motion, model, "markers").joints


# ----------------------------------------------------------------------------- BVH
def test_the_bvh_hierarchy_poses_the_motion_joint_for_joint(sit, anny_model, tmp_path):
    from humanise.export.bvh import BVH_NAMES, write_bvh

    clip = read_bvh(write_bvh(sit, anny_model, tmp_path / "sit.bvh"))
    assert clip.values.shape[0] == sit.num_frames and clip.fps == 30.0
    assert sorted(clip.names) == sorted(BVH_NAMES.values())
    _, positions = forward(clip)  # the file's own forward kinematics, y-up
    order = [clip.names.index(BVH_NAMES[name]) for name in JOINT_NAMES]
    np.testing.assert_allclose(positions[:, order] @ C.T, _joints(sit, anny_model),
                               atol=1e-5)


def test_every_leaf_of_the_bvh_ends_in_an_end_site(sit, anny_model, tmp_path):
    from humanise.export.bvh import write_bvh

    text = write_bvh(sit, anny_model, tmp_path / "sit.bvh").read_text()
    hierarchy = text.split("MOTION")[0]
    assert hierarchy.count("End Site") == 5  # head, two toes, two hands
    assert hierarchy.count("JOINT") == len(JOINT_NAMES) - 1 and "ROOT Hips" in hierarchy


def test_the_bvh_round_trip_through_motion_import(sit, anny_model, tmp_path):
    bvh = tmp_path / "sit.bvh"
    assert main(["export", str(_saved(sit, tmp_path)), "--out", str(bvh)]) == 0
    back = tmp_path / "back.npz"
    assert main(["motion", "import", str(bvh), "--as-is", "--out", str(back)]) == 0
    from humanise.motion import load_motion

    again = load_motion(back)
    assert again.num_frames == sit.num_frames
    error = np.linalg.norm(_joints(again, anny_model) - _joints(sit, anny_model), axis=-1)
    assert error.max() < 0.01


def test_a_cleaned_import_of_an_exported_clip_moves_only_the_planted_feet(realdata,
                                                                          anny_model,
                                                                          tmp_path):
    """A clip that ``motion import`` made (grounded, feet locked) comes back from its
    export through the default import with its upper body in place."""
    from humanise.export.bvh import write_bvh

    imported = import_bvh(realdata / "cmu" / "131_02.bvh", anny_model)
    again = import_bvh(write_bvh(imported, anny_model, tmp_path / "cmu.bvh"), anny_model)
    error = np.linalg.norm(_joints(again, anny_model) - _joints(imported, anny_model),
                           axis=-1)
    upper = [JOINT_NAMES.index(n) for n in JOINT_NAMES if "knee" not in n
             and "ankle" not in n and "foot" not in n]
    assert error[:, upper].max() < 0.01 and np.median(error) < 0.001


# ---------------------------------------------------------------------------- glTF
@pytest.fixture(scope="module")
def glb(sit, anny_model, tmp_path_factory):
    from humanise.export.gltf import write_gltf

    return write_gltf(sit, anny_model, tmp_path_factory.mktemp("gltf") / "sit.glb")


def test_the_glb_skins_the_body_as_the_body_model_does(glb, sit, anny_model):
    document, binary = read_glb(glb)
    frame = sit.num_frames // 2
    nodes, vertices = posed_at(document, binary, frame)
    ours = anny_model.forward(*(torch.as_tensor(a[frame:frame + 1], dtype=torch.float32)
                                for a in (sit.trans, sit.global_orient, sit.body_pose)),
                              torch.as_tensor(sit.betas[None], dtype=torch.float32),
                              lod="full")
    rig = anny_model.rig(torch.as_tensor(sit.betas[None], dtype=torch.float32))
    heads = nodes[[1 + rig.driven[j][0] for j in range(len(JOINT_NAMES))], :3, 3] @ C.T
    np.testing.assert_allclose(heads, ours.joints[0].double().numpy(), atol=1e-5)
    error = np.linalg.norm(vertices @ C.T - ours.vertices[0].double().numpy(), axis=1)
    # a vertex with at most 4 influences is skinned exactly; the others lose their weakest
    few = (rig.joint_weights > 0).sum(1) <= 4
    assert few.mean() > 0.5
    assert error[few].max() < 1e-4
    assert error.max() < 0.015 and error.mean() < 5e-4


def test_trimesh_reads_the_glb(glb, anny_model):
    import trimesh

    scene = trimesh.load(glb)
    (mesh,) = scene.geometry.values()
    assert len(mesh.vertices) == anny_model.num_vertices
    assert len(mesh.faces) == len(anny_model.faces)


def test_the_animation_has_a_key_per_frame(glb, sit, anny_model):
    document, binary = read_glb(glb)
    animation = document["animations"][0]
    times = accessor(document, binary, animation["samplers"][0]["input"])
    np.testing.assert_allclose(times, np.arange(sit.num_frames) / 30.0, atol=1e-6)
    rig = anny_model.rig()
    assert len(animation["channels"]) == 1 + sum(len(b) for b in rig.driven)
    weights = accessor(document, binary,
                       document["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"])
    np.testing.assert_allclose(weights.sum(1), 1.0, atol=1e-6)


def test_gltf_json_holds_the_same_content_as_the_glb(glb, sit, anny_model, tmp_path):
    import base64

    from humanise.export.gltf import write_gltf

    document = json.loads(write_gltf(sit, anny_model, tmp_path / "sit.gltf").read_text())
    uri = document["buffers"][0].pop("uri")
    binary = base64.b64decode(uri.split(",", 1)[1])
    glb_document, glb_binary = read_glb(glb)
    assert document == glb_document and binary == glb_binary


def test_a_scene_rides_along_as_points(sit, tmp_path):
    glb_path = tmp_path / "with_room.glb"
    assert main(["export", str(_saved(sit, tmp_path)), "--out", str(glb_path),
                 "--scene", "procedural:3"]) == 0
    from humanise.scene.specs import load_scene_spec

    scene = load_scene_spec("procedural:3")
    document, binary = read_glb(glb_path)
    (points,) = document["meshes"][1]["primitives"]
    assert points["mode"] == 0
    np.testing.assert_allclose(accessor(document, binary, points["attributes"]["POSITION"]),
                               scene.points, atol=1e-6)


# --------------------------------------------------------------------------- SMPL-X
def test_smplx_export_round_trips_through_the_amass_importer(tmp_path):
    from humanise.body.smplx_backend import SmplxBody
    from humanise.export.smplx import write_amass
    from humanise.motion.amass import import_amass
    from tests.body.smpl_fixture import write_smplx_fixture

    model = SmplxBody(model_path=write_smplx_fixture(tmp_path / "SMPLX_NEUTRAL.npz"),
                      dtype=torch.float64)
    walk = procedural("walk", 1)
    rng = np.random.default_rng(0)
    motion = dataclasses.replace(walk, betas=rng.normal(0, 0.5, model.num_betas),
                                 body_backend="smplx")
    path = write_amass(motion, model, tmp_path / "walk_stageii.npz")
    with np.load(path) as arrays:
        assert {"trans", "root_orient", "pose_body", "betas", "mocap_frame_rate"} <= set(arrays)
        assert arrays["pose_body"].shape == (motion.num_frames, 63)
    back = import_amass(path, model)
    np.testing.assert_allclose(_joints(back, model), _joints(motion, model), atol=1e-6)
    np.testing.assert_allclose(back.betas, motion.betas, atol=1e-9)


def test_smplx_export_of_an_anny_motion_is_refused(sit, tmp_path, capsys):
    out = tmp_path / "sit.npz"
    assert main(["export", str(_saved(sit, tmp_path)), "--format", "smplx",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "smplx body backend" in err and len(err.splitlines()) == 1 and not out.exists()


@pytest.mark.parametrize("extra, message", [
    (["--out", "x.bvh", "--sample", "3"], "sample index 3 out of range"),
    (["--out", "x.glb", "--format", "bvh"], "a bvh file ends in .bvh"),
    (["--out", "x.bvh", "--scene", "procedural:1"], "gltf export only"),
])
def test_bad_export_requests_get_one_line(sit, tmp_path, capsys, monkeypatch, extra,
                                          message):
    monkeypatch.chdir(tmp_path)
    status = main(["export", str(_saved(sit, tmp_path)), *extra])
    err = capsys.readouterr().err.strip()
    assert status == 2 and message in err and len(err.splitlines()) == 1
    assert not list(tmp_path.glob("x.*"))


def _saved(motion, folder):
    path = folder / "motion.npz"
    if not path.exists():
        save_motion(motion, path)
    return path
