"""The demo of ``humanise demo`` (and ``make demo``): the toolkit end to end on the
embedded default, with a line per stage and its time.

Quick demo (the default; about 70 s on 2 loaded CPU cores after install), from the
checkpoint shipped with humanise (``humanise.model.shipped``):

1. load the shipped model;
2. in a procedural bedroom (``procedural:1007``: bed, chair, desk, bookshelf; the shipped
   model trained on rooms 0-599 and never saw it) and in the real
   living room of ``../shared/realdata`` when it is there (skipped, saying so, when not),
   a few sentences matched to the objects of each room, ``k`` samples each: per sentence
   ``DIR/generate/ROOM/SLUG.npz`` (the K-sample file of ``humanise generate``),
   ``SLUG.mp4`` (sample 0 in the room's colours; H.264, a thirtieth of a GIF's size) and
   ``SLUG.png`` (a strip of sample 0's poses over the scene coloured by the model's [CLS]
   attention, as ``humanise render --strip N --attention FILE`` draws it);
3. a small test set synthesised into ``DIR/eval/data`` (4 procedural rooms the shipped
   model never saw, ``procedural:1000-1003``; the split's test room a bedroom, so every
   action has test cases);
4. the shipped model evaluated on its test split: ``DIR/eval/metrics.json`` and
   ``metrics.md`` (``humanise eval``'s files); the Table 2 rows are printed.

``--full`` runs the whole pipeline into ``DIR`` instead, at sizes that fit the issue's 45
minutes of 2 CPU cores with room to spare (22.5 minutes measured; far smaller than
docs/results.md's 600 rooms, so its figures are its own, in docs/results.md):
synthesis (``DIR/data``, local processes or Ray), the QA report
(``DIR/data/report``), scene pre-training (``DIR/runs/encoder``), training with the
``cpu`` preset (``DIR/runs/cpu``), the recogniser (into the run), the evaluation
(``DIR/eval``) and the generations and renders of the quick demo from the new run.
Each step calls the library function behind its command. A re-run resumes: synthesis and
training resume by themselves, and every finished step leaves ``DIR/steps/STEP.json``
and is skipped (delete the file to redo it).

``--full``'s sizes (``SCALES["default"]``) and their expected times on 2 cores, from
measured rates (none of it is a figure of docs/results.md, whose model saw 600 rooms):

- synthesis: 100 rooms (``procedural:100``), ``procedural:4`` fitted clips, 2 per pair,
  about 3,400 samples: 2-4 min with 2 workers;
- QA report: every sample, about 0.1 s each on one core: 6 min (the longest step but one);
- scene pre-training: the ``cpu`` preset's encoder, 80 steps of 8 rooms: 3-5 min;
- training: ``cpu`` preset, 8 epochs over about 2,700 train clips (670 steps): 7-11 min;
- recogniser: 8 epochs: 1-2 min;
- evaluation: 120 test cases, 10 samples each (APD over 20, plausibility of 3): 3-6 min;
- generation and renders: 2 rooms x up to 5 sentences (sit, walk, lie down, stand up, place
  something) x 4 samples: about 1 min.

``DIR/summary.json`` lists every file written and every stage's time. A hidden ``tiny``
scale shrinks every step to seconds for the tests.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import re
import shlex
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from humanise.errors import UserError
from humanise.io_utils import check_writable_folder, write_text_atomic
from humanise.synth import actions

LIVING_ROOM_ENV = "HUMANISE_LIVING_ROOM"
"""Path of the real living room's ``living_room.glb``, when it is not in
``../shared/realdata/living_room/`` beside the checkout or the current folder."""
LIVING_ROOM = Path("shared") / "realdata" / "living_room" / "living_room.glb"
# a bedroom with a bed, a chair, a desk and a bookshelf that the shipped model never saw (it
# trained on rooms 0-599)
PROCEDURAL_ROOM = "procedural:1007"
FORMAT, VERSION = "humanise.demo", 1

# the actions the demo shows, in this order: each as "<its first verb> the <label>", the
# label the first of its spec's ``demo_targets`` that the room has
DEMO_ACTIONS = ("sit", "walk", "lie_down", "stand_up", "place")


@dataclasses.dataclass(frozen=True)
class Scale:
    """The sizes of every step of the demo."""

    name: str
    k: int = 4
    """Samples per sentence."""
    frames: int = 90
    """Frames per generated motion (30 fps)."""
    sentences: int = 5
    """Sentences per room, at most (one per action the room has an object for)."""
    video_size: tuple[int, int] = (320, 240)
    strip_size: tuple[int, int] = (480, 360)
    strip_poses: int = 6
    # the quick demo's test set and its evaluation
    eval_scenes: str = "procedural:1000-1003"  # rooms the shipped model never saw
    eval_motions: str = "procedural:2"
    eval_seed: int = 1  # its split puts the bedroom (every action) in the test split
    eval_points_per_m2: float = 1000.0
    eval_samples: int = 10
    eval_apd_samples: int = 10
    eval_plausibility_samples: int = 1
    eval_limit: int | None = None
    # --full
    scenes: str = "procedural:100"
    motions: str = "procedural:4"
    per_pair: int = 2
    seed: int = 0
    points_per_m2: float = 1000.0
    preset: str = "cpu"
    epochs: int = 8
    max_steps: int | None = None
    pretrain_epochs: int = 8
    pretrain_max_steps: int | None = 80
    pretrain_batch_size: int = 8
    recognizer_epochs: int | None = None  # its default, 8
    full_samples: int = 10
    full_apd_samples: int = 20
    full_plausibility_samples: int = 3
    full_limit: int | None = 120


SCALES: dict[str, Scale] = {
    "default": Scale("default"),
    # seconds per step: the tests' wiring check, not a demo
    "tiny": Scale("tiny", k=2, frames=30, sentences=1, video_size=(96, 72),
                  strip_size=(96, 72), strip_poses=2, eval_motions="procedural:1",
                  eval_points_per_m2=300.0, eval_samples=2, eval_apd_samples=2,
                  eval_limit=4, scenes="procedural:6", motions="procedural:1", per_pair=1,
                  seed=7,  # its split: a bedroom in test, every action in train
                  points_per_m2=300.0, preset="tiny", epochs=1, max_steps=3,
                  pretrain_epochs=1, pretrain_max_steps=1, pretrain_batch_size=2,
                  recognizer_epochs=1, full_samples=2, full_apd_samples=2,
                  full_plausibility_samples=1, full_limit=4),
}


@dataclasses.dataclass(frozen=True)
class Sentence:
    text: str
    action: str
    label: str

    @property
    def slug(self) -> str:
        return re.sub(r"[^a-z0-9]+", "_", self.text.lower()).strip("_")


@dataclasses.dataclass(frozen=True)
class DemoScene:
    name: str
    spec: str
    """What ``humanise view --scene`` takes: ``procedural:SEED`` or a path."""
    title: str


# ---------------------------------------------------------------------------------------------
# inputs


def sentences_for(labels: list[str], count: int) -> list[Sentence]:
    """Up to ``count`` sentences, one per action, naming objects the room has: objects that
    are alone of their kind first (so the sentence names one object), each object once
    while another will do."""
    seen = Counter(labels)
    used: set[str] = set()
    out = []
    for action in DEMO_ACTIONS:
        rules = actions.spec(action)
        present = [c for c in rules.demo_targets if c in seen]
        if not present:
            continue
        order = sorted(present, key=lambda c: (c in used, seen[c] > 1, present.index(c)))
        label = order[0]
        used.add(label)
        out.append(Sentence(f"{rules.verbs[0]} the {label}", action, label))
    return out[:count]


def find_living_room() -> Path | None:
    """The real living room's GLB: ``$HUMANISE_LIVING_ROOM``, else
    ``shared/realdata/living_room/living_room.glb`` beside the current folder or beside
    any folder above this file (the checkout's ``../shared``); None when absent."""
    env = os.environ.get(LIVING_ROOM_ENV)
    if env:
        return Path(env) if Path(env).is_file() else None
    here = Path(__file__).resolve()
    for folder in (Path.cwd(), *here.parents):
        candidate = folder.parent / LIVING_ROOM
        if candidate.is_file():
            return candidate
    return None


def check_out(out: Path, make: bool = True) -> None:
    """``UserError`` unless ``out`` is, or can become, a folder we can write into: with
    ``make``, tried by making it and writing a file in it (without, only the checks that
    touch nothing: a file in the way, permissions)."""
    out = Path(out)
    check_writable_folder(out)
    if not make:
        return
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test.", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as error:
        raise UserError(f"cannot write into this folder ({error.strerror or error})",
                        out) from None


# ---------------------------------------------------------------------------------------------
# progress


def duration(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, rest = divmod(round(seconds), 60)
    return f"{minutes} min {rest:02d} s"


class Stages:
    """Prints a line as each stage starts and one with its time as it ends; keeps the
    times for the summary."""

    def __init__(self, total: int, echo: Callable[[str], None]) -> None:
        self.total, self.echo, self.count = total, echo, 0
        self.times: list[dict[str, Any]] = []
        self.started = time.perf_counter()

    @contextlib.contextmanager
    def stage(self, name: str) -> Iterator[dict[str, str]]:
        """Yields a dict: a ``detail`` put in it ends up in the closing line."""
        self.count += 1
        tag = f"[{self.count}/{self.total}]"
        self.echo(f"{tag} {name} ...")
        note: dict[str, str] = {}
        start = time.perf_counter()
        yield note
        seconds = time.perf_counter() - start
        self.times.append({"stage": name, "seconds": round(seconds, 2),
                           **({"detail": note["detail"]} if "detail" in note else {})})
        detail = f": {note['detail']}" if note.get("detail") else ""
        self.echo(f"{' ' * len(tag)} done in {duration(seconds)}{detail}")

    def skip(self, name: str, why: str) -> None:
        self.count += 1
        self.times.append({"stage": name, "seconds": 0.0, "skipped": why})
        self.echo(f"[{self.count}/{self.total}] {name}: skipped ({why})")

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.started


def _echo(text: str) -> None:
    print(text, flush=True)


# ---------------------------------------------------------------------------------------------
# the demo


def run(out: str | Path, *, full: bool = False, backend: str = "local",
        progress: bool = True, scale: str = "default",
        echo: Callable[[str], None] = _echo) -> dict[str, Any]:
    """Run the quick demo (or with ``full`` the whole pipeline) into ``out``; return the
    summary that ``out/summary.json`` holds. ``progress``: progress bars inside the long
    steps (synthesis, training, evaluation)."""
    from humanise.synth.pipeline import BACKENDS

    if scale not in SCALES:
        raise UserError(f"unknown demo scale {scale!r}; choose {', '.join(SCALES)}")
    if backend not in BACKENDS:
        raise UserError(f"unknown backend {backend!r}; choose {' or '.join(BACKENDS)}")
    sizes = SCALES[scale]
    out = Path(out)
    # every check before any work, and before anything is written
    check_out(out, make=False)
    if not full:
        from humanise.model import shipped

        shipped.path()  # a clear line when this install has none
    claim = _claim(out, full, sizes)
    check_out(out)
    write_text_atomic(out / "demo.json", json.dumps(claim) + "\n")
    living_room = find_living_room()
    scenes = [DemoScene("bedroom", PROCEDURAL_ROOM, f"the procedural bedroom {PROCEDURAL_ROOM}")]
    if living_room is not None:
        scenes.append(DemoScene("living_room", str(living_room),
                                f"the real living room {living_room}"))
    context = {"out": out, "sizes": sizes, "backend": backend, "progress": progress,
               "echo": echo}
    mode = "full" if full else "quick"
    echo(f"humanise demo ({mode}{'' if scale == 'default' else ', scale ' + scale}) "
         f"into {out}")
    # loading the model and a stage per room (the living room's says when it is skipped),
    # then the quick evaluation's two stages or, before, the six steps of --full
    stages = Stages(3 + (6 if full else 2), echo)
    summary: dict[str, Any] = {"format": FORMAT, "version": VERSION, "mode": mode,
                               "scale": scale, "backend": backend, "out": str(out)}
    checkpoint: Path | None = None  # None: the shipped one
    recognizer: Path | None = None
    evaluation: dict[str, Any] = {}
    if full:
        checkpoint, recognizer, evaluation = _full_pipeline(context, stages)
    generations = _generate(context, stages, scenes, checkpoint, living_room is None)
    if not full:
        evaluation = _quick_eval(context, stages)
    summary.update(checkpoint=str(checkpoint) if checkpoint else "shipped",
                   recognizer=str(recognizer) if recognizer else "shipped",
                   scenes=generations, evaluation=evaluation, stages=stages.times,
                   seconds=round(stages.elapsed, 1))
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=1) + "\n")
    _final_message(summary, echo)
    return summary


