"""A second, independent master: OSP libcosim (libcosimpy) runs the closed loop of the packaged FMUs.

libcosim's fixed-step algorithm steps all slaves from t_k, then reads their outputs and copies
them to the connected inputs, which the slaves see at the start of the next step. So with the
controller's default computation_delay = 0 (direct feedthrough) the controller evaluates u at t_k
from the q, qdot of t_{k-1} and u reaches the plant one step later than with our Gauss-Seidel
helper (cosim.closed_loop's default): the loop it runs is cosim.closed_loop(..., scheme="jacobi").

libcosim keeps time in integer nanoseconds and hands doStep t_k = (k*h_ns)/1e9 and
h_k = t_{k+1} - t_k in double, which differ from cosim's k*h and h in the last bits. The
Jacobi loop on that time grid reproduces libcosim bit for bit; against cosim.closed_loop(scheme=
"jacobi") on its own grid the traces agree to rounding as long as the loop stays bounded.

The fix: computation_delay = 1 (an Integer initial value here). The command u served on
[t_k, t_k+1) was computed at t_k-1 from the inputs set then, with the plant state predicted one
sample ahead, so no output depends on the inputs of the same instant: libcosim's loop is then the
Jacobi loop AND the Gauss-Seidel loop on its time grid, bit for bit. At h = sample_period = 4 ms
over 40 s every mode is smooth (max |du| per sample after 1 s about 5e-3 N.m) and the paper's
claims hold in libcosim: case 1 SOB 3.9e-7 rad and SOB+RFNR 1.1e-7 rad RMS (SMC 6.9e-4: 1760x and
6500x worse), case 2 SOB+RFNR 6.0e-6 rad, 76x better than SOB. With delay 1 the controller's e
output is the error at the predicted state; the figures use the true error q_d - plant.q.

Kept as a record of the limitation: with computation_delay = 0 at h = sample_period the one-step
delay of the Jacobi master makes the observer loops (SOB, SOB+RFNR) unstable: u chatters between
+-u_max within 0.2-0.6 s (SMC is unaffected). The controller now says so: it logs one warning
(logStatusWarning, naming "Jacobi" and "computation_delay = 1") the first time the inputs change
between a read of u and doStep; libcosim prints it on stdout, where the tests capture it. With
h = sample_period/4 the delay is 1 ms and every mode is smooth again (delay 0); the tracking is
then limited by the delay (about 5e-5 rad), and the observer modes still beat SMC by more than 10x.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np
import pytest

from cosim import closed_loop
from cosim.fmu import DEFAULT_STEP
from cosim.loop import CONTROLLER_FMU, CONTROLLER_OUTPUTS, PLANT_FMU, PLANT_OUTPUTS, case_parameters

from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

MODES = {0: "SMC", 1: "SOB", 2: "SOB+RFNR"}
STOP, STEP = 40.0, DEFAULT_STEP
STEP_NS = round(STEP * 1e9)  # libcosim's step, in integer nanoseconds
N = 10_000  # communication steps in 40 s

log_output_level(CosimLogLevel.ERROR)


def _captured_stdout(fn):
    """(fn(), text written to file descriptors 1 and 2 meanwhile): libcosim's log sink writes
    the FMUs' messages there from C++, out of reach of Python's sys.stdout."""
    with tempfile.TemporaryFile() as f:
        saved = [os.dup(1), os.dup(2)]
        os.dup2(f.fileno(), 1)
        os.dup2(f.fileno(), 2)
        try:
            result = fn()
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
        f.seek(0)
        return result, f.read().decode(errors="replace")


def libcosim_loop(mode: int, case: int, computation_delay: int = 1, stop_ns: int = N * STEP_NS,
                  step_ns: int = STEP_NS, capture_log: bool = False) -> dict:
    """Runs the loop in libcosim; returns the traces at t_1 ... t_n (libcosim's time-series
    observer records after each step, not at the initial point t_0). With capture_log, the
    FMUs' warnings and errors as libcosim printed them are in result["log"]."""
    for fmu in (PLANT_FMU, CONTROLLER_FMU):
        if not fmu.is_file():
            pytest.fail(f"{fmu} is missing: run `cargo run --release --quiet --bin package`", pytrace=False)

    def run():
        ex = CosimExecution.from_step_size(step_ns)
        plant = ex.add_local_slave(CosimLocalSlave(fmu_path=str(PLANT_FMU), instance_name="plant"))
        ctrl = ex.add_local_slave(CosimLocalSlave(fmu_path=str(CONTROLLER_FMU), instance_name="ctrl"))
        assert plant >= 0 and ctrl >= 0, "libcosim could not load the FMUs"
        pv = {v.name.decode(): v.reference for v in ex.slave_variables(plant)}
        cv = {v.name.decode(): v.reference for v in ex.slave_variables(ctrl)}
        for name, value in case_parameters(case).items():
            assert ex.real_initial_value(plant, pv[name], float(value)), name
        assert ex.integer_initial_value(ctrl, cv["mode"], mode)
        assert ex.integer_initial_value(ctrl, cv["computation_delay"], computation_delay)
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

    if not capture_log:
        return run()
    log_output_level(CosimLogLevel.WARNING)
    try:
        result, text = _captured_stdout(run)
    finally:
        log_output_level(CosimLogLevel.ERROR)
    result["log"] = text
    return result


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def error(run):
    """The true tracking error q_d - plant.q (with delay 1 ctrl.e is the error at the predicted state)."""
    return run["ctrl.q_d"] - run["plant.q"]


