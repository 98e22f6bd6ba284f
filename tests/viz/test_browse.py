"""Dataset browsing (filters, next/previous, go to) on an in-memory dataset."""

from __future__ import annotations

import numpy as np
import pytest

from humanise.data.dataset import Record
from humanise.synth.actions import anchor_frame
from humanise.viz.browse import ALL, DatasetBrowser, DatasetLike

# (sample_id, split, action) of the records, in dataset order.
SAMPLES = [("s0", "train", "walk"), ("s1", "train", "sit"), ("s2", "test", "walk"),
           ("s3", "train", "walk"), ("s4", "test", "sit"), ("s5", "val", "lie_down")]


class MemoryDataset(list):
    """What ``humanise.data.open_dataset`` returns, held in memory."""

    def __init__(self, records, scenes):
        super().__init__(records)
        self.scenes = scenes
        self.scene_reads = 0

    def scene(self, scene_id):
        self.scene_reads += 1
        return self.scenes[scene_id]


def make_record(sample_id, split, action, scene, motion, scene_id="room0"):
    target = next(o for o in scene.objects if o.label not in ("wall", "floor"))
    anchor = next(o for o in scene.objects if o.label not in ("wall", "floor")
                  and o.id != target.id)
    return Record(
        sample_id=sample_id, split=split, scene_id=scene_id, action=action,
        text=f"{action} to the {target.label} near the {anchor.label}",
        target_object_id=target.id, target_label=target.label,
        anchor_object_ids=(anchor.id,), relation="near", T_scene_motion=np.eye(4),
        anchor_frame=anchor_frame(motion), source_motion_id=f"proc_{action}",
        template="<action> the <target> near the <anchor>",
        num_frames=motion.num_frames, motion=motion,
    )


@pytest.fixture
def dataset(small_scene, walk):
    records = [make_record(i, s, a, small_scene, walk) for i, s, a in SAMPLES]
    return MemoryDataset(records, {"room0": small_scene})


def test_records_follow_the_documented_interface(dataset):
    assert isinstance(dataset, DatasetLike)
    assert isinstance(dataset[0], Record)


def test_next_and_previous_wrap_around(dataset):
    browser = DatasetBrowser(dataset)
    assert browser.sample_id == "s0" and len(browser) == 6
    assert [browser.next().sample_id for _ in range(6)] == ["s1", "s2", "s3", "s4", "s5",
                                                               "s0"]
    assert browser.previous().sample_id == "s5"
    assert browser.previous().sample_id == "s4"


def test_filters_by_action_and_split(dataset):
    browser = DatasetBrowser(dataset)
    assert browser.actions == ["lie_down", "sit", "walk"]
    assert browser.splits == ["test", "train", "val"]
    browser.set_filter(action="walk")
    assert [dataset[i].sample_id for i in browser.indices] == ["s0", "s2", "s3"]
    browser.set_filter(action="walk", split="train")
    assert [dataset[i].sample_id for i in browser.indices] == ["s0", "s3"]
    assert browser.next().sample_id == "s3"
    assert browser.next().sample_id == "s0"
    browser.set_filter(split="test")  # action back to all
    assert browser.action == ALL
    assert [dataset[i].sample_id for i in browser.indices] == ["s2", "s4"]


def test_a_filter_keeps_the_current_sample_when_it_passes(dataset):
    browser = DatasetBrowser(dataset)
    browser.goto("s3")
    browser.set_filter(action="walk")
    assert browser.sample_id == "s3" and browser.position == 2
    browser.set_filter(action="sit")  # s3 is hidden: the first sit sample
    assert browser.sample_id == "s1"


def test_a_filter_that_keeps_nothing(dataset):
    browser = DatasetBrowser(dataset)
    browser.set_filter(action="lie_down", split="train")
    assert len(browser) == 0 and browser.current() is None
    assert browser.next() is None and browser.previous() is None


def test_goto_clears_filters_that_hide_the_sample(dataset):
    browser = DatasetBrowser(dataset)
    browser.set_filter(action="sit")
    record = browser.goto("s5")
    assert record.sample_id == "s5" and browser.action == ALL and browser.split == ALL
    with pytest.raises(KeyError):
        browser.goto("nope")
