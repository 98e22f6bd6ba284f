"""AMASS import: SMPL-X ``*_stageii.npz`` and SMPL+H ``*_poses.npz`` clips retargeted onto
the active body backend.

AMASS poses are SMPL-convention local rotations of a y-up model placed in a z-up world by
``root_orient``: a joint's world rotation is ``G = R_root L_1 ... L_j`` and the posed pelvis
is ``trans + J0`` (``J0`` the rest pelvis in model coordinates). In the canonical z-up rest
frame that is ``G C^T`` with ``C = Y_UP_TO_Z_UP``, which ``retarget`` turns into the target
body's rotations. On the ``smplx`` backend with the clip's own shape the rest skeletons
agree, so the transfer is exact (``C L C^T`` per joint); the clip is then left as it is. On
other backends (anny) the rest correction uses the SMPL-X rest joints for the clip's shape
when the user's SMPL-X model files are present, and otherwise nominal SMPL-X T-pose joints
(bone directions within a few degrees); the clip is then grounded and its feet locked.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from humanise.body import skeleton
from humanise.body.types import BodyModel
from humanise.errors import UserError
from humanise.io_utils import Fields, read_npz
from humanise.motion.footlock import lock_feet
from humanise.motion.grounding import ground_on_floor
from humanise.motion.resample import resample
from humanise.motion.retarget import global_from_local, retarget
from humanise.motion.types import DEFAULT_FPS, MAX_POSE_VALUE, Motion, check_fps

C = np.array(skeleton.Y_UP_TO_Z_UP)

# Nominal SMPL-X neutral T-pose joints, canonical frame (z-up, facing -y), pelvis at 0.
NOMINAL_REST = np.array([
    [0.0, 0.0, 0.0], [0.06, 0.01, -0.09], [-0.06, 0.01, -0.09], [0.0, 0.01, 0.11],
    [0.11, 0.0, -0.47], [-0.11, 0.0, -0.47], [0.0, 0.0, 0.25], [0.09, 0.03, -0.87],
    [-0.09, 0.03, -0.87], [0.0, -0.005, 0.30], [0.12, -0.09, -0.93], [-0.12, -0.09, -0.93],
    [0.0, 0.02, 0.51], [0.07, 0.0, 0.42], [-0.07, 0.0, 0.42], [0.0, -0.03, 0.61],
    [0.17, 0.01, 0.44], [-0.17, 0.01, 0.44], [0.43, 0.03, 0.42], [-0.43, 0.03, 0.42],
    [0.68, 0.02, 0.43], [-0.68, 0.02, 0.43],
])
# Nominal rest pelvis in y-up model coordinates (only shifts the clip horizontally).
NOMINAL_PELVIS = {"smplx": np.array([0.0031, -0.3514, 0.0120]),
                  "smplh": np.array([-0.0018, -0.2233, 0.0282])}


_KEYS = ("trans", "root_orient", "pose_body", "poses", "betas", "mocap_frame_rate",
         "mocap_framerate", "surface_model_type")


def read_amass(path: str | Path) -> dict[str, Any]:
    """The fields of an AMASS file that matter here: ``trans [T,3]``, ``root_orient [T,3]``,
    ``pose_body [T,63]`` (axis-angle), ``betas``, ``fps`` and ``model`` (smplx / smplh).
    Pickled extras (marker lists and the like) are skipped; every field used is checked."""
    path = Path(path)
    fields = Fields(read_npz(path, "AMASS file", keys=_KEYS, skip_pickled=True), path,
                    "AMASS")
    if not fields.has("trans"):
        raise UserError("not an AMASS file: no 'trans' array", path)
    trans = fields.array("trans", ("T", 3), low=-MAX_POSE_VALUE, high=MAX_POSE_VALUE)
    if fields.has("root_orient") and fields.has("pose_body"):
        root = fields.array("root_orient", ("T", 3), low=-MAX_POSE_VALUE, high=MAX_POSE_VALUE)
        body = fields.array("pose_body", ("T", "P"), low=-MAX_POSE_VALUE, high=MAX_POSE_VALUE)
        model = "smplx"
    elif fields.has("poses"):
        poses = fields.array("poses", ("T", "P"), low=-MAX_POSE_VALUE, high=MAX_POSE_VALUE)
        root, body, model = poses[:, :3], poses[:, 3:], "smplh"
    else:
        raise UserError("not an AMASS file: needs 'root_orient' and 'pose_body', or 'poses'",
                        path)
    if body.shape[1] < 63:
        raise UserError(f"the body pose has {body.shape[1]} values per frame, expected at "
                        "least 63 (21 joints)", path)
    rate_key = next((k for k in ("mocap_frame_rate", "mocap_framerate") if fields.has(k)), None)
    if rate_key is None:
        raise UserError("no 'mocap_frame_rate' or 'mocap_framerate'", path)
    fps = check_fps(float(fields.scalar(rate_key)), f"field {rate_key!r}:", path)
    betas = (fields.array("betas", None, low=-MAX_POSE_VALUE, high=MAX_POSE_VALUE).reshape(-1)
             if fields.has("betas") else np.zeros(10))
    surface = fields.arrays.get("surface_model_type")
    if model == "smplx" and surface is not None and surface.dtype.kind == "U" \
            and surface.shape == ():
        model = str(surface)  # e.g. "smplx"; other kinds of the tag are ignored
    return {"trans": trans.astype(np.float64), "root_orient": root.astype(np.float64),
            "pose_body": body[:, :63].astype(np.float64), "betas": betas.astype(np.float64),
            "fps": fps, "model": model}


def _smplx_rest(betas: np.ndarray) -> np.ndarray | None:
    """SMPL-X rest joints (canonical frame) for ``betas``, if the user has the model."""
    from humanise.body.smplx_backend import SmplxBody

    try:
        model = SmplxBody(dtype=torch.float64, num_betas=len(betas))
    except UserError:
        return None
    b = torch.zeros(1, model.num_betas, dtype=torch.float64)
    b[0, : min(len(betas), model.num_betas)] = torch.as_tensor(betas[: model.num_betas])
    return model.rest_joints(b)[0].numpy()


def import_amass(path: str | Path, model: BodyModel, *, betas: np.ndarray | None = None,
                 action: str | None = None, fps: float = DEFAULT_FPS) -> Motion:
    """An AMASS clip on ``model`` at ``fps`` (see the module doc)."""
    path = Path(path)
    clip = read_amass(path)
    frames = clip["trans"].shape[0]
    if (frames - 1) / clip["fps"] < 1.0 - 1e-6:
        raise UserError(f"clip too short: {frames} frames at {clip['fps']:g} fps is under 1 s",
                        path)
    local = Rotation.from_rotvec(np.concatenate(
        [clip["root_orient"][:, None], clip["pose_body"].reshape(frames, 21, 3)], axis=1
    ).reshape(-1, 3)).as_matrix().reshape(frames, 22, 3, 3)
    world = global_from_local(local)
    exact = model.backend == "smplx"
    if exact:
        target_betas = np.zeros(model.num_betas)
        count = min(model.num_betas, len(clip["betas"]))
        target_betas[:count] = clip["betas"][:count]
    else:
        target_betas = (model.default_betas(1)[0].detach().cpu().numpy()
                        if betas is None else np.asarray(betas))
    target_rest = model.rest_joints(torch.as_tensor(target_betas, dtype=model.dtype,
                                                    device=model.device)[None]
                                    )[0].detach().cpu().double().numpy()
    source_rest = target_rest if exact else _smplx_rest(clip["betas"])
    nominal = source_rest is None
    if source_rest is None:
        source_rest = NOMINAL_REST + target_rest[0]
        pelvis_model = NOMINAL_PELVIS.get(clip["model"], NOMINAL_PELVIS["smplx"])
    else:
        pelvis_model = C.T @ source_rest[0]
    motion = retarget(world @ C.T, clip["trans"] + pelvis_model, source_rest, target_rest,
                      fps=clip["fps"], betas=target_betas, body_backend=model.backend,
                      action=action,
                      source={"format": "amass", "file": path.name, "model": clip["model"],
                              "source_fps": clip["fps"], "source_frames": frames,
                              "nominal_rest": nominal},
                      turn_to_face=False)
    motion = resample(motion, fps)
    if exact:
        return motion
    return lock_feet(ground_on_floor(motion, model), model)
