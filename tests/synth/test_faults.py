"""Synthesis under faults: broken shards, a killed main process, bad sources."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from humanise.data import open_dataset
from humanise.errors import UserError
from humanise.synth.config import SynthConfig
from humanise.synth.pipeline import synthesize
from humanise.synth.sources import scene_items

CONFIG = SynthConfig(scenes="procedural:2", motions="procedural:1", points_per_m2=400.0)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("faults") / "ds"
    synthesize(CONFIG, out, progress=False)
    return out


def _records(root):
    return [(r.sample_id, r.text, r.motion.trans.tobytes()) for r in open_dataset(root)]


def test_a_broken_shard_is_named_then_rewritten(small, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(small, copy)
    shard = sorted((copy / "shards").rglob("*.npz"))[0]
    flipped = bytearray(shard.read_bytes())
    flipped[len(flipped) // 2] ^= 0xFF  # a flipped byte in the middle of the archive
    shard.write_bytes(bytes(flipped))
    truncated = sorted((copy / "shards").rglob("*.npz"))[1]
    truncated.write_bytes(truncated.read_bytes()[:100])
    with pytest.raises(UserError, match="broken shard") as err:
        [r.motion for r in open_dataset(copy)]
    assert "\n" not in str(err.value) and ".npz" in str(err.value)
    synthesize(CONFIG, copy, progress=False)  # the same command repairs it
    assert _records(copy) == _records(small)


def test_an_interrupted_run_is_readable(small, tmp_path):
    copy = tmp_path / "partial"
    shutil.copytree(small, copy)
    shards = sorted((copy / "shards").rglob("*.npz"))
    for shard in shards[len(shards) // 2:]:
        shard.unlink()
    manifest = (copy / "manifest.json").read_text().replace('"complete": true',
                                                             '"complete": false')
    (copy / "manifest.json").write_text(manifest)
    partial = open_dataset(copy)
    assert 0 < len(partial) <= len(open_dataset(small))


def _children(pid: int) -> list[int]:
    kids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        kids.append(int(entry))
            except (OSError, IndexError, ValueError):
                pass
    return kids


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_workers_end_when_the_main_process_is_killed(tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "humanise.cli.main", "synth", "--scenes",
                             "procedural:4", "--motions", "procedural:2", "--workers", "2",
                             "--points-per-m2", "400", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 240
    workers: list[int] = []
    while time.time() < deadline and len(workers) < 2:
        time.sleep(0.5)
        workers = [k for k in _children(proc.pid) if "python" in open(f"/proc/{k}/cmdline").read()]
    assert len(workers) >= 2, "the workers did not start"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    end = time.time() + 15
    while time.time() < end and any(_alive(w) for w in workers):
        time.sleep(0.5)
    assert not any(_alive(w) for w in workers)  # no orphan keeps computing


def test_an_unreachable_ray_address_fails_in_seconds(tmp_path):
    start = time.time()
    with pytest.raises(UserError, match="no Ray cluster answers"):
        synthesize(CONFIG, tmp_path / "ray", backend="ray", ray_address="127.0.0.1:1",
                   progress=False)
    assert time.time() - start < 30
    assert not (tmp_path / "ray").exists()  # nothing written


def test_names_that_map_to_one_id_are_told_apart(tmp_path):
    for name in ("a b.npz", "a_b.npz", "a?b.npz"):
        (tmp_path / name).write_bytes(b"")
    ids = [item.id for item in scene_items(str(tmp_path))]
    assert len(set(ids)) == 3 and ids[0] == "a_b"


def test_a_scannet_mesh_is_a_scene_source(small, tmp_path):
    from humanise.scene import load
    from humanise.scene.scannet import export_scannet

    scene = open_dataset(small).scene("proc0000")
    export_scannet(scene, tmp_path / "scans", scene_id="scene0007_00")
    flat = tmp_path / "flat"
    shutil.copytree(tmp_path / "scans" / "scene0007_00", flat)
    loaded = load(flat / "scene0007_00_vh_clean_2.ply")
    assert loaded.num_points == scene.num_points
    assert [item.id for item in scene_items(str(flat))] == ["scene0007_00"]
    np.testing.assert_allclose(loaded.points, scene.points, atol=1e-5)


def test_a_run_that_cannot_start_leaves_nothing(tmp_path):
    from tests.cli.test_cli import run

    motions = tmp_path / "motions"
    motions.mkdir()
    (motions / "x.npz").write_bytes(b"junk")
    out = tmp_path / "out"
    result = run("synth", "--scenes", "procedural:1", "--motions", str(motions), "--out",
                 str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "nothing to synthesise" in lines[0] and "x.npz" in lines[0]
    assert not out.exists()
    (tmp_path / "a_file").write_text("")
    for bad in (str(tmp_path / "a_file"), str(tmp_path / "a_file" / "sub"), ""):
        result = run("synth", "--scenes", "procedural:1", "--motions", "procedural:1",
                     "--out", bad)
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
