"""A second, independent master: OSP libcosim (libcosimpy) runs the closed loop of the packaged FMUs.

libcosim's fixed-step algorithm steps all slaves from t_k, then reads their outputs and copies
them to the connected inputs, which the slaves see at the start of the next step. So the
controller evaluates u at t_k from the q, qdot of t_{k-1} and u reaches the plant one step later
than with our Gauss-Seidel helper (cosim.closed_loop's default): the loop it runs is
cosim.closed_loop(..., scheme="jacobi").

libcosim keeps time in integer nanoseconds and hands doStep t_k = (k*4e6)/1e9 and
h_k = t_{k+1} - t_k in double, which differ from cosim's k*0.004 and 0.004 in the last bits. The
Jacobi loop on that time grid reproduces libcosim bit for bit; against cosim.closed_loop(scheme=
"jacobi") on its own grid the traces agree to rounding as long as the loop stays bounded.

The paper's claims hold for the Gauss-Seidel loop (test_closed_loop.py). Under the one-step delay
of a Jacobi master with h = sample_period = 4 ms, the observer loops (SOB, SOB+RFNR) are unstable:
u chatters between +-u_max within 0.2-0.6 s (SMC is unaffected). With h = sample_period/4 the
delay is 1 ms and every mode is smooth again; the tracking is then limited by the delay
(about 5e-5 rad instead of 1e-7), and the observer modes still beat SMC by more than 10x."""

from __future__ import annotations

import numpy as np
import pytest

from cosim import closed_loop
from cosim.loop import CONTROLLER_FMU, CONTROLLER_OUTPUTS, PLANT_FMU, PLANT_OUTPUTS, case_parameters
from cosim.slave import Slave

from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

MODES = {0: "SMC", 1: "SOB", 2: "SOB+RFNR"}
STOP, STEP = 40.0, 0.004
STEP_NS = 4_000_000
N = 10_000  # communication steps in 40 s

log_output_level(CosimLogLevel.ERROR)


def libcosim_loop(mode: int, case: int, stop_ns: int = N * STEP_NS, step_ns: int = STEP_NS) -> dict:
    """Runs the loop in libcosim; returns the traces at t_1 ... t_n (libcosim's time-series
    observer records after each step, not at the initial point t_0)."""
    for fmu in (PLANT_FMU, CONTROLLER_FMU):
        if not fmu.is_file():
            pytest.fail(f"{fmu} is missing: run `cargo run --release --quiet --bin package`", pytrace=False)
    ex = CosimExecution.from_step_size(step_ns)
    plant = ex.add_local_slave(CosimLocalSlave(fmu_path=str(PLANT_FMU), instance_name="plant"))
    ctrl = ex.add_local_slave(CosimLocalSlave(fmu_path=str(CONTROLLER_FMU), instance_name="ctrl"))
    assert plant >= 0 and ctrl >= 0, "libcosim could not load the FMUs"
    pv = {v.name.decode(): v.reference for v in ex.slave_variables(plant)}
    cv = {v.name.decode(): v.reference for v in ex.slave_variables(ctrl)}
    for name, value in case_parameters(case).items():
        assert ex.real_initial_value(plant, pv[name], float(value)), name
    assert ex.integer_initial_value(ctrl, cv["mode"], mode)
    # connect_* return libcosimc's status code (0 = success), not a bool.
    assert ex.connect_real_variables(plant, pv["q"], ctrl, cv["q"]) == 0
    assert ex.connect_real_variables(plant, pv["qdot"], ctrl, cv["qdot"]) == 0
    assert ex.connect_real_variables(ctrl, cv["u"], plant, pv["u"]) == 0
    obs = CosimObserver.create_time_series()
    assert ex.add_observer(obs)
    observed = [(plant, "plant", pv, PLANT_OUTPUTS), (ctrl, "ctrl", cv, CONTROLLER_OUTPUTS)]
    for index, _, vrs, names in observed:
        for name in names:
            assert obs.start_time_series(index, vrs[name], CosimVariableType.REAL), name
    assert ex.simulate_until(stop_ns), "libcosim simulate_until failed"
    steps = stop_ns // step_ns
    result = {}
    for index, prefix, vrs, names in observed:
        for name in names:
            # One spare slot: libcosimpy trims the unfilled (step number 0) entries.
            times, step_numbers, values = obs.time_series_real_samples(index, vrs[name], 1, steps + 1)
            assert list(step_numbers) == list(range(1, steps + 1)), (prefix, name)
            result[f"{prefix}.{name}"] = np.array(values)
            result["time"] = np.array(times, dtype=np.int64) * 1e-9
    del obs, ex
    return result


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def max_du_after(run, t_from=1.0):
    t, u = run["time"], run["ctrl.u"]
    return float(np.max(np.abs(np.diff(u))[t[1:] > t_from]))


