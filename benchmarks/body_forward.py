"""Body forward pass on the CPU: full mesh, proxy and markers-only, B = 1, 64, 512.

Prints JSON. Targets (issue #2): markers-only B=512 under 60 ms; full mesh B=64 within 1.2x
of calling anny directly with the same pose. Run: ``python benchmarks/body_forward.py``.
"""

from __future__ import annotations

import json
import platform
import time

import torch

from humanise import body
from humanise.body.anny_backend import ANNY_BONES
from humanise.geometry.rotations import axis_angle_to_matrix


def best_time(fn, repeats: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    torch.set_num_threads(2)
    model = body.load("anny")
    anny_model = model._full  # the same anny instance, called directly
    labels = list(anny_model.bone_labels)
    results = {"machine": platform.processor() or platform.machine(),
               "threads": torch.get_num_threads(), "ms": {}}
    with torch.inference_mode():
        for batch in (1, 64, 512):
            g = torch.Generator().manual_seed(batch)
            trans, orient = torch.randn(batch, 3, generator=g), torch.randn(batch, 3, generator=g)
            pose = 0.4 * torch.randn(batch, 21, 3, generator=g)
            betas = model.default_betas(batch)
            repeats = 20 if batch < 512 else 5
            row = {}
            inputs = (trans, orient, pose, betas)
            for lod in ("full", "proxy", "markers"):
                row[lod] = 1e3 * best_time(
                    lambda lod=lod, inputs=inputs: model.forward(*inputs, lod=lod), repeats)

            # anny's own input, built outside the timed call so that anny is timed alone
            delta = torch.eye(4).repeat(batch, len(labels), 1, 1)
            rotations = axis_angle_to_matrix(torch.cat([orient[:, None], pose], 1))
            for j, name in enumerate(body.JOINT_NAMES):
                for bone in ANNY_BONES[name]:
                    delta[:, labels.index(bone), :3, :3] = rotations[:, j]
            delta[:, 0, :3, 3] = trans

            def anny_direct(delta=delta, betas=betas):
                return anny_model(pose_parameters=delta, phenotype_kwargs=betas)

            row["anny_direct_full"] = 1e3 * best_time(anny_direct, repeats)
            results["ms"][f"B={batch}"] = {k: round(v, 2) for k, v in row.items()}
    ms = results["ms"]
    results["targets"] = {
        "markers_B512_ms": ms["B=512"]["markers"],
        "markers_B512_under_60ms": ms["B=512"]["markers"] < 60,
        "full_B64_ratio_to_anny": round(ms["B=64"]["full"] / ms["B=64"]["anny_direct_full"], 3),
        "full_B64_within_1.2x": ms["B=64"]["full"] <= 1.2 * ms["B=64"]["anny_direct_full"],
    }
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
