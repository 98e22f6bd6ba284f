"""The viewer's Generate panel: type a sentence, see the model's k motions in the scene.

``GeneratePanel(generator)`` adds a "Generate" folder (a viser form) to the viewer: the
sentence, k (1 to 32), T frames (30 to 120), the seed, a Generate button (Enter in the
sentence box does the same), an "Attention" checkbox and a status line. Generating runs
``generator.generate(app.scene, sentence, k=k, frames=T, seed=seed)`` in a thread of its own
(viser's callbacks return at once; one generation at a time per tab, a click while one
runs is refused in the status line; tabs sharing one model through ``TakingTurns`` wait
for each other, saying so), then shows the result through the app like any other motions
(a result whose tab closed meanwhile is dropped):

- the k motions on the timeline (``app.set_motions``, replacing the previous ones; motions
  of ``--motion`` files stay beside them), played from the first frame;
- the predicted target centre as a sphere and the object there (``object_at``: the
  smallest box that holds the centre, else the nearest within ``MAX_TARGET_DISTANCE``)
  as the target (``app.set_highlight``);
- with "Attention" ticked, the scene's points coloured by the [CLS]-to-scene attention
  (``app.set_point_weights``; unticking restores the colours, without generating again);
- the sentence, the predicted action and its probability, the target and the time taken
  in the status line and the caption.

An instruction of several steps ("walk to the door, then sit on the stool") is generated
step after step (``humanise.model.steps.generate_steps``: T frames each, one joined motion
per sample); the timeline lists the steps and the target shown is the last step's.

Errors the user can cause (an empty sentence, no scene) show in the status line as one
line (``UserError``); nothing is registered.
"""

from __future__ import annotations

import contextlib
import dataclasses
import html
import logging
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from jaxtyping import Float

from humanise.errors import UserError
from humanise.motion.types import Motion
from humanise.scene.types import Scene, SceneObject
from humanise.viz.viewer import Highlight, TimelineStep, ViewerApp

if TYPE_CHECKING:
    from humanise.model.generator import Generation, Generator

log = logging.getLogger(__name__)

K_RANGE = (1, 32)
FRAMES_RANGE = (30, 120)
MAX_SEED = 2**31 - 1  # exact in the browser's numbers
DEFAULT_K, DEFAULT_FRAMES, DEFAULT_SEED = 4, 60, 0
MAX_TARGET_DISTANCE = 1.0  # m from the predicted centre to an object's box
STRUCTURE = ("wall", "floor", "ceiling")  # never the target of a sentence
NAME = "generated"  # tracks are generated[0], generated[1], ...
READY = "_type a sentence, then Generate (or Enter)_"
WORKING = "_generating…_"
WAITING = "_waiting for another tab's generation…_"


class MotionGenerator(Protocol):
    """What the panel needs of ``humanise.model.generator.Generator``."""

    def generate(self, scene: Scene, text: str, *, k: int = ..., frames: int = ...,
                 seed: int = ..., refine: bool = ...) -> Generation: ...


class TakingTurns:
    """One model shared by several tabs: their generations run one at a time (a torch
    model is not for two threads at once, and two would only halve each other's cores)."""

    def __init__(self, generator: MotionGenerator) -> None:
        self.generator = generator
        self._turn = threading.Lock()

    @property
    def busy(self) -> bool:
        """Whether a generation has the model now (the next one will wait)."""
        return self._turn.locked()

    @contextlib.contextmanager
    def turn(self, waiting: Callable[[], None] = lambda: None) -> Iterator[MotionGenerator]:
        """The model, once no other generation runs; ``waiting()`` is called first when
        one does."""
        if not self._turn.acquire(blocking=False):
            waiting()
            self._turn.acquire()
        try:
            yield self.generator
        finally:
            self._turn.release()

    def generate(self, scene: Scene, text: str, *, k: int = DEFAULT_K,
                 frames: int = DEFAULT_FRAMES, seed: int = DEFAULT_SEED,
                 refine: bool = True) -> Generation:
        with self.turn() as model:
            return model.generate(scene, text, k=k, frames=frames, seed=seed, refine=refine)


