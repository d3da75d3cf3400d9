"""What every study of this package is made of: one closed-loop scenario of `cosim.closed_loop`,
timed, with its metrics (`run_scenario`, `Run`), the mode names, the paper's two cases, and the
markdown tables they are printed in. Below the studies (study, baselines, sensing, identify),
above the loop: no study imports another for these."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from .loop import closed_loop
from .metrics import REFERENCE_PERIOD, run_metrics
from .fmu import DEFAULT_STEP

MODES = {0: "SMC", 1: "SOB", 2: "SOB+RFNR"}
# With the modes beyond the paper (cosim/baselines.py, the sensing study).
ALL_MODES = {**MODES, 3: "SMC+DOB", 4: "PID+FF", 5: "SOB+map"}
CASES = (1, 2)


@dataclass
class Run:
    mode: int
    case: int
    traces: dict
    wall: float
    metrics: dict = field(default_factory=dict)
    master: str = "gauss-seidel"
    delay: int = 0

    @property
    def label(self) -> str:
        return ALL_MODES[self.mode]

    @property
    def setting(self) -> tuple:
        return (self.master, self.delay)

    def warnings(self) -> list[str]:
        """The FMUs' warning and error messages of this run."""
        return [text for status, _, text in self.traces["messages"] if status >= 1]


def run_scenario(mode: int, case: int, stop: float = 40.0, step: float = DEFAULT_STEP,
                 plant_values: dict | None = None, controller_values: dict | None = None,
                 period: float = REFERENCE_PERIOD, scheme: str = "gauss-seidel", **loop_kwargs) -> Run:
    """One closed loop of `cosim.closed_loop`, timed, with its metrics."""
    t0 = time.perf_counter()
    traces = closed_loop(stop=stop, step=step, mode=mode, case=case, plant_values=plant_values,
                         controller_values=controller_values, scheme=scheme, **loop_kwargs)
    wall = time.perf_counter() - t0
    delay = int((controller_values or {}).get("computation_delay", 0))
    return Run(mode, case, traces, wall, run_metrics(traces, period), scheme, delay)


def markdown_table(headers: list[str], rows: list[list[str]], text_columns: int) -> str:
    """A markdown table with every column padded to its widest cell, so that it also reads
    as a table in a terminal; the first `text_columns` columns left-aligned, the numbers
    after them right-aligned."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]

    def line(cells):
        return "| " + " | ".join(c.ljust(w) if i < text_columns else c.rjust(w)
                                 for i, (c, w) in enumerate(zip(cells, widths))) + " |"

    rule = "|" + "|".join("-" * (w + 2) if i < text_columns else "-" * (w + 1) + ":"
                          for i, w in enumerate(widths)) + "|"
    return "\n".join([line(headers), rule] + [line(r) for r in rows]) + "\n"
