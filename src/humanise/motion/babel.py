"""BABEL action segments cut from AMASS clips.

BABEL's ``train.json`` / ``val.json`` map a sequence id to ``feat_p`` (the AMASS file,
relative to the AMASS root, its first folder being the archive's name), ``dur``, the
sequence label ``seq_ann`` and the frame labels ``frame_ann`` (``start_t``, ``end_t`` in
seconds, ``act_cat`` action categories; ``null`` when the sequence has one action). A
segment is kept for an action when one of its ``act_cat`` matches (falling back to the
sequence label when there are no frame labels) and it lasts 1-4 s, as in HUMANISE. Which
categories mean which of our actions is each action's spec's (``ActionSpec.babel``): the
readers here take that map.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from humanise.body.types import BodyModel
from humanise.errors import UserError
from humanise.motion.amass import import_amass
from humanise.motion.types import Motion

MIN_SECONDS, MAX_SECONDS = 1.0, 4.0


@dataclasses.dataclass(frozen=True)
class Segment:
    babel_sid: str
    feat_p: str
    action: str
    start_t: float
    end_t: float
    raw_label: str
    seg_id: str


def _labels(annotation: dict | None) -> list[dict]:
    if not annotation:
        return []
    return list(annotation.get("labels") or [])


def _matches(label: dict, categories: tuple[str, ...]) -> bool:
    cats = [str(c).lower() for c in (label.get("act_cat") or [])]
    return any(c in categories for c in cats)


def read_babel(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise UserError("no such file", path)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError) as err:  # ValueError: JSON, decoding
        raise UserError(f"not a BABEL label file ({err})", path) from None
    if not isinstance(data, dict):
        raise UserError("not a BABEL label file: expected {sequence id: {feat_p, ...}}", path)
    for sid, seq in data.items():
        problem = _sequence_problem(seq)
        if problem:
            raise UserError(f"not a BABEL label file: sequence {sid!r} {problem}", path)
    return data


def _sequence_problem(seq: Any) -> str | None:
    """What is wrong with one sequence entry, or None: the fields ``find_segments`` reads."""
    if not isinstance(seq, dict) or not isinstance(seq.get("feat_p"), str):
        return "needs a 'feat_p' path"
    if "dur" in seq and not _is_time(seq["dur"]):
        return "has a 'dur' that is not a number of seconds"
    for key in ("seq_ann", "frame_ann"):
        annotation = seq.get(key)
        if annotation is None:
            continue
        labels = annotation.get("labels") if isinstance(annotation, dict) else ()
        if not (labels is None or isinstance(labels, list)):
            return f"has a {key!r} without a list of 'labels'"
        for label in labels or []:
            if not _is_label(label, timed=key == "frame_ann"):
                return (f"has a {key!r} label without a list of 'act_cat' names"
                        + (" and numbers 'start_t', 'end_t'" if key == "frame_ann" else ""))
    return None


def _is_label(label: Any, timed: bool) -> bool:
    if not isinstance(label, dict):
        return False
    cats = label.get("act_cat")
    if not (cats is None or isinstance(cats, list)):
        return False
    return not timed or (_is_time(label.get("start_t")) and _is_time(label.get("end_t")))


def _is_time(value: Any) -> bool:
    return type(value) in (int, float) and math.isfinite(value) and value >= 0


def find_segments(labels: dict[str, Any], categories: Mapping[str, Sequence[str]]
                  ) -> list[Segment]:
    """Segments of the actions of ``categories`` (our action -> the BABEL categories that
    mean it) lasting 1-4 s, in file order."""
    segments = []
    for action, names in categories.items():
        if not names:
            raise UserError(f"no BABEL categories for action {action!r}")
    for sid, seq in labels.items():
        frame_labels = _labels(seq.get("frame_ann"))
        whole = [dict(label, start_t=0.0, end_t=float(seq.get("dur", 0.0)))
                 for label in _labels(seq.get("seq_ann"))]
        for label in frame_labels or whole:
            for action, names in categories.items():
                if not _matches(label, tuple(names)):
                    continue
                start, end = float(label["start_t"]), float(label["end_t"])
                if MIN_SECONDS <= end - start <= MAX_SECONDS:
                    segments.append(Segment(str(sid), str(seq["feat_p"]), action, start, end,
                                            str(label.get("raw_label", "")),
                                            str(label.get("seg_id", ""))))
    return segments


def resolve_feature_path(amass_root: Path, feat_p: str) -> Path | None:
    """The AMASS file for BABEL's ``feat_p``: as given, without its leading archive folder,
    or the SMPL-X (``_stageii``) release of the same clip."""
    parts = Path(feat_p).parts
    candidates = [Path(feat_p), Path(*parts[1:]) if len(parts) > 1 else Path(feat_p)]
    for rel in list(candidates):
        if rel.name.endswith("_poses.npz"):
            candidates.append(rel.with_name(rel.name.replace("_poses.npz", "_stageii.npz")))
    for rel in candidates:
        if (amass_root / rel).is_file():
            return amass_root / rel
    return None


def babel_motions(label_files: Iterable[str | Path], amass_root: str | Path,
                  categories: Mapping[str, Sequence[str]], model: BodyModel,
                  skipped: Counter[str] | None = None) -> Iterator[Motion]:
    """Motions of the BABEL segments of the actions of ``categories`` (``find_segments``);
    segments whose AMASS file is missing are counted in ``skipped`` (by reason) instead of
    stopping the run."""
    amass_root = Path(amass_root)
    if not amass_root.is_dir():
        raise UserError("AMASS root is not a folder", amass_root)
    skipped = Counter() if skipped is None else skipped
    for label_file in label_files:
        segments = find_segments(read_babel(label_file), categories)
        cache: dict[str, Motion] = {}
        for seg in segments:
            path = resolve_feature_path(amass_root, seg.feat_p)
            if path is None:
                skipped["missing AMASS file"] += 1
                continue
            if seg.feat_p not in cache:
                try:
                    cache[seg.feat_p] = import_amass(path, model)
                except UserError:
                    skipped["unreadable AMASS file"] += 1
                    continue
            clip = cache[seg.feat_p]
            start = int(round(seg.start_t * clip.fps))
            stop = min(int(round(seg.end_t * clip.fps)) + 1, clip.num_frames)
            if (stop - start - 1) / clip.fps < MIN_SECONDS - 1e-6:
                skipped["segment beyond the clip"] += 1
                continue
            motion = clip.slice(start, stop)
            motion.action = seg.action
            motion.source = {**clip.source, "format": "babel", "babel_sid": seg.babel_sid,
                             "feat_p": seg.feat_p, "seg_id": seg.seg_id,
                             "raw_label": seg.raw_label, "start_t": seg.start_t,
                             "end_t": seg.end_t, "labels": Path(label_file).name,
                             "frames": [start, stop]}
            yield motion
