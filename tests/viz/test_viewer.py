"""The viewer: its timeline and panels in-process, and the real page in headless Chromium."""

from __future__ import annotations

import base64
import contextlib
import io
import itertools
import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import pytest

from humanise.motion import save_motions
from humanise.scene import procedural
from humanise.viz import panels
from humanise.viz.browse import DatasetBrowser
from humanise.viz.opening import VIEW_POINTS
from humanise.viz.panels import default_panels
from humanise.viz.viewer import Highlight, ViewerApp, make_server, url
from tests.conftest import REALDATA
from tests.viz.conftest import walking_motion
from tests.viz.layouts import with_ceiling
from tests.viz.tab_client import TabClient
from tests.viz.test_browse import SAMPLES, MemoryDataset, make_record

LIVING_ROOM = REALDATA / "living_room" / "living_room.glb"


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
    cloud, shown = scene_panel.clouds["shown"], scene_panel.indices["shown"]
    assert np.array_equal(cloud.colors, small_scene.colors[shown])
    scene_panel.color_mode.value = panels.CLASS_COLORS
    assert not np.array_equal(cloud.colors, small_scene.colors[shown])
    floor = small_scene.semantic_ids[shown] == 2
    assert floor.any() and (cloud.colors[floor] == (152, 223, 138)).all()
    highlight = next(p for p in app.panels if isinstance(p, panels.HighlightPanel))
    labels = [h.text for h in highlight.handles if hasattr(h, "text")]
    assert labels == [f"target: toilet ({target.id})", f"anchor: cabinet ({anchor.id})"]
    boxes = [h for h in highlight.handles if hasattr(h, "dimensions") and h.opacity is None]
    assert boxes[0].position == pytest.approx(target.center)
    assert boxes[0].dimensions == pytest.approx(np.maximum(target.size, 0.01))
    highlight.enabled.value = False
    assert highlight.handles == []


def test_the_scene_opens_on_the_body_with_the_ceiling_and_near_side_hidden(make_app, walk):
    """The procedural room with a ceiling added: a display subset is sent, the ceiling and the
    near side start hidden (a toggle shows them), and the camera looks at the body."""
    scene = with_ceiling(procedural(1))
    app = make_app()
    app.set_scene(scene)
    app.set_motions([("walk", walk)])
    app.build()
    panel = next(p for p in app.panels if isinstance(p, panels.ScenePanel))
    shown, hidden = panel.indices["shown"], panel.indices["hidden"]
    assert len(shown) + len(hidden) == VIEW_POINTS < scene.num_points
    assert not set(shown) & set(hidden)
    ceiling = scene.points[:, 2] > scene.points[:, 2].max() - 0.01
    assert ceiling[hidden].any() and not ceiling[shown].any()
    assert panel.clouds["shown"].visible and not panel.clouds["hidden"].visible
    panel.show_hidden.value = True
    assert panel.clouds["hidden"].visible
    assert "points (80000 shown)" in panel.info.content
    camera = app.server.initial_camera
    body = np.asarray(timeline(app).meshes[0].vertices)
    assert np.linalg.norm(np.asarray(camera.look_at)[:2] - body.mean(0)[:2]) < 1.0
    assert camera.position[2] > body[:, 2].max()  # looking down on it
    panel.all_points.value = True
    assert len(panel.indices["shown"]) + len(panel.indices["hidden"]) == scene.num_points


def test_the_scene_says_loading_until_its_points_are_sent(make_app, small_scene, monkeypatch):
    app = make_app()
    panel = next(p for p in app.panels if isinstance(p, panels.ScenePanel))
    said = []
    add = app.server.scene.add_point_cloud

    def add_and_note(*args, **kwargs):
        said.append(panel.info.content)
        return add(*args, **kwargs)

    monkeypatch.setattr(app.server.scene, "add_point_cloud", add_and_note)
    app.set_scene(small_scene)
    app.build()
    assert said and set(said) == {panels.LOADING}
    assert panel.info.content.endswith(f"{len(small_scene.objects)} objects")


def test_dataset_panel_browses_samples(make_app, small_scene, anny_model):
    motions = {a: walking_motion(anny_model, frames=n)
               for a, n in (("walk", 20), ("sit", 25), ("lie_down", 30))}
    records = [make_record(i, s, a, small_scene, motions[a]) for i, s, a in SAMPLES]
    dataset = MemoryDataset(records, {"room0": small_scene})
    app = make_app(default_panels(DatasetBrowser(dataset)))
    app.build()
    data_panel = next(p for p in app.panels if isinstance(p, panels.DatasetPanel))
    assert app.tracks[0].name == "s0" and "walk to the" in app.caption
    assert app.highlight.target_id == records[0].target_object_id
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

    from humanise.cli.view import build_app

    records = [make_record(i, s, a, small_scene, walk) for i, s, a in SAMPLES]
    opened = []

    def open_dataset(folder):
        opened.append(folder)
        return MemoryDataset(records, {"room0": small_scene})

    import humanise.data

    monkeypatch.setattr(humanise.data, "open_dataset", open_dataset)
    args = argparse.Namespace(scene=None, motion=[], data=tmp_path, sample="s4",
                              host="127.0.0.1", port=free_port(), mesh="proxy")
    viewer = build_app(args)
    try:
        assert opened == [tmp_path]
        assert url(viewer.server).startswith("http://127.0.0.1:")
        with TabClient(viewer.server.get_port()):
            (app,) = viewer.wait_for_tabs(1).values()
            assert app.scene is small_scene and [t.name for t in app.tracks] == ["s4"]
            assert "sit to the" in app.caption
            assert app.highlight.anchor_ids == tuple(records[4].anchor_object_ids)
    finally:
        viewer.stop()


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


