"""The project's motion format: one ``.npz`` file, no pickled objects.

| key | shape, dtype | meaning |
|---|---|---|
| `format` | `()` str | `"humanise.motion"` |
| `format_version` | `()` int | 1 |
| `fps` | `()` float64 | frames per second (30 after import) |
| `trans` | `[T,3]` float32 | pelvis offset from its rest position, metres, z-up |
| `global_orient` | `[T,3]` float32 | pelvis rotation, axis-angle |
| `body_pose` | `[T,21,3]` float32 | joints 1..21 relative to their parents, axis-angle |
| `betas` | `[S]` float32 | body shape in the parameters of `body_backend` |
| `body_backend` | `()` str | `anny` or `smplx` |
| `action` | `()` str | `walk`, `sit`, `stand_up`, `lie_down`, another id, or empty |
| `source_json` | `()` str | provenance and generator settings as JSON |

A file may hold K samples of one length (e.g. K generated motions for one sentence): then
`trans`, `global_orient`, `body_pose` and `betas` have a leading `[K]` axis, `num_samples`
is K, `action` is `[K]` and `source_json` is a JSON list. `load_motions` reads either kind
as a list; `load_motion` reads a one-sample file (or sample `index` of a K-sample file).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from humanise.body import BACKENDS
from humanise.body.skeleton import NUM_BODY_JOINTS
from humanise.errors import UserError
from humanise.io_utils import Fields, Shape, atomic_path, read_npz
from humanise.motion.types import MAX_POSE_VALUE, Motion, check_fps

FORMAT = "humanise.motion"
FORMAT_VERSION = 1
_REQUIRED = ("format_version", "fps", "trans", "global_orient", "body_pose", "betas")
_POSE_SHAPES: dict[str, Shape] = {"trans": ("T", 3), "global_orient": ("T", 3),
                                  "body_pose": ("T", NUM_BODY_JOINTS, 3), "betas": ("S",)}
_MAX_SAMPLES = 100_000


def save_motion(motion: Motion, path: str | Path) -> Path:
    path = Path(path)
    _write(path, _arrays(motion))
    return path


def save_motions(motions: list[Motion], path: str | Path,
                 extra: dict[str, np.ndarray] | None = None) -> Path:
    """Write K motions of one length, fps and body backend into one file; ``extra``
    arrays (e.g. a generation's predicted target) are stored beside them."""
    path = Path(path)
    if not motions:
        raise ValueError("save_motions needs at least one motion")
    first = motions[0]
    if any(m.num_frames != first.num_frames or m.fps != first.fps
           or m.body_backend != first.body_backend for m in motions):
        raise ValueError("save_motions needs motions of one length, fps and body backend")
    per = [_arrays(m) for m in motions]
    arrays = dict(per[0])
    for key in ("trans", "global_orient", "body_pose", "betas", "action"):
        arrays[key] = np.stack([a[key] for a in per])
    arrays["source_json"] = np.array(json.dumps([m.source for m in motions], sort_keys=True))
    arrays["num_samples"] = np.array(len(motions))
    for key, value in (extra or {}).items():
        if key in arrays:
            raise ValueError(f"extra array {key!r} would replace a motion field")
        arrays[key] = value
    _write(path, arrays)
    return path


def _write(path: Path, arrays: dict[str, np.ndarray]) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)  # type: ignore[arg-type]


def _arrays(motion: Motion) -> dict[str, np.ndarray]:
    return {
        "format": np.array(FORMAT),
        "format_version": np.array(FORMAT_VERSION),
        "fps": np.array(float(motion.fps)),
        "trans": motion.trans.astype(np.float32),
        "global_orient": motion.global_orient.astype(np.float32),
        "body_pose": motion.body_pose.astype(np.float32),
        "betas": motion.betas.astype(np.float32),
        "body_backend": np.array(motion.body_backend),
        "action": np.array(motion.action or ""),
        "source_json": np.array(json.dumps(motion.source, sort_keys=True)),
    }


