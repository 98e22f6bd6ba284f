"""Multi-step instructions (issue #21): "walk to the table, then sit on the sofa" as one
motion per sample, step after step.

The instruction is split into steps (``humanise.synth.instructions``); each step is
grounded in the scene and generated from the previous step's last frame
(``Generator.generate(start=...)``: sample i of a step continues sample i of the one
before), so each sample is one whole motion. A step's first frame is the previous step's
last, exactly; the joined motion keeps it once, so step i spans frames
``[first_frame, last_frame]`` and shares its first with the step before. Step i is
sampled with seed ``seed + i``. "it" in a step names the object the step before chose
("walk to the sofa and sit on it": "sit on the sofa").
"""

from __future__ import annotations

import dataclasses
import re
from typing import TYPE_CHECKING, Any

import numpy as np

from humanise.model.continuation import StartState
from humanise.model.generator import Generation, Generator, Step
from humanise.motion.types import Motion
from humanise.synth.instructions import split_instruction

if TYPE_CHECKING:
    from humanise.scene.types import Scene


def generate_steps(generator: Generator | Any, scene: Scene, text: str, k: int = 10,
                   frames: int = 60, seed: int = 0, start: StartState | None = None,
                   **options: Any) -> Generation:
    """k motions doing the steps of ``text`` one after the other, ``frames`` frames per
    step, by ``generator`` (a ``Generator``, or anything with its ``generate``): the
    ``Generation`` of the last step with the joined motions, its ``steps`` and, in its
    meta, every step's. One step: ``generator.generate`` as it is."""
    texts = split_instruction(text)
    if len(texts) == 1:  # as the generator is asked without steps (no start: none passed)
        started: dict[str, Any] = {} if start is None else {"start": start}
        return generator.generate(scene, text, k=k, frames=frames, seed=seed,
                                  **started, **options)
    parts: list[Generation] = []
    for number, step_text in enumerate(texts):
        if parts and parts[-1].target_object is not None:
            step_text = _it_named(step_text, parts[-1].target_object.label)
            texts[number] = step_text
        part = generator.generate(scene, step_text, k=k, frames=frames, seed=seed + number,
                                  start=start, **options)
        parts.append(part)
        start = StartState.from_motions(part.motions, -1)
    return _joined(text, texts, parts, seed)


def _it_named(text: str, label: str) -> str:
    """``text`` with the pronoun "it" as "the ``label``"."""
    return re.sub(r"\bit\b", f"the {label}", text, flags=re.IGNORECASE)


def _joined(text: str, texts: list[str], parts: list[Generation], seed: int) -> Generation:
    steps, first = [], 0
    for number, (step_text, part) in enumerate(zip(texts, parts, strict=True)):
        last = first + part.motions[0].num_frames - 1
        steps.append(Step(step_text, first, last, part.action, part.target_object,
                          [round(float(v), 4) for v in part.target_centre], seed + number))
        first = last
    motions = [_concatenated([part.motions[i] for part in parts], text, seed, i)
               for i in range(len(parts[0].motions))]
    final = parts[-1]
    meta = {**final.meta, "seed": seed, "frames": motions[0].num_frames,
            "frames_per_step": parts[0].motions[0].num_frames,
            "steps": [s.as_json() for s in steps]}
    return dataclasses.replace(final, text=text, motions=motions, meta=meta, steps=steps)


def _concatenated(pieces: list[Motion], text: str, seed: int, sample: int) -> Motion:
    """One sample's steps as one motion: each later step without its first frame (the
    previous step's last)."""
    def joined(field: str) -> np.ndarray:
        arrays = [getattr(m, field) for m in pieces]
        return np.concatenate([arrays[0]] + [a[1:] for a in arrays[1:]])

    last = pieces[-1]
    return Motion(fps=last.fps, trans=joined("trans"), global_orient=joined("global_orient"),
                  body_pose=joined("body_pose"), betas=pieces[0].betas,
                  body_backend=last.body_backend, action=last.action,
                  source={"generated": text, "seed": seed, "sample": sample,
                          "steps": len(pieces)})
