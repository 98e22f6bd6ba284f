"""The viewer's export box: the files it makes, its refusals, and a real download in
headless Chromium."""

from __future__ import annotations

import time

import pytest

from humanise.viz.export_panel import ExportPanel
from humanise.viz.panels import default_panels
from humanise.viz.viewer import ViewerApp, make_server, url
from tests.export.gltf_reader import read_glb
from tests.viz.test_viewer import (
    find_chromium,
    free_port,
    open_page,
    wait_for_text,
)


def _panel(app) -> ExportPanel:
    return next(p for p in app.panels if isinstance(p, ExportPanel))


def test_the_shown_motion_downloads_as_glb_and_bvh(make_app, small_scene, walk):
    app = make_app().build()
    app.set_scene(small_scene)
    app.set_motions([("walk one", walk)])
    panel = _panel(app)
    assert panel.motion.options == ("walk one",) and panel.motion.value == "walk one"
    name, content = panel.file("walk one", "GLB with the scene")
    assert name == "walk_one.glb" and content[:4] == b"glTF"
    name, content = panel.file("walk one", "BVH")
    assert name == "walk_one.bvh" and content.startswith(b"HIERARCHY")
    assert f"Frames: {walk.num_frames}".encode() in content


def test_smplx_of_an_anny_motion_and_no_motion_are_refused_in_the_status(make_app, walk):
    app = make_app().build()
    panel = _panel(app)
    panel.button.value = True  # a click with nothing shown
    assert "no motion is shown" in panel.status.content
    app.set_motions([("walk", walk)])
    panel.format.value = "SMPL-X (AMASS npz)"
    panel.button.value = True
    assert "smplx body backend" in panel.status.content


def test_download_in_the_browser(tmp_path, anny_model, small_scene, walk):
    """A viewer in headless Chromium: a click on Download saves the GLB of the shown motion
    in the browser's download folder."""
    chromium = find_chromium()
    downloads = tmp_path / "downloads"
    downloads.mkdir()
    panel_list = [p for p in default_panels() if not isinstance(p, ExportPanel)]
    app = ViewerApp(make_server("127.0.0.1", free_port()), [*panel_list, ExportPanel(True)],
                    lod="proxy", model_loader=lambda backend: anny_model).build()
    try:
        app.set_scene(small_scene)
        app.set_motions([("walk", walk)])
        with open_page(chromium, tmp_path / "profile") as page:
            page("Browser.setDownloadBehavior", behavior="allow", downloadPath=str(downloads))
            page("Page.navigate", url=url(app.server))
            wait_for_text(page, ("Export", "Download"))
            page.click_button("Download")
            deadline = time.monotonic() + 120
            while not list(downloads.glob("*.glb")) and time.monotonic() < deadline:
                time.sleep(0.5)
            (saved,) = downloads.glob("*.glb")
    finally:
        app.stop()
    document, _ = read_glb(saved)
    assert document["asset"]["generator"] == "humanise export"
    assert len(document["animations"][0]["channels"]) > 22


@pytest.fixture
def make_app(anny_model):
    apps = []

    def make():
        app = ViewerApp(make_server("127.0.0.1", free_port()), default_panels(), lod="proxy",
                        model_loader=lambda backend: anny_model)
        apps.append(app)
        return app

    yield make
    for app in apps:
        app.stop()
