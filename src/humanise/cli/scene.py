"""``humanise scene ...``: make, inspect and convert scenes."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from humanise.cli.options import (
    check_output_dir,
    check_output_file,
    finite_float,
    nonempty_path,
    output_file,
    seed,
)
from humanise.errors import about

MAX_POINTS_PER_M2 = 20_000.0  # 0.7 cm spacing; denser samplings run out of memory


def register(subparsers: argparse._SubParsersAction) -> None:
    from humanise.scene.rooms import ROOM_TYPES

    parser = subparsers.add_parser("scene", help="make, inspect and convert scenes",
                                   description="Make, inspect and convert scenes.")
    commands = parser.add_subparsers(dest="scene_command", metavar="COMMAND", required=True)

    make = commands.add_parser(
        "make", help="generate a procedural furnished room",
        description="Generate a procedural furnished room (the embedded default scene "
                    "source) and save it in the project's .npz scene format. The same seed "
                    "gives the same scene, bit for bit.")
    make.add_argument("--seed", type=seed, required=True, help="random seed (0 or more)")
    make.add_argument("--room-type", choices=ROOM_TYPES,
                      help="room type (default: drawn from the seed)")
    make.add_argument("--points-per-m2", type=finite_float(1.0, MAX_POINTS_PER_M2),
                      default=1500.0,
                      help="surface sampling density, 1 to 20000 (default 1500, about 2.6 cm "
                           "spacing)")
    make.add_argument("--out", type=output_file(".npz"), required=True,
                      help="output .npz file")
    make.set_defaults(handler=run_make)

    info = commands.add_parser(
        "info", help="describe a scene",
        description="Describe a scene: point count, floor height, bounds and objects "
                    "(id, label, NYU40 class, box centre, size and yaw).")
    info.add_argument("path", type=Path, help="ScanNet folder, .glb/.gltf or .npz")
    info.add_argument("--label-map", type=Path,
                      help="raw category -> NYU40 mapping (.tsv from ScanNet, or .json)")
    info.add_argument("--json", action="store_true", help="print JSON")
    info.set_defaults(handler=run_info)

    export = commands.add_parser(
        "export", help="convert a scene to another format",
        description="Convert a scene. --format scannet writes a ScanNet v2 scan folder "
                    "(<id>_vh_clean_2.ply, <id>.aggregation.json, "
                    "<id>_vh_clean_2.0.010000.segs.json) under --out.")
    export.add_argument("path", type=Path, help="ScanNet folder, .glb/.gltf or .npz")
    export.add_argument("--format", choices=("scannet", "npz"), required=True)
    export.add_argument("--out", type=nonempty_path, required=True,
                        help="output folder (scannet) or .npz file")
    export.add_argument("--normalise", action="store_true",
                        help="put the floor at z = 0 before writing")
    export.set_defaults(handler=run_export)

    layouts = commands.add_parser(
        "layouts", help="lay out a real room's furniture assets anew",
        description="Write each layout of a room layouts file (a real room's shell with its "
                    "furniture assets placed anew; format in humanise.scene.layouts, e.g. "
                    "benchmarks/layouts/living_room.json) as OUT/<layout id>.npz, a folder "
                    "`humanise synth --scenes` reads: rooms no model trained on.")
    layouts.add_argument("path", type=Path, help="room layouts file (.json)")
    layouts.add_argument("--assets", type=Path,
                         help="folder of the shell and asset files (default: the layout "
                              "file's folder), e.g. ../shared/realdata/living_room/assets")
    layouts.add_argument("--split", choices=("train", "test"),
                         help="only the layouts of this split (default: all)")
    layouts.add_argument("--out", type=nonempty_path, required=True, help="output folder")
    layouts.set_defaults(handler=run_layouts)


def run_make(args: argparse.Namespace) -> int:
    from humanise.scene import procedural, save_scene

    scene = procedural(args.seed, room_type=args.room_type, points_per_m2=args.points_per_m2)
    save_scene(scene, args.out)
    print(f"wrote {args.out}: {scene.meta['room_type']}, {scene.num_points} points, "
          f"{len(scene.objects)} objects")
    return 0


def scene_summary(scene) -> dict:
    from humanise.scene import floor_height

    low, high = scene.points.min(0), scene.points.max(0)
    return {
        "scene_id": scene.scene_id,
        "num_points": int(scene.num_points),
        "floor_z": round(floor_height(scene), 4),
        "bounds": [[round(float(v), 4) for v in low], [round(float(v), 4) for v in high]],
        "objects": [{"id": o.id, "label": o.label, "nyu40": o.nyu40,
                     "center": [round(float(v), 4) for v in o.center],
                     "size": [round(float(v), 4) for v in o.size],
                     "yaw": round(float(o.yaw), 4)} for o in scene.objects],
    }


def _load(path: Path, label_map_path: Path | None = None):
    from humanise.scene import LabelMap, load

    return load(path, label_map=LabelMap.from_file(label_map_path))


def run_info(args: argparse.Namespace) -> int:
    scene = _load(args.path, args.label_map)
    with about(args.path):  # "no floor" and the like name the file the scene came from
        summary = scene_summary(scene)
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"{summary['scene_id']}: {summary['num_points']} points, floor at z = "
          f"{summary['floor_z']} m, bounds {summary['bounds']}")
    for o in summary["objects"]:
        print(f"  {o['id']:>4}  {o['label']:<14} nyu40={o['nyu40']:<3} centre={o['center']} "
              f"size={o['size']} yaw={o['yaw']}")
    return 0


def run_export(args: argparse.Namespace) -> int:
    from humanise.scene import normalise, save_scene

    if args.format == "scannet":
        check_output_dir(args.out)
    else:
        check_output_file(args.out, (".npz",))
    scene = _load(args.path)
    with about(args.path):
        if args.normalise:
            scene = normalise(scene)
    if args.format == "scannet":
        from humanise.scene.scannet import export_scannet

        with about(args.path):  # the scene's id names the folder
            folder = export_scannet(scene, args.out)
        print(f"wrote {folder}")
    else:
        save_scene(scene, args.out)
        print(f"wrote {args.out}")
    return 0


def run_layouts(args: argparse.Namespace) -> int:
    from humanise.scene import save_scene
    from humanise.scene.layouts import load_layout, read_layouts

    check_output_dir(args.out)
    shell, layouts = read_layouts(args.path)
    chosen = [layout for layout in layouts if args.split in (None, layout.split)]
    assets = args.assets if args.assets is not None else args.path.parent
    scenes = [load_layout(assets, shell, layout) for layout in chosen]  # all read, then written
    args.out.mkdir(parents=True, exist_ok=True)
    for layout, scene in zip(chosen, scenes, strict=True):
        save_scene(scene, args.out / f"{layout.id}.npz")
        print(f"wrote {args.out / (layout.id + '.npz')}: {layout.split}, {scene.num_points} "
              f"points, {len(scene.objects)} objects")
    return 0