def _claim(out: Path, full: bool, sizes: Scale) -> dict[str, str]:
    """What ``out/demo.json`` says of this demo; ``UserError`` when ``out`` holds a demo of
    another kind (mode or scale), whose files this one would mix with."""
    marker = out / "demo.json"
    mine = {"format": FORMAT, "mode": "full" if full else "quick", "scale": sizes.name}
    if marker.is_file():
        try:
            theirs = json.loads(marker.read_text())
        except (OSError, ValueError, UnicodeDecodeError):
            theirs = None
        if isinstance(theirs, dict) and {k: theirs.get(k) for k in mine} != mine:
            raise UserError(f"holds a {theirs.get('mode')} demo (scale "
                            f"{theirs.get('scale')}): choose another --out for this one",
                            out)
    return mine


def _generate(context: dict[str, Any], stages: Stages, scenes: list[DemoScene],
              checkpoint: Path | None, living_room_missing: bool) -> list[dict[str, Any]]:
    from humanise import body
    from humanise.model import shipped
    from humanise.model.generator import Generator
    from humanise.scene.specs import load_scene_spec
    from humanise.viz.render import RenderOptions, render_to_file
    from humanise.viz.sources import load_weights

    out: Path = context["out"]
    sizes: Scale = context["sizes"]
    echo = context["echo"]
    run_dir = checkpoint if checkpoint is not None else shipped.path()
    with stages.stage("load the model" if checkpoint is not None else
                      "load the shipped model") as note:
        generator = Generator.from_checkpoint(run_dir)
        model = body.load("anny")
        note["detail"] = (f"{run_dir} (step {generator.meta.get('state', {}).get('best_step')},"
                          f" actions {', '.join(generator.config.model.actions)})")
    video = RenderOptions(width=sizes.video_size[0], height=sizes.video_size[1])
    strip = RenderOptions(width=sizes.strip_size[0], height=sizes.strip_size[1])
    results = []
    for demo_scene in scenes:
        with stages.stage(f"generate and render in {demo_scene.title}") as note:
            scene = load_scene_spec(demo_scene.spec)
            sentences = [s for s in sentences_for([o.label for o in scene.objects],
                                                  sizes.sentences)
                         if s.action in generator.config.model.actions]
            folder = out / "generate" / demo_scene.name
            entries = []
            for sentence in sentences:
                start = time.perf_counter()
                result = generator.generate(scene, sentence.text, k=sizes.k,
                                            frames=sizes.frames, seed=0)
                motion_file = result.save(folder / f"{sentence.slug}.npz")
                made = time.perf_counter()
                clip = render_to_file(scene, result.motions[0], model,
                                     folder / f"{sentence.slug}.mp4", video)
                weights = (load_weights(motion_file, scene.num_points)
                           if result.attention is not None else None)
                png = render_to_file(scene, result.motions[0], model,
                                     folder / f"{sentence.slug}.png", strip,
                                     strip=sizes.strip_poses, weights=weights)
                done = time.perf_counter()
                echo(f"      {sentence.text!r}: {sizes.k} samples, predicted "
                     f"{result.action} ({result.action_probabilities[result.action]:.0%}), "
                     f"{duration(made - start)}; renders {duration(done - made)}")
                entries.append({"text": sentence.text, "action": sentence.action,
                                "predicted_action": result.action, "k": sizes.k,
                                "frames": sizes.frames, "motion": str(motion_file),
                                "video": str(clip), "strip": str(png),
                                "attention": result.attention is not None})
            note["detail"] = (f"{len(entries)} sentence{'' if len(entries) == 1 else 's'} "
                              f"into {folder}")
        results.append({"name": demo_scene.name, "scene": demo_scene.spec,
                        "sentences": entries})
    if living_room_missing:
        stages.skip("generate and render in the real living room",
                    f"{LIVING_ROOM} not found beside the checkout; set "
                    f"{LIVING_ROOM_ENV}=PATH/living_room.glb")
    return results


