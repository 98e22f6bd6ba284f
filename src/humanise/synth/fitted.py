"""Procedural clips fitted to the objects they are aligned to (``--motions procedural:N``).

A procedural clip is parametric, so instead of drawing a seat height and hoping some seat
in some room matches it within the 5 cm contact tolerance, every usable target of every
action gets clips made for it: sit and stand up on its seat height, lie down on its lying
surface's height, walk with an approach that fits the free floor in front of it (each
action's spec says how: ``humanise.synth.actions``). The fitted values are binned, so clips
are shared between rooms: a clip is
``<action>_<bin>_<variant>`` (``sit_h046_03``: seat 0.46 m, style variant 3 of ``POOL``),
its style (speed, lean, arm swing, body shape, ...) drawn from (seed, action, bin, variant).

Per scene and action, ``N`` clips (``weight N`` for an action whose targets only some
rooms have: lie down's ``ActionSpec.weight`` is 2) are spread over the
usable targets in a random order, and every usable target gets at least one (except for
jump up and turn to, which suit nearly every object: ``ActionSpec.every_target``). Two
targets of a
room that share a bin get different variants, so each (scene, clip) pair aims at its own
targets.
"""

from __future__ import annotations

import dataclasses
import zlib
from collections import defaultdict

import numpy as np

from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions import REGISTRY, spec

POOL = 16  # style variants per bin


@dataclasses.dataclass(frozen=True)
class Fit:
    action: str
    bin: str  # "h046" (a height in cm) or "s5" (steps): the action spec's ``fit``

    def style(self) -> dict[str, float | int | str]:
        """The style values the bin fixes (the rest is drawn from the clip's seed)."""
        return spec(self.action).style(self.bin)


def fit(scene: Scene, target: SceneObject, action: str, free_run: float) -> Fit | None:
    """The bin of clips fitted to ``target`` for ``action``, or None when no procedural clip
    can use it (a seat outside the heights the generator makes). ``free_run``: how far one
    can walk straight towards the target (``OpenFloor.free_approach``)."""
    bin_ = spec(action).fit(scene, target, free_run)
    return None if bin_ is None else Fit(action, bin_)


@dataclasses.dataclass
class OpenFloor:
    """A room's floor on a ``cell`` grid: where the floor is, and how many points of
    something a person would walk into (5 cm to 1.8 m high) each cell holds."""

    origin: np.ndarray
    cell: float
    floor: np.ndarray  # [X, Y] bool
    obstacles: np.ndarray  # [X, Y] point counts

    @classmethod
    def of(cls, scene: Scene, cell: float = 0.1) -> OpenFloor:
        """The floor as alignment sees it (labelled, or the fitted plane of a bare scan)."""
        from humanise.synth.align import floor_and_solid

        on_floor = ~floor_and_solid(scene)[1]
        origin = scene.points[:, :2].min(axis=0)
        shape = tuple(np.ceil((scene.points[:, :2].max(axis=0) - origin) / cell).astype(int) + 1)
        floor = np.zeros(shape, dtype=bool)
        idx = cls._cells(scene.points[on_floor], origin, cell)
        floor[idx[:, 0], idx[:, 1]] = True
        return cls(origin, cell, floor, cls._counts(scene, ~on_floor, origin, cell, shape))

    @staticmethod
    def _cells(points: np.ndarray, origin: np.ndarray, cell: float) -> np.ndarray:
        return np.floor((points[:, :2] - origin) / cell).astype(int)

    @classmethod
    def _counts(cls, scene: Scene, mask: np.ndarray, origin: np.ndarray, cell: float,
                shape: tuple[int, ...]) -> np.ndarray:
        z = scene.points[:, 2]
        idx = cls._cells(scene.points[mask & (z > 0.05) & (z < 1.8)], origin, cell)
        counts = np.zeros(shape, dtype=np.int64)
        np.add.at(counts, (idx[:, 0], idx[:, 1]), 1)
        return counts

    def free_approach(self, scene: Scene, target: SceneObject, directions: int = 24,
                      reach: float = 4.0) -> float:
        """The longest straight walk that ends beside ``target`` over open floor: from
        0.3 m outside its footprint, rays go out in ``directions`` directions until they
        leave the floor or meet an obstacle that is not the target."""
        own = self._counts(scene, scene.instance_ids == target.id, self.origin, self.cell,
                           self.floor.shape)
        walkable = self.floor & (self.obstacles - own == 0)
        c, s = np.cos(target.yaw), np.sin(target.yaw)
        rot = np.array([[c, -s], [s, c]])
        half = np.maximum(target.size[:2] / 2.0, 0.02)
        angles = np.linspace(0, 2 * np.pi, directions, endpoint=False)
        local = np.stack([np.cos(angles), np.sin(angles)], axis=-1)  # [D, 2]
        edge = local / np.max(np.abs(local) / half, axis=-1, keepdims=True)
        start = (edge + 0.3 * local) @ rot.T + target.center[:2]
        way = local @ rot.T
        runs = np.arange(0.0, reach, self.cell / 2)  # [R]
        where = start[:, None] + way[:, None] * runs[None, :, None]  # [D, R, 2]
        idx = np.floor((where - self.origin) / self.cell).astype(int)
        inside = ((idx >= 0) & (idx < np.array(walkable.shape))).all(axis=-1)
        ok = np.zeros(inside.shape, dtype=bool)
        ok[inside] = walkable[idx[inside][:, 0], idx[inside][:, 1]]
        blocked = ~ok
        first = np.where(blocked.any(axis=1), blocked.argmax(axis=1), len(runs))
        return float(runs[np.maximum(first - 1, 0)].max() if first.max() > 0 else 0.0)


