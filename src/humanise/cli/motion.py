"""``humanise motion ...``: make, import and inspect motion clips."""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections import Counter
from pathlib import Path
from typing import Any

from humanise.cli.options import (
    check_output_dir,
    check_output_file,
    finite_float,
    int_range,
    nonempty_path,
    nonneg_int,
    output_dir,
    output_file,
    seed,
)
from humanise.synth.actions import REGISTRY, names

MAX_LIBRARY = 100_000  # clips per action


def _style_value(text: str) -> tuple[str, Any]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    name, value = text.split("=", 1)
    try:
        number = float(value)
    except ValueError:
        return name, value
    if not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"{name}: expected a finite number, got {value!r}")
    return name, number


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "motion", help="make, import and inspect motion clips",
        description="Make procedural motion clips, import BVH / AMASS / BABEL motions onto "
                    "the body model, and measure clips.")
    commands = parser.add_subparsers(dest="motion_command", metavar="COMMAND", required=True)

    make = commands.add_parser(
        "make", help="generate procedural clips (the embedded default motion source)",
        description=f"Generate a procedural clip of an action ({', '.join(names())}; "
                    "30-120 frames at 30 fps) from a kinematic model of gait and "
                    "transitions, varied by seed. With --library N, write N clips of every "
                    "action (seeds 0..N-1) into the folder --out; files already there are "
                    "kept, so an interrupted run resumes.")
    make.add_argument("--action", choices=names(), help="action (required without --library)")
    make.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    make.add_argument("--library", type=int_range(1, MAX_LIBRARY), metavar="N",
                      help="write N clips per action into the folder --out")
    make.add_argument("--style", type=_style_value, action="append", default=[],
                      metavar="NAME=VALUE",
                      help="fix a style value, e.g. seat_height_m=0.45 or head_side=left "
                           "(names: see a clip's source.style in `motion info --json`)")
    make.add_argument("--backend", default="anny", help="body backend (default anny)")
    make.add_argument("--out", type=nonempty_path, required=True, help="output .npz (or folder)")
    make.set_defaults(handler=run_make)

    imp = commands.add_parser(
        "import", help="import a BVH or AMASS clip onto the body model",
        description="Import a BVH file (MotionBuilder or 3dsMax-style joint names, any "
                    "channel order) or an AMASS .npz (SMPL-X stageii or SMPL+H poses), "
                    "retarget it onto the body model, resample to 30 fps, put the floor at "
                    "z = 0 and lock the planted feet.")
    imp.add_argument("path", type=Path, help=".bvh or AMASS .npz")
    imp.add_argument("--action", help="action label to store (walk, sit, stand_up, ...)")
    imp.add_argument("--scale", type=finite_float(0.0, 1000.0, low_open=True),
                     help="BVH units to metres, in (0, 1000] (default: match the body "
                          "model's leg length)")
    imp.add_argument("--as-is", action="store_true",
                     help="BVH: keep the clip as the file has it, without grounding it on "
                          "the floor or locking its feet (for a clip humanise export wrote)")
    imp.add_argument("--backend", default="anny", help="body backend (default anny)")
    imp.add_argument("--out", type=output_file(".npz"), required=True, help="output .npz")
    imp.set_defaults(handler=run_import)

    babel = commands.add_parser(
        "babel", help="cut BABEL action segments out of AMASS clips",
        description="Cut the 1-4 s segments of the given actions out of AMASS clips using "
                    "BABEL labels (matching act_cat, falling back to the sequence label), "
                    "one .npz per segment in the folder --out.")
    babel.add_argument("--labels", type=Path, nargs="+", required=True,
                       help="BABEL train.json / val.json")
    babel.add_argument("--amass", type=Path, required=True, help="AMASS root folder")
    with_babel = [a for a, rules in REGISTRY.items() if rules.babel]
    babel.add_argument("--action", choices=with_babel, nargs="+", default=with_babel,
                       help="actions to import (default: every action BABEL names)")
    babel.add_argument("--backend", default="anny", help="body backend (default anny)")
    babel.add_argument("--out", type=output_dir, required=True, help="output folder")
    babel.set_defaults(handler=run_babel)

    info = commands.add_parser(
        "info", help="measure a clip",
        description="Measure a clip through the body model: fps, frames, duration, action, "
                    "median pelvis height, net horizontal displacement of the pelvis, foot "
                    "skating (worst stance: horizontal path of the foot's floor-contact "
                    "vertices), lowest foot point, largest pelvis step between frames.")
    info.add_argument("path", type=Path, help="motion .npz (or .bvh / AMASS .npz)")
    info.add_argument("--sample-index", type=nonneg_int, default=0,
                      help="sample of a file holding several (default 0)")
    info.add_argument("--json", action="store_true", help="print JSON")
    info.set_defaults(handler=run_info)


