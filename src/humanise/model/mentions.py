"""Does a sentence name anything in the scene? (Checked before generating.)

A sentence names an object when it holds one of the object's names in the scene (its
label or a synonym that names nothing else there: ``humanise.scene.synonyms``), as a whole
word, singular or plural, after its leading action phrase ("take a seat on" names no
seat). "fly to the moon" names nothing; nor does "sit on the piano" in a room without one.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from humanise.scene.synonyms import names_in_scene


def named_labels(text: str, labels: Iterable[str]) -> list[str]:
    """The scene labels that ``text`` names, in the order of the scene's sorted labels."""
    text = _without_action_phrase(" ".join(text.lower().split()))
    found = []
    for label, names in names_in_scene(labels).items():
        pattern = r"\b(?:" + "|".join(re.escape(n) for n in names) + r")(?:s|es)?\b"
        if re.search(pattern, text):
            found.append(label)
    return found


def nothing_named(text: str, labels: Iterable[str], scene_id: str) -> str | None:
    """The one-line complaint when ``text`` names no object of the scene, else None."""
    labels = sorted({lab.lower() for lab in labels})
    if named_labels(text, labels):
        return None
    listed = ", ".join(labels) if labels else "no labelled objects"
    return (f"{text!r} names nothing in scene {scene_id!r} (it has: {listed}); "
            "name one of them, or generate anyway (--anyway; anyway=True)")


def _without_action_phrase(text: str) -> str:
    from humanise.synth.actions import REGISTRY

    phrases = [p for spec in REGISTRY.values() for p in spec.all_phrases]
    lead = max((p for p in phrases if text.startswith(p + " ")), key=len, default="")
    return text[len(lead):]
