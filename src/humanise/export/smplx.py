"""SMPL-X export in the AMASS npz layout, for motions posed on the ``smplx`` backend.

AMASS poses a y-up SMPL-X model in a z-up world: ``root_orient`` is the pelvis's world
rotation of the y-up model, ``pose_body`` the 21 local rotations in the model's axes, and
the posed pelvis is ``trans + J0`` (``J0`` the rest pelvis in model coordinates). Our
canonical frame is the model turned to z-up by ``C = Y_UP_TO_Z_UP``, so (the inverse of
``humanise.motion.amass``): ``root_orient = R_global C``, each local ``L = C^T L' C`` and
``trans = rest_pelvis + trans' - C^T rest_pelvis``. ``humanise motion import`` of the file on
the smplx backend gives the motion back.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from humanise.body.skeleton import Y_UP_TO_Z_UP
from humanise.body.types import BodyModel
from humanise.errors import UserError
from humanise.io_utils import write_npz
from humanise.motion.types import Motion

_C = np.array(Y_UP_TO_Z_UP)


def amass_arrays(motion: Motion, model: BodyModel) -> dict[str, np.ndarray]:
    """The AMASS (SMPL-X stage II) arrays of a motion posed on the smplx backend."""
    if motion.body_backend != "smplx" or model.backend != "smplx":
        raise UserError("SMPL-X parameters exist only for a motion posed on the smplx body "
                        f"backend, not {motion.body_backend!r}")
    frames = motion.num_frames
    betas = torch.as_tensor(motion.betas, dtype=model.dtype, device=model.device)[None]
    rest_pelvis = model.rest_joints(betas)[0, 0].detach().cpu().double().numpy()
    root = Rotation.from_matrix(Rotation.from_rotvec(motion.global_orient).as_matrix() @ _C)
    local = Rotation.from_rotvec(motion.body_pose.reshape(-1, 3)).as_matrix()
    body = Rotation.from_matrix(_C.T @ local @ _C).as_rotvec().reshape(frames, 63)
    trans = motion.trans + rest_pelvis - _C.T @ rest_pelvis
    root_orient = root.as_rotvec()
    hands, jaw, eyes = np.zeros((frames, 90)), np.zeros((frames, 3)), np.zeros((frames, 6))
    return {
        "trans": trans, "root_orient": root_orient, "pose_body": body, "pose_hand": hands,
        "pose_jaw": jaw, "pose_eye": eyes,
        "poses": np.concatenate([root_orient, body, jaw, eyes, hands], axis=1),
        "betas": np.asarray(motion.betas, dtype=np.float64),
        "num_betas": np.array(len(motion.betas)),
        "mocap_frame_rate": np.array(float(motion.fps)),
        "mocap_framerate": np.array(float(motion.fps)),
        "gender": np.array("neutral"), "surface_model_type": np.array("smplx"),
    }


def write_amass(motion: Motion, model: BodyModel, path: str | Path) -> Path:
    """Write the AMASS npz of ``motion`` at ``path`` (atomically); returns the path."""
    path = Path(path)
    write_npz(path, amass_arrays(motion, model))
    return path
