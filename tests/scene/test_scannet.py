"""ScanNet scan folders: export a hand-built scene, load it back, and reject bad folders."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from humanise.errors import UserError
from humanise.geometry.mesh_sampling import vertex_normals
from humanise.scene.boxes import front_from_yaw
from humanise.scene.labels import LabelMap, nyu40_id
from humanise.scene.ply import read_ply, write_ply
from humanise.scene.scannet import export_scannet, load_scannet, scannet_files
from humanise.scene.types import Scene, SceneObject

SPACING = 0.02
TABLE = {"center": np.array([0.6, 0.4, 0.375]), "size": np.array([1.0, 0.6, 0.75]), "yaw": 0.3}
CHAIR_YAW = 0.5  # the chair faces Rz(0.5) @ (0, -1, 0)
CHAIR_AT = np.array([-0.6, -0.3])


def _rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _box_surface(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Grid points on the six faces of the axis-aligned box [lo, hi], edges included."""
    axes = [np.linspace(lo[i], hi[i], max(2, int(np.ceil((hi[i] - lo[i]) / SPACING)) + 1))
            for i in range(3)]
    faces = []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        u, v = np.meshgrid(axes[others[0]], axes[others[1]], indexing="ij")
        for value in (lo[axis], hi[axis]):
            face = np.empty((u.size, 3))
            face[:, axis], face[:, others[0]], face[:, others[1]] = value, u.ravel(), v.ravel()
            faces.append(face)
    return np.concatenate(faces)


def _place(local: np.ndarray, yaw: float, xy: np.ndarray) -> np.ndarray:
    return local @ _rz(yaw).T + np.array([xy[0], xy[1], 0.0])


def _chair_local() -> np.ndarray:
    """A chair in its own frame (front -y, back +y): legs, a seat, a back on the +y side."""
    parts = [_box_surface(np.array([-0.25, -0.25, 0.40]), np.array([0.25, 0.25, 0.45])),
             _box_surface(np.array([-0.25, 0.20, 0.45]), np.array([0.25, 0.25, 0.95]))]
    for sx in (-1, 1):
        for sy in (-1, 1):
            corner = np.array([sx * 0.23, sy * 0.23, 0.0])
            parts.append(_box_surface(corner - [0.02, 0.02, 0], corner + [0.02, 0.02, 0.40]))
    return np.concatenate(parts)


def make_scene(rng: np.random.Generator) -> Scene:
    """A 3 x 2 m floor, a yawed table, a chair with a known front and some unlabelled points."""
    gx, gy = np.meshgrid(np.linspace(-1.5, 1.5, 61), np.linspace(-1.0, 1.0, 41), indexing="ij")
    floor = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    half = TABLE["size"] / 2
    table = _place(_box_surface(-half * [1, 1, 0], half * [1, 1, 2]), TABLE["yaw"],
                   TABLE["center"][:2])
    chair = _place(_chair_local(), CHAIR_YAW, CHAIR_AT)
    loose = rng.uniform([-1, -1, 1.5], [1, 1, 2.0], size=(30, 3))
    parts = [(1, "floor", floor), (2, "table", table), (3, "chair", chair), (0, "", loose)]
    points = np.concatenate([p for _, _, p in parts]).astype(np.float32)
    instance_ids = np.concatenate([np.full(len(p), i) for i, _, p in parts]).astype(np.int32)
    semantic_ids = np.zeros(len(points), np.int16)
    objects = [
        SceneObject(1, "floor", nyu40_id("floor"), np.array([0.0, 0.0, 0.0]),
                    np.array([3.0, 2.0, 0.0]), 0.0, np.flatnonzero(instance_ids == 1)),
        SceneObject(2, "table", nyu40_id("table"), TABLE["center"], TABLE["size"],
                    TABLE["yaw"], np.flatnonzero(instance_ids == 2)),
        SceneObject(3, "chair", nyu40_id("chair"),
                    np.array([CHAIR_AT[0], CHAIR_AT[1], 0.475]), np.array([0.5, 0.5, 0.95]),
                    CHAIR_YAW, np.flatnonzero(instance_ids == 3),
                    front=_rz(CHAIR_YAW) @ np.array([0.0, -1.0, 0.0])),
    ]
    for obj in objects:
        semantic_ids[obj.point_indices] = obj.nyu40
    normals = rng.normal(size=points.shape)
    normals = (normals / np.linalg.norm(normals, axis=1, keepdims=True)).astype(np.float32)
    colors = rng.integers(0, 256, size=points.shape).astype(np.uint8)
    return Scene(points, colors, instance_ids, semantic_ids, objects, normals=normals,
                 scene_id="scene0999_00")


