"""The Rust master of tests/rust_master.rs (the `fmi` crate) against cosim.closed_loop (fmpy):
same algorithm (Gauss-Seidel, ctrl stepped before plant, t_k = k*h), same packaged FMUs, so the
traces must agree bit for bit.

The CSVs are written by `cargo test --release --test rust_master` (scripts/test.sh runs it after
packaging and before pytest)."""

from pathlib import Path

import numpy as np
import pytest

from cosim import closed_loop
from cosim.fmu import DEFAULT_STEP
from cosim.loop import CONTROLLER_FMU, PLANT_FMU

ROOT = Path(__file__).resolve().parents[1]
CSV_DIR = ROOT / "target" / "rust_master"
HINT = ("run `cargo run --release --quiet --bin package && cargo test --workspace --release "
        "--test rust_master` first (scripts/test.sh does)")


def rust_traces(mode: int, case: int) -> dict:
    path = CSV_DIR / f"mode{mode}_case{case}.csv"
    if not path.is_file():
        pytest.fail(f"{path} is missing: {HINT}", pytrace=False)
    newest_fmu = max(PLANT_FMU.stat().st_mtime, CONTROLLER_FMU.stat().st_mtime)
    if path.stat().st_mtime < newest_fmu:
        pytest.fail(f"{path} is older than the packaged FMUs: {HINT}", pytrace=False)
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    with open(path) as f:
        names = f.readline().strip().split(",")
    return {name: data[:, i] for i, name in enumerate(names)}


@pytest.mark.parametrize("case", [1, 2])
@pytest.mark.parametrize("mode", [0, 1, 2])
def test_rust_master_matches_fmpy_bit_for_bit(mode, case):
    rust = rust_traces(mode, case)
    py = closed_loop(stop=40.0, step=DEFAULT_STEP, mode=mode, case=case)
    assert len(rust["time"]) == len(py["time"]) == 10001
    worst = {name: float(np.max(np.abs(rust[name] - py[name]))) for name in rust}
    print(f"\nmode {mode} case {case}: max |rust - fmpy| = {max(worst.values()):.3e} "
          f"(q {worst['plant.q']:.3e}, u {worst['ctrl.u']:.3e})")
    for name in rust:
        np.testing.assert_array_equal(rust[name], py[name], err_msg=name)
