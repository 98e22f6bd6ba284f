"""Training and generation speed of the motion model on this machine. Prints JSON.

- training clips per second of the ``cpu`` preset (frozen encoder, cached tokens and
  text features: the cost of a step is the motion model), and the share of a step spent
  in the body model (markers forward and backward for B x T bodies);
- one training step of the ``paper`` preset (B = 24, 32,768 scene points, width 512) on
  this CPU, its body-model share, and the peak memory of its forward (a child process);
- generation latency for k = 10, T = 60 in a scene already prepared (target < 0.5 s on 2
  cores), with the full-mesh decoding of the 600 bodies timed apart;
- on a CUDA device (``--device cuda``): ``paper`` training throughput in clips/s (the
  paper: 13.75 clips/s on a V100; target 140 on an H100).

Run: ``python benchmarks/training.py [--data DIR] [--steps 8] [--device cpu]``. Without
``--data`` a small procedural dataset is synthesised into a temporary folder first.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from humanise.model.batches import TokenCache, TrainingData, draw_augments, make_batch
from humanise.model.text_encoder import TextEncoder, TextFeatureCache
from humanise.train import presets
from humanise.train.loop import _loss, _optimizer, build_model
from humanise.train.markers import markers_function


def step_times(name: str, data_dir: Path, steps: int, device: torch.device,
               batch_size: int | None = None) -> dict:
    config = presets.get(name)
    if batch_size:
        config = presets.override(config, [f"optim.batch_size={batch_size}"])
    data = TrainingData.load(data_dir, "train", config.model, 0)
    text = TextEncoder(device=device)
    texts = TextFeatureCache(text)
    texts.add(data.texts)
    model = build_model(config, text.width, device)
    tokens = TokenCache(model.scene_encoder, data.scenes, config.data.yaw_bins, device)
    markers = markers_function(model.representation, device)
    optimizer = _optimizer(model, config)
    size = config.optim.batch_size
    rng = np.random.default_rng(0)

    def batch(i):
        chosen = [int(j) for j in rng.integers(0, len(data.clips), size)]
        augments = draw_augments(rng, size, config.data.yaw_bins, 0.5)
        return make_batch(data, chosen, augments, config.data.yaw_bins,
                          model.representation, texts, tokens, device)

    for scene in range(len(data.scenes)):  # fill the token cache outside the timing
        for b in range(config.data.yaw_bins):
            tokens.get(scene, b)
    amp = device.type == "cuda"
    times, body_times, frames = [], [], []
    for i in range(steps + 1):
        inputs = batch(i)
        sync(device)
        start = time.perf_counter()
        with torch.autocast("cuda", dtype=torch.bfloat16, enabled=amp):
            terms = _loss(model, model, inputs, config, markers)
        optimizer.zero_grad()
        terms["loss"].backward()
        optimizer.step()
        sync(device)
        if i:  # the first step warms up
            times.append(time.perf_counter() - start)
            frames.append(inputs.motion.shape[1])
            body_times.append(body_time(model, markers, inputs, device))
    step = float(np.median(times))
    return {"preset": name, "batch": size, "frames_padded": int(np.median(frames)),
            "step_s": round(step, 4), "clips_per_s": round(size / step, 2),
            "body_model_s": round(float(np.median(body_times)), 4),
            "body_model_share": round(float(np.median(body_times)) / step, 3)}


def body_time(model, markers, inputs, device) -> float:
    pelvis, rotations = model.representation.decode(inputs.motion)
    rotations = rotations.detach().requires_grad_()
    sync(device)
    start = time.perf_counter()
    out = markers(inputs.betas, pelvis - inputs.rest_pelvis[:, None], rotations)
    out.abs().sum().backward()
    sync(device)
    return time.perf_counter() - start


def sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize()


def generation(run_dir: Path) -> dict:
    from humanise import body
    from humanise.model.generator import Generator
    from humanise.scene import procedural

    generator = Generator.from_checkpoint(run_dir)
    room = procedural(3)
    generator.generate(room, "sit on the bed", k=10, frames=60)  # prepares the scene
    times = []
    for seed in range(5):
        start = time.perf_counter()
        result = generator.generate(room, "sit on the bed", k=10, frames=60, seed=seed)
        times.append(time.perf_counter() - start)
    model = body.load("anny")
    motions = result.motions
    start = time.perf_counter()
    with torch.no_grad():
        for m in motions:
            model.forward(torch.as_tensor(m.trans), torch.as_tensor(m.global_orient),
                          torch.as_tensor(m.body_pose), torch.as_tensor(m.betas)[None])
    mesh = time.perf_counter() - start
    latency = float(np.median(times))
    return {"k": 10, "frames": 60, "latency_s": round(latency, 4),
            "latency_under_0.5s": latency < 0.5, "mesh_decoding_s": round(mesh, 3)}


def paper_forward_memory(data_dir: Path) -> float:
    """Peak resident memory (GB) of a child process running one paper forward."""
    code = (
        "import resource, torch; from pathlib import Path\n"
        "from humanise.train import presets\n"
        "from humanise.model.network import HumaniseCVAE, SceneInput\n"
        "c = presets.get('paper').model\n"
        "m = HumaniseCVAE(c, 384)\n"
        "n = c.scene.num_points; B = 24\n"
        "g = torch.Generator().manual_seed(0)\n"
        "base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "s = SceneInput(torch.rand(1, n, 3, generator=g) * 4, torch.rand(1, n, 4), "
        "torch.zeros(1, n, dtype=torch.long))\n"
        "with torch.no_grad(): tok = m.scene_encoder(s.xyz, s.features)\n"
        "s = SceneInput(s.xyz.expand(B, -1, -1), s.features.expand(B, -1, -1), "
        "s.instance.expand(B, -1), tok.tokens.expand(B, -1, -1), tok.xyz.expand(B, -1, -1), "
        "tok.index.expand(B, -1))\n"
        "x = torch.randn(B, 120, m.representation.dim)\n"
        "out = m(s, torch.randn(B, 32, 384), torch.ones(B, 32, dtype=torch.bool), "
        "torch.full((B, 6), 0.5), x, torch.ones(B, 120, dtype=torch.bool), "
        "torch.ones(B, dtype=torch.long), torch.zeros(B, 3))\n"
        "out.motion.sum().backward()\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6)\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    return round(float(result.stdout.strip().splitlines()[-1]), 2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, help="dataset (default: synthesise a small one)")
    parser.add_argument("--steps", type=int, default=8)
    parser.add_argument("--device", default="cpu", choices=("cpu", "cuda"))
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    with tempfile.TemporaryDirectory() as tmp:
        data = args.data
        if data is None:
            from humanise.synth.config import SynthConfig
            from humanise.synth.pipeline import synthesize

            data = Path(tmp) / "data"
            synthesize(SynthConfig(scenes="procedural:6", motions="procedural:6"), data,
                       workers=2, progress=False)
        results: dict = {"machine": platform.processor() or platform.machine(),
                         "threads": torch.get_num_threads(), "device": str(device)}
        if device.type == "cuda":
            results["device_name"] = torch.cuda.get_device_name()
            results["paper"] = step_times("paper", data, args.steps, device)
            print(json.dumps(results, indent=2))
            return
        results["cpu"] = step_times("cpu", data, args.steps, device)
        results["paper_one_step"] = step_times("paper", data, 1, device)
        results["paper_forward_peak_rss_gb"] = paper_forward_memory(data)
        from humanise.train.loop import train

        run_dir = Path(tmp) / "run"
        train(data, run_dir, presets.override(presets.get("cpu"), ["optim.max_steps=2"]),
              progress=False)
        results["generation"] = generation(run_dir)
        results["max_rss_gb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6,
                                      2)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
