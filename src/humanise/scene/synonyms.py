"""Other names of object categories: the one table that training paraphrases, cases files
and the generator's "does the sentence name anything here?" check read.

A synonym may be a broader name ("chair" for an armchair, "table" for a desk); such a name
refers to the object only in a scene where it names nothing else: ``names_in_scene`` keeps
a name for a label only when no other label of the scene is called the same.
"""

from __future__ import annotations

from collections.abc import Iterable

SYNONYMS: dict[str, tuple[str, ...]] = {
    "sofa": ("couch", "settee"),
    "armchair": ("easy chair", "chair"),
    "chair": ("desk chair",),
    "stool": ("bar stool",),
    "bookshelf": ("bookcase", "book shelf", "shelves"),
    "table": ("desk",),
    "desk": ("writing desk", "table"),
    "coffee table": ("low table", "table"),
    "end table": ("side table", "table"),
    "nightstand": ("bedside table", "night stand"),
    "cabinet": ("cupboard",),
    "refrigerator": ("fridge",),
    "trash can": ("bin", "garbage can", "wastebasket"),
    "television": ("tv",),
    "tv stand": ("tv table", "media console"),
    "table lamp": ("lamp",),
    "bed": ("mattress",),
    "sink": ("basin",),
    "box": ("crate",),
}


def synonyms(label: str) -> tuple[str, ...]:
    """The other names of ``label`` (none for an unknown one)."""
    return SYNONYMS.get(label.lower(), ())


def names_in_scene(labels: Iterable[str]) -> dict[str, tuple[str, ...]]:
    """label -> its own name and the synonyms that name no other label of the scene."""
    labels = sorted({lab.lower() for lab in labels})
    claims: dict[str, set[str]] = {}
    for label in labels:
        for name in (label, *synonyms(label)):
            claims.setdefault(name, set()).add(label)
    return {label: tuple(n for n in (label, *synonyms(label))
                         if n == label or claims[n] == {label}) for label in labels}
