"""The viewer's panels (see ``humanise.viz.viewer``): each adds GUI controls and scene nodes
and follows the app's signals.

- ``ScenePanel``: the point cloud, in its own colours, coloured by class or by the app's
  point weights (a model's attention), opening on a view of the bodies with the ceiling and
  the near side hidden; object boxes.
- ``HighlightPanel``: the target and anchor objects as labelled oriented boxes, and a
  predicted target centre as a sphere.
- ``CaptionPanel``: the sentence of the sample (or any caption a panel sets).
- ``TimelinePanel``: the body meshes, play/pause, frame slider, speed, one or all motions,
  side-by-side spacing and a ghost trail of every n-th pose.
- ``DatasetPanel``: next/previous sample, filters by action and split, go to a sample id.

``humanise.viz.generate_panel.GeneratePanel`` (a sentence in, k generated motions shown)
lives in a module of its own: it needs a trained model.
"""

from __future__ import annotations

import functools
import html
import threading
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from humanise.motion.types import Motion
from humanise.scene.types import Scene, SceneObject
from humanise.viz import colors as palette
from humanise.viz.browse import ALL, DatasetBrowser
from humanise.viz.opening import display_subset, opening_view
from humanise.viz.viewer import Highlight, Panel, ViewerApp

if TYPE_CHECKING:
    from humanise.data.dataset import Record

OWN_COLORS = "own colours"
CLASS_COLORS = "by class"
SHOW_ALL = "all together"
LOADING = "_Loading scene…_"
MAX_GHOSTS = 40  # per motion; the step grows for long clips
CENTRE_RADIUS = 0.08  # m, the sphere at a highlighted centre


def _serialised(method: Callable[..., Any]) -> Callable[..., Any]:
    """Run a panel method under the panel's ``_lock`` (GUI callbacks run in viser's thread
    pool, playback in its own thread)."""

    @functools.wraps(method)
    def locked(self: Any, *args: Any, **kwargs: Any) -> Any:
        with self._lock:
            return method(self, *args, **kwargs)

    return locked


