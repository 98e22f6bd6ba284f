"""BABEL segments: act_cat matching, the sequence-label fallback, the 1-4 s window."""

from __future__ import annotations

import json
from collections import Counter

import pytest

from humanise.errors import UserError
from humanise.motion.babel import babel_motions, find_segments, resolve_feature_path
from humanise.synth.actions import REGISTRY
from tests.motion.amass_fixture import write_poses, write_stageii

LABELS = {
    "101": {"babel_sid": 101, "feat_p": "CMU/CMU/01/01_01_poses.npz", "dur": 6.0,
            "seq_ann": {"labels": [{"raw_label": "walk and sit", "act_cat": ["walk"]}]},
            "frame_ann": {"labels": [
                {"raw_label": "walk forward", "seg_id": "a", "act_cat": ["walk"],
                 "start_t": 0.5, "end_t": 2.5},
                {"raw_label": "sit down", "seg_id": "b", "act_cat": ["sit", "lower body"],
                 "start_t": 2.6, "end_t": 4.6},
                {"raw_label": "long walk", "seg_id": "c", "act_cat": ["Walk"],
                 "start_t": 0.0, "end_t": 6.0},
                {"raw_label": "get up", "seg_id": "d", "act_cat": ["stand up"],
                 "start_t": 4.6, "end_t": 5.1}]}},
    "102": {"babel_sid": 102, "feat_p": "KIT/KIT/3/missing_poses.npz", "dur": 2.0,
            "seq_ann": {"labels": []},
            "frame_ann": {"labels": [{"raw_label": "walk", "seg_id": "e",
                                      "act_cat": ["walk"], "start_t": 0.0, "end_t": 2.0}]}},
    "103": {"babel_sid": 103, "feat_p": "BMLrub/BMLrub/r/lie_poses.npz", "dur": 3.0,
            "seq_ann": {"labels": [{"raw_label": "lie on the bed", "seg_id": "f",
                                    "act_cat": ["lie"]}]},
            "frame_ann": None},
}


@pytest.fixture
def babel_setup(tmp_path):
    root = tmp_path / "amass"
    write_poses(root / "CMU/01/01_01_poses.npz", frames=721, fps=120.0)  # 6 s
    write_stageii(root / "BMLrub/r/lie_stageii.npz", frames=181, fps=60.0)  # 3 s
    labels = tmp_path / "train.json"
    labels.write_text(json.dumps(LABELS))
    return labels, root


def categories(*actions: str) -> dict[str, tuple[str, ...]]:
    """The registry's BABEL categories of ``actions``."""
    return {a: REGISTRY[a].babel for a in actions}


def test_segments_follow_act_cat_and_the_time_window():
    segments = find_segments(LABELS, categories("walk", "sit", "stand_up", "lie_down"))
    found = [(s.babel_sid, s.action, s.start_t, s.end_t) for s in segments]
    assert found == [("101", "walk", 0.5, 2.5), ("101", "sit", 2.6, 4.6),
                     ("102", "walk", 0.0, 2.0), ("103", "lie_down", 0.0, 3.0)]


def test_feature_paths_resolve_without_the_archive_folder_and_to_stageii(babel_setup):
    _, root = babel_setup
    assert resolve_feature_path(root, "CMU/CMU/01/01_01_poses.npz") == (
        root / "CMU/01/01_01_poses.npz")
    assert resolve_feature_path(root, "BMLrub/BMLrub/r/lie_poses.npz") == (
        root / "BMLrub/r/lie_stageii.npz")
    assert resolve_feature_path(root, "KIT/KIT/3/missing_poses.npz") is None


def test_babel_motions_cut_and_label_the_clips(babel_setup, anny_model):
    labels, root = babel_setup
    skipped: Counter[str] = Counter()
    motions = list(babel_motions([labels], root, categories("walk", "sit", "lie_down"), anny_model,
                                 skipped))
    assert [(m.action, m.num_frames) for m in motions] == [("walk", 61), ("sit", 61),
                                                          ("lie_down", 91)]
    assert motions[1].source["raw_label"] == "sit down"
    assert motions[1].source["frames"] == [78, 139]
    assert skipped == Counter({"missing AMASS file": 1})


def test_bad_label_files(tmp_path, anny_model):
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    with pytest.raises(UserError, match="not a BABEL label file"):
        list(babel_motions([bad], tmp_path, categories("walk"), anny_model))
    with pytest.raises(UserError, match="no BABEL categories for action 'jump'"):
        find_segments(LABELS, {"jump": ()})
