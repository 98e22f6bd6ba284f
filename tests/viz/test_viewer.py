"""The viewer: its timeline and panels in-process, and the real page in headless Chromium."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from humanise.motion import save_motions
from humanise.viz import panels
from humanise.viz.browse import DatasetBrowser
from humanise.viz.viewer import Highlight, ViewerApp, default_panels, make_server, url
from tests.viz.conftest import walking_motion
from tests.viz.test_browse import SAMPLES, MemoryDataset, make_record


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@pytest.fixture
def make_app(anny_model):
    apps: list[ViewerApp] = []

    def make(panel_list=None) -> ViewerApp:
        server = make_server("127.0.0.1", free_port())
        app = ViewerApp(server, default_panels() if panel_list is None else panel_list,
                        lod="proxy", model_loader=lambda backend: anny_model)
        apps.append(app)
        return app

    yield make
    for app in apps:
        app.stop()


def timeline(app: ViewerApp) -> panels.TimelinePanel:
    return next(p for p in app.panels if isinstance(p, panels.TimelinePanel))


def test_the_timeline_advances_the_pose(make_app, small_scene, walk):
    app = make_app()
    app.set_scene(small_scene)
    app.set_motions([("walk", walk)])
    app.build()
    mesh = timeline(app).meshes[0]
    first = np.array(mesh.vertices, copy=True)
    assert app.frame == 0
    assert app.step(10) == 10
    moved = np.array(mesh.vertices) - first
    # The body glides 1 m along x over 39 frame steps: 10 steps move it 10/39 m, rigidly.
    assert moved[:, 0] == pytest.approx(np.full(len(moved), 10 / 39), abs=1e-4)
    assert np.abs(moved[:, 1:]).max() < 1e-4
    assert timeline(app).frame_slider.value == 10
    # The slider drives the frame too, and stepping wraps round at the end.
    timeline(app).frame_slider.value = 39
    assert app.frame == 39
    assert np.array(mesh.vertices) == pytest.approx(
        first + np.array([1.0, 0.0, 0.0], dtype=np.float32), abs=1e-4)
    assert app.step(1) == 0


def test_playback_moves_frames_forward(make_app, walk):
    app = make_app()
    app.set_motions([("walk", walk)])
    app.build()
    tl = timeline(app)
    tl.speed.value = 4.0
    tl.toggle()
    deadline = time.monotonic() + 10
    while app.frame < 5 and time.monotonic() < deadline:
        time.sleep(0.02)
    tl.toggle()
    assert app.frame >= 5 and tl.play_button.label == "Play"


def test_several_motions_side_by_side_one_at_a_time_and_ghosts(make_app, anny_model, tmp_path):
    samples = [walking_motion(anny_model, offset=(0.0, 0.5 * k)) for k in range(3)]
    from humanise.viz.sources import load_motion_files

    save_motions(samples, tmp_path / "gen.npz")
    app = make_app()
    app.set_motions(load_motion_files([tmp_path / "gen.npz"]))
    app.build()
    tl = timeline(app)
    assert tl.show.options == (panels.SHOW_ALL, "gen[0]", "gen[1]", "gen[2]")
    assert [m.visible for m in tl.meshes] == [True, True, True]
    assert len({m.color for m in tl.meshes}) == 3
    tl.show.value = "gen[1]"
    assert [m.visible for m in tl.meshes] == [False, True, False]
    tl.show.value = panels.SHOW_ALL
    tl.spacing.value = 2.0
    assert [tuple(m.position) for m in tl.meshes] == [(0, 0, 0), (2, 0, 0), (4, 0, 0)]
    tl.ghost_every.value = 10
    tl.ghost.value = True
    assert len(tl.ghosts) == 3 * 4  # frames 0, 10, 20, 30 of each motion
    assert all(g.opacity is not None and g.opacity < 1 for g in tl.ghosts)
    tl.ghost.value = False
    assert tl.ghosts == []


def test_scene_colour_toggle_and_highlight(make_app, small_scene):
    app = make_app()
    app.set_scene(small_scene)
    target = small_scene.objects_of("toilet")[0]
    anchor = small_scene.objects_of("cabinet")[0]
    app.set_highlight(Highlight(target.id, (anchor.id,), "near"))
    app.build()
    scene_panel = next(p for p in app.panels if isinstance(p, panels.ScenePanel))
    assert np.array_equal(scene_panel.cloud.colors, small_scene.colors)
    scene_panel.color_mode.value = panels.CLASS_COLORS
    assert not np.array_equal(scene_panel.cloud.colors, small_scene.colors)
    floor = small_scene.semantic_ids == 2
    assert (scene_panel.cloud.colors[floor] == (152, 223, 138)).all()
    highlight = next(p for p in app.panels if isinstance(p, panels.HighlightPanel))
    labels = [h.text for h in highlight.handles if hasattr(h, "text")]
    assert labels == [f"target: toilet ({target.id})", f"anchor: cabinet ({anchor.id})"]
    boxes = [h for h in highlight.handles if hasattr(h, "dimensions") and h.opacity is None]
    assert boxes[0].position == pytest.approx(target.center)
    assert boxes[0].dimensions == pytest.approx(np.maximum(target.size, 0.01))
    highlight.enabled.value = False
    assert highlight.handles == []


def test_dataset_panel_browses_samples(make_app, small_scene, anny_model):
    motions = {a: walking_motion(anny_model, frames=n)
               for a, n in (("walk", 20), ("sit", 25), ("lie_down", 30))}
    records = [make_record(i, s, a, small_scene, motions[a]) for i, s, a in SAMPLES]
    dataset = MemoryDataset(records, {"room0": small_scene})
    app = make_app(default_panels(DatasetBrowser(dataset)))
    app.build()
    data_panel = next(p for p in app.panels if isinstance(p, panels.DatasetPanel))
    assert app.tracks[0].name == "s0" and "walk to the" in app.caption
    assert app.highlight.target_id == records[0]["target_object_id"]
    data_panel.next_button.value = True  # a click
    assert app.tracks[0].name == "s1" and app.num_frames == 25
    data_panel.action.value = "walk"
    assert app.tracks[0].name == "s0"
    data_panel.split.value = "test"
    assert app.tracks[0].name == "s2"
    data_panel.prev_button.value = True
    assert app.tracks[0].name == "s2"  # the only walk in test
    data_panel.goto_text.value = "s5"
    assert app.tracks[0].name == "s5" and data_panel.action.value == "all"
    assert dataset.scene_reads == 1  # one scene, read once


def test_view_command_opens_a_dataset_at_a_sample(monkeypatch, tmp_path, small_scene,
                                                  anny_model, walk):
    """``humanise view --data DIR --sample ID`` reads the folder with
    ``humanise.data.open_dataset`` (faked here with an in-memory dataset)."""
    import argparse
    import types

    from humanise.cli.view import build_app

    records = [make_record(i, s, a, small_scene, walk) for i, s, a in SAMPLES]
    opened = []

    def open_dataset(folder):
        opened.append(folder)
        return MemoryDataset(records, {"room0": small_scene})

    monkeypatch.setitem(sys.modules, "humanise.data",
                        types.SimpleNamespace(open_dataset=open_dataset))
    args = argparse.Namespace(scene=None, motion=[], data=tmp_path, sample="s4",
                              host="127.0.0.1", port=free_port(), mesh="proxy")
    app = build_app(args)
    try:
        assert opened == [tmp_path]
        assert url(app.server).startswith("http://127.0.0.1:")
        assert app.scene is small_scene and [t.name for t in app.tracks] == ["s4"]
        assert "sit to the" in app.caption
        assert app.highlight.anchor_ids == tuple(records[4]["anchor_object_ids"])
    finally:
        app.stop()


# -- the real page in a real browser ------------------------------------------------------


def _listening_addresses(port: int) -> set[str]:
    """Local addresses of sockets listening on ``port`` (from /proc/net/tcp*)."""
    found = set()
    for name, width in (("tcp", 8), ("tcp6", 32)):
        path = Path("/proc/net") / name
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            fields = line.split()
            address, port_hex = fields[1].split(":")
            if fields[3] == "0A" and int(port_hex, 16) == port and len(address) == width:
                if width == 8:
                    found.add(socket.inet_ntoa(bytes.fromhex(address)[::-1]))
                else:
                    found.add(address)
    return found


def test_the_page_renders_in_headless_chromium(tmp_path, anny_model):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("chromium is not installed (make install-test installs it with apt-get)")
    save_motions([walking_motion(anny_model)], tmp_path / "walk.npz")
    port = free_port()
    log = open(tmp_path / "view.log", "w")
    viewer = subprocess.Popen(
        [sys.executable, "-m", "humanise.cli.main", "view", "--scene", "procedural:0",
         "--motion", str(tmp_path / "walk.npz"), "--mesh", "proxy", "--port", str(port)],
        stdout=log, stderr=subprocess.STDOUT)
    try:
        ready = f"viewer at http://127.0.0.1:{port}"
        deadline = time.monotonic() + 120
        while (time.monotonic() < deadline and viewer.poll() is None
               and ready not in (tmp_path / "view.log").read_text()):
            time.sleep(0.5)
        assert ready in (tmp_path / "view.log").read_text(), (tmp_path / "view.log").read_text()
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10) as response:
            assert response.status == 200 and "<html" in response.read().decode().lower()
        assert _listening_addresses(port) == {"127.0.0.1"}
        shot = tmp_path / "shot.png"
        subprocess.run(
            [chromium, "--headless", "--no-sandbox", "--disable-gpu",
             "--disable-background-networking", "--hide-scrollbars",
             f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}",
             "--window-size=1024,768", "--virtual-time-budget=15000",
             f"http://127.0.0.1:{port}/"],
            capture_output=True, timeout=180, check=False,
            env={**os.environ, "HOME": str(tmp_path)})
        assert shot.exists(), "chromium wrote no screenshot"
    finally:
        viewer.terminate()
        viewer.wait(timeout=30)
        log.close()
    from PIL import Image

    image = np.asarray(Image.open(shot).convert("RGB"), dtype=np.float64)
    assert image.shape == (768, 1024, 3)
    # The 3-D canvas: below the software-WebGL notice, left of the GUI panel, above the axes.
    canvas = image[200:700, 60:640]
    assert canvas.std() > 10, "the 3-D canvas is blank"
    # The body (blue, BODY_COLORS[0]) is drawn: the procedural bathroom has no blue.
    bluish = (canvas[..., 2] > canvas[..., 0] + 50) & (canvas[..., 2] > 150)
    assert bluish.sum() > 200, "no body in the canvas"