def load_generator(checkpoint: str | Path | None, device: str = "cpu") -> Generator:
    """The generator of a run folder of ``humanise train`` (or its ``model.json``);
    ``None`` stands for the checkpoint shipped with humanise (``model.shipped``)."""
    if checkpoint is None:
        from humanise.model import shipped

        checkpoint = shipped.path()
    path = Path(checkpoint)
    if not path.exists():
        raise UserError("checkpoint not found (expected a run folder of humanise train or "
                        "its model.json)", path)
    from humanise.model.generator import Generator

    return Generator.from_checkpoint(path, device=device)


def box_distance(obj: SceneObject, point: Float[np.ndarray, " 3"]) -> float:
    """Distance (m) from ``point`` to the object's oriented box; 0 inside it."""
    offset = np.asarray(point, dtype=np.float64) - np.asarray(obj.center, dtype=np.float64)
    c, s = np.cos(obj.yaw), np.sin(obj.yaw)
    local = np.array([c * offset[0] + s * offset[1], -s * offset[0] + c * offset[1],
                      offset[2]])
    outside = np.maximum(np.abs(local) - np.asarray(obj.size, dtype=np.float64) / 2, 0.0)
    return float(np.linalg.norm(outside))


def object_at(scene: Scene, centre: Float[np.ndarray, " 3"],
              max_distance: float = MAX_TARGET_DISTANCE) -> SceneObject | None:
    """The object a predicted target centre points at: of the objects (walls, floor and
    ceiling left out) whose box holds ``centre`` the smallest, else the one whose box is
    nearest, if within ``max_distance``; None for a non-finite centre or none near."""
    centre = np.asarray(centre, dtype=np.float64)
    if centre.shape != (3,) or not np.isfinite(centre).all():
        return None
    candidates = [obj for obj in scene.objects if obj.label not in STRUCTURE]
    if not candidates:
        return None
    distances = np.array([box_distance(obj, centre) for obj in candidates])
    inside = [obj for obj, d in zip(candidates, distances, strict=True) if d == 0.0]
    if inside:
        return min(inside, key=lambda obj: float(np.prod(obj.size)))
    nearest = int(np.argmin(distances))
    return candidates[nearest] if distances[nearest] <= max_distance else None


@dataclasses.dataclass(frozen=True)
class Request:
    """One generation as the GUI asked for it."""

    text: str
    k: int
    frames: int
    seed: int


@dataclasses.dataclass(frozen=True)
class Shown:
    """The last generation shown, and where.

    Attributes:
        generation: what the generator returned.
        scene: the scene it was generated in.
        target: the object taken as the target, or None.
        seconds: time the generator took.
        shown_seconds: time from the request to the bodies shown (posing them included).
    """

    generation: Generation
    scene: Scene
    target: SceneObject | None
    seconds: float
    shown_seconds: float | None = None


def _clip(value: Any, low: int, high: int) -> int:
    return int(np.clip(round(float(value)), low, high))


def _status(shown: Shown) -> str:
    gen = shown.generation
    probability = gen.action_probabilities.get(gen.action)
    action = f"**{html.escape(gen.action)}**" + (
        f" ({probability:.0%})" if probability is not None else "")
    centre = np.asarray(gen.target_centre, dtype=np.float64)
    if not np.isfinite(centre).all():
        target = "no target head"
    else:
        target = "target ({:.2f}, {:.2f}, {:.2f}) m".format(*centre)
        if shown.target is not None:
            target += f": {html.escape(shown.target.label)} ({shown.target.id})"
        chosen = getattr(gen, "target_object", None)
        if chosen is not None:  # the object-grounded model's choice and its probability
            target += f", chosen with p = {chosen.probability:.2f}"
    motions = len(gen.motions)
    frames = motions and len(gen.motions[0].trans)
    took = f"{motions} × {frames} frames in {shown.seconds:.1f} s"
    if shown.shown_seconds is not None:
        took += f", shown in {shown.shown_seconds:.1f} s"
    if gen.attention is None:
        took += "; no attention (a concatenation model)"
    return f"{action}, {target}; {took}"


