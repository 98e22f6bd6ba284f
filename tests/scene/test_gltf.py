"""glTF scenes: the real living room, a generated y-up GLB, node names and bad files."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from trimesh.visual.material import PBRMaterial

from humanise.errors import UserError
from humanise.scene.boxes import front_from_yaw
from humanise.scene.gltf import R_ZUP_YUP, category_from_node, load_gltf
from humanise.scene.labels import LabelMap, nyu40_id
from humanise.scene.types import Scene

ROOM = Path("living_room") / "living_room.glb"


@functools.cache
def _living_room(path: Path) -> Scene:
    return load_gltf(path)


@functools.cache
def _raw_bounds_and_areas(path: Path) -> dict[str, tuple[np.ndarray, float]]:
    """Independent of the loader: each node's world bounds and surface area, via trimesh."""
    tm = trimesh.load(path, force="scene")
    out = {}
    for node in tm.graph.nodes_geometry:
        transform, name = tm.graph.get(node)
        mesh = tm.geometry[name].copy()
        mesh.apply_transform(transform)
        out[node] = (mesh.bounds, float(mesh.area))
    return out


def _by_node(scene: Scene) -> dict[str, int]:
    return {name: i + 1 for i, name in enumerate(scene.meta["nodes"])}


@pytest.mark.parametrize(("name", "category"), [
    ("chair_2", "chair"), ("table.001", "table"), ("cabinet.1", "cabinet"), ("sofa-3", "sofa"),
    ("coffee_table.2", "coffee table"), ("TV_Stand", "tv stand"), ("floor", "floor"),
    ("chair_2.001", "chair"), ("42", "42"),
])
def test_category_from_node(name: str, category: str) -> None:
    assert category_from_node(name) == category


def test_living_room_objects(realdata: Path) -> None:
    scene = _living_room(realdata / ROOM)
    assert scene.meta["format"] == "gltf" and scene.meta["up_axis"] == "z"
    assert sorted(o.label for o in scene.objects) == [
        "bookshelf", "cabinet", "cabinet", "curtain", "floor", "sofa", "stool", "table", "wall"]
    ids = _by_node(scene)
    assert ids["cabinet"] != ids["cabinet.1"]
    assert scene.object(ids["cabinet.1"]).label == "cabinet"
    assert {o.label: o.nyu40 for o in scene.objects}["curtain"] == nyu40_id("curtain")
    assert len(scene.objects) == len(np.unique(scene.instance_ids)) == 9
    assert (scene.instance_ids > 0).all()  # every sampled point belongs to its node's object
    for obj in scene.objects:
        assert (scene.semantic_ids[obj.point_indices] == obj.nyu40).all()
    np.testing.assert_allclose(np.linalg.norm(scene.normals, axis=1), 1.0, atol=1e-5)


def test_living_room_heights_match_the_raw_meshes(realdata: Path) -> None:
    scene = _living_room(realdata / ROOM)
    raw = _raw_bounds_and_areas(realdata / ROOM)
    ids = _by_node(scene)
    floor = scene.object(ids["floor"])
    assert abs(np.median(scene.points[floor.point_indices, 2])) < 0.01
    sofa, table = scene.object(ids["sofa"]), scene.object(ids["table"])
    assert 1.0 < sofa.top_z < 1.25 and abs(sofa.top_z - raw["sofa"][0][1, 2]) < 0.02
    assert abs(table.top_z - 0.8) < 0.02 and abs(table.top_z - raw["table"][0][1, 2]) < 0.02
    for node in ("sofa", "table", "stool", "bookshelf", "cabinet", "cabinet.1"):
        obj = scene.object(ids[node])
        assert abs(obj.bottom_z) < 0.02  # the furniture stands on the floor
        np.testing.assert_allclose(obj.top_z, raw[node][0][1, 2], atol=0.02)


def test_living_room_density_follows_surface_area(realdata: Path) -> None:
    scene = _living_room(realdata / ROOM)
    raw = _raw_bounds_and_areas(realdata / ROOM)
    for node, object_id in _by_node(scene).items():
        count = len(scene.object(object_id).point_indices)
        assert count == max(50, math.ceil(raw[node][1] * 2000.0)), node


def test_living_room_fronts_face_into_the_room(realdata: Path) -> None:
    scene = _living_room(realdata / ROOM)
    ids = _by_node(scene)
    # the sofa stands against the wall at y = -3, the tall cabinet against y = +3
    for node, expected in (("sofa", [0, 1, 0]), ("cabinet.1", [0, -1, 0])):
        obj = scene.object(ids[node])
        assert obj.front @ np.array(expected) > np.cos(np.radians(10)), node
        np.testing.assert_allclose(front_from_yaw(obj.yaw), obj.front, atol=1e-9)
    assert scene.object(ids["table"]).front is None


def test_living_room_bookshelf_faces_into_the_room(realdata: Path) -> None:
    scene = _living_room(realdata / ROOM)
    bookshelf = scene.objects_of("bookshelf")[0]
    assert bookshelf.front @ np.array([-1.0, 0.0, 0.0]) > np.cos(np.radians(10))


def test_loading_is_deterministic(realdata: Path) -> None:
    a = load_gltf(realdata / ROOM, points_per_m2=100.0)
    b = load_gltf(realdata / ROOM, points_per_m2=100.0)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.colors, b.colors)
    np.testing.assert_array_equal(a.instance_ids, b.instance_ids)
    c = load_gltf(realdata / ROOM, points_per_m2=100.0, seed=1)
    assert a.num_points == c.num_points and not np.array_equal(a.points, c.points)


