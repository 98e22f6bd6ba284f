"""The whole evaluation of ``humanise eval``: load the runs and the recogniser, gather the
cases, compute every figure (``runner``), write the JSON and the Markdown table beside it.

The recogniser of the first run (or ``--recognizer``) scores every row, so the action
accuracy and FID of several runs are comparable.
"""

from __future__ import annotations

import contextlib
import json
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np

from humanise.errors import UserError
from humanise.eval import runner
from humanise.eval.cases import file_cases, split_cases
from humanise.eval.journal import Journal
from humanise.eval.pool import CasePool
from humanise.eval.table import markdown
from humanise.io_utils import write_text_atomic

FORMAT, VERSION = "humanise.eval", 1


def evaluate(runs: list[Path], options: runner.EvalOptions, out: Path, *,
             data: Path | None = None, split: str = "test", cases_file: Path | None = None,
             scene: str | None = None, recognizer: Path | None = None,
             limit: int | None = None, device: str = "cpu", workers: int = 1
             ) -> dict[str, Any]:
    """Evaluate ``runs`` on a dataset split (``data``) or a cases file in ``scene``, in
    ``workers`` processes (``eval.pool``); write ``out`` (JSON) and ``out`` with ``.md``;
    return the report."""
    from humanise.eval.recognizer import Recognizer
    from humanise.model.generator import Generator

    if (data is None) == (cases_file is None):
        raise UserError("evaluate either a dataset (--data DIR) or a cases file "
                        "(--cases FILE --scene S)")
    if options.plausibility_samples > options.samples:
        raise UserError(f"--plausibility-samples {options.plausibility_samples} is more than "
                        f"--samples {options.samples}")
    generators = [Generator.from_checkpoint(run, device=device) for run in runs]
    names = _names(runs)
    for generator, name in zip(generators, names, strict=True):
        runner._check_baseline(generator, options.baseline, name)
    scorer = Recognizer.load(recognizer or runs[0])
    bodies = runner.Bodies(device, generators[0].body_backend)
    actions = tuple(dict.fromkeys(a for g in generators for a in g.config.model.actions))
    start = time.perf_counter()
    if data is not None:
        cases = split_cases(data, split, actions, generators[0].config.model.motion.max_frames,
                            limit)
        source = f"{data} ({split} split)"
    else:
        from humanise.scene.specs import load_scene_spec

        assert cases_file is not None
        if scene is None:
            raise UserError("--cases needs --scene (the scene its targets are in)")
        cases = [c for c in file_cases(cases_file, load_scene_spec(scene))
                 if c.action in actions]
        if not cases:
            raise UserError(f"no case of {', '.join(actions)}", cases_file)
        source = f"{cases_file} in {scene}"

    journal = Journal(out.with_suffix(".journal"), _command(
        runs, source, limit, options, recognizer or runs[0], cases_file))
    with contextlib.ExitStack() as stack:
        pool = (stack.enter_context(CasePool(workers, runs, recognizer or runs[0], device))
                if workers > 1 else None)
        truth = (runner.evaluate_data(cases, options, scorer, bodies, pool, journal)
                 if data is not None else None)
        results = []
        for index, (generator, name, run) in enumerate(zip(generators, names, runs,
                                                           strict=True)):
            mine = [c for c in cases if c.action in generator.config.model.actions]
            recon = (runner.reconstruction_errors(generator, mine, data, split, bodies,
                                                  options.progress)
                     if data is not None else None)
            result = runner.evaluate_model(generator, mine, options, scorer, bodies, recon,
                                           name, pool, index, journal)
            results.append({**result.figures, "checkpoint": str(run),
                            "checkpoint_step": generator.meta.get("state", {}).get("best_step"),
                            "fid": runner.frechet(result, truth) if truth is not None else None})
    report = {
        "format": FORMAT, "version": VERSION, "cases_source": source, "cases": len(cases),
        "actions": list(actions),
        "options": {"samples": options.samples, "apd_samples": options.apd_samples,
                    "plausibility_samples": options.plausibility_samples,
                    "baseline": options.baseline, "seed": options.seed, "limit": limit,
                    "refine": options.refine,
                    "workers": workers},
        "recognizer": str(recognizer or runs[0]),
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
        "seconds": round(time.perf_counter() - start, 1),
        "models": results, "data": None if truth is None else truth.figures,
    }
    _write(report, out)
    journal.close()
    return report


def _command(runs: list[Path], source: str, limit: int | None, options: runner.EvalOptions,
             recognizer: Path, cases_file: Path | None) -> dict[str, Any]:
    """What makes one evaluation command's figures: the runs' weights, the recogniser, the
    cases and the options (not the worker count, which changes no figure)."""
    from humanise.data.format import checksum

    def weights(folder: Path, stem: str) -> str | None:
        path = folder / f"{stem}.safetensors"
        return checksum(path) if path.is_file() else None

    return {"runs": [[str(r), weights(r, "model")] for r in runs],
            "recognizer": [str(recognizer), weights(recognizer, "recognizer")],
            "cases": source, "cases_file": None if cases_file is None else
            checksum(cases_file), "limit": limit,
            "options": {"samples": options.samples, "apd_samples": options.apd_samples,
                        "plausibility_samples": options.plausibility_samples,
                        "baseline": options.baseline, "seed": options.seed,
                        "refine": options.refine}}


def _names(runs: list[Path]) -> list[str]:
    """Row names: the run folders' names, made unique."""
    names: list[str] = []
    for run in runs:
        base = run.name if run.is_dir() else run.parent.name
        name, k = base, 2
        while name in names:
            name, k = f"{base}-{k}", k + 1
        names.append(name)
    return names


def _plain(value: Any) -> Any:
    """The report with numpy scalars as Python numbers, for JSON."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if isinstance(value, np.floating | np.integer):
        return value.item()
    return value


def _write(report: dict[str, Any], out: Path) -> None:
    public = _plain(report)
    write_text_atomic(out.with_suffix(".md"), markdown(public))
    write_text_atomic(out, json.dumps(public, indent=1, sort_keys=False) + "\n")

