"""Randomised FMI call-sequence fuzzing of both FMUs, FMI 2.0 (model keys plant, ctrl) and FMI 3.0
(plant3, ctrl3), with one fuzzer (python_tests/hostile/fuzz.py), in subprocesses.

Seeded and bounded: HOSTILE_FUZZ_SEED (default 20251212), HOSTILE_FUZZ_SEQUENCES (FMI 2.0, default
4000) and HOSTILE_FUZZ3_SEQUENCES (FMI 3.0, default 8000), each split over 2 shards per FMU. Each
shard must exit 0 within its timeout (no crash, no hang) and report no violation of the
state-machine model (see fuzz.py). A violation is printed with its seed, sequence number and call
log; rerun one shard with
    .venv/bin/python python_tests/hostile/fuzz.py - MODEL SEED N
"""
import os
import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from hostile import fmi, runner  # noqa: E402

SEED = int(os.environ.get("HOSTILE_FUZZ_SEED", "20251212"))
SEQUENCES = int(os.environ.get("HOSTILE_FUZZ_SEQUENCES", "4000"))
SHARDS_PER_MODEL = 2
TIMEOUT = 120
SEQUENCES3 = int(os.environ.get("HOSTILE_FUZZ3_SEQUENCES", "8000"))
SHARDS = [(model, SEED + 7919 * k) for model in fmi.MODELS for k in range(SHARDS_PER_MODEL)]
SHARDS3 = [(model + "3", SEED + 7919 * k) for model in fmi.MODELS for k in range(SHARDS_PER_MODEL)]


@pytest.fixture(scope="session")
def fuzz_runs(tmp_path_factory):
    for archive in fmi.missing_archives():
        pytest.fail(f"{archive} missing: build it with `cargo run --release --bin package` in the checkout", pytrace=False)
    root = fmi.extract_all(tmp_path_factory.mktemp("fuzz_fmus"))
    per_shard = max(1, SEQUENCES // len(SHARDS))
    per_shard3 = max(1, SEQUENCES3 // len(SHARDS3))
    runs = [runner.Run(f"fuzz {model} seed {seed}",
                       [runner.PYTHON, str(runner.HERE / "fuzz.py"), str(root), model, str(seed), str(n)],
                       TIMEOUT) for shards, n in ((SHARDS, per_shard), (SHARDS3, per_shard3)) for model, seed in shards]
    done = runner.run_all(runs)
    seqs = sum(r.records[0]["sequences"] for r in done if r.records)
    calls = sum(r.records[0]["calls"] for r in done if r.records)
    statuses = {}
    for r in done:
        for k, v in (r.records[0]["statuses"] if r.records else {}).items():
            statuses[k] = statuses.get(k, 0) + v
    print(f"\nfuzz: seed {SEED}, {seqs} sequences, {calls} calls in {len(done)} subprocesses, statuses {statuses}, "
          f"{sum(r.seconds for r in done):.1f} s")
    return {(model, seed): r for (model, seed), r in zip(SHARDS + SHARDS3, done)}


@pytest.mark.parametrize("model,seed", SHARDS + SHARDS3, ids=[f"{m}-{s}" for m, s in SHARDS + SHARDS3])
def test_fuzz_shard(fuzz_runs, model, seed):
    run = fuzz_runs[(model, seed)]
    assert not run.timed_out and run.returncode == 0 and run.records, run.describe()
    r = run.records[0]
    print(f"{model} seed {seed}: {r['sequences']} sequences, {r['calls']} calls, statuses {r['statuses']}, "
          f"{r['n_violations']} violations, {r['seconds']} s")
    assert r["sequences"] > 0 and r["calls"] > r["sequences"]
    bad = [s for s in r["statuses"] if s not in ("OK", "Warning", "Discard", "Error")]
    assert not bad, f"statuses outside OK/Warning/Discard/Error: {bad}"
    if r["n_violations"]:
        lines = []
        for v in r["violations"][:8]:
            lines.append(f"- {v['message']}")
            if "calls" in v:
                lines.append(f"  reproduce: fuzz.py - {model} {v['seed']} {v['sequence'] + 1} (sequence {v['sequence']}); calls:")
                lines.extend("    " + c for c in v["calls"][-15:])
        pytest.fail(f"{model} seed {seed}: {r['n_violations']} violations of the state-machine model:\n"
                    + "\n".join(lines), pytrace=False)
