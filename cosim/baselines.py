"""Beyond the paper, in the study: the baselines (mode 3 SMC+DOB, mode 4 PID+FF) and the learned
friction map (mode 5 SOB+map) beside the paper's modes 0-2, both cases, with the control effort
each spends (RMS u and the largest change of u per sample), so that accuracies are compared at
the same effort budget (docs/study.md, "Beyond the paper")."""

from __future__ import annotations

import csv
from pathlib import Path

from . import scenarios as S

BASELINE_MODES = (3, 4, 5)


def run_baselines(stop: float, step: float, plant_values=None, controller_values=None, say=None) -> list:
    """Modes 3-5 x cases 1, 2: Gauss-Seidel, computation_delay 0, ideal sensing."""
    runs = []
    for case in S.CASES:
        for mode in BASELINE_MODES:
            run = S.run_scenario(mode, case, stop=stop, step=step, plant_values=plant_values,
                                 controller_values=controller_values)
            runs.append(run)
            if say:
                say(f"baseline: case {case} {S.ALL_MODES[mode]:<8} ... {run.wall:.2f} s")
    return runs


def baselines_markdown(paper_runs: list, baseline_runs: list, stop: float) -> str:
    """Modes 0-5 x cases: RMS e (whole run, last period), RMS u and max abs(du) after 1 s.
    `paper_runs`: the study's Gauss-Seidel, delay-0 runs of modes 0-2."""
    rows = sorted(paper_runs + baseline_runs, key=lambda r: (r.case, r.mode))
    intro = (f"Beyond the paper: the paper's modes beside a disturbance observer with no friction model "
             f"(SMC+DOB), a PID with velocity and acceleration feedforward (PID+FF) and SOB with a friction "
             f"map learned over the desired velocity (SOB+map); 0-{stop:g} s, Gauss-Seidel, "
             f"computation_delay 0, ideal sensing. The control effort is the budget they share: RMS u and "
             f"the largest change of u per sample after the first second.")
    text = [[str(r.case), S.ALL_MODES[r.mode], f"{r.metrics['rms_e']:.3e}", f"{r.metrics['rms_e_last']:.3e}",
             f"{r.metrics['rms_u']:.4f}", f"{r.metrics['peak_du_after_1s']:.2e}"] for r in rows]
    table = S.markdown_table(["case", "mode", "RMS e [rad]", "RMS e, last period [rad]", "RMS u [N.m]",
                              "max abs(du) after 1 s [N.m]"], text, text_columns=2)
    return intro + "\n\n" + table + "\n"


def write_baselines_csv(path, paper_runs: list, baseline_runs: list):
    path = Path(path)
    keys = ["rms_e", "rms_e_last", "rms_u", "peak_du_after_1s"]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "mode", "label"] + keys + ["wall"])
        for r in sorted(paper_runs + baseline_runs, key=lambda r: (r.case, r.mode)):
            w.writerow([r.case, r.mode, S.ALL_MODES[r.mode]] + [repr(r.metrics[k]) for k in keys] + [repr(r.wall)])
    return path


def baselines_figure(paper_runs: list, baseline_runs: list, path):
    """RMS e per mode, case 1 and case 2 side by side (log scale), each bar labelled with the
    mode's RMS u: accuracy at the effort it costs."""
    from . import figures as F  # matplotlib only when figures are drawn
    plt = F.plt
    runs = {(r.case, r.mode): r.metrics for r in paper_runs + baseline_runs}
    modes = sorted({m for _, m in runs})
    fig, ax = plt.subplots(figsize=(9, 5))
    width = 0.38
    for offset, case in ((-width / 2, 1), (width / 2, 2)):
        xs = [i + offset for i, m in enumerate(modes) if (case, m) in runs]
        values = [runs[(case, m)]["rms_e"] for m in modes if (case, m) in runs]
        ax.bar(xs, values, width, label=f"case {case}")
    ax.set_yscale("log")
    ax.set_xticks(range(len(modes)), [S.ALL_MODES[m] for m in modes])
    ax.set_ylabel("RMS e [rad], whole run")
    ax.set_title("Paper's modes and the baselines at the same effort (RMS u 0.10 / 0.20 N.m)")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=F.DPI)
    plt.close(fig)
    return path
