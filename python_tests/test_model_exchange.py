"""Model Exchange of LuGreBallScrew (FMI 2.0 and 3.0, the same archives as Co-Simulation).

- the descriptions declare both interface types, the states q, qdot, z and their derivatives;
- fmpy's CVode over ME agrees with the FMU's own CS integration on stick-slip profiles;
- directional derivatives agree with central differences of the state derivatives;
- the ME state machine refuses what it must, and CS instances refuse ME calls.
"""
import re
from ctypes import byref, c_bool, c_double, c_int, c_size_t, c_uint32, c_void_p

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import fmi2EventInfo
from fmpy.validation import validate_fmu

import fmu_helpers as H
from cosim import fmu as F
from lugre_reference import PAPER
from lugre_reference import ME_CASES as CASES, ME_PROFILES as PROFILES, ME_STEP as H_STEP, ME_STEPS as N_STEPS

PATHS = {"fmi2": H.FMU_PATH, "fmi3": H.fmu3_path("LuGreBallScrew")}
T = np.arange(N_STEPS) * H_STEP


@pytest.fixture(scope="module", params=sorted(PATHS))
def version(request):
    return request.param


def held_input(u):
    """u[k] held on [t_k, t_k + h): fmpy sees a repeated time stamp at every t_k, makes it an input
    event (the solver stops there and restarts) and interpolates linearly between the repeated
    values, which are equal: the torque is piecewise constant, as in CS."""
    times = np.concatenate([[0.0], np.repeat(T[1:], 2), [N_STEPS * H_STEP]])
    values = np.repeat(u, 2)
    return np.array(list(zip(times, values, np.zeros_like(values))), dtype=[("time", float), ("u", float), ("T_load", float)])


def run_cs(params, u):
    unzipdir = extract(str(H.FMU_PATH))
    md = read_model_description(unzipdir)
    slave = H.initialized_slave(unzipdir, md, params)
    try:
        return H.run_steps(slave, md, u, H_STEP, outputs=("q",))["q"]
    finally:
        slave.close()


def run_me(version, params, u, rtol):
    result = simulate_fmu(str(PATHS[version]), fmi_type="ModelExchange", solver="CVode", relative_tolerance=rtol,
                          stop_time=N_STEPS * H_STEP, output_interval=H_STEP, input=held_input(u), output=["q"],
                          start_values=params, record_events=False)
    k = np.rint(result["time"] / H_STEP).astype(int)
    assert np.allclose(result["time"], k * H_STEP) and k[-1] == N_STEPS
    return k, result["q"]


def test_validate_fmu_is_silent(version):
    assert validate_fmu(str(PATHS[version])) == []


def test_description_declares_both_interfaces_and_the_states(version):
    md = read_model_description(str(PATHS[version]))
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == "LuGreBallScrew"
    flag = "providesDirectionalDerivative" + ("s" if version == "fmi3" else "")
    model_exchange = re.search(rb"<ModelExchange[^>]*>", H.fmu_xml_bytes(PATHS[version])).group(0)
    assert f'{flag}="true"'.encode() in model_exchange
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states == ["q", "qdot", "z"]
    assert [d.variable.name for d in md.derivatives] == ["qdot", "qddot", "zdot"]
    vs = {v.name: v for v in md.modelVariables}
    # The new variables are appended: every value reference of the contract is unchanged.
    assert vs["integrator_tolerance"].valueReference < vs["qddot"].valueReference < vs["zdot"].valueReference
    assert (vs["u"].valueReference, vs["q"].valueReference, vs["q_meas"].valueReference) == (0, 2, 6)
    assert vs["qddot"].causality == vs["zdot"].causality == "local"


def test_controller_declares_no_model_exchange():
    for path in (H.CTRL_PATH, H.fmu3_path("FrictionController")):
        assert read_model_description(str(path)).modelExchange is None