def max_du_after(run, t_from=1.0):
    t, u = run["time"], run["ctrl.u"]
    return float(np.max(np.abs(np.diff(u))[t[1:] > t_from]))


def jacobi_warnings(log: str) -> list[str]:
    return [line for line in log.splitlines() if "Jacobi" in line]


def claims(runs) -> dict:
    """The ratios of test_closed_loop.py for a dict {(mode, case): traces}, on the true error."""
    late = {k: r["time"] >= 20.0 for k, r in runs.items()}
    e = {k: error(r) for k, r in runs.items()}
    return {
        "case1 SMC/SOB": rms(e[0, 1]) / rms(e[1, 1]),
        "case1 SMC/RFNR": rms(e[0, 1]) / rms(e[2, 1]),
        "case2 RMS SOB/RFNR": rms(e[1, 2]) / rms(e[2, 2]),
        "case2 late RMS SOB/RFNR": rms(e[1, 2][late[1, 2]]) / rms(e[2, 2][late[2, 2]]),
        "case2 late peak SOB/RFNR": np.abs(e[1, 2][late[1, 2]]).max() / np.abs(e[2, 2][late[2, 2]]).max(),
        "max du after 1 s": {k: max_du_after(r) for k, r in runs.items()},
    }


def libcosim_grid(steps: int = N, step_ns: int = STEP_NS):
    return np.arange(steps + 1, dtype=np.int64) * step_ns / 1e9


def cosim_on_libcosim_grid(mode: int, case: int, scheme: str, computation_delay: int,
                           steps: int = N, step_ns: int = STEP_NS) -> dict:
    """cosim's loop with libcosim's communication points; rows t_1 ... t_n."""
    r = closed_loop(mode=mode, case=case, scheme=scheme, points=libcosim_grid(steps, step_ns),
                    controller_values={"computation_delay": computation_delay})
    return {k: v[1:] for k, v in r.items() if k not in ("time", "messages")}


KEYS = [(mode, case) for case in (1, 2) for mode in MODES]


@pytest.fixture(scope="module")
def lc_runs():
    """libcosim with computation_delay = 1 (the fix), 40 s at 4 ms, log captured."""
    return {key: libcosim_loop(*key, computation_delay=1, capture_log=True) for key in KEYS}


@pytest.fixture(scope="module")
def lc_d0_runs():
    """libcosim with computation_delay = 0 (direct feedthrough), 40 s at 4 ms, log captured."""
    return {key: libcosim_loop(*key, computation_delay=0, capture_log=True) for key in KEYS}


def _from_t1(r):
    return {k: v[1:] for k, v in r.items() if k != "messages"}


@pytest.fixture(scope="module")
def jacobi_runs():
    """cosim.closed_loop(scheme="jacobi"), delay 1, cosim's own grid, from t_1 on (the rows libcosim observes)."""
    return {(mode, case): _from_t1(closed_loop(stop=STOP, step=STEP, mode=mode, case=case, scheme="jacobi",
                                               controller_values={"computation_delay": 1}))
            for mode, case in KEYS}


@pytest.fixture(scope="module")
def gs_runs():
    """cosim.closed_loop Gauss-Seidel, delay 0 (the paper's loop of test_closed_loop.py), from t_1 on."""
    return {(mode, case): _from_t1(closed_loop(stop=STOP, step=STEP, mode=mode, case=case)) for mode, case in KEYS}


