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

import contextlib
from pathlib import Path
from typing import Any

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from humanise.body import skeleton
from humanise.body.types import BodyModel
from humanise.errors import UserError
from humanise.motion.footlock import lock_feet
from humanise.motion.grounding import ground_on_floor
from humanise.motion.io import open_npz
from humanise.motion.resample import resample
from humanise.motion.retarget import global_from_local, retarget
from humanise.motion.types import DEFAULT_FPS, Motion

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


def _read(path: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    with open_npz(path) as data:
        for key in ("trans", "root_orient", "pose_body", "poses", "betas",
                    "mocap_frame_rate", "mocap_framerate", "surface_model_type", "gender"):
            if key in data.files:
                with contextlib.suppress(ValueError):  # pickled extras are skipped
                    out[key] = data[key]
    return out


def read_amass(path: str | Path) -> dict[str, Any]:
    """The fields of an AMASS file that matter here: ``trans [T,3]``, ``root_orient [T,3]``,
    ``pose_body [T,63]`` (axis-angle), ``betas``, ``fps`` and ``model`` (smplx / smplh)."""
    path = Path(path)
    data = _read(path)
    if "trans" not in data:
        raise UserError("not an AMASS file: no 'trans' array", path)
    if "root_orient" in data and "pose_body" in data:
        root, body, model = data["root_orient"], data["pose_body"][:, :63], "smplx"
    elif "poses" in data:
        poses = data["poses"]
        if poses.ndim != 2 or poses.shape[1] < 66:
            raise UserError(f"'poses' has shape {poses.shape}, expected [T, >= 66]", path)
        root, body, model = poses[:, :3], poses[:, 3:66], "smplh"
    else:
        raise UserError("not an AMASS file: needs 'root_orient' and 'pose_body', or 'poses'",
                        path)
    rate = data.get("mocap_frame_rate", data.get("mocap_framerate"))
    if rate is None:
        raise UserError("no 'mocap_frame_rate' or 'mocap_framerate'", path)
    trans = np.asarray(data["trans"], dtype=np.float64)
    frames = trans.shape[0]
    if trans.shape != (frames, 3) or root.shape != (frames, 3) or body.shape != (frames, 63):
        raise UserError(f"array shapes disagree: trans {trans.shape}, root {root.shape}, "
                        f"body pose {body.shape}", path)
    arrays = (trans, root, body)
    if not all(np.isfinite(a).all() for a in arrays) or not np.isfinite(float(rate)):
        raise UserError("non-finite values", path)
    betas = np.asarray(data.get("betas", np.zeros(10)), dtype=np.float64).reshape(-1)
    return {"trans": trans, "root_orient": np.asarray(root, dtype=np.float64),
            "pose_body": np.asarray(body, dtype=np.float64), "betas": betas,
            "fps": float(rate), "model": str(data.get("surface_model_type", model))
            if model == "smplx" else model}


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
