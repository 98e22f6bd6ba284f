"""``humanise export``: a motion file to BVH, glTF/GLB or the AMASS npz layout."""

from __future__ import annotations

import argparse
from pathlib import Path

from humanise.cli.options import nonneg_int, output_file, scene_spec


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "export", help="export a motion to BVH, glTF/GLB or SMPL-X (AMASS npz)",
        description="Export one sample of a motion file (humanise generate, motion make or "
                    "import, a dataset's clip) for animation tools. bvh: the 22-joint "
                    "skeleton with the body's own rest offsets, y-up, metres (Blender, "
                    "MotionBuilder; humanise motion import --as-is reads it back). gltf: "
                    "the skinned body mesh, its skeleton and the animation, as .glb or "
                    ".gltf (Blender, three.js, game engines), optionally with the scene's "
                    "points. smplx: the AMASS npz layout (trans, root_orient, pose_body, "
                    "betas, mocap_frame_rate) of a motion posed on the smplx backend.")
    parser.add_argument("motion", type=Path, metavar="MOTION.npz", help="motion file")
    parser.add_argument("--sample", "--sample-index", dest="sample", type=nonneg_int,
                        default=0, metavar="I",
                        help="sample of a K-sample motion file (default 0)")
    parser.add_argument("--format", choices=("bvh", "gltf", "smplx"),
                        help="output format (default: from the --out ending: .bvh, "
                             ".glb/.gltf, .npz)")
    parser.add_argument("--scene", type=scene_spec, metavar="S",
                        help="gltf only: add this scene's points (ScanNet folder, "
                             ".glb/.gltf, .npz, procedural:SEED)")
    parser.add_argument("--out", required=True, metavar="FILE",
                        type=output_file(".bvh", ".glb", ".gltf", ".npz"),
                        help="output file: .bvh, .glb, .gltf or .npz")
    parser.set_defaults(handler=run_export)


def run_export(args: argparse.Namespace) -> int:
    from humanise import body
    from humanise.export import check_exportable, export_motion, format_of
    from humanise.motion import load_motion
    from humanise.motion.types import check_body

    format = args.format or format_of(args.out)
    motion = load_motion(args.motion, args.sample)
    check_exportable(motion, format, args.motion)
    model = body.load(motion.body_backend)
    check_body(motion, model, args.motion)
    scene = None
    if args.scene is not None:
        from humanise.scene.specs import load_scene_spec

        scene = load_scene_spec(args.scene)
    out = export_motion(motion, model, args.out, format, scene)
    print(f"wrote {out}: {format}, {motion.num_frames} frames at {motion.fps:g} fps")
    return 0
