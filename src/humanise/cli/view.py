"""``humanise view``: the interactive viewer in the browser (viser)."""

from __future__ import annotations

import argparse
import logging
import threading
from pathlib import Path

from humanise.cli.options import nonempty_path, port, scene_spec
from humanise.errors import UserError

log = logging.getLogger("humanise.cli.view")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "view", help="show scenes, motions and dataset samples in the browser",
        description="Start a viewer (viser) in the browser: the scene's points (own colours "
                    "or by class), target and anchor objects, the bodies of one or more "
                    "motions with a timeline and a ghost trail, and a dataset's samples with "
                    "their sentences (next/previous, filters by action and split), and a "
                    "Generate panel: type a sentence and see the k motions of the shipped "
                    "model (or --checkpoint's) in the scene, the predicted target and the "
                    "attention. Binds to "
                    "127.0.0.1 unless --host says otherwise; Ctrl-C stops it.",
        epilog='example: humanise view --scene procedural:1007 --checkpoint runs/cpu')
    parser.add_argument("--scene", metavar="S", type=scene_spec,
                        help="ScanNet folder, .glb/.gltf, .npz, or procedural:SEED")
    parser.add_argument("--motion", type=Path, nargs="+", action="extend", default=[],
                        metavar="M.npz",
                        help="motion files (all samples of K-sample files are shown)")
    parser.add_argument("--data", type=Path, metavar="DIR",
                        help="a dataset folder to browse (its samples bring their scenes)")
    parser.add_argument("--sample", metavar="ID", help="dataset sample id to start at")
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    parser.add_argument("--port", type=port, default=8080,
                        help="port, 1 to 65535 (default 8080; the next free one if taken)")
    parser.add_argument("--mesh", choices=("full", "proxy"), default="full",
                        help="body mesh: full (default) or the low-resolution proxy")
    parser.add_argument("--checkpoint", type=nonempty_path, metavar="RUN",
                        help="run folder of humanise train (or its model.json) for the "
                             "Generate panel (default: the checkpoint shipped with humanise)")
    parser.add_argument("--device", choices=("cpu", "cuda"), default="cpu",
                        help="where the model of --checkpoint runs (default cpu)")
    parser.add_argument("--no-refine", action="store_true",
                        help="show the Generate panel's motions as decoded, without the "
                             "contact and penetration refinement")
    parser.set_defaults(handler=run_view)


def build_app(args: argparse.Namespace, server=None):
    """The viewer for the parsed arguments, serving every tab that connects an app of its
    own (``humanise.viz.tabs``); ``UserError`` for bad input."""
    from humanise.extras import require

    require("viewer", "humanise view")
    from humanise.scene.specs import load_scene_spec
    from humanise.viz.generate_panel import TakingTurns, load_generator
    from humanise.viz.panels import default_panels
    from humanise.viz.sources import load_motion_files, load_steps
    from humanise.viz.tabs import TabbedViewer
    from humanise.viz.viewer import ViewerApp, make_server

    checkpoint = getattr(args, "checkpoint", None)

    if args.sample is not None and args.data is None:
        raise UserError("--sample needs --data")
    if args.data is not None and args.scene is not None:
        raise UserError("--scene and --data both give a scene: pass one of them")
    motions = load_motion_files(list(args.motion))
    # a multi-step file's steps on the timeline (the first file that has them)
    steps = next((found for found in map(load_steps, args.motion) if found), ())
    scene = load_scene_spec(args.scene) if args.scene is not None else None
    browser = None
    if args.data is not None:
        if not args.data.is_dir():
            raise UserError("dataset folder not found", args.data)
        try:
            from humanise.data import open_dataset  # type: ignore[attr-defined]
        except ImportError as err:
            raise UserError(f"cannot read datasets with this humanise ({err})",
                            args.data) from None
        from humanise.viz.browse import DatasetBrowser

        browser = DatasetBrowser(open_dataset(args.data))
        if len(browser) == 0:
            raise UserError("the dataset has no samples", args.data)
        if args.sample is not None and args.sample not in browser.sample_ids:
            raise UserError(f"no sample {args.sample!r} in the dataset", args.data)
    generator = None
    if checkpoint is not None and scene is None and browser is None:
        raise UserError("--checkpoint needs a scene to generate in: pass --scene (or --data)")
    if checkpoint is not None:
        generator = load_generator(checkpoint, getattr(args, "device", "cpu"))
    elif scene is not None or browser is not None:
        try:  # without --checkpoint, the checkpoint shipped with humanise generates
            generator = load_generator(None, getattr(args, "device", "cpu"))
        except UserError as err:
            log.info("no Generate panel: %s", err)
    server = server or make_server(args.host, args.port)
    shared = None if generator is None else TakingTurns(generator)
    refine = not getattr(args, "no_refine", False)

    def make_app(client) -> ViewerApp:  # each tab its own app: humanise.viz.tabs
        panels = default_panels(None if browser is None else browser.fresh(),
                                extra_motions=motions, start=args.sample, generator=shared,
                                refine=refine)
        app = ViewerApp(server, panels, lod=args.mesh, client=client)
        if browser is None:
            app.set_scene(scene)
            app.set_motions(motions, steps)
        return app

    return TabbedViewer(server, make_app)


def run_view(args: argparse.Namespace) -> int:
    from humanise.viz.viewer import url

    app = build_app(args)
    log.info("viewer at %s (Ctrl-C to stop)", url(app.server))
    try:
        threading.Event().wait()
    finally:
        app.stop()
    return 0