# ---------------------------------------------------------------- computation_delay = 1: the fix
@pytest.mark.parametrize("mode, case", KEYS)
def test_delay1_libcosim_is_the_jacobi_and_the_gauss_seidel_loop_bit_for_bit(lc_runs, mode, case):
    lc = lc_runs[mode, case]
    jac = cosim_on_libcosim_grid(mode, case, "jacobi", 1)
    gs = cosim_on_libcosim_grid(mode, case, "gauss-seidel", 1)
    assert set(jac) == set(gs) == set(lc) - {"time", "log"}
    for name in jac:
        np.testing.assert_array_equal(lc[name], jac[name], err_msg=f"libcosim vs jacobi: {name}")
        np.testing.assert_array_equal(lc[name], gs[name], err_msg=f"libcosim vs gauss-seidel: {name}")
        assert np.all(np.isfinite(lc[name])), name


@pytest.mark.parametrize("mode, case", KEYS)
def test_delay1_libcosim_agrees_with_cosim_on_its_own_grid_to_rounding(lc_runs, jacobi_runs, mode, case):
    """The loop is stable: the last-bit differences of the time grid stay at rounding level for 40 s."""
    lc, jac = lc_runs[mode, case], jacobi_runs[mode, case]
    assert len(lc["time"]) == len(jac["time"]) == N
    np.testing.assert_allclose(lc["time"], jac["time"], rtol=0, atol=1e-12)
    diff = {k: float(np.abs(lc[k] - jac[k]).max()) for k in jac if k != "time"}
    print(f"\n{MODES[mode]} case {case}: max |libcosim - jacobi (own grid)| q {diff['plant.q']:.2e}, "
          f"qdot {diff['plant.qdot']:.2e}, u {diff['ctrl.u']:.2e}")
    assert diff["plant.q"] < 1e-11 and diff["plant.qdot"] < 1e-9, diff
    assert diff["ctrl.u"] < 1e-9, diff


def test_delay1_case1_observers_beat_smc(lc_runs):
    e = {k: rms(error(r)) for k, r in lc_runs.items()}
    for mode in (1, 2):
        assert e[mode, 1] <= 2e-5, (MODES[mode], e[mode, 1])
        assert e[0, 1] >= 35 * e[mode, 1], (MODES[mode], e[0, 1] / e[mode, 1])


def test_delay1_case2_rfnr_beats_sob(lc_runs):
    e = {k: rms(error(r)) for k, r in lc_runs.items()}
    assert e[2, 2] <= 2e-5, e[2, 2]
    assert e[1, 2] >= 10 * e[2, 2], e[1, 2] / e[2, 2]


@pytest.mark.parametrize("mode, case", KEYS)
def test_delay1_no_chattering(lc_runs, mode, case):
    assert max_du_after(lc_runs[mode, case]) <= 0.05


def test_delay1_is_silent_in_libcosim(lc_runs):
    """No call-order diagnostic (nor any other warning) from either FMU with delay 1."""
    for key, r in lc_runs.items():
        assert not jacobi_warnings(r["log"]), (key, r["log"][:500])
        assert "warning" not in r["log"].lower() and "error" not in r["log"].lower(), (key, r["log"][:500])


def test_print_claims_per_master(gs_runs, lc_runs, lc_d0_runs):
    table = {name: claims(runs) for name, runs in (("gs", gs_runs), ("lc1", lc_runs), ("lc0", lc_d0_runs))}
    print("\nclaim (required)                    gauss-seidel d0  libcosim d1  libcosim d0")
    for key, need in (("case1 SMC/SOB", ">= 35"), ("case1 SMC/RFNR", ">= 35"), ("case2 RMS SOB/RFNR", ">= 10"),
                      ("case2 late RMS SOB/RFNR", ""), ("case2 late peak SOB/RFNR", "")):
        print(f"{key + ' (' + need + ')':<36}  {table['gs'][key]:14.3g} {table['lc1'][key]:12.3g} "
              f"{table['lc0'][key]:12.3g}")
    print("RMS(q_d - q), 40 s")
    for k in sorted(KEYS, key=lambda k: (k[1], k[0])):
        print(f"  {MODES[k[0]]:<8} case {k[1]}                  {rms(error(gs_runs[k])):14.3e} "
              f"{rms(error(lc_runs[k])):12.3e} {rms(error(lc_d0_runs[k])):12.3e}")
    for k in sorted(KEYS, key=lambda k: (k[1], k[0])):
        print(f"max|du| after 1 s (<= 0.05) {MODES[k[0]]:<8} case {k[1]}  "
              f"{table['gs']['max du after 1 s'][k]:9.3g} {table['lc1']['max du after 1 s'][k]:12.3g} "
              f"{table['lc0']['max du after 1 s'][k]:12.3g}")
    # The paper's claims hold under both masters that keep the loop's order (Gauss-Seidel, and
    # libcosim with computation_delay = 1), and fail under libcosim with direct feedthrough.
    required = {"case1 SMC/SOB": 35, "case1 SMC/RFNR": 35, "case2 RMS SOB/RFNR": 10}
    for name in ("gs", "lc1"):
        for key, need in required.items():
            assert table[name][key] >= need, (name, key, table[name][key])
        assert max(table[name]["max du after 1 s"].values()) <= 0.05, (name, table[name]["max du after 1 s"])
    assert all(table["lc0"][key] < need for key, need in required.items()), table["lc0"]