def _model(backend: str):
    from humanise import body

    return body.load(backend)


def run_make(args: argparse.Namespace) -> int:
    from humanise.errors import UserError
    from humanise.motion import save_motion

    if args.library is None:
        if args.action is None:
            raise UserError("motion make needs --action (or --library N)")
        check_output_file(args.out, (".npz",))
        motion = _procedural(args.action, args.seed, _model(args.backend), dict(args.style))
        save_motion(motion, args.out)
        print(f"wrote {args.out}: {args.action}, {motion.num_frames} frames")
        return 0
    from tqdm import tqdm

    check_output_dir(args.out)
    model = _model(args.backend)
    actions = [args.action] if args.action else list(names())
    jobs = [(a, s) for a in actions for s in range(args.seed, args.seed + args.library)]
    made = 0
    for action, clip_seed in tqdm(jobs, desc="motion library", unit="clip",
                                  disable=not sys.stderr.isatty()):
        path = args.out / f"{action}_{clip_seed:05d}.npz"
        if path.exists():
            continue
        save_motion(_procedural(action, clip_seed, model, dict(args.style)), path)
        made += 1
    print(f"wrote {made} clips to {args.out} ({len(jobs) - made} already there)")
    return 0


def _procedural(action: str, clip_seed: int, model, style: dict[str, Any]):
    """A procedural clip; bad style values (a ``ValueError`` of the generator, or a clip
    that comes out non-finite) are the user's error."""
    from humanise.errors import UserError
    from humanise.synth.actions import procedural

    try:
        motion = procedural(action, clip_seed, model=model, **style)
    except ValueError as err:
        raise UserError(f"--style: {err}") from None
    if not motion.is_finite():
        raise UserError(f"--style {style}: the {action} clip comes out with non-finite values")
    return motion


def run_import(args: argparse.Namespace) -> int:
    from humanise.motion import load, save_motion
    from humanise.motion.types import check_body

    model = _model(args.backend)
    motion = load(args.path, model, action=args.action, scale=args.scale,
                  clean=not args.as_is)
    check_body(motion, model, args.path)  # a clip of ours is read as it is
    save_motion(motion, args.out)
    print(f"wrote {args.out}: {motion.num_frames} frames at {motion.fps:g} fps")
    return 0


def run_babel(args: argparse.Namespace) -> int:
    from humanise.motion import save_motion
    from humanise.motion.babel import babel_motions

    skipped: Counter[str] = Counter()
    counts: Counter[str] = Counter()
    categories = {action: REGISTRY[action].babel for action in args.action}
    for motion in babel_motions(args.labels, args.amass, categories, _model(args.backend),
                                skipped):
        # the sequence id comes from the label file: keep it to one safe file name
        sid = re.sub(r"[^A-Za-z0-9_-]", "_", str(motion.source["babel_sid"]))
        name = f"{motion.action}_{sid}_{motion.source['frames'][0]:05d}"
        save_motion(motion, args.out / f"{name}.npz")
        counts[str(motion.action)] += 1
    print(json.dumps({"written": dict(counts), "skipped": dict(skipped)}))
    return 0


def run_info(args: argparse.Namespace) -> int:
    from humanise.motion import is_humanise_motion, load, load_motion
    from humanise.motion.measures import measure
    from humanise.motion.types import check_body

    path = args.path
    if path.suffix.lower() == ".npz" and path.is_file() and is_humanise_motion(path):
        motion = load_motion(path, args.sample_index)
    else:
        motion = load(path)
    model = _model(motion.body_backend)
    check_body(motion, model, path)
    summary = measure(motion, model)
    if args.json:
        print(json.dumps(summary))
        return 0
    for key, value in summary.items():
        print(f"{key:>20}: {round(value, 4) if isinstance(value, float) else value}")
    return 0