class DevTools:
    """Calls of the Chrome DevTools protocol over one page's websocket."""

    def __init__(self, socket) -> None:
        self.socket = socket
        self.ids = itertools.count(1)

    def __call__(self, method: str, **params):
        call_id = next(self.ids)
        self.socket.send(json.dumps({"id": call_id, "method": method, "params": params}))
        while True:  # events come in between
            reply = json.loads(self.socket.recv())
            if reply.get("id") == call_id:
                assert "error" not in reply, reply
                return reply["result"]

    def text(self) -> str:
        result = self("Runtime.evaluate", expression="document.body ? document.body.innerText : ''")
        return str(result["result"].get("value", ""))

    def evaluate(self, expression: str):
        result = self("Runtime.evaluate", expression=expression, returnByValue=True)
        assert "exceptionDetails" not in result, result
        return result["result"].get("value")

    def type_into(self, label: str, text: str) -> None:
        """Focus the GUI's text input labelled ``label`` and type ``text`` as keyboard
        input (``Input.insertText``: the events a user's typing fires)."""
        focused = self.evaluate(f"""(() => {{
            const label = [...document.querySelectorAll('label')]
                .find(l => l.textContent.trim() === {json.dumps(label)});
            let box = label;
            while (box && !box.querySelector('input')) box = box.parentElement;
            const input = box && box.querySelector('input');
            if (!input) return false;
            input.focus();
            return document.activeElement === input;
        }})()""")
        assert focused, f"no text input labelled {label!r}"
        self("Input.insertText", text=text)

    def click_text(self, text: str) -> None:
        """A left mouse click in the middle of the innermost element that says ``text``
        (a folder's title, say)."""
        self._click(f"""(() => {{
            const all = [...document.querySelectorAll('body *')]
                .filter(e => e.textContent.trim() === {json.dumps(text)});
            return all.find(e => ![...e.children].some(c => all.includes(c)));
        }})()""", f"nothing says {text!r}")

    def click_button(self, label: str) -> None:
        """A left mouse click in the middle of the button that says ``label``."""
        self._click(f"""[...document.querySelectorAll('button')]
            .find(b => b.textContent.trim() === {json.dumps(label)})""", f"no button {label!r}")

    def _click(self, element: str, missing: str) -> None:
        """A left mouse click in the middle of the element the JavaScript ``element``
        finds (scrolled into view first)."""
        where = self.evaluate(f"""(() => {{
            const found = {element};
            if (!found) return null;
            found.scrollIntoView({{block: 'center'}});
            const r = found.getBoundingClientRect();
            return [r.x + r.width / 2, r.y + r.height / 2];
        }})()""")
        assert where, missing
        for kind in ("mousePressed", "mouseReleased"):
            self("Input.dispatchMouseEvent", type=kind, x=where[0], y=where[1],
                 button="left", clickCount=1)


def find_chromium() -> str:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("chromium is not installed (make install-test installs it with apt-get)")
    return chromium