@pytest.mark.parametrize("profile", sorted(PROFILES))
@pytest.mark.parametrize("case", sorted(CASES))
def test_cvode_agrees_with_co_simulation(version, case, profile):
    """CVode (BDF, rtol 1e-10, atol 1e-10 * nominals) over ME against the FMU's own CS steps,
    20 s through stick, slip and reversals: max |dq| <= 3e-7 rad (measured 0.57e-7 .. 1.9e-7).

    The gap is CVode's own global error, measured against scipy Radau (rtol 1e-12, restarted per
    step, python_tests/me_error_budget.py): CS is within 5e-12 .. 2.7e-11 rad of that reference,
    ME's distance to it equals the ME-CS gap to 3 digits. Not the cause, measured: the input
    (every derivative evaluation of CVode's call over [t_k, t_k+1) sees u[k] bit for bit,
    test_cvode_sees_the_held_input), the |qdot| kink (an event indicator qdot, so that CVode stops
    and restarts at every reversal, moves q by <= 1.3e-12 rad), the nominals (they are the states'
    magnitudes: max |z| = 1.25e-3 = T_s/sigma0, qdot_s; z nominal 1e-5 or q nominal 0.1 change
    the gap by < 30 %, only atol -> 0 on all three states gets 0.9e-7 on the paper two-tone
    profile). The gap falls ten-fold per decade of rtol (next test)."""
    params, scale = CASES[case]
    u = scale * PROFILES[profile]
    q_cs = run_cs(params, u)
    k, q_me = run_me(version, params, u, 1e-10)
    gap = np.max(np.abs(q_me - q_cs[k]))
    print(f"{version} {case} {profile}: max |q_ME - q_CS| = {gap:.3e} rad (max |q| = {np.max(np.abs(q_cs)):.3f})")
    assert np.max(np.abs(q_cs)) > 0.5
    assert gap <= 3e-7


@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_cvode_converges_to_co_simulation(version, profile):
    """At rtol 1e-11 the two agree within 1e-7 rad (measured 5.7e-9 sine, 1.1e-8 two-tone)."""
    params, scale = CASES["paper"]
    u = scale * PROFILES[profile]
    q_cs = run_cs(params, u)
    k, q_me = run_me(version, params, u, 1e-11)
    gap = np.max(np.abs(q_me - q_cs[k]))
    print(f"{version} paper {profile} rtol 1e-11: max |q_ME - q_CS| = {gap:.3e} rad")
    assert gap <= 1e-7


def test_cvode_sees_the_held_input(version, monkeypatch):
    """Every derivative evaluation inside fmpy's CVode call over [t_k, t_k+1) sees exactly u[k],
    the value CS holds over that step (not an interpolation between samples): the input is no
    part of the ME-CS gap. Checked on the first 2 s (500 steps) of the sine profile."""
    from fmpy import sundials
    from fmpy.fmi2 import FMU2Model as Model2
    from fmpy.fmi3 import FMU3Model as Model3

    stop = 2.0
    u = PROFILES["sin0.1Hz"]
    vr_u = next(v.valueReference for v in read_model_description(str(PATHS[version])).modelVariables if v.name == "u")
    current = {"k": None}
    seen = []
    step = sundials.CVodeSolver.step

    def recording_step(self, t, t_next):
        current["k"] = int(np.ceil(t_next / H_STEP - 1e-6)) - 1  # the interval this call integrates
        return step(self, t, t_next)

    if version == "fmi2":
        cls, name, read = Model2, "getDerivatives", lambda fmu: fmu.getReal([vr_u])[0]
    else:
        cls, name, read = Model3, "getContinuousStateDerivatives", lambda fmu: fmu.getFloat64([vr_u])[0]
    original = getattr(cls, name)

    def recording_derivatives(self, dx, nx):
        seen.append((current["k"], read(self)))
        return original(self, dx, nx)

    monkeypatch.setattr(sundials.CVodeSolver, "step", recording_step)
    monkeypatch.setattr(cls, name, recording_derivatives)
    simulate_fmu(str(PATHS[version]), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                 stop_time=stop, output_interval=H_STEP, input=held_input(u), output=["q"], record_events=False)
    k = np.array([s[0] for s in seen])
    values = np.array([s[1] for s in seen])
    assert len(seen) > 1000 and set(k) == set(range(int(round(stop / H_STEP))))
    assert np.array_equal(values, u[k])  # bit for bit


