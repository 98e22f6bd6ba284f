"""``open_dataset(DIR)``: a synthesised dataset as a sequence of ``Record``s.

A record is the writer's ``Sample`` (sample_id, scene_id, action, text, target_object_id,
target_label, anchor_object_ids, relation, template, anchor_frame, source_motion_id,
num_frames) with the scene's ``split``, the placement ``T_scene_motion [4, 4]`` and the
``motion`` (a Motion in the scene frame); ``dataset.metadata()`` lists the ``Entry`` of every
record (the sample and its split) without reading a motion. Records come in a fixed order
(scenes, then motions, then samples, as in the manifest) whatever produced the dataset;
motions are read when a record is. ``dataset.scene(scene_id)`` returns the normalised Scene.
See docs/synthesis.md for the files.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, overload

import numpy as np

from humanise.data.format import (
    Sample,
    pairs,
    read_manifest,
    read_records,
    read_shard,
    scene_path,
    shard_path,
)
from humanise.motion.types import Motion
from humanise.scene.types import Scene


@dataclasses.dataclass(frozen=True)
class Entry(Sample):
    """A sample of the dataset with its scene's split."""

    split: str


@dataclasses.dataclass(frozen=True, eq=False)
class Record(Entry):
    """A sample with its placement and its motion, as ``dataset[i]`` returns it."""

    T_scene_motion: np.ndarray
    """``[4, 4]``: the motion's canonical frame in the scene frame."""
    motion: Motion
    """The placed motion, in the scene frame."""


class Dataset(Sequence[Record]):
    def __init__(self, root: Path, manifest: dict[str, Any],
                 index: list[tuple[Path, int, Entry]]):
        self.root = root
        self.manifest = manifest
        self._index = index

    def __len__(self) -> int:
        return len(self._index)

    @overload
    def __getitem__(self, i: int) -> Record: ...

    @overload
    def __getitem__(self, i: slice) -> list[Record]: ...

    def __getitem__(self, i: int | slice) -> Record | list[Record]:
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        path, k, meta = self._index[i]
        arrays = _shard_arrays(path)
        motion = Motion(fps=float(arrays["fps"]), trans=arrays["trans"][k],
                        global_orient=arrays["global_orient"][k],
                        body_pose=arrays["body_pose"][k], betas=arrays["betas"][k],
                        body_backend=str(arrays["body_backend"]), action=meta.action,
                        source={"motion_id": meta.source_motion_id,
                                "sample_id": meta.sample_id})
        return Record(**vars(meta), T_scene_motion=arrays["T_scene_motion"][k].copy(),
                      motion=motion)

    def __iter__(self) -> Iterator[Record]:
        for i in range(len(self)):
            yield self[i]

    def metadata(self) -> list[Entry]:
        """Every record without its arrays (cheap: no motion is read)."""
        return [meta for _, _, meta in self._index]

    def scene(self, scene_id: str) -> Scene:
        return _load_scene(scene_path(self.root, scene_id))

    @property
    def splits(self) -> dict[str, str]:
        return dict(self.manifest["splits"])


@functools.lru_cache(maxsize=8)
def _load_scene(path: Path) -> Scene:
    from humanise.scene import load_scene

    return load_scene(path)


@functools.lru_cache(maxsize=16)
def _shard_arrays(path: Path) -> dict[str, np.ndarray]:
    return read_shard(path)


def open_dataset(root: str | Path) -> Dataset:
    """A synthesised dataset (``humanise synth``'s folder), its samples indexed by split;
    a dataset still being written opens with the shards finished so far. ``UserError``
    for a folder without a readable manifest."""
    root = Path(root)
    manifest = read_manifest(root)
    index = []
    for scene_id, motion_id in pairs(manifest):
        split = manifest["splits"][scene_id]
        path = shard_path(root, scene_id, motion_id)
        if not path.exists():
            continue  # an unfinished run: its finished part is readable
        for k, record in enumerate(read_records(path)):
            index.append((path, k, Entry(**vars(record), split=split)))
    return Dataset(root, manifest, index)
