"""The viewer's Generate panel: in-process with the tiny trained run, and in headless
Chromium, where a sentence is typed into the page and Generate clicked."""

from __future__ import annotations

import argparse
import threading

import numpy as np
import pytest

from humanise.errors import UserError
from humanise.model.generator import Generation
from humanise.viz import panels
from humanise.viz.generate_panel import (
    NAME,
    GeneratePanel,
    box_distance,
    load_generator,
    object_at,
)
from humanise.viz.panels import default_panels
from humanise.viz.render import scene_colors
from humanise.viz.viewer import ViewerApp, make_server
from tests.viz.conftest import walking_motion
from tests.viz.tab_client import TabClient
from tests.viz.test_viewer import (
    as_image,
    canvas,
    capture,
    find_chromium,
    free_port,
    open_page,
    viewer_process,
    wait_for_text,
)

SENTENCE = "sit on the armchair near the bed"


@pytest.fixture
def make_app(anny_model):
    apps: list[ViewerApp] = []

    def make(generator, scene, **options) -> tuple[ViewerApp, GeneratePanel]:
        panel = GeneratePanel(generator, **options)
        app = ViewerApp(make_server("127.0.0.1", free_port()), [*default_panels(), panel],
                        lod="proxy", model_loader=lambda backend: anny_model)
        apps.append(app)
        app.set_scene(scene)
        return app.build(), panel

    yield make
    for app in apps:
        app.stop()


def of(app: ViewerApp, kind):
    return next(p for p in app.panels if isinstance(p, kind))


def click(panel: GeneratePanel) -> None:
    panel.button.value = True  # a click (its callback starts the generation thread)
    assert panel.wait(120), "the generation never finished"


def test_generate_shows_k_bodies_the_target_and_the_status(make_app, generator, room):
    app, panel = make_app(generator, room)
    panel.text.value, panel.k.value, panel.frames.value, panel.seed.value = SENTENCE, 3, 30, 7
    click(panel)
    # The bodies on the timeline are the generator's motions for these inputs.
    expected = generator.generate(room, SENTENCE, k=3, frames=30, seed=7)
    assert [t.name for t in app.tracks] == [f"{NAME}[{i}]" for i in range(3)]
    for track, motion in zip(app.tracks, expected.motions, strict=True):
        assert np.allclose(track.motion.trans, motion.trans)
    assert len(of(app, panels.TimelinePanel).meshes) == 3 and app.num_frames == 30
    assert app.playing
    # The marker sits at the predicted centre; the object there is the target.
    marker = of(app, panels.HighlightPanel).marker
    assert np.isfinite(expected.target_centre).all()
    assert np.asarray(marker.position) == pytest.approx(expected.target_centre, abs=1e-5)
    target = object_at(room, expected.target_centre)
    assert app.highlight.target_id == (None if target is None else target.id)
    status = panel.status.content
    assert f"**{expected.action}** (" in status and "3 × 30 frames in" in status
    assert SENTENCE in app.caption
    # Generating again replaces the bodies.
    panel.k.value = 2
    click(panel)
    assert [t.name for t in app.tracks] == [f"{NAME}[0]", f"{NAME}[1]"]
    assert len(of(app, panels.TimelinePanel).meshes) == 2


def test_the_attention_toggle_recolours_the_points_and_back(make_app, generator, room):
    app, panel = make_app(generator, room)
    panel.text.value, panel.k.value, panel.frames.value = SENTENCE, 1, 30
    click(panel)
    scene_panel = of(app, panels.ScenePanel)
    cloud, shown = scene_panel.clouds["shown"], scene_panel.indices["shown"]
    own = room.colors[shown]
    assert np.array_equal(cloud.colors, own)
    attention = panel.shown.generation.attention
    assert attention is not None and attention.shape == (room.num_points,)
    panel.attention.value = True
    assert np.array_equal(cloud.colors, scene_colors(room, attention)[shown])
    assert not np.array_equal(cloud.colors, own)
    panel.attention.value = False
    assert np.array_equal(cloud.colors, own)
    assert app.point_weights is None


def test_an_empty_sentence_shows_an_error_and_registers_nothing(make_app, generator, room):
    app, panel = make_app(generator, room)
    panel.text.value = "   "
    click(panel)
    assert panel.status.content.startswith("⚠ empty sentence")
    assert app.tracks == [] and app.highlight.centre is None and panel.shown is None
    assert not panel.button.disabled
    panel.form.submit()  # Enter in the sentence box: the same
    assert panel.wait(10) and panel.status.content.startswith("⚠ empty sentence")


