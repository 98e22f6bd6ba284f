"""Body forward pass on the CPU: full mesh, proxy and markers-only, B = 1, 64, 512.

Prints JSON. Targets (issue #2): markers-only B=512 under 60 ms; full mesh B=64 within 1.2x
of calling anny directly with the same pose. Run: ``python benchmarks/body_forward.py``.

Also the training loss's body model (``humanise.body.markers.SequenceMarkers``) on 32 clips x
60 frames, one shape per clip, forward and forward+backward, beside ``BodyModel.forward`` on
the flattened batch (key ``markers_seq_32x60``; target: new forward+backward, ``prepare``
included, under 150 ms). ``--sequences-only`` runs just that section.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from typing import Any

import torch

from humanise import body
from humanise.body.anny_backend import ANNY_BONES
from humanise.body.markers import SequenceMarkers
from humanise.geometry.rotations import axis_angle_to_matrix


def best_time(fn, repeats: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def sequence_markers_ms(model, clips: int = 32, frames: int = 60, repeats: int = 7) -> dict:
    """Old (``model.forward`` on ``clips * frames`` bodies, each clip's betas repeated) and
    new (``SequenceMarkers``) markers+joints, forward and forward+backward, in ms."""
    sequence = SequenceMarkers(model)
    g = torch.Generator().manual_seed(0)
    betas = torch.rand(clips, model.num_betas, generator=g)
    trans = torch.randn(clips, frames, 3, generator=g)
    axis_angle = 0.5 * torch.randn(clips, frames, 22, 3, generator=g)
    rotations = axis_angle_to_matrix(axis_angle)
    flat_betas = betas.repeat_interleave(frames, dim=0)
    leaves = {
        "trans": trans.reshape(-1, 3).clone().requires_grad_(),
        "orient": axis_angle[:, :, 0].reshape(-1, 3).clone().requires_grad_(),
        "pose": axis_angle[:, :, 1:].reshape(-1, 21, 3).clone().requires_grad_(),
        "seq_trans": trans.clone().requires_grad_(),
        "seq_rot": rotations.clone().requires_grad_(),
        "seq_aa": axis_angle.clone().requires_grad_(),
    }

    def old(shape):
        out = model.forward(leaves["trans"], leaves["orient"], leaves["pose"], shape,
                            lod="markers")
        return out.markers, out.joints

    def new():
        return sequence(sequence.prepare(betas), leaves["seq_trans"], leaves["seq_rot"])

    def new_axis_angle():
        aa = leaves["seq_aa"]
        return sequence.from_axis_angle(sequence.prepare(betas), leaves["seq_trans"],
                                        aa[:, :, 0], aa[:, :, 1:])

    rig = sequence.prepare(betas)

    def new_prepared():
        return sequence(rig, leaves["seq_trans"], leaves["seq_rot"])

    def backward(fn):
        def run():
            markers, joints = fn()
            (markers.sum() + joints.sum()).backward()
        return run

    cases = {
        "old_per_clip_betas": lambda: old(flat_betas),
        "old_shared_default_betas": lambda: old(None),
        "new": new,
        "new_from_axis_angle": new_axis_angle,
        "new_rig_prepared": new_prepared,
    }
    row = {}
    for name, fn in cases.items():
        row[f"{name}_fwd"] = 1e3 * best_time(fn, repeats)
        row[f"{name}_fwd_bwd"] = 1e3 * best_time(backward(fn), repeats)
    row["new_prepare_only"] = 1e3 * best_time(lambda: sequence.prepare(betas), repeats)
    with torch.no_grad():
        ref_markers, ref_joints = old(flat_betas)
        markers, joints = new()
    row["max_abs_error_m"] = max(
        (markers.reshape(ref_markers.shape) - ref_markers).abs().max().item(),
        (joints.reshape(ref_joints.shape) - ref_joints).abs().max().item())
    return {k: (round(v, 2) if k.endswith(("fwd", "bwd", "only")) else v)
            for k, v in row.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sequences-only", action="store_true",
                        help="only the 32 x 60 SequenceMarkers section")
    args = parser.parse_args()
    torch.set_num_threads(2)
    model: Any = body.load("anny")  # the anny backend (its anny instance is used below)
    if args.sequences_only:
        seq = sequence_markers_ms(model)
        print(json.dumps({"machine": platform.processor() or platform.machine(),
                          "threads": torch.get_num_threads(), "markers_seq_32x60": seq,
                          "targets": _sequence_targets(seq)}, indent=2))
        return
    anny_model = model._full  # the same anny instance, called directly
    labels = list(anny_model.bone_labels)
    results: dict[str, Any] = {"machine": platform.processor() or platform.machine(),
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
    results["markers_seq_32x60"] = seq = sequence_markers_ms(model)
    results["targets"].update(_sequence_targets(seq))
    print(json.dumps(results, indent=2))


def _sequence_targets(seq: dict) -> dict:
    return {
        "markers_seq_32x60_fwd_bwd_ms": seq["new_fwd_bwd"],
        "markers_seq_32x60_fwd_bwd_under_150ms": seq["new_fwd_bwd"] < 150,
    }


if __name__ == "__main__":
    main()
