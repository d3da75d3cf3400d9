"""Probe runner: `python probe.py ROOT NAME [NAME ...]` runs the named probes (see probes.PROBES)
in this process against the FMUs extracted under ROOT (ROOT = '-' extracts dist/*.fmu to a temp
dir) and prints one JSON object per line: {"probe", "ok", "checks", "failures", "info"}.
Before each probe it writes "START <name>" to stderr, so a crash points at its probe."""
import json
import pathlib
import sys
import time
import traceback

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from hostile import fmi, probes  # noqa: E402


def main(argv):
    root = argv[1]
    if root == "-":
        root = fmi.extract_all()
    names = argv[2:] or sorted(probes.PROBES)
    fmus = {}
    for name in names:
        p = probes.PROBES[name]
        sys.stderr.write(f"START {name}\n")
        sys.stderr.flush()
        t0 = time.perf_counter()
        if p.model not in fmus:
            fmus[p.model] = fmi.load(root, p.model)
        ctx = probes.Ctx(fmus[p.model], root)
        try:
            p.fn(ctx)
        except Exception:  # noqa: BLE001
            ctx.failures.append("exception: " + traceback.format_exc())
        result = {"probe": name, "ok": not ctx.failures, "checks": ctx.checks, "failures": ctx.failures[:50],
                  "n_failures": len(ctx.failures), "info": ctx.info, "skipped": ctx.skipped, "seconds": round(time.perf_counter() - t0, 3)}
        print(json.dumps(result, default=repr), flush=True)
        sys.stderr.write(f"END {name}\n")
        sys.stderr.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
