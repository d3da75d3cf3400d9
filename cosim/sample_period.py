"""The loop across sample periods (issue 18): every mode at h = 1, 2, 4, 8, 10 ms with
computation_delay 0 and 1, and a measured stability map (beta x sample period x delay) with the
controller's bandwidth_cap on and off. docs/sampling.md explains the rule these check.

"Chatter" is the study's criterion: max |du| per sample after 1 s above 0.05 N.m
(cosim.metrics.peak_du_after; 2*u_max = 6 N.m when the loop chatters).

Run as `python -m cosim.sample_period [--map] [--stop S] [--out DIR]`.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

from .scenarios import run_scenario

PERIODS_MS = (1, 2, 4, 8, 10)
DELAYS = (0, 1)
MODES = (0, 1, 2, 3, 4, 5)
MODE_NAMES = {0: "SMC", 1: "SOB", 2: "SOB+RFNR", 3: "SMC+DOB", 4: "PID+FF", 5: "SOB+map"}
CHATTER_DU = 0.05  # N.m per sample after 1 s
MAP_BETAS = (15, 30, 60, 120, 240)


def run(mode: int, case: int, period_ms: float, delay: int, stop: float, **controller) -> dict:
    """One closed loop at the sample period `period_ms` (the communication step is the same)."""
    h = period_ms / 1000.0
    m = run_scenario(mode, case, stop=stop, step=h,
                     controller_values={"sample_period": h, "computation_delay": delay, **controller}).metrics
    return {"case": case, "mode": mode, "period_ms": period_ms, "delay": delay, "rms_e": m["rms_e"],
            "max_du": m["peak_du_after_1s"], "chatter": m["peak_du_after_1s"] > CHATTER_DU, **controller}


def sample_period_table(stop: float = 40.0, cases=(1, 2), periods=PERIODS_MS, delays=DELAYS, modes=MODES,
                        say=None) -> list[dict]:
    rows = []
    for case in cases:
        for delay in delays:
            for h in periods:
                for mode in modes:
                    rows.append(run(mode, case, h, delay, stop))
        if say:
            say(f"sample periods: case {case}, {len(periods) * len(delays) * len(modes)} runs")
    return rows


def sample_period_markdown(rows: list[dict], stop: float) -> str:
    periods = sorted({r["period_ms"] for r in rows})
    lines = [f"### Sample periods (0-{stop:g} s, Gauss-Seidel, ideal sensor; RMS e in rad / max du per sample "
             f"after 1 s in N.m; **bold** = chatter, du > {CHATTER_DU} N.m)", "",
             "| case | delay | mode | " + " | ".join(f"{h:g} ms" for h in periods) + " |",
             "|---|---|---|" + "---|" * len(periods)]
    keyed = {(r["case"], r["delay"], r["mode"], r["period_ms"]): r for r in rows}
    for case, delay, mode in sorted({(r["case"], r["delay"], r["mode"]) for r in rows}):
        cells = []
        for h in periods:
            r = keyed.get((case, delay, mode, h))
            if r is None:
                cells.append("")
                continue
            text = f"{r['rms_e']:.2e} / {r['max_du']:.3f}"
            cells.append(f"**{text}**" if r["chatter"] else text)
        lines.append(f"| {case} | {delay} | {MODE_NAMES[mode]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_csv(path: Path, rows: list[dict]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = list(rows[0])
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    return path


def sample_period_figure(rows: list[dict], path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cases = sorted({r["case"] for r in rows})
    fig, axes = plt.subplots(1, len(cases), figsize=(9, 5), sharey=True, squeeze=False)
    for ax, case in zip(axes[0], cases):
        for mode in sorted({r["mode"] for r in rows}):
            for delay, style in ((0, "-"), (1, "--")):
                sel = sorted((r for r in rows if (r["case"], r["mode"], r["delay"]) == (case, mode, delay)),
                             key=lambda r: r["period_ms"])
                if not sel:
                    continue
                line, = ax.plot([r["period_ms"] for r in sel], [r["rms_e"] for r in sel], style, marker="o",
                                markersize=3, label=f"{MODE_NAMES[mode]}" if delay == 0 else None,
                                color=f"C{mode}")
                for r in sel:
                    if r["chatter"]:
                        ax.plot(r["period_ms"], r["rms_e"], "x", color="red", markersize=8)
        ax.set_yscale("log")
        ax.set_xlabel("sample period (ms)")
        ax.set_title(f"case {case} (solid: delay 0, dashed: delay 1; red x: chatter)", fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("RMS e (rad)")
    axes[0][0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def stability_map(stop: float = 20.0, betas=MAP_BETAS, periods=PERIODS_MS, delays=DELAYS, modes=(1, 2),
                  case: int = 1, say=None) -> list[dict]:
    """max du after 1 s for each beta x sample period x delay x mode, bandwidth_cap 0 and 1."""
    rows = []
    for cap in (0, 1):
        for mode in modes:
            for delay in delays:
                for beta in betas:
                    for h in periods:
                        rows.append(run(mode, case, h, delay, stop, beta=float(beta), bandwidth_cap=cap))
            if say:
                say(f"stability map: bandwidth_cap {cap}, mode {mode}")
    return rows


def stability_map_figure(rows: list[dict], path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    combos = sorted({(r["bandwidth_cap"], r["mode"], r["delay"]) for r in rows})
    betas = sorted({r["beta"] for r in rows})
    periods = sorted({r["period_ms"] for r in rows})
    n = len(combos)
    cols = 4
    fig, axes = plt.subplots((n + cols - 1) // cols, cols, figsize=(11, 2.6 * ((n + cols - 1) // cols)), squeeze=False)
    for ax, (cap, mode, delay) in zip(axes.flat, combos):
        grid = np.full((len(betas), len(periods)), np.nan)
        for r in rows:
            if (r["bandwidth_cap"], r["mode"], r["delay"]) == (cap, mode, delay):
                grid[betas.index(r["beta"]), periods.index(r["period_ms"])] = np.log10(max(r["max_du"], 1e-4))
        ax.imshow(grid, origin="lower", cmap="RdYlGn_r", vmin=-3, vmax=np.log10(6), aspect="auto")
        for i in range(len(betas)):
            for j in range(len(periods)):
                ax.text(j, i, "C" if grid[i, j] > np.log10(CHATTER_DU) else "", ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(periods)), [f"{h:g}" for h in periods], fontsize=7)
        ax.set_yticks(range(len(betas)), [f"{b:g}" for b in betas], fontsize=7)
        ax.set_title(f"cap {cap}, {MODE_NAMES[mode]}, delay {delay}", fontsize=8)
        ax.set_xlabel("h (ms)", fontsize=7)
        ax.set_ylabel("beta", fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle("max du per sample after 1 s (log10 N.m; C = chatter, > 0.05 N.m), case 1", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def stability_map_markdown(rows: list[dict]) -> str:
    periods = sorted({r["period_ms"] for r in rows})
    lines = ["| bandwidth_cap | mode | delay | beta | " + " | ".join(f"{h:g} ms" for h in periods) + " |",
             "|---|---|---|---|" + "---|" * len(periods)]
    keyed = {(r["bandwidth_cap"], r["mode"], r["delay"], r["beta"], r["period_ms"]): r for r in rows}
    for cap, mode, delay, beta in sorted({(r["bandwidth_cap"], r["mode"], r["delay"], r["beta"]) for r in rows}):
        cells = []
        for h in periods:
            r = keyed[(cap, mode, delay, beta, h)]
            cells.append(f"**{r['max_du']:.2g}**" if r["chatter"] else f"{r['max_du']:.2g}")
        lines.append(f"| {cap} | {MODE_NAMES[mode]} | {delay} | {beta:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m cosim.sample_period", description=__doc__.splitlines()[0])
    p.add_argument("--stop", type=float, default=40.0)
    p.add_argument("--out", type=Path, default=Path("results"))
    p.add_argument("--map", action="store_true", help="also the stability map (beta x h x delay, cap on/off)")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    rows = sample_period_table(args.stop, say=lambda m: print(m, file=sys.stderr))
    print(sample_period_markdown(rows, args.stop))
    write_csv(args.out / "sample_periods.csv", rows)
    sample_period_figure(rows, args.out / "figures" / "sample_periods_rms_e.png")
    if args.map:
        m = stability_map(min(args.stop, 20.0), say=lambda m: print(m, file=sys.stderr))
        print(stability_map_markdown(m))
        write_csv(args.out / "stability_map.csv", m)
        stability_map_figure(m, args.out / "figures" / "stability_map.png")
    print(f"{time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
