"""The README's table of measured figures, filled from ``benchmarks/run_all.py``'s JSON.

Writes the section between ``<!-- figures:begin -->`` and ``<!-- figures:end -->`` in
README.md: a heading, a line citing the results file (its time, commit and machine) and,
optionally, a ``humanise eval`` JSON for the model-quality rows, then the table (what,
figure, unit, the command that produced it). A figure the files lack reads "not measured".
The section names the files it was made from, so ``--check`` (and tests/test_readme.py)
can remake it from them and compare.

Run: ``python benchmarks/readme_table.py [--results benchmarks/results.json]
[--eval eval/table2.json] [--readme README.md] [--check]``. Without ``--results`` or
``--eval`` the files the README cites are used (else ``benchmarks/results.json`` and no
evaluation; ``--eval none`` drops a cited one). ``--check`` writes nothing: it prints
the difference and exits 1 when the README's section is not what the files give.
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import re
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
BEGIN, END = "<!-- figures:begin -->", "<!-- figures:end -->"
SOURCE_TAG = "<!-- figures source: "
NOT_MEASURED = "not measured"
DEFAULT_RESULTS = "benchmarks/results.json"


@dataclass(frozen=True)
class Figure:
    """One row: ``key`` is the path into a benchmark's JSON (``source`` a benchmark's name)
    or, for ``source="eval"``, into the first model of a ``humanise eval`` report."""

    what: str
    source: str
    key: tuple[str, ...]
    unit: str
    digits: int
    scale: float = 1.0


FIGURES: tuple[Figure, ...] = (
    Figure("body forward pass, markers only, B = 512", "body_forward",
           ("ms", "B=512", "markers"), "ms", 1),
    Figure("body forward pass, full mesh, B = 64", "body_forward",
           ("ms", "B=64", "full"), "ms", 1),
    Figure("full mesh B = 64 over calling anny directly", "body_forward",
           ("targets", "full_B64_ratio_to_anny"), "×", 2),
    Figure("training loss's body model, 32 clips × 60 frames, forward + backward",
           "body_forward", ("markers_seq_32x60", "new_fwd_bwd"), "ms", 1),
    Figure("load and normalise a ScanNet-size scan (300k points)", "scene_io",
           ("scannet_load_normalise", "best_s"), "s", 2),
    Figure("generate a procedural room", "scene_io", ("procedural_generate", "mean_s"), "s", 3),
    Figure("import the CMU walk 131_02 (BVH, 1,247 frames)", "motion_sources",
           ("bvh_import_cmu_131_02", "best_s"), "s", 2),
    Figure("procedural clip, sit", "motion_sources", ("procedural_sit", "per_clip_ms"),
           "ms", 1),
    Figure("synthesis: accepted samples per minute per core", "synthesis",
           ("accepted_per_min_per_core",), "samples/min", 1),
    Figure("synthesis: speed-up from 1 to 2 workers, whole command", "synthesis",
           ("whole_command_s", "speedup"), "×", 2),
    Figure("synthesis: coarse-to-fine search over the exhaustive check", "synthesis",
           ("pruned_vs_exhaustive", "all", "speedup"), "×", 1),
    Figure("training, `cpu` preset", "training", ("cpu", "clips_per_s"), "clips/s", 1),
    Figure("training, `paper` preset, one step on the CPU", "training",
           ("paper_one_step", "step_s"), "s", 2),
    Figure("generation latency, k = 10, T = 60, scene prepared", "training",
           ("generation", "latency_s"), "s", 3),
    Figure("evaluation: goal distance of 10 samples, median per case", "eval_metrics",
           ("per_case_ms", "goal_distance_10_samples_ms", "median"), "ms", 1),
    Figure("evaluation: success test of 10 samples, median per case", "eval_metrics",
           ("per_case_ms", "success_10_samples_ms", "median"), "ms", 1),
    Figure("evaluation: physical plausibility of 1 sample, median per case", "eval_metrics",
           ("per_case_ms", "plausibility_1_sample_ms", "median"), "ms", 1),
    Figure("model quality: goal distance", "eval", ("overall", "goal_distance_m"), "m", 3),
    Figure("model quality: success rate", "eval", ("overall", "success"), "%", 1, 100.0),
    Figure("model quality: action recognition accuracy", "eval",
           ("overall", "action_recognised"), "%", 1, 100.0),
    Figure("model quality: APD (diversity)", "eval", ("overall", "apd_m"),
           "m", 3),
    Figure("model quality: FID", "eval", ("fid",), "", 2),
)
EVAL_COMMAND = "humanise eval --checkpoint RUN --data DIR --out eval/table2.json"


class MissingSection(LookupError):
    """The README has no figures section (no markers)."""


# --------------------------------------------------------------------------- values
def lookup(value: Any, key: tuple[str, ...]) -> Any:
    """``value[key[0]][key[1]]...``, None where a level is missing."""
    for part in key:
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value


def cell(value: Any, figure: Figure) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int | float) and value == value and abs(value) != float("inf"):
        return f"{value * figure.scale:.{figure.digits}f}"
    return NOT_MEASURED


def _code(text: str) -> str:
    return "`" + text.replace("|", "\\|") + "`"


def eval_command(report: dict[str, Any], ref: str | None) -> str:
    """The ``humanise eval`` command line that wrote ``report`` (options at their defaults
    left out)."""
    checkpoints = [str(m.get("checkpoint", m.get("name", "RUN"))) for m in report["models"]]
    parts = ["humanise eval --checkpoint", *checkpoints]
    source = str(report.get("cases_source", ""))
    split = re.fullmatch(r"(.*) \((train|val|test) split\)", source)
    if split:
        parts += ["--data", split[1]] + ([] if split[2] == "test" else ["--split", split[2]])
    elif " in " in source:
        cases, scene = source.split(" in ", 1)
        parts += ["--cases", cases, "--scene", scene]
    options = report.get("options", {})
    defaults = {"samples": 10, "apd_samples": 20, "plausibility_samples": 3,
                "baseline": "none", "seed": 0, "limit": None, "workers": 1}
    for name, default in defaults.items():
        if options.get(name, default) != default:
            parts += [f"--{name.replace('_', '-')}", str(options[name])]
    if options.get("refine", True) is False:  # reports before refinement existed lack it
        parts.append("--no-refine")
    return " ".join(parts + ["--out", ref or "FILE"])


def rows(results: dict[str, Any] | None,
         evaluation: dict[str, Any] | None = None,
         eval_ref: str | None = None) -> list[tuple[str, str, str, str]]:
    """(what, figure, unit, command) for every row of ``FIGURES``."""
    benchmarks = (results or {}).get("benchmarks", {})
    model = (evaluation or {}).get("models", [None])[0] if evaluation else None
    out = []
    for figure in FIGURES:
        if figure.source == "eval":
            value = lookup(model, figure.key)
            command = eval_command(evaluation, eval_ref) if evaluation else EVAL_COMMAND
        else:
            record = benchmarks.get(figure.source, {})
            value = lookup(record.get("result"), figure.key)
            command = record.get("command") or f"python benchmarks/{figure.source}.py"
        out.append((figure.what, cell(value, figure), figure.unit, command))
    return out


def table(row_list: list[tuple[str, str, str, str]]) -> str:
    lines = ["| what | figure | unit | command |", "|---|---|---|---|"]
    for what, figure, unit, command in row_list:
        lines.append(f"| {what} | {figure} | {unit} | {_code(command)} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------- the section
def _citation(results: dict[str, Any] | None, results_ref: str | None,
              evaluation: dict[str, Any] | None, eval_ref: str | None) -> str:
    if results is None:
        text = (f"No benchmark results yet (`{results_ref}` is absent)." if results_ref
                else "No benchmark results yet.")
    else:
        machine = results.get("machine", {})
        described = [machine.get("cpu_model") or machine.get("machine") or "an unnamed CPU"]
        if machine.get("cores"):
            described.append(f"{machine['cores']} cores")
        if machine.get("memory_gb"):
            described.append(f"{machine['memory_gb']} GB")
        if machine.get("cuda_device"):
            described.append(machine["cuda_device"])
        load = machine.get("load_average")
        if load:
            described.append(f"load average {load[0]} at the start")
        commits = sorted({r["commit"] for r in results.get("benchmarks", {}).values()
                          if r.get("commit")})
        if not commits and results.get("commit"):
            commits = [results["commit"]]
        at = (f" at commit{'s' if len(commits) > 1 else ''} "
              + ", ".join(f"`{c[:10]}`" for c in commits)) if commits else ""
        stamp = str(results.get("created_utc", "?")).replace("T", " ").replace("Z", " UTC")
        text = (f"Measured {stamp}{at} by `{results.get('command', 'run_all.py')}` on "
                f"{', '.join(described)} (torch {machine.get('torch', '?')}); recorded in "
                f"[`{results_ref}`]({results_ref}).")
    if evaluation is not None:
        model = evaluation["models"][0]
        text += (f" Model quality: the first model (`{model.get('name', '?')}`) of "
                 f"[`{eval_ref}`]({eval_ref}), {evaluation.get('cases', '?')} cases of "
                 f"{evaluation.get('cases_source', '?')}.")
    return text


def _wrap(text: str) -> list[str]:
    return textwrap.wrap(text, 96, break_long_words=False, break_on_hyphens=False)


def section(results: dict[str, Any] | None, results_ref: str | None,
            evaluation: dict[str, Any] | None = None, eval_ref: str | None = None) -> str:
    """The text between the markers (both excluded), starting and ending with a newline."""
    source = json.dumps({"results": results_ref, "eval": eval_ref})
    lines = [
        f"{SOURCE_TAG}{source} -->",
        "## Measured figures",
        "",
        *_wrap(_citation(results, results_ref, evaluation, eval_ref)
               + " Remade by `python benchmarks/run_all.py` then "
               "`python benchmarks/readme_table.py` (written by them; `tests/test_readme.py` "
               "checks it against the files cited)."),
        "",
        table(rows(results, evaluation, eval_ref)),
    ]
    return "\n" + "\n".join(lines) + "\n"


def split_readme(text: str) -> tuple[str, str, str]:
    """(before, section, after) around the markers; ``MissingSection`` without them."""
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        raise MissingSection(f"no {BEGIN} ... {END} section")
    return text[:start + len(BEGIN)], text[start + len(BEGIN):end], text[end:]


def cited(section_text: str) -> tuple[str | None, str | None]:
    """The (results, eval) paths a section names, relative to the README."""
    for line in section_text.splitlines():
        if line.startswith(SOURCE_TAG) and line.endswith("-->"):
            source = json.loads(line[len(SOURCE_TAG):-3])
            return source.get("results"), source.get("eval")
    return None, None


def _load(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.is_file() else None


def _ref(path: Path, readme: Path) -> str:
    """``path`` as the README names it: relative to the README's folder (POSIX)."""
    rel = os.path.relpath(path.resolve(), readme.resolve().parent)
    return Path(rel).as_posix() if not rel.startswith("..") else str(path.resolve())