def _synthesize(config: Any, data: Path, context: dict[str, Any], workers: int) -> dict:
    from humanise.synth.pipeline import synthesize

    backend = context["backend"]
    return synthesize(config, data, workers=workers if backend == "local" else max(workers, 2),
                      backend=backend, progress=_bars(context))


def _bars(context: dict[str, Any]) -> bool:
    return bool(context["progress"]) and sys.stderr.isatty()


def _quick_eval(context: dict[str, Any], stages: Stages) -> dict[str, Any]:
    from humanise.model import shipped
    from humanise.synth.config import SynthConfig

    out: Path = context["out"]
    sizes: Scale = context["sizes"]
    data = out / "eval" / "data"
    with stages.stage(f"synthesise a small test set ({sizes.eval_scenes} rooms)") as note:
        summary = _synthesize(SynthConfig(scenes=sizes.eval_scenes, motions=sizes.eval_motions,
                                          seed=sizes.eval_seed,
                                          points_per_m2=sizes.eval_points_per_m2),
                              data, context, workers=1)
        counts = _split_counts(data)
        if not counts.get("test"):
            raise RuntimeError(f"the demo's test set has no test samples: {counts}")
        note["detail"] = (f"{sum(summary['accepted'].values())} samples, {counts['test']} "
                          f"in the test split, into {data}")
    with stages.stage("evaluate the shipped model on its test split") as note:
        evaluation = _evaluate(context, [shipped.path()], shipped.path(), data,
                               sizes.eval_samples, sizes.eval_apd_samples,
                               sizes.eval_plausibility_samples, sizes.eval_limit)
        note["detail"] = _eval_detail(evaluation)
    _print_table(context, evaluation,
                 f"of the shipped checkpoint (row {shipped.FOLDER.name!r}) on "
                 f"{sizes.eval_scenes} rooms: a small test set, so the figures are rough, FID "
                 "most (it needs hundreds of clips)")
    return evaluation