class BlockingGenerator:
    """Returns ``k`` walks once ``release`` is set."""

    def __init__(self, model) -> None:
        self.model = model
        self.release = threading.Event()
        self.calls = 0

    def generate(self, scene, text, k=1, frames=60, seed=0, refine=True) -> Generation:
        self.calls += 1
        assert self.release.wait(60)
        return Generation(text=text, motions=[walking_motion(self.model, frames)] * k,
                          target_centre=np.full(3, np.nan), action="walk",
                          action_probabilities={"walk": 1.0}, attention=None)


def test_a_click_while_generating_is_refused(make_app, anny_model, small_scene):
    fake = BlockingGenerator(anny_model)
    app, panel = make_app(fake, small_scene, autoplay=False)
    panel.text.value = "walk to the toilet"
    first = panel.request()
    assert first is not None and panel.button.disabled
    assert panel.request() is None and "still generating" in panel.status.content
    fake.release.set()
    assert panel.wait(60)
    assert fake.calls == 1 and len(app.tracks) == panel.k.value and not app.playing
    assert "no target head" in panel.status.content and app.highlight.centre is None
    assert not panel.button.disabled


class ContinuingGenerator:
    """Walks that begin where they are told to start (each step 1 m further along x)."""

    def __init__(self, model) -> None:
        self.model = model
        self.texts: list[str] = []

    def generate(self, scene, text, k=1, frames=60, seed=0, refine=True, start=None
                 ) -> Generation:
        self.texts.append(text)
        shift = 0.0 if start is None else float(start.trans[0, 0]) + 0.5
        return Generation(text=text, motions=[walking_motion(self.model, frames, (shift, 0))]
                          * k, target_centre=np.full(3, np.nan), action="walk",
                          action_probabilities={"walk": 1.0}, attention=None)


def test_a_compound_instruction_shows_its_steps_on_the_timeline(make_app, anny_model,
                                                                small_scene):
    fake = ContinuingGenerator(anny_model)
    app, panel = make_app(fake, small_scene, autoplay=False)
    panel.text.value = "walk to the door, then walk to the toilet"
    panel.k.value, panel.frames.value = 2, 30
    click(panel)
    assert fake.texts == ["walk to the door", "walk to the toilet"]
    assert app.num_frames == 59 and len(app.tracks) == 2
    assert [(s.first_frame, s.last_frame, s.text) for s in app.steps] == [
        (0, 29, "walk to the door"), (29, 58, "walk to the toilet")]
    timeline = of(app, panels.TimelinePanel)
    assert timeline.steps.visible
    assert "frames 1-30: walk to the door" in timeline.steps.content
    assert "frames 30-59: walk to the toilet" in timeline.steps.content
    assert "step 1 of 2: walk to the door" in timeline.status.content
    app.set_frame(40)
    assert "step 2 of 2: walk to the toilet" in timeline.status.content
    # the second step goes on from the first's last frame: 2 m of walking without a jump
    trans = app.tracks[0].motion.trans
    assert np.abs(np.diff(trans[:, 0])).max() < 0.05
    assert trans[-1, 0] - trans[0, 0] == pytest.approx(2.0, abs=1e-5)
    # one sentence again: no steps
    panel.text.value = "walk to the door"
    click(panel)
    assert app.steps == () and not timeline.steps.visible


def test_object_at_takes_the_box_holding_the_centre_or_the_nearest(small_scene):
    furniture = [o for o in small_scene.objects if o.label not in ("wall", "floor", "ceiling")]
    obj = max(furniture, key=lambda o: float(np.prod(o.size)))
    assert box_distance(obj, obj.center) == 0.0
    assert object_at(small_scene, obj.center).id == obj.id
    above = np.array([obj.center[0], obj.center[1], obj.top_z + 0.3])
    assert box_distance(obj, above) == pytest.approx(0.3)
    nearest = object_at(small_scene, above)
    assert nearest is not None and box_distance(nearest, above) <= 0.3 + 1e-9
    assert object_at(small_scene, np.array([100.0, 100.0, 1.0])) is None
    assert object_at(small_scene, np.full(3, np.nan)) is None


