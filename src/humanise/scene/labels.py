"""Object categories: NYU40 classes and the mapping from fine categories to them.

Scenes keep two names per object: the fine ``label`` that sentences use ("armchair",
"coffee table", "tv stand") and its NYU40 class (``chair``, ``table``, ``otherfurniture``),
as ScanNet and HUMANISE do. Unknown categories map to ``otherprop``.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from humanise.errors import UserError

NYU40_NAMES: tuple[str, ...] = (
    "wall", "floor", "cabinet", "bed", "chair", "sofa", "table", "door", "window", "bookshelf",
    "picture", "counter", "blinds", "desk", "shelves", "curtain", "dresser", "pillow", "mirror",
    "floor mat", "clothes", "ceiling", "books", "refrigerator", "television", "paper", "towel",
    "shower curtain", "box", "whiteboard", "person", "nightstand", "toilet", "sink", "lamp",
    "bathtub", "bag", "otherstructure", "otherfurniture", "otherprop",
)
NYU40_IDS: dict[str, int] = {name: i + 1 for i, name in enumerate(NYU40_NAMES)}
UNLABELLED = 0  # semantic id of points that belong to no class

SHELL_LABELS = frozenset({"wall", "walls", "floor", "floors", "ceiling", "ceilings",
                          "base board", "baseboard", "baseboards", "skirting board"})
"""Labels of the room's shell, which a label map may leave outside NYU40's wall, floor and
ceiling classes (the real living room's "walls" and "base board" map to otherprop)."""
WALL_LABELS = SHELL_LABELS - {"floor", "floors", "ceiling", "ceilings"}


def is_wall(label: str, nyu40: int) -> bool:
    """Whether an object is a wall of the room (by its class or its label)."""
    return nyu40 == NYU40_IDS["wall"] or label.strip().lower() in WALL_LABELS

# Fine categories of the procedural scenes and common synonyms, with their NYU40 classes
# (following ScanNet's raw-category mapping).
FINE_TO_NYU40: dict[str, str] = {
    "armchair": "chair", "office chair": "chair", "sofa chair": "chair", "stool": "otherprop",
    "couch": "sofa", "coffee table": "table", "end table": "table", "side table": "table",
    "dining table": "table", "kitchen cabinet": "cabinet", "trash can": "otherfurniture",
    "tv stand": "otherfurniture", "tv": "television", "ottoman": "otherfurniture",
    "bookcase": "bookshelf", "fridge": "refrigerator", "night stand": "nightstand",
    "curtains": "curtain", "rug": "floor mat", "carpet": "floor mat",
}


def _read_tsv(path: Path) -> dict[str, object]:
    with path.open(newline="") as handle:
        rows = list(csv.DictReader(handle, delimiter="\t"))
    if rows and not {"raw_category", "nyu40class"} <= set(rows[0]):
        raise KeyError("needs the columns raw_category and nyu40class")
    return {str(row["raw_category"]): row["nyu40class"] for row in rows}


def _read_json(path: Path) -> dict[str, object]:
    mapping = json.loads(path.read_text())
    if not isinstance(mapping, dict):
        raise ValueError("expected a JSON object")
    return mapping


def _class_name(value: object) -> str | None:
    """A NYU40 class name from a label map's value (a name or an id), None if unknown."""
    if isinstance(value, str) and value in NYU40_IDS:
        return value
    if type(value) is int and 1 <= value <= len(NYU40_NAMES):
        return NYU40_NAMES[value - 1]
    return None


def nyu40_id(name: str) -> int:
    return NYU40_IDS[name]


def nyu40_name(class_id: int) -> str:
    return "unlabelled" if class_id == UNLABELLED else NYU40_NAMES[class_id - 1]


class LabelMap:
    """Fine category -> NYU40 class, from the built-in table plus an optional user file.

    The file may be ScanNet's ``scannetv2-labels.combined.tsv`` (columns ``raw_category`` and
    ``nyu40class``) or a JSON object ``{"raw category": "nyu40 name", ...}``; its entries take
    precedence over the built-in ones. ``rename`` maps node or category names onto other
    fine categories first (for glTF scenes whose node names are not categories).
    """

    def __init__(self, mapping: dict[str, str] | None = None,
                 rename: dict[str, str] | None = None) -> None:
        self._mapping = {**FINE_TO_NYU40, **{k.lower(): v for k, v in (mapping or {}).items()}}
        self._rename = {k.lower(): v for k, v in (rename or {}).items()}

    @classmethod
    def from_file(cls, path: str | Path | None, rename: dict[str, str] | None = None) -> LabelMap:
        """The map in a ScanNet ``.tsv`` or a ``.json`` file (values: NYU40 class names, or
        their ids 1-40); ``UserError`` naming the file for anything else."""
        if path is None:
            return cls(rename=rename)
        path = Path(path)
        if not path.is_file():
            raise UserError("label map not found", path)
        try:
            raw = _read_tsv(path) if path.suffix.lower() == ".tsv" else _read_json(path)
        except OSError as error:
            raise UserError(f"cannot read label map ({error.strerror or error})", path) from None
        except (KeyError, ValueError, UnicodeDecodeError, RecursionError) as error:
            raise UserError(f"malformed label map ({error})", path) from None
        mapping = {key: _class_name(value) for key, value in raw.items()}
        unknown = sorted({repr(raw[k]) for k, v in mapping.items() if v is None})
        if unknown:
            raise UserError(f"label map names unknown NYU40 classes: {', '.join(unknown[:5])}",
                            path)
        return cls({k: v for k, v in mapping.items() if v is not None}, rename)

    def fine(self, name: str) -> str:
        """The fine category for a raw name (after ``rename``), lower case."""
        name = name.strip().lower()
        return self._rename.get(name, name).lower()

    def nyu40(self, fine: str) -> int:
        fine = fine.lower()
        if fine in self._mapping:
            return NYU40_IDS[self._mapping[fine]]
        return NYU40_IDS.get(fine, NYU40_IDS["otherprop"])