def _split_counts(data: Path) -> Counter[str]:
    from humanise.data import open_dataset

    return Counter(record.split for record in open_dataset(data).metadata())


def _evaluate(context: dict[str, Any], runs: list[Path], recognizer: Path, data: Path,
              samples: int, apd_samples: int, plausibility: int,
              limit: int | None) -> dict[str, Any]:
    """``humanise eval``'s evaluation on ``data``'s test split into ``DIR/eval``."""
    from humanise.eval.evaluate import evaluate
    from humanise.eval.runner import EvalOptions
    from humanise.eval.table import markdown

    metrics = Path(context["out"]) / "eval" / "metrics.json"
    options = EvalOptions(samples=samples, apd_samples=apd_samples,
                          plausibility_samples=min(plausibility, samples),
                          progress=_bars(context))
    report = evaluate(runs, options, metrics, data=data, split="test",
                      recognizer=recognizer, limit=limit)
    return {"metrics": str(metrics), "table": str(metrics.with_suffix(".md")),
            "cases": report["cases"], "samples": samples,
            "rows": table_rows(markdown(json.loads(metrics.read_text())))}


def _eval_detail(evaluation: dict[str, Any]) -> str:
    return (f"{evaluation['cases']} cases, {evaluation['samples']} samples each, into "
            f"{evaluation['metrics']}")


