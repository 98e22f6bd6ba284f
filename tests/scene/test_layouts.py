"""Rooms of our own from the real living room's shell and assets (humanise.scene.layouts,
``humanise scene layouts``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from humanise.cli.main import main
from humanise.scene import load, load_scene
from humanise.scene.layouts import Layout, Piece, load_layout, read_layouts
from tests.conftest import REPO_ROOT

LAYOUTS = REPO_ROOT / "benchmarks" / "layouts" / "living_room.json"


@pytest.fixture
def assets(realdata):
    return realdata / "living_room" / "assets"


def test_the_shipped_layouts_file_holds_train_and_held_out_layouts():
    shell, layouts = read_layouts(LAYOUTS)
    assert shell == "living_room.gltf"
    assert len(layouts) == 8 and len({layout.id for layout in layouts}) == 8
    assert sorted(layout.id for layout in layouts if layout.split == "test") == ["real_g",
                                                                                  "real_h"]


def test_each_piece_is_one_object_where_the_layout_puts_it(assets):
    layout = Layout("mine", (Piece("painted_wooden_stool_1k.gltf", "stool", (1.0, -0.5), 0.0),
                             Piece("painted_wooden_cabinet_1k.gltf", "cabinet", (2.6, 0.4),
                                   -np.pi / 2)))
    scene = load_layout(assets, "living_room.gltf", layout)
    shell = load(assets / "living_room.gltf")
    cabinet_parts = load(assets / "painted_wooden_cabinet_1k.gltf")
    stool_asset = load(assets / "painted_wooden_stool_1k.gltf")
    assert scene.num_points == (shell.num_points + cabinet_parts.num_points
                                + stool_asset.num_points)
    stool, cabinet = scene.objects_of("stool"), scene.objects_of("cabinet")
    assert len(stool) == 1 and len(cabinet) == 1  # the cabinet's doors and drawers are its own
    assert np.allclose(stool[0].center[:2], [1.0, -0.5], atol=0.03)
    assert np.allclose(stool[0].size[:2], stool_asset.objects[0].size[:2], atol=0.03)
    # turned by -90 degrees: the cabinet's front (its asset's -y) faces -x, into the room
    assert np.allclose(cabinet[0].front, [-1.0, 0.0, 0.0], atol=1e-6)
    points = scene.points[cabinet[0].point_indices]
    assert np.allclose(points[:, :2].mean(0), [2.6, 0.4], atol=0.1)
    assert set(np.unique(scene.instance_ids[cabinet[0].point_indices])) == {cabinet[0].id}
    labels = {o.label for o in scene.objects}
    assert {"floor", "wall", "ceiling", "door"} <= labels and "walls" not in labels
    floor = scene.objects_of("floor")[0]
    assert (scene.semantic_ids[floor.point_indices] == floor.nyu40).all()


def test_the_cli_writes_one_scene_per_layout_of_a_split(assets, tmp_path, capsys):
    out = tmp_path / "rooms"
    assert main(["scene", "layouts", str(LAYOUTS), "--assets", str(assets), "--split",
                 "test", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["real_g.npz", "real_h.npz"]
    room = load_scene(out / "real_g.npz")
    assert room.scene_id == "real_g" and len(room.objects_of("stool")) == 2


@pytest.mark.parametrize("change, message", [
    (lambda doc: doc.update(version=9), "version 9"),
    (lambda doc: doc["layouts"][0]["pieces"][0].update(xy=[1.0]), "malformed layouts file"),
    (lambda doc: doc["layouts"][1].update(id="real_a"), "distinct ids"),
    (lambda doc: doc["layouts"][0]["pieces"][0].update(asset="piano.gltf"),
     "names an asset that is not there"),
])
def test_a_bad_layouts_file_is_one_line(assets, tmp_path, capsys, change, message):
    doc = json.loads(LAYOUTS.read_text())
    change(doc)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    out = tmp_path / "rooms"
    code = main(["scene", "layouts", str(bad), "--assets", str(assets), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not out.exists() or not any(out.iterdir())