# ---------------------------------------------------------------- computation_delay = 0: the limitation
@pytest.mark.parametrize("mode, case", KEYS)
def test_delay0_libcosim_is_the_jacobi_loop_bit_for_bit(lc_d0_runs, mode, case):
    lc, ref = lc_d0_runs[mode, case], cosim_on_libcosim_grid(mode, case, "jacobi", 0)
    for name, trace in ref.items():
        np.testing.assert_array_equal(lc[name], trace, err_msg=name)
        assert np.all(np.isfinite(lc[name])), name


def test_delay0_observer_modes_still_chatter_at_4ms_and_the_controller_says_why(lc_d0_runs):
    """A known limitation, kept as a test so that a change shows: see the module docstring.
    SMC has no observer: the delay leaves it smooth. Each controller instance logs the
    call-order diagnostic exactly once (libcosim prints it)."""
    for case in (1, 2):
        assert max_du_after(lc_d0_runs[0, case]) < 0.05, case
        for mode in (1, 2):
            assert max_du_after(lc_d0_runs[mode, case]) > 1.0, (MODES[mode], case)
    for key, r in lc_d0_runs.items():
        found = jacobi_warnings(r["log"])
        assert len(found) == 1, (key, r["log"][:2000])
        assert "computation_delay = 1" in found[0] and "logStatusWarning" in found[0], found[0]


QUARTER_NS = STEP_NS // 4  # h = sample_period/4: with delay 0 the delay of u is 1 ms
QUARTER_STOP_NS = 10_000_000_000  # 10,000 steps: what libcosim's time-series observer keeps
QUARTER_STEPS = QUARTER_STOP_NS // QUARTER_NS


@pytest.fixture(scope="module")
def lc_quarter_runs():
    return {key: libcosim_loop(*key, computation_delay=0, stop_ns=QUARTER_STOP_NS, step_ns=QUARTER_NS)
            for key in KEYS}


def test_quarter_step_delay0_libcosim_is_the_jacobi_loop_bit_for_bit(lc_quarter_runs):
    ref = cosim_on_libcosim_grid(2, 2, "jacobi", 0, steps=QUARTER_STEPS, step_ns=QUARTER_NS)
    for name, trace in ref.items():
        np.testing.assert_array_equal(lc_quarter_runs[2, 2][name], trace, err_msg=name)


def test_quarter_step_delay0_libcosim_loops_are_smooth_and_observers_beat_smc(lc_quarter_runs):
    runs = lc_quarter_runs
    per_sample = {k: r["ctrl.u"][3::4] for k, r in runs.items()}  # u changes at samples only
    print("\nlibcosim, delay 0, h = 1 ms, sample_period 4 ms, 10 s: case, mode, RMS e, peak |e|, max |du| per sample")
    for (mode, case), r in sorted(runs.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        du = np.abs(np.diff(per_sample[mode, case]))[250:].max()
        e = r["ctrl.e"]  # between samples q_d is held while plant.q moves: not the true error
        print(f"  {case} {MODES[mode]:<8} {rms(e):.3e} {np.abs(e).max():.3e} {du:.3e}")
        assert du < 0.05, (mode, case)
    for case in (1, 2):
        smc = rms(runs[0, case]["ctrl.e"])
        assert smc > 10 * rms(runs[2, case]["ctrl.e"]), case
    assert rms(runs[1, 2]["ctrl.e"]) > 5 * rms(runs[2, 2]["ctrl.e"])


@pytest.mark.parametrize("mode", list(MODES))
def test_quarter_step_delay1_libcosim_is_the_gauss_seidel_loop_bit_for_bit(mode):
    """With delay 1 libcosim at h = sample_period/4 runs the Gauss-Seidel loop too (case 2, 10 s)."""
    lc = libcosim_loop(mode, 2, computation_delay=1, stop_ns=QUARTER_STOP_NS, step_ns=QUARTER_NS)
    gs = cosim_on_libcosim_grid(mode, 2, "gauss-seidel", 1, steps=QUARTER_STEPS, step_ns=QUARTER_NS)
    for name, trace in gs.items():
        np.testing.assert_array_equal(lc[name], trace, err_msg=name)
