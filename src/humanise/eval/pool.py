"""``humanise eval --workers N``: the cases spread over worker processes.

Each worker loads the runs, the recogniser and the body model once, then takes groups of
cases of one scene (so it builds that scene's k-d tree once per group). A case's figures
depend only on the case and the seed, not on which worker computes them or in what
order, so any number of workers gives the serial figures. The workers are spawned (the
parent holds torch) and use one torch thread each.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from humanise.errors import UserError
from humanise.eval.cases import EvalCase

CASES_PER_TASK = 8  # small enough to share the last scenes out, large enough to amortise
_WORKER: dict[str, Any] = {}


class CasePool:
    """``figures(run_index, cases, options, done)`` as ``runner.model_figures`` (or
    ``runner.data_figures`` for ``run_index=None``), computed by ``workers`` processes."""

    def __init__(self, workers: int, runs: list[Path], recognizer: Path | None,
                 device: str = "cpu") -> None:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        self.executor = ProcessPoolExecutor(
            workers, mp_context=mp.get_context("spawn"), initializer=_start,
            initargs=(os.getpid(), [str(r) for r in runs],
                      None if recognizer is None else str(recognizer), device))

    def figures(self, run_index: int | None, cases: list[EvalCase], options: Any,
                done: Callable[[dict, dict], Any] | None = None) -> tuple[dict, dict]:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        tasks = {self.executor.submit(_figures, run_index, group, options): len(group)
                 for group in _groups(cases)}
        per_case: dict[str, dict[str, float]] = {}
        features: dict[str, Any] = {}
        try:
            for future in as_completed(tasks):
                figures, feats = future.result()
                per_case.update(figures)
                features.update(feats)
                if done is not None:
                    done(figures, feats)
        except BrokenProcessPool:
            raise UserError("an evaluation worker died (out of memory?); run again with "
                            "fewer --workers") from None
        return per_case, features

    def close(self) -> None:
        self.executor.shutdown(cancel_futures=True)

    def __enter__(self) -> CasePool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _groups(cases: list[EvalCase]) -> list[list[EvalCase]]:
    """Consecutive cases of one scene, at most ``CASES_PER_TASK`` a group but for the
    steps of a multi-step case, which stay together (its first step generates them all)."""
    groups: list[list[EvalCase]] = []
    for case in cases:
        later_step = case.chain is not None and case.chain.index > 0
        if (not groups or groups[-1][-1].scene is not case.scene
                or (len(groups[-1]) >= CASES_PER_TASK and not later_step)):
            groups.append([])
        groups[-1].append(case)
    return groups


def _start(parent: int, runs: list[str], recognizer: str | None, device: str) -> None:
    import torch

    from humanise.eval.recognizer import Recognizer
    from humanise.eval.runner import Bodies
    from humanise.model.generator import Generator
    from humanise.synth.executors import _exit_with

    _exit_with(parent)
    torch.set_num_threads(1)  # one process per core: more threads only contend
    _WORKER["generators"] = [Generator.from_checkpoint(run, device=device) for run in runs]
    _WORKER["recognizer"] = None if recognizer is None else Recognizer.load(recognizer)
    _WORKER["bodies"] = Bodies(device, _WORKER["generators"][0].body_backend)


def _figures(run_index: int | None, cases: list[EvalCase], options: Any) -> tuple[dict, dict]:
    from humanise.eval import runner

    if run_index is None:
        return runner.data_figures(cases, options, _WORKER["recognizer"], _WORKER["bodies"])
    return runner.model_figures(_WORKER["generators"][run_index], cases, options,
                                _WORKER["recognizer"], _WORKER["bodies"])