def yaw_wxyz(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by ``yaw`` about +z."""
    return (float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2)))


def _vec3(values: Any) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in values)
    return (x, y, z)


def _box(app: ViewerApp, name: str, obj: SceneObject, color: tuple[int, int, int],
         opacity: float | None = None) -> Any:
    size = np.maximum(np.asarray(obj.size, dtype=np.float64), 0.01)
    return app.nodes.add_box(
        name, color=color, dimensions=_vec3(size), wireframe=opacity is None,
        opacity=opacity, wxyz=yaw_wxyz(float(obj.yaw)),
        position=_vec3(obj.center), cast_shadow=False, receive_shadow=False)


class ScenePanel:
    """The scene's point cloud (own colours or NYU40 class colours; the app's point
    weights through viridis while it has some), point size, and the boxes of every object
    (off by default).

    It opens on ``humanise.viz.opening``'s view: a display-sized subset of the points, the
    ceiling and the near side hidden (a toggle shows them), "Loading scene…" until the
    points are sent; a toggle sends all points instead.
    """

    def __init__(self, point_size: float | None = None) -> None:
        self.point_size = point_size
        self.clouds: dict[str, Any] = {}  # "shown" and "hidden" (the ceiling, the near side)
        self.indices: dict[str, np.ndarray] = {}  # their scene point indices
        self._drawn: tuple[Any, ...] | None = None  # (scene, tracks, all points) shown
        self._boxes: list[Any] = []
        # GUI callbacks (viser's thread pool) and panels that work in threads of their own
        # (generation) both redraw: one at a time.
        self._lock = threading.RLock()

    def build(self, app: ViewerApp) -> None:
        self.app = app
        with app.gui.add_folder("Scene"):
            self.color_mode = app.gui.add_dropdown("Colours", (OWN_COLORS, CLASS_COLORS),
                                                   initial_value=OWN_COLORS)
            self.size_slider = app.gui.add_slider("Point size (cm)", 0.5, 8.0, 0.5,
                                                  initial_value=2.5)
            self.show_hidden = app.gui.add_checkbox("Ceiling and near side",
                                                    initial_value=False)
            self.all_points = app.gui.add_checkbox("All points (slower)", initial_value=False)
            self.show_boxes = app.gui.add_checkbox("Object boxes", initial_value=False)
            self.info = app.gui.add_markdown(LOADING)
        self.color_mode.on_update(lambda _: self._recolor())
        self.size_slider.on_update(lambda _: self._resize())
        self.show_hidden.on_update(lambda _: self._show_hidden())
        self.all_points.on_update(lambda _: self._draw())
        self.show_boxes.on_update(lambda _: self._draw_boxes())
        # The opening view depends on the bodies: redraw when they change.
        app.scene_changed.connect(self._draw)
        app.motions_changed.connect(self._draw)
        app.point_weights_changed.connect(self._recolor)

    def colors(self, scene: Scene) -> np.ndarray:
        """``[N, 3]`` colours of the scene's points: viridis of the app's point weights
        when it has some for this scene, else their own or their class's."""
        weights = self.app.point_weights
        if weights is not None and len(weights) == scene.num_points:
            from humanise.viz.render import scene_colors

            return scene_colors(scene, weights)
        if self.color_mode.value == CLASS_COLORS:
            return palette.class_colors(scene.semantic_ids)
        return np.asarray(scene.colors, dtype=np.uint8)

    @_serialised
    def _draw(self) -> None:
        scene, tracks = self.app.scene, self.app.tracks
        state = (scene, tracks, self.all_points.value)
        if self._drawn is not None and all(a is b for a, b in zip(state, self._drawn,
                                                                  strict=True)):
            return
        new_scene = self._drawn is None or scene is not self._drawn[0]
        self._drawn = state
        for cloud in self.clouds.values():
            cloud.remove()
        self.clouds, self.indices = {}, {}
        self.app.nodes.add_grid("/grid", width=10.0, height=10.0, plane="xy",
                                visible=scene is None or scene.num_points == 0)
        if scene is None or scene.num_points == 0:
            self.info.content = "no scene"
            self._draw_boxes()
            return
        self.info.content = LOADING
        view = opening_view(scene, tracks)
        sent = (np.arange(scene.num_points) if self.all_points.value
                else display_subset(scene.num_points))
        if self.point_size is None:
            from humanise.viz.render import point_spacing

            # A subset's points lie further apart than the scene's.
            spacing = point_spacing(scene) * np.sqrt(scene.num_points / len(sent))
            self.size_slider.value = float(np.clip(round(150 * spacing * 2) / 2, 0.5, 8.0))
        self.indices = {"shown": sent[~view.hidden[sent]], "hidden": sent[view.hidden[sent]]}
        colors = self.colors(scene)
        for name, index in self.indices.items():
            if not len(index):  # e.g. a room without a ceiling, seen from its open side
                continue
            self.clouds[name] = self.app.nodes.add_point_cloud(
                f"/scene/{name}", np.asarray(scene.points[index], dtype=np.float32),
                colors[index], point_size=self.size_slider.value / 100, precision="float32",
                point_shading="flat", visible=name == "shown" or self.show_hidden.value)
        if new_scene:  # new motions in the same room leave the tab's camera where it is
            self.app.set_camera(_vec3(view.look_at), _vec3(view.position))
        # Sent after the points, so the browser shows it once it has them.
        self.info.content = (f"`{html.escape(scene.scene_id)}`: {scene.num_points} points "
                             f"({len(sent)} shown), {len(scene.objects)} objects")
        self._draw_boxes()

    @_serialised
    def _recolor(self) -> None:
        if self.app.scene is not None:
            colors = self.colors(self.app.scene)
            for name, cloud in self.clouds.items():
                cloud.colors = colors[self.indices[name]]

    @_serialised
    def _resize(self) -> None:
        for cloud in self.clouds.values():
            cloud.point_size = self.size_slider.value / 100

    @_serialised
    def _show_hidden(self) -> None:
        if "hidden" in self.clouds:
            self.clouds["hidden"].visible = self.show_hidden.value

    @_serialised
    def _draw_boxes(self) -> None:
        for handle in self._boxes:
            handle.remove()
        self._boxes = []
        scene = self.app.scene
        if scene is None or not self.show_boxes.value:
            return
        for obj in scene.objects:
            if obj.label in ("wall", "floor", "ceiling"):
                continue
            color = tuple(int(c) for c in palette.class_colors(np.array([obj.nyu40]))[0])
            self._boxes.append(_box(self.app, f"/scene/boxes/{obj.id}", obj, color))  # type: ignore[arg-type]


