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
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from humanise.errors import UserError
from humanise.io_utils import atomic_path
from humanise.motion.types import Motion

FORMAT = "humanise.motion"
FORMAT_VERSION = 1
_REQUIRED = ("format_version", "fps", "trans", "global_orient", "body_pose", "betas")


def save_motion(motion: Motion, path: str | Path) -> Path:
    path = Path(path)
    _write(path, _arrays(motion))
    return path


def save_motions(motions: list[Motion], path: str | Path) -> Path:
    """Write K motions of one length, fps and body backend into one file."""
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


def open_npz(path: Path) -> Any:
    """An .npz opened without pickle; a missing or unreadable file is a UserError."""
    if not path.is_file():
        raise UserError("no such file", path)
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        raise UserError(f"not a readable .npz file ({err})", path) from None


def is_humanise_motion(path: str | Path) -> bool:
    """Whether ``path`` is a motion in the project's format (not, e.g., an AMASS file)."""
    with open_npz(Path(path)) as data:
        return "format" in data.files and str(data["format"]) == FORMAT


def load_motion(path: str | Path, index: int = 0) -> Motion:
    """Read a motion written by ``save_motion`` (or sample ``index`` of ``save_motions``)."""
    motions = load_motions(path)
    if not 0 <= index < len(motions):
        raise UserError(f"sample index {index} out of range: the file holds {len(motions)}",
                        path)
    return motions[index]


def load_motions(path: str | Path) -> list[Motion]:
    """All samples in a motion file, as a list (one element for a one-sample file)."""
    path = Path(path)
    with open_npz(path) as data:
        missing = [k for k in _REQUIRED if k not in data.files]
        if missing:
            raise UserError(f"not a humanise motion file: missing {', '.join(missing)}", path)
        try:
            version = int(data["format_version"])
            if version != FORMAT_VERSION:
                raise UserError(f"motion format version {version}, this humanise reads "
                                f"version {FORMAT_VERSION}", path)
            arrays = {k: data[k] for k in data.files}
            multi = "num_samples" in arrays
            count = int(arrays["num_samples"]) if multi else 1
            sources = json.loads(str(arrays["source_json"])) if "source_json" in arrays else {}
            actions = arrays.get("action", np.array(""))
            motions = []
            for k in range(count):
                def pick(key: str, k: int = k) -> np.ndarray:
                    return arrays[key][k] if multi else arrays[key]

                action = str(actions[k] if multi else actions)
                motions.append(Motion(
                    fps=float(arrays["fps"]), trans=pick("trans"),
                    global_orient=pick("global_orient"), body_pose=pick("body_pose"),
                    betas=pick("betas"),
                    body_backend=str(arrays.get("body_backend", "anny")),
                    action=action or None,
                    source=(sources[k] if multi else sources) or {}))
        except (ValueError, IndexError, KeyError, zipfile.BadZipFile,
                json.JSONDecodeError) as err:
            raise UserError(f"malformed motion file ({err})", path) from None
    if not all(m.is_finite() for m in motions):
        raise UserError("motion contains non-finite values", path)
    return motions
