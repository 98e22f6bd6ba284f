"""Run corpus cases through the ``humanise`` entry point in-process and check the bar.

The bar for every case: no exception other than ``SystemExit`` escapes ``main``; the exit
status is 0 or 2; on 2, stderr is exactly one line and it names the file (or option) at
fault, and the command's output folder holds nothing; on 0, stderr holds only our own log
lines; no warning is printed; nothing runs past a time limit. Cases marked ``must_reject``
must exit 2.
"""

from __future__ import annotations

import contextlib
import signal
import time
import traceback
import warnings
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from humanise.cli.main import main

CASE_SECONDS = 30  # far above any case's time: a case this slow is a hang


@dataclass
class Case:
    """One command line over one (mutated) input.

    Attributes:
        family: the kind of input ("scene npz", "bvh", "options", ...).
        mutation: what was done to it.
        argv: the arguments after ``humanise``.
        names: text the error line must contain (the file's path, or the option).
        must_reject: whether exit status 2 is the only right answer.
        outputs: the folder the command writes into (must stay empty on exit 2).
        reread: on exit 0, reads what the command wrote back (our readers must take our
            writers' files, whatever input they came from).
    """

    family: str
    mutation: str
    argv: list[str]
    names: str
    must_reject: bool = False
    outputs: Path | None = None
    reread: Callable[[], object] | None = None

    @property
    def title(self) -> str:
        return f"[{self.family}] {self.mutation}: humanise {' '.join(self.argv)}"


@dataclass
class Outcome:
    case: Case
    status: int | None
    seconds: float = 0.0
    problems: list[str] = field(default_factory=list)


class CaseTimeout(Exception):
    pass


@contextlib.contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    def expire(signum, frame):
        raise CaseTimeout(f"ran over {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run_case(case: Case, capsys) -> Outcome:
    """Run one case and list how it misses the bar (an empty list: it meets it)."""
    capsys.readouterr()
    status: int | None = None
    crash = None
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with time_limit(CASE_SECONDS):
                status = main(case.argv)
        except SystemExit as exit_:
            status = exit_.code if isinstance(exit_.code, int) else 2
        except Exception:  # anything else escaping main is a bug
            crash = traceback.format_exc(limit=-4)
    _, err = capsys.readouterr()
    outcome = Outcome(case, status, time.perf_counter() - start)
    if crash is not None:
        outcome.problems.append(f"exception escaped main:\n{crash}")
        return outcome
    outcome.problems += _status_problems(case, status, err)
    outcome.problems += [f"warning printed: {w.category.__name__}: {w.message}" for w in caught]
    return outcome


def _status_problems(case: Case, status: int | None, err: str) -> list[str]:
    if status not in (0, 2):
        return [f"exit status {status}, expected 0 or 2"]
    if status == 0:
        noise = [line for line in err.splitlines() if not line.startswith("humanise: ")]
        return (["accepted with exit 0, expected exit 2"] if case.must_reject else []) + \
            ([f"stderr lines not from humanise: {noise[:3]}"] if noise else []) + \
            _reread_problems(case)
    problems = []
    lines = err.strip().splitlines()
    if len(lines) != 1:
        problems.append(f"{len(lines)} lines on stderr, expected one:\n{err}")
    elif case.names not in lines[0]:
        problems.append(f"the error line does not name {case.names!r}: {lines[0]}")
    if case.outputs is not None and case.outputs.exists():
        left = sorted(p.name for p in case.outputs.rglob("*"))
        if left:
            problems.append(f"left outputs behind after failing: {left}")
    return problems


def _reread_problems(case: Case) -> list[str]:
    if case.reread is None:
        return []
    try:
        case.reread()
    except Exception as error:  # a UserError too: our own output must read back
        return [f"the output does not read back: {type(error).__name__}: {error}"]
    return []


class Tally:
    """Counts of outcomes per family, for the summary at the end of the session."""

    def __init__(self) -> None:
        self.status: Counter[tuple[str, object]] = Counter()
        self.accepted: dict[str, list[str]] = {}
        self.slowest: list[tuple[float, str]] = []
        self.must_reject = 0

    def add(self, outcome: Outcome) -> None:
        self.status[outcome.case.family, outcome.status] += 1
        self.must_reject += outcome.case.must_reject
        self.slowest = sorted([*self.slowest, (outcome.seconds, outcome.case.title)])[-3:]
        if outcome.status == 0:
            self.accepted.setdefault(outcome.case.family, []).append(outcome.case.mutation)

    def lines(self) -> list[str]:
        families = sorted({family for family, _ in self.status})
        total = sum(self.status.values())
        rejected = sum(n for (_, s), n in self.status.items() if s == 2)
        out = [f"robustness corpus: {total} cases ({self.must_reject} must be refused), "
               f"{rejected} exit 2, {total - rejected} exit 0"]
        for family in families:
            counts = {s: n for (f, s), n in self.status.items() if f == family}
            accepted = self.accepted.get(family, [])
            out.append(f"  {family:<16} {sum(counts.values()):>4} cases: "
                       f"{counts.get(2, 0)} exit 2, {counts.get(0, 0)} exit 0"
                       + (f" ({'; '.join(accepted[:6])}"
                          f"{'; ...' if len(accepted) > 6 else ''})" if accepted else ""))
        out += [f"  slow: {seconds:.2f} s {title[:110]}" for seconds, title in self.slowest]
        return out


TALLY = Tally()


def check_all(cases: list[Case], capsys) -> None:
    """Run every case; fail once at the end listing every case that missed the bar."""
    failures = []
    for case in cases:
        outcome = run_case(case, capsys)
        TALLY.add(outcome)
        if outcome.problems:
            failures.append(f"{case.title}\n  " + "\n  ".join(outcome.problems))
    assert not failures, f"{len(failures)} of {len(cases)} cases miss the bar:\n\n" + \
        "\n\n".join(failures[:25])