def expected(readme: Path, results: Path | None = None,
             evaluation: Path | str | None = None) -> tuple[str, str]:
    """(the README's text, the same with its section remade from the files). ``results``
    and ``evaluation`` default to the files the section cites; ``evaluation="none"`` drops
    the model-quality figures."""
    text = readme.read_text()
    before, current, after = split_readme(text)
    cited_results, cited_eval = cited(current)
    base = readme.resolve().parent
    results_ref = (_ref(results, readme) if results is not None
                   else cited_results or DEFAULT_RESULTS)
    if evaluation == "none":
        eval_ref = None
    elif evaluation is not None:
        eval_ref = _ref(Path(evaluation), readme)
    else:
        eval_ref = cited_eval
    eval_report = _load(base / eval_ref) if eval_ref else None
    if eval_ref and eval_report is None:
        raise FileNotFoundError(f"readme_table: no evaluation file {base / eval_ref}")
    new = section(_load(base / results_ref), results_ref, eval_report, eval_ref)
    return text, before + new + after


def check(readme: Path, results: Path | None = None,
          evaluation: Path | str | None = None) -> str:
    """The unified difference between the README and what its cited files give; "" when
    they match. ``MissingSection`` when the README has no figures section."""
    text, new = expected(readme, results, evaluation)
    if text == new:
        return ""
    return "".join(difflib.unified_diff(text.splitlines(keepends=True),
                                        new.splitlines(keepends=True),
                                        f"{readme} (now)", f"{readme} (from the JSON)"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, help=f"default: the cited one, or "
                        f"{DEFAULT_RESULTS}")
    parser.add_argument("--eval", dest="evaluation", metavar="FILE",
                        help="a `humanise eval` JSON (default: the cited one; none: drop it)")
    parser.add_argument("--readme", type=Path, default=REPO / "README.md")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 (printing the difference) when the README differs")
    args = parser.parse_args(argv)
    try:
        if args.check:
            diff = check(args.readme, args.results, args.evaluation)
            if diff:
                sys.stdout.write(diff)
                print(f"{args.readme}: the figures differ from the JSON; remake them with "
                      "python benchmarks/readme_table.py", file=sys.stderr)
                return 1
            print(f"{args.readme}: the figures match the JSON", file=sys.stderr)
            return 0
        text, new = expected(args.readme, args.results, args.evaluation)
    except (MissingSection, FileNotFoundError) as error:
        print(f"readme_table: {args.readme}: {error}", file=sys.stderr)
        return 1
    if new != text:
        from humanise.io_utils import write_text_atomic

        write_text_atomic(args.readme, new)
        print(f"wrote the figures into {args.readme}", file=sys.stderr)
    else:
        print(f"{args.readme}: already up to date", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
