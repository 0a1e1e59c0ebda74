"""What every report section gets and gives: settings, output folders, findings."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ClampbandError
from ..parameters import JointParameters
from .verdicts import relative_verdict


@dataclass
class Finding:
    """One number of the paper against ours, for the summary table."""

    item: str
    paper: str  # the paper's claim (a number or a trend)
    ours: str
    rel_diff: float | None = None  # (ours - paper) / paper where both are numbers
    verdict: str = ""  # "agrees", "close", "differs", "trend agrees", "uncertain", ...
    reason: str = ""
    tol: float | None = None  # set when the verdict is relative_verdict(rel_diff, tol)


class SectionSkipped(ClampbandError):  # noqa: N818  (not an error: the section did not run)
    """Raised by a section that cannot run here (an optional tool is missing).

    The report marks the section "not run" with ``reason`` at the top and in
    the summary table; unlike a failure, it does not make the run fail.
    """

    def __init__(self, key: str, title: str, reason: str):
        super().__init__(reason)
        self.key, self.title, self.reason = key, title, reason


@dataclass
class Section:
    """A report section: the paper's claim, our figures and data, a verdict."""

    key: str
    title: str
    claim: str = ""
    body: str = ""  # HTML
    figures: list[tuple[str, str]] = field(default_factory=list)  # (relative path, caption)
    data: list[str] = field(default_factory=list)  # relative paths
    verdict: str = ""
    error: str | None = None
    skipped: str | None = None  # why the section did not run (an optional tool is missing)
    seconds: float = 0.0


@dataclass
class ReportContext:
    """Inputs shared by the sections and the folder they write into."""

    params: JointParameters
    preset: str
    out: Path  # the (temporary) report folder
    quick: bool
    method: str = "exact"
    findings: list[Finding] = field(default_factory=list)
    cache: dict = field(default_factory=dict)  # results shared between sections
    test_data: tuple = ()  # measured sweeps (MeasuredFRF or --data texts) to identify from
    identify_options: dict = field(default_factory=dict)  # unknowns, walkers, steps, ...

    @property
    def figures(self) -> Path:
        p = self.out / "figures"
        p.mkdir(parents=True, exist_ok=True)
        return p

    @property
    def data(self) -> Path:
        p = self.out / "data"
        p.mkdir(parents=True, exist_ok=True)
        return p

    def save_fig(self, fig, name: str) -> str:
        import matplotlib.pyplot as plt

        path = self.figures / f"{name}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        return f"figures/{name}.png"

    def save_data(self, ds, name: str, ext: str = "nc") -> str:
        from ..io import save_dataset

        save_dataset(ds, self.data / f"{name}.{ext}")
        return f"data/{name}.{ext}"

    def find(self, item: str, paper: float | str, ours: float | str, unit: str = "",
             verdict: str | None = None, reason: str = "", tol: float = 0.05) -> Finding:
        """Record a finding; numbers get a relative difference and a default verdict."""
        rel = None
        if isinstance(paper, int | float) and isinstance(ours, int | float) and paper and \
                math.isfinite(ours):
            rel = (ours - paper) / paper
            if verdict is None:
                verdict = relative_verdict(rel, tol)

        def fmt(v):
            return f"{v:.4g} {unit}".strip() if isinstance(v, int | float) else str(v)

        judged = rel is not None and verdict == relative_verdict(rel, tol)
        f = Finding(item, fmt(paper), fmt(ours), rel, verdict or "", reason,
                    tol if judged else None)
        self.findings.append(f)
        return f
