"""Every browser tab its own viewer: ``humanise view`` as several people (or tabs) use it.

``TabbedViewer(server, make_app)`` calls ``make_app(client)`` for each tab that connects and
builds the ``ViewerApp`` it returns (one drawing into that tab alone: ``ViewerApp(...,
client=client)``); when the tab closes, its app closes (its playback stops, a generation it
asked for is dropped when it ends). So each tab has its own scene view, timeline, dataset
position and Generate box, and what one tab generates shows in that tab only. The model is
shared: ``humanise.viz.generate_panel.TakingTurns`` runs the tabs' generations one at a time.

A tab whose app fails to build is logged and left empty; the server and the other tabs go on.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

from humanise.viz.viewer import ViewerApp

if TYPE_CHECKING:
    import viser

log = logging.getLogger(__name__)


class TabbedViewer:
    """One ``ViewerApp`` per connected browser tab (see the module doc)."""

    def __init__(self, server: viser.ViserServer,
                 make_app: Callable[[viser.ClientHandle], ViewerApp]) -> None:
        self.server = server
        self._make_app = make_app
        self._apps: dict[int, ViewerApp] = {}
        self._changed = threading.Condition()
        server.on_client_connect(self._opened)
        server.on_client_disconnect(self._closed)

    @property
    def tabs(self) -> dict[int, ViewerApp]:
        """The open tabs' apps by viser client id (a copy)."""
        with self._changed:
            return dict(self._apps)

    def wait_for_tabs(self, count: int, timeout: float = 30.0) -> dict[int, ViewerApp]:
        """Wait until ``count`` tabs are open and built; their apps. ``TimeoutError``
        otherwise."""
        deadline = time.monotonic() + timeout
        with self._changed:
            while not (len(self._apps) >= count
                       and all(app.built for app in self._apps.values())):
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"{len(self._apps)} of {count} tabs open")
                self._changed.wait(left)
            return dict(self._apps)

    def _opened(self, client: viser.ClientHandle) -> None:
        try:
            app = self._make_app(client)
            with self._changed:
                self._apps[client.client_id] = app
            app.build()
        except Exception:  # one tab's failure must not take the viewer down
            log.exception("the viewer could not open tab %d", client.client_id)
        finally:
            with self._changed:
                self._changed.notify_all()

    def _closed(self, client: viser.ClientHandle) -> None:
        with self._changed:
            app = self._apps.pop(client.client_id, None)
            self._changed.notify_all()
        if app is not None:
            app.close()

    def stop(self) -> None:
        """Close every tab's app and stop the server."""
        with self._changed:
            apps = list(self._apps.values())
            self._apps.clear()
        for app in apps:
            app.close()
        self.server.stop()