def is_humanise_motion(path: str | Path) -> bool:
    """Whether ``path`` is a motion in the project's format (not, e.g., an AMASS file);
    ``UserError`` when it is not a readable ``.npz`` archive at all."""
    arrays = read_npz(path, "motion file", keys=("format",), skip_pickled=True)
    tag = arrays.get("format")
    return tag is not None and tag.dtype.kind == "U" and tag.shape == () and str(tag) == FORMAT


def load_motion(path: str | Path, index: int = 0) -> Motion:
    """Read a motion written by ``save_motion`` (or sample ``index`` of ``save_motions``)."""
    motions = load_motions(path)
    if not 0 <= index < len(motions):
        raise UserError(f"sample index {index} out of range: the file holds {len(motions)}",
                        path)
    return motions[index]


def load_motions(path: str | Path) -> list[Motion]:
    """All samples in a motion file, as a list (one element for a one-sample file); every
    field is checked (see the table)."""
    path = Path(path)
    fields = Fields(read_npz(path, "motion file"), path, "humanise motion")
    fields.require(_REQUIRED)
    if fields.text("format", FORMAT) != FORMAT:
        raise fields.error("format", f"is not {FORMAT!r}")
    version = int(fields.scalar("format_version", "integer"))
    if version != FORMAT_VERSION:
        raise UserError(f"motion format version {version}, this humanise reads version "
                        f"{FORMAT_VERSION}", path)
    fps = check_fps(float(fields.scalar("fps")), "field 'fps':", path)
    backend = fields.text("body_backend", "anny")
    if backend not in BACKENDS:
        raise fields.error("body_backend", f"is {backend!r}, expected one of "
                                           f"{', '.join(BACKENDS)}")
    count = _sample_count(fields)
    lead: tuple[str, ...] = ("K",) if fields.has("num_samples") else ()
    arrays = {key: fields.array(key, lead + shape, low=-MAX_POSE_VALUE, high=MAX_POSE_VALUE)
              for key, shape in _POSE_SHAPES.items()}
    if fields.dim("T") == 0:
        raise UserError("the clip has no frames", path)
    actions = _per_sample_actions(fields, lead, count)
    sources = _per_sample_sources(fields, lead, count)

    def sample(key: str, k: int) -> np.ndarray:
        return arrays[key][k] if lead else arrays[key]

    return [Motion(fps=fps, trans=sample("trans", k), global_orient=sample("global_orient", k),
                   body_pose=sample("body_pose", k), betas=sample("betas", k),
                   body_backend=backend, action=actions[k] or None, source=sources[k])
            for k in range(count)]


def _sample_count(fields: Fields) -> int:
    if not fields.has("num_samples"):
        return 1
    count = int(fields.scalar("num_samples", "integer", low=1, high=_MAX_SAMPLES))
    fields.dims["K"] = count  # the per-sample arrays must have this many rows
    return count


def _per_sample_actions(fields: Fields, lead: tuple[str, ...], count: int) -> list[str]:
    if not fields.has("action"):
        return [""] * count
    actions = fields.array("action", lead, "text")
    return [str(a) for a in actions] if lead else [str(actions)]


def _per_sample_sources(fields: Fields, lead: tuple[str, ...],
                        count: int) -> list[dict[str, Any]]:
    if not fields.has("source_json"):
        return [{} for _ in range(count)]
    try:
        sources = json.loads(fields.text("source_json"))
    except (ValueError, RecursionError) as error:  # ValueError: JSON errors, huge ints
        raise fields.error("source_json", f"is not JSON ({error})") from None
    if not lead:
        sources = [sources]
    if not (isinstance(sources, list) and len(sources) == count
            and all(isinstance(s, dict) or s is None for s in sources)):
        raise fields.error("source_json", "is not a JSON object (a list of one per sample "
                                          "in a file of several)")
    return [s or {} for s in sources]