def claims(runs) -> dict:
    """The ratios of test_closed_loop.py for a dict {(mode, case): traces}."""
    late = {k: r["time"] >= 20.0 for k, r in runs.items()}
    e = {k: r["ctrl.e"] for k, r in runs.items()}
    return {
        "case1 SMC/SOB": rms(e[0, 1]) / rms(e[1, 1]),
        "case1 SMC/RFNR": rms(e[0, 1]) / rms(e[2, 1]),
        "case2 late RMS SOB/RFNR": rms(e[1, 2][late[1, 2]]) / rms(e[2, 2][late[2, 2]]),
        "case2 late peak SOB/RFNR": np.abs(e[1, 2][late[1, 2]]).max() / np.abs(e[2, 2][late[2, 2]]).max(),
        "max du after 1 s": {k: max_du_after(r) for k, r in runs.items()},
    }


def jacobi_on_libcosim_grid(mode: int, case: int, steps: int = N, step_ns: int = STEP_NS) -> dict:
    """cosim's Jacobi loop with libcosim's communication points; rows t_1 ... t_n."""
    points = np.arange(steps + 1, dtype=np.int64) * step_ns / 1e9
    r = closed_loop(mode=mode, case=case, scheme="jacobi", points=points)
    return {k: v[1:] for k, v in r.items() if k not in ("time", "messages")}


KEYS = [(mode, case) for case in (1, 2) for mode in MODES]


@pytest.fixture(scope="module")
def lc_runs():
    return {key: libcosim_loop(*key) for key in KEYS}


@pytest.fixture(scope="module")
def jacobi_runs():
    """cosim.closed_loop(scheme="jacobi"), from t_1 on (the rows libcosim observes)."""
    runs = {}
    for mode, case in KEYS:
        r = closed_loop(stop=STOP, step=STEP, mode=mode, case=case, scheme="jacobi")
        runs[mode, case] = {k: v[1:] for k, v in r.items() if k != "messages"}
    return runs


@pytest.fixture(scope="module")
def gs_runs():
    runs = {}
    for mode, case in KEYS:
        r = closed_loop(stop=STOP, step=STEP, mode=mode, case=case)
        runs[mode, case] = {k: v[1:] for k, v in r.items() if k != "messages"}
    return runs


@pytest.mark.parametrize("mode, case", KEYS)
def test_libcosim_is_the_jacobi_loop_bit_for_bit(lc_runs, mode, case):
    lc, ref = lc_runs[mode, case], jacobi_on_libcosim_grid(mode, case)
    for name, trace in ref.items():
        np.testing.assert_array_equal(lc[name], trace, err_msg=name)
    for name, trace in lc.items():
        assert np.all(np.isfinite(trace)), name


@pytest.mark.parametrize("mode, case", KEYS)
def test_libcosim_agrees_with_cosim_jacobi_to_rounding(lc_runs, jacobi_runs, mode, case):
    """Everywhere for the stable SMC loop; up to the first saturation of u for the unstable ones."""
    lc, jac = lc_runs[mode, case], jacobi_runs[mode, case]
    assert len(lc["time"]) == len(jac["time"]) == N
    np.testing.assert_allclose(lc["time"], jac["time"], rtol=0, atol=1e-12)
    saturated = np.abs(jac["ctrl.u"]) >= 3.0
    t_sat = jac["time"][np.argmax(saturated)] if saturated.any() else np.inf
    before = lc["time"] < t_sat
    diff = {k: np.abs(lc[k] - jac[k]) for k in lc if k != "time"}
    whole = {k: float(d.max()) for k, d in diff.items()}
    early = {k: float(d[before].max()) for k, d in diff.items()}
    print(f"\n{MODES[mode]} case {case}: first |u| = u_max at t = {t_sat:.3f} s; max |libcosim - jacobi| "
          f"before it: q {early['plant.q']:.2e}, u {early['ctrl.u']:.2e}; over 40 s: q {whole['plant.q']:.2e}, "
          f"u {whole['ctrl.u']:.2e}")
    if mode == 0:
        assert not saturated.any()
    # Last-bit differences of the time grid, amplified by the loop until it saturates.
    assert early["plant.q"] < 1e-12 and early["plant.qdot"] < 1e-9, early
    assert early["ctrl.u"] < 1e-11, early


