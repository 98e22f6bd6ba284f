"""Exact body-surface contact for the procedural clips.

A generator places the pelvis from an estimate of how far the buttocks (or back) lie
below the pelvis joint; after assembly the body model tells the truth. ``settle`` shifts
the pelvis by the measured error, spread over the frames by a weight profile (1 where
the body rests on the surface, easing to 0 where it leaves), and reassembles.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import torch

from humanise.body.regions import regions
from humanise.body.types import BodyModel
from humanise.motion.generators.rig import PosePlan
from humanise.motion.types import Motion

CONTACT_BAND = 0.02  # vertices within this of the lowest one form the contact patch


@dataclasses.dataclass
class ContactTarget:
    region: str  # "seat", "back" or "seat+back"
    frame: int
    height: float  # surface height, metres
    weight: np.ndarray  # [T] share of the correction each frame takes


def _region_mask(model: BodyModel, region: str) -> np.ndarray:
    reg = regions(model, "proxy")
    mask = np.zeros_like(reg.seat)
    for name in region.split("+"):
        mask |= getattr(reg, name)
    return mask


def region_vertices(motion: Motion, model: BodyModel, frame: int,
                    region: str) -> np.ndarray:
    """World positions of ``region``'s proxy vertices at ``frame`` (negative counts from
    the end)."""
    frame %= motion.num_frames

    def t(x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(x[frame:frame + 1], dtype=model.dtype, device=model.device)

    with torch.no_grad():
        out = model.forward(t(motion.trans), t(motion.global_orient), t(motion.body_pose),
                            torch.as_tensor(motion.betas, dtype=model.dtype)[None], lod="proxy")
    return out.vertices[0].double().cpu().numpy()[_region_mask(model, region)]


def settle(plan: PosePlan, targets: list[ContactTarget], model: BodyModel,
           build: Callable[[PosePlan], Motion]) -> tuple[Motion, list[dict]]:
    """The motion with each target's region resting on its surface height, and a record
    of each contact (height reached, contact patch) for the clip's metadata."""
    motion = build(plan)
    for target in targets:
        for _ in range(2):
            lowest = region_vertices(motion, model, target.frame, target.region)[:, 2].min()
            error = float(lowest - target.height)
            pelvis = plan.pelvis.copy()
            pelvis[:, 2] -= error * target.weight
            plan = dataclasses.replace(plan, pelvis=pelvis)
            motion = build(plan)
    records = []
    for target in targets:
        v = region_vertices(motion, model, target.frame, target.region)
        patch = v[v[:, 2] < v[:, 2].min() + CONTACT_BAND]
        records.append({
            "region": target.region, "frame": int(target.frame % motion.num_frames),
            "surface_height_m": round(float(v[:, 2].min()), 5),
            "patch_xy_min": np.round(patch[:, :2].min(axis=0), 4).tolist(),
            "patch_xy_max": np.round(patch[:, :2].max(axis=0), 4).tolist(),
            "patch_center_xy": np.round(patch[:, :2].mean(axis=0), 4).tolist(),
        })
    return motion, records