class GeneratePanel:
    """Generate motions from a sentence in the viewer's scene (see the module's docstring).

    Args:
        generator: the model (``load_generator``, or anything with ``generate``).
        extra_motions: motions shown after the generated ones (e.g. ``--motion`` files).
        k, frames, seed: the controls' first values.
        autoplay: play the timeline once motions are generated.
    """

    def __init__(self, generator: MotionGenerator,
                 extra_motions: Sequence[tuple[str, Motion]] = (), k: int = DEFAULT_K,
                 frames: int = DEFAULT_FRAMES, seed: int = DEFAULT_SEED,
                 autoplay: bool = True, refine: bool = True) -> None:
        self.generator = generator
        self.refine = refine
        self.extra_motions = list(extra_motions)
        self.initial = Request("", _clip(k, *K_RANGE), _clip(frames, *FRAMES_RANGE),
                               _clip(seed, 0, MAX_SEED))
        self.autoplay = autoplay
        self.shown: Shown | None = None
        self._busy = threading.Lock()  # held while a generation runs
        self._thread: threading.Thread | None = None

    def build(self, app: ViewerApp) -> None:
        self.app = app
        gui = app.gui
        # A form: Enter in the sentence box submits it. First in the GUI: it is what one
        # came for.
        with gui.add_form("Generate", order=-1.0) as self.form:
            self.text = gui.add_text("Sentence", initial_value="",
                                     hint="e.g. sit on the armchair near the bed")
            self.k = gui.add_slider("k motions", *K_RANGE, 1, initial_value=self.initial.k)
            self.frames = gui.add_slider("T frames", *FRAMES_RANGE, 1,
                                         initial_value=self.initial.frames)
            self.seed = gui.add_number("Seed", initial_value=self.initial.seed, min=0,
                                       max=MAX_SEED, step=1)
            self.button = gui.add_button("Generate")
            self.attention = gui.add_checkbox("Attention", initial_value=False,
                                              hint="colour the scene by the [CLS]-to-scene "
                                                   "attention of the last sentence")
            self.status = gui.add_markdown(READY)
        # The button submits the form (which clears the form's "edited" mark in the
        # browser); Enter in the sentence box submits it too.
        self.button.on_click(lambda _: self.form.submit())
        self.form.on_submit(lambda _: self.request())
        self.attention.on_update(lambda _: self.show_attention())
        app.scene_changed.connect(self._forget_other_scene)

    # -- generating ---------------------------------------------------------------------

    def request(self) -> threading.Thread | None:
        """Generate with the GUI's values in a background thread, which it returns; None
        (and a word in the status line) while another generation runs."""
        if not self._busy.acquire(blocking=False):
            self.status.content = "_still generating the last sentence…_"
            return None
        try:
            request = Request(str(self.text.value), _clip(self.k.value, *K_RANGE),
                              _clip(self.frames.value, *FRAMES_RANGE),
                              _clip(self.seed.value, 0, MAX_SEED))
            self.button.disabled = True
            self.status.content = WORKING
            thread = threading.Thread(target=self._run, args=(request,), daemon=True,
                                      name="humanise-viewer-generate")
            self._thread = thread
            thread.start()
        except BaseException:
            self.button.disabled = False
            self._busy.release()
            raise
        return thread

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the running generation (if any); False if it still runs."""
        thread = self._thread
        if thread is not None:
            thread.join(timeout)
            return not thread.is_alive()
        return True

    def _run(self, request: Request) -> None:
        status = ""
        try:
            status = self.generate(request)
        except UserError as error:
            status = f"⚠ {html.escape(str(error))}"
        except Exception as error:  # a bug, not the user's: keep the viewer up, say so
            if self.app.closed:  # the tab went away while its result was being shown
                log.info("a closed tab's generation was dropped (%s)", error)
            else:
                log.exception("generation failed")
                status = (f"⚠ generation failed: {type(error).__name__}: "
                          f"{html.escape(str(error))} (see the log)")
        finally:
            if not self.app.closed:  # a closed tab's controls are gone with it
                self.status.content = status
                self.button.disabled = False
            self._busy.release()

    def generate(self, request: Request) -> str:
        """Generate now (in the calling thread) and show the result; returns the status
        line. ``UserError`` for an empty sentence or no scene (nothing is shown then)."""
        scene = self.app.scene
        text = request.text.strip()
        if not text:
            raise UserError("empty sentence: say what the person should do, e.g. 'sit on "
                            "the armchair'")
        if scene is None or scene.num_points == 0:
            raise UserError("no scene to generate in: start the viewer with --scene")
        shared = self.generator if isinstance(self.generator, TakingTurns) else None
        with (shared.turn(self._waiting) if shared is not None
              else contextlib.nullcontext(self.generator)) as model:
            if self.app.closed:  # the tab went away while it waited for its turn
                log.info("the tab closed before generating %r: nothing generated", text)
                return ""
            if shared is not None:
                self.status.content = WORKING
            from humanise.model.steps import generate_steps

            start = time.perf_counter()  # the time taken, not the time waited
            generation = generate_steps(model, scene, text, k=request.k,
                                        frames=request.frames, seed=request.seed,
                                        refine=self.refine)
        seconds = time.perf_counter() - start
        if self.app.closed:
            log.info("the tab closed while generating %r: result dropped", text)
            return ""
        if self.app.scene is not scene:
            raise UserError("the scene changed while generating: generate again")
        shown = self.show(generation, scene, seconds, started=start)
        return _status(shown)

    def _waiting(self) -> None:
        if not self.app.closed:
            self.status.content = WAITING

    def show(self, generation: Generation, scene: Scene, seconds: float = 0.0,
             started: float | None = None) -> Shown:
        """Show a generation made in ``scene`` (the app's scene) that took ``seconds``,
        requested at ``time.perf_counter()`` = ``started``."""
        centre = np.asarray(generation.target_centre, dtype=np.float64)
        finite = centre.shape == (3,) and bool(np.isfinite(centre).all())
        chosen = getattr(generation, "target_object", None)  # object-grounded models
        target = (scene.object(chosen.id) if chosen is not None
                  else object_at(scene, centre) if finite else None)
        self.shown = Shown(generation, scene, target, seconds)
        app = self.app
        app.set_highlight(Highlight(
            target_id=None if target is None else target.id,
            centre=(float(centre[0]), float(centre[1]), float(centre[2])) if finite else None))
        self.show_attention()
        named = [(f"{NAME}[{i}]", motion) for i, motion in enumerate(generation.motions)]
        app.set_motions([*named, *self.extra_motions],
                        [TimelineStep(s.first_frame, s.last_frame, s.text)
                         for s in getattr(generation, "steps", ())])
        if started is not None:
            self.shown = dataclasses.replace(self.shown,
                                             shown_seconds=time.perf_counter() - started)
        app.set_caption(f"**{html.escape(generation.text)}**\n\n{_status(self.shown)}")
        if self.autoplay and named:
            app.set_playing(True)
        return self.shown

    # -- attention ----------------------------------------------------------------------

    def show_attention(self) -> None:
        """Colour the scene by the last generation's attention while "Attention" is ticked
        (and the generation belongs to the scene shown); restore its colours otherwise."""
        shown = self.shown
        weights = None
        if (self.attention.value and shown is not None and shown.scene is self.app.scene
                and shown.generation.attention is not None):
            weights = shown.generation.attention
        if weights is None and self.app.point_weights is None:
            return
        self.app.set_point_weights(weights)

    def _forget_other_scene(self) -> None:
        if self.shown is not None and self.shown.scene is not self.app.scene:
            self.shown = None
