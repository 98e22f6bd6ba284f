"""The project's cache folder.

Everything the tools cache (anny's compiled model data, warp's kernel cache) lives under one
folder: ``$HUMANISE_CACHE`` when set, else ``~/.cache/humanise``. It is created on first use.
"""

from __future__ import annotations

import os
from pathlib import Path

ENV_VAR = "HUMANISE_CACHE"


def cache_dir(*parts: str) -> Path:
    """The cache folder (or a subfolder of it), created if missing."""
    root = Path(os.environ.get(ENV_VAR) or Path.home() / ".cache" / "humanise").expanduser()
    path = root.joinpath(*parts)
    path.mkdir(parents=True, exist_ok=True)
    return path


def set_offline_environment() -> None:
    """Forbid Hugging Face hub downloads for the rest of the process (we run offline)."""
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