def _print_table(context: dict[str, Any], evaluation: dict[str, Any], caption: str) -> None:
    context["echo"]("\n".join(["", f"Table 2 (docs/metrics.md) {caption}:",
                               *evaluation["rows"], ""]))


def table_rows(text: str) -> list[str]:
    """The first Markdown table of ``text`` (``humanise.eval.table.markdown``'s Table 2:
    its header, the models' rows and the test data's)."""
    rows: list[str] = []
    for line in text.splitlines():
        if line.startswith("|"):
            rows.append(line)
        elif rows:
            break
    return rows


# ---------------------------------------------------------------------------------------------
# --full


def _number(value: Any) -> str:
    return f"{value:.3f}" if isinstance(value, int | float) else "?"


def _step(stages: Stages, out: Path, key: str, title: str, outputs: tuple[Path, ...],
          work: Callable[[], dict[str, Any]], describe: Callable[[dict[str, Any]], str]
          ) -> dict[str, Any]:
    """Run ``work`` as a stage unless an earlier run finished it: its summary is then in
    ``DIR/steps/KEY.json`` and its ``outputs`` are still there."""
    marker = out / "steps" / f"{key}.json"
    done: Any = None
    if marker.is_file() and all(p.exists() for p in outputs):
        try:
            done = json.loads(marker.read_text())
        except (OSError, ValueError, UnicodeDecodeError):
            done = None
    if isinstance(done, dict):
        stages.skip(title, f"done before ({marker}): {describe(done)}")
        return done
    with stages.stage(title) as note:
        summary = work()
        write_text_atomic(marker, json.dumps(summary, default=str, indent=1) + "\n")
        note["detail"] = describe(summary)
    return summary


