"""glTF / GLB scenes: one object per mesh node, its category from the node name.

The surfaces are sampled into a point cloud, area-weighted, at a fixed density, so that the
scene looks like a scan to the rest of the toolkit.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from jaxtyping import Float, Int

from humanise.errors import UserError
from humanise.geometry.mesh_sampling import sample_surface, triangle_areas
from humanise.scene.fronts import face_into_room
from humanise.scene.labels import LabelMap
from humanise.scene.scannet import object_from_points
from humanise.scene.types import Scene, check_coordinates

MIN_POINTS_PER_OBJECT = 50
MAX_POINTS = 20_000_000  # samples per scene: about 240 MB of points; more is a units mistake
GREY = 128
# glTF's y-up frame -> our z-up frame: x -> x, y -> z, z -> -y (a +90 degree turn about x).
R_ZUP_YUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
_SUFFIX = re.compile(r"(?:[._\-\s]\d+)+$")  # chair_2, table.001, cabinet.1, sofa-3


@dataclass
class _Part:
    """One node's samples, in the file's frame."""

    name: str
    label: str
    points: Float[np.ndarray, "K 3"]
    normals: Float[np.ndarray, "K 3"]
    colors: Int[np.ndarray, "K 3"]
    vertices: Float[np.ndarray, "V 3"]  # the node's mesh vertices (to find the up axis)


def category_from_node(name: str) -> str:
    """The category a node name stands for: numeric suffixes stripped, underscores and
    dashes read as spaces ("chair_2" -> "chair", "table.001" -> "table",
    "coffee_table.2" -> "coffee table")."""
    stem = _SUFFIX.sub("", name.strip()) or name.strip()
    return re.sub(r"[_\-]+", " ", stem).strip().lower()


def load_gltf(path: str | Path, label_map: LabelMap | None = None,
              points_per_m2: float = 2000.0, seed: int = 0,
              scene_id: str | None = None) -> Scene:
    """Load a .glb/.gltf scene as a labelled point cloud.

    Each mesh node is one object (ids 1, 2, ... in node-name order), ``floor``, ``wall`` and
    ``ceiling`` nodes included. Its label is ``label_map.fine()`` of the node name when the
    map renames that exact name, else of the name's category (``category_from_node``).
    Surfaces are sampled area-weighted at ``points_per_m2`` (default 2000 points per m^2,
    about 2.2 cm between points), at least 50 points per object, with a generator seeded
    from ``(seed, node index)`` so loading is deterministic. Colours come from the mesh's
    vertex/face colours, base-colour texture or base-colour factor, else grey 128.

    glTF is y-up by specification, but files are often stored z-up; the up axis is taken as
    the axis along which the ``floor`` node is thinnest, and as y (the glTF default) when
    there is no floor node. A y-up scene is turned to z-up; ``meta["up_axis"]`` records the
    axis found, ``T_normalised_original`` stays the identity.

    Raises:
        UserError: a missing, unreadable or truncated file, or one with no mesh surface.
    """
    path = Path(path)
    label_map = label_map or LabelMap()
    parts = _sample_parts(path, label_map, points_per_m2, seed)
    up_axis, up_source = _up_axis(parts, path)
    if up_axis == "y":
        for part in parts:
            part.points = part.points @ R_ZUP_YUP.T
            part.normals = part.normals @ R_ZUP_YUP.T
    points = np.concatenate([p.points for p in parts]).astype(np.float32)
    offsets = np.cumsum([0] + [len(p.points) for p in parts])
    instance_ids = np.zeros(len(points), np.int32)
    semantic_ids = np.zeros(len(points), np.int16)
    objects = []
    for object_id, (part, start) in enumerate(zip(parts, offsets[:-1], strict=True), start=1):
        indices = np.arange(start, start + len(part.points))
        nyu40 = label_map.nyu40(part.label)
        instance_ids[indices] = object_id
        semantic_ids[indices] = nyu40
        objects.append(object_from_points(object_id, part.label, nyu40, points, indices))
    objects = face_into_room(objects, points, semantic_ids, instance_ids)
    return Scene(
        points=points, colors=np.concatenate([p.colors for p in parts]).astype(np.uint8),
        instance_ids=instance_ids, semantic_ids=semantic_ids, objects=objects,
        normals=np.concatenate([p.normals for p in parts]).astype(np.float32),
        scene_id=scene_id or path.stem, source=str(path),
        meta={"format": "gltf", "up_axis": up_axis, "up_axis_from": up_source,
              "points_per_m2": points_per_m2, "seed": seed,
              "nodes": [p.name for p in parts]},  # node of object id i at [i - 1]
    )


def _load_trimesh_scene(path: Path):  # -> trimesh.Scene
    if not path.is_file():
        raise UserError("glTF file not found", path)
    if path.suffix.lower() not in (".glb", ".gltf"):
        raise UserError("expected a .glb or .gltf file", path)
    import trimesh  # heavy: imported on use

    try:
        with np.errstate(all="ignore"):  # NaN or huge transforms: the vertex checks report them
            return trimesh.load(path, force="scene")
    except Exception as error:  # trimesh raises many kinds on bad files; report any in a line
        reason = " ".join(str(error).split())[:200] or type(error).__name__
        raise UserError(f"cannot read glTF ({type(error).__name__}: {reason})", path) from None


def _sample_parts(path: Path, label_map: LabelMap, points_per_m2: float,
                  seed: int) -> list[_Part]:
    import trimesh

    tm_scene = _load_trimesh_scene(path)
    meshes = []
    for node in sorted(tm_scene.graph.nodes_geometry):
        with np.errstate(all="ignore"):  # a NaN or huge transform: _node_surface reports it
            transform, geometry_name = tm_scene.graph.get(node)
        mesh = tm_scene.geometry.get(geometry_name)
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            continue  # points, lines: no surface to sample
        vertices, faces = _node_surface(node, mesh, transform, path)
        area = float(triangle_areas(vertices, faces).sum())
        if area > 0:
            meshes.append((node, mesh, vertices, faces, area))
    if not meshes:
        raise UserError("no mesh surfaces to sample in the file", path)
    counts = [max(MIN_POINTS_PER_OBJECT, math.ceil(area * points_per_m2))
              for *_, area in meshes]
    if sum(counts) > MAX_POINTS:
        raise UserError(f"{sum(counts):.3g} points at {points_per_m2:g} per m^2 is over the "
                        f"{MAX_POINTS:g} limit (is the file in metres?)", path)
    parts = []
    for index, ((node, mesh, vertices, faces, _), count) in enumerate(
            zip(meshes, counts, strict=True)):
        rng = np.random.default_rng([seed, index])
        points, face_ids, normals = sample_surface(vertices, faces, count, rng)
        colors = _face_colors(mesh, node, path)[face_ids]
        parts.append(_Part(node, _label(node, label_map), points, normals, colors, vertices))
    return parts


def _node_surface(node: str, mesh, transform: np.ndarray,
                  path: Path) -> tuple[Float[np.ndarray, "V 3"], Int[np.ndarray, "F 3"]]:
    """A node's world-space vertices and its faces, checked: finite, in range, indices
    within the vertices (damaged buffers and extreme node transforms end here)."""
    import trimesh

    with np.errstate(over="ignore", invalid="ignore"):  # reported just below
        vertices = trimesh.transform_points(np.asarray(mesh.vertices, np.float64),
                                            np.asarray(transform, np.float64))
    check_coordinates(vertices, f"node {node!r}: vertex positions (after the node transforms)",
                      path)
    faces = np.asarray(mesh.faces, np.int64)
    if faces.ndim != 2 or faces.shape[1] != 3 or faces.min() < 0 \
            or faces.max() >= len(vertices):
        raise UserError(f"node {node!r}: triangle indices outside its {len(vertices)} vertices",
                        path)
    return vertices, faces


def _label(node: str, label_map: LabelMap) -> str:
    """The fine label of a node: a rename of the full node name wins over its category."""
    renamed = label_map.fine(node)
    if renamed != node.strip().lower():
        return renamed
    return label_map.fine(category_from_node(node))


def _face_colors(mesh, node: str, path: Path) -> Int[np.ndarray, "F 3"]:
    """``[F, 3]`` uint8 colour per face: the mean of its vertices' colours, the face colour,
    or grey when the file gives none."""
    vertex = _vertex_colors(mesh, node, path)
    faces = np.asarray(mesh.faces)
    if vertex is not None:
        return vertex[faces].mean(axis=1).round().astype(np.uint8)
    visual = mesh.visual
    if getattr(visual, "kind", None) == "face":
        colors = np.asarray(visual.face_colors)
        _check_color_count(colors, len(faces), f"node {node!r}: face colours", path)
        return colors[:, :3].astype(np.uint8)
    return np.full((len(faces), 3), GREY, np.uint8)


def _check_color_count(colors: np.ndarray, count: int, what: str, path: Path) -> None:
    if colors.ndim != 2 or len(colors) != count or colors.shape[1] < 3:
        raise UserError(f"{what} have shape {list(colors.shape)}, expected [{count}, 3 or 4]",
                        path)


def _vertex_colors(mesh, node: str, path: Path) -> Int[np.ndarray, "V 3"] | None:
    """``[V, 3]`` uint8 vertex colours from vertex colours, a base-colour texture (looked up
    at the vertices' uv) or a base-colour factor; None when there are none."""
    import trimesh

    visual = mesh.visual
    n = len(mesh.vertices)
    if getattr(visual, "kind", None) == "vertex":
        colors = np.asarray(visual.vertex_colors)
        _check_color_count(colors, n, f"node {node!r}: vertex colours", path)
        return colors[:, :3].astype(np.uint8)
    material = getattr(visual, "material", None)
    if material is None:
        return None
    image = getattr(material, "baseColorTexture", None)  # PBRMaterial (glTF)
    if image is None:
        image = getattr(material, "image", None)  # SimpleMaterial
    factor = _color_factor(getattr(material, "baseColorFactor", None), node, path)
    uv = getattr(visual, "uv", None)
    if image is not None and uv is not None and len(uv) == n:
        if not np.isfinite(np.asarray(uv, np.float64)).all():
            raise UserError(f"node {node!r}: texture coordinates hold NaN or infinite values",
                            path)
        colors = trimesh.visual.uv_to_color(uv, image)[:, :3].astype(np.float64)
        if factor is not None:  # glTF: base colour = texture * factor
            colors *= factor / 255.0
        return colors.round().astype(np.uint8)
    if factor is not None:
        return np.tile(factor.astype(np.uint8), (n, 1))
    return None


def _color_factor(factor, node: str, path: Path) -> Float[np.ndarray, "3"] | None:
    """A material's base-colour factor as ``[3]`` RGB in 0-255, checked."""
    if factor is None:
        return None
    rgb = np.asarray(factor, np.float64).reshape(-1)[:3]
    if len(rgb) < 3 or not np.isfinite(rgb).all() or rgb.min() < 0 or rgb.max() > 255:
        raise UserError(f"node {node!r}: base colour factor {rgb.tolist()} is not an RGB "
                        "colour", path)
    return rgb


def _up_axis(parts: list[_Part], path: Path) -> tuple[str, str]:
    """The up axis ("y" or "z") and where it came from ("floor" or "gltf default")."""
    floor = [p.vertices for p in parts if p.label == "floor"]
    if not floor:
        return "y", "gltf default"
    extent = np.ptp(np.concatenate(floor), axis=0)
    axis = "xyz"[int(np.argmin(extent))]
    if axis == "x":
        raise UserError("the floor is thinnest along x: only y-up and z-up scenes are supported",
                        path)
    return axis, "floor"
