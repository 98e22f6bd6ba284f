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
    arrays = {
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
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)
    return path


def _open_npz(path: Path) -> Any:
    if not path.is_file():
        raise UserError("no such file", path)
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        raise UserError(f"not a readable .npz file ({err})", path) from None


def is_humanise_motion(path: str | Path) -> bool:
    """Whether ``path`` is a motion in the project's format (not, e.g., an AMASS file)."""
    with _open_npz(Path(path)) as data:
        return "format" in data.files and str(data["format"]) == FORMAT


def load_motion(path: str | Path) -> Motion:
    """Read a motion written by ``save_motion``."""
    path = Path(path)
    with _open_npz(path) as data:
        missing = [k for k in _REQUIRED if k not in data.files]
        if missing:
            raise UserError(f"not a humanise motion file: missing {', '.join(missing)}", path)
        try:
            version = int(data["format_version"])
            if version != FORMAT_VERSION:
                raise UserError(f"motion format version {version}, this humanise reads "
                                f"version {FORMAT_VERSION}", path)
            source = (json.loads(str(data["source_json"]))
                      if "source_json" in data.files else {})
            motion = Motion(
                fps=float(data["fps"]), trans=data["trans"],
                global_orient=data["global_orient"], body_pose=data["body_pose"],
                betas=data["betas"],
                body_backend=str(data["body_backend"]) if "body_backend" in data.files
                else "anny",
                action=(str(data["action"]) or None) if "action" in data.files else None,
                source=source)
        except (ValueError, zipfile.BadZipFile, json.JSONDecodeError) as err:
            raise UserError(f"malformed motion file ({err})", path) from None
    if not motion.is_finite():
        raise UserError("motion contains non-finite values", path)
    return motion
