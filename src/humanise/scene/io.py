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
import zipfile
from pathlib import Path

import numpy as np

from humanise.errors import UserError
from humanise.io_utils import atomic_path
from humanise.scene.types import Scene, SceneObject

FORMAT_VERSION = 1
_REQUIRED = ("format_version", "points", "colors", "instance_ids", "semantic_ids",
             "object_ids", "object_labels", "object_nyu40", "object_centers", "object_sizes",
             "object_yaws", "object_fronts")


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
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        np.savez_compressed(handle, **arrays)  # type: ignore[arg-type]
    return path


def load_scene(path: str | Path) -> Scene:
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in _REQUIRED if k not in data.files]
            if missing:
                raise UserError(f"not a humanise scene file: missing {', '.join(missing)}", path)
            a = {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise UserError("scene file not found", path) from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as error:
        raise UserError(f"cannot read scene file ({error})", path) from None
    if int(a["format_version"]) != FORMAT_VERSION:
        raise UserError(f"unsupported scene format version {int(a['format_version'])}", path)
    instance_ids = a["instance_ids"]
    objects = []
    for k, object_id in enumerate(a["object_ids"].tolist()):
        front = a["object_fronts"][k]
        objects.append(SceneObject(
            id=int(object_id), label=str(a["object_labels"][k]), nyu40=int(a["object_nyu40"][k]),
            center=a["object_centers"][k].copy(), size=a["object_sizes"][k].copy(),
            yaw=float(a["object_yaws"][k]), point_indices=np.flatnonzero(instance_ids == object_id),
            front=None if np.isnan(front).any() else front.copy(),
        ))
    try:
        return Scene(
            points=a["points"], colors=a["colors"], instance_ids=instance_ids,
            semantic_ids=a["semantic_ids"], objects=objects, normals=a.get("normals"),
            scene_id=str(a.get("scene_id", path.stem)), source=str(a.get("source", "")),
            T_normalised_original=a.get("T_normalised_original", np.eye(4)),
            meta=json.loads(str(a.get("meta_json", "{}"))),
        )
    except ValueError as error:
        raise UserError(f"inconsistent scene file ({error})", path) from None