def test_print_claims_per_master(gs_runs, jacobi_runs, lc_runs):
    table = {name: claims(runs) for name, runs in (("gs", gs_runs), ("jac", jacobi_runs), ("lc", lc_runs))}
    print("\nclaim (required)                      gauss-seidel     jacobi   libcosim")
    for key, need in (("case1 SMC/SOB", "> 100"), ("case1 SMC/RFNR", "> 100"),
                      ("case2 late RMS SOB/RFNR", "> 10"), ("case2 late peak SOB/RFNR", "> 5")):
        print(f"{key + ' (' + need + ')':<36}  {table['gs'][key]:12.3g} {table['jac'][key]:10.3g} "
              f"{table['lc'][key]:10.3g}")
    for k in sorted(KEYS, key=lambda k: (k[1], k[0])):
        print(f"max|du| after 1 s (< 0.05) {MODES[k[0]]:<8} case {k[1]}  "
              f"{table['gs']['max du after 1 s'][k]:12.3g} {table['jac']['max du after 1 s'][k]:10.3g} "
              f"{table['lc']['max du after 1 s'][k]:10.3g}")


def test_libcosim_smc_has_no_chattering(lc_runs):
    """SMC has no observer: the delay leaves it smooth."""
    for case in (1, 2):
        assert max_du_after(lc_runs[0, case]) < 0.05


@pytest.mark.parametrize("mode, case", [(1, 1), (2, 1), (1, 2), (2, 2)])
def test_at_h_equal_to_sample_period_the_delay_destabilises_the_observer_modes(lc_runs, mode, case):
    """A known limitation, kept as a test so that a change shows: see the module docstring."""
    assert max_du_after(lc_runs[mode, case]) > 1.0


QUARTER_NS = STEP_NS // 4  # h = sample_period/4: the delay of u is 1 ms
QUARTER_STOP_NS = 10_000_000_000  # 10,000 steps: what libcosim's time-series observer keeps


@pytest.fixture(scope="module")
def lc_quarter_runs():
    return {key: libcosim_loop(*key, stop_ns=QUARTER_STOP_NS, step_ns=QUARTER_NS) for key in KEYS}


def test_quarter_step_libcosim_is_the_jacobi_loop_bit_for_bit(lc_quarter_runs):
    ref = jacobi_on_libcosim_grid(2, 2, steps=QUARTER_STOP_NS // QUARTER_NS, step_ns=QUARTER_NS)
    for name, trace in ref.items():
        np.testing.assert_array_equal(lc_quarter_runs[2, 2][name], trace, err_msg=name)


def test_quarter_step_libcosim_loops_are_smooth_and_observers_beat_smc(lc_quarter_runs):
    runs = lc_quarter_runs
    per_sample = {k: r["ctrl.u"][3::4] for k, r in runs.items()}  # u changes at samples only
    print("\nlibcosim, h = 1 ms, sample_period 4 ms, 10 s: case, mode, RMS e, peak |e|, max |du| per sample")
    for (mode, case), r in sorted(runs.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        du = np.abs(np.diff(per_sample[mode, case]))[250:].max()
        print(f"  {case} {MODES[mode]:<8} {rms(r['ctrl.e']):.3e} {np.abs(r['ctrl.e']).max():.3e} {du:.3e}")
        assert du < 0.05, (mode, case)
    for case in (1, 2):
        smc = rms(runs[0, case]["ctrl.e"])
        assert smc > 10 * rms(runs[2, case]["ctrl.e"]), case
    assert rms(runs[1, 2]["ctrl.e"]) > 5 * rms(runs[2, 2]["ctrl.e"])
