"""Scenes: labelled point clouds with object instances (z-up, metres).

``load(path)`` reads any supported source, detected from the path:

- a folder: a ScanNet v2 scan (``<id>_vh_clean_2.ply``, ``<id>.aggregation.json``,
  ``<id>_vh_clean_2.0.010000.segs.json``);
- ``<id>_vh_clean_2.ply``: the same ScanNet scan, named by its mesh (its annotation files
  beside it);
- ``.glb`` / ``.gltf``: a scene with one node per object, named by category;
- ``.npz``: the project's own format (``humanise.scene.io``);

``procedural(seed, room_type)`` generates a furnished room (the embedded default).
"""

from __future__ import annotations

from pathlib import Path

from humanise.errors import UserError
from humanise.scene.io import load_scene, save_scene
from humanise.scene.labels import NYU40_IDS, NYU40_NAMES, LabelMap
from humanise.scene.normalise import downsample, floor_height, normalise
from humanise.scene.rooms import ROOM_TYPES, procedural
from humanise.scene.types import Scene, SceneObject

SCANNET_MESH = "_vh_clean_2.ply"


def load(path: str | Path, label_map: LabelMap | None = None) -> Scene:
    """Load a scene from a ScanNet folder, a glTF/GLB file or a ``.npz`` of ours."""
    path = Path(path)
    if not path.exists():
        raise UserError("scene not found", path)
    if path.is_dir():
        from humanise.scene.scannet import load_scannet

        return load_scannet(path, label_map=label_map)
    suffix = path.suffix.lower()
    if suffix in (".glb", ".gltf"):
        from humanise.scene.gltf import load_gltf

        return load_gltf(path, label_map=label_map)
    if suffix == ".npz":
        return load_scene(path)
    if suffix == ".ply":
        from humanise.scene.scannet import load_scannet

        if not path.name.endswith(SCANNET_MESH):
            raise UserError(f"a .ply scene is a ScanNet mesh <id>{SCANNET_MESH} with its "
                            "<id>.aggregation.json and segments file beside it", path)
        return load_scannet(path.parent, label_map=label_map,
                            scene_id=path.name[:-len(SCANNET_MESH)])
    raise UserError("unknown scene format (expected a ScanNet folder or <id>_vh_clean_2.ply, "
                    ".glb, .gltf or .npz)", path)


__all__ = [
    "NYU40_IDS", "NYU40_NAMES", "ROOM_TYPES", "LabelMap", "Scene", "SceneObject", "downsample",
    "floor_height", "load", "load_scene", "normalise", "procedural", "save_scene",
]