def clip_seed(seed: int, fitted: Fit, variant: int) -> int:
    """The style seed of a fitted clip: (seed, action, bin, variant), never worker order."""
    key = zlib.crc32(f"{fitted.action}:{fitted.bin}".encode())
    return int(np.random.SeedSequence([int(seed), key, int(variant)]).generate_state(1)[0])


@dataclasses.dataclass(frozen=True)
class PlannedClip:
    motion_id: str
    origin: str  # "fitted:<action>:<bin>:<variant>:<style seed>"
    targets: tuple[int, ...]


@dataclasses.dataclass(frozen=True)
class ScenePlan:
    clips: list[PlannedClip]
    usable: dict[str, int]  # usable (target, action) pairs per action
    fitted: dict[str, int]  # ... of them with a fitted clip


def plan_scene(scene: Scene, seed: int, per_action: int,
               actions: tuple[str, ...] | None = None) -> ScenePlan:
    """The fitted clips of one scene and the targets each aims at (see the module doc)."""
    actions = tuple(REGISTRY) if actions is None else actions
    rng = np.random.default_rng([int(seed), zlib.crc32(scene.scene_id.encode())])
    clips: dict[str, tuple[str, list[int]]] = {}
    counts: dict[str, dict[str, int]] = {"usable": {}, "fitted": {}}
    runs: dict[int, float] = {}
    open_floor = (OpenFloor.of(scene) if any(spec(a).uses_free_run for a in actions)
                  else None)
    for action in actions:
        rules = spec(action)
        fits = []
        targets = [obj for obj in scene.objects if rules.usable(obj)]
        for obj in targets:
            if open_floor is not None and rules.uses_free_run and obj.id not in runs:
                runs[obj.id] = open_floor.free_approach(scene, obj)
            f = fit(scene, obj, action, runs.get(obj.id, 0.0))
            if f is not None:
                fits.append((obj, f))
        counts["usable"][action], counts["fitted"][action] = len(targets), len(fits)
        if not fits:
            continue
        order = rng.permutation(len(fits))
        taken: defaultdict[str, set[int]] = defaultdict(set)
        count = per_action * rules.weight
        chosen = [fits[int(order[j % len(fits)])]
                  for j in range(max(count, len(fits)) if rules.every_target else count)]
        # the pairs a fitted clip was made for: all of them, or the few drawn
        counts["fitted"][action] = len({obj.id for obj, _ in chosen})
        for obj, f in chosen:
            free = [k for k in range(POOL) if k not in taken[f.bin]]
            variant = int(free[rng.integers(len(free))]) if free else int(rng.integers(POOL))
            taken[f.bin].add(variant)
            motion_id = f"{action}_{f.bin}_{variant:02d}"
            origin = f"fitted:{action}:{f.bin}:{variant}:{clip_seed(seed, f, variant)}"
            clips.setdefault(motion_id, (origin, []))[1].append(int(obj.id))
    planned = [PlannedClip(m, origin, tuple(ids)) for m, (origin, ids) in clips.items()]
    return ScenePlan(planned, counts["usable"], counts["fitted"])
