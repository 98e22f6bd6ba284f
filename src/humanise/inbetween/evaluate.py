"""Judging in-betweening (paper Table 3): each test clip's seeded window of ``frames``
frames (``ClipBank.fixed``), its first and last frames given, the frames between decoded
with the mean codes (the most likely motion) and compared with the true ones.

Columns (means over every frame between the given two, then over the windows):

- ``translation_cm``: pelvis joint position error;
- ``orientation_deg``: the geodesic angle between the global orientations;
- ``pose_deg``: the geodesic angle of each of the 21 body joints' local rotations, averaged
  over the joints;
- ``mpjpe_mm``: the 22 joints' mean position error;
- ``mpvpe_mm``: the body mesh's mean vertex error (the body model's proxy mesh).

And the motion's plausibility where it stands: ``nontarget_penetration_rate`` (frames whose
body holds points of furniture other than the clip's target; ``humanise.data.report``),
``outside_room_rate`` and ``foot_skating_ratio`` (``humanise.eval.runner``), with
``start_error_cm``/``end_error_cm``/``end_heading_deg`` checking the given ends are met.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from humanise.geometry.rotations import matrix_to_axis_angle
from humanise.inbetween.crops import ClipBank, to_world
from humanise.inbetween.frames import heading
from humanise.inbetween.network import InbetweenNet
from humanise.motion.types import DEFAULT_FPS, Motion

BATCH = 32


def _angle_deg(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Geodesic angle between rotation matrices, degrees."""
    return torch.rad2deg(matrix_to_axis_angle(a.transpose(-1, -2) @ b).norm(dim=-1))


@torch.no_grad()
def evaluate(net: InbetweenNet, bank: ClipBank, frames: int = 60, seed: int = 0,
             limit: int | None = None, plausibility: bool = True,
             progress: bool = True) -> dict[str, Any]:
    """Table 3's columns and the plausibility figures of ``net`` on ``bank``'s windows."""
    from humanise import body
    from humanise.data.report import sample_quality
    from humanise.eval.runner import FRAME_STEP, foot_skating_ratio

    model = body.load("anny")
    items = bank.fixed(frames, seed)[:limit]
    rows: list[dict[str, float]] = []
    net.eval()
    for first in tqdm(range(0, len(items), BATCH), desc="in-betweening", unit="batch",
                      disable=not progress):
        chunk = items[first:first + BATCH]
        request, truth = bank.crops(chunk, frames)
        pelvis, yaw, rotations = net.decode(request, *net.codes(len(chunk)))
        world_pelvis, world_rot = to_world(pelvis, yaw, rotations, truth.origin, truth.yaw)
        true_pelvis, true_rot = to_world(truth.pelvis, truth.heading, truth.rotations,
                                         truth.origin, truth.yaw)
        inner = slice(1, frames - 1)
        translation = (world_pelvis - true_pelvis)[:, inner].norm(dim=-1).mean(1) * 100
        orientation = _angle_deg(world_rot[:, inner, 0], true_rot[:, inner, 0]).mean(1)
        pose = _angle_deg(world_rot[:, inner, 1:], true_rot[:, inner, 1:]).mean((1, 2))
        ends = (world_pelvis[:, [0, -1]] - true_pelvis[:, [0, -1]]).norm(dim=-1) * 100
        end_turn = torch.rad2deg(torch.remainder(
            heading(world_rot[:, -1, 0]) - heading(true_rot[:, -1, 0]) + np.pi,
            2 * np.pi) - np.pi).abs()
        for b, (clip_index, _) in enumerate(chunk):
            clip = bank.clips[clip_index]
            made = _motion(world_pelvis[b], world_rot[b], clip)
            true = _motion(true_pelvis[b], true_rot[b], clip)
            made_out, true_out = (_pose(model, m) for m in (made, true))
            row = {"translation_cm": float(translation[b]),
                   "orientation_deg": float(orientation[b]), "pose_deg": float(pose[b]),
                   "mpjpe_mm": _mean_error(made_out[0], true_out[0], inner),
                   "mpvpe_mm": _mean_error(made_out[1], true_out[1], inner),
                   "start_error_cm": float(ends[b, 0]), "end_error_cm": float(ends[b, 1]),
                   "end_heading_deg": float(end_turn[b])}
            if plausibility:
                scene = bank.scene(clip.scene_id)
                floor_z = bank.rasters[clip.scene_id].floor_z
                tree, floor_map = bank.measured(clip.scene_id)
                quality = sample_quality(made, clip.target_id, frames - 1, floor_z, scene,
                                         model, tree, made_out[1], FRAME_STEP, floor_map)
                row["nontarget_penetration_rate"] = quality["nontarget_penetration_rate"]
                row["outside_room_rate"] = quality["outside_room_rate"]
                row["foot_skating_ratio"] = foot_skating_ratio(made_out[0][None], floor_z)
            rows.append(row)
    means = {key: round(float(np.mean([r[key] for r in rows])), 4) for key in rows[0]}
    worst = {"start_error_cm": round(max(r["start_error_cm"] for r in rows), 4),
             "end_error_cm": round(max(r["end_error_cm"] for r in rows), 4),
             "end_heading_deg": round(max(r["end_heading_deg"] for r in rows), 4)}
    return {"windows": len(rows), "frames": frames, "seed": seed, "means": means,
            "worst": worst}


def _motion(pelvis: torch.Tensor, rotations: torch.Tensor, clip: Any) -> Motion:
    rotvec = matrix_to_axis_angle(rotations).numpy()
    return Motion(fps=DEFAULT_FPS, trans=pelvis.numpy() - clip.rest_joints[0],
                  global_orient=rotvec[:, 0], body_pose=rotvec[:, 1:], betas=clip.betas)


def _pose(model: Any, motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """(joints [T, 22, 3], proxy vertices [T, V, 3])."""
    def t(x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(x, dtype=model.dtype)

    out = model.forward(t(motion.trans), t(motion.global_orient), t(motion.body_pose),
                        t(motion.betas[None]), lod="proxy")
    return out.joints.double().numpy(), out.vertices.double().numpy()


def _mean_error(made: np.ndarray, true: np.ndarray, inner: slice) -> float:
    return float(np.linalg.norm(made[inner] - true[inner], axis=-1).mean() * 1000)

