"""The dataset's on-disk format, in one place: folder layout, manifest, shards, records.

```
DIR/manifest.json                      FORMAT, VERSION, config, scenes, motions, splits,
                                       pairs {scene: {motion: target ids | null}},
                                       usable_pairs, fitted_pairs, bad_inputs, complete
DIR/scenes/<scene_id>.npz              normalised scenes
DIR/motions/<motion_id>.npz            the source clips
DIR/prepared/<motion_id>.npz           each clip posed for alignment (derived)
DIR/shards/<scene_id>/<motion_id>.npz  the pair's K samples (``write_shard``)
```

``synth`` writes through this module and ``open_dataset`` reads through it; a manifest of
another format or version is refused with one line.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from humanise.errors import UserError
from humanise.io_utils import read_npz, write_npz
from humanise.versioned import read_versioned

FORMAT = "humanise.dataset"
VERSION = 2  # 2: per-scene pairs (fitted clips), targets hit per shard


@dataclasses.dataclass(frozen=True)
class Sample:
    """One aligned, annotated sample's metadata (its arrays live in the shard)."""

    sample_id: str
    scene_id: str
    action: str
    text: str
    target_object_id: int
    target_label: str
    anchor_object_ids: tuple[int, ...]
    relation: str | None
    template: str
    anchor_frame: int
    source_motion_id: str
    num_frames: int

    def as_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["anchor_object_ids"] = list(self.anchor_object_ids)
        return out

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Sample:
        return cls(**{**values, "anchor_object_ids": tuple(values["anchor_object_ids"])})


def manifest_path(root: Path) -> Path:
    return Path(root) / "manifest.json"


def scene_path(root: Path, scene_id: str) -> Path:
    return Path(root) / "scenes" / f"{scene_id}.npz"


def motion_path(root: Path, motion_id: str) -> Path:
    return Path(root) / "motions" / f"{motion_id}.npz"


def prepared_path(root: Path, motion_id: str) -> Path:
    return Path(root) / "prepared" / f"{motion_id}.npz"


def shard_path(root: Path, scene_id: str, motion_id: str) -> Path:
    return Path(root) / "shards" / scene_id / f"{motion_id}.npz"


def pairs(manifest: dict[str, Any]) -> list[tuple[str, str]]:
    """Every (scene, motion) pair of the dataset, in manifest order."""
    return [(s, m) for s in manifest["scenes"] for m in manifest["pairs"][s]]


def read_manifest(root: Path) -> dict[str, Any]:
    path = manifest_path(root)
    if not path.is_file():
        raise UserError("not a humanise dataset: no manifest.json", root)
    manifest = read_versioned(path, FORMAT, VERSION, "humanise dataset manifest",
                              hint="synthesise it again")
    for key in ("scenes", "motions", "splits", "pairs"):
        if key not in manifest:
            raise UserError(f"manifest has no {key!r}", path)
    return manifest


def write_shard(path: Path, samples: list[tuple[Any, Sample]], stats: dict) -> None:
    """Write a pair's samples (placements with ``.motion`` in the scene frame and
    ``.T_scene_motion``) and its stats, atomically."""
    arrays: dict[str, np.ndarray] = {
        "records_json": np.array(json.dumps([s.as_dict() for _, s in samples], sort_keys=True)),
        "stats_json": np.array(json.dumps(stats, sort_keys=True)),
    }
    if samples:
        motions = [p.motion for p, _ in samples]
        arrays.update({
            "trans": np.stack([m.trans for m in motions]).astype(np.float32),
            "global_orient": np.stack([m.global_orient for m in motions]).astype(np.float32),
            "body_pose": np.stack([m.body_pose for m in motions]).astype(np.float32),
            "betas": np.stack([m.betas for m in motions]).astype(np.float32),
            "T_scene_motion": np.stack([p.T_scene_motion for p, _ in samples]),
            "fps": np.array(float(motions[0].fps)),
            "body_backend": np.array(motions[0].body_backend),
        })
    write_npz(path, arrays)


REPAIR = "run the same synth command again to rewrite it"


def read_shard(path: Path, keys: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """A shard's arrays (``keys`` only when given); one line naming a broken shard."""
    try:
        arrays = read_npz(path, "dataset shard", keys=keys)
    except UserError as err:
        reason = str(err).removeprefix(f"{path}: ")
        raise UserError(f"broken shard ({reason}); {REPAIR}", path) from None
    missing = [k for k in (keys or ("records_json", "stats_json")) if k not in arrays]
    if missing:
        raise UserError(f"broken shard: no {', '.join(missing)}; {REPAIR}", path)
    return arrays


def _read_json(path: Path, key: str) -> Any:
    try:
        return json.loads(str(read_shard(path, (key,))[key]))
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise UserError(f"broken shard: unreadable {key} ({err}); {REPAIR}", path) from None


def checksum(path: Path) -> str:
    """The CRC-32 of a file's bytes, as the manifest's ``checksums`` keep it for shards."""
    import zlib

    crc = 0
    with open(path, "rb") as f:
        while chunk := f.read(1 << 20):
            crc = zlib.crc32(chunk, crc)
    return f"{crc:08x}"


def shard_ok(path: Path, expected: str | None = None) -> bool:
    """Whether a shard is whole: its checksum is the recorded one, or, when none was
    recorded (an interrupted run), every member of the archive reads back with its CRC."""
    import zipfile

    try:
        if expected is not None:
            return checksum(path) == expected
        with zipfile.ZipFile(path) as archive:
            return archive.testzip() is None
    except (OSError, zipfile.BadZipFile, EOFError, ValueError):
        return False


def read_stats(path: Path) -> dict:
    return _read_json(path, "stats_json")


def read_records(path: Path) -> list[Sample]:
    return [Sample.from_dict(r) for r in _read_json(path, "records_json")]