# --- one ME instance, driven by hand -----------------------------------------------------------

class MEInstance:
    """A cosim.fmu Model Exchange instance (fmpy FMU2Model or FMU3Model) of the plant with its log; derivatives and Jacobian at a
    state set through fmi*SetContinuousStates."""

    def __init__(self, version):
        self.version = version
        self.fmu = F.instantiate(PATHS[version], "me", kind="me")
        self.md = self.fmu.description
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.prefix = "fmi2" if version == "fmi2" else "fmi3"

    def errors(self):
        return self.fmu.log.errors()

    def raw(self, name, *args):
        return self.fmu._functions[self.prefix + name](self.fmu.component, *args)

    def set_real(self, names, values):
        vrs = [self.vr[n] for n in names]
        if self.version == "fmi2":
            self.fmu.setReal(vrs, values)
        else:
            self.fmu.setFloat64(vrs, values)

    def initialize(self):
        if self.version == "fmi2":
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
            self.fmu.newDiscreteStates()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
            self.fmu.exitInitializationMode()
            self.fmu.updateDiscreteStates()
        self.fmu.enterContinuousTimeMode()

    def derivatives(self, x, u):
        self.set_real(["u"], [u])
        self.fmu.setContinuousStates((c_double * 3)(*x), 3)
        dx = (c_double * 3)()
        get = self.fmu.getContinuousStateDerivatives if self.version == "fmi3" else self.fmu.getDerivatives
        get(dx, 3)
        return np.array(dx)

    def directional(self, unknowns, knowns, seed):
        nu, nk = len(unknowns), len(knowns)
        out = (c_double * nu)()
        u_vr = (c_uint32 * nu)(*[self.vr[n] for n in unknowns])
        k_vr = (c_uint32 * nk)(*[self.vr[n] for n in knowns])
        s = (c_double * nk)(*seed)
        if self.version == "fmi2":
            status = self.raw("GetDirectionalDerivative", u_vr, nu, k_vr, nk, s, out)
        else:
            status = self.raw("GetDirectionalDerivative", u_vr, nu, k_vr, nk, s, nk, out, nu)
        return status, np.array(out)

    def free(self):
        self.fmu.freeInstance()


@pytest.fixture
def me(version):
    instance = MEInstance(version)
    yield instance
    instance.free()


G0 = PAPER["T_s"] / PAPER["sigma0"]
POINTS = {
    "stick, v = 0": ([0.1, 0.0, 0.5 * G0], 0.05),
    "slip, v = 0.05": ([0.3, 0.05, 0.9 * G0], 0.07),
    "slip, v = 0.5": ([0.3, 0.5, 0.8 * G0], 0.2),
    "reversal, v = -0.02, z > 0": ([0.2, -0.02, 0.7 * G0], -0.1),
}


@pytest.mark.parametrize("point", sorted(POINTS))
def test_directional_derivatives_match_central_differences(me, point):
    """d[qdot, qddot, zdot]/d[q, qdot, z, u] from fmi*GetDirectionalDerivative (unit seeds)
    against central differences of fmi*GetDerivatives; relative to the row's size."""
    me.initialize()
    x, u = POINTS[point]
    states = ["q", "qdot", "z"]
    derivative_names = ["qdot", "qddot", "zdot"]
    worst = 0.0
    for j, known in enumerate(states + ["u"]):
        me.derivatives(x, u)  # the Jacobian is taken at the current state and inputs
        status, analytic = me.directional(derivative_names, [known], [1.0])
        assert status == 0
        base = np.array(x + [u])
        # A step on the smooth side of the |v| kink at v = 0 (the FMU takes the mean slope there).
        delta = 1e-6 * (1e-3 + abs(base[j])) if not (j == 1 and base[1] != 0) else 1e-4 * abs(base[1])
        if j == 1 and base[1] == 0:
            delta = 1e-9
        plus, minus = base.copy(), base.copy()
        plus[j] += delta
        minus[j] -= delta
        numeric = (me.derivatives(list(plus[:3]), plus[3]) - me.derivatives(list(minus[:3]), minus[3])) / (2 * delta)
        scale = max(1e-12, np.max(np.abs(numeric)))
        worst = max(worst, np.max(np.abs(analytic - numeric)) / scale)
    print(f"{me.version} {point}: max relative gap Jacobian vs central differences = {worst:.2e}")
    assert worst < 1e-5


