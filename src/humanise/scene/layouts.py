"""Rooms of one's own from a real room's parts: a shell and furniture assets, laid out anew.

A layout file (JSON) names a shell (a glTF of the room's walls and floor) and, per layout,
its ``split`` (train or test) and the furniture assets to place in it, each at ``xy``
(metres) turned by ``yaw`` (radians, about +z) and given a plain ``label`` (the assets' node
names are not category names):

```
{"format": "humanise.room_layouts", "version": 1, "shell": "living_room.gltf",
 "layouts": [{"id": "real_a", "split": "train", "pieces": [
     {"asset": "sofa_03_1k.gltf", "label": "sofa", "xy": [0.0, -2.4], "yaw": 3.14159}]}]}
```

Asset and shell paths are relative to the assets folder (``--assets``, by default the
layout file's own folder). Each piece becomes one object (an asset's parts, such as a
cabinet's doors and drawers, are one cabinet), its box the parts' extent in the asset's
own axes and its front the asset's -y turned by ``yaw``. The shell's flat part at z = 0 is
the floor, a flat part up high the ceiling, its wall pieces walls. This is how the real
living room of ``../shared/realdata`` gives rooms that no model trained on (``humanise
scene layouts``; docs/scenes.md).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

from humanise.errors import UserError
from humanise.scene.boxes import front_from_yaw
from humanise.scene.labels import NYU40_IDS, WALL_LABELS, LabelMap
from humanise.scene.types import Scene, SceneObject
from humanise.versioned import read_versioned

FORMAT = "humanise.room_layouts"
VERSION = 1


@dataclasses.dataclass(frozen=True)
class Piece:
    asset: str
    label: str
    xy: tuple[float, float]
    yaw: float


@dataclasses.dataclass(frozen=True)
class Layout:
    id: str
    pieces: tuple[Piece, ...]
    split: str = "train"


def read_layouts(path: str | Path) -> tuple[str, list[Layout]]:
    """The shell's file name and the layouts of a layout file; ``UserError`` (one line,
    naming the file) for anything malformed."""
    path = Path(path)
    data = read_versioned(path, FORMAT, VERSION, "a room layouts file")
    try:
        shell = str(data["shell"])
        layouts = [Layout(str(item["id"]), tuple(_piece(p) for p in item["pieces"]),
                          str(item.get("split", "train"))) for item in data["layouts"]]
    except (KeyError, TypeError, ValueError) as error:
        raise UserError(f"malformed layouts file ({type(error).__name__}: {error})",
                        path) from None
    ids = [layout.id for layout in layouts]
    if not layouts or len(set(ids)) != len(ids):
        raise UserError("needs one or more layouts with distinct ids", path)
    if any(not layout.pieces for layout in layouts):
        raise UserError("every layout needs one or more pieces", path)
    return shell, layouts


def _piece(item: dict[str, Any]) -> Piece:
    x, y = (float(v) for v in item["xy"])
    yaw = float(item.get("yaw", 0.0))
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise ValueError("xy and yaw must be finite numbers")
    label = str(item["label"]).strip().lower()
    if not label:
        raise ValueError("a piece's label is empty")
    return Piece(str(item["asset"]), label, (x, y), yaw)


def compose(shell: Scene, parts: list[tuple[Scene, Piece]], scene_id: str) -> Scene:
    """The shell with each asset placed as its piece says, every asset one object."""
    pieces = [(_shell_objects(shell), (0.0, 0.0), 0.0)]
    next_id = max(o.id for o in pieces[0][0].objects) + 1
    for asset, piece in parts:
        pieces.append((_one_object(asset, piece, next_id), piece.xy, piece.yaw))
        next_id += 1
    placed = [_placed(scene, xy, yaw) for scene, xy, yaw in pieces]
    offsets = np.cumsum([0] + [s.num_points for s in placed[:-1]])
    objects = [dataclasses.replace(o, point_indices=o.point_indices + offset)
               for s, offset in zip(placed, offsets, strict=True) for o in s.objects]
    normals = [s.normals if s.normals is not None else np.zeros_like(s.points)
               for s in placed]
    return Scene(points=np.concatenate([s.points for s in placed]).astype(np.float32),
                 colors=np.concatenate([s.colors for s in placed]),
                 normals=np.concatenate(normals).astype(np.float32),
                 instance_ids=np.concatenate([s.instance_ids for s in placed]).astype(np.int32),
                 semantic_ids=np.concatenate([s.semantic_ids for s in placed]).astype(np.int16),
                 objects=objects, scene_id=scene_id, meta=dict(shell.meta))


def load_layout(assets: Path, shell_name: str, layout: Layout) -> Scene:
    """One layout of a layouts file as a scene (assets read from ``assets``)."""
    from humanise.scene import load

    def read(name: str) -> Scene:
        path = assets / name
        if not path.exists():
            raise UserError(f"layout {layout.id!r} names an asset that is not there", path)
        return load(path)

    shell = read(shell_name)
    return compose(shell, [(read(p.asset), p) for p in layout.pieces], layout.id)


def _shell_objects(shell: Scene) -> Scene:
    """The shell with its flat part at z = 0 made the floor and its wall parts walls (the
    real shell's are otherprop "walls")."""
    semantic = shell.semantic_ids.copy()
    objects = []
    for obj in shell.objects:
        flat = obj.size[2] < 0.01
        if flat and abs(obj.center[2]) < 0.01:
            obj = dataclasses.replace(obj, label="floor", nyu40=NYU40_IDS["floor"])
        elif flat and obj.center[2] > 1.5:
            obj = dataclasses.replace(obj, label="ceiling", nyu40=NYU40_IDS["ceiling"])
        elif obj.label.strip().lower() in WALL_LABELS:
            obj = dataclasses.replace(obj, label="wall", nyu40=NYU40_IDS["wall"])
        semantic[obj.point_indices] = obj.nyu40
        objects.append(obj)
    return dataclasses.replace(shell, semantic_ids=semantic, objects=objects)


def _one_object(asset: Scene, piece: Piece, object_id: int) -> Scene:
    """``asset`` (in its own axes, front -y) as one object labelled ``piece.label``."""
    members = np.concatenate([o.point_indices for o in asset.objects])
    points = asset.points[members]
    low, high = points.min(0), points.max(0)
    nyu40 = LabelMap().nyu40(piece.label)
    obj = SceneObject(object_id, piece.label, nyu40, ((low + high) / 2).astype(np.float64),
                      (high - low).astype(np.float64), 0.0, np.arange(len(members)),
                      front_from_yaw(0.0))
    return Scene(points=points, colors=asset.colors[members],
                 normals=None if asset.normals is None else asset.normals[members],
                 instance_ids=np.full(len(members), object_id, np.int32),
                 semantic_ids=np.full(len(members), nyu40, np.int16), objects=[obj],
                 scene_id=piece.asset)


def _placed(scene: Scene, xy: tuple[float, float], yaw: float) -> Scene:
    """``scene`` turned by ``yaw`` about z and moved by ``xy``."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    shift = np.array([xy[0], xy[1], 0.0])
    objects = [dataclasses.replace(o, center=rot @ o.center + shift, yaw=o.yaw + yaw,
                                   front=None if o.front is None else rot @ o.front)
               for o in scene.objects]
    return dataclasses.replace(
        scene, points=(scene.points @ rot.T + shift).astype(np.float32),
        normals=None if scene.normals is None else (scene.normals @ rot.T).astype(np.float32),
        objects=objects)
