"""ScanNet v2 scans: load a scan folder into a Scene, and export a Scene in that format.

A scan folder ``<id>/`` holds (the files HUMANISE and ScanRefer use):

- ``<id>_vh_clean_2.ply``: the mesh; its vertices (with their colours) are the scene points;
- ``<id>_vh_clean_2.0.010000.segs.json``: ``{"segIndices": [segment id of each vertex]}``;
- ``<id>.aggregation.json``: ``{"segGroups": [{"objectId", "label", "segments"}, ...]}``,
  the object instances as groups of segments, with their raw ScanNet category.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np
from jaxtyping import Float, Int

from humanise.errors import UserError
from humanise.geometry.mesh_sampling import vertex_normals
from humanise.io_utils import write_text_atomic
from humanise.scene.boxes import FRONTED, box_size_in_yaw, estimate_front, fit_box
from humanise.scene.fronts import face_into_room
from humanise.scene.labels import LabelMap, nyu40_name
from humanise.scene.ply import read_ply, write_ply
from humanise.scene.types import Scene, SceneObject, unit_normals

_MAX_ID = np.iinfo(np.int32).max - 1  # object ids are objectId + 1, stored as int32


def scannet_files(folder: Path, scene_id: str) -> tuple[Path, Path, Path]:
    """The mesh, aggregation and segments paths of scan ``scene_id`` in ``folder``."""
    return (folder / f"{scene_id}_vh_clean_2.ply", folder / f"{scene_id}.aggregation.json",
            folder / f"{scene_id}_vh_clean_2.0.010000.segs.json")


def load_scannet(folder: str | Path, label_map: LabelMap | None = None,
                 scene_id: str | None = None) -> Scene:
    """Load a ScanNet v2 scan folder (the scan id is the folder name unless given).

    Object ids are ScanNet's ``objectId + 1`` (so 0 means "no object"); an object's label is
    ``label_map.fine(raw category)`` and its class ``label_map.nyu40(label)``. Points in no
    segment group get instance 0 and semantic 0. Where groups share a segment the later one
    takes it (as ScanNet's own export scripts do); objects left with no point are dropped.
    Normals are the PLY's ``nx, ny, nz`` when stored (scaled to unit length), else
    area-weighted vertex normals of the faces, else None (a point cloud without normals).

    Raises:
        UserError: a missing folder or file, malformed JSON or PLY, segment indices that do
            not match the mesh, groups naming segments that do not exist, or no points.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise UserError("ScanNet scan folder not found", folder)
    scene_id = scene_id or folder.name
    ply_path, agg_path, segs_path = scannet_files(folder, scene_id)
    for path in (ply_path, agg_path, segs_path):
        if not path.is_file():
            raise UserError(f"missing ScanNet file {path.name}", path)
    mesh = read_ply(ply_path)  # checks the coordinates
    if len(mesh.vertices) == 0:
        raise UserError("scene has no points (the mesh has no vertices)", ply_path)
    seg_indices = _read_segments(segs_path, len(mesh.vertices))
    groups = _read_groups(agg_path)
    label_map = label_map or LabelMap()
    instance_ids, labels = _assign_instances(groups, seg_indices, agg_path, segs_path, label_map)

    points = mesh.vertices.astype(np.float32)
    normals = None if mesh.normals is None else unit_normals(mesh.normals)
    if normals is None and len(mesh.faces):
        normals = vertex_normals(mesh.vertices, mesh.faces)
    colors = mesh.colors if mesh.colors is not None else np.full((len(points), 3), 128, np.uint8)
    semantic_ids = np.zeros(len(points), np.int16)
    objects = []
    for object_id, label in labels.items():
        indices = np.flatnonzero(instance_ids == object_id)
        if len(indices) == 0:
            continue
        nyu40 = label_map.nyu40(label)
        semantic_ids[indices] = nyu40
        objects.append(object_from_points(object_id, label, nyu40, points, indices))
    objects = face_into_room(objects, points, semantic_ids, instance_ids)
    return Scene(
        points=points, colors=colors.astype(np.uint8), instance_ids=instance_ids,
        semantic_ids=semantic_ids, objects=objects,
        normals=None if normals is None else normals.astype(np.float32),
        scene_id=scene_id, source=str(folder), meta={"format": "scannet"},
    )


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except OSError as error:
        raise UserError(f"cannot read ({error.strerror or error})", path) from None
    except (ValueError, UnicodeDecodeError, RecursionError) as error:
        raise UserError(f"malformed JSON ({error})", path) from None


def _is_id(value: Any) -> TypeGuard[int]:
    """A JSON integer usable as a segment or object id (int32, booleans excluded)."""
    return type(value) is int and 0 <= value < _MAX_ID


def _read_segments(path: Path, num_vertices: int) -> Int[np.ndarray, " V"]:
    """``[V]`` int64 segment id per vertex from a ``*.segs.json`` file."""
    data = _read_json(path)
    if not isinstance(data, dict) or not isinstance(data.get("segIndices"), list):
        raise UserError("malformed segments file: no 'segIndices' list", path)
    if not all(_is_id(s) for s in data["segIndices"]):
        raise UserError("malformed segments file: 'segIndices' must be integers from 0 to "
                        f"{_MAX_ID - 1}", path)
    seg_indices = np.asarray(data["segIndices"], dtype=np.int64).reshape(-1)
    if len(seg_indices) != num_vertices:
        raise UserError(f"segIndices has {len(seg_indices)} entries but the mesh has "
                        f"{num_vertices} vertices", path)
    return seg_indices


def _read_groups(path: Path) -> list[tuple[int, str, list[int]]]:
    """``(object id, raw label, segment ids)`` per segGroup; object id = objectId + 1."""
    data = _read_json(path)
    if not isinstance(data, dict) or not isinstance(data.get("segGroups"), list):
        raise UserError("malformed aggregation file: no 'segGroups' list", path)
    groups = []
    seen: set[int] = set()
    for i, group in enumerate(data["segGroups"]):
        object_id = group.get("objectId", group.get("id")) if isinstance(group, dict) else None
        if not (_is_id(object_id) and _is_group(group)):
            raise UserError(f"malformed aggregation file: segGroup {i} needs an integer "
                            "'objectId', a 'label' and a list of integer 'segments'", path)
        if object_id in seen:
            raise UserError(f"malformed aggregation file: objectId {object_id} appears twice",
                            path)
        seen.add(object_id)
        groups.append((object_id + 1, group["label"], group["segments"]))
    return groups


def _is_group(group: dict) -> bool:
    return (isinstance(group.get("label"), str) and isinstance(group.get("segments"), list)
            and all(_is_id(s) for s in group["segments"]))


def _assign_instances(groups: list[tuple[int, str, list[int]]], seg_indices: np.ndarray,
                      agg_path: Path, segs_path: Path,
                      label_map: LabelMap) -> tuple[Int[np.ndarray, " V"], dict[int, str]]:
    """``[V]`` int32 object id per vertex, and the fine label of each object id."""
    segments, inverse = np.unique(seg_indices, return_inverse=True)
    segment_object = np.zeros(len(segments), np.int32)
    labels = {}
    for object_id, raw_label, group_segments in groups:
        wanted = np.asarray(group_segments, dtype=np.int64)
        known = np.isin(wanted, segments)
        if not known.all():
            unknown = ", ".join(str(s) for s in wanted[~known][:5])
            raise UserError(f"segGroup objectId {object_id - 1} ('{raw_label}') references "
                            f"segments not in {segs_path.name}: {unknown}", agg_path)
        segment_object[np.searchsorted(segments, wanted)] = object_id
        labels[object_id] = label_map.fine(raw_label)
    return segment_object[inverse.reshape(-1)], labels


def has_front(label: str, nyu40: int) -> bool:
    """Whether an object of this fine label / NYU40 class has a front (chairs, sofas, beds:
    also raw ScanNet names such as "rocking chair" through their class)."""
    return label in FRONTED or nyu40_name(nyu40) in FRONTED


def object_from_points(object_id: int, label: str, nyu40: int,
                       points: Float[np.ndarray, "N 3"],
                       indices: Int[np.ndarray, " K"]) -> SceneObject:
    """A SceneObject with the box fitted to ``points[indices]``, and its front when its
    category has one (the yaw then turns so that the object faces its local -y)."""
    own = np.asarray(points[indices], dtype=np.float64)
    center, size, yaw = fit_box(own)
    front = None
    if has_front(label, nyu40):
        new_yaw, front = estimate_front(own, center, size, yaw)  # front = Rz(yaw) @ (0,-1,0)
        size = box_size_in_yaw(size, yaw, new_yaw)
        yaw = new_yaw
    return SceneObject(id=int(object_id), label=label, nyu40=int(nyu40), center=center,
                       size=size, yaw=float(yaw), point_indices=np.asarray(indices, np.int64),
                       front=front)


def export_scannet(scene: Scene, out_dir: str | Path, scene_id: str | None = None) -> Path:
    """Write ``scene`` as a ScanNet scan folder ``out_dir/<id>/`` and return that folder.

    The points become the PLY's vertices (no faces: our scenes are point clouds; normals
    are written as ``nx, ny, nz`` when the scene has them); each object becomes one segment
    (segment id = object id) and one segGroup (objectId = id - 1, label = its fine label);
    points of no object form segment 0, in no group. ``load_scannet`` reads the folder back
    with the same objects and per-point labels, given a label map that maps the labels to
    the same NYU40 classes (ScanNet stores classes per object only, so a point's semantic id
    comes back as its object's class). Objects with no points are left out.

    The files are written into a temporary folder first and then moved into place, so a
    crash leaves no half-written file; existing files of the same names are replaced.
    """
    scene_id = scene_id or scene.scene_id
    if not scene_id or Path(scene_id).name != scene_id or scene_id.startswith("."):
        raise UserError(f"invalid scene id '{scene_id}' for a ScanNet folder name")
    out_dir = Path(out_dir)
    target = out_dir / scene_id
    if target.exists() and not target.is_dir():
        raise UserError("cannot export a ScanNet folder: a file of that name exists", target)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{scene_id}.", suffix=".tmp", dir=out_dir))
    except OSError as error:
        raise UserError(f"cannot write a ScanNet folder here ({error.strerror or error})",
                        out_dir) from None
    try:
        _write_scannet_files(scene, tmp, scene_id)
        if not target.exists():
            os.replace(tmp, target)
        else:
            for name in (p.name for p in scannet_files(tmp, scene_id)):
                os.replace(tmp / name, target / name)
    except OSError as error:
        raise UserError(f"cannot write ({error.strerror or error})", target) from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return target


def _write_scannet_files(scene: Scene, folder: Path, scene_id: str) -> None:
    ply_path, agg_path, segs_path = scannet_files(folder, scene_id)
    instance_ids = np.asarray(scene.instance_ids, dtype=np.int64)
    present = set(np.unique(instance_ids).tolist())
    objects = [obj for obj in scene.objects if obj.id in present]
    # points whose instance id has no object would form a segment in no group: make them 0
    known = np.isin(instance_ids, [obj.id for obj in objects])
    seg_indices = np.where(known, instance_ids, 0)
    write_ply(ply_path, scene.points, colors=scene.colors, normals=scene.normals)
    segs = {"sceneId": scene_id, "segIndices": seg_indices.tolist()}
    write_text_atomic(segs_path, json.dumps(segs))
    groups = [{"id": obj.id - 1, "objectId": obj.id - 1, "segments": [obj.id],
               "label": obj.label} for obj in objects]
    aggregation = {"sceneId": f"scannet.{scene_id}", "appId": "humanise",
                   "segGroups": groups, "segmentsFile": f"scannet.{segs_path.name}"}
    write_text_atomic(agg_path, json.dumps(aggregation, indent=1))
