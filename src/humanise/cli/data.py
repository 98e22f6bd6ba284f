"""``humanise data ...``: inspect synthesised datasets."""

from __future__ import annotations

import argparse
import json

from humanise.cli.options import existing_dir


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("data", help="inspect synthesised datasets",
                                   description="Inspect synthesised datasets.")
    commands = parser.add_subparsers(dest="data_command", metavar="COMMAND", required=True)
    report = commands.add_parser(
        "report", help="QA report: counts, distributions, reject reasons, sample quality",
        description="Write DIR/report/report.json and PNG plots (counts per action, "
                    "category, split; clip and sentence lengths; reject reasons; quality: "
                    "collision distance, penetration rate, foot skating, floor contact, "
                    "distance to the target at the anchor frame). See docs/synthesis.md.")
    report.add_argument("path", type=existing_dir, help="dataset folder")
    report.add_argument("--json", action="store_true", help="print the report as JSON")
    report.add_argument("--backend", default="anny", help="body backend (default anny)")
    report.set_defaults(handler=run_report)


def run_report(args: argparse.Namespace) -> int:
    from humanise import body
    from humanise.data.report import report

    result = report(args.path, body.load(args.backend), progress=not args.json)
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"{result['samples']} samples from {result['scenes']} scenes and "
          f"{result['motions']} motions; per action {result['counts']['action']}; per split "
          f"{result['counts']['split']}")
    for key, stats in result["quality"].items():
        print(f"  {key:>26}: mean {stats['mean']:.4f}  median {stats['median']:.4f}  "
              f"p95 {stats['p95']:.4f}")
    shares = {a: f"{y['share']:.0%}" for a, y in result["yield"].items() if y["share"] is not None}
    if shares:
        print(f"usable (target, action) pairs with a sample: {shares}")
    fitted = {a: f"{y['share_of_fitted']:.0%}" for a, y in result["yield"].items()
              if y.get("share_of_fitted") is not None}
    if fitted and fitted != shares:
        print(f"... of those a fitted clip was made for: {fitted}")
    worst = [w for w in result["worst_samples"] if w["nontarget_penetration_rate"] > 0]
    if worst:
        print(f"worst non-target penetration: {worst[0]['sample_id']} "
              f"({worst[0]['nontarget_penetration_rate']:.0%} of frames); open it with "
              f"humanise view --data {args.path} --sample {worst[0]['sample_id']}")
    print(f"wrote {args.path / 'report'}")
    return 0
