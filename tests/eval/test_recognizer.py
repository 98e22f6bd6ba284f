"""The action recogniser and its feature statistics: canonical features that ignore where a
clip is, FID / Diversity / MultiModality on closed-form cases, a recogniser that separates
the four actions on held-out procedural clips, a save/load round trip, and the CLI."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from humanise.cli.main import main
from humanise.data import open_dataset
from humanise.errors import UserError
from humanise.eval.feature_stats import diversity, frechet_distance, multimodality
from humanise.eval.recognizer import (
    FEATURE_CHANNELS,
    FEATURE_FRAMES,
    Recognizer,
    RecognizerConfig,
    fit,
    motion_features,
)
from humanise.motion.measures import rest_pelvis
from humanise.motion.types import Motion
from humanise.synth.actions import names, procedural

ACTIONS = ("walk", "sit", "stand_up", "lie_down")  # the tiny dataset's

TRAIN_SEEDS = range(12)
TEST_SEEDS = range(100, 110)  # never seen in training


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    """One torch thread: these small batches gain nothing from more, and lose a lot to
    thread hand-offs on a busy machine."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def placed(clip: Motion, model, rng: np.random.Generator, floor_z: float) -> Motion:
    """``clip`` turned about z by a random yaw and moved to a random spot on a floor at
    ``floor_z`` (its start is on the floor z = 0)."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("z", rng.uniform(0, 2 * np.pi)).as_matrix()
    T[:3, 3] = [*rng.uniform(-6.0, 6.0, 2), floor_z]
    return clip.transformed(T, rest_pelvis(model, clip.betas))


@pytest.fixture(scope="module")
def clips(anny_model):
    """Procedural clips: 12 per action for training, 10 per action (other seeds) for
    testing, placed anywhere, facing anywhere, on floors of any height."""
    rng = np.random.default_rng(7)
    train = [procedural(a, s, model=anny_model) for a in ACTIONS for s in TRAIN_SEEDS]
    floors = rng.uniform(-1.0, 2.0, len(ACTIONS) * len(TEST_SEEDS))
    test = [placed(procedural(a, s, model=anny_model), anny_model, rng, z)
            for (a, s), z in zip([(a, s) for a in ACTIONS for s in TEST_SEEDS], floors,
                                 strict=True)]
    return {"train": train, "train_y": np.repeat(np.arange(len(ACTIONS)), len(TRAIN_SEEDS)),
            "test": test, "test_y": np.repeat(np.arange(len(ACTIONS)), len(TEST_SEEDS)),
            "test_floors": floors}


@pytest.fixture(scope="module")
def recognizer(clips):
    features = motion_features(clips["train"])
    return fit(features, clips["train_y"], actions=ACTIONS,
               config=RecognizerConfig(batch_size=8, epochs=20), seed=0)


# ------------------------------------------------------------------------------ features
def test_features_ignore_where_the_clip_is_and_see_the_action(clips, anny_model):
    rng = np.random.default_rng(3)
    originals = [clips["train"][i * len(TRAIN_SEEDS)] for i in range(len(ACTIONS))]
    floors = [0.0, 0.7, -0.3, 1.5]
    moved = [placed(c, anny_model, rng, z) for c, z in zip(originals, floors, strict=True)]
    a = motion_features(originals)
    b = motion_features(moved, floors)
    assert a.shape == (4, FEATURE_FRAMES, FEATURE_CHANNELS) and a.dtype == np.float32
    # markers in metres; the pelvis velocity (m/s) divides float32 rounding by ~1/30 s
    np.testing.assert_allclose(b[..., :-3], a[..., :-3], atol=2e-5)
    np.testing.assert_allclose(b[..., -3:], a[..., -3:], atol=2e-4)
    # a different action moves the markers by decimetres, not micrometres
    for i in range(4):
        for j in range(i + 1, 4):
            assert np.abs(a[i, :, :-3] - a[j, :, :-3]).mean() > 0.02


def test_the_canonical_frame_faces_plus_y_from_the_first_frame(anny_model):
    """A rest-pose body facing yaw 1 rad walks 1 m/s along its facing, 0.5 m above a
    floor at z = 2: its canonical pelvis velocity is (0, 1, 0) m/s and its markers' heights
    are those of the rest pose on the floor z = 0."""
    yaw, frames = 1.0, 31
    facing = Rotation.from_euler("z", yaw).apply([0.0, -1.0, 0.0])  # the rest pose faces -y
    trans = np.array([3.0, -2.0, 2.5]) + np.arange(frames)[:, None] / 30.0 * facing
    clip = Motion(fps=30.0, trans=trans, global_orient=np.tile([0, 0, yaw], (frames, 1)),
                  body_pose=np.zeros((frames, 21, 3)), betas=np.full(6, 0.5))
    rest = Motion(fps=30.0, trans=np.zeros((2, 3)), global_orient=np.zeros((2, 3)),
                  body_pose=np.zeros((2, 21, 3)), betas=np.full(6, 0.5))
    walked, still = motion_features([clip, rest], [2.0, -0.5])
    np.testing.assert_allclose(walked[:, -3:], np.tile([0.0, 1.0, 0.0], (FEATURE_FRAMES, 1)),
                               atol=1e-4)
    heights = walked[0, :-3].reshape(-1, 3)[:, 2]
    np.testing.assert_allclose(heights, still[0, :-3].reshape(-1, 3)[:, 2], atol=1e-5)
    # the markers travel 1 m along +y over the clip, and not sideways
    travel = (walked[-1, :-3] - walked[0, :-3]).reshape(-1, 3)
    np.testing.assert_allclose(travel, np.tile([0.0, 1.0, 0.0], (len(travel), 1)), atol=1e-4)


def test_clips_of_any_length_batch_like_one_at_a_time(clips):
    mixed = [clips["test"][i] for i in (0, 15, 22, 37, 5)]
    short = mixed[0].slice(0, 2)  # the shortest clip the features take
    together = motion_features([*mixed, short], frames_per_batch=300)  # several batches
    alone = np.stack([motion_features([c])[0] for c in [*mixed, short]])
    np.testing.assert_allclose(together, alone, atol=1e-5)
    with pytest.raises(UserError, match="1 frame"):
        motion_features([mixed[0].slice(0, 1)])


# ------------------------------------------------------------------------------ statistics
def test_frechet_distance_on_known_cases(rng):
    a = rng.normal(size=(400, 6))
    assert frechet_distance(a, a) == pytest.approx(0.0, abs=1e-8)
    # b = 2a: means differ by mean(a) and C_b = 4 C_a, so FID = |mean a|^2 + tr(C_a)
    expected = float(a.mean(0) @ a.mean(0) + np.trace(np.cov(a, rowvar=False)))
    assert frechet_distance(a, 2 * a) == pytest.approx(expected, rel=1e-8)
    # two unit Gaussians whose means differ by d: FID -> |d|^2
    d = np.array([1.0, 2.0, 0.0, -0.5])
    x, y = rng.normal(size=(20000, 4)), rng.normal(size=(20000, 4)) + d
    assert frechet_distance(x, y) == pytest.approx(d @ d, abs=0.05)
    assert frechet_distance(x, y) == pytest.approx(frechet_distance(y, x), rel=1e-9)


def test_frechet_distance_of_fewer_items_than_dimensions(rng):
    a, b = rng.normal(size=(5, 32)), rng.normal(size=(7, 32)) + 1.0
    assert frechet_distance(a, a) == pytest.approx(0.0, abs=1e-5)
    value = frechet_distance(a, b)
    assert np.isfinite(value) and value == pytest.approx(frechet_distance(b, a), rel=1e-6)
    assert value > 32 * 0.5  # the means alone differ by |1|^2 per dimension, give or take


def simplex(count: int, r: float) -> np.ndarray:
    """``count`` points with every pair ``r`` apart."""
    return np.eye(count) * r / np.sqrt(2.0)


def test_diversity_on_known_cases(rng):
    assert diversity(np.ones((50, 8)), pairs=30) == 0.0
    # a drawn pair is (i, i) with probability 1/N, else r apart: each value is r times
    # the share of distinct pairs among the `pairs` drawn, r (1 - 1/N) on average
    points, r, pairs = simplex(40, 3.0), 3.0, 20
    values = np.array([diversity(points, pairs=pairs, seed=s) for s in range(300)])
    counts = values / r * pairs
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    assert values.mean() == pytest.approx(r * (1 - 1 / 40), abs=0.02)
    # two points, fewer than `pairs`: both are drawn twice, in random orders: 0 or r
    two = np.array([[0.0, 0.0], [r, 0.0]])
    values = np.array([diversity(two, pairs=300, seed=s) for s in range(400)])
    assert set(np.round(values, 9)) == {0.0, r}
    assert values.mean() == pytest.approx(r / 2, abs=0.3)
    # seeded
    features = rng.normal(size=(500, 16))
    assert diversity(features, seed=5) == diversity(features, seed=5)
    assert diversity(features, seed=5) != diversity(features, seed=6)


def test_multimodality_averages_the_groups(rng):
    groups = [simplex(10, 1.0), simplex(10, 3.0)]
    assert multimodality([np.zeros((10, 4))] * 3) == 0.0
    values = [multimodality(groups, pairs=10, seed=s) for s in range(300)]
    assert np.mean(values) == pytest.approx(2.0 * (1 - 1 / 10), abs=0.03)
    # one group: the pairs diversity draws with the same seed
    group = rng.normal(size=(10, 5))
    assert multimodality([group], pairs=6, seed=2) == diversity(group, pairs=6, seed=2)
    assert multimodality(groups, seed=4) == multimodality(groups, seed=4)


# ------------------------------------------------------------------------------ recogniser
def test_the_recognizer_separates_the_actions_on_held_out_clips(recognizer, clips):
    labels, probabilities = recognizer.predict(clips["test"], clips["test_floors"])
    assert probabilities.shape == (len(clips["test"]), 4)
    np.testing.assert_allclose(probabilities.sum(1), 1.0, atol=1e-9)
    truth = [ACTIONS[i] for i in clips["test_y"]]
    for action in ACTIONS:
        hits = [label == action for label, true in zip(labels, truth, strict=True)
                if true == action]
        assert np.mean(hits) >= 0.9, (action, labels)
    embeddings = recognizer.embed(clips["test"], clips["test_floors"])
    assert embeddings.shape == (len(clips["test"]), 128)
    # the embedding's own statistics see the actions apart: FID between two actions is
    # far larger than between two halves of one action's clips
    walk, sit = embeddings[clips["test_y"] == 0], embeddings[clips["test_y"] == 1]
    assert frechet_distance(walk, sit) > 3 * frechet_distance(walk[::2], walk[1::2])


def test_embeddings_come_in_units_of_the_train_splits_spread(recognizer, clips):
    train = recognizer.embed(clips["train"])
    np.testing.assert_allclose(train.mean(0), 0.0, atol=1e-4)
    np.testing.assert_allclose(train.std(0, ddof=1), 1.0, atol=1e-4)


def test_training_is_seeded(clips):
    features = motion_features(clips["train"][::3])
    labels = clips["train_y"][::3]
    config = RecognizerConfig(batch_size=8, epochs=2)
    a, b, c = (fit(features, labels, actions=ACTIONS, config=config, seed=s).tensors()
               for s in (1, 1, 2))
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not torch.equal(a["classify.weight"], c["classify.weight"])


def test_save_and_load_give_the_same_embeddings(recognizer, clips, tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "model.json").write_text("{}")  # a training run's files stay as they are
    recognizer.save(run)
    assert sorted(p.name for p in run.iterdir()) == [
        "model.json", "recognizer.json", "recognizer.safetensors"]
    assert (run / "model.json").read_text() == "{}"
    expected = recognizer.recognize(clips["test"], clips["test_floors"])
    for path in (run, run / "recognizer", run / "recognizer.json"):
        loaded = Recognizer.load(path).recognize(clips["test"], clips["test_floors"])
        np.testing.assert_array_equal(loaded.embeddings, expected.embeddings)
        np.testing.assert_array_equal(loaded.probabilities, expected.probabilities)
        assert loaded.labels == expected.labels


def test_loading_a_run_without_a_recognizer_says_how_to_make_one(tmp_path):
    with pytest.raises(UserError) as error:
        Recognizer.load(tmp_path)
    message = str(error.value)
    assert len(message.splitlines()) == 1
    assert message == (f"{tmp_path} has no recogniser: run humanise train-recognizer "
                       f"--data DIR --out {tmp_path}")


# ------------------------------------------------------------------------------ CLI
def test_train_recognizer_end_to_end(tiny_dataset, tmp_path, capsys):
    run = tmp_path / "runs" / "cpu"
    assert main(["train-recognizer", "--data", str(tiny_dataset), "--out", str(run),
                 "--epochs", "3", "--seed", "1", "--no-progress"]) == 0
    summary = json.loads(capsys.readouterr().out.strip())
    assert summary["recognizer"] == str(run / "recognizer.json")
    assert (run / "recognizer.safetensors").is_file()
    meta = json.loads((run / "recognizer.json").read_text())
    assert meta["kind"] == "recognizer" and meta["seed"] == 1 and meta["epochs"] == 3
    # it learns the actions the dataset has, in the registry's order
    present = {r.action for r in open_dataset(tiny_dataset).metadata()}
    assert meta["actions"] == [a for a in names() if a in present]
    assert set(ACTIONS) <= present and meta["dataset"] == str(tiny_dataset.resolve())
    assert meta["val"]["accuracy"] == summary["val_accuracy"]
    assert set(meta["val"]["per_action"]) <= present
    # the saved recogniser, on the val clips read by the library, scores what training did

    val = [r for r in open_dataset(tiny_dataset) if r.split == "val"]
    labels, _ = Recognizer.load(run).predict([r.motion for r in val],
                                             [r.T_scene_motion[2, 3] for r in val])
    accuracy = np.mean([label == r.action for label, r in zip(labels, val, strict=True)])
    assert round(float(accuracy), 4) == meta["val"]["accuracy"]
    assert summary["clips"]["val"] == len(val)


@pytest.mark.parametrize("case", ["empty", "missing"])
def test_a_train_split_without_every_action_is_refused(tiny_dataset, tmp_path, capsys, case):

    data = tmp_path / "data"
    shutil.copytree(tiny_dataset, data)
    if case == "empty":
        train_scenes, problem = [], "train split is empty"
    else:  # train on the one room with the fewest actions
        actions: dict[str, set[str]] = {}
        for record in open_dataset(data).metadata():
            actions.setdefault(record.scene_id, set()).add(record.action)
        scene = min(actions, key=lambda s: (len(actions[s]), s))
        present = set().union(*actions.values())
        missing = [a for a in names() if a in present and a not in actions[scene]]
        assert missing, "every room of the tiny dataset has every action"
        train_scenes, problem = [scene], f"has no {', '.join(missing)} clips"
    manifest = json.loads((data / "manifest.json").read_text())
    manifest["splits"] = {scene: "train" if scene in train_scenes else "val"
                          for scene in manifest["splits"]}
    (data / "manifest.json").write_text(json.dumps(manifest))
    run = tmp_path / "run"
    assert main(["train-recognizer", "--data", str(data), "--out", str(run),
                 "--no-progress"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and problem in lines[0] and str(data) in lines[0]
    assert not run.exists() or not any(run.iterdir())
