"""Scene specs, the strings every command takes for a scene: a path (ScanNet folder,
``.glb``/``.gltf``, our ``.npz``), ``procedural:SEED`` for one generated room, and, where
a command takes many rooms (synthesis), ``procedural:N`` (seeds 0 to N - 1) or
``procedural:A-B`` (seeds A to B).

They live here, below every layer that reads them (synthesis, evaluation, the viewer,
the CLI), so none of those imports another for them.
"""

from __future__ import annotations

import re
from pathlib import Path

from humanise.errors import UserError
from humanise.scene.types import Scene

PROCEDURAL_PREFIX = "procedural:"
_COUNT = re.compile(r"^procedural:(\d+)$")
_RANGE = re.compile(r"^procedural:(\d+)-(\d+)$")


def procedural_seeds(spec: str) -> range | None:
    """The seeds of a many-room spec: ``procedural:N`` -> 0 .. N - 1,
    ``procedural:A-B`` -> A .. B; None for anything else (a path)."""
    count = _COUNT.match(spec)
    if count:
        return range(int(count.group(1)))
    ranged = _RANGE.match(spec)
    if ranged:
        first, last = int(ranged.group(1)), int(ranged.group(2))
        if last < first:
            raise UserError(f"procedural:{first}-{last}: the last seed is before the first")
        return range(first, last + 1)
    return None


def load_scene_spec(spec: str | Path, points_per_m2: float | None = None) -> Scene:
    """A scene from a path (ScanNet folder, .glb/.gltf, .npz) or ``procedural:SEED``.

    ``points_per_m2`` sets the sampling density of a procedural scene (default: the
    generator's own).
    """
    text = str(spec)
    if text.startswith(PROCEDURAL_PREFIX):
        from humanise.scene.rooms import procedural

        seed_text = text[len(PROCEDURAL_PREFIX):]
        if not seed_text.isdigit():
            raise UserError(f"bad scene {text!r}: expected procedural:SEED with a seed of 0 "
                            "or more")
        seed = int(seed_text)
        if points_per_m2 is None:
            return procedural(seed)
        return procedural(seed, points_per_m2=points_per_m2)
    from humanise.scene import load

    return load(Path(text))
