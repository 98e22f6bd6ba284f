"""The interactive viewer: a viser server that shows scenes and motions in the browser.

``ViewerApp`` holds the server and the state the panels share: the scene, the motions shown
(``Track``), the current frame and whether it plays, the objects to highlight, per-point
weights to colour the scene by (e.g. a model's attention) and a caption. Panels
(``humanise.viz.panels``, ``humanise.viz.generate_panel``) are small objects with a
``build(app)`` method that adds their GUI controls and scene nodes and subscribes to the
app's signals (``scene_changed``, ``motions_changed``, ``frame_changed``, ``playing_changed``,
``highlight_changed``, ``point_weights_changed``, ``caption_changed``). A new panel is one
more object passed to ``ViewerApp(..., panels=[...])`` or ``app.add_panel``; it changes what
is shown through ``set_scene``, ``set_motions``, ``set_playing``, ``set_highlight``,
``set_point_weights`` and ``set_caption`` (safe to call from any thread).

An app draws either into one browser tab (``client=``: ``humanise.viz.tabs`` gives every tab
an app of its own, as ``humanise view`` does) or, without a client, into every tab at once
(one shared view, e.g. for a script). The server binds to 127.0.0.1 unless told otherwise.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import logging
import threading
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from jaxtyping import Float, Int

from humanise.body.types import BodyModel, LevelOfDetail
from humanise.motion.types import Motion
from humanise.scene.types import Scene
from humanise.viz import colors as palette
from humanise.viz.sources import TimelineStep, step_at

if TYPE_CHECKING:
    import viser

log = logging.getLogger(__name__)

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080


class Panel(Protocol):
    """A part of the viewer's GUI: ``build`` adds its controls (under ``app.gui``) and scene
    nodes (under ``app.nodes``) and connects to the app's signals."""

    def build(self, app: ViewerApp) -> None: ...


class Signal:
    """A list of callbacks, called in order by ``emit``."""

    def __init__(self) -> None:
        self._slots: list[Callable[[], None]] = []

    def connect(self, slot: Callable[[], None]) -> Callable[[], None]:
        self._slots.append(slot)
        return slot

    def emit(self) -> None:
        for slot in list(self._slots):
            slot()


@dataclasses.dataclass
class Track:
    """One motion as the viewer shows it.

    Attributes:
        name: shown in the GUI (file stem, ``file[k]`` for sample k, or a sample id).
        motion: the clip, in the scene's frame.
        vertices: ``[T, V, 3]`` float32 posed mesh vertices of every frame.
        faces: ``[F, 3]`` faces of that mesh.
        color: RGB of the body.
    """

    name: str
    motion: Motion
    vertices: Float[np.ndarray, "T V 3"]
    faces: Int[np.ndarray, "F 3"]
    color: tuple[int, int, int]

    @property
    def num_frames(self) -> int:
        return int(self.vertices.shape[0])


@dataclasses.dataclass(frozen=True)
class Highlight:
    """What to mark in the scene: the target object of a sentence, its anchors and a
    predicted target centre.

    Attributes:
        target_id: the target object's id.
        anchor_ids: the anchor objects' ids.
        relation: the sentence's spatial relation.
        centre: a point (scene frame) marked with a sphere, e.g. a model's predicted target
            centre.
    """

    target_id: int | None = None
    anchor_ids: tuple[int, ...] = ()
    relation: str | None = None
    centre: tuple[float, float, float] | None = None


