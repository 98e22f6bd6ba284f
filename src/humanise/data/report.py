"""The QA report of a synthesised dataset: counts, distributions, reject reasons and the
quality of every sample, as JSON and PNG plots (``humanise data report DIR``).

Quality measures per sample (body: the proxy mesh; frames: every ``FRAME_STEP``-th):

- ``collision_distance_m`` (HUMANISE, Appendix B): the mean distance to the body surface of
  the scene points inside the body (floor excluded), averaged over frames (0 where none);
  a point is inside when it lies behind the normal of its nearest body vertex, within
  ``INSIDE_RANGE`` of it;
- ``penetration_rate``: the share of frames with a scene point more than
  ``PENETRATION_DEPTH`` inside the body;
- ``foot_skating_m``: the worst stance's skating (``humanise.motion.measures``), above the
  placement's floor;
- ``floor_contact``: the share of frames in which a foot is within 2 cm of that floor;
- ``target_distance_m``: at the anchor frame, the distance from the body to the target's
  nearest point (0 when touching).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import cKDTree
from tqdm import tqdm

from humanise.body.regions import regions
from humanise.body.types import BodyModel
from humanise.data.dataset import Dataset
from humanise.geometry.mesh_sampling import vertex_normals
from humanise.io_utils import atomic_path, write_text_atomic
from humanise.motion.measures import CONTACT_HEIGHT, foot_skating, pose
from humanise.scene.normalise import FLOOR

FRAME_STEP = 3
INSIDE_RANGE = 0.15
PENETRATION_DEPTH = 0.02


def sample_quality(record: dict[str, Any], scene_points: np.ndarray, target_points: np.ndarray,
                   scene_tree: cKDTree, model: BodyModel) -> dict[str, float]:
    motion = record["motion"]
    floor_z = float(record["T_scene_motion"][2, 3])
    posed = pose(motion, model, "proxy")
    vertices = posed.vertices
    reg = regions(model, "proxy")
    depths, penetrating = [], 0
    frames = range(0, motion.num_frames, FRAME_STEP)
    for t in frames:
        v = vertices[t]
        near = scene_tree.query_ball_point(v.mean(axis=0), float(
            np.linalg.norm(v - v.mean(axis=0), axis=-1).max()) + 0.05)
        if not near:
            depths.append(0.0)
            continue
        pts = scene_points[near]
        dist, nn = cKDTree(v).query(pts, k=1)
        normals = vertex_normals(v, model.proxy_faces)
        inside = (np.sum((pts - v[nn]) * normals[nn], axis=-1) < 0) & (dist < INSIDE_RANGE)
        depths.append(float(dist[inside].mean()) if inside.any() else 0.0)
        penetrating += bool((dist[inside] > PENETRATION_DEPTH).any())
    lifted = vertices.copy()
    lifted[..., 2] -= floor_z
    skating = (foot_skating(lifted, reg.left_foot) + foot_skating(lifted, reg.right_foot))
    feet_low = lifted[:, reg.feet, 2].min(axis=1) < CONTACT_HEIGHT
    anchor = vertices[record["anchor_frame"]]
    target_distance = (float(cKDTree(target_points).query(anchor, k=1)[0].min())
                       if len(target_points) else float("nan"))
    return {"collision_distance_m": float(np.mean(depths)),
            "penetration_rate": penetrating / max(len(depths), 1),
            "foot_skating_m": float(max(skating, default=0.0)),
            "floor_contact": float(feet_low.mean()),
            "target_distance_m": target_distance}


def _summary(values: list[float] | list[int]) -> dict[str, float]:
    arr = np.asarray(values, dtype=np.float64)
    if not len(arr):
        return {}
    return {"mean": float(arr.mean()), "median": float(np.median(arr)),
            "p95": float(np.percentile(arr, 95)), "max": float(arr.max())}


def build_report(dataset: Dataset, model: BodyModel, progress: bool = True) -> dict[str, Any]:
    meta = dataset.metadata()
    reasons: Counter[str] = Counter()
    candidates = 0
    from humanise.synth.shard import read_stats, shard_path

    for scene_id in dataset.manifest["scenes"]:
        for motion_id in dataset.manifest["motions"]:
            path = shard_path(dataset.root, scene_id, motion_id)
            if path.exists():
                stats = read_stats(path)
                reasons.update(stats["reasons"])
                candidates += stats["candidates"]
    quality: dict[str, list[float]] = {}
    per_action: dict[str, dict[str, list[float]]] = {}
    by_scene: dict[str, list[int]] = {}
    for i, m in enumerate(meta):
        by_scene.setdefault(m["scene_id"], []).append(i)
    bar = tqdm(total=len(meta), desc="report", unit="sample", disable=not progress)
    for scene_id, indices in by_scene.items():
        scene = dataset.scene(scene_id)
        solid = scene.semantic_ids != FLOOR
        points = scene.points[solid].astype(np.float64)
        tree = cKDTree(points)
        for i in indices:
            record = dataset[i]
            target = scene.points[scene.instance_ids == record["target_object_id"]]
            q = sample_quality(record, points, target.astype(np.float64), tree, model)
            for key, value in q.items():
                quality.setdefault(key, []).append(value)
                per_action.setdefault(record["action"], {}).setdefault(key, []).append(value)
            bar.update(1)
    bar.close()
    lengths = [m["num_frames"] for m in meta]
    words = [len(m["text"].split()) for m in meta]
    return {
        "samples": len(meta),
        "scenes": len(dataset.manifest["scenes"]),
        "motions": len(dataset.manifest["motions"]),
        "counts": {
            "action": dict(Counter(m["action"] for m in meta)),
            "category": dict(Counter(m["target_label"] for m in meta).most_common()),
            "split": dict(Counter(m["split"] for m in meta)),
            "scene": dict(Counter(m["scene_id"] for m in meta)),
            "relation": dict(Counter(str(m["relation"]) for m in meta)),
        },
        "clip_length_frames": {"histogram": _histogram(lengths, 10), **_summary(lengths)},
        "sentence_length_words": {"histogram": _histogram(words, 1), **_summary(words)},
        "candidates_evaluated": candidates,
        "reject_reasons": dict(reasons.most_common()),
        "bad_inputs": dataset.manifest.get("bad_inputs", []),
        "quality": {key: _summary(v) for key, v in quality.items()},
        "quality_by_action": {a: {k: _summary(v) for k, v in q.items()}
                              for a, q in per_action.items()},
        "_values": {"lengths": lengths, "words": words, **quality},
    }


def _histogram(values: list[int], width: int) -> dict[str, int]:
    """Counts per bin of ``width`` (bins named by their lower edge)."""
    counts = Counter((int(v) // width) * width for v in values)
    return {str(k): counts[k] for k in sorted(counts)}


def write_plots(report: dict[str, Any], folder: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    values = report["_values"]
    panels = [
        ("counts", [("action", report["counts"]["action"]), ("split", report["counts"]["split"]),
                    ("category", dict(list(report["counts"]["category"].items())[:15])),
                    ("reject reasons", report["reject_reasons"])]),
    ]
    written = []
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    for ax, (title, counts) in zip(axes.flat, panels[0][1], strict=True):
        ax.bar(list(map(str, counts)), list(counts.values()), color="#3b6ea5")
        ax.set_title(title)
        ax.tick_params(axis="x", rotation=45)
    fig.tight_layout()
    written.append(_save(fig, folder / "counts.png"))
    plt.close(fig)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    axes[0].hist(values["lengths"], bins=range(0, 130, 10), color="#3b6ea5")
    axes[0].set_title("clip length (frames, 30 fps)")
    axes[1].hist(values["words"], bins=range(0, 25), color="#3b6ea5")
    axes[1].set_title("sentence length (words)")
    fig.tight_layout()
    written.append(_save(fig, folder / "lengths.png"))
    plt.close(fig)
    keys = [k for k in ("collision_distance_m", "penetration_rate", "foot_skating_m",
                        "floor_contact", "target_distance_m") if k in values]
    if keys:
        fig, axes = plt.subplots(1, len(keys), figsize=(4 * len(keys), 3.5))
        for ax, key in zip(np.atleast_1d(axes), keys, strict=True):
            ax.hist(np.nan_to_num(values[key]), bins=20, color="#3b6ea5")
            ax.set_title(key)
        fig.tight_layout()
        written.append(_save(fig, folder / "quality.png"))
        plt.close(fig)
    return written


def _save(fig: Any, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90)
    return path


def report(root: Path, model: BodyModel, progress: bool = True) -> dict[str, Any]:
    """Build the report of the dataset at ``root``; write ``root/report/report.json`` and
    its plots; return the report (without the raw values)."""
    from humanise.data.dataset import open_dataset

    dataset = open_dataset(root)
    result = build_report(dataset, model, progress)
    folder = Path(root) / "report"
    plots = write_plots(result, folder)
    result.pop("_values")
    result["plots"] = [p.name for p in plots]
    write_text_atomic(folder / "report.json", json.dumps(result, indent=1))
    return result