def _angle(a: float, b: float, period: float) -> float:
    return abs((a - b + period / 2) % period - period / 2)


def test_export_then_load_keeps_points_labels_and_boxes(tmp_path: Path,
                                                        rng: np.random.Generator) -> None:
    scene = make_scene(rng)
    folder = export_scannet(scene, tmp_path)
    assert folder == tmp_path / "scene0999_00"
    loaded = load_scannet(folder)
    assert loaded.scene_id == "scene0999_00" and loaded.meta == {"format": "scannet"}
    assert loaded.source == str(folder)
    np.testing.assert_array_equal(loaded.points, scene.points)
    np.testing.assert_array_equal(loaded.colors, scene.colors)
    np.testing.assert_array_equal(loaded.normals, scene.normals)
    np.testing.assert_array_equal(loaded.instance_ids, scene.instance_ids)
    np.testing.assert_array_equal(loaded.semantic_ids, scene.semantic_ids)
    assert (loaded.points.dtype, loaded.colors.dtype, loaded.instance_ids.dtype,
            loaded.semantic_ids.dtype) == (np.float32, np.uint8, np.int32, np.int16)
    assert [(o.id, o.label, o.nyu40) for o in loaded.objects] == [
        (1, "floor", 2), (2, "table", 7), (3, "chair", 5)]
    for original in scene.objects:
        obj = loaded.object(original.id)
        np.testing.assert_array_equal(obj.point_indices, original.point_indices)
        np.testing.assert_allclose(obj.center, original.center, atol=0.01)
        np.testing.assert_allclose(obj.size, original.size, atol=0.01)
    assert loaded.object(1).front is None and loaded.object(2).front is None
    assert _angle(loaded.object(2).yaw, TABLE["yaw"], np.pi) < 1e-3
    chair = loaded.object(3)
    cos = float(chair.front @ scene.object(3).front)
    assert np.degrees(np.arccos(min(cos, 1.0))) < 10.0
    assert _angle(chair.yaw, CHAIR_YAW, 2 * np.pi) < np.radians(10)
    np.testing.assert_allclose(front_from_yaw(chair.yaw), chair.front, atol=1e-9)


def test_export_writes_scannet_files_and_overwrites(tmp_path: Path,
                                                    rng: np.random.Generator) -> None:
    scene = make_scene(rng)
    folder = export_scannet(scene, tmp_path, scene_id="scene0001_00")
    ply_path, agg_path, segs_path = scannet_files(folder, "scene0001_00")
    aggregation = json.loads(agg_path.read_text())
    assert [(g["objectId"], g["label"], g["segments"]) for g in aggregation["segGroups"]] == [
        (0, "floor", [1]), (1, "table", [2]), (2, "chair", [3])]
    segs = json.loads(segs_path.read_text())["segIndices"]
    assert segs == scene.instance_ids.tolist()  # one segment per object, 0 for no object
    assert read_ply(ply_path).faces.shape == (0, 3)
    smaller = scene.select(np.flatnonzero(scene.instance_ids != 3))
    export_scannet(smaller, tmp_path, scene_id="scene0001_00")  # overwrite in place
    assert [o.label for o in load_scannet(folder).objects] == ["floor", "table"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene0001_00"]  # no temp folder
    no_normals = load_scannet(export_scannet(replace(scene, normals=None), tmp_path / "b"))
    assert no_normals.normals is None  # a point cloud without normals stays without


def test_segment_ids_must_be_integers(good_folder: Path) -> None:
    segs_path = scannet_files(good_folder, good_folder.name)[2]
    _edit_json(segs_path, lambda d: d["segIndices"].__setitem__(0, 1.5))
    _expect_error(good_folder, segs_path, "'segIndices' must be integers")


def _write_folder(folder: Path, vertices: np.ndarray, seg_indices: list[int],
                  groups: list[dict], faces: np.ndarray | None = None) -> Path:
    ply_path, agg_path, segs_path = scannet_files(folder, folder.name)
    write_ply(ply_path, vertices, faces=faces)
    segs_path.write_text(json.dumps({"segIndices": seg_indices}))
    agg_path.write_text(json.dumps({"sceneId": f"scannet.{folder.name}", "segGroups": groups}))
    return folder


def test_real_label_mapping_file(tmp_path: Path, realdata: Path, rng: np.random.Generator) -> None:
    vertices = rng.uniform(size=(300, 3))
    seg_indices = np.repeat([7, 8, 9], 100).tolist()
    groups = [{"id": 0, "objectId": 0, "segments": [7], "label": "armchair"},
              {"id": 1, "segments": [8], "label": "Kitchen Cabinets"},  # only "id", as some do
              {"objectId": 2, "segments": [9], "label": "rocking chair"}]
    folder = _write_folder(tmp_path / "scene0002_00", vertices, seg_indices, groups)
    label_map = LabelMap.from_file(realdata / "labels" / "scannet_raw_to_nyu40.json")
    scene = load_scannet(folder, label_map)
    assert [(o.id, o.label, o.nyu40) for o in scene.objects] == [
        (1, "armchair", nyu40_id("chair")), (2, "kitchen cabinets", nyu40_id("cabinet")),
        (3, "rocking chair", nyu40_id("chair"))]
    np.testing.assert_array_equal(scene.semantic_ids, np.repeat([5, 3, 5], 100))
    assert all(o.front is not None for o in scene.objects)  # chairs and cabinets have fronts
    # without the file the ScanNet-only names fall back to otherprop: the file was used
    default = load_scannet(folder)
    assert [o.nyu40 for o in default.objects] == [5, 40, 40]


def test_mesh_normals_are_area_weighted(tmp_path: Path) -> None:
    # vertex 0 is shared by a 2 x 2 floor triangle (+z) and a 1 x 1 wall triangle (+x)
    vertices = np.array([[0, 0, 0], [0, 2, 0], [-2, 0, 0], [0, 0, 1], [0, 1, 0]], float)
    faces = np.array([[0, 1, 2], [0, 4, 3]])
    expected = np.array([1.0, 0.0, 4.0]) / np.sqrt(17.0)  # areas 2 and 0.5
    np.testing.assert_allclose(vertex_normals(vertices, faces)[0], expected)
    folder = _write_folder(tmp_path / "s", vertices, [0] * 5,
                           [{"objectId": 0, "segments": [0], "label": "floor"}], faces)
    scene = load_scannet(folder)
    np.testing.assert_allclose(scene.normals[0], expected, rtol=1e-6)
    np.testing.assert_allclose(scene.normals[2], [0, 0, 1], atol=1e-7)


@pytest.fixture
def good_folder(tmp_path: Path, rng: np.random.Generator) -> Path:
    return export_scannet(make_scene(rng), tmp_path)


def _edit_json(path: Path, edit) -> None:
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))