def test_friction_torque_row_and_seed_combination(me):
    """T_f = sigma0*z + sigma1*zdot: its row, and a seed over several knowns is the sum."""
    me.initialize()
    x, u = POINTS["slip, v = 0.05"]
    me.derivatives(x, u)
    _, dzdot = me.directional(["zdot"], ["qdot", "z"], [1.0, 0.0])
    _, dtf = me.directional(["T_f"], ["qdot"], [1.0])
    assert dtf[0] == pytest.approx(PAPER["sigma1"] * dzdot[0], rel=1e-12)
    _, combined = me.directional(["qddot", "T_f"], ["qdot", "z", "u"], [0.3, -2.0, 0.5])
    parts = [me.directional(["qddot", "T_f"], [k], [1.0])[1] for k in ("qdot", "z", "u")]
    assert np.allclose(combined, 0.3 * parts[0] - 2.0 * parts[1] + 0.5 * parts[2], rtol=1e-12, atol=1e-15)


def test_nominals_are_the_state_scale(me):
    me.initialize()
    nominals = (c_double * 3)()
    me.fmu.getNominalsOfContinuousStates(nominals, 3)
    assert list(nominals) == [1.0, PAPER["qdot_s"], PAPER["T_s"] / PAPER["sigma0"]]


def test_wrong_sizes_and_references_are_refused(me):
    me.initialize()
    buffer = (c_double * 4)()
    for name in ("SetContinuousStates", "GetContinuousStates", "GetNominalsOfContinuousStates"):
        assert me.raw(name, buffer, 4) == H.ERROR, name
        assert me.raw(name, buffer, 2) == H.ERROR, name
    assert me.raw("GetContinuousStates", None, 3) == H.ERROR
    assert me.raw("GetEventIndicators", buffer, 1) == H.ERROR
    assert me.raw("GetEventIndicators", None, 0) == H.OK
    status, _ = me.directional(["u"], ["q"], [1.0])  # an input is no unknown
    assert status == H.ERROR
    status, _ = me.directional(["qddot"], ["sigma0"], [1.0])  # a parameter is no known
    assert status == H.ERROR
    assert any("nx = 4" in m or "nContinuousStates = 4" in m for m in me.errors())
    assert any("continuous states" in m for m in me.errors())
    # Nothing changed: the states are still the initial ones.
    x = (c_double * 3)()
    assert me.raw("GetContinuousStates", x, 3) == H.OK and list(x) == [0.0, 0.0, 0.0]


