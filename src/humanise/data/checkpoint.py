"""Checkpoints as safetensors + JSON: never pickle.

A checkpoint ``STEM`` is two files: ``STEM.safetensors`` (tensors) and ``STEM.json``
(format, version, kind, the training config, counters, and the CRC-32 of the tensor file,
so a pair from two different saves is refused). The JSON is written last: its presence
means the pair is whole.

A save over an existing whole pair first keeps it as ``STEM.prev.*`` (hard links: no
copy), then replaces the tensors and the JSON, each atomically. A process killed between
the two leaves ``STEM.*`` mismatched (new tensors, the previous JSON) and ``STEM.prev.*``
whole, and ``load`` falls back to the previous pair, saying so: a kill never costs more
than the save it interrupted. A pair damaged any other way is refused as before.

A run folder holds ``model.*`` (the best weights by the val loss; what ``generate`` and
``eval`` load), ``last.*`` (the resumable state: weights, Adam's state, random state and
position in the data), ``config.json``, ``metrics.jsonl`` and TensorBoard logs in ``tb/``.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from torch import Tensor

from humanise.data.format import checksum
from humanise.errors import UserError, WriteError
from humanise.io_utils import atomic_path, write_text_atomic
from humanise.versioned import read_versioned, versioned

log = logging.getLogger(__name__)

C = TypeVar("C")

FORMAT = "humanise.checkpoint"
VERSION = 1


CRASH_ENV = "HUMANISE_CRASH_BETWEEN_CHECKPOINT_FILES"
"""Tests: exit abruptly after a save's tensors and before its JSON (the kill the
fallback is for)."""


def _files(stem: Path) -> tuple[Path, Path]:
    """The tensor file and the JSON of ``stem`` (``last`` -> ``last.safetensors``,
    ``last.json``; a dotted stem such as ``last.prev`` keeps its dot)."""
    return (stem.with_name(f"{stem.name}.safetensors"), stem.with_name(f"{stem.name}.json"))


def previous(stem: Path) -> Path:
    """The stem of the pair a save keeps while it replaces ``stem``'s."""
    return stem.with_name(f"{stem.name}.prev")


def save(stem: Path, tensors: dict[str, Tensor], meta: dict[str, Any], *,
         keep_previous: bool = True) -> None:
    """Write the pair ``stem`` (tensors, then the JSON); ``keep_previous`` (default) keeps
    a whole pair already there as ``STEM.prev`` until this one is written."""
    from safetensors.torch import save_file

    stem = Path(stem)
    weights, meta_path = _files(stem)
    contiguous = {k: v.detach().contiguous().cpu() for k, v in tensors.items()}
    if keep_previous and _whole(stem):
        _keep_as_previous(stem)
    with atomic_path(weights) as tmp:
        save_file(contiguous, str(tmp))
    if os.environ.get(CRASH_ENV):
        os._exit(3)
    body = versioned(FORMAT, VERSION, {**meta, "weights_crc32": checksum(weights)})
    write_text_atomic(meta_path, json.dumps(body, indent=1, sort_keys=True))


def _whole(stem: Path) -> bool:
    weights, meta_path = _files(stem)
    if not (weights.is_file() and meta_path.is_file()):
        return False
    try:
        return json.loads(meta_path.read_text()).get("weights_crc32") == checksum(weights)
    except (OSError, ValueError, UnicodeDecodeError):
        return False


def _interrupted(stem: Path) -> bool:
    """Whether ``stem`` looks like a save killed between its files: its JSON still the
    previous pair's (the two are one file until the save's JSON replaces it) and its
    tensors another save's. A pair damaged any other way is not mended silently."""
    weights, meta_path = _files(stem)
    _, previous_meta = _files(previous(stem))
    try:
        return (meta_path.read_bytes() == previous_meta.read_bytes() and weights.is_file()
                and json.loads(meta_path.read_text()).get("weights_crc32")
                != checksum(weights))
    except (OSError, ValueError, UnicodeDecodeError):
        return False


def _keep_as_previous(stem: Path) -> None:
    """Hard-link the whole pair ``stem`` as ``STEM.prev`` (each link made beside its target
    and renamed onto it, the JSON last)."""
    for source, target in zip(_files(stem), _files(previous(stem)), strict=True):
        link = target.with_name(f".{target.name}.link")
        try:
            link.unlink(missing_ok=True)
            try:
                os.link(source, link)
            except OSError:  # a filesystem without hard links: a copy does the same
                shutil.copyfile(source, link)
            os.replace(link, target)
        except OSError as error:
            raise WriteError.of(error, target) from None


def load(stem: Path, kind: str | None = None) -> tuple[dict[str, Tensor], dict[str, Any]]:
    """The tensors and the JSON of a checkpoint; one ``UserError`` line for a missing,
    foreign, mismatched or damaged pair. A pair a killed save left mismatched falls back to
    the previous one (``STEM.prev``) when that is whole."""
    stem = Path(stem)
    try:
        return _load(stem, kind)
    except UserError:
        if not (_interrupted(stem) and _whole(previous(stem))):
            raise
        log.warning("%s: interrupted save; loading the previous checkpoint %s", stem,
                    previous(stem))
        return _load(previous(stem), kind)


def _load(stem: Path, kind: str | None) -> tuple[dict[str, Tensor], dict[str, Any]]:
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    weights, meta_path = _files(stem)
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


def resumable_config(out: Path, config: C, resume: bool, parse: Callable[[Any], C]) -> C:
    """The config a run in ``out`` trains with: the run's own ``config.json`` (read by
    ``parse``) when resuming, else ``config``; one line when there is nothing to resume or
    a run is already there."""
    config_file = out / "config.json"
    if resume:
        if not (out / "last.json").is_file():
            raise UserError("nothing to resume: no last.json", out)
        try:
            return parse(json.loads(config_file.read_text()))
        except (OSError, ValueError) as err:
            raise UserError(f"cannot read the run's config ({err})", config_file) from None
    if (out / "last.json").exists():
        raise UserError("a run is already here: pass --resume to continue it, or choose "
                        "another --out", out)
    return config