def test_y_up_asset_without_floor_follows_the_gltf_default(realdata: Path) -> None:
    path = realdata / "living_room" / "assets" / "sofa_03_1k.gltf"  # y-up, external .bin
    scene = load_gltf(path, points_per_m2=300.0)
    assert scene.meta["up_axis"] == "y" and scene.meta["up_axis_from"] == "gltf default"
    lo, hi = trimesh.load(path, force="scene").bounds  # raw, y-up
    np.testing.assert_allclose(scene.points.min(0), [lo[0], -hi[2], lo[1]], atol=0.02)
    np.testing.assert_allclose(scene.points.max(0), [hi[0], -lo[2], hi[1]], atol=0.02)
    assert {o.label for o in scene.objects} == {"sofa"}


def _y_up(points_z_up: np.ndarray) -> np.ndarray:
    return points_z_up @ R_ZUP_YUP  # the inverse turn: z-up -> y-up as glTF stores it


def _write_y_up_glb(path: Path) -> Path:
    """A y-up GLB: a 4 x 3 m floor (green factor), a 1.2 x 0.7 x 0.75 m table placed by its
    node transform, and a red chair (seat and a back on its +y side, so it faces -y)."""
    floor = trimesh.Trimesh(_y_up(np.array([[-2, -1.5, 0], [2, -1.5, 0], [2, 1.5, 0],
                                            [-2, 1.5, 0]], float)), [[0, 1, 2], [0, 2, 3]])
    floor.visual = trimesh.visual.TextureVisuals(material=PBRMaterial(
        baseColorFactor=[0, 255, 0, 255]))
    table = trimesh.creation.box(extents=[1.2, 0.7, 0.75])  # centred at the origin
    table_node = np.eye(4)
    table_node[:3, :3] = R_ZUP_YUP.T
    table_node[:3, 3] = R_ZUP_YUP.T @ np.array([1.0, 0.5, 0.375])
    seat = trimesh.creation.box(bounds=[[-1.25, -0.75, 0.0], [-0.75, -0.25, 0.45]])
    back = trimesh.creation.box(bounds=[[-1.25, -0.3, 0.45], [-0.75, -0.25, 0.95]])
    chair = trimesh.util.concatenate([seat, back])
    chair.vertices = _y_up(np.asarray(chair.vertices))
    chair.visual.vertex_colors = [255, 0, 0, 255]
    scene = trimesh.Scene()
    scene.add_geometry(floor, node_name="floor", geom_name="floor_mesh")
    scene.add_geometry(table, node_name="table.001", geom_name="table_mesh", transform=table_node)
    scene.add_geometry(chair, node_name="chair_2", geom_name="chair_mesh")
    scene.export(path)
    return path


def test_generated_y_up_glb_is_turned_z_up(tmp_path: Path) -> None:
    scene = load_gltf(_write_y_up_glb(tmp_path / "room.glb"))
    assert scene.meta["up_axis"] == "y" and scene.meta["up_axis_from"] == "floor"
    assert scene.scene_id == "room"
    assert [(o.label, o.nyu40) for o in scene.objects] == [
        ("chair", nyu40_id("chair")), ("floor", nyu40_id("floor")), ("table", nyu40_id("table"))]
    chair, floor, table = scene.objects
    np.testing.assert_allclose(scene.points[floor.point_indices, 2], 0.0, atol=1e-6)
    np.testing.assert_allclose(table.center, [1.0, 0.5, 0.375], atol=1e-3)
    np.testing.assert_allclose(table.size, [1.2, 0.7, 0.75], atol=1e-3)
    np.testing.assert_allclose(chair.center, [-1.0, -0.5, 0.475], atol=1e-3)
    assert chair.front @ np.array([0.0, -1.0, 0.0]) > np.cos(np.radians(10))
    assert (scene.colors[chair.point_indices] == [255, 0, 0]).all()
    assert (scene.colors[floor.point_indices] == [0, 255, 0]).all()
    assert (scene.colors[table.point_indices] == 128).all()  # no colour in the file: grey
    # the normals turned with the points: the floor's face +z
    np.testing.assert_allclose(np.abs(scene.normals[floor.point_indices, 2]), 1.0, atol=1e-6)


def test_minimum_points_and_renames(tmp_path: Path) -> None:
    path = _write_y_up_glb(tmp_path / "room.glb")
    label_map = LabelMap(rename={"table.001": "desk", "chair": "armchair"})
    scene = load_gltf(path, label_map, points_per_m2=5.0, scene_id="r")
    assert [(o.label, o.nyu40) for o in scene.objects] == [
        ("armchair", nyu40_id("chair")), ("floor", nyu40_id("floor")), ("desk", nyu40_id("desk"))]
    counts = [len(o.point_indices) for o in scene.objects]
    assert counts == [50, math.ceil(12 * 5.0), 50]  # a 12 m^2 floor; the others at the minimum


def test_bad_files_are_user_errors(tmp_path: Path, realdata: Path) -> None:
    truncated = tmp_path / "cut.glb"
    truncated.write_bytes((realdata / ROOM).read_bytes()[:300_000])
    with pytest.raises(UserError, match="cannot read glTF") as info:
        load_gltf(truncated)
    assert str(truncated) in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(UserError, match="glTF file not found"):
        load_gltf(tmp_path / "missing.glb")
    empty = tmp_path / "flat.glb"  # one degenerate triangle: no area to sample
    trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]], process=False).export(empty)
    with pytest.raises(UserError, match="no mesh surfaces"):
        load_gltf(empty)
