"""The outcome of a batch: :class:`BatchResult`, and :class:`BatchInterrupted` carrying it."""
from __future__ import annotations

import signal
from collections import Counter
from dataclasses import dataclass


@dataclass
class BatchResult:
    """The outcome of :func:`batch`.

    Attributes
    ----------
    records : list of JobRecord
        One per job that ran, failed or was skipped, in job order.
    jobs : list of Job
    exit_code : int
        0 if every job succeeded (or was skipped), else the failing jobs' most important code
        (2, then 4, then 3, then 1; see :data:`anisonav.batch.report.EXIT_PRIORITY`).
    report : str or None
        The report's path.
    interrupted : bool
    """

    records: list
    jobs: list
    exit_code: int
    report: str | None = None
    interrupted: bool = False
    seconds: float = 0.0

    @property
    def ok(self) -> list:
        return [r for r in self.records if r.status == "ok"]

    @property
    def failed(self) -> list:
        return [r for r in self.records if r.status == "failed"]

    @property
    def skipped(self) -> list:
        return [r for r in self.records if r.status == "skipped"]

    def summary(self) -> str:
        parts = [f"{len(self.ok)} ok"]
        if self.skipped:
            parts.append(f"{len(self.skipped)} skipped (already complete)")
        if self.failed:
            codes = Counter(r.exit_code for r in self.failed)
            shown = ", ".join(f"exit {c}: {n}" for c, n in sorted(codes.items()))
            earlier = sum(1 for r in self.failed if getattr(r, "resumed", False))
            again = f"; {earlier} as in an earlier run, not run again" if earlier else ""
            parts.append(f"{len(self.failed)} failed ({shown}{again})")
        missing = len(self.jobs) - len(self.records)
        if missing:
            parts.append(f"{missing} not run")
        goals = sum(len(r.cost) for r in self.records if r.ok)
        paths = f", {goals} path{'s' if goals != 1 else ''}" if goals else ""
        return (f"{len(self.jobs)} jobs: " + ", ".join(parts) + paths
                + f" in {self.seconds:.1f} s")


class BatchInterrupted(KeyboardInterrupt):
    """The batch was interrupted; ``result`` holds what finished (the report is complete for it)."""

    def __init__(self, result: BatchResult, signum: int = signal.SIGINT):
        super().__init__(result.summary())
        self.result = result
        self.signum = signum
