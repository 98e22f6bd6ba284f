"""What the evaluation runs on: cases of (scene, sentence, action, target), with the
ground-truth clip when they come from a dataset split.

Two sources:

- ``split_cases(DIR, "test")``: every sample of a dataset split, with its clip (cropped to
  the model's ``max_frames`` as in training, keeping the anchor frame);
- ``file_cases(FILE, scene)``: a cases file for a scene the model never trained on (the
  real living room of ``benchmarks/cases/``), without ground truth:

```json
{"format": "humanise.eval_cases", "version": 1, "scene": "living_room.glb",
 "frames": 90,
 "cases": [{"text": "sit on the sofa", "action": "sit", "target": "sofa"},
           {"text": "walk to the table", "action": "walk", "target": "table",
            "target_id": 7, "frames": 60}]}
```

``target`` is an object label of the scene; ``target_id`` picks one object when several
share the label (``humanise scene info GLB`` lists them). ``frames`` (per case or for all)
is the motion length to generate; the default is ``DEFAULT_FRAMES``.

A multi-step case lists its ``steps`` instead, each a case of its own (text, action,
target, target_id), generated together as one instruction (``humanise.model.steps``;
``frames`` per step) and judged step by step on each step's frames:

```json
{"steps": [{"text": "walk to the table", "action": "walk", "target": "table"},
           {"text": "sit on the sofa", "action": "sit", "target": "sofa"}], "frames": 60}
```
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from humanise.errors import UserError
from humanise.motion.types import Motion
from humanise.scene.surfaces import resting_on
from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions import REGISTRY, spec
from humanise.versioned import read_versioned

CASES_FORMAT, CASES_VERSION = "humanise.eval_cases", 1
DEFAULT_FRAMES = 90


@dataclass(frozen=True)
class Chain:
    """Where a case stands in a multi-step case: step ``index`` of the steps ``texts``."""

    chain_id: str
    index: int
    texts: tuple[str, ...]

    @property
    def instruction(self) -> str:
        """The steps as one instruction (a semicolon always splits)."""
        return "; ".join(self.texts)


@dataclass
class EvalCase:
    case_id: str
    scene: Scene
    text: str
    action: str
    target: SceneObject
    frames: int
    truth: Motion | None = None
    """The ground-truth clip in the scene frame (split cases only)."""
    floor_z: float = 0.0
    """The height of the floor the clip stands on (the placement's)."""
    relation: str | None = None
    """The sentence's spatial relation (``closest``, ``between``, ...; None: the target is
    named by its label alone, or unknown)."""
    chain: Chain | None = None
    """The multi-step case this case is a step of (None: a case of its own)."""

    @property
    def relation_family(self) -> str:
        """The relation's family (``humanise.synth.relations.FAMILIES``), or ``none``."""
        from humanise.synth.relations import FAMILIES

        return FAMILIES.get(self.relation or "", "none")

    @property
    def anchor_frame(self) -> int:
        """The frame the action is judged at (its spec's anchor: the first for stand up,
        else the last)."""
        return spec(self.action).anchor_frame(self.frames)

    @property
    def target_group(self) -> list[int]:
        """The target's id and the ids of the objects resting on it (a bed's pillows):
        touching them is contact with the target, as in the dataset's QA."""
        return [self.target.id, *resting_on(self.scene, self.target)]

    def seed(self, seed: int) -> int:
        """This case's sampling seed: from the run's seed and the case id only, so a case
        draws the same samples whatever else is evaluated (every step of a multi-step case
        draws from the case's own)."""
        key = self.case_id if self.chain is None else self.chain.chain_id
        return (seed * 1_000_003 + zlib.crc32(key.encode())) % (2**31)


def split_cases(root: Path, split: str, actions: tuple[str, ...], max_frames: int,
                limit: int | None = None) -> list[EvalCase]:
    """Every sample of ``split`` whose action is in ``actions`` (``limit``: that many,
    spread evenly over the split's order, so every scene and action keeps its share)."""
    from humanise.data import open_dataset

    dataset = open_dataset(root)
    wanted = [i for i, r in enumerate(dataset.metadata())
              if r.split == split and r.action in actions]
    if not wanted:
        raise UserError(f"the {split!r} split has no samples of {', '.join(actions)}", root)
    if limit is not None and limit < len(wanted):
        wanted = [wanted[int(i)] for i in np.linspace(0, len(wanted) - 1, limit).round()]
    cases = []
    for i in wanted:
        record = dataset[i]
        scene = dataset.scene(record.scene_id)
        motion: Motion = record.motion
        keep = spec(record.action).crop(motion.num_frames, max_frames)
        truth = Motion(fps=motion.fps, trans=motion.trans[keep],
                       global_orient=motion.global_orient[keep],
                       body_pose=motion.body_pose[keep], betas=motion.betas,
                       body_backend=motion.body_backend, action=motion.action,
                       source=motion.source)
        cases.append(EvalCase(
            case_id=record.sample_id, scene=scene, text=record.text,
            action=record.action, target=scene.object(record.target_object_id),
            frames=truth.num_frames, truth=truth,
            floor_z=float(record.T_scene_motion[2, 3]), relation=record.relation))
    return cases


def file_cases(path: Path, scene: Scene) -> list[EvalCase]:
    """The cases of a cases file (see the module doc) in ``scene``."""
    doc = read_versioned(path, CASES_FORMAT, CASES_VERSION, "cases file")
    entries = doc.get("cases")
    if not isinstance(entries, list) or not entries:
        raise UserError("the cases file lists no cases", path)
    default_frames = doc.get("frames", DEFAULT_FRAMES)
    cases = []
    for k, entry in enumerate(entries):
        where = f"case {k + 1}"
        if not isinstance(entry, dict) or "steps" not in entry:
            _check_entry(entry, where, path)
        frames = entry.get("frames", default_frames)
        if not isinstance(frames, int) or not 2 <= frames <= 600:
            raise UserError(f"{where}: frames {frames!r} (2 to 600)", path)
        if "steps" in entry:
            cases += _chain_cases(entry["steps"], scene, k, frames, where, path)
            continue
        target = _find_target(scene, entry, where, path)
        cases.append(EvalCase(case_id=f"{scene.scene_id}:{k}:{entry['text']}", scene=scene,
                              text=entry["text"], action=entry["action"], target=target,
                              frames=frames))
    return cases


def _check_entry(entry: object, where: str, path: Path) -> None:
    if not isinstance(entry, dict) or not all(isinstance(entry.get(key), str)
                                              for key in ("text", "action", "target")):
        raise UserError(f"{where}: needs text, action and target strings", path)
    if entry["action"] not in REGISTRY:
        raise UserError(f"{where}: unknown action {entry['action']!r} (one of "
                        f"{', '.join(REGISTRY)})", path)


def _chain_cases(steps: object, scene: Scene, k: int, frames: int, where: str, path: Path
                 ) -> list[EvalCase]:
    """The steps of a multi-step case, each a case of its own."""
    from humanise.synth.instructions import split_instruction

    if not isinstance(steps, list) or len(steps) < 2:
        raise UserError(f"{where}: steps must list two or more steps", path)
    for n, step in enumerate(steps, 1):
        _check_entry(step, f"{where}, step {n}", path)
        if len(split_instruction(step["text"])) != 1:
            raise UserError(f"{where}, step {n}: {step['text']!r} holds several steps; "
                            "give each its own", path)
    texts = tuple(step["text"] for step in steps)
    chain_id = f"{scene.scene_id}:{k}:" + " / ".join(texts)
    return [EvalCase(case_id=f"{chain_id}#{n}", scene=scene, text=step["text"],
                     action=step["action"],
                     target=_find_target(scene, step, f"{where}, step {n + 1}", path),
                     frames=frames, chain=Chain(chain_id, n, texts))
            for n, step in enumerate(steps)]


def _find_target(scene: Scene, entry: dict, where: str, path: Path) -> SceneObject:
    matches = [o for o in scene.objects if o.label == entry["target"].lower()]
    if "target_id" in entry:
        matches = [o for o in matches if o.id == entry["target_id"]]
    if not matches:
        labels = sorted({o.label for o in scene.objects})
        raise UserError(f"{where}: the scene has no {entry['target']!r}"
                        + (f" with id {entry['target_id']}" if "target_id" in entry else "")
                        + f" (it has: {', '.join(labels)})", path)
    if len(matches) > 1:
        ids = ", ".join(str(o.id) for o in matches)
        raise UserError(f"{where}: {len(matches)} objects are {entry['target']!r} (ids "
                        f"{ids}): add \"target_id\"", path)
    return matches[0]