def test_state_machine_refusals(me):
    x = (c_double * 3)()
    # Before initialisation: no states to set, no continuous-time mode.
    assert me.raw("SetContinuousStates", x, 3) == H.ERROR
    assert me.raw("EnterContinuousTimeMode") == H.ERROR
    me.initialize()
    # In Continuous-Time Mode: no event iteration, no doStep.
    if me.version == "fmi2":
        assert me.raw("NewDiscreteStates", byref(fmi2EventInfo())) == H.ERROR
        do_step = c_symbol(me.fmu, "fmi2DoStep", (c_void_p, c_double, c_double, c_int))
        assert do_step(me.fmu.component, 0.0, F.DEFAULT_STEP, 0) == H.ERROR
    else:
        flags = [c_bool() for _ in range(5)]
        assert me.raw("UpdateDiscreteStates", *[byref(f) for f in flags], byref(c_double())) == H.ERROR
        do_step = c_symbol(me.fmu, "fmi3DoStep", (c_void_p, c_double, c_double, c_bool) + (c_void_p,) * 4)
        outs = [c_bool(), c_bool(), c_bool(), c_double()]
        assert do_step(me.fmu.component, 0.0, F.DEFAULT_STEP, False, *[byref(o) for o in outs]) == H.ERROR
    assert me.raw("SetTime", c_double(float("nan"))) == H.ERROR
    assert any("illegal call sequence" in m for m in me.errors())
    # Event Mode and back, then set states and read them.
    assert me.raw("EnterEventMode") == H.OK
    assert me.raw("SetContinuousStates", x, 3) == H.ERROR  # Continuous-Time Mode only
    assert me.raw("EnterContinuousTimeMode") == H.OK
    x = (c_double * 3)(0.1, 0.02, 1e-4)
    assert me.raw("SetContinuousStates", x, 3) == H.OK
    q = (c_double * 1)()
    vr = (c_uint32 * 1)(me.vr["q"])
    get = "GetReal" if me.version == "fmi2" else "GetFloat64"
    args = (vr, 1, q) if me.version == "fmi2" else (vr, 1, q, 1)
    assert me.raw(get, *args) == H.OK and q[0] == 0.1


def test_fmu_state_under_model_exchange(me):
    """Get/set FMU state keeps the continuous states and the phase."""
    me.initialize()
    me.derivatives([0.1, 0.02, 1e-4], 0.05)
    state = me.fmu.getFMUState() if me.version == "fmi3" else me.fmu.getFMUstate()
    d_saved = me.derivatives([0.5, -0.3, -1e-4], 0.05)
    (me.fmu.setFMUState if me.version == "fmi3" else me.fmu.setFMUstate)(state)
    x = (c_double * 3)()
    assert me.raw("GetContinuousStates", x, 3) == H.OK
    assert list(x) == [0.1, 0.02, 1e-4]
    assert not np.allclose(d_saved, me.derivatives([0.1, 0.02, 1e-4], 0.05))


def c_symbol(fmu, name, argtypes=(c_void_p, c_double)):
    """An exported function of the binary behind an fmpy instance, called by hand."""
    function = getattr(fmu.dll, name)
    function.argtypes, function.restype = list(argtypes), c_int
    return function


def test_co_simulation_instances_refuse_model_exchange_calls():
    """The plant instantiated for CS, and the controller (CS only), refuse ME calls."""
    inst = H.fmu3("LuGreBallScrew").instantiate()
    try:
        inst.initialize()
        x = (c_double * 3)()
        get_states = c_symbol(inst, "fmi3GetContinuousStates", (c_void_p, c_void_p, c_size_t))
        assert get_states(inst.component, x, 3) == H.ERROR
        count = c_symbol(inst, "fmi3GetNumberOfContinuousStates", (c_void_p, c_void_p))
        assert count(inst.component, byref(c_size_t())) == H.ERROR
        assert any("instantiated for Co-Simulation" in m for m in inst.log.errors())
    finally:
        inst.freeInstance()
    unzipdir = extract(str(H.FMU_PATH))
    md = read_model_description(unzipdir)
    slave = H.initialized_slave(unzipdir, md)
    try:
        assert c_symbol(slave, "fmi2SetTime")(slave.component, c_double(0.0)) == H.ERROR
        assert any("illegal call sequence: not allowed in state StepComplete" in m for m in slave.log.errors())
    finally:
        slave.close()
    ctrl = H.fmu3("FrictionController").instantiate()
    try:
        assert c_symbol(ctrl, "fmi3SetTime")(ctrl.component, c_double(0.0)) == H.ERROR
        assert any("not supported" in m for m in ctrl.log.errors())
    finally:
        ctrl.freeInstance()
