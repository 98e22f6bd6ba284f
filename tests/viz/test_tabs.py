"""The viewer with several browser tabs (``humanise.viz.tabs``): each tab its own app and
Generate box, their generations taking turns on one model, a tab closed mid-generation.
The tabs are websocket clients on loopback (``tests.viz.tab_client``); the model is the
tiny trained run."""

from __future__ import annotations

import logging
import threading
import time
import urllib.request
import warnings

import pytest

from humanise.viz.generate_panel import WAITING, GeneratePanel, TakingTurns
from humanise.viz.panels import default_panels
from humanise.viz.tabs import TabbedViewer
from humanise.viz.viewer import ViewerApp, make_server
from tests.viz.tab_client import TabClient
from tests.viz.test_viewer import free_port

FIRST, SECOND = "lie down on the bed", "walk to the armchair"  # neither is the hint


class Gated:
    """The real generator, started only once ``go`` is set; counts its generations."""

    def __init__(self, generator) -> None:
        self.generator, self.go, self.calls = generator, threading.Event(), 0

    def generate(self, scene, text, **options):
        assert self.go.wait(60), "the test never let the generation go"
        self.calls += 1
        return self.generator.generate(scene, text, **options)


@pytest.fixture
def tabbed(anny_model):
    viewers: list[TabbedViewer] = []

    def make(generator, scene) -> TabbedViewer:
        shared = TakingTurns(generator)

        def make_app(client) -> ViewerApp:  # as humanise view makes them
            app = ViewerApp(viewer.server, default_panels(generator=shared, refine=False),
                            lod="proxy", model_loader=lambda backend: anny_model,
                            client=client)
            app.set_scene(scene)
            return app

        viewer = TabbedViewer(make_server("127.0.0.1", free_port()), make_app)
        viewers.append(viewer)
        return viewer

    yield make
    for viewer in viewers:
        viewer.stop()


def open_tab(viewer: TabbedViewer) -> tuple[TabClient, ViewerApp, GeneratePanel]:
    """A new tab and, once built, its app and Generate panel."""
    before = set(viewer.tabs)
    tab = TabClient(viewer.server.get_port())
    (new,) = set(viewer.wait_for_tabs(len(before) + 1)) - before
    app = viewer.tabs[new]
    return tab, app, next(p for p in app.panels if isinstance(p, GeneratePanel))


def wait_until(condition, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def test_two_tabs_generating_at_once_each_show_their_own(tabbed, generator, room):
    viewer = tabbed(generator, room)
    (tab_a, app_a, panel_a), (tab_b, app_b, panel_b) = open_tab(viewer), open_tab(viewer)
    with tab_a, tab_b:
        assert app_a is not app_b and panel_a is not panel_b
        panel_a.text.value, panel_a.k.value, panel_a.frames.value = FIRST, 2, 30
        panel_b.text.value, panel_b.k.value, panel_b.frames.value = SECOND, 3, 30
        assert panel_a.request() is not None and panel_b.request() is not None
        assert panel_a.wait(120) and panel_b.wait(120)
        for app, panel, text, k in ((app_a, panel_a, FIRST, 2), (app_b, panel_b, SECOND, 3)):
            assert panel.shown is not None and panel.shown.generation.text == text
            assert len(app.tracks) == k and "⚠" not in panel.status.content
            assert text in app.caption
        assert SECOND not in app_a.caption and FIRST not in app_b.caption
        # what reached each browser tab: its own sentence and caption, not the other's
        wait_until(lambda: tab_a.saw(f"{FIRST}**") and tab_b.saw(f"{SECOND}**"))
        assert not tab_a.saw(SECOND) and not tab_b.saw(FIRST)


def test_a_tab_closed_mid_generation_and_a_second_request(tabbed, generator, room, caplog):
    gated = Gated(generator)
    viewer = tabbed(gated, room)
    tab_a, app_a, panel_a = open_tab(viewer)
    tab_b, app_b, panel_b = open_tab(viewer)
    with tab_a, caplog.at_level(logging.INFO), warnings.catch_warnings(record=True) as warned:
        warnings.simplefilter("always")  # e.g. viser's: an update queued for a closed tab
        panel_a.text.value, panel_a.frames.value = FIRST, 30
        panel_b.text.value, panel_b.frames.value = SECOND, 30
        assert panel_a.request() is not None  # holds the model, held at the gate
        wait_until(lambda: panel_a.generator.busy)
        assert panel_a.request() is None and "still generating" in panel_a.status.content
        assert panel_b.request() is not None  # another tab: it waits for its turn
        wait_until(lambda: panel_b.status.content == WAITING)
        tab_b.close()  # the tab goes away while its generation waits
        wait_until(lambda: app_b.closed and len(viewer.tabs) == 1)
        gated.go.set()
        assert panel_a.wait(120) and panel_b.wait(120)
        assert gated.calls == 1, "the closed tab's generation ran"
        assert panel_a.shown is not None and panel_a.shown.generation.text == FIRST
        assert len(app_a.tracks) == panel_a.k.value and FIRST in app_a.caption
        assert panel_b.shown is None and app_b.tracks == []
        assert not [r for r in caplog.records if r.levelno >= logging.WARNING]
        assert not [w for w in warned if "closed connection" in str(w.message)]
        # the server still answers: a page, and a new tab that gets a viewer of its own
        with urllib.request.urlopen(f"http://127.0.0.1:{viewer.server.get_port()}/",
                                    timeout=10) as page:
            assert page.status == 200
        tab_c, app_c, panel_c = open_tab(viewer)
        with tab_c:
            assert app_c.built and app_c is not app_a and panel_c.shown is None
            assert not tab_c.saw(FIRST)