class ViewerApp:
    """The viewer: a viser server, the shared state and the panels that show it.

    Args:
        server: the viser server (``make_server`` binds one to 127.0.0.1).
        panels: the panels, built in order by ``build``.
        lod: body mesh shown: ``full`` or ``proxy``.
        model_loader: body model of a backend name (default ``humanise.body.load``).
        client: the browser tab this app draws into; None: every tab.
    """

    def __init__(self, server: viser.ViserServer, panels: Sequence[Panel] = (),
                 lod: LevelOfDetail = "full",
                 model_loader: Callable[[str], BodyModel] | None = None,
                 client: viser.ClientHandle | None = None) -> None:
        self.server = server
        self.client = client
        self.lod = lod
        self.panels: list[Panel] = list(panels)
        self._model_loader = model_loader
        self._built = False
        self.lock = threading.RLock()
        self.scene: Scene | None = None
        self.tracks: list[Track] = []
        self.steps: tuple[TimelineStep, ...] = ()
        self.frame = 0
        self.playing = False
        self.highlight = Highlight()
        self.point_weights: Float[np.ndarray, " N"] | None = None
        self.caption = ""
        self.scene_changed = Signal()
        self.motions_changed = Signal()
        self.frame_changed = Signal()
        self.playing_changed = Signal()
        self.highlight_changed = Signal()
        self.point_weights_changed = Signal()
        self.caption_changed = Signal()
        self.stopping = threading.Event()
        self._ready = threading.Event()

    @property
    def gui(self) -> Any:
        """The GUI the panels add controls to: the tab's, or every tab's."""
        return (self.client or self.server).gui

    @property
    def nodes(self) -> Any:
        """The 3D scene graph the panels draw into: the tab's, or every tab's."""
        return (self.client or self.server).scene

    @property
    def closed(self) -> bool:
        """Whether the app was closed (its tab went away, or the viewer stopped)."""
        return self.stopping.is_set()

    def set_camera(self, look_at: tuple[float, float, float],
                   position: tuple[float, float, float]) -> None:
        """Point the tab's camera (or every tab's initial one) at ``look_at``."""
        if self.client is None:
            camera = self.server.initial_camera
            camera.look_at = look_at
            camera.position = position
            return
        # a tab's camera moves its look-at point along with its position: position first
        self.client.camera.position = position
        self.client.camera.look_at = look_at

    def clients(self) -> list[viser.ClientHandle]:
        """The browser tabs this app shows in."""
        if self.client is not None:
            return [self.client]
        return list(self.server.get_clients().values())

    def build(self) -> ViewerApp:
        """Build every panel (once), then show the current state."""
        if not self._built:
            self._built = True
            for panel in self.panels:
                panel.build(self)
            self.scene_changed.emit()
            self.motions_changed.emit()
            self.playing_changed.emit()
            self.highlight_changed.emit()
            self.caption_changed.emit()
            self._ready.set()
        return self

    @property
    def built(self) -> bool:
        """Whether ``build`` has run to its end (every panel built, the state shown)."""
        return self._ready.is_set()

    def add_panel(self, panel: Panel) -> Panel:
        self.panels.append(panel)
        if self._built:
            panel.build(self)
        return panel

    # -- state --------------------------------------------------------------------------

    def model(self, backend: str) -> BodyModel:
        if self._model_loader is not None:
            return self._model_loader(backend)
        from humanise import body

        return body.load(backend)

    def set_scene(self, scene: Scene | None) -> None:
        """Show ``scene`` (its point weights, which belonged to the old one, are dropped)."""
        with self.lock:
            changed = scene is not self.scene
            self.scene = scene
            if changed:
                self.point_weights = None
        if self._built:
            self.scene_changed.emit()

    def set_motions(self, motions: Sequence[tuple[str, Motion]],
                    steps: Sequence[TimelineStep] = ()) -> None:
        """Show these motions (name, clip) together, posed through their body model; clips
        at another frame rate than the first are resampled to it. ``steps``: the steps of
        a multi-step motion, marked on the timeline."""
        from humanise.motion.measures import pose
        from humanise.motion.resample import resample

        tracks = []
        fps = motions[0][1].fps if motions else None
        for k, (name, motion) in enumerate(motions):
            if fps is not None and abs(motion.fps - fps) > 1e-9:
                motion = resample(motion, fps)
            model = self.model(motion.body_backend)
            vertices = pose(motion, model, self.lod).vertices.astype(np.float32)
            faces = model.proxy_faces if self.lod == "proxy" else model.faces
            tracks.append(Track(name, motion, vertices, np.asarray(faces, dtype=np.int64),
                                palette.body_color(k)))
        with self.lock:
            self.tracks = tracks
            self.steps = tuple(steps)
            self.frame = 0
        if self._built:
            self.motions_changed.emit()
            self.frame_changed.emit()

    def step_at(self, frame: int) -> tuple[int, TimelineStep] | None:
        """The (index, step) a frame belongs to (``sources.step_at``)."""
        return step_at(self.steps, frame)

    @property
    def num_frames(self) -> int:
        """Frames of the longest track (0 without motions)."""
        return max((t.num_frames for t in self.tracks), default=0)

    @property
    def fps(self) -> float:
        return self.tracks[0].motion.fps if self.tracks else 30.0

    def set_frame(self, frame: int) -> None:
        """Show frame ``frame`` (clamped to the clip); shorter tracks hold their last pose."""
        with self.lock:
            frame = int(np.clip(frame, 0, max(self.num_frames - 1, 0)))
            if frame == self.frame:
                return
            self.frame = frame
        self.frame_changed.emit()

    def step(self, frames: int = 1) -> int:
        """Advance by ``frames`` (wrapping round at the end); returns the new frame."""
        with self.lock:
            total = self.num_frames
            if total == 0:
                return 0
            target = (self.frame + frames) % total
        self.set_frame(target)
        return self.frame

    def set_playing(self, playing: bool) -> None:
        """Play (advance the frame in real time) or pause."""
        with self.lock:
            if playing == self.playing:
                return
            self.playing = playing
        if self._built:
            self.playing_changed.emit()

    def set_point_weights(self, weights: Float[np.ndarray, " N"] | None) -> None:
        """Colour the scene's points by ``weights`` (one per point, rescaled to [0, 1] and
        mapped through viridis, as ``humanise render --attention`` does), or by their own
        colours again with None."""
        if weights is not None:
            weights = np.asarray(weights, dtype=np.float64)
            points = 0 if self.scene is None else self.scene.num_points
            if weights.shape != (points,):
                raise ValueError(f"{weights.shape} weights for a scene of {points} points")
        with self.lock:
            self.point_weights = weights
        if self._built:
            self.point_weights_changed.emit()

    def set_highlight(self, highlight: Highlight) -> None:
        with self.lock:
            self.highlight = highlight
        if self._built:
            self.highlight_changed.emit()

    def set_caption(self, text: str) -> None:
        with self.lock:
            self.caption = text
        if self._built:
            self.caption_changed.emit()

    def close(self) -> None:
        """Stop the app's playback threads; the server goes on (other tabs)."""
        self.stopping.set()

    def stop(self) -> None:
        """Stop playback threads and, for an app of every tab, the server."""
        self.close()
        if self.client is None:
            self.server.stop()


def make_server(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                label: str = "humanise") -> viser.ViserServer:
    """A viser server on ``host:port`` (the next free port if that one is taken; ``url``
    tells which)."""
    from humanise.extras import require

    require("viewer", "the viewer")
    import viser

    with contextlib.redirect_stdout(io.StringIO()):  # viser prints a banner; we log the URL
        server = viser.ViserServer(host=host, port=port, label=label, verbose=False)
    server.scene.set_up_direction("+z")
    # The share button would tunnel the viewer through viser's public relay: off here.
    server.gui.configure_theme(show_share_button=False)
    return server


def url(server: viser.ViserServer) -> str:
    return f"http://{server.get_host()}:{server.get_port()}"
