"""Multi-step instructions: "walk to the table, then sit on the sofa" as its steps.

A step ends at "then" (", then", "and then"), "after that", a semicolon, or an "and" or
a comma followed by a new verb phrase: one that starts with the first word of an action's
phrase in the registry ("walk", "sit", "open", ...). So "sit on the chair between the
table and the bed" stays one step ("and" is followed by "the bed") while "open the
cabinet and turn to the window" is two. A registered phrase that holds "and" itself
("turn and look at") is never split.
"""

from __future__ import annotations

import re
from functools import cache

from humanise.errors import UserError
from humanise.synth.actions import REGISTRY

# always a step boundary, wherever it stands
_ALWAYS = r"(?:,\s*|\s+)(?:and\s+then|then|after\s+that)\b,?|;"
# a boundary only when a new verb phrase follows
_MAYBE = r"\s+and\b|,"


@cache
def _verbs(actions: tuple[str, ...]) -> tuple[frozenset[str], tuple[str, ...]]:
    """The first words of the registered actions' phrases, and the phrases that hold
    " and " (never split inside)."""
    phrases = [p.lower() for name in actions for p in REGISTRY[name].all_phrases]
    return (frozenset(p.split()[0] for p in phrases),
            tuple(p for p in phrases if " and " in f" {p} "))


def split_instruction(text: str) -> list[str]:
    """The steps of ``text``, each stripped of spaces and end punctuation; one step when
    nothing separates it. A ``UserError`` names an empty step ("walk to the table, then")."""
    verbs, whole = _verbs(tuple(REGISTRY))
    protected = _protected_spans(text, whole)
    cuts: list[tuple[int, int]] = []
    for match in re.finditer(_ALWAYS, text, flags=re.IGNORECASE):
        cuts.append(match.span())
    for match in re.finditer(_MAYBE, text, flags=re.IGNORECASE):
        if any(a <= match.start() < b for a, b in protected):
            continue
        if any(a <= match.start() < b for a, b in cuts):
            continue
        following = text[match.end():].lstrip().split(maxsplit=1)
        if following and following[0].lower().strip(",.;") in verbs:
            cuts.append(match.span())
    steps, position = [], 0
    for start, end in sorted(cuts):
        if start < position:
            continue
        steps.append(text[position:start])
        position = end
    steps.append(text[position:])
    cleaned = [step.strip().strip(",.;").strip() for step in steps]
    if not text.strip():
        raise UserError("the instruction is empty")
    for number, step in enumerate(cleaned, 1):
        if not step:
            raise UserError(f"step {number} of {len(cleaned)} in {text!r} is empty")
    return cleaned


def _protected_spans(text: str, phrases: tuple[str, ...]) -> list[tuple[int, int]]:
    lowered = text.lower()
    spans = []
    for phrase in phrases:
        for match in re.finditer(rf"\b{re.escape(phrase)}\b", lowered):
            spans.append(match.span())
    return spans
