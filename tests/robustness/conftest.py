"""The intact inputs the corpus mutates, made once per session, and the corpus summary.

Procedural scenes and motions are written with the project's own writers; the real files
of ../shared/realdata are read in place (never copied into the repository; mutants go to
each test's tmp_path).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from humanise.motion import save_motion
from humanise.scene import procedural, save_scene
from humanise.scene.scannet import export_scannet
from tests.motion.amass_fixture import write_stageii
from tests.motion.bvh_fixture import standing_frames, write_bvh
from tests.robustness.harness import TALLY


@dataclass(frozen=True)
class Bases:
    scene: Path  # procedural office, .npz
    motion: Path  # procedural sit clip, .npz
    bvh: Path  # a small synthetic BVH (3dsMax names, 1.5 s at 60 fps)
    scannet: Path  # the procedural scene exported as a ScanNet scan folder
    glb: Path  # three boxes named floor, chair, table
    amass: Path  # an SMPL-X stageii clip (1 s at 60 fps)
    amass_root: Path  # a folder holding it as BABEL's feat_p "CMU/CMU/01/01_01_stageii.npz"
    babel: Path  # BABEL labels for that clip


BABEL_LABELS = {
    "7": {"babel_sid": 7, "feat_p": "CMU/CMU/01/01_01_stageii.npz", "dur": 1.0,
          "seq_ann": {"labels": [{"raw_label": "walk", "act_cat": ["walk"]}]},
          "frame_ann": {"labels": [{"raw_label": "walk", "seg_id": "s", "act_cat": ["walk"],
                                    "start_t": 0.0, "end_t": 1.0}]}},
}


@pytest.fixture(scope="session")
def bases(tmp_path_factory, anny_model) -> Bases:
    from humanise.synth.actions import procedural as procedural_motion

    folder = tmp_path_factory.mktemp("robustness_bases")
    scene = procedural(3, "office", points_per_m2=100)
    save_scene(scene, folder / "scene.npz")
    save_motion(procedural_motion("sit", 0, model=anny_model), folder / "motion.npz")
    frames = standing_frames(90, walk_cm=60.0)
    write_bvh(folder / "clip.bvh", frames, style="max")
    scannet = export_scannet(scene, folder / "scannet")
    amass_root = folder / "amass"
    amass = write_stageii(amass_root / "CMU/01/01_01_stageii.npz", frames=61, fps=60.0)
    babel = folder / "babel.json"
    babel.write_text(json.dumps(BABEL_LABELS))
    return Bases(folder / "scene.npz", folder / "motion.npz", folder / "clip.bvh", scannet,
                 _write_boxes_glb(folder / "boxes.glb"), amass, amass_root, babel)


def _write_boxes_glb(path: Path) -> Path:
    import trimesh

    boxes = trimesh.Scene()
    for name, extents, at in (("floor", (3.0, 3.0, 0.02), (0, 0, -0.01)),
                              ("chair", (0.5, 0.5, 0.9), (0.5, 0.5, 0.45)),
                              ("table", (1.0, 0.6, 0.75), (-0.6, -0.4, 0.375))):
        box = trimesh.creation.box(extents=extents)
        box.apply_translation(at)
        box.visual.face_colors = np.array([200, 120, 40, 255], np.uint8)
        boxes.add_geometry(box, node_name=name, geom_name=name)
    path.write_bytes(boxes.export(file_type="glb"))
    return path


def pytest_terminal_summary(terminalreporter) -> None:
    lines = TALLY.lines()
    if TALLY.status:
        terminalreporter.write_sep("-", "robustness corpus")
        for line in lines:
            terminalreporter.write_line(line)
