"""The project's scene format: one ``.npz`` file, no pickled objects.

Keys (N points, K objects):

| key | shape, dtype | meaning |
|---|---|---|
| `format_version` | `()` int | 1 |
| `scene_id`, `source` | `()` str | name and provenance |
| `meta_json` | `()` str | `Scene.meta` as JSON |
| `points` | `[N,3]` float32 | positions, metres, z-up |
| `colors` | `[N,3]` uint8 | RGB |
| `normals` | `[N,3]` float32 | unit normals (absent when unknown) |
| `instance_ids` | `[N]` int32 | object id per point, 0 for none |
| `semantic_ids` | `[N]` int16 | NYU40 class per point, 0 unlabelled |
| `T_normalised_original` | `[4,4]` float64 | source frame -> this frame |
| `object_ids`, `object_nyu40` | `[K]` int32 | |
| `object_labels` | `[K]` unicode | fine categories |
| `object_centers`, `object_sizes` | `[K,3]` float64 | oriented boxes |
| `object_yaws` | `[K]` float64 | radians about +z |
| `object_fronts` | `[K,3]` float64 | facing direction, NaN where the object has none |

An object's points are those whose `instance_ids` equal its id.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from humanise.errors import UserError
from humanise.io_utils import Fields, read_npz, write_npz
from humanise.scene.labels import NYU40_NAMES
from humanise.scene.types import MAX_COORDINATE, Scene, SceneObject

FORMAT_VERSION = 1
_REQUIRED = ("format_version", "points", "colors", "instance_ids", "semantic_ids",
             "object_ids", "object_labels", "object_nyu40", "object_centers", "object_sizes",
             "object_yaws", "object_fronts")
_MAX_ID = np.iinfo(np.int32).max  # ids are stored as int32
_MAX_YAW = 1e3  # radians; any angle is one of these plus turns
_UNIT = 1.0 + 1e-3  # normals and fronts are unit vectors, up to rounding


def save_scene(scene: Scene, path: str | Path) -> Path:
    path = Path(path)
    objects = scene.objects
    arrays = {
        "format_version": np.array(FORMAT_VERSION),
        "scene_id": np.array(scene.scene_id),
        "source": np.array(scene.source),
        "meta_json": np.array(json.dumps(scene.meta, sort_keys=True)),
        "points": np.asarray(scene.points, dtype=np.float32),
        "colors": np.asarray(scene.colors, dtype=np.uint8),
        "instance_ids": np.asarray(scene.instance_ids, dtype=np.int32),
        "semantic_ids": np.asarray(scene.semantic_ids, dtype=np.int16),
        "T_normalised_original": np.asarray(scene.T_normalised_original, dtype=np.float64),
        "object_ids": np.array([o.id for o in objects], dtype=np.int32),
        "object_labels": np.array([o.label for o in objects], dtype=np.str_).reshape(-1),
        "object_nyu40": np.array([o.nyu40 for o in objects], dtype=np.int32),
        "object_centers": np.array([o.center for o in objects], dtype=np.float64).reshape(-1, 3),
        "object_sizes": np.array([o.size for o in objects], dtype=np.float64).reshape(-1, 3),
        "object_yaws": np.array([o.yaw for o in objects], dtype=np.float64),
        "object_fronts": np.array([np.full(3, np.nan) if o.front is None else o.front
                                   for o in objects], dtype=np.float64).reshape(-1, 3),
    }
    if scene.normals is not None:
        arrays["normals"] = np.asarray(scene.normals, dtype=np.float32)
    write_npz(path, arrays)
    return path


def load_scene(path: str | Path) -> Scene:
    """Read a scene written by ``save_scene``; every field is checked (see the table)."""
    path = Path(path)
    fields = Fields(read_npz(path, "scene file"), path, "humanise scene")
    fields.require(_REQUIRED)
    version = int(fields.scalar("format_version", "integer"))
    if version != FORMAT_VERSION:
        raise UserError(f"unsupported scene format version {version}", path)
    points = fields.array("points", ("N", 3), low=-MAX_COORDINATE, high=MAX_COORDINATE)
    if len(points) == 0:
        raise UserError("the scene has no points", path)
    return Scene(
        points=points.astype(np.float32),
        colors=fields.array("colors", ("N", 3), "integer", low=0, high=255).astype(np.uint8),
        instance_ids=fields.array("instance_ids", ("N",), "integer", low=0,
                                  high=_MAX_ID).astype(np.int32),
        semantic_ids=fields.array("semantic_ids", ("N",), "integer", low=0,
                                  high=len(NYU40_NAMES)).astype(np.int16),
        objects=_objects(fields),
        normals=(fields.array("normals", ("N", 3), low=-_UNIT, high=_UNIT).astype(np.float32)
                 if fields.has("normals") else None),
        scene_id=fields.text("scene_id", path.stem), source=fields.text("source"),
        T_normalised_original=(fields.array("T_normalised_original", (4, 4),
                                            low=-MAX_COORDINATE, high=MAX_COORDINATE)
                               .astype(np.float64)
                               if fields.has("T_normalised_original") else np.eye(4)),
        meta=_meta(fields),
    )


def _objects(fields: Fields) -> list[SceneObject]:
    ids = fields.array("object_ids", ("K",), "integer", low=1, high=_MAX_ID)
    if len(np.unique(ids)) != len(ids):
        raise fields.error("object_ids", "repeats an id")
    labels = fields.array("object_labels", ("K",), "text")
    nyu40 = fields.array("object_nyu40", ("K",), "integer", low=0, high=len(NYU40_NAMES))
    centers = fields.array("object_centers", ("K", 3), low=-MAX_COORDINATE, high=MAX_COORDINATE)
    sizes = fields.array("object_sizes", ("K", 3), low=0, high=2 * MAX_COORDINATE)
    yaws = fields.array("object_yaws", ("K",), low=-_MAX_YAW, high=_MAX_YAW)
    fronts = fields.array("object_fronts", ("K", 3), low=-_UNIT, high=_UNIT, allow_nan=True)
    has_front = ~np.isnan(fronts).any(axis=1)
    if np.isnan(fronts[~has_front]).sum() != 3 * (~has_front).sum():
        raise fields.error("object_fronts", "mixes NaN and numbers in one row (NaN means "
                                            "no front: all three)")
    instance_ids = fields.arrays["instance_ids"]
    return [SceneObject(id=int(ids[k]), label=str(labels[k]), nyu40=int(nyu40[k]),
                        center=centers[k].astype(np.float64), size=sizes[k].astype(np.float64),
                        yaw=float(yaws[k]), point_indices=np.flatnonzero(instance_ids == ids[k]),
                        front=fronts[k].astype(np.float64) if has_front[k] else None)
            for k in range(len(ids))]


def _meta(fields: Fields) -> dict:
    try:
        meta = json.loads(fields.text("meta_json", "{}"))
    except (ValueError, RecursionError) as error:  # ValueError: JSON errors, huge ints
        raise fields.error("meta_json", f"is not JSON ({error})") from None
    if not isinstance(meta, dict):
        raise fields.error("meta_json", "is not a JSON object")
    return meta