@contextlib.contextmanager
def open_page(chromium: str, profile: Path) -> Iterator[DevTools]:
    """Headless Chromium with one 1024x768 page, driven over the DevTools protocol."""
    from websockets.sync.client import connect

    browser = subprocess.Popen(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu",
         "--disable-background-networking", "--hide-scrollbars", f"--user-data-dir={profile}",
         "--window-size=1024,768", "--remote-debugging-port=0", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env={**os.environ, "HOME": str(profile.parent)})
    try:
        port_file = profile / "DevToolsActivePort"
        deadline = time.monotonic() + 60
        while not port_file.exists() or not port_file.read_text().strip():
            assert time.monotonic() < deadline and browser.poll() is None, "chromium did not start"
            time.sleep(0.2)
        port = int(port_file.read_text().split()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as reply:
            page = next(p for p in json.load(reply) if p["type"] == "page")
        with connect(page["webSocketDebuggerUrl"], max_size=None) as socket:
            call = DevTools(socket)
            call("Emulation.setDeviceMetricsOverride", width=1024, height=768,
                 deviceScaleFactor=1, mobile=False)
            yield call
    finally:
        browser.terminate()
        browser.wait(timeout=30)


def wait_for_text(call: DevTools, ready: Sequence[str], timeout: float = 180) -> str:
    """The page's text once it holds every string of ``ready`` (real time)."""
    deadline = time.monotonic() + timeout
    while not all(word in (text := call.text()) for word in ready):
        assert time.monotonic() < deadline, f"the page never showed {ready}: {text!r}"
        time.sleep(0.5)
    return text


def capture(call: DevTools) -> bytes:
    """A PNG of the page after the canvas has faded in and drawn two more frames."""
    time.sleep(2.0)  # the canvas fades in
    call("Runtime.evaluate", awaitPromise=True, expression=(
        "new Promise(done => requestAnimationFrame(() => requestAnimationFrame(done)))"))
    return base64.b64decode(call("Page.captureScreenshot", format="png")["data"])


def _browse(chromium: str, url: str, profile: Path, ready: tuple[str, ...]) -> bytes:
    """A 1024x768 PNG of ``url`` in headless Chromium, taken once the page's text holds
    every string of ``ready`` and it has drawn two more frames. Real time, not virtual: the
    software-WebGL frames take seconds on a busy machine."""
    with open_page(chromium, profile) as call:
        call("Page.navigate", url=url)
        wait_for_text(call, ready)
        return capture(call)


@contextlib.contextmanager
def viewer_process(tmp_path: Path, *args: str) -> Iterator[int]:
    """``humanise view ARGS`` on a free port of 127.0.0.1 (which it yields), once it says it
    listens there, and only there."""
    port = free_port()
    log_path = tmp_path / "view.log"
    with open(log_path, "w") as log:
        viewer = subprocess.Popen(
            [sys.executable, "-m", "humanise.cli.main", "view", *args, "--port", str(port)],
            stdout=log, stderr=subprocess.STDOUT)
        try:
            ready = f"viewer at http://127.0.0.1:{port}"
            deadline = time.monotonic() + 120
            while (time.monotonic() < deadline and viewer.poll() is None
                   and ready not in log_path.read_text()):
                time.sleep(0.5)
            assert ready in log_path.read_text(), log_path.read_text()
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10) as response:
                assert response.status == 200 and "<html" in response.read().decode().lower()
            assert _listening_addresses(port) == {"127.0.0.1"}
            yield port
        finally:
            viewer.terminate()
            viewer.wait(timeout=30)


def as_image(png: bytes) -> np.ndarray:
    """``[768, 1024, 3]`` float RGB of a screenshot."""
    from PIL import Image

    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.float64)
    assert image.shape == (768, 1024, 3)
    return image


def screenshot(tmp_path: Path, scene: str, motion: Path) -> np.ndarray:
    """``humanise view --scene scene --motion motion`` on a free port of 127.0.0.1, as
    headless Chromium shows it once the scene and the body are there: ``[768, 1024, 3]``
    float RGB."""
    chromium = find_chromium()
    with viewer_process(tmp_path, "--scene", scene, "--motion", str(motion),
                        "--mesh", "proxy") as port:
        # The scene's summary replaces "Loading scene…" once its points are sent; the
        # timeline's status follows the body.
        shot = _browse(chromium, f"http://127.0.0.1:{port}/", tmp_path / "profile",
                       ready=("shown)", "frame 1 /"))
    return as_image(shot)


def canvas(image: np.ndarray) -> np.ndarray:
    """The 3-D canvas: below the software-WebGL notice, left of the GUI panel, above the
    axes."""
    return image[200:700, 60:640]


def bluish(region: np.ndarray) -> int:
    """Pixels of the body's blue (BODY_COLORS[0])."""
    return int(((region[..., 2] > region[..., 0] + 50) & (region[..., 2] > 150)).sum())


def test_the_page_renders_in_headless_chromium(tmp_path, anny_model):
    save_motions([walking_motion(anny_model)], tmp_path / "walk.npz")
    shown = canvas(screenshot(tmp_path, "procedural:0", tmp_path / "walk.npz"))
    assert shown.std() > 10, "the 3-D canvas is blank"
    # The procedural bathroom has no blue.
    assert bluish(shown) > 200, "no body in the canvas"


def test_the_real_living_room_opens_on_the_room_and_the_body(tmp_path, anny_model):
    """Its walls and ceiling are one object: the page must not open on the ceiling (the
    shell's light blue-grey) but on the grey floor and furniture, with the body."""
    if not LIVING_ROOM.exists():
        pytest.skip(f"{LIVING_ROOM} not found: the real living room (shared/realdata) is not "
                    "here")
    from humanise.scene import load
    from tests.viz.placed import place

    save_motions([place(load(LIVING_ROOM), "sit", anny_model)], tmp_path / "sit.npz")
    shown = canvas(screenshot(tmp_path, str(LIVING_ROOM), tmp_path / "sit.npz"))
    colours = len(np.unique((shown // 16).reshape(-1, 3), axis=0))
    assert shown.std() > 20 and colours > 30, "the canvas is one flat colour"
    shell = np.linalg.norm(shown - (208.0, 208.0, 226.0), axis=-1) < 25  # the ceiling's
    assert shell.mean() < 0.3, "the canvas shows the ceiling"
    grey = (np.ptp(shown, axis=-1) < 12) & (shown.mean(-1) > 85) & (shown.mean(-1) < 145)
    assert grey.mean() > 0.2, "no floor or furniture in the canvas"  # both are grey there
    assert bluish(shown) > 200, "no body in the canvas"