def test_the_view_command_adds_the_panel_with_a_checkpoint_or_the_shipped_one(
        tmp_path, monkeypatch):
    from humanise.cli.view import build_app

    def args(**kw):
        base = dict(scene="procedural:0", motion=[], data=None, sample=None,
                    host="127.0.0.1", port=free_port(), mesh="proxy", checkpoint=None,
                    device="cpu")
        return argparse.Namespace(**{**base, **kw})

    from humanise.model import shipped

    monkeypatch.setattr(shipped, "FOLDER", tmp_path / "nothing shipped")
    viewer = build_app(args())  # no checkpoint given, none shipped: no panel
    try:
        with TabClient(viewer.server.get_port()):
            (app,) = viewer.wait_for_tabs(1).values()
            assert app.built and not any(isinstance(p, GeneratePanel) for p in app.panels)
    finally:
        viewer.stop()
    with pytest.raises(UserError, match="checkpoint not found"):
        build_app(args(checkpoint=tmp_path / "missing"))
    with pytest.raises(UserError, match="needs a scene"):
        build_app(args(scene=None, checkpoint=tmp_path))
    with pytest.raises(UserError, match="no shipped checkpoint"):
        load_generator(None)


def test_view_shows_the_steps_of_a_multi_step_file(tmp_path, monkeypatch, anny_model):
    import json

    from humanise.cli.view import build_app
    from humanise.model import shipped
    from humanise.motion.io import save_motions

    steps = [{"text": "walk to the door", "first_frame": 0, "last_frame": 19},
             {"text": "walk to the toilet", "first_frame": 19, "last_frame": 38}]
    file = tmp_path / "steps.npz"
    save_motions([walking_motion(anny_model, 39)] * 2, file,
                 {"steps_json": np.array(json.dumps(steps))})
    monkeypatch.setattr(shipped, "FOLDER", tmp_path / "nothing shipped")
    viewer = build_app(argparse.Namespace(
        scene="procedural:0", motion=[file], data=None, sample=None, host="127.0.0.1",
        port=free_port(), mesh="proxy", checkpoint=None, device="cpu"))
    try:
        with TabClient(viewer.server.get_port()):
            (app,) = viewer.wait_for_tabs(1).values()
            assert [(s.first_frame, s.last_frame, s.text) for s in app.steps] == [
                (0, 19, "walk to the door"), (19, 38, "walk to the toilet")]
            assert "frames 20-39: walk to the toilet" in of(app, panels.TimelinePanel).steps.content
    finally:
        viewer.stop()


def body_pixels(region: np.ndarray, samples: int = 4) -> int:
    """Pixels of the first ``samples`` bodies' colours (``viz.colors.BODY_COLORS``),
    however lit: saturated, their chroma pointing the way a body colour's does (the k
    bodies overlap, so the first one's blue alone may hide behind the others)."""
    from humanise.viz.colors import BODY_COLORS

    chroma = region - region.mean(-1, keepdims=True)
    strength = np.linalg.norm(chroma, axis=-1)
    found = np.zeros(region.shape[:2], dtype=bool)
    for color in BODY_COLORS[:samples]:
        c = np.asarray(color, float) - np.mean(color)
        cosine = (chroma @ c) / (strength * np.linalg.norm(c) + 1e-9)
        found |= (strength > 40) & (cosine > 0.97)
    return int(found.sum())


def test_typing_a_sentence_in_the_browser_shows_the_bodies(tmp_path, tiny_run, tiny_dataset):
    """``humanise view --scene S --checkpoint RUN`` in headless Chromium: the sentence is
    typed into the page's text box and Generate clicked with the mouse (DevTools input
    events); the status line then reports the motions and the canvas shows the bodies."""
    chromium = find_chromium()
    scene = sorted((tiny_dataset / "scenes").glob("*.npz"))[0]
    with viewer_process(tmp_path, "--scene", str(scene), "--checkpoint", str(tiny_run),
                        "--mesh", "proxy") as port, \
            open_page(chromium, tmp_path / "profile") as page:
        page("Page.navigate", url=f"http://127.0.0.1:{port}/")
        wait_for_text(page, ("shown)", "type a sentence"))
        shots = {"before": capture(page)}
        page.type_into("Sentence", SENTENCE)
        page.click_button("Generate")
        text = wait_for_text(page, ("4 × 60 frames in", "frame "))
        assert "⚠" not in text
        before = canvas(as_image(shots["before"]))
        for _ in range(5):  # a loaded machine may draw the new meshes a few frames late
            shots["after"] = capture(page)
            after = canvas(as_image(shots["after"]))
            if body_pixels(after) > body_pixels(before) + 200:
                break
    for name, png in shots.items():  # kept for a look when the test fails
        (tmp_path / f"{name}.png").write_bytes(png)
    assert np.abs(after - before).max(-1).mean() > 1.0, "the canvas did not change"
    assert body_pixels(after) > body_pixels(before) + 200, "no body in the canvas"
