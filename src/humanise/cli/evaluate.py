"""``humanise eval``: paper Table 2 (and the Table A3 baselines) for trained runs."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    from humanise.cli.options import (
        existing_dir,
        int_range,
        nonempty_path,
        output_file,
        scene_spec,
    )
    from humanise.eval.runner import BASELINES, EvalOptions

    parser = subparsers.add_parser(
        "eval", help="evaluate trained runs: paper Table 2 as JSON and Markdown",
        description="Compute the reconstruction and generation metrics of docs/metrics.md "
                    "for one or more runs (rows of the table: models, ablations, baselines) "
                    "on a dataset split, or on a cases file in a scene the models never "
                    "saw. Writes OUT.json with every figure per action, overall and per "
                    "case, and OUT.md beside it with the table, which it also prints. The "
                    "action accuracy and FID come from the first run's action recogniser "
                    "(humanise train-recognizer), or --recognizer's.",
        epilog="examples:\n"
               "  humanise eval --checkpoint runs/cpu runs/grounded --data data/big "
               "--out eval/table2.json\n"
               "  humanise eval --checkpoint runs/grounded --baseline gt-action-target "
               "--data data/big --out eval/a3.json\n"
               "  humanise eval --checkpoint runs/cpu --cases benchmarks/cases/"
               "living_room.json --scene ../shared/realdata/living_room/living_room.glb --out "
               "eval/room.json",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", type=nonempty_path, nargs="+", required=True,
                        metavar="RUN", help="run folders of humanise train (one row each)")
    parser.add_argument("--data", type=existing_dir, help="dataset folder to evaluate on")
    parser.add_argument("--split", default="test", choices=("train", "val", "test"),
                        help="its split (default test)")
    parser.add_argument("--cases", type=nonempty_path, metavar="FILE",
                        help="a cases file (see docs/metrics.md) instead of a dataset")
    parser.add_argument("--scene", type=scene_spec, metavar="S",
                        help="the scene of --cases (.glb, .npz, ScanNet folder, "
                             "procedural:SEED)")
    parser.add_argument("--samples", type=int_range(1, 256), default=10,
                        help="samples per case judged (default 10)")
    parser.add_argument("--apd-samples", type=int_range(1, 256), default=20,
                        help="samples per case for the APD (default 20)")
    parser.add_argument("--plausibility-samples", type=int_range(0, 256),
                        default=EvalOptions.plausibility_samples, metavar="N",
                        help="of the judged samples, how many get the physical "
                             "plausibility measures, about 0.1 s each (default "
                             f"{EvalOptions.plausibility_samples})")
    parser.add_argument("--baseline", choices=BASELINES, default="none",
                        help="feed the true action (gt-action) or the true action and "
                             "target centre (gt-action-target): paper Table A3")
    parser.add_argument("--limit", type=int_range(1), metavar="N",
                        help="evaluate N cases spread evenly over the split")
    parser.add_argument("--recognizer", type=nonempty_path, metavar="DIR",
                        help="folder with recognizer.* (default: the first run's)")
    parser.add_argument("--seed", type=int_range(0), default=0, help="seed (default 0)")
    parser.add_argument("--device", choices=("cpu", "cuda"), default="cpu")
    parser.add_argument("--workers", type=int_range(1, 64), default=1, metavar="N",
                        help="worker processes that share the cases out, one core each "
                             "(default 1: this process); the figures do not depend on it "
                             "(with refinement, only to within its float rounding)")
    parser.add_argument("--out", type=output_file(".json"), required=True,
                        metavar="OUT.json")
    parser.add_argument("--no-refine", action="store_true",
                        help="judge the decoded motions without the refinement that "
                             "generation applies by default")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.set_defaults(handler=run_eval)


def run_eval(args: argparse.Namespace) -> int:
    from humanise.errors import UserError
    from humanise.eval.evaluate import evaluate
    from humanise.eval.runner import EvalOptions
    from humanise.eval.table import markdown

    if args.cases is not None and args.data is not None:
        raise UserError("give --data or --cases, not both")
    options = EvalOptions(samples=args.samples, apd_samples=args.apd_samples,
                          plausibility_samples=min(args.plausibility_samples, args.samples),
                          baseline=args.baseline, seed=args.seed,
                          refine=not args.no_refine,
                          progress=not args.no_progress)
    report = evaluate([Path(p) for p in args.checkpoint], options, args.out, data=args.data,
                      split=args.split, cases_file=args.cases, scene=args.scene,
                      recognizer=args.recognizer, limit=args.limit, device=args.device,
                      workers=args.workers)
    print(markdown(json.loads(args.out.read_text())), end="")
    print(json.dumps({"out": str(args.out), "table": str(args.out.with_suffix(".md")),
                      "cases": report["cases"], "seconds": report["seconds"]}))
    return 0
