"""The QA report of a synthesised dataset: counts, distributions, reject reasons and the
quality of every sample, as JSON and PNG plots (``humanise data report DIR``).

Quality measures per sample (body: the proxy mesh; frames: every ``FRAME_STEP``-th), by
the definitions in ``humanise.motion.measures`` that the evaluation uses too:

- ``collision_distance_m`` (HUMANISE, Appendix B): the mean distance to the body surface of
  the scene points inside the body (floor excluded), averaged over frames (0 where none);
- ``penetration_rate``: the share of frames with a scene point more than
  ``PENETRATION_DEPTH`` inside the body (strict: a seat under the buttocks counts);
- ``nontarget_penetration_rate``: the same without the target and the objects resting on
  it (pillows on a bed): what a good dataset keeps near 0;
- ``nontarget_depth_m``: the deepest a non-target point gets inside the body;
- ``foot_skating_m``: the worst stance's skating, above the placement's floor;
- ``floor_contact``: the share of frames in which a foot is within 2 cm of that floor;
- ``target_distance_m``: at the anchor frame, the distance from the body to the target's
  nearest point (0 when touching);
- ``outside_room_rate``: the share of frames whose body centre (the mean of its vertices)
  stands off the room's floor (``humanise.scene.floor_map``): through a wall, or outside
  the room from the start; NaN for a scene without floor points.

The report lists the samples with the worst non-target penetration by id
(``worst_samples``), to open in the viewer (``humanise view --data DIR --sample ID``).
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
from humanise.data.format import pairs, read_stats, shard_path
from humanise.geometry.triangles import vertex_faces
from humanise.io_utils import atomic_path, write_text_atomic
from humanise.motion import measures
from humanise.motion.types import Motion
from humanise.scene.floor_map import FloorMap
from humanise.scene.normalise import FLOOR
from humanise.scene.surfaces import resting_on
from humanise.scene.types import Scene

FRAME_STEP = 3
WORST = 10  # samples listed by non-target penetration


def sample_quality(motion: Motion, target_id: int, anchor_frame: int, floor_z: float,
                   scene: Scene, model: BodyModel, tree: cKDTree | None = None,
                   vertices: np.ndarray | None = None,
                   frame_step: int = FRAME_STEP,
                   floor_map: FloorMap | None = None) -> dict[str, float]:
    """The quality measures (see the module doc) of a motion in ``scene`` acting on the
    object ``target_id`` at ``anchor_frame``, the floor at ``floor_z``; ``vertices
    [T,V,3]``: its proxy meshes when already posed; the collision measures look at every
    ``frame_step``-th frame. ``tree`` and ``floor_map``: the scene's, when the caller
    judges several motions in it."""
    solid = scene.semantic_ids != FLOOR
    points = scene.points[solid].astype(np.float64)
    tree = tree if tree is not None else cKDTree(points)
    target = next(o for o in scene.objects if o.id == target_id)
    group = [target.id, *resting_on(scene, target)]
    nontarget = ~np.isin(scene.instance_ids[solid], group)
    if vertices is None:
        vertices = measures.pose(motion, model, "proxy").vertices
    reg = regions(model, "proxy")
    around = vertex_faces(model.proxy_faces, vertices.shape[1])
    frames = [measures.points_inside(vertices[t], model.proxy_faces, points, tree, around)
              for t in range(0, motion.num_frames, frame_step)]
    lifted = vertices.copy()
    lifted[..., 2] -= floor_z
    skating = (measures.foot_skating(lifted, reg.left_foot)
               + measures.foot_skating(lifted, reg.right_foot))
    target_points = scene.points[np.isin(scene.instance_ids, group)].astype(np.float64)
    floor = floor_map if floor_map is not None else FloorMap.from_scene(scene)
    centres = vertices[::frame_step].mean(1)[:, :2]
    outside = float("nan") if floor is None else float((~floor.inside(centres)).mean())
    return {"outside_room_rate": outside,
            "collision_distance_m": measures.collision_distance(frames),
            "penetration_rate": measures.penetration_rate(frames),
            "nontarget_penetration_rate": measures.penetration_rate(frames, nontarget),
            "nontarget_depth_m": measures.deepest(frames, nontarget),
            "foot_skating_m": float(max(skating, default=0.0)),
            "floor_contact": measures.floor_contact(lifted, reg.feet),
            "target_distance_m": measures.target_distance(vertices[anchor_frame],
                                                          target_points)}


def _summary(values: list[float] | list[int]) -> dict[str, float]:
    arr = np.asarray(values, dtype=np.float64)
    if not len(arr):
        return {}
    return {"mean": float(arr.mean()), "median": float(np.median(arr)),
            "p95": float(np.percentile(arr, 95)), "max": float(arr.max())}


def build_report(dataset: Dataset, model: BodyModel, progress: bool = True) -> dict[str, Any]:
    meta = dataset.metadata()
    stats = pair_stats(dataset)
    reasons: Counter[str] = Counter()
    for pair in stats:
        reasons.update(pair["reasons"])
    quality: dict[str, list[float]] = {}
    per_action: dict[str, dict[str, list[float]]] = {}
    by_scene: dict[str, list[int]] = {}
    for i, m in enumerate(meta):
        by_scene.setdefault(m.scene_id, []).append(i)
    bar = tqdm(total=len(meta), desc="report", unit="sample", disable=not progress)
    worst: list[dict[str, Any]] = []
    for scene_id, indices in by_scene.items():
        scene = dataset.scene(scene_id)
        tree = cKDTree(scene.points[scene.semantic_ids != FLOOR].astype(np.float64))
        floor_map = FloorMap.from_scene(scene)
        for i in indices:
            record = dataset[i]
            q = sample_quality(record.motion, record.target_object_id, record.anchor_frame,
                               float(record.T_scene_motion[2, 3]), scene, model, tree,
                               floor_map=floor_map)
            worst.append({"sample_id": record.sample_id, "text": record.text,
                          "nontarget_penetration_rate": q["nontarget_penetration_rate"],
                          "nontarget_depth_m": q["nontarget_depth_m"]})
            for key, value in q.items():
                quality.setdefault(key, []).append(value)
                per_action.setdefault(record.action, {}).setdefault(key, []).append(value)
            bar.update(1)
    bar.close()
    lengths = [m.num_frames for m in meta]
    words = [len(m.text.split()) for m in meta]
    return {
        "samples": len(meta),
        "scenes": len(dataset.manifest["scenes"]),
        "motions": len(dataset.manifest["motions"]),
        "counts": {
            "action": dict(Counter(m.action for m in meta)),
            "category": dict(Counter(m.target_label for m in meta).most_common()),
            "split": dict(Counter(m.split for m in meta)),
            "scene": dict(Counter(m.scene_id for m in meta)),
            "relation": dict(Counter(str(m.relation) for m in meta)),
        },
        "clip_length_frames": {"histogram": _histogram(lengths, 10), **_summary(lengths)},
        "sentence_length_words": {"histogram": _histogram(words, 1), **_summary(words)},
        "candidates_evaluated": sum(pair["candidates"] for pair in stats),
        "yield": dataset_yield(dataset.manifest, stats),
        "reject_reasons": dict(reasons.most_common()),
        "bad_inputs": dataset.manifest.get("bad_inputs", []),
        "quality": {key: _summary(v) for key, v in quality.items()},
        "worst_samples": sorted(worst, key=lambda w: (-w["nontarget_penetration_rate"],
                                                      -w["nontarget_depth_m"]))[:WORST],
        "quality_by_action": {a: {k: _summary(v) for k, v in q.items()}
                              for a, q in per_action.items()},
        "_values": {"lengths": lengths, "words": words, **quality},
    }


def pair_stats(dataset: Dataset) -> list[dict[str, Any]]:
    """The stats of every finished (scene, motion) pair, in manifest order."""
    paths = (shard_path(dataset.root, s, m) for s, m in pairs(dataset.manifest))
    return [read_stats(path) for path in paths if path.exists()]


def dataset_yield(manifest: dict[str, Any], stats: list[dict[str, Any]]) -> dict[str, Any]:
    """Per action: usable (target, action) pairs in the scenes, those a fitted clip was made
    for, and the shares of each that gave an accepted sample (``stats``: the pairs'
    ``pair_stats``; actions that suit nearly every object get clips for a few of their
    usable pairs only, so ``share_of_fitted`` is their yield)."""
    usable, fitted = manifest.get("usable_pairs", {}), manifest.get("fitted_pairs", {})
    hit = {(pair["scene_id"], target, pair["action"]) for pair in stats
           for target in pair["targets_hit"]}
    got = Counter(action for _, _, action in hit)

    def row(usable_n: int, fitted_n: int, hit_n: int) -> dict[str, Any]:
        return {"usable": usable_n, "fitted": fitted_n, "hit": hit_n,
                "share": hit_n / usable_n if usable_n else None,
                "share_of_fitted": hit_n / fitted_n if fitted_n else None}

    out = {a: row(usable.get(a, 0), fitted.get(a, 0), got[a])
           for a in sorted(set(usable) | set(got))}
    out["all"] = row(sum(usable.values()), sum(fitted.values()), sum(got.values()))
    return out


def _histogram(values: list[int], width: int) -> dict[str, int]:
    """Counts per bin of ``width`` (bins named by their lower edge)."""
    counts = Counter((int(v) // width) * width for v in values)
    return {str(k): counts[k] for k in sorted(counts)}


def write_plots(report: dict[str, Any], folder: Path) -> list[Path]:
    from humanise.extras import require

    require("report", "the dataset report's plots")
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
    keys = [k for k in ("collision_distance_m", "penetration_rate",
                        "nontarget_penetration_rate", "foot_skating_m", "floor_contact",
                        "target_distance_m") if k in values]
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