def _expect_error(folder: Path, path: Path, match: str) -> None:
    with pytest.raises(UserError, match=match) as info:
        load_scannet(folder)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_files(good_folder: Path, tmp_path: Path) -> None:
    with pytest.raises(UserError, match="folder not found"):
        load_scannet(tmp_path / "nowhere")
    ply_path, agg_path, segs_path = scannet_files(good_folder, good_folder.name)
    for path in (agg_path, segs_path, ply_path):
        data = path.read_bytes()
        path.unlink()
        _expect_error(good_folder, path, f"missing ScanNet file {path.name}")
        path.write_bytes(data)


def test_truncated_ply(good_folder: Path) -> None:
    ply_path = scannet_files(good_folder, good_folder.name)[0]
    ply_path.write_bytes(ply_path.read_bytes()[:5000])
    _expect_error(good_folder, ply_path, "truncated PLY")


def test_malformed_aggregation_json(good_folder: Path) -> None:
    agg_path = scannet_files(good_folder, good_folder.name)[1]
    agg_path.write_text('{"segGroups": [')
    _expect_error(good_folder, agg_path, "malformed JSON")
    agg_path.write_text('{"segGroups": [{"objectId": 0, "label": "chair"}]}')
    _expect_error(good_folder, agg_path, "segGroup 0 needs")


def test_aggregation_with_unknown_segments(good_folder: Path) -> None:
    agg_path = scannet_files(good_folder, good_folder.name)[1]
    _edit_json(agg_path, lambda d: d["segGroups"][2]["segments"].extend([77, 78]))
    _expect_error(good_folder, agg_path,
                  r"objectId 2 \('chair'\) references segments not in .*segs.json: 77, 78")


def test_segment_count_mismatch(good_folder: Path) -> None:
    segs_path = scannet_files(good_folder, good_folder.name)[2]
    _edit_json(segs_path, lambda d: d["segIndices"].pop())
    n = len(read_ply(scannet_files(good_folder, good_folder.name)[0]).vertices)
    _expect_error(good_folder, segs_path, f"segIndices has {n - 1} entries but the mesh has {n}")


def test_scene_without_points(tmp_path: Path) -> None:
    folder = _write_folder(tmp_path / "empty", np.zeros((0, 3)), [], [])
    _expect_error(folder, scannet_files(folder, "empty")[0], "no points")