def _full_pipeline(context: dict[str, Any], stages: Stages
                   ) -> tuple[Path, Path, dict[str, Any]]:
    from humanise import body
    from humanise.data.report import report
    from humanise.eval.recognizer import train_recognizer
    from humanise.synth.config import SynthConfig
    from humanise.train import presets
    from humanise.train.loop import train
    from humanise.train.pretrain_scene import pretrain_scene

    out: Path = context["out"]
    sizes: Scale = context["sizes"]
    bars = _bars(context)
    data, encoder, run_dir = out / "data", out / "runs" / "encoder", out / "runs" / sizes.preset
    affinity = getattr(os, "sched_getaffinity", None)  # Linux; elsewhere every CPU
    workers = max(1, min(4, len(affinity(0)) if affinity else os.cpu_count() or 1))
    base = presets.get(sizes.preset)

    def synth() -> dict[str, Any]:
        return _synthesize(SynthConfig(scenes=sizes.scenes, motions=sizes.motions,
                                       seed=sizes.seed, per_pair=sizes.per_pair,
                                       points_per_m2=sizes.points_per_m2),
                           data, context, workers)

    def qa() -> dict[str, Any]:
        result = report(data, body.load("anny"), progress=bars)
        return {"samples": result["samples"], "split": result["counts"]["split"]}

    def pretrain() -> dict[str, Any]:
        return pretrain_scene(data, encoder, base.model.scene, epochs=sizes.pretrain_epochs,
                              max_steps=sizes.pretrain_max_steps,
                              batch_size=sizes.pretrain_batch_size, progress=bars,
                              command=f"humanise demo --full --out {out}")

    def fit() -> dict[str, Any]:
        scene_cfg = dataclasses.replace(base.model.scene, pretrained=str(encoder))
        optim = dataclasses.replace(base.optim, epochs=sizes.epochs, max_steps=sizes.max_steps)
        config = dataclasses.replace(base, optim=optim,
                                     model=dataclasses.replace(base.model, scene=scene_cfg))
        return train(data, run_dir, config, resume=(run_dir / "last.json").is_file(),
                     progress=bars).as_dict()

    def recognise() -> dict[str, Any]:
        return train_recognizer(data, run_dir, epochs=sizes.recognizer_epochs, progress=bars)

    def assess() -> dict[str, Any]:
        return _evaluate(context, [run_dir], run_dir, data, sizes.full_samples,
                         sizes.full_apd_samples, sizes.full_plausibility_samples,
                         sizes.full_limit)

    _step(stages, out, "synth", f"synthesise the dataset ({sizes.scenes} rooms, "
          f"{sizes.motions} clips, {context['backend']} backend)", (data / "manifest.json",),
          synth, lambda s: f"{sum(s['accepted'].values())} samples into {data}")
    _step(stages, out, "report", "QA report (humanise data report)",
          (data / "report" / "report.json",), qa,
          lambda s: f"{s['samples']} samples, splits {s['split']}: {data / 'report'}")
    _step(stages, out, "pretrain", f"pre-train the scene encoder ({sizes.preset} preset)",
          (encoder / "encoder.json",), pretrain,
          lambda s: f"{s.get('steps')} steps, val accuracy "
                    f"{_number(s.get('val_accuracy'))}: {encoder}")
    _step(stages, out, "train", f"train the motion model ({sizes.preset} preset)",
          (run_dir / "model.json",), fit,
          lambda s: f"{s.get('steps')} steps, best val loss "
                    f"{_number(s.get('best_val'))}: {run_dir}")
    _step(stages, out, "recognizer", "train the action recogniser",
          (run_dir / "recognizer.json",), recognise,
          lambda s: f"val accuracy {s.get('val_accuracy')}, test accuracy "
                    f"{s.get('test_accuracy')}: {run_dir / 'recognizer.json'}")
    evaluation = _step(stages, out, "eval", "evaluate the run on its test split "
                       f"({sizes.full_limit or 'all'} cases)",
                       (out / "eval" / "metrics.json",), assess, _eval_detail)
    _print_table(context, evaluation,
                 f"of the new run (row {run_dir.name!r}); its data is smaller than "
                 "docs/results.md's, so its figures differ")
    return run_dir, run_dir, evaluation


def _final_message(summary: dict[str, Any], echo: Callable[[str], None]) -> None:
    """Where everything is, and the ``humanise view`` commands that open it."""
    lines = ["", f"Done in {duration(summary['seconds'])}. Everything is in "
             f"{summary['out']}:"]
    shown = [entry for entry in summary["scenes"] if entry["sentences"]]
    for entry in shown:
        sentences = entry["sentences"]
        lines.append(f"  {Path(sentences[0]['motion']).parent}: {len(sentences)} "
                     f"sentence{'' if len(sentences) == 1 else 's'} x {sentences[0]['k']} "
                     "samples (.npz motions, .mp4 videos, .png strips over the attention)")
    evaluation = summary["evaluation"]
    lines.append(f"  {evaluation['metrics']} and {evaluation['table']}: the evaluation")
    lines.append(f"  {Path(summary['out']) / 'summary.json'}: every file and stage time")
    if shown:
        lines += ["", "Open a motion in its room in the browser:"]
        for entry in shown:
            lines.append("  " + shlex.join(["humanise", "view", "--scene", entry["scene"],
                                            "--motion", entry["sentences"][0]["motion"]]))
        lines.append("  (any other .npz of those folders opens the same way)")
    echo("\n".join(lines))
