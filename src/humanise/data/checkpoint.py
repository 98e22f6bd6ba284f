"""Checkpoints as safetensors + JSON: never pickle.

A checkpoint ``STEM`` is two files: ``STEM.safetensors`` (tensors) and ``STEM.json``
(format, version, kind, the training config, counters, and the CRC-32 of the tensor file,
so a pair from two different saves is refused). The JSON is written last: its presence
means the pair is whole.

A run folder holds ``model.*`` (the best weights by the val loss; what ``generate`` and
``eval`` load), ``last.*`` (the resumable state: weights, Adam's state, random state and
position in the data), ``config.json``, ``metrics.jsonl`` and TensorBoard logs in ``tb/``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from torch import Tensor

from humanise.data.format import checksum
from humanise.errors import UserError
from humanise.io_utils import atomic_path, write_text_atomic
from humanise.versioned import read_versioned, versioned

FORMAT = "humanise.checkpoint"
VERSION = 1


def save(stem: Path, tensors: dict[str, Tensor], meta: dict[str, Any]) -> None:
    from safetensors.torch import save_file

    stem = Path(stem)
    weights = stem.with_suffix(".safetensors")
    contiguous = {k: v.detach().contiguous().cpu() for k, v in tensors.items()}
    with atomic_path(weights) as tmp:
        save_file(contiguous, str(tmp))
    body = versioned(FORMAT, VERSION, {**meta, "weights_crc32": checksum(weights)})
    write_text_atomic(stem.with_suffix(".json"), json.dumps(body, indent=1, sort_keys=True))


def load(stem: Path, kind: str | None = None) -> tuple[dict[str, Tensor], dict[str, Any]]:
    """The tensors and the JSON of a checkpoint; one ``UserError`` line for a missing,
    foreign, mismatched or damaged pair."""
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    stem = Path(stem)
    meta_path, weights = stem.with_suffix(".json"), stem.with_suffix(".safetensors")
    if not meta_path.is_file():
        raise UserError("no checkpoint here (missing JSON)", meta_path)
    if not weights.is_file():
        raise UserError("checkpoint weights are missing", weights)
    meta = read_versioned(meta_path, FORMAT, VERSION, "humanise checkpoint")
    if kind is not None and meta.get("kind") != kind:
        raise UserError(f"a {meta.get('kind')!r} checkpoint, expected {kind!r}", meta_path)
    if checksum(weights) != meta.get("weights_crc32"):
        raise UserError("weights do not match their JSON (damaged, or from another save)",
                        weights)
    try:
        return load_file(str(weights)), meta
    except (SafetensorError, OSError) as err:
        raise UserError(f"unreadable safetensors ({err})", weights) from None