class HighlightPanel:
    """The target object (red) and the anchor objects (orange) of the current sample, as
    oriented boxes with labels above them; the highlight's centre (a predicted target
    centre) as a red sphere labelled "predicted target"."""

    def __init__(self) -> None:
        self.handles: list[Any] = []
        self.marker: Any = None  # the centre's sphere
        self._lock = threading.RLock()

    def build(self, app: ViewerApp) -> None:
        self.app = app
        with app.gui.add_folder("Highlight"):
            self.enabled = app.gui.add_checkbox("Target and anchors", initial_value=True)
        self.enabled.on_update(lambda _: self._draw())
        app.highlight_changed.connect(self._draw)
        app.scene_changed.connect(self._draw)

    @_serialised
    def _draw(self) -> None:
        for handle in self.handles:
            handle.remove()
        self.handles, self.marker = [], None
        scene, highlight = self.app.scene, self.app.highlight
        if scene is None or not self.enabled.value:
            return
        if highlight.centre is not None:
            centre = _vec3(highlight.centre)
            self.marker = self.app.nodes.add_icosphere(
                "/highlight/centre/sphere", radius=CENTRE_RADIUS, color=palette.TARGET_COLOR,
                position=centre, cast_shadow=False, receive_shadow=False)
            self.handles.append(self.marker)
            self.handles.append(self.app.nodes.add_label(
                "/highlight/centre/label", "predicted target",
                position=(centre[0], centre[1], centre[2] + 2 * CENTRE_RADIUS),
                anchor="bottom-center"))
        marks = [(highlight.target_id, "target", palette.TARGET_COLOR)]
        marks += [(i, "anchor", palette.ANCHOR_COLOR) for i in highlight.anchor_ids]
        for object_id, role, color in marks:
            if object_id is None:
                continue
            try:
                obj = scene.object(int(object_id))
            except KeyError:
                continue
            name = f"/highlight/{role}_{obj.id}"
            self.handles.append(_box(self.app, f"{name}/box", obj, color))
            self.handles.append(_box(self.app, f"{name}/fill", obj, color, opacity=0.15))
            top = np.array([obj.center[0], obj.center[1], obj.top_z + 0.1])
            self.handles.append(self.app.nodes.add_label(
                f"{name}/label", f"{role}: {obj.label} ({obj.id})",
                position=_vec3(top), anchor="bottom-center"))


class CaptionPanel:
    """The caption (a sample's sentence and details) as markdown."""

    def build(self, app: ViewerApp) -> None:
        self.app = app
        with app.gui.add_folder("Sentence"):
            self.text = app.gui.add_markdown("")
        app.caption_changed.connect(self._draw)

    def _draw(self) -> None:
        self.text.content = self.app.caption or "_no sentence_"


