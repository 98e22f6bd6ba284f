"""Per-case time of each evaluation metric on this machine. Prints JSON.

For N test cases of a dataset: the goal distance of 10 samples (target < 50 ms a case on
the CPU; the official code takes about 3.5 s a case for all its metrics), its
nearest-vertex form, the APD of 20 samples, the success test of 10, the physical
plausibility of one sample, and (with ``--checkpoint``) generating the 20 samples and
recognising 10. The samples are the model's (``--checkpoint RUN``) or, without one, the
case's ground-truth clip moved by seeded random shifts (a mix of touching and missing
bodies, like a model's).

Run: ``python benchmarks/eval_metrics.py --data DIR [--checkpoint RUN] [--cases 40]``.
Without ``--data`` a small procedural dataset is synthesised into a temporary folder.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from humanise.data.report import sample_quality
from humanise.eval import runner
from humanise.eval.cases import split_cases
from humanise.eval.metrics import (
    GoalTarget,
    average_pairwise_distance,
)
from humanise.eval.success import SuccessTest
from humanise.synth.actions import names


class Timer:
    """``with timer("key"):`` adds the block's milliseconds to ``times["key"]``."""

    def __init__(self) -> None:
        self.times: dict[str, list[float]] = {}
        self._key = ""

    def __call__(self, key: str) -> Timer:
        self._key = key
        return self

    def __enter__(self) -> None:
        self._start = time.perf_counter()

    def __exit__(self, *exc) -> None:
        elapsed = 1000.0 * (time.perf_counter() - self._start)
        self.times.setdefault(self._key, []).append(elapsed)


def _moved(case, k: int, rng: np.random.Generator):
    shifts = np.zeros((k, 3))
    shifts[1:, :2] = rng.normal(scale=0.3, size=(k - 1, 2))
    return [dataclasses.replace(case.truth, trans=case.truth.trans + s) for s in shifts]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=Path)
    parser.add_argument("--checkpoint", type=Path)
    parser.add_argument("--cases", type=int, default=40)
    parser.add_argument("--split", default="test")
    args = parser.parse_args()
    torch.set_num_threads(max(torch.get_num_threads(), 1))
    with tempfile.TemporaryDirectory() as tmp:
        data = args.data
        if data is None:
            from humanise.synth.config import SynthConfig
            from humanise.synth.pipeline import synthesize

            data = Path(tmp) / "data"
            synthesize(SynthConfig(scenes="procedural:8", motions="procedural:2"), data,
                       workers=1, progress=False)
        print(json.dumps(measure(data, args.split, args.cases, args.checkpoint), indent=1))


def measure(data: Path, split: str, count: int, checkpoint: Path | None) -> dict:
    generator = recognizer = None
    if checkpoint is not None:
        from humanise.eval.recognizer import Recognizer
        from humanise.model.generator import Generator

        generator = Generator.from_checkpoint(checkpoint)
        try:
            recognizer = Recognizer.load(checkpoint)
        except Exception:  # noqa: BLE001 (a run without one: skip its timing)
            recognizer = None
    cases = split_cases(data, split, names(), 120, limit=count)
    bodies = runner.Bodies()
    rng = np.random.default_rng(0)
    timer = Timer()
    goal_values = []
    for case, tree in runner._with_trees(cases):
        if generator is not None:
            with timer("generate_20_samples_ms"):
                motions = generator.generate(case.scene, case.text, k=20, frames=case.frames,
                                             seed=case.seed(0), betas=case.truth.betas).motions
        else:
            motions = _moved(case, 20, rng)
        judged = motions[:10]
        a = case.anchor_frame
        with timer("markers_20_samples_ms"):
            markers, joints = bodies.markers_and_joints(motions)
        with timer("anchor_meshes_10_samples_ms"):
            meshes = bodies.meshes(judged, a)
        points = case.scene.points[np.isin(case.scene.instance_ids, case.target_group)]
        with timer("goal_distance_10_samples_ms"):
            target = GoalTarget(points)  # its k-d tree is part of the cost
            goal = target.distances(meshes, bodies.faces)
        goal_values += goal.tolist()
        with timer("goal_distance_nearest_vertex_10_samples_ms"):
            target.nearest_vertex_distances(meshes)
        with timer("apd_20_samples_ms"):
            average_pairwise_distance(markers)
        test = SuccessTest(case, bodies.feet, tree)
        with timer("success_10_samples_ms"):
            [test(joints[i], judged[i].global_orient, a, meshes[i], bodies.faces,
                  bodies.around) for i in range(len(judged))]
        with timer("plausibility_1_sample_ms"):
            sample_quality(judged[1], case.target.id, a, 0.0, case.scene, bodies.model, tree,
                           bodies.clip_meshes([judged[1]])[0], runner.FRAME_STEP)
        if recognizer is not None:
            with timer("recognise_10_samples_ms"):
                recognizer.recognize(judged, floor_z=case.floor_z)
    times = timer.times
    summary = {key: {"median": round(float(np.median(v)), 2),
                     "p90": round(float(np.percentile(v, 90)), 2),
                     "max": round(float(np.max(v)), 2)} for key, v in times.items()}
    return {
        "machine": {"processor": platform.machine(), "python": platform.python_version(),
                    "torch_threads": torch.get_num_threads()},
        "data": str(data), "split": split, "cases": len(cases),
        "samples": "generated" if generator is not None else "ground truth moved",
        "per_case_ms": summary,
        "goal_distance_target_ms": 50.0,
        "goal_distance_median_m": round(float(np.median(goal_values)), 4),
        "goal_distance_share_zero": round(float(np.mean(np.array(goal_values) == 0)), 3),
    }


if __name__ == "__main__":
    main()
