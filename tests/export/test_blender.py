"""Real Blender reads what we export: the GLB (its armature, its frames, one joint's world
position at one frame) and the BVH (the same), against our own posing. Blender runs as the
``bpy`` module from PyPI in its own virtual environment (``make install-blender``, part of
``make test``'s set-up); the test skips, saying so, where it is missing."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
import torch

from humanise.body.skeleton import JOINT_NAMES
from humanise.synth.actions import procedural

ROOT = Path(__file__).resolve().parents[2]
BLENDER_PYTHON = Path(os.environ.get("HUMANISE_BLENDER_PYTHON",
                                     ROOT / ".venv-blender" / "bin" / "python"))
FRAME, JOINT = 40, "left_wrist"


@pytest.fixture(scope="module")
def blender_python() -> Path:
    if not BLENDER_PYTHON.is_file():
        pytest.skip(f"no Blender Python at {BLENDER_PYTHON}: run `make install-blender` (bpy "
                    "5.0.1 from PyPI, about 370 MB) or set HUMANISE_BLENDER_PYTHON")
    return BLENDER_PYTHON


def test_blender_reads_our_glb_and_bvh(blender_python, anny_model, tmp_path):
    from humanise.export.bvh import BVH_NAMES, write_bvh
    from humanise.export.gltf import write_gltf

    motion = procedural("walk", 5)
    glb = write_gltf(motion, anny_model, tmp_path / "walk.glb")
    bvh = write_bvh(motion, anny_model, tmp_path / "walk.bvh")
    rig = anny_model.rig(torch.as_tensor(motion.betas[None], dtype=torch.float32))
    glb_bone = rig.bone_names[rig.driven[JOINT_NAMES.index(JOINT)][0]]
    run = subprocess.run([str(blender_python), str(Path(__file__).with_name("blender_check.py")),
                          str(glb), glb_bone, str(bvh), BVH_NAMES[JOINT], str(FRAME)],
                         capture_output=True, text=True, timeout=300)
    lines = [line for line in run.stdout.splitlines() if line.startswith("RESULT ")]
    assert run.returncode == 0 and lines, run.stderr[-2000:]
    result = json.loads(lines[-1][len("RESULT "):])
    ours = anny_model.forward(*(torch.as_tensor(a[FRAME:FRAME + 1], dtype=torch.float32)
                                for a in (motion.trans, motion.global_orient,
                                          motion.body_pose)),
                              torch.as_tensor(motion.betas[None], dtype=torch.float32),
                              lod="markers").joints[0, JOINT_NAMES.index(JOINT)].numpy()
    gltf, bvh_read = result["gltf"], result["bvh"]
    assert gltf["bones"] == len(rig.bone_names) and gltf["vertices"] == anny_model.num_vertices
    assert gltf["frames"][1] - gltf["frames"][0] == motion.num_frames - 1
    assert bvh_read["bones"] == len(JOINT_NAMES)
    assert bvh_read["frames"][1] - bvh_read["frames"][0] == motion.num_frames - 1
    # Blender turns both files' y-up into its z-up: the joint lands where we have it
    np.testing.assert_allclose(gltf["head"], ours, atol=1e-3)
    np.testing.assert_allclose(bvh_read["head"], ours, atol=1e-3)
