"""``humanise render``: a motion in a scene as an MP4, a GIF or a PNG, without a display."""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

from humanise.cli.options import finite_float, int_range, nonneg_int, output_file, scene_spec

MAX_VIDEO_FPS = 240.0
MAX_STRIP = 1000

log = logging.getLogger("humanise.cli.render")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "render", help="render a motion in a scene to .mp4, .gif or .png",
        description="Render a motion in a scene offline with the built-in software "
                    "rasteriser (numpy; no GPU or display needed). A video has one frame per "
                    "motion frame; a .png shows the anchor frame (or --frame), or with "
                    "--strip N, N poses spread over the clip in one picture.")
    parser.add_argument("--scene", required=True, metavar="S", type=scene_spec,
                        help="ScanNet folder, .glb/.gltf, .npz, or procedural:SEED")
    parser.add_argument("--motion", required=True, type=Path, metavar="M.npz",
                        help="motion file")
    parser.add_argument("--sample-index", type=nonneg_int, default=0, metavar="I",
                        help="sample of a K-sample motion file (default 0)")
    parser.add_argument("--out", required=True, type=output_file(".mp4", ".gif", ".png"),
                        metavar="FILE",
                        help="output: .mp4, .gif or .png")
    parser.add_argument("--view", choices=("side", "top"), default="side",
                        help="side: perspective across the motion (default); top: the room "
                             "from above")
    parser.add_argument("--strip", type=int_range(1, MAX_STRIP), metavar="N",
                        help="N poses of the clip in one .png, 1 to 1000 (later poses more "
                             "opaque)")
    parser.add_argument("--frame", type=int, metavar="T",
                        help="frame of a single .png (default: the anchor frame)")
    parser.add_argument("--attention", type=Path, metavar="W",
                        help="colour the scene points by per-point weights: a .npy of [N] "
                             "floats, or a humanise generate .npz (its [CLS] attention)")
    parser.add_argument("--fps", type=finite_float(1.0, MAX_VIDEO_FPS),
                        help="video frame rate, 1 to 240 (default: the motion's; another "
                             "rate resamples the motion)")
    parser.add_argument("--size", default="640x480", metavar="WxH",
                        help="image size in pixels (default 640x480)")
    parser.add_argument("--mesh", choices=("proxy", "full"), default="proxy",
                        help="body mesh: the low-resolution proxy (default) or the full mesh")
    parser.add_argument("--keep-walls", action="store_true",
                        help="do not cut away the walls between the camera and the room")
    parser.add_argument("--no-time-label", action="store_true",
                        help="leave the time and frame number out of video frames")
    parser.set_defaults(handler=run_render)


def run_render(args: argparse.Namespace) -> int:
    from humanise import body
    from humanise.motion import load_motion
    from humanise.motion.types import check_body
    from humanise.scene.specs import load_scene_spec
    from humanise.viz.render import RenderOptions, check_output, parse_size, render_to_file
    from humanise.viz.sources import load_steps, load_weights

    if args.out.suffix.lower() in (".mp4", ".gif"):
        from humanise.extras import require

        require("render", f"a {args.out.suffix.lower()} render")
    width, height = parse_size(args.size)
    check_output(args.out, args.strip, width, height)
    motion = load_motion(args.motion, args.sample_index)
    scene = load_scene_spec(args.scene)
    weights = None
    if args.attention is not None:
        weights = load_weights(args.attention, scene.num_points)
    options = RenderOptions(width=width, height=height, view=args.view, lod=args.mesh,
                            cut_walls=not args.keep_walls, time_label=not args.no_time_label,
                            steps=load_steps(args.motion))
    start = time.perf_counter()
    model = body.load(motion.body_backend)
    check_body(motion, model, args.motion)
    out = render_to_file(scene, motion, model, args.out, options, fps=args.fps,
                         strip=args.strip, frame=args.frame, weights=weights,
                         progress=sys.stderr.isatty())
    log.info("wrote %s in %.1f s", out, time.perf_counter() - start)
    return 0