class TimelinePanel:
    """The bodies of the motions shown, animated.

    Controls: play/pause, frame slider, speed, which motion to show (one or all together),
    side-by-side spacing (each motion shifted along x by its index times the spacing), and a
    ghost trail of every n-th pose; a multi-step motion's steps are listed under them and
    the status line names the step of the frame shown. Playback runs in a background
    thread that stops with the app.
    """

    def __init__(self) -> None:
        self.meshes: list[Any] = []
        self.ghosts: list[Any] = []
        self._thread: threading.Thread | None = None
        # GUI callbacks (viser's thread pool) and playback both redraw: one at a time.
        self._lock = threading.RLock()

    def build(self, app: ViewerApp) -> None:
        self.app = app
        gui = app.gui
        with gui.add_folder("Motion"):
            self.play_button = gui.add_button("Play")
            self.frame_slider = gui.add_slider("Frame", 0, 1, 1, initial_value=0)
            self.speed = gui.add_slider("Speed", 0.1, 4.0, 0.1, initial_value=1.0)
            self.show = gui.add_dropdown("Show", (SHOW_ALL,), initial_value=SHOW_ALL)
            self.spacing = gui.add_number("Side by side (m)", initial_value=0.0, min=0.0,
                                          max=10.0, step=0.1)
            self.ghost = gui.add_checkbox("Ghost trail", initial_value=False)
            self.ghost_every = gui.add_slider("Ghost every n frames", 1, 60, 1,
                                              initial_value=10)
            self.status = gui.add_markdown("")
            self.steps = gui.add_markdown("", visible=False)
        self.play_button.on_click(lambda _: self.toggle())
        self.frame_slider.on_update(lambda _: app.set_frame(int(self.frame_slider.value)))
        self.show.on_update(lambda _: self._layout())
        self.spacing.on_update(lambda _: self._layout())
        self.ghost.on_update(lambda _: self._draw_ghosts())
        self.ghost_every.on_update(lambda _: self._draw_ghosts())
        app.motions_changed.connect(self._rebuild)
        app.frame_changed.connect(self._update)
        app.playing_changed.connect(self._show_playing)
        self._thread = threading.Thread(target=self._play_loop, name="humanise-viewer-play",
                                        daemon=True)
        self._thread.start()

    # -- playback -----------------------------------------------------------------------

    @property
    def playing(self) -> bool:
        return self.app.playing

    def toggle(self) -> None:
        self.app.set_playing(not self.app.playing)

    def _show_playing(self) -> None:
        self.play_button.label = "Pause" if self.app.playing else "Play"

    def _play_loop(self) -> None:
        carry = 0.0
        last = time.monotonic()
        while not self.app.stopping.wait(1 / 60):
            now = time.monotonic()
            elapsed, last = now - last, now
            if not self.playing or self.app.num_frames == 0:
                carry = 0.0
                continue
            carry += elapsed * self.app.fps * float(self.speed.value)
            whole = int(carry)
            if whole:
                carry -= whole
                self.app.step(whole)

    # -- drawing ------------------------------------------------------------------------

    def _visible(self, k: int) -> bool:
        return self.show.value in (SHOW_ALL, self.app.tracks[k].name)

    def _offset(self, k: int) -> tuple[float, float, float]:
        return (float(k * self.spacing.value), 0.0, 0.0)

    @_serialised
    def _rebuild(self) -> None:
        for handle in self.meshes:
            handle.remove()
        self.meshes = []
        tracks = self.app.tracks
        names = [SHOW_ALL] + [t.name for t in tracks]
        if len(set(names)) != len(names):  # keep the dropdown unambiguous
            for k, track in enumerate(tracks):
                track.name = f"{k}: {track.name}"
            names = [SHOW_ALL] + [t.name for t in tracks]
        self.show.options = names
        total = self.app.num_frames
        self.frame_slider.max = max(total - 1, 1)
        self.frame_slider.value = min(self.app.frame, max(total - 1, 0))
        # a multi-step motion: its steps and their frames under the slider
        self.steps.content = "  \n".join(
            f"{n + 1}. frames {s.first_frame + 1}-{s.last_frame + 1}: {html.escape(s.text)}"
            for n, s in enumerate(self.app.steps))
        self.steps.visible = bool(self.app.steps)
        for k, track in enumerate(tracks):
            t = min(self.app.frame, track.num_frames - 1)
            self.meshes.append(self.app.nodes.add_mesh_simple(
                f"/motions/{k}/body", track.vertices[t], track.faces.astype(np.uint32),
                color=track.color, flat_shading=False, position=self._offset(k),
                visible=self._visible(k)))
        self._draw_ghosts()
        self._update()

    @_serialised
    def _update(self) -> None:
        frame = self.app.frame
        for track, mesh in zip(self.app.tracks, self.meshes, strict=False):
            mesh.vertices = track.vertices[min(frame, track.num_frames - 1)]
        if int(self.frame_slider.value) != frame:
            self.frame_slider.value = frame
        total = self.app.num_frames
        status = (f"frame {frame + 1} / {total}, {frame / self.app.fps:.2f} s"
                  if total else "no motion")
        step = self.app.step_at(frame)
        if step is not None:
            status += (f"; step {step[0] + 1} of {len(self.app.steps)}: "
                       f"{html.escape(step[1].text)}")
        self.status.content = status

    @_serialised
    def _layout(self) -> None:
        for k, mesh in enumerate(self.meshes):
            mesh.position = self._offset(k)
            mesh.visible = self._visible(k)
        self._draw_ghosts()

    @_serialised
    def _draw_ghosts(self) -> None:
        for handle in self.ghosts:
            handle.remove()
        self.ghosts = []
        if not self.ghost.value:
            return
        for k, track in enumerate(self.app.tracks):
            if not self._visible(k):
                continue
            every = max(int(self.ghost_every.value), -(-track.num_frames // MAX_GHOSTS))
            for t in range(0, track.num_frames, every):
                self.ghosts.append(self.app.nodes.add_mesh_simple(
                    f"/motions/{k}/ghost/{t}", track.vertices[t],
                    track.faces.astype(np.uint32), color=track.color, opacity=0.25,
                    position=self._offset(k), cast_shadow=False, receive_shadow=False))


def _caption(record: Record, browser: DatasetBrowser) -> str:
    anchors = record.anchor_object_ids
    lines = [
        f"**{html.escape(record.text)}**",
        "",
        f"sample `{html.escape(record.sample_id)}` "
        f"({browser.position + 1} / {len(browser)}), split {record.split}, "
        f"action {record.action}",
        "",
        f"target {record.target_label} ({record.target_object_id}), "
        f"relation {record.relation or '-'}, anchors {list(anchors) or '-'}",
    ]
    return "\n".join(lines)


class DatasetPanel:
    """Browse a dataset: previous/next sample, filters by action and split, go to an id.

    Showing a sample sets the scene (each scene read once and cached), the sample's motion
    (plus ``extra_motions``, e.g. generated ones, shown beside it), the highlight of its
    target and anchors, and its sentence as the caption.
    """

    def __init__(self, browser: DatasetBrowser,
                 extra_motions: Sequence[tuple[str, Motion]] = (),
                 start: str | None = None) -> None:
        self.browser = browser
        self.extra_motions = list(extra_motions)
        self.start = start
        self._scenes: dict[str, Scene] = {}

    def build(self, app: ViewerApp) -> None:
        self.app = app
        gui = app.gui
        with gui.add_folder("Dataset"):
            self.action = gui.add_dropdown("Action", (ALL, *self.browser.actions),
                                           initial_value=ALL)
            self.split = gui.add_dropdown("Split", (ALL, *self.browser.splits),
                                          initial_value=ALL)
            self.prev_button = gui.add_button("Previous")
            self.next_button = gui.add_button("Next")
            self.goto_text = gui.add_text("Sample id", initial_value="")
            self.status = gui.add_markdown("")
        self.action.on_update(lambda _: self.filter())
        self.split.on_update(lambda _: self.filter())
        self.prev_button.on_click(lambda _: self.show(self.browser.previous()))
        self.next_button.on_click(lambda _: self.show(self.browser.next()))
        self.goto_text.on_update(lambda _: self._goto(self.goto_text.value))
        if self.start is not None:
            self.show(self.browser.goto(self.start))
        else:
            self.show(self.browser.current())

    def filter(self) -> None:
        self.browser.set_filter(self.action.value, self.split.value)
        self.show(self.browser.current())

    def _goto(self, sample_id: str) -> None:
        sample_id = sample_id.strip()
        if not sample_id:
            return
        try:
            record = self.browser.goto(sample_id)
        except KeyError:
            self.status.content = f"no sample `{html.escape(sample_id)}`"
            return
        self.action.value, self.split.value = ALL, ALL
        self.show(record)

    def scene(self, scene_id: str) -> Scene:
        if scene_id not in self._scenes:
            self._scenes = {scene_id: self.browser.dataset.scene(scene_id)}  # keep one
        return self._scenes[scene_id]

    def show(self, record: Record | None) -> None:
        app = self.app
        if record is None:
            self.status.content = "no sample passes the filters"
            app.set_motions(self.extra_motions)
            app.set_highlight(Highlight())
            app.set_caption("")
            return
        scene = self.scene(str(record.scene_id))
        if app.scene is not scene:
            app.set_scene(scene)
        anchors = tuple(int(i) for i in record.anchor_object_ids)
        app.set_highlight(Highlight(int(record.target_object_id), anchors, record.relation))
        app.set_motions([(str(record.sample_id), record.motion), *self.extra_motions])
        app.set_caption(_caption(record, self.browser))
        self.status.content = (f"{self.browser.position + 1} / {len(self.browser)} "
                               f"(of {len(self.browser.dataset)})")


def default_panels(browser: Any = None, extra_motions: Sequence[tuple[str, Motion]] = (),
                   start: str | None = None, generator: Any = None,
                   refine: bool = True) -> list[Panel]:
    """The standard panels: scene, highlights, caption, timeline, export; dataset browsing when
    ``browser`` (a ``humanise.viz.browse.DatasetBrowser``) is given, starting at sample
    ``start`` (default: the first), with ``extra_motions`` shown beside every sample; and
    generation from a sentence when ``generator`` (``humanise.model.generator.Generator``
    or anything with its ``generate``) is given, with ``extra_motions`` shown beside the
    generated ones (refined after decoding unless ``refine`` is False)."""
    from humanise.viz.export_panel import ExportPanel

    result: list[Panel] = [ScenePanel(), HighlightPanel(), CaptionPanel(), TimelinePanel(),
                           ExportPanel()]
    if browser is not None:
        result.append(DatasetPanel(browser, extra_motions=extra_motions, start=start))
    if generator is not None:
        from humanise.viz.generate_panel import GeneratePanel

        result.append(GeneratePanel(generator, extra_motions=extra_motions, refine=refine))
    return result
