"""``humanise body ...``: inspect the body model."""

from __future__ import annotations

import argparse
import json


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("body", help="inspect the body model",
                                   description="Inspect the body model.")
    commands = parser.add_subparsers(dest="body_command", metavar="COMMAND", required=True)
    info = commands.add_parser(
        "info", help="print the body model's sizes, joints and rest height",
        description="Print the body model's vertex, face, joint and marker counts, the "
                    "canonical joint names and the rest-pose height (metres) of the "
                    "average body shape.")
    info.add_argument("--backend", default="anny", choices=("anny", "smplx"),
                      help="body backend (default: anny; smplx needs $HUMANISE_SMPLX_DIR)")
    info.add_argument("--json", action="store_true", help="print JSON instead of text")
    info.set_defaults(handler=run_info)


def run_info(args: argparse.Namespace) -> int:
    from humanise import body

    model = body.load(args.backend)
    info = {
        "backend": model.backend,
        "num_vertices": model.num_vertices,
        "num_faces": int(len(model.faces)),
        "num_joints": len(model.joint_names),
        "joint_names": list(model.joint_names),
        "num_markers": int(len(model.marker_vertex_ids)),
        "rest_height_m": round(body.rest_height(model), 4),
    }
    if args.json:
        print(json.dumps(info))
    else:
        for key, value in info.items():
            print(f"{key:>14}: {', '.join(value) if isinstance(value, list) else value}")
    return 0
